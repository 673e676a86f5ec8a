//! What the operator at the ground station reads: the events that change
//! the patrol as STATUSTEXT lines (a severity, at most 50 characters, each
//! led by `LP<boat id>`), and the step's numbers as NAMED_VALUE_INT.
//!
//! ArduPilot forwards both from its companion link to every GCS link, so
//! Mission Planner and QGroundControl show them without any plugin. What
//! stays on the boat's own log (a frame accepted, a waypoint re-sent) is
//! not said here: the ground station's message list is for what a person
//! must act on.

use mavlink::dialects::ardupilotmega::MavSeverity;
use protocol::RadioHealth;

use super::state::{AutopilotEvent, Helm};
use crate::no_heap::agent::{DecisionSource, Event};

/// An operator line: severity and text.
pub type Notice = (MavSeverity, String);

fn notice(severity: MavSeverity, boat: u8, text: std::fmt::Arguments<'_>) -> Option<Notice> {
    Some((severity, format!("LP{boat} {text}")))
}

/// The operator's line for an autopilot event (`None`: log only).
pub fn autopilot_notice(boat: u8, e: &AutopilotEvent) -> Option<Notice> {
    use MavSeverity::*;
    match e {
        AutopilotEvent::Found { .. } | AutopilotEvent::SendFailed(_) => None,
        AutopilotEvent::OtherAutopilot { system, .. } => notice(
            MAV_SEVERITY_NOTICE,
            boat,
            format_args!("ignoring autopilot sys {system}"),
        ),
        AutopilotEvent::Helm { to, .. } => match to {
            Helm::Guided => notice(MAV_SEVERITY_INFO, boat, format_args!("GUIDED: patrolling")),
            Helm::Lost => notice(
                MAV_SEVERITY_WARNING,
                boat,
                format_args!("autopilot lost: holding"),
            ),
            Helm::NotGuided { mode } => notice(
                MAV_SEVERITY_NOTICE,
                boat,
                format_args!("mode {mode}, not GUIDED: holding"),
            ),
            Helm::Disarmed => notice(
                MAV_SEVERITY_WARNING,
                boat,
                format_args!("disarmed in GUIDED: holding"),
            ),
            Helm::NotHeard => None,
        },
        AutopilotEvent::NotTaking {
            echoed: Some(_), ..
        } => notice(
            MAV_SEVERITY_ERROR,
            boat,
            format_args!("autopilot steers elsewhere"),
        ),
        AutopilotEvent::NotTaking {
            echoed: None,
            system_id,
            autopilot,
            ..
        } if system_id != autopilot => notice(
            MAV_SEVERITY_ERROR,
            boat,
            format_args!("waypoints not taken: sysid {system_id} vs {autopilot}"),
        ),
        AutopilotEvent::NotTaking { .. } => notice(
            MAV_SEVERITY_ERROR,
            boat,
            format_args!("waypoints not taken (no echo)"),
        ),
        AutopilotEvent::Taking { .. } => None,
        AutopilotEvent::NoFix { .. } => {
            notice(MAV_SEVERITY_WARNING, boat, format_args!("no GPS fix"))
        }
        AutopilotEvent::FixBack => None,
        AutopilotEvent::OffMap { .. } => {
            notice(MAV_SEVERITY_WARNING, boat, format_args!("off the map"))
        }
        AutopilotEvent::Rebooted { .. } => notice(
            MAV_SEVERITY_WARNING,
            boat,
            format_args!("autopilot rebooted"),
        ),
        AutopilotEvent::ChargeRose { reads, kept } => notice(
            MAV_SEVERITY_WARNING,
            boat,
            format_args!("battery reads {reads}%, keeping {kept}%"),
        ),
    }
}

/// The operator's line for an agent event (`None`: log only).
pub fn agent_notice(boat: u8, e: &Event) -> Option<Notice> {
    use MavSeverity::*;
    match *e {
        Event::NetworkFailed { .. } => notice(
            MAV_SEVERITY_WARNING,
            boat,
            format_args!("network failed: fallback"),
        ),
        Event::HelloMismatch { peer, what } => notice(
            MAV_SEVERITY_ERROR,
            boat,
            format_args!("boat {peer} runs another {what}"),
        ),
        Event::PeerSuspect { peer, .. } => notice(
            MAV_SEVERITY_WARNING,
            boat,
            format_args!("boat {peer} silent: avoiding"),
        ),
        Event::PeerPresumedDead { peer, .. } => notice(
            MAV_SEVERITY_ERROR,
            boat,
            format_args!("boat {peer} presumed dead"),
        ),
        Event::PeerRadio {
            peer,
            radio: RadioHealth::Failing,
            ..
        } => notice(
            MAV_SEVERITY_WARNING,
            boat,
            format_args!("boat {peer} radio failing"),
        ),
        Event::PeerRadio { .. } => None,
        Event::PeerFarewell { peer, .. } => notice(
            MAV_SEVERITY_NOTICE,
            boat,
            format_args!("boat {peer} said farewell"),
        ),
        Event::BatteryEmpty { step } => notice(
            MAV_SEVERITY_CRITICAL,
            boat,
            format_args!("battery empty: farewell, step {step}"),
        ),
        Event::PlannerTimedOut { .. } => notice(
            MAV_SEVERITY_NOTICE,
            boat,
            format_args!("planner out of time"),
        ),
        Event::NoFix { .. } | Event::NoPositionYet { .. } => None,
        Event::SendFailed { .. } => {
            notice(MAV_SEVERITY_ERROR, boat, format_args!("cannot seal frames"))
        }
        Event::Radio { kind, .. } => {
            notice(MAV_SEVERITY_WARNING, boat, format_args!("radio: {kind}"))
        }
        Event::Helm { .. } => None,
    }
}

/// The boat's numbers for the ground station, once a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepValues {
    pub step: u32,
    /// Peers heard at this step.
    pub peers_heard: u8,
    /// Who decided the last step.
    pub source: DecisionSource,
}

impl StepValues {
    /// As NAMED_VALUE_INT (name, value) pairs.
    pub fn named(&self) -> [(&'static str, i32); 3] {
        [
            ("LP_STEP", i32::try_from(self.step).unwrap_or(i32::MAX)),
            ("LP_PEERS", i32::from(self.peers_heard)),
            ("LP_SRC", self.source as i32),
        ]
    }
}
