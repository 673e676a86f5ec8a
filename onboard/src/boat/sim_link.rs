//! The datagrams between the simulator's hub and an `onboard run` process
//! in a loopback mission (JSON over UDP on 127.0.0.1).
//!
//! The hub is the boat's clock, radio and sensors: it sends a [`HubPoll`]
//! (the time, the boat's cell and charge, the frames heard by then) and the
//! boat answers with a [`BoatReply`] (when to poll next, the frames it put
//! on air, the waypoint it commanded, its counters). Lock-step, so a
//! loopback mission is as deterministic as an in-process one.

use serde::{Deserialize, Serialize};

/// Hub → boat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "t", rename_all = "snake_case")]
pub enum HubMessage {
    Poll(HubPoll),
    /// The mission is over: exit. `cell`: where the boat ended (`None`
    /// when its autopilot is its position source, or never known).
    Stop {
        #[serde(default)]
        cell: Option<[u8; 2]>,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HubPoll {
    pub now_ms: u64,
    /// `[row, col]`, `None` without a fix (and always `None` when the
    /// boat's autopilot, over MAVLink, is its position source).
    pub cell: Option<[u8; 2]>,
    /// `[percent, steps_left]`, `None` without battery monitoring (or
    /// over MAVLink).
    pub charge: Option<(u8, u32)>,
    /// Frames heard by `now_ms`, hex.
    pub frames: Vec<String>,
}

/// Boat → hub.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "t", rename_all = "snake_case")]
pub enum BoatMessage {
    /// Sent once at start: who this is.
    Ready {
        boat_id: u8,
        epoch: u16,
    },
    Reply(Box<BoatReply>),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoatReply {
    pub next_ms: Option<u64>,
    /// Frames put on air during this poll, in order, hex.
    pub transmitted: Vec<String>,
    /// The waypoint commanded during this poll, `[row, col]`.
    pub command: Option<[u8; 2]>,
    /// The joint decision of the last step (move codes) and the fleet as
    /// the boat saw it (`[row, col, dead]`).
    pub plan: Vec<u8>,
    pub marks: Vec<(u8, u8, bool)>,
    /// Events of this poll (their Debug form).
    pub events: Vec<String>,
    pub stats: crate::no_heap::agent::Stats,
}
