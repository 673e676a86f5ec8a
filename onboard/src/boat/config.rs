//! `boat.toml`: everything `onboard run` needs, validated with errors that
//! name the key. Callers see only the validated [`BoatConfig`]; the file's
//! form ([`BoatToml`]) is for writing configs (the simulator's missions).
//! Relative paths (`map`, `model`, `epoch_file`, `event_log`) are relative to the
//! folder of the `boat.toml` that names them.

use std::path::{Path, PathBuf};

use protocol::{Cell, FleetKey};
use serde::{Deserialize, Serialize};

use crate::boat::autopilot::{AutopilotSettings, ChargeSource};
use crate::boat::toml_input::{exactly_two, named, pairs};
use crate::no_heap::agent::Timing;
use crate::no_heap::capacity::MAX_BOATS;
use crate::no_heap::fleet::ViewConfig;
use crate::no_heap::pilot::FallbackKind;
use crate::no_heap::planner::{MAX_HORIZON, PlannerConfig};
use crate::no_heap::radio::RadioSettings;
use crate::no_heap::world::geo::GeoFrame;

/// The fleet key as written: 32 hex digits. Never printed (its `Debug`
/// is redacted, like [`FleetKey`]'s).
#[derive(Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(transparent)]
pub struct KeyHex(pub String);

impl std::fmt::Debug for KeyHex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("KeyHex(<redacted>)")
    }
}

/// The file as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoatToml {
    pub boat_id: u8,
    pub fleet_size: u8,
    pub fleet_id: u8,
    pub fleet_key: KeyHex,
    /// This boot's epoch; `epoch_file` (if set) keeps it across reboots.
    #[serde(default = "one")]
    pub epoch: u16,
    #[serde(default)]
    pub epoch_file: Option<PathBuf>,
    /// The event log (JSON lines, appended); absent: none is written.
    #[serde(default)]
    pub event_log: Option<PathBuf>,
    /// The map folder.
    pub map: PathBuf,
    /// The exported policy; absent: patrol on the fallback.
    #[serde(default)]
    pub model: Option<PathBuf>,
    /// `lawnmower` or `greedy`.
    #[serde(default = "lawnmower")]
    pub fallback: String,
    pub mission_steps: u32,
    /// The launch plan: one `[row, col]` per boat (optional).
    #[serde(default, deserialize_with = "pairs")]
    pub launch: Vec<[u8; 2]>,
    /// Join a mission under way (after a reboot) instead of starting at step 0.
    #[serde(default)]
    pub join: bool,
    pub timing: Timing,
    /// The radio (`onboard run` needs one; a simulator's boat process is
    /// given its simulator's instead).
    #[serde(default)]
    pub link: Option<LinkToml>,
    /// The autopilot (`onboard run` needs one; a simulator's boat process
    /// without one is given its simulator's position and battery).
    #[serde(default)]
    pub autopilot: Option<AutopilotToml>,
    /// Where the map lies on Earth, when `map.toml` has no `[geo]`.
    #[serde(default)]
    pub geo: Option<GeoToml>,
    /// The LoRa settings of a real radio (and of its duty-cycle governor).
    #[serde(default)]
    pub radio: Option<RadioToml>,
    /// The fleet planner (absent: the model or fallback decides alone).
    #[serde(default)]
    pub pilot: Option<PilotToml>,
    /// Water samples: where they are kept and when they are taken
    /// (absent: the boat takes none).
    #[serde(default)]
    pub samples: Option<SamplesToml>,
    /// The water-quality probes (absent: none fitted).
    #[serde(default)]
    pub probes: Option<ProbesToml>,
}

/// `[samples]`: the store and the sampling rhythm.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SamplesToml {
    /// The sample store (created if missing; kept across reboots).
    pub store_file: PathBuf,
    /// The store's bound, bytes (default 64 MiB).
    #[serde(default)]
    pub limit_bytes: Option<u64>,
    /// Ms between en-route readings (default 1000: what the circuits
    /// allow; a reading of five circuits takes 4.5 s, so it is the floor).
    #[serde(default)]
    pub en_route_interval_ms: Option<u64>,
    /// Ms the boat waits in a step's cell for the probes to settle before
    /// its station sample (default 60 000).
    #[serde(default)]
    pub dwell_ms: Option<u64>,
}

/// `[probes]`: the circuits on the boat's I2C bus.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProbesToml {
    /// `ezo`: Atlas Scientific EZO circuits over I2C.
    pub kind: String,
    /// The I2C bus device (default `/dev/i2c-1`, the Pi's header pins 3/5).
    #[serde(default)]
    pub bus: Option<PathBuf>,
    /// The circuits fitted, by parameter: `temp`, `ph`, `do`, `orp`, `ec`.
    pub fitted: Vec<String>,
    /// Addresses other than the circuits' defaults, by parameter.
    #[serde(default)]
    pub addresses: std::collections::BTreeMap<String, u8>,
}

/// `[samples]`, validated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SamplingSetup {
    pub store_file: PathBuf,
    pub limit_bytes: u64,
    pub en_route_interval_ms: u64,
    pub dwell_ms: u64,
}

/// `[probes]`, validated: the bus and its circuits.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProbesSetup {
    pub bus: PathBuf,
    pub circuits: Vec<crate::no_heap::water::ezo::Circuit>,
}

/// `[pilot]`: the fleet planner's budget.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PilotToml {
    /// Decide with the fleet planner (the model or fallback is its safety net).
    pub planner: bool,
    /// Candidate plans per decision: what decides, the same on every boat.
    #[serde(default)]
    pub iterations: Option<u32>,
    /// Steps looked ahead (1..=64).
    #[serde(default)]
    pub horizon: Option<u32>,
    /// The weight of the k-th step ahead is discount^k, in (0, 1].
    #[serde(default)]
    pub discount: Option<f32>,
    /// The wall-clock cap of one decision, ms: past it the warm start
    /// decides under the careful rule.
    #[serde(default)]
    pub wall_ms: Option<u64>,
    /// The mission's seed, the same on every boat (default: from fleet_id
    /// and timing.t0_ms).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// The planner as configured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSetup {
    pub config: PlannerConfig,
    pub wall_ms: u64,
    pub seed: u64,
}

/// The most iterations `[pilot]` accepts (minutes on a Raspberry Pi 4).
pub const MAX_PLANNER_ITERATIONS: u32 = 1_000_000;

fn one() -> u16 {
    1
}

fn lawnmower() -> String {
    "lawnmower".into()
}

/// How the boat reaches its radio. The clock of every link is the system
/// clock.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(
    tag = "kind",
    rename_all = "kebab-case",
    deny_unknown_fields,
    try_from = "LinkFields"
)]
pub enum LinkToml {
    /// Frames as UDP datagrams (a Wi-Fi or Ethernet bench fleet): sent to
    /// every address in `peers`, received on `bind`. The clock is the
    /// system clock.
    Udp { bind: String, peers: Vec<String> },
    /// A LoRa modem on a serial port (Ebyte E22 / RN2483 class in
    /// transparent mode), frames COBS-framed.
    UartModem { device: PathBuf, baud: u32 },
    /// An SX1262 on SPI (`/dev/spidevB.C`) with BUSY, DIO1 and RESET on
    /// lines of a GPIO chip (`/dev/gpiochipN`).
    Sx126x {
        spi: PathBuf,
        gpio_chip: PathBuf,
        busy_line: u32,
        dio1_line: u32,
        reset_line: u32,
    },
}

/// `[link]` as written: every key of every kind, each read with its own
/// line (so a wrong type names its key), then checked against `kind`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkFields {
    kind: String,
    bind: Option<String>,
    peers: Option<Vec<String>>,
    device: Option<PathBuf>,
    baud: Option<u32>,
    spi: Option<PathBuf>,
    gpio_chip: Option<PathBuf>,
    busy_line: Option<u32>,
    dio1_line: Option<u32>,
    reset_line: Option<u32>,
}

impl TryFrom<LinkFields> for LinkToml {
    type Error = String;

    fn try_from(f: LinkFields) -> Result<LinkToml, String> {
        let kind = f.kind.clone();
        let given: [(&str, bool); 9] = [
            ("bind", f.bind.is_some()),
            ("peers", f.peers.is_some()),
            ("device", f.device.is_some()),
            ("baud", f.baud.is_some()),
            ("spi", f.spi.is_some()),
            ("gpio_chip", f.gpio_chip.is_some()),
            ("busy_line", f.busy_line.is_some()),
            ("dio1_line", f.dio1_line.is_some()),
            ("reset_line", f.reset_line.is_some()),
        ];
        let keys: &[&str] = match kind.as_str() {
            "udp" => &["bind", "peers"],
            "uart-modem" => &["device", "baud"],
            "sx126x" => &["spi", "gpio_chip", "busy_line", "dio1_line", "reset_line"],
            other => {
                return Err(format!("kind: {other:?} is not udp, uart-modem or sx126x"));
            }
        };
        for (key, present) in given {
            if present && !keys.contains(&key) {
                return Err(format!(
                    "{key}: not a key of kind = {kind:?} (it takes {})",
                    keys.join(", ")
                ));
            }
        }
        let missing =
            |key: &str| format!("{key}: missing; kind = {kind:?} needs {}", keys.join(", "));
        Ok(match kind.as_str() {
            "udp" => LinkToml::Udp {
                bind: f.bind.ok_or_else(|| missing("bind"))?,
                peers: f.peers.ok_or_else(|| missing("peers"))?,
            },
            "uart-modem" => LinkToml::UartModem {
                device: f.device.ok_or_else(|| missing("device"))?,
                baud: f.baud.ok_or_else(|| missing("baud"))?,
            },
            _ => LinkToml::Sx126x {
                spi: f.spi.ok_or_else(|| missing("spi"))?,
                gpio_chip: f.gpio_chip.ok_or_else(|| missing("gpio_chip"))?,
                busy_line: f.busy_line.ok_or_else(|| missing("busy_line"))?,
                dio1_line: f.dio1_line.ok_or_else(|| missing("dio1_line"))?,
                reset_line: f.reset_line.ok_or_else(|| missing("reset_line"))?,
            },
        })
    }
}

/// `[autopilot]`: MAVLink 2 to ArduPilot.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AutopilotToml {
    /// `udpin:ADDR:PORT`, `udpout:ADDR:PORT` or `serial:DEVICE:BAUD`.
    pub endpoint: String,
    #[serde(default)]
    pub system_id: Option<u8>,
    #[serde(default)]
    pub target_system: Option<u8>,
    #[serde(default)]
    pub guided_mode: Option<u32>,
    #[serde(default)]
    pub lost_after_ms: Option<u64>,
    #[serde(default)]
    pub border_band_m: Option<f64>,
    #[serde(default)]
    pub full_battery_steps: Option<u32>,
    #[serde(default)]
    pub confirm_within_ms: Option<u64>,
    /// The charge from the pack voltage instead of the autopilot's
    /// percentage: cells in series, and a cell's voltage at 0 % and 100 %.
    #[serde(default)]
    pub battery_cells: Option<u8>,
    #[serde(default)]
    pub cell_empty_v: Option<f64>,
    #[serde(default)]
    pub cell_full_v: Option<f64>,
}

/// `[autopilot]`'s battery keys: the pack voltage when `battery_cells` is
/// given (with both cell voltages), else the autopilot's percentage.
fn charge_source(a: &AutopilotToml) -> Result<ChargeSource, String> {
    let Some(cells) = a.battery_cells else {
        if a.cell_empty_v.is_some() || a.cell_full_v.is_some() {
            return Err("autopilot.battery_cells: cell_empty_v and cell_full_v need the number of cells in series".into());
        }
        return Ok(ChargeSource::Autopilot);
    };
    if !(1..=14).contains(&cells) {
        return Err(format!(
            "autopilot.battery_cells: {cells} is not 1 to 14 cells in series"
        ));
    }
    let volts = |key: &str, v: Option<f64>| -> Result<u16, String> {
        let v = v.ok_or_else(|| {
            format!("autopilot.{key}: missing (a cell's voltage, with battery_cells)")
        })?;
        if !(v.is_finite() && v > 0.0 && v <= 5.0) {
            return Err(format!(
                "autopilot.{key}: {v} is not a cell voltage (0 to 5 V)"
            ));
        }
        Ok((v * 1000.0).round() as u16)
    };
    let empty_mv = volts("cell_empty_v", a.cell_empty_v)?;
    let full_mv = volts("cell_full_v", a.cell_full_v)?;
    if empty_mv >= full_mv {
        return Err("autopilot.cell_full_v: must be above cell_empty_v".into());
    }
    Ok(ChargeSource::Voltage {
        cells,
        empty_mv,
        full_mv,
    })
}

/// `[geo]`: the latitude/longitude of the north-west corner of cell (0, 0)
/// and the bearing of the grid's rows (as in `map.toml`).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeoToml {
    #[serde(deserialize_with = "exactly_two")]
    pub origin: [f64; 2],
    #[serde(default)]
    pub rotation_deg: f64,
}

/// `[radio]`: what the radio is set to.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RadioToml {
    pub frequency_hz: u32,
    pub spreading_factor: u8,
    #[serde(default = "bw125")]
    pub bandwidth_hz: u32,
    /// 4/(4 + coding_rate).
    #[serde(default = "cr1")]
    pub coding_rate: u8,
    pub power_dbm: i8,
    #[serde(default = "preamble8")]
    pub preamble_symbols: u16,
    /// The TCXO supply on DIO3 in millivolts (SX126x modules with one).
    #[serde(default)]
    pub tcxo_mv: Option<u16>,
    /// The regional duty-cycle limit in percent (EU868 g1: 1).
    #[serde(default = "one_percent")]
    pub duty_cycle_percent: f64,
}

fn bw125() -> u32 {
    125_000
}
fn cr1() -> u8 {
    1
}
fn preamble8() -> u16 {
    8
}
fn one_percent() -> f64 {
    1.0
}

/// Where the autopilot is and how to talk to it, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct AutopilotLink {
    pub endpoint: String,
    pub settings: AutopilotSettings,
}

/// A validated configuration: every value checked, every path resolved.
#[derive(Debug, Clone)]
pub struct BoatConfig {
    pub boat_id: u8,
    pub fleet_size: u8,
    pub fleet_id: u8,
    pub key: FleetKey,
    /// The configured epoch (the floor of this boot's, with `epoch_file`).
    pub epoch: u16,
    pub epoch_file: Option<PathBuf>,
    /// The event log to append to, when configured.
    pub event_log: Option<PathBuf>,
    pub map: PathBuf,
    /// The exported policy; `None`: patrol on the fallback.
    pub model: Option<PathBuf>,
    pub fallback: FallbackKind,
    pub mission_steps: u32,
    /// One cell per boat, or empty (no launch plan).
    pub launch: heapless::Vec<Cell, MAX_BOATS>,
    /// Join a mission under way instead of starting at step 0.
    pub join: bool,
    pub timing: Timing,
    /// The radio; `None` only in a simulator's boat process.
    pub link: Option<LinkToml>,
    pub view: ViewConfig,
    /// The autopilot, when there is one.
    pub autopilot: Option<AutopilotLink>,
    /// `[geo]` of `boat.toml`, checked (see [`geo_frame`]).
    geo: Option<GeoToml>,
    /// The radio's settings, validated (real radio links).
    pub radio: Option<RadioSettings>,
    /// The fleet planner, when `[pilot] planner = true`.
    pub planner: Option<PlannerSetup>,
    /// Water samples, when `[samples]` is there.
    pub samples: Option<SamplingSetup>,
    /// The probes, when `[probes]` is there.
    pub probes: Option<ProbesSetup>,
}

/// Why a `boat.toml` was refused, in one line: the file (when it was read
/// from one), the key, and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ConfigError {
    pub file: Option<PathBuf>,
    /// The key (`timing.step_ms`, `link.baud`, a table such as `timing`);
    /// empty when the matter is the file itself (unreadable, not TOML).
    pub key: String,
    /// What was wrong, and what was expected.
    pub expected: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}: ", file.display())?;
        }
        if self.key.is_empty() {
            f.write_str(&self.expected)
        } else {
            write!(f, "{}: {}", self.key, self.expected)
        }
    }
}

impl ConfigError {
    /// A refusal as the checks below word it, `key: what was expected`
    /// (every one starts with its key; a sentence without one is about
    /// the whole file).
    fn from_message(message: String) -> ConfigError {
        let keyed = message.split_once(": ").filter(|(key, _)| {
            !key.is_empty()
                && key
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'.')
        });
        match keyed {
            Some((key, expected)) => ConfigError {
                file: None,
                key: key.to_string(),
                expected: expected.to_string(),
            },
            None => ConfigError {
                file: None,
                key: String::new(),
                expected: message,
            },
        }
    }

    fn in_file(self, path: &Path) -> ConfigError {
        ConfigError {
            file: Some(path.to_path_buf()),
            ..self
        }
    }
}

/// Reads and validates `path`; the error names the file and the key.
pub fn load(path: &Path) -> Result<BoatConfig, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: Some(path.to_path_buf()),
        key: String::new(),
        expected: format!("cannot read it: {e}"),
    })?;
    let base = path.parent().unwrap_or(Path::new(""));
    parse(&text, base).map_err(|e| e.in_file(path))
}

/// Validates the text of a `boat.toml` whose relative paths are relative
/// to `base` (its folder).
pub fn parse(text: &str, base: &Path) -> Result<BoatConfig, ConfigError> {
    let raw: BoatToml =
        toml::from_str(text).map_err(|e| ConfigError::from_message(named(text, &e)))?;
    validate(raw, base)
}

/// Validates a `boat.toml` already read into its file form (a simulator's
/// boats are built from the same form they would write), relative paths
/// being relative to `base`.
pub fn validate(raw: BoatToml, base: &Path) -> Result<BoatConfig, ConfigError> {
    checked(raw, base).map_err(ConfigError::from_message)
}

fn checked(raw: BoatToml, base: &Path) -> Result<BoatConfig, String> {
    // The key is never echoed, even when it is malformed.
    let bytes =
        hex::decode(&raw.fleet_key.0).map_err(|_| "fleet_key: not hex digits".to_string())?;
    let key: [u8; 16] = bytes
        .try_into()
        .map_err(|_| "fleet_key: must be 16 bytes (32 hex digits)".to_string())?;
    if raw.fleet_size == 0 || usize::from(raw.fleet_size) > MAX_BOATS {
        return Err(format!("fleet_size: {} is not in 1..=8", raw.fleet_size));
    }
    if raw.boat_id >= raw.fleet_size {
        return Err(format!(
            "boat_id: {} is not below fleet_size {}",
            raw.boat_id, raw.fleet_size
        ));
    }
    let fallback = FallbackKind::from_name(&raw.fallback)
        .ok_or_else(|| format!("fallback: {:?} is not lawnmower or greedy", raw.fallback))?;
    if !raw.launch.is_empty() && raw.launch.len() != usize::from(raw.fleet_size) {
        return Err(format!(
            "launch: {} cells for a fleet of {}",
            raw.launch.len(),
            raw.fleet_size
        ));
    }
    let mut launch: heapless::Vec<Cell, MAX_BOATS> = heapless::Vec::new();
    for (boat, &[row, col]) in raw.launch.iter().enumerate() {
        let cell = Cell::new(row, col);
        if let Some(other) = launch.iter().position(|&c| c == cell) {
            return Err(format!(
                "launch: boats {other} and {boat} both launch at [{row}, {col}]"
            ));
        }
        // At most fleet_size ≤ MAX_BOATS entries: checked above.
        let _ = launch.push(cell);
    }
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
    // The mission's end must be a time: a step_ms so long that it is not
    // would make the boat wait for a step that never comes.
    if u64::from(raw.mission_steps)
        .checked_mul(timing.step_ms)
        .and_then(|d| d.checked_add(timing.t0_ms))
        .is_none()
    {
        return Err(format!(
            "timing.step_ms: {} ms × {} steps from t0_ms {} ends past the last representable millisecond; a step is minutes, not aeons",
            timing.step_ms, raw.mission_steps, timing.t0_ms
        ));
    }
    let autopilot = raw.autopilot.as_ref().map(|a| {
        let d = AutopilotSettings::default();
        Ok::<_, String>(AutopilotLink {
            endpoint: a.endpoint.clone(),
            settings: AutopilotSettings {
                system_id: a.system_id.unwrap_or(d.system_id),
                target_system: a.target_system,
                guided_mode: a.guided_mode.unwrap_or(d.guided_mode),
                lost_after_ms: a.lost_after_ms.unwrap_or(d.lost_after_ms),
                border_band_m: a.border_band_m.unwrap_or(d.border_band_m),
                full_battery_steps: a.full_battery_steps.unwrap_or(d.full_battery_steps),
                step_ms: timing.step_ms,
                confirm_within_ms: a.confirm_within_ms.unwrap_or(d.confirm_within_ms),
                charge: charge_source(a)?,
                ..d
            },
        })
    });
    let autopilot = autopilot.transpose()?;
    if let Some(AutopilotLink { settings: a, .. }) = &autopilot {
        if a.lost_after_ms == 0 {
            return Err("autopilot.lost_after_ms: must be above 0".into());
        }
        if !(a.border_band_m.is_finite() && a.border_band_m >= 0.0) {
            return Err("autopilot.border_band_m: must be a distance ≥ 0".into());
        }
        if a.full_battery_steps == 0 {
            return Err("autopilot.full_battery_steps: must be at least 1".into());
        }
    }
    if let Some(LinkToml::UartModem { baud: 0, .. }) = raw.link {
        return Err("link.baud: must be above 0 (the modem's serial speed, e.g. 9600)".into());
    }
    let real_radio = matches!(
        raw.link,
        Some(LinkToml::UartModem { .. } | LinkToml::Sx126x { .. })
    );
    let radio = match (&raw.radio, real_radio) {
        (Some(r), _) => Some(radio_settings(r)?),
        (None, true) => {
            return Err("radio: a uart-modem or sx126x link needs a [radio] table (frequency_hz, spreading_factor, power_dbm)".into());
        }
        (None, false) => None,
    };
    let real_link = raw.link.is_some();
    if real_link && timing.t0_ms == 0 {
        return Err(
            "timing.t0_ms: a boat on a real link needs the mission's start (Unix milliseconds, the same on every boat)"
                .into(),
        );
    }
    if real_link && autopilot.is_none() {
        return Err(
            "autopilot: a boat on a real link needs its autopilot (an [autopilot] table with endpoint)"
                .into(),
        );
    }
    if let Some(g) = &raw.geo {
        // The cell size comes from the map; any positive one checks the rest.
        if GeoFrame::new(g.origin[0], g.origin[1], g.rotation_deg, 1.0).is_none() {
            return Err(format!(
                "geo: origin {:?} / rotation_deg {} is not a valid position and bearing",
                g.origin, g.rotation_deg
            ));
        }
    }
    if raw.map.as_os_str().is_empty() {
        return Err("map: empty; name the map folder".into());
    }
    let planner = match &raw.pilot {
        Some(p) if p.planner => Some(planner_setup(p, &timing, raw.fleet_id)?),
        _ => None,
    };
    let resolve = |p: &Path| base.join(p);
    let samples = raw
        .samples
        .as_ref()
        .map(|s| sampling_setup(s, &timing, resolve))
        .transpose()?;
    let probes = raw.probes.as_ref().map(probes_setup).transpose()?;
    if probes.is_some() && samples.is_none() {
        return Err("probes: the probes need a [samples] table with store_file (where their samples are kept)".into());
    }
    Ok(BoatConfig {
        boat_id: raw.boat_id,
        fleet_size: raw.fleet_size,
        fleet_id: raw.fleet_id,
        key: FleetKey(key),
        epoch: raw.epoch,
        epoch_file: raw.epoch_file.as_deref().map(resolve),
        event_log: raw.event_log.as_deref().map(resolve),
        map: resolve(&raw.map),
        model: raw.model.as_deref().map(resolve),
        fallback,
        mission_steps: raw.mission_steps,
        launch,
        join: raw.join,
        timing,
        link: raw.link,
        view: ViewConfig::default(),
        autopilot,
        geo: raw.geo,
        radio,
        planner,
        samples,
        probes,
    })
}

fn sampling_setup(
    s: &SamplesToml,
    timing: &Timing,
    resolve: impl Fn(&Path) -> PathBuf,
) -> Result<SamplingSetup, String> {
    if s.store_file.as_os_str().is_empty() {
        return Err("samples.store_file: empty; name the sample store's file".into());
    }
    let limit_bytes = s
        .limit_bytes
        .unwrap_or(crate::boat::store::DEFAULT_LIMIT_BYTES);
    let smallest = 100 * crate::boat::store::SAMPLE_RECORD_LEN as u64;
    if limit_bytes < smallest {
        return Err(format!(
            "samples.limit_bytes: {limit_bytes} is below {smallest} (a hundred samples)"
        ));
    }
    let en_route_interval_ms = s.en_route_interval_ms.unwrap_or(1000);
    if en_route_interval_ms == 0 {
        return Err(
            "samples.en_route_interval_ms: must be above 0 (1000: a reading a second)".into(),
        );
    }
    let dwell_ms = s.dwell_ms.unwrap_or(60_000);
    if dwell_ms >= timing.step_ms {
        return Err(format!(
            "samples.dwell_ms: {dwell_ms} is not shorter than timing.step_ms {}: no station sample could be taken",
            timing.step_ms
        ));
    }
    Ok(SamplingSetup {
        store_file: resolve(&s.store_file),
        limit_bytes,
        en_route_interval_ms,
        dwell_ms,
    })
}

fn probes_setup(p: &ProbesToml) -> Result<ProbesSetup, String> {
    use crate::no_heap::water::Parameter;
    use crate::no_heap::water::ezo::Circuit;
    if p.kind != "ezo" {
        return Err(format!(
            "probes.kind: {:?} is not ezo (Atlas Scientific EZO circuits over I2C)",
            p.kind
        ));
    }
    let mut circuits: Vec<Circuit> = Vec::new();
    for name in &p.fitted {
        let parameter = Parameter::from_name(name)
            .ok_or_else(|| format!("probes.fitted: {name:?} is not temp, ph, do, orp or ec"))?;
        if circuits.iter().any(|c| c.parameter == parameter) {
            return Err(format!("probes.fitted: {name:?} twice"));
        }
        circuits.push(Circuit::new(parameter));
    }
    if circuits.is_empty() {
        return Err(
            "probes.fitted: empty; name the circuits fitted (temp, ph, do, orp, ec)".into(),
        );
    }
    for (name, &address) in &p.addresses {
        let parameter = Parameter::from_name(name)
            .ok_or_else(|| format!("probes.addresses: {name:?} is not temp, ph, do, orp or ec"))?;
        if !(0x08..=0x77).contains(&address) {
            return Err(format!(
                "probes.addresses.{name}: {address} is not a 7-bit I2C address in 8..=119"
            ));
        }
        let c = circuits
            .iter_mut()
            .find(|c| c.parameter == parameter)
            .ok_or_else(|| format!("probes.addresses.{name}: no such circuit in probes.fitted"))?;
        *c = c.at(address);
    }
    for (i, a) in circuits.iter().enumerate() {
        if let Some(b) = circuits[..i].iter().find(|b| b.address == a.address) {
            return Err(format!(
                "probes.addresses: {} and {} both at {:#04x}",
                b.parameter.name(),
                a.parameter.name(),
                a.address
            ));
        }
    }
    Ok(ProbesSetup {
        bus: p.bus.clone().unwrap_or_else(|| PathBuf::from("/dev/i2c-1")),
        circuits,
    })
}

/// The map's place on Earth: `boat.toml`'s `[geo]` or `map.toml`'s; both
/// present must agree.
pub fn geo_frame(
    cfg: &BoatConfig,
    map_geo: Option<GeoFrame>,
    cell_size_m: f64,
) -> Result<Option<GeoFrame>, ConfigError> {
    geo_checked(cfg, map_geo, cell_size_m).map_err(ConfigError::from_message)
}

fn geo_checked(
    cfg: &BoatConfig,
    map_geo: Option<GeoFrame>,
    cell_size_m: f64,
) -> Result<Option<GeoFrame>, String> {
    let ours = match &cfg.geo {
        None => None,
        Some(g) => Some(
            GeoFrame::new(g.origin[0], g.origin[1], g.rotation_deg, cell_size_m)
                .ok_or_else(|| format!("geo: origin {:?} is not valid", g.origin))?,
        ),
    };
    match (ours, map_geo) {
        (Some(a), Some(b)) if a != b => Err(format!(
            "geo: boat.toml puts the map at {:?} (rotation {}°), map.toml at {:?} (rotation {}°); keep one",
            [a.origin_lat, a.origin_lon],
            a.rotation_deg,
            [b.origin_lat, b.origin_lon],
            b.rotation_deg
        )),
        (a, b) => Ok(a.or(b)),
    }
}

/// `[radio]` validated; the error names the key.
fn radio_settings(r: &RadioToml) -> Result<RadioSettings, String> {
    let lora = protocol::lora::LoraParams {
        spreading_factor: r.spreading_factor,
        bandwidth_hz: r.bandwidth_hz,
        coding_rate: r.coding_rate,
        preamble_symbols: r.preamble_symbols,
        explicit_header: true,
        crc: true,
    };
    RadioSettings::new(
        r.frequency_hz,
        lora,
        r.power_dbm,
        r.tcxo_mv,
        r.duty_cycle_percent,
    )
    .map_err(|e| format!("radio.{e}"))
}

fn planner_setup(p: &PilotToml, timing: &Timing, fleet_id: u8) -> Result<PlannerSetup, String> {
    let d = PlannerConfig::default();
    let iterations = p.iterations.unwrap_or(d.iterations);
    if !(1..=MAX_PLANNER_ITERATIONS).contains(&iterations) {
        return Err(format!(
            "pilot.iterations: {iterations} is not in 1..={MAX_PLANNER_ITERATIONS}"
        ));
    }
    let horizon = p.horizon.unwrap_or(d.horizon);
    if !(1..=MAX_HORIZON as u32).contains(&horizon) {
        return Err(format!(
            "pilot.horizon: {horizon} is not in 1..={MAX_HORIZON} steps"
        ));
    }
    let discount = p.discount.unwrap_or(d.discount);
    if !(discount > 0.0 && discount <= 1.0) {
        return Err(format!("pilot.discount: {discount} is not in (0, 1]"));
    }
    // The decision is taken at the deadline and must be commanded before
    // the step ends.
    let window = timing.step_ms.saturating_sub(timing.deadline_ms);
    let wall_ms = p.wall_ms.unwrap_or(window / 2);
    if wall_ms == 0 || wall_ms >= window {
        return Err(format!(
            "pilot.wall_ms: {wall_ms} must be above 0 and below the {window} ms between timing.deadline_ms and the step's end"
        ));
    }
    let seed = p.seed.unwrap_or((u64::from(fleet_id) << 56) ^ timing.t0_ms);
    Ok(PlannerSetup {
        config: PlannerConfig {
            iterations,
            horizon,
            discount,
            ..d
        },
        wall_ms,
        seed,
    })
}
