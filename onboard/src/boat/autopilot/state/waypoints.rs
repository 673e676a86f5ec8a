//! Whether the autopilot takes our waypoints: the agent's waypoint, sent
//! in GUIDED (at once when new or when GUIDED comes back, then every
//! `resend_every_ms`), and ArduPilot's echo of what it steers to
//! (POSITION_TARGET_GLOBAL_INT). A waypoint not echoed within
//! `confirm_within_ms` is said, once, with what the autopilot steers to
//! instead; an echo says it takes them again.

use protocol::Cell;

use super::{AutopilotEvent, Helm};
use crate::no_heap::world::geo::GeoFrame;

/// The waypoint as last sent while in GUIDED.
#[derive(Debug, Clone, Copy)]
struct Sent {
    cell: Cell,
    first_at: u64,
    confirmed: bool,
}

/// The waypoint, what went out and what came back.
#[derive(Debug, Clone, Default)]
pub(super) struct Waypoints {
    /// The last waypoint the agent gave.
    pub(super) waypoint: Option<Cell>,
    sent: Option<Sent>,
    /// The last target the autopilot reported (lat, lon).
    echo: Option<(f64, f64)>,
    /// Whether the autopilot takes our waypoints, as last said.
    pub(super) taking: Option<bool>,
    /// When the waypoint was last sent (`None`: due now).
    sent_at: Option<u64>,
}

impl Waypoints {
    /// The agent's waypoint; a new one is due at once. Returns whether it
    /// is new.
    pub(super) fn set(&mut self, cell: Cell) -> bool {
        let new = self.waypoint != Some(cell);
        if new {
            self.sent_at = None;
        }
        self.waypoint = Some(cell);
        new
    }

    /// The helm changed hands: the waypoint goes at once when it is ours
    /// again, and its echo is awaited afresh (ArduPilot forgets its target
    /// out of GUIDED).
    pub(super) fn helm_changed(&mut self) {
        self.sent_at = None;
        self.sent = None;
    }

    /// The autopilot reports it steers to `lat, lon`: our waypoint's cell
    /// (on `frame`) confirms it. Returns whether it was an echo of ours.
    pub(super) fn echo(
        &mut self,
        lat: f64,
        lon: f64,
        frame: &GeoFrame,
        events: &mut impl Extend<AutopilotEvent>,
    ) -> bool {
        self.echo = Some((lat, lon));
        let Some(sent) = &mut self.sent else {
            return false;
        };
        if frame.cell_at(lat, lon) != Some(sent.cell) {
            return false;
        }
        if !sent.confirmed {
            sent.confirmed = true;
            if self.taking != Some(true) {
                self.taking = Some(true);
                events.extend([AutopilotEvent::Taking { cell: sent.cell }]);
            }
        }
        true
    }

    /// At `now_ms`, in GUIDED with our autopilot of system `autopilot`: a
    /// waypoint sent `within` ms ago (0: never checked) and not echoed is
    /// said, once (`system_id`: ours, for the likely reason).
    pub(super) fn check_taken(
        &mut self,
        now_ms: u64,
        within: u64,
        autopilot: u8,
        system_id: u8,
        frame: &GeoFrame,
        events: &mut impl Extend<AutopilotEvent>,
    ) {
        let Some(s) = self.sent else {
            return;
        };
        if within > 0
            && !s.confirmed
            && now_ms.saturating_sub(s.first_at) >= within
            && self.taking != Some(false)
        {
            self.taking = Some(false);
            let echoed = self
                .echo
                .filter(|&(lat, lon)| frame.cell_at(lat, lon) != Some(s.cell));
            events.extend([AutopilotEvent::NotTaking {
                cell: s.cell,
                echoed,
                system_id,
                autopilot,
            }]);
        }
    }

    /// The waypoint to send at `now_ms` under `helm`, if one is due
    /// (every `resend_every_ms` in GUIDED); marks it sent.
    pub(super) fn due(&mut self, now_ms: u64, helm: Helm, resend_every_ms: u64) -> Option<Cell> {
        let cell = self.waypoint?;
        let due = self
            .sent_at
            .is_none_or(|t| now_ms.saturating_sub(t) >= resend_every_ms);
        if helm != Helm::Guided || !due {
            return None;
        }
        self.sent_at = Some(now_ms);
        if self.sent.is_none_or(|s| s.cell != cell) {
            self.sent = Some(Sent {
                cell,
                first_at: now_ms,
                confirmed: false,
            });
        }
        Some(cell)
    }

    /// The last waypoint sent, and whether the autopilot echoed it.
    pub(super) fn last_sent(&self) -> Option<(Cell, bool)> {
        self.sent.map(|s| (s.cell, s.confirmed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> GeoFrame {
        GeoFrame::new(46.0, 6.0, 0.0, 100.0).unwrap()
    }

    #[test]
    fn a_waypoint_goes_in_guided_only_and_again_every_resend_period() {
        let mut w = Waypoints::default();
        assert!(w.set(Cell::new(1, 1)));
        assert_eq!(w.due(0, Helm::NotGuided { mode: 0 }, 1000), None);
        assert_eq!(w.due(10, Helm::Guided, 1000), Some(Cell::new(1, 1)));
        assert_eq!(w.due(500, Helm::Guided, 1000), None);
        assert_eq!(w.due(1010, Helm::Guided, 1000), Some(Cell::new(1, 1)));
        // The same waypoint again is not new; another goes at once.
        assert!(!w.set(Cell::new(1, 1)));
        assert!(w.set(Cell::new(1, 2)));
        assert_eq!(w.due(1020, Helm::Guided, 1000), Some(Cell::new(1, 2)));
    }

    #[test]
    fn an_echo_confirms_and_no_echo_in_time_is_said_once() {
        let f = frame();
        let mut events = Vec::new();
        let mut w = Waypoints::default();
        w.set(Cell::new(2, 2));
        w.due(0, Helm::Guided, 1000);
        // It steers elsewhere: after the window, said once, with where.
        let (lat, lon) = f.centre(Cell::new(5, 5));
        assert!(!w.echo(lat, lon, &f, &mut events));
        w.check_taken(4999, 5000, 1, 1, &f, &mut events);
        assert!(events.is_empty());
        w.check_taken(5000, 5000, 1, 1, &f, &mut events);
        w.check_taken(9000, 5000, 1, 1, &f, &mut events);
        assert_eq!(events.len(), 1, "{events:?}");
        assert!(matches!(
            events[0],
            AutopilotEvent::NotTaking {
                echoed: Some(_),
                ..
            }
        ));
        // Then it echoes ours: taking again, said once.
        let (lat, lon) = f.centre(Cell::new(2, 2));
        assert!(w.echo(lat, lon, &f, &mut events));
        assert!(w.echo(lat, lon, &f, &mut events));
        assert_eq!(
            events[1..],
            [AutopilotEvent::Taking {
                cell: Cell::new(2, 2)
            }]
        );
        assert_eq!(w.last_sent(), Some((Cell::new(2, 2), true)));
    }
}
