//! What an agent is told before its first poll, and why it may refuse it.

use protocol::{Cell, FleetKey};

use super::Timing;
use crate::no_heap::capacity::MAX_BOATS;
use crate::no_heap::fleet::ViewConfig;

/// Everything an agent needs to know before its first poll.
#[derive(Debug, Clone)]
pub struct AgentConfig {
    pub me: u8,
    pub fleet_size: u8,
    pub fleet_id: u8,
    pub key: FleetKey,
    /// This boot's epoch: higher than any before (persisted by the caller).
    pub epoch: u16,
    pub timing: Timing,
    /// The mission's steps; the agent stops deciding after them.
    pub mission_steps: u32,
    pub view: ViewConfig,
    /// First 4 bytes of the model file's SHA-256, announced in the Hello
    /// (zeros for a boat without a model).
    pub model_fingerprint: [u8; 4],
    /// Where each boat starts (the launch plan), if known: the confirmed
    /// step-0 positions before anything is heard.
    pub launch: heapless::Vec<Cell, MAX_BOATS>,
}

/// Why the agent refused a configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigError {
    /// `me` is not below `fleet_size`, or the fleet is 0 or above 8.
    Fleet { me: u8, fleet_size: u8 },
    /// The slots of the fleet do not fit before the deadline, or the
    /// deadline is not inside the step.
    Timing,
    /// The pilot's network commands another number of boats.
    PilotFleet { pilot: usize, fleet: usize },
    /// The launch plan does not name one water cell per boat.
    Launch,
}

impl core::error::Error for ConfigError {}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Fleet { me, fleet_size } => {
                write!(
                    f,
                    "boat id {me} in a fleet of {fleet_size} (ids 0..fleet size, at most 8)"
                )
            }
            ConfigError::Timing => {
                f.write_str("the transmit slots do not fit before the deadline inside the step")
            }
            ConfigError::PilotFleet { pilot, fleet } => {
                write!(f, "the model commands {pilot} boats, the fleet has {fleet}")
            }
            ConfigError::Launch => f.write_str("the launch plan needs one water cell per boat"),
        }
    }
}
