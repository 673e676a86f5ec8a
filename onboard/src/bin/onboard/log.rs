//! What `onboard run` logs: the agent's and the autopilot's events, one
//! line each on stderr (journald on a boat), also returned for the
//! simulator's hub; those that change the patrol also go to the operator
//! as STATUSTEXT through the autopilot.

use onboard::boat::autopilot::MavlinkVessel;
use onboard::boat::autopilot::operator::{agent_notice, autopilot_notice};
use onboard::core::agent::Event;

use super::BoatAgent;

/// The autopilot's events, then the agent's, at `now_ms`.
pub fn log_events(
    id: u8,
    now_ms: u64,
    agent: &mut BoatAgent,
    vessel: &mut MavlinkVessel,
) -> Vec<String> {
    let mut out = Vec::new();
    while let Some(e) = vessel.pop_event() {
        eprintln!("onboard: boat {id}: {e}");
        if let Some((severity, text)) = autopilot_notice(id, &e) {
            vessel.state.say(now_ms, severity, &text);
        }
        out.push(e.to_string());
    }
    while let Some(e) = agent.pop_event() {
        if let Some((severity, text)) = agent_notice(id, &e) {
            vessel.state.say(now_ms, severity, &text);
        }
        out.push(log_agent_event(id, &e));
    }
    out
}

/// One agent event on stderr, returned in its Debug form.
fn log_agent_event(id: u8, e: &Event) -> String {
    let line = format!("{e:?}");
    eprintln!("onboard: boat {id}: {line}");
    line
}

/// The agent's events, logged and returned in their Debug form (a boat
/// without an autopilot link: the simulator's hub).
#[cfg(feature = "sim-hub")]
pub fn agent_events(id: u8, agent: &mut BoatAgent) -> Vec<String> {
    std::iter::from_fn(|| agent.pop_event())
        .map(|e| log_agent_event(id, &e))
        .collect()
}
