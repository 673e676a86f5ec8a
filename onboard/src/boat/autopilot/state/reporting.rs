//! What the boat tells the autopilot and, through it, the ground station:
//! its own HEARTBEAT (an onboard computer, every `heartbeat_every_ms`),
//! the operator's lines (STATUSTEXT: at most one a second, the same text
//! at most once in 30 s, at most 8 waiting, ASCII and 50 characters), and
//! the step's named values (NAMED_VALUE_INT) and each station sample's
//! values (NAMED_VALUE_FLOAT: `temp`, `ph`, `do`, `orp`, `ec`).

use std::collections::VecDeque;

use mavlink::dialects::ardupilotmega::{
    HEARTBEAT_DATA, MavAutopilot, MavMessage, MavModeFlag, MavSeverity, MavState, MavType,
    NAMED_VALUE_FLOAT_DATA, NAMED_VALUE_INT_DATA, STATUSTEXT_DATA,
};

use super::AutopilotStats;

/// At most this many operator messages wait; more are dropped (counted).
const STATUS_QUEUE: usize = 8;
/// One operator message per this many ms at most; the same text at most
/// once per [`STATUS_REPEAT_MS`].
const STATUS_EVERY_MS: u64 = 1_000;
const STATUS_REPEAT_MS: u64 = 30_000;

/// The boat's own messages waiting, and when each kind last went.
#[derive(Debug, Clone, Default)]
pub(super) struct Reporting {
    heartbeat_sent_at: Option<u64>,
    /// The first time the boat serviced its autopilot (its uptime's zero).
    boot_ms: Option<u64>,
    status: VecDeque<(MavSeverity, String)>,
    status_sent_at: Option<u64>,
    status_recent: VecDeque<(u64, String)>,
    named: Vec<(&'static str, i32)>,
    floats: Vec<(&'static str, f32)>,
}

impl Reporting {
    /// The boat's uptime at `now_ms`, ms (from its first call).
    pub(super) fn uptime(&mut self, now_ms: u64) -> u32 {
        let boot = *self.boot_ms.get_or_insert(now_ms);
        now_ms.wrapping_sub(boot) as u32
    }

    /// Queues an operator line (see the module's rules).
    pub(super) fn say(
        &mut self,
        now_ms: u64,
        severity: MavSeverity,
        text: &str,
        stats: &mut AutopilotStats,
    ) {
        let text: String = text.chars().filter(char::is_ascii).take(50).collect();
        while self
            .status_recent
            .front()
            .is_some_and(|(at, _)| now_ms.saturating_sub(*at) >= STATUS_REPEAT_MS)
        {
            self.status_recent.pop_front();
        }
        if self.status_recent.iter().any(|(_, t)| *t == text) {
            return;
        }
        if self.status.len() >= STATUS_QUEUE {
            stats.statustexts_dropped += 1;
            return;
        }
        self.status_recent.push_back((now_ms, text.clone()));
        self.status.push_back((severity, text));
    }

    /// Queues a named value (the latest per name goes).
    pub(super) fn tell(&mut self, name: &'static str, value: i32) {
        self.named.retain(|(n, _)| *n != name);
        self.named.push((name, value));
    }

    /// Queues a measured value (the latest per name goes).
    pub(super) fn tell_float(&mut self, name: &'static str, value: f32) {
        self.floats.retain(|(n, _)| *n != name);
        self.floats.push((name, value));
    }

    /// What is due at `now_ms` into `out`: the HEARTBEAT, one operator
    /// line (only once the autopilot, which carries it on, is heard), the
    /// named values.
    pub(super) fn outgoing(
        &mut self,
        now_ms: u64,
        heartbeat_every_ms: u64,
        autopilot_heard: bool,
        stats: &mut AutopilotStats,
        out: &mut Vec<MavMessage>,
    ) {
        let due =
            |at: Option<u64>, every: u64| at.is_none_or(|t| now_ms.saturating_sub(t) >= every);
        let uptime = self.uptime(now_ms);
        if due(self.heartbeat_sent_at, heartbeat_every_ms) {
            self.heartbeat_sent_at = Some(now_ms);
            out.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        if autopilot_heard
            && due(self.status_sent_at, STATUS_EVERY_MS)
            && let Some((severity, text)) = self.status.pop_front()
        {
            self.status_sent_at = Some(now_ms);
            stats.statustexts += 1;
            out.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: text.as_str().into(),
                id: 0,
                chunk_seq: 0,
            }));
        }
        for (name, value) in self.named.drain(..) {
            out.push(MavMessage::NAMED_VALUE_INT(NAMED_VALUE_INT_DATA {
                time_boot_ms: uptime,
                value,
                name: name.into(),
            }));
        }
        for (name, value) in self.floats.drain(..) {
            out.push(MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                time_boot_ms: uptime,
                value,
                name: name.into(),
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(out: &[MavMessage]) -> Vec<String> {
        out.iter()
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(s) => Some(s.text.to_str().unwrap_or("").to_string()),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn measured_values_go_as_named_floats_the_latest_per_name() {
        let mut r = Reporting::default();
        let mut stats = AutopilotStats::default();
        let mut out = Vec::new();
        r.tell_float("ph", 7.5);
        r.tell_float("do", 6.25);
        r.tell_float("ph", 7.75);
        r.outgoing(0, 1000, true, &mut stats, &mut out);
        let floats: Vec<(String, f32)> = out
            .iter()
            .filter_map(|m| match m {
                MavMessage::NAMED_VALUE_FLOAT(v) => {
                    Some((v.name.to_str().unwrap_or("").to_string(), v.value))
                }
                _ => None,
            })
            .collect();
        assert_eq!(floats, [("do".to_string(), 6.25), ("ph".to_string(), 7.75)]);
        // Sent once.
        out.clear();
        r.outgoing(2000, 1000, true, &mut stats, &mut out);
        assert!(
            !out.iter()
                .any(|m| matches!(m, MavMessage::NAMED_VALUE_FLOAT(_)))
        );
    }

    #[test]
    fn one_line_a_second_the_same_line_once_in_30_s_and_only_once_heard() {
        let mut r = Reporting::default();
        let mut stats = AutopilotStats::default();
        let mut out = Vec::new();
        r.say(0, MavSeverity::MAV_SEVERITY_INFO, "one", &mut stats);
        r.say(0, MavSeverity::MAV_SEVERITY_INFO, "one", &mut stats);
        r.say(0, MavSeverity::MAV_SEVERITY_INFO, "two", &mut stats);
        // Nobody to carry it yet.
        r.outgoing(0, 1000, false, &mut stats, &mut out);
        assert!(texts(&out).is_empty());
        r.outgoing(10, 1000, true, &mut stats, &mut out);
        r.outgoing(500, 1000, true, &mut stats, &mut out);
        r.outgoing(1010, 1000, true, &mut stats, &mut out);
        assert_eq!(texts(&out), ["one", "two"]);
        // Again within 30 s: not repeated; after, it goes.
        r.say(20_000, MavSeverity::MAV_SEVERITY_INFO, "one", &mut stats);
        r.outgoing(21_000, 1000, true, &mut stats, &mut out);
        assert_eq!(texts(&out).len(), 2);
        r.say(31_000, MavSeverity::MAV_SEVERITY_INFO, "one", &mut stats);
        r.outgoing(32_000, 1000, true, &mut stats, &mut out);
        assert_eq!(texts(&out).len(), 3);
        assert_eq!(stats.statustexts, 3);
    }

    #[test]
    fn at_most_eight_wait_and_a_line_is_ascii_and_50_characters() {
        let mut r = Reporting::default();
        let mut stats = AutopilotStats::default();
        for i in 0..10 {
            r.say(
                0,
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("line {i}"),
                &mut stats,
            );
        }
        assert_eq!(stats.statustexts_dropped, 2);
        let mut r = Reporting::default();
        r.say(
            0,
            MavSeverity::MAV_SEVERITY_INFO,
            &format!("é{}", "x".repeat(80)),
            &mut stats,
        );
        let mut out = Vec::new();
        r.outgoing(0, 1000, true, &mut stats, &mut out);
        assert_eq!(texts(&out), ["x".repeat(50)]);
    }

    #[test]
    fn the_heartbeat_goes_every_period_and_named_values_once_each() {
        let mut r = Reporting::default();
        let mut stats = AutopilotStats::default();
        let mut out = Vec::new();
        r.tell("LP_STEP", 1);
        r.tell("LP_STEP", 2);
        r.outgoing(0, 1000, false, &mut stats, &mut out);
        r.outgoing(999, 1000, false, &mut stats, &mut out);
        r.outgoing(1000, 1000, false, &mut stats, &mut out);
        let beats = out
            .iter()
            .filter(|m| matches!(m, MavMessage::HEARTBEAT(_)))
            .count();
        let named: Vec<i32> = out
            .iter()
            .filter_map(|m| match m {
                MavMessage::NAMED_VALUE_INT(v) => Some(v.value),
                _ => None,
            })
            .collect();
        assert_eq!((beats, named), (2, vec![2]));
    }
}
