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
/// `battery = (percent, seconds left)` BATTERY_STATUS and SYS_STATUS (no
/// GPS_RAW_INT: the position alone).
pub fn ardupilot(
    mode: u32,
    lat: f64,
    lon: f64,
    battery: Option<(i8, i32)>,
) -> Vec<mavlink::dialects::ardupilotmega::MavMessage> {
    onboard::boat::autopilot::ardupilot::Report {
        gps: None,
        battery,
        ..onboard::boat::autopilot::ardupilot::Report::at(mode, lat, lon)
    }
    .messages()
}
