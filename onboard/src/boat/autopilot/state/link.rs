//! Which autopilot is ours and whether it is alive: the first autopilot
//! of our system to send a HEARTBEAT, never another while the boat runs;
//! other systems' autopilots said once each and ignored; alive while its
//! HEARTBEATs keep coming.

use mavlink::dialects::ardupilotmega::{HEARTBEAT_DATA, MavAutopilot, MavType};

use super::AutopilotEvent;

/// The autopilot's identity and liveness.
#[derive(Debug, Clone, Default)]
pub(super) struct Link {
    /// Our autopilot's (system, component), once heard.
    pub(super) target: Option<(u8, u8)>,
    /// Systems whose (foreign) autopilot was reported, one bit each.
    others: [u64; 4],
    /// When our autopilot's last HEARTBEAT came.
    heartbeat_at: Option<u64>,
}

/// Whether a HEARTBEAT is an autopilot's (not a ground station's or a
/// companion computer's).
fn is_autopilot(h: &HEARTBEAT_DATA) -> bool {
    h.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
        && !matches!(
            h.mavtype,
            MavType::MAV_TYPE_GCS | MavType::MAV_TYPE_ONBOARD_CONTROLLER
        )
}

impl Link {
    /// A HEARTBEAT from `from` at `now_ms`, our autopilot being of system
    /// `ours`: whether it is our autopilot's (then its mode counts).
    pub(super) fn heartbeat(
        &mut self,
        now_ms: u64,
        from: (u8, u8),
        h: &HEARTBEAT_DATA,
        ours: u8,
        events: &mut impl Extend<AutopilotEvent>,
    ) -> bool {
        let (system, component) = from;
        let autopilot = is_autopilot(h);
        if self.target.is_none() && autopilot && system == ours {
            self.target = Some(from);
            events.extend([AutopilotEvent::Found { system, component }]);
        }
        if self.target == Some(from) {
            self.heartbeat_at = Some(now_ms);
            return true;
        }
        let (word, bit) = (usize::from(system / 64), system % 64);
        if autopilot
            && self.target.map(|t| t.0) != Some(system)
            && (self.others[word] >> bit) & 1 == 0
        {
            self.others[word] |= 1 << bit;
            events.extend([AutopilotEvent::OtherAutopilot {
                system,
                component,
                ours,
            }]);
        }
        false
    }

    /// Whether a message from `from` is our autopilot's.
    pub(super) fn is_ours(&self, from: (u8, u8)) -> bool {
        self.target == Some(from)
    }

    /// At `now_ms`: never heard (`None`), or whether it is alive (a
    /// HEARTBEAT within `lost_after_ms`).
    pub(super) fn alive(&self, now_ms: u64, lost_after_ms: u64) -> Option<bool> {
        self.heartbeat_at
            .map(|at| now_ms.saturating_sub(at) <= lost_after_ms)
    }
}

#[cfg(test)]
mod tests {
    use mavlink::dialects::ardupilotmega::{MavModeFlag, MavState};

    use super::*;

    fn beat(mavtype: MavType, autopilot: MavAutopilot) -> HEARTBEAT_DATA {
        HEARTBEAT_DATA {
            custom_mode: 15,
            mavtype,
            autopilot,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }
    }

    #[test]
    fn the_first_autopilot_of_our_system_is_ours_and_stays_so() {
        let rover = beat(
            MavType::MAV_TYPE_GROUND_ROVER,
            MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        );
        let gcs = beat(MavType::MAV_TYPE_GCS, MavAutopilot::MAV_AUTOPILOT_INVALID);
        let mut link = Link::default();
        let mut events = Vec::new();
        // A ground station of our system is not an autopilot.
        assert!(!link.heartbeat(0, (1, 190), &gcs, 1, &mut events));
        assert!(link.heartbeat(10, (1, 1), &rover, 1, &mut events));
        // Another component of our system, later, is not taken.
        assert!(!link.heartbeat(20, (1, 2), &rover, 1, &mut events));
        assert_eq!(link.target, Some((1, 1)));
        assert_eq!(
            events,
            [AutopilotEvent::Found {
                system: 1,
                component: 1
            }]
        );
    }

    #[test]
    fn another_systems_autopilot_is_said_once_and_ignored() {
        let rover = beat(
            MavType::MAV_TYPE_GROUND_ROVER,
            MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        );
        let mut link = Link::default();
        let mut events = Vec::new();
        for t in 0..3 {
            assert!(!link.heartbeat(t, (7, 1), &rover, 1, &mut events));
        }
        assert_eq!(
            events,
            [AutopilotEvent::OtherAutopilot {
                system: 7,
                component: 1,
                ours: 1
            }]
        );
        assert_eq!(link.alive(3, 100), None, "never heard ours");
    }

    #[test]
    fn it_is_alive_until_lost_after_ms_without_a_heartbeat() {
        let rover = beat(
            MavType::MAV_TYPE_GROUND_ROVER,
            MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        );
        let mut link = Link::default();
        link.heartbeat(1000, (1, 1), &rover, 1, &mut Vec::new());
        assert_eq!(link.alive(4000, 3000), Some(true));
        assert_eq!(link.alive(4001, 3000), Some(false));
    }
}
