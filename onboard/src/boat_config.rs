//! `boat.toml`: everything `onboard run` needs, validated with errors that
//! name the key.

use std::path::{Path, PathBuf};

use protocol::{Cell, FleetKey};
use serde::{Deserialize, Serialize};

use crate::agent::Timing;
use crate::fleet::ViewConfig;
use crate::pilot::FallbackKind;

/// The file as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoatToml {
    pub boat_id: u8,
    pub fleet_size: u8,
    pub fleet_id: u8,
    /// 32 hex digits.
    pub fleet_key: String,
    /// This boot's epoch; `epoch_file` (if set) keeps it across reboots.
    #[serde(default = "one")]
    pub epoch: u16,
    #[serde(default)]
    pub epoch_file: Option<PathBuf>,
    /// A map folder or the name of one under `maps/`.
    pub map: String,
    /// The exported policy; absent: patrol on the fallback.
    #[serde(default)]
    pub model: Option<PathBuf>,
    /// `lawnmower` or `greedy`.
    #[serde(default = "lawnmower")]
    pub fallback: String,
    pub mission_steps: u32,
    /// The launch plan: one `[row, col]` per boat (optional).
    #[serde(default)]
    pub launch: Vec<[u8; 2]>,
    /// Join a mission under way (after a reboot) instead of starting at step 0.
    #[serde(default)]
    pub join: bool,
    pub timing: Timing,
    pub link: LinkToml,
}

fn one() -> u16 {
    1
}

fn lawnmower() -> String {
    "lawnmower".into()
}

/// How the boat reaches its radio, clock and sensors.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LinkToml {
    /// The simulator's hub over UDP: it is the radio, the clock and the
    /// position and battery source (`docs/fleet.md`, loopback missions).
    SimHub { hub: String },
}

/// A validated configuration.
#[derive(Debug, Clone)]
pub struct BoatConfig {
    pub raw: BoatToml,
    pub key: FleetKey,
    pub fallback: FallbackKind,
    pub timing: Timing,
    pub launch: heapless::Vec<Cell, { crate::capacity::MAX_BOATS }>,
    pub view: ViewConfig,
}

/// Reads and validates `path`; the error names the file and the key.
pub fn load(path: &Path) -> Result<BoatConfig, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// A TOML error as one sentence naming the key (`key: what, line N`).
fn named(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return message;
    };
    let line_no = text[..span.start.min(text.len())].matches('\n').count() + 1;
    let line = text.lines().nth(line_no - 1).unwrap_or("");
    match line.split_once('=') {
        Some((key, _)) if !key.trim().is_empty() => {
            format!("{}: {message} (line {line_no})", key.trim())
        }
        _ => format!("{message} (line {line_no}: {})", line.trim()),
    }
}

/// Validates the text of a `boat.toml`.
pub fn parse(text: &str) -> Result<BoatConfig, String> {
    let raw: BoatToml = toml::from_str(text).map_err(|e| named(text, &e))?;
    let bytes = hex::decode(&raw.fleet_key)
        .map_err(|_| format!("fleet_key: {:?} is not hex", raw.fleet_key))?;
    let key: [u8; 16] = bytes
        .try_into()
        .map_err(|_| "fleet_key: must be 16 bytes (32 hex digits)".to_string())?;
    if raw.fleet_size == 0 || usize::from(raw.fleet_size) > crate::capacity::MAX_BOATS {
        return Err(format!("fleet_size: {} is not in 1..=8", raw.fleet_size));
    }
    if raw.boat_id >= raw.fleet_size {
        return Err(format!(
            "boat_id: {} is not below fleet_size {}",
            raw.boat_id, raw.fleet_size
        ));
    }
    let fallback = match raw.fallback.as_str() {
        "lawnmower" => FallbackKind::LawnMower,
        "greedy" => FallbackKind::Greedy,
        other => return Err(format!("fallback: {other:?} is not lawnmower or greedy")),
    };
    if !raw.launch.is_empty() && raw.launch.len() != usize::from(raw.fleet_size) {
        return Err(format!(
            "launch: {} cells for a fleet of {}",
            raw.launch.len(),
            raw.fleet_size
        ));
    }
    let launch = raw
        .launch
        .iter()
        .map(|&[row, col]| Cell::new(row, col))
        .collect();
    let timing = raw.timing;
    if !timing.fits(usize::from(raw.fleet_size)) {
        return Err(
            "timing: the slots (slot_ms × fleet_size × (repeats + digests)) must end by deadline_ms, inside step_ms"
                .into(),
        );
    }
    if raw.mission_steps == 0 {
        return Err("mission_steps: must be at least 1".into());
    }
    Ok(BoatConfig {
        key: FleetKey(key),
        fallback,
        timing,
        launch,
        view: ViewConfig::default(),
        raw,
    })
}
