//! The boat's agent. This slice is only the crate skeleton: the
//! no-alloc core (world, fleet view, policy) lands here next; the `std`
//! feature adds the `onboard` binary and its tools.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

/// The wire format the boat speaks, re-exported so tools and the simulator
/// use the same types as the boat.
pub use protocol;
