//! What an agent tells its caller: counters for the log and the mission
//! report ([`Stats`]), and the [`Event`]s a boat must log.

use protocol::{Error as WireError, RadioHealth};

use crate::no_heap::ports::ErrorKind;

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

    /// The rejections counted since `before` (counters wrap).
    ///
    /// ```
    /// use onboard::no_heap::agent::Rejected;
    /// let before = Rejected { bad_mic: 2, ..Rejected::default() };
    /// let after = Rejected { bad_mic: 5, stale: 1, ..Rejected::default() };
    /// assert_eq!(after.since(&before), Rejected { bad_mic: 3, stale: 1, ..Rejected::default() });
    /// ```
    pub fn since(&self, before: &Rejected) -> Rejected {
        Rejected {
            bad_mic: self.bad_mic.wrapping_sub(before.bad_mic),
            replayed: self.replayed.wrapping_sub(before.replayed),
            stale: self.stale.wrapping_sub(before.stale),
            foreign: self.foreign.wrapping_sub(before.foreign),
            malformed: self.malformed.wrapping_sub(before.malformed),
            no_context: self.no_context.wrapping_sub(before.no_context),
            own: self.own.wrapping_sub(before.own),
            uncooperative: self.uncooperative.wrapping_sub(before.uncooperative),
        }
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

/// Counts summed (a review adds the steps' counts; saturating).
impl core::ops::AddAssign for Rejected {
    fn add_assign(&mut self, x: Rejected) {
        self.bad_mic = self.bad_mic.saturating_add(x.bad_mic);
        self.replayed = self.replayed.saturating_add(x.replayed);
        self.stale = self.stale.saturating_add(x.stale);
        self.foreign = self.foreign.saturating_add(x.foreign);
        self.malformed = self.malformed.saturating_add(x.malformed);
        self.no_context = self.no_context.saturating_add(x.no_context);
        self.own = self.own.saturating_add(x.own);
        self.uncooperative = self.uncooperative.saturating_add(x.uncooperative);
    }
}

impl Stats {
    /// Who decided between `before` and these counters (the last decision
    /// when several were made).
    pub fn source_since(&self, before: &Stats) -> DecisionSource {
        if self.planner_decisions != before.planner_decisions {
            DecisionSource::Planner
        } else if self.network_decisions != before.network_decisions {
            DecisionSource::Network
        } else if self.fallback_decisions != before.fallback_decisions {
            DecisionSource::Fallback
        } else {
            DecisionSource::None
        }
    }
}

/// Who decided a step (the ground station's `LP_SRC` value).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "std",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[repr(i32)]
pub enum DecisionSource {
    /// No decision this step: no position yet (the GPS has not locked
    /// since boot), the mission over, or the boat dead.
    None = 0,
    /// The fallback rule (no model, a refused model, a failed network).
    Fallback = 1,
    /// The network.
    Network = 2,
    /// The fleet planner.
    Planner = 3,
}

/// Something the boat must log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "std",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "event", rename_all = "snake_case")
)]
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
    /// No position fix at the start of a step, and none ever: the boat has
    /// no cell to decide from, so it sends no Report, decides nothing and
    /// commands nothing until the autopilot has a fix (a boat waiting for
    /// its GPS to lock at launch).
    NoPositionYet {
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
#[cfg_attr(
    feature = "std",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum HelloField {
    ProtocolVersion,
    Fleet,
    Model,
    Map,
}

impl core::fmt::Display for HelloField {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            HelloField::ProtocolVersion => "protocol version",
            HelloField::Fleet => "fleet",
            HelloField::Model => "model",
            HelloField::Map => "map",
        })
    }
}

/// The sentence a boat's log carries for the event.
impl core::fmt::Display for Event {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Event::NetworkFailed { step } => {
                write!(f, "step {step}: the network failed; the fallback decided")
            }
            Event::HelloMismatch { peer, what } => write!(
                f,
                "boat {peer} announces another {what}: its frames are not used"
            ),
            Event::PeerSuspect { peer, step } => write!(
                f,
                "step {step}: boat {peer} silent: suspect, avoiding the cells it may reach"
            ),
            Event::PeerPresumedDead { peer, step } => {
                write!(f, "step {step}: boat {peer} presumed dead")
            }
            Event::PeerRadio { peer, step, radio } => {
                let health = match radio {
                    RadioHealth::Ok => "ok",
                    RadioHealth::Degraded => "degraded",
                    RadioHealth::Failing => "failing",
                };
                write!(f, "step {step}: boat {peer} reports its radio {health}")
            }
            Event::PeerFarewell { peer, step } => {
                write!(f, "step {step}: boat {peer} said farewell")
            }
            Event::BatteryEmpty { step } => write!(
                f,
                "step {step}: BATTERY EMPTY: farewell sent, this boat stops"
            ),
            Event::PlannerTimedOut { step } => write!(
                f,
                "step {step}: the planner hit its wall-clock cap: its warm start decided, carefully"
            ),
            Event::NoFix { step } => write!(
                f,
                "step {step}: no position fix: deciding from the last one"
            ),
            Event::NoPositionYet { step } => write!(
                f,
                "step {step}: no position fix yet, and none before: no decision, no waypoint, until the autopilot has one"
            ),
            Event::SendFailed { step } => write!(
                f,
                "step {step}: a frame could not be sealed (epoch exhausted?)"
            ),
            Event::Radio { step, kind } => write!(f, "step {step}: radio: {kind}"),
            Event::Helm { step, kind } => {
                write!(
                    f,
                    "step {step}: the vessel did not take the waypoint: {kind}"
                )
            }
        }
    }
}
