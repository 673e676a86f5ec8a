//! The simulator's typed errors: a refused argument, a file, a model, the
//! ground truth, a mission. Each prints as one line naming what was given
//! and what was expected.

use std::path::PathBuf;

/// A value given to the simulator (a flag, or one part of a spec string)
/// that it refuses: `key` is the flag, `value` what was given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key} {value:?}: expected {expected}")]
pub struct ArgError {
    pub key: &'static str,
    pub value: String,
    pub expected: String,
}

impl ArgError {
    pub fn new(key: &'static str, value: impl Into<String>, expected: impl Into<String>) -> Self {
        ArgError {
            key,
            value: value.into(),
            expected: expected.into(),
        }
    }
}

/// A policy name the simulator does not know (the flag that gave it is the
/// caller's to name: clap names it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name:?} is not a policy: expected {expected}")]
pub struct UnknownPolicy {
    pub name: String,
    /// The grammar of the names it knows.
    pub expected: &'static str,
}

/// Why a mission could not run to its end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MissionError {
    /// The ground truth refused the mission (fleet, map, a step).
    #[error(transparent)]
    Env(#[from] crate::env::ConfigError),
    /// A boat's `boat.toml`, as the simulator wrote it, was refused.
    #[error("boat {boat}: boat.toml: {source}")]
    BoatToml {
        boat: usize,
        source: onboard::boat::config::ConfigError,
    },
    /// A boat could not be assembled.
    #[error(transparent)]
    Boat(#[from] onboard::boat::error::BoatError),
    /// The model of the centralized reference.
    #[error("{}: {source}", path.display())]
    Model {
        path: PathBuf,
        source: onboard::boat::model::ModelError,
    },
    /// A file, socket or process of the mission (`what` says which).
    #[error("{what}: {source}")]
    Io {
        what: String,
        source: std::io::Error,
    },
    /// A boat process broke the lock-step (exited, fell silent, answered
    /// something malformed, or commanded what its autopilot did not hear).
    #[error("boat {boat}: {what}")]
    Process { boat: usize, what: String },
    /// What this runner cannot do yet.
    #[error("{0}")]
    Unsupported(&'static str),
}

/// Why a simulator command could not do its work.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    #[error(transparent)]
    Arg(#[from] ArgError),
    #[error("--policy {0}")]
    Policy(#[from] UnknownPolicy),
    /// The ground truth refused the fleet, map or a step.
    #[error(transparent)]
    Env(#[from] crate::env::ConfigError),
    /// An exported model was refused for this map and fleet.
    #[error("{}: {source}", path.display())]
    Model {
        path: PathBuf,
        source: onboard::boat::model::ModelError,
    },
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A result could not be written as JSON.
    #[error("{what}: {source}")]
    Json {
        what: &'static str,
        source: serde_json::Error,
    },
    /// A lake file (map, outline) was refused.
    #[error(transparent)]
    Lake(#[from] shore::ShoreError),
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// A worker thread of an evaluation panicked (a bug, reported, not hidden).
    #[error("an episode thread panicked")]
    Panicked,
}

impl SimError {
    /// `source` while reading or writing `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SimError {
        let path = path.into();
        move |source| SimError::Io { path, source }
    }
}
