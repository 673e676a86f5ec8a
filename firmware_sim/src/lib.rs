//! The host-side simulator everything is checked against: the lake's ground
//! truth ([`env`]), its batched form for the trainer ([`batch`]), the
//! baselines ([`policy`]), evaluation in the paper's Table-3 form
//! ([`eval`]) and paired between policies ([`compare`]) and the
//! throughput benchmark ([`bench`]); with the `missions` feature, missions
//! of boats over the LoRa channel model ([`mission`] in this process,
//! [`loopback`] of boat processes, each running the boat's own assembly
//! and loop on the [`lockstep`] hub's ports, with the ArduPilot stand-in
//! [`autopilot_sim`]), the loss sweep ([`sweep`]) and the battery scenario
//! ([`batteries`]); the lake's [`water`], simulated probes ([`ezo_sim`])
//! and how well each policy maps the water ([`survey`]); the sample
//! store's power-cut trials ([`power_cuts`]). Pictures, map lookup, a mission's review from event
//! logs and the import of a lake outline are the shore's (the `shore`
//! crate), which the simulator draws its missions with.

#[cfg(feature = "missions")]
pub mod autopilot_sim;
pub mod batch;
#[cfg(feature = "missions")]
pub mod batteries;
pub mod bench;
pub mod channel;
pub mod compare;
pub mod env;
pub mod error;
pub mod eval;
pub mod ezo_sim;
#[cfg(feature = "missions")]
pub mod lockstep;
#[cfg(feature = "missions")]
pub mod loopback;
#[cfg(feature = "missions")]
pub mod mission;
pub mod policy;
pub mod power_cuts;
pub mod rollout;
pub mod survey;
#[cfg(feature = "missions")]
pub mod sweep;
pub mod water;
