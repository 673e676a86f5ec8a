//! The other end of the link: what ArduPilot Rover (a boat frame) sends a
//! companion computer about itself, built from values — HEARTBEAT (its
//! mode, armed), GPS_RAW_INT (its fix), GLOBAL_POSITION_INT, and
//! BATTERY_STATUS with SYS_STATUS. The simulator's stand-in autopilot, the
//! boat's tests and its fuzz seeds all speak this one set; the real
//! firmware (its software-in-the-loop build, `tests/interop`) is what it
//! is checked against.

use mavlink::dialects::ardupilotmega::{
    BATTERY_STATUS_DATA, GLOBAL_POSITION_INT_DATA, GPS_RAW_INT_DATA, GpsFixType, HEARTBEAT_DATA,
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, SYS_STATUS_DATA,
};

use super::state::degrees_e7;

/// What the autopilot says of itself in one report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Its custom mode (Rover: 15 GUIDED, 4 HOLD, 0 MANUAL), armed.
    pub mode: u32,
    pub lat: f64,
    pub lon: f64,
    /// GPS_RAW_INT's fix type (`None`: no GPS_RAW_INT is sent).
    pub gps: Option<GpsFixType>,
    /// Percent left and seconds left (BATTERY_STATUS; SYS_STATUS carries
    /// the percent); `None`: no battery monitor.
    pub battery: Option<(i8, i32)>,
}

impl Report {
    /// Armed in `mode` at `lat`, `lon` with a 3D fix, no battery monitor.
    pub fn at(mode: u32, lat: f64, lon: f64) -> Report {
        Report {
            mode,
            lat,
            lon,
            gps: Some(GpsFixType::GPS_FIX_TYPE_3D_FIX),
            battery: None,
        }
    }

    /// The messages, in the order ArduPilot's streams send them.
    pub fn messages(&self) -> Vec<MavMessage> {
        let mut out = vec![MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: self.mode,
            mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        })];
        if let Some(fix_type) = self.gps {
            out.push(MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                fix_type,
                lat: degrees_e7(self.lat),
                lon: degrees_e7(self.lon),
                satellites_visible: 10,
                ..Default::default()
            }));
        }
        out.push(MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            lat: degrees_e7(self.lat),
            lon: degrees_e7(self.lon),
            ..Default::default()
        }));
        if let Some((percent, seconds)) = self.battery {
            out.push(MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                id: 0,
                battery_remaining: percent,
                time_remaining: seconds,
                ..Default::default()
            }));
            out.push(MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                battery_remaining: percent,
                ..Default::default()
            }));
        }
        out
    }
}
