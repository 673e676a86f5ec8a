//! Who has the helm: our autopilot in GUIDED and armed follows our
//! waypoints; in another mode or disarmed a human or a failsafe steers;
//! lost, nobody we can reach. GUIDED counts only once
//! [`SETTLE_HEARTBEATS`] HEARTBEATs in a row say it.

use mavlink::dialects::ardupilotmega::{HEARTBEAT_DATA, MavModeFlag};

use super::{Helm, SETTLE_HEARTBEATS};

/// The autopilot's mode and arming as its HEARTBEATs say, and the helm
/// last reported.
#[derive(Debug, Clone)]
pub(super) struct Health {
    mode: u32,
    armed: bool,
    /// HEARTBEATs in a row in GUIDED, armed.
    guided_beats: u8,
    /// The helm as last reported.
    pub(super) helm: Helm,
}

impl Default for Health {
    fn default() -> Self {
        Health {
            mode: 0,
            armed: false,
            guided_beats: 0,
            helm: Helm::NotHeard,
        }
    }
}

impl Health {
    /// Our autopilot's HEARTBEAT; `guided_mode` is GUIDED's number.
    pub(super) fn heartbeat(&mut self, h: &HEARTBEAT_DATA, guided_mode: u32) {
        self.mode = h.custom_mode;
        self.armed = h
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
        self.guided_beats = if self.mode == guided_mode && self.armed {
            self.guided_beats.saturating_add(1)
        } else {
            0
        };
    }

    /// Who has the helm, the autopilot being `alive` (`None`: never
    /// heard): GUIDED only once it has held for [`SETTLE_HEARTBEATS`]
    /// (until then the helm stays as it was).
    pub(super) fn helm_now(&self, alive: Option<bool>, guided_mode: u32) -> Helm {
        match alive {
            None => Helm::NotHeard,
            Some(false) => Helm::Lost,
            Some(true) if self.mode != guided_mode => Helm::NotGuided { mode: self.mode },
            Some(true) if !self.armed => Helm::Disarmed,
            Some(true) if self.guided_beats < SETTLE_HEARTBEATS => self.helm,
            Some(true) => Helm::Guided,
        }
    }
}

#[cfg(test)]
mod tests {
    use mavlink::dialects::ardupilotmega::{MavAutopilot, MavState, MavType};

    use super::*;

    const GUIDED: u32 = 15;

    fn beat(mode: u32, armed: bool) -> HEARTBEAT_DATA {
        HEARTBEAT_DATA {
            custom_mode: mode,
            mavtype: MavType::MAV_TYPE_GROUND_ROVER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: if armed {
                MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            } else {
                MavModeFlag::empty()
            },
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }
    }

    #[test]
    fn guided_counts_only_after_it_has_settled() {
        let mut h = Health::default();
        h.heartbeat(&beat(GUIDED, true), GUIDED);
        assert_eq!(h.helm_now(Some(true), GUIDED), Helm::NotHeard);
        h.heartbeat(&beat(GUIDED, true), GUIDED);
        assert_eq!(h.helm_now(Some(true), GUIDED), Helm::Guided);
    }

    #[test]
    fn another_mode_disarmed_or_silent_is_not_the_helm() {
        let mut h = Health::default();
        h.heartbeat(&beat(0, true), GUIDED);
        assert_eq!(h.helm_now(Some(true), GUIDED), Helm::NotGuided { mode: 0 });
        h.heartbeat(&beat(GUIDED, false), GUIDED);
        assert_eq!(h.helm_now(Some(true), GUIDED), Helm::Disarmed);
        assert_eq!(h.helm_now(Some(false), GUIDED), Helm::Lost);
        assert_eq!(h.helm_now(None, GUIDED), Helm::NotHeard);
    }
}
