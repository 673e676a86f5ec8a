//! The boat's agent. The core (everything without the `std` feature) is
//! `no_std` and allocation-free with fixed capacities ([`capacity`]): the
//! lake world shared with the simulator and the trainer ([`world`]) and the
//! non-learned policies ([`baseline`]). The `std` feature adds the
//! `onboard` binary and its tools.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod agent;
#[cfg(feature = "std")]
pub mod autopilot;
pub mod baseline;
#[cfg(feature = "std")]
pub mod boat_config;
pub mod capacity;
pub mod fleet;
#[cfg(feature = "std")]
pub mod golden;
#[cfg(feature = "std")]
pub mod hw;
#[cfg(feature = "std")]
pub mod map_file;
#[cfg(feature = "std")]
pub mod model;
#[cfg(feature = "ort")]
pub mod ort_runtime;
pub mod pilot;
pub mod policy;
pub mod radio;
#[cfg(feature = "std")]
pub mod sim_link;
pub mod world;

/// The wire format the boat speaks, re-exported so tools and the simulator
/// use the same types as the boat.
pub use protocol;
