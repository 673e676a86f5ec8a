//! What `onboard run` logs: the agent's and the autopilot's events, one
//! line each on stderr (journald on a boat), also returned for the
//! simulator's hub.

use onboard::boat::autopilot::MavlinkVessel;
use onboard::core::agent::Agent;
use onboard::core::world::Map;

/// The autopilot's events, then the agent's.
pub fn log_events<P, S, M>(
    id: u8,
    agent: &mut Agent<P, S, M>,
    vessel: &mut MavlinkVessel,
) -> Vec<String>
where
    P: onboard::core::policy::Policy,
    S: AsMut<[f32]>,
    M: core::ops::Deref<Target = Map>,
{
    let mut out = Vec::new();
    while let Some(e) = vessel.pop_event() {
        eprintln!("onboard: boat {id}: {e}");
        out.push(e.to_string());
    }
    out.extend(agent_events(id, agent));
    out
}

/// The agent's events, logged and returned in their Debug form.
pub fn agent_events<P, S, M>(id: u8, agent: &mut Agent<P, S, M>) -> Vec<String>
where
    P: onboard::core::policy::Policy,
    S: AsMut<[f32]>,
    M: core::ops::Deref<Target = Map>,
{
    let mut out = Vec::new();
    while let Some(e) = agent.pop_event() {
        eprintln!("onboard: boat {id}: {e:?}");
        out.push(format!("{e:?}"));
    }
    out
}
