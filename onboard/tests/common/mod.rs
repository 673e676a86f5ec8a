//! Helpers shared by the onboard tests: the repository's maps and models.
// Each test file uses some of these.
#![allow(dead_code)]

use std::path::PathBuf;

use onboard::boat::map_file;
use onboard::no_heap::world::Map;

/// The maps shipped in this repository.
pub fn maps_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../maps"))
}

/// The shipped models.
pub fn models_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"))
}

/// A shipped map by name.
pub fn load_map(name: &str) -> Box<Map> {
    map_file::load(&maps_dir().join(name))
        .unwrap_or_else(|e| panic!("map {name}: {e}"))
        .map
}

/// The 14×10 map every small test runs on.
pub fn map14() -> Box<Map> {
    load_map("ypacarai_14x10")
}

/// What ArduPilot Rover (a boat frame, armed, in `mode`) sends about
/// itself at `lat`, `lon`: HEARTBEAT and GLOBAL_POSITION_INT, and with
/// `battery = (percent, seconds left)` BATTERY_STATUS and SYS_STATUS.
/// Written here from the MAVLink message definitions, apart from the
/// simulator's stand-in, so the autopilot logic is checked against them.
pub fn ardupilot(
    mode: u32,
    lat: f64,
    lon: f64,
    battery: Option<(i8, i32)>,
) -> Vec<mavlink::dialects::ardupilotmega::MavMessage> {
    use mavlink::dialects::ardupilotmega::{
        BATTERY_STATUS_DATA, GLOBAL_POSITION_INT_DATA, HEARTBEAT_DATA, MavAutopilot, MavMessage,
        MavModeFlag, MavState, MavType, SYS_STATUS_DATA,
    };
    let mut out = vec![
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: mode,
            mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }),
        MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            lat: (lat * 1e7).round() as i32,
            lon: (lon * 1e7).round() as i32,
            ..Default::default()
        }),
    ];
    if let Some((percent, seconds)) = battery {
        out.push(MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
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
