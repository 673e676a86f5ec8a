//! The boat's agent, in two parts that say by their folder where they run:
//!
//! * [`core`]: `no_std` and allocation-free with fixed capacities — the
//!   lake world shared with the simulator and the trainer, the baselines,
//!   the pilot, the fleet view, the sans-IO agent, the [`core::ports`] it
//!   is driven through and the radio drivers written against embedded-hal
//!   and embedded-io. It builds for a microcontroller
//!   (`thumbv7em-none-eabihf`, no allocator).
//! * [`boat`] (feature `std`): what a Linux boat adds — map and config
//!   files, tract inference (`tract`), MAVLink to the autopilot
//!   (`mavlink`), the Linux links (`linux-hal`) and, for simulator
//!   missions only, the hub's datagrams (`sim-hub`).
//!
//! The `onboard` binary (`src/bin/onboard/`, feature `cli`) is a thin front
//! end over both.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod no_heap;

#[cfg(feature = "std")]
pub mod boat;

/// The wire format the boat speaks, re-exported so tools and the simulator
/// use the same types as the boat.
pub use protocol;
