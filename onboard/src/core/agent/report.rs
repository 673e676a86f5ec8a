//! What an agent tells its caller: counters for the log and the mission
//! report ([`Stats`]), and the [`Event`]s a boat must log.

use protocol::{Error as WireError, RadioHealth};

use crate::core::ports::ErrorKind;

/// Frames the agent rejected, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
pub struct Rejected {
    /// Bad MIC: corrupted on air, or forged.
    pub bad_mic: u32,
    /// Already accepted (a duplicate or a replay).
    pub replayed: u32,
    /// Older than the sender's window (an old epoch: a replay after reboot).
    pub stale: u32,
    /// Another fleet or protocol version, or a sender not in the fleet.
    pub foreign: u32,
    /// Too short, too long, malformed or trailing bytes.
    pub malformed: u32,
    /// A short frame before any long one of its sender.
    pub no_context: u32,
    /// Our own id (an echo or a replay of our own frame).
    pub own: u32,
    /// From a peer marked uncooperative.
    pub uncooperative: u32,
}

impl Rejected {
    pub fn total(&self) -> u32 {
        self.bad_mic
            + self.replayed
            + self.stale
            + self.foreign
            + self.malformed
            + self.no_context
            + self.own
            + self.uncooperative
    }

    /// Everything but a bad MIC, a replay or a stale frame (foreign,
    /// malformed, no context, own, uncooperative).
    pub fn other(&self) -> u32 {
        self.foreign + self.malformed + self.no_context + self.own + self.uncooperative
    }

    pub(super) fn count(&mut self, e: WireError) {
        match e {
            WireError::DecodeBadMic => self.bad_mic += 1,
            WireError::DecodeReplayed => self.replayed += 1,
            WireError::DecodeStale => self.stale += 1,
            WireError::DecodeWrongFleet(_)
            | WireError::DecodeWrongVersion(_)
            | WireError::DecodeUnknownSender(_) => self.foreign += 1,
            WireError::DecodeNoSequenceContext => self.no_context += 1,
            _ => self.malformed += 1,
        }
    }
}

/// What an agent did, for its log and the mission report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
pub struct Stats {
    pub frames_sent: u32,
    pub bytes_sent: u32,
    pub frames_accepted: u32,
    pub rejected: Rejected,
    pub decisions: u32,
    pub network_decisions: u32,
    pub fallback_decisions: u32,
    /// Steps decided while some peer was silent (predicted).
    pub decisions_with_silent_peers: u32,
    /// Steps decided avoiding the cells a silent peer may reach.
    pub careful_decisions: u32,
    /// Cells whose visit state a peer's digest raised.
    pub digest_cells_raised: u32,
    /// Frames the radio did not put on air (duty cycle, busy, link).
    pub transmit_errors: u32,
    /// Polls whose receiving stopped on a radio error.
    pub receive_errors: u32,
    /// Waypoints the vessel did not take.
    pub command_errors: u32,
    /// Steps the fleet planner decided.
    pub planner_decisions: u32,
    /// Steps the planner's wall-clock cap stopped it.
    pub planner_timeouts: u32,
}

/// Something the boat must log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// The network failed on a step; the fallback decided it.
    NetworkFailed {
        step: u32,
    },
    /// A peer announced another model, map or protocol version.
    HelloMismatch {
        peer: u8,
        what: HelloField,
    },
    /// A peer became suspect / presumed dead at this step.
    PeerSuspect {
        peer: u8,
        step: u32,
    },
    PeerPresumedDead {
        peer: u8,
        step: u32,
    },
    /// A peer's Report says its radio health changed (from `Ok` when it
    /// was never heard): a failing radio is known to the fleet.
    PeerRadio {
        peer: u8,
        step: u32,
        radio: RadioHealth,
    },
    /// A peer said farewell.
    PeerFarewell {
        peer: u8,
        step: u32,
    },
    /// This boat's battery is empty: it said farewell and stopped.
    BatteryEmpty {
        step: u32,
    },
    /// The planner's wall-clock cap stopped it: its warm start decided,
    /// under the careful rule.
    PlannerTimedOut {
        step: u32,
    },
    /// No position fix at the start of a step (the last one is used).
    NoFix {
        step: u32,
    },
    /// A frame could not be sealed (epoch exhausted, …).
    SendFailed {
        step: u32,
    },
    /// The radio refused or failed a frame, or failed while receiving.
    Radio {
        step: u32,
        kind: ErrorKind,
    },
    /// The vessel did not take a waypoint.
    Helm {
        step: u32,
        kind: ErrorKind,
    },
}

/// The field of a Hello that did not match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HelloField {
    ProtocolVersion,
    Fleet,
    Model,
    Map,
}
