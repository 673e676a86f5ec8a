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
    /// The mission is over: exit.
    Stop,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HubPoll {
    pub now_ms: u64,
    /// `[row, col]`, `None` without a fix.
    pub cell: Option<[u8; 2]>,
    /// `[percent, steps_left]`, `None` without battery monitoring.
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
    Reply(BoatReply),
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
    pub stats: StatsJson,
}

/// The agent's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StatsJson {
    pub frames_sent: u32,
    pub bytes_sent: u32,
    pub frames_accepted: u32,
    pub rejected_bad_mic: u32,
    pub rejected_replayed: u32,
    pub rejected_stale: u32,
    pub rejected_total: u32,
    pub decisions: u32,
    pub network_decisions: u32,
    pub fallback_decisions: u32,
    pub decisions_with_silent_peers: u32,
    pub careful_decisions: u32,
    #[serde(default)]
    pub digest_cells_raised: u32,
}

impl From<&crate::agent::Stats> for StatsJson {
    fn from(s: &crate::agent::Stats) -> Self {
        StatsJson {
            frames_sent: s.frames_sent,
            bytes_sent: s.bytes_sent,
            frames_accepted: s.frames_accepted,
            rejected_bad_mic: s.rejected.bad_mic,
            rejected_replayed: s.rejected.replayed,
            rejected_stale: s.rejected.stale,
            rejected_total: s.rejected.total(),
            decisions: s.decisions,
            network_decisions: s.network_decisions,
            fallback_decisions: s.fallback_decisions,
            decisions_with_silent_peers: s.decisions_with_silent_peers,
            careful_decisions: s.careful_decisions,
            digest_cells_raised: s.digest_cells_raised,
        }
    }
}

impl From<StatsJson> for crate::agent::Stats {
    fn from(s: StatsJson) -> Self {
        let mut out = crate::agent::Stats {
            frames_sent: s.frames_sent,
            bytes_sent: s.bytes_sent,
            frames_accepted: s.frames_accepted,
            decisions: s.decisions,
            network_decisions: s.network_decisions,
            fallback_decisions: s.fallback_decisions,
            decisions_with_silent_peers: s.decisions_with_silent_peers,
            careful_decisions: s.careful_decisions,
            digest_cells_raised: s.digest_cells_raised,
            ..Default::default()
        };
        out.rejected.bad_mic = s.rejected_bad_mic;
        out.rejected.replayed = s.rejected_replayed;
        out.rejected.stale = s.rejected_stale;
        out.rejected.malformed = s
            .rejected_total
            .saturating_sub(s.rejected_bad_mic + s.rejected_replayed + s.rejected_stale);
        out
    }
}
