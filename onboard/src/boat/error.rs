//! The boat's errors on its way to sea: each prints one line naming the
//! file or `boat.toml` key and what was expected (docs/inputs.md), and
//! keeps the error beneath it as its source.

use crate::boat::config::ConfigError;
use crate::boat::epoch::EpochError;
use crate::boat::event_log::OpenError;
use crate::boat::map_file::MapFileError;
use crate::no_heap::agent::ConfigError as AgentConfigError;

/// Why a boat could not be assembled or run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BoatError {
    /// `boat.toml` refused: the message names the file and the key.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// What `boat.toml` leaves out that this boat needs (its radio, its
    /// autopilot, its place on Earth), by key.
    #[error("{key}: {expected}")]
    Missing { key: &'static str, expected: String },
    /// The map folder `boat.toml` names.
    #[error(transparent)]
    Map(#[from] MapFileError),
    /// The epoch file could not be made durable.
    #[error(transparent)]
    Epoch(#[from] EpochError),
    /// The agent refused its configuration.
    #[error("boat {boat}: {source}")]
    Agent { boat: u8, source: AgentConfigError },
    /// The event log could not be opened.
    #[error(transparent)]
    EventLog(#[from] OpenError),
    /// The radio of `[link]` could not be opened.
    #[error(transparent)]
    Link(#[from] crate::boat::links::LinkError),
    /// The autopilot of `[autopilot]` could not be opened.
    #[cfg(feature = "mavlink")]
    #[error(transparent)]
    Autopilot(#[from] crate::boat::autopilot::ConnectError),
    /// The sample store of `[samples]` could not be opened.
    #[error(transparent)]
    Store(#[from] crate::boat::store::StoreError),
    /// The probes of `[probes]` could not be opened.
    #[error("probes.bus {}: {reason}", bus.display())]
    Probes {
        bus: std::path::PathBuf,
        reason: String,
    },
    /// The mission's clock says it cannot run now.
    #[error(
        "timing.t0_ms: the mission ({steps} steps from {t0_ms} ms) ended at {end_ms} ms, before now ({now_ms} ms)"
    )]
    MissionOver {
        steps: u32,
        t0_ms: u64,
        end_ms: u64,
        now_ms: u64,
    },
    /// The lock-step hub or another clock failed.
    #[error("clock: {0}")]
    Clock(String),
}
