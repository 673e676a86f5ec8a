//! The boat's agent, in two parts that say by their folder where they run:
//!
//! * [`no_heap`]: `no_std` and allocation-free with fixed capacities — the
//!   lake world shared with the simulator and the trainer, the baselines,
//!   the pilot, the fleet view, the sans-IO agent, the
//!   [`no_heap::ports`] (radio, vessel, clock) it is driven through and the
//!   radio drivers written against embedded-hal and embedded-io. It builds
//!   for a microcontroller (`thumbv7em-none-eabihf`, no allocator).
//! * [`boat`] (feature `std`): what a Linux boat adds — map and config
//!   files, the epoch file, the event log, tract inference (`tract`),
//!   MAVLink to the autopilot (`mavlink`), the Linux links (`linux-hal`),
//!   and the boat's assembly and its one run loop (`drive`).
//!
//! Features: `boat` (the default: the binary as it ships, that is `cli`,
//! `tract`, `mavlink` and `linux-hal`), `std`, `tract`, `mavlink`,
//! `linux-hal`, `drive`, `cli`, and `ort` (ONNX Runtime for `verify-model`
//! and the latency benchmark). The `onboard` binary (`src/bin/onboard/`,
//! feature `cli`) is a thin front end over both parts.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod no_heap;

#[cfg(feature = "std")]
pub mod boat;

/// The wire format the boat speaks, re-exported so tools and the simulator
/// use the same types as the boat.
pub use protocol;
