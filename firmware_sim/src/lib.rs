//! The host-side simulator everything is checked against: the lake's ground
//! truth ([`env`]), its batched form for the trainer ([`batch`]), the
//! baselines ([`policy`]), evaluation in the paper's Table-3 form
//! ([`eval`]), pictures ([`plot`]) and the throughput benchmark ([`bench`]).

pub mod autopilot_sim;
pub mod batch;
pub mod bench;
pub mod channel;
pub mod env;
pub mod eval;
pub mod loopback;
pub mod mission;
pub mod plot;
pub mod policy;
