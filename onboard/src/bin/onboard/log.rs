//! What `onboard run` logs: the agent's and the autopilot's events, one
//! line each on stderr (journald on a boat), also returned for the
//! simulator's hub.

use onboard::boat::autopilot::MavlinkVessel;

use super::BoatAgent;

/// The autopilot's events, then the agent's.
pub fn log_events(id: u8, agent: &mut BoatAgent, vessel: &mut MavlinkVessel) -> Vec<String> {
    let mut out = Vec::new();
    while let Some(e) = vessel.pop_event() {
        eprintln!("onboard: boat {id}: {e}");
        out.push(e.to_string());
    }
    out.extend(agent_events(id, agent));
    out
}

/// The agent's events, logged and returned in their Debug form.
pub fn agent_events(id: u8, agent: &mut BoatAgent) -> Vec<String> {
    let mut out = Vec::new();
    while let Some(e) = agent.pop_event() {
        eprintln!("onboard: boat {id}: {e:?}");
        out.push(format!("{e:?}"));
    }
    out
}
