//! The host-side simulator everything is checked against: the lake's ground
//! truth ([`env`]), its batched form for the trainer ([`batch`]), the
//! baselines ([`policy`]), evaluation in the paper's Table-3 form
//! ([`eval`]) and paired between policies ([`compare`]), pictures ([`plot`]) and the throughput benchmark ([`bench`]);
//! with the `missions` feature, the LoRa channel's missions of real agents
//! ([`mission`], [`loopback`] with the ArduPilot stand-in [`autopilot_sim`])
//! the loss sweep ([`sweep`]) and the battery scenario ([`batteries`]). [`maps`] finds the repository's maps;
//! [`review`] draws a mission from its boats' event logs; [`lake_import`]
//! makes a map folder from a GIS outline.

#[cfg(feature = "missions")]
pub mod autopilot_sim;
pub mod batch;
#[cfg(feature = "missions")]
pub mod batteries;
pub mod bench;
pub mod channel;
pub mod compare;
pub mod env;
pub mod eval;
pub mod lake_import;
#[cfg(feature = "missions")]
pub mod lockstep;
#[cfg(feature = "missions")]
pub mod loopback;
pub mod maps;
#[cfg(feature = "missions")]
pub mod mission;
pub mod plot;
pub mod policy;
pub mod review;
#[cfg(feature = "missions")]
pub mod sweep;
