//! Where the boat is: the autopilot's GLOBAL_POSITION_INT turned into a
//! cell of the map, only while it is a fix — younger than `lost_after_ms`,
//! not at 0°, 0° (what ArduPilot reports before its first fix), while the
//! last GPS_RAW_INT (if any came) says 3D or better, and on the map. A
//! cell border does not flip with GNSS noise (`CellTracker`). Losing and
//! regaining the fix, leaving the map and a rebooted autopilot are said.

use mavlink::dialects::ardupilotmega::{GLOBAL_POSITION_INT_DATA, GpsFixType};
use protocol::Cell;

use super::AutopilotEvent;
use crate::no_heap::world::geo::{CellTracker, GeoFrame};

/// The position as the autopilot reports it, and the map it falls on.
#[derive(Debug, Clone)]
pub(super) struct Position {
    pub(super) frame: GeoFrame,
    rows: usize,
    cols: usize,
    tracker: CellTracker,
    /// The last position: when it came, latitude, longitude.
    fix: Option<(u64, f64, f64)>,
    /// The last GPS_RAW_INT fix type.
    gps_fix: Option<GpsFixType>,
    no_fix: bool,
    off_map: bool,
    /// The autopilot's uptime in its last GLOBAL_POSITION_INT.
    uptime_ms: Option<u32>,
}

impl Position {
    /// On a `rows × cols` map laid on Earth by `frame`; a cell border is
    /// crossed only `border_band_m` past it.
    pub(super) fn new(frame: GeoFrame, rows: usize, cols: usize, border_band_m: f64) -> Position {
        Position {
            frame,
            rows,
            cols,
            tracker: CellTracker::new(border_band_m),
            fix: None,
            gps_fix: None,
            no_fix: false,
            off_map: false,
            uptime_ms: None,
        }
    }

    /// A GLOBAL_POSITION_INT received at `now_ms` (an uptime that went back
    /// is a rebooted autopilot).
    pub(super) fn global_position(
        &mut self,
        now_ms: u64,
        p: &GLOBAL_POSITION_INT_DATA,
        events: &mut impl Extend<AutopilotEvent>,
    ) {
        if self.uptime_ms.is_some_and(|u| p.time_boot_ms < u) {
            events.extend([AutopilotEvent::Rebooted {
                uptime_ms: p.time_boot_ms,
            }]);
        }
        self.uptime_ms = Some(p.time_boot_ms);
        self.fix = Some((now_ms, f64::from(p.lat) * 1e-7, f64::from(p.lon) * 1e-7));
    }

    /// The last position in degrees while it is a fix by the rules of
    /// [`Position::cell`] (fresh, not 0°, 0°, 3D or better, on the map).
    pub(super) fn fix(&self, now_ms: u64, lost_after_ms: u64) -> Option<(f64, f64)> {
        let (at, lat, lon) = self.fix?;
        let fresh = now_ms.saturating_sub(at) <= lost_after_ms;
        (fresh && !self.no_fix && !self.off_map && (lat, lon) != (0.0, 0.0)).then_some((lat, lon))
    }

    /// A GPS_RAW_INT's fix type.
    pub(super) fn gps_raw(&mut self, fix_type: GpsFixType) {
        self.gps_fix = Some(fix_type);
    }

    /// The cell the boat is in at `now_ms` (`None`: no fresh fix on the
    /// map); a position older than `lost_after_ms` is none.
    pub(super) fn cell(
        &mut self,
        now_ms: u64,
        lost_after_ms: u64,
        events: &mut impl Extend<AutopilotEvent>,
    ) -> Option<Cell> {
        let (at, lat, lon) = self.fix?;
        if now_ms.saturating_sub(at) > lost_after_ms {
            return None;
        }
        let gps = self
            .gps_fix
            .filter(|&t| (t as u8) < GpsFixType::GPS_FIX_TYPE_3D_FIX as u8);
        if gps.is_some() || (lat == 0.0 && lon == 0.0) {
            if !self.no_fix {
                self.no_fix = true;
                events.extend([AutopilotEvent::NoFix {
                    fix_type: gps.map(|t| t as u8),
                }]);
            }
            return None;
        }
        if self.no_fix {
            self.no_fix = false;
            events.extend([AutopilotEvent::FixBack]);
        }
        match self.tracker.update(&self.frame, lat, lon) {
            Some(c) if usize::from(c.row) < self.rows && usize::from(c.col) < self.cols => {
                self.off_map = false;
                Some(c)
            }
            _ => {
                if !self.off_map {
                    events.extend([AutopilotEvent::OffMap { lat, lon }]);
                }
                self.off_map = true;
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10×10 map of 100 m cells whose corner is at 46° N, 6° E.
    fn position() -> Position {
        let frame = GeoFrame::new(46.0, 6.0, 0.0, 100.0).unwrap();
        Position::new(frame, 10, 10, 0.0)
    }

    fn at(lat: f64, lon: f64, boot_ms: u32) -> GLOBAL_POSITION_INT_DATA {
        GLOBAL_POSITION_INT_DATA {
            time_boot_ms: boot_ms,
            lat: (lat * 1e7).round() as i32,
            lon: (lon * 1e7).round() as i32,
            ..Default::default()
        }
    }

    #[test]
    fn a_fix_is_a_cell_and_a_stale_one_is_none() {
        let mut p = position();
        let mut events = Vec::new();
        let (lat, lon) = p.frame.centre(Cell::new(2, 3));
        p.global_position(0, &at(lat, lon, 10), &mut events);
        assert_eq!(p.cell(500, 3000, &mut events), Some(Cell::new(2, 3)));
        assert_eq!(p.cell(3001, 3000, &mut events), None);
        assert!(events.is_empty(), "{events:?}");
    }

    #[test]
    fn zero_zero_or_less_than_3d_is_no_fix_said_once_then_back() {
        let mut p = position();
        let mut events = Vec::new();
        p.global_position(0, &at(0.0, 0.0, 10), &mut events);
        assert_eq!(p.cell(1, 3000, &mut events), None);
        assert_eq!(p.cell(2, 3000, &mut events), None);
        let (lat, lon) = p.frame.centre(Cell::new(1, 1));
        p.global_position(3, &at(lat, lon, 20), &mut events);
        p.gps_raw(GpsFixType::GPS_FIX_TYPE_2D_FIX);
        assert_eq!(p.cell(4, 3000, &mut events), None);
        p.gps_raw(GpsFixType::GPS_FIX_TYPE_RTK_FIXED);
        assert_eq!(p.cell(5, 3000, &mut events), Some(Cell::new(1, 1)));
        assert_eq!(
            events,
            [
                AutopilotEvent::NoFix { fix_type: None },
                AutopilotEvent::FixBack
            ]
        );
    }

    #[test]
    fn off_the_map_is_no_fix_and_an_uptime_that_went_back_a_reboot() {
        let mut p = position();
        let mut events = Vec::new();
        // 2 km north of the corner: outside the 10 × 100 m map.
        p.global_position(0, &at(46.02, 6.001, 5000), &mut events);
        assert_eq!(p.cell(1, 3000, &mut events), None);
        p.global_position(2, &at(46.02, 6.001, 100), &mut events);
        assert!(
            matches!(events[0], AutopilotEvent::OffMap { .. }),
            "{events:?}"
        );
        assert_eq!(events[1], AutopilotEvent::Rebooted { uptime_ms: 100 });
    }
}
