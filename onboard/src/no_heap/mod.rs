//! The no-heap layer: what runs on any boat, a microcontroller included.
//!
//! May use: `core`, `protocol`, `heapless`, `libm`, `sha2`, and the
//! embedded-hal / embedded-io traits. May not use: `std`, `alloc`, a heap,
//! a clock, a file or a socket — time and I/O come in through the caller
//! and the [`ports`]. Nothing here panics on input: every size is fixed
//! ([`capacity`]) and every index is checked.
//!
//! Layers, bottom up: [`capacity`] and [`ports`]; the lake [`world`]; the
//! [`baseline`] policies, the [`policy`] interface and the fleet
//! [`planner`]; the [`pilot`] (one decision) and the [`fleet`] view; the [`agent`] over them all. The
//! [`radio`] drivers implement [`ports::Radio`] and the [`water`] probes'
//! driver [`ports::WaterSensor`]; they know nothing of the agent.

pub mod agent;
pub mod baseline;
pub mod capacity;
pub mod fleet;
pub mod pilot;
pub mod planner;
pub mod policy;
pub mod ports;
pub mod radio;
pub mod water;
pub mod world;
