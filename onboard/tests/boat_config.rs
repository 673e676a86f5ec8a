//! `boat.toml`: a good file loads; each broken key gets an error naming it,
//! and `onboard run` refuses it with exit code 2 before doing anything.

mod common;

use std::path::Path;

use onboard::boat::config::{BoatConfig, BoatToml};

const GOOD: &str = r#"
boat_id = 1
fleet_size = 3
fleet_id = 42
fleet_key = "000102030405060708090a0b0c0d0e0f"
map = "ypacarai_14x10"
model = "models/ddql_n3.onnx"
mission_steps = 30
launch = [[1, 4], [6, 1], [5, 6]]

[timing]
t0_ms = 1798761600000
step_ms = 900000
slot_ms = 3000
repeats = 3
deadline_ms = 90000

[link]
kind = "udp"
bind = "127.0.0.1:40000"
peers = ["127.0.0.1:40001"]

[autopilot]
endpoint = "udpin:127.0.0.1:14550"
"#;

#[test]
fn a_good_config_loads() {
    let c = parse(GOOD).unwrap();
    assert_eq!(c.boat_id, 1);
    assert_eq!(c.key.0[15], 0x0f);
    assert_eq!(c.launch.len(), 3);
    assert_eq!(c.epoch, 1);
    // Relative paths are the config folder's, never the build machine's.
    assert_eq!(c.map, Path::new("/etc/lakepatrol/ypacarai_14x10"));
    assert_eq!(
        c.model.as_deref(),
        Some(Path::new("/etc/lakepatrol/models/ddql_n3.onnx"))
    );
}

#[test]
fn the_fleet_key_is_never_printed() {
    let hex = "000102030405060708090a0b0c0d0e0f";
    let c = parse(GOOD).unwrap();
    assert!(!format!("{c:?}").contains(hex), "{c:?}");
    let file: BoatToml = toml::from_str(GOOD).unwrap();
    assert!(!format!("{file:?}").contains(hex), "{file:?}");
    // Nor a malformed one, in the error that names it.
    let bad = "0001020304050607zz090a0b0c0d0e0f";
    let e = parse(&GOOD.replacen(hex, bad, 1)).unwrap_err();
    assert!(e.starts_with("fleet_key") && !e.contains(bad), "{e}");
}

#[test]
fn an_empty_map_is_refused_not_resolved() {
    let e = parse(&GOOD.replacen("map = \"ypacarai_14x10\"", "map = \"\"", 1)).unwrap_err();
    assert!(e.starts_with("map:"), "{e}");
}

#[test]
fn each_broken_key_is_named() {
    let cases = [
        ("boat_id = 1", "boat_id = 3", "boat_id"),
        ("fleet_size = 3", "fleet_size = 9", "fleet_size"),
        (
            "fleet_key = \"000102030405060708090a0b0c0d0e0f\"",
            "fleet_key = \"0001\"",
            "fleet_key",
        ),
        (
            "fleet_key = \"000102030405060708090a0b0c0d0e0f\"",
            "fleet_key = \"zz\"",
            "fleet_key",
        ),
        ("mission_steps = 30", "mission_steps = 0", "mission_steps"),
        (
            "launch = [[1, 4], [6, 1], [5, 6]]",
            "launch = [[1, 4]]",
            "launch",
        ),
        ("slot_ms = 3000", "slot_ms = 40000", "timing"),
        (
            "kind = \"udp\"",
            "kind = \"carrier-pigeon\"",
            "carrier-pigeon",
        ),
        (
            "mission_steps = 30",
            "mission_steps = 30\nmision = 1",
            "mision",
        ),
        ("boat_id = 1", "boat_id = \"one\"", "boat_id"),
    ];
    for (from, to, key) in cases {
        let text = GOOD.replacen(from, to, 1);
        assert_ne!(text, GOOD);
        let e = parse(&text).unwrap_err();
        assert!(e.contains(key), "{to:?}: {e}");
    }
    let e = parse(&GOOD.replacen(
        "model = \"models/ddql_n3.onnx\"\n",
        "fallback = \"pray\"\n",
        1,
    ))
    .unwrap_err();
    assert!(e.contains("fallback"), "{e}");
}

#[test]
fn hostile_values_are_refused_by_their_full_key_never_truncated_or_overflowed() {
    let cases = [
        // Extra numbers are refused, not cut off.
        (
            "launch = [[1, 4], [6, 1], [5, 6]]",
            "launch = [[1, 4, 5], [6, 1], [5, 6]]",
            "launch: entry 0: expected [row, col], got 3",
        ),
        (
            "launch = [[1, 4], [6, 1], [5, 6]]",
            "launch = [[1, 4], [1, 4], [5, 6]]",
            "launch: boats 0 and 1 both launch at [1, 4]",
        ),
        (
            "[link]",
            "[geo]\norigin = [-25.25, -57.39, 3.0]\n\n[link]",
            "geo.origin: expected 2 numbers, got 3",
        ),
        // Sizes whose arithmetic would overflow.
        ("repeats = 3", "repeats = 4294967295", "timing:"),
        (
            "slot_ms = 3000",
            "slot_ms = 18446744073709551615",
            "timing:",
        ),
        (
            "step_ms = 900000",
            "step_ms = -1",
            "timing.step_ms: invalid value",
        ),
        // A missing key is named, not the key of the line the table starts on.
        ("fleet_size = 3\n", "", "fleet_size: missing"),
        ("step_ms = 900000\n", "", "timing.step_ms: missing"),
        // Keys inside [link] are named with their table.
        (
            "kind = \"udp\"\nbind = \"127.0.0.1:40000\"\npeers = [\"127.0.0.1:40001\"]",
            "kind = \"uart-modem\"\ndevice = \"/dev/ttyS0\"\nbaud = \"fast\"",
            "link.baud: invalid type",
        ),
        (
            "kind = \"udp\"\nbind = \"127.0.0.1:40000\"\npeers = [\"127.0.0.1:40001\"]",
            "kind = \"uart-modem\"\ndevice = \"/dev/ttyS0\"\nbaud = 0",
            "link.baud: must be above 0",
        ),
        (
            "kind = \"udp\"\nbind = \"127.0.0.1:40000\"\npeers = [\"127.0.0.1:40001\"]",
            "kind = \"uart-modem\"\ndevice = \"/dev/ttyS0\"",
            "link.baud: missing",
        ),
        (
            "peers = [\"127.0.0.1:40001\"]",
            "peers = [\"127.0.0.1:40001\"]\nbaud = 9600",
            "link.baud: not a key of kind = \"udp\"",
        ),
        // The deployed schema has no simulator link: the simulator's hub
        // is its own boat process's, never a boat's.
        (
            "kind = \"udp\"",
            "kind = \"sim-hub\"",
            "link.kind: \"sim-hub\" is not udp, uart-modem or sx126x",
        ),
        // A mission whose end is past the last millisecond would wait
        // forever for its first step's end.
        (
            "step_ms = 900000",
            "step_ms = 9223372036854775807",
            "timing.step_ms: 9223372036854775807 ms × 30 steps",
        ),
    ];
    for (from, to, start) in cases {
        let text = GOOD.replacen(from, to, 1);
        assert_ne!(text, GOOD, "{from}");
        let e = parse(&text).unwrap_err();
        assert!(e.starts_with(start), "{to:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

/// The config's relative paths resolve under a boat's config folder.
fn parse(text: &str) -> Result<BoatConfig, String> {
    onboard::boat::config::parse(text, Path::new("/etc/lakepatrol")).map_err(|e| e.to_string())
}

/// `onboard run` on `text` (its map the repository's 14×10): its exit
/// code and stderr.
fn run_onboard(name: &str, text: &str) -> (Option<i32>, String) {
    run_onboard_with(name, text, None)
}

/// [`run_onboard`] with `RUST_LOG` set (or removed).
fn run_onboard_with(name: &str, text: &str, rust_log: Option<&str>) -> (Option<i32>, String) {
    let dir =
        std::env::temp_dir().join(format!("lakepatrol-boatcfg-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("boat.toml");
    let map = common::maps_dir().join("ypacarai_14x10");
    let text = text.replace(
        "map = \"ypacarai_14x10\"",
        &format!("map = {:?}", map.display().to_string()),
    );
    std::fs::write(&path, text).unwrap();
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_onboard"));
    command
        .args(["run", "--config", path.to_str().unwrap()])
        .env_remove("JOURNAL_STREAM")
        .env_remove("RUST_LOG");
    if let Some(filter) = rust_log {
        command.env("RUST_LOG", filter);
    }
    let out = command.output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn onboard_run_refuses_a_broken_config_with_one_sentence() {
    let (code, err) = run_onboard(
        "size",
        &GOOD.replacen("fleet_size = 3", "fleet_size = 0", 1),
    );
    assert_eq!(code, Some(2));
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("fleet_size"), "{err}");
    // On a terminal: the time (UTC, RFC 3339) and the level lead the line.
    let (date, rest) = err.split_once('T').unwrap();
    assert_eq!(date.len(), 10, "{err}");
    assert!(rest.contains("Z ERROR onboard: "), "{err}");
}

#[test]
fn rust_log_filters_what_onboard_run_says() {
    let broken = GOOD.replacen("fleet_size = 3", "fleet_size = 0", 1);
    // The error is at level error: a filter of warn keeps it, off drops it.
    let (code, err) = run_onboard_with("log-warn", &broken, Some("warn"));
    assert_eq!((code, err.lines().count()), (Some(2), 1), "{err}");
    let (code, err) = run_onboard_with("log-off", &broken, Some("off"));
    assert_eq!((code, err.as_str()), (Some(2), ""), "{err}");
}

/// A boat on a real SX1262 with its autopilot on MAVLink.
const REAL: &str = r#"
boat_id = 0
fleet_size = 3
fleet_id = 42
fleet_key = "000102030405060708090a0b0c0d0e0f"
map = "ypacarai_14x10"
mission_steps = 30

[timing]
t0_ms = 1796000000000
step_ms = 900000
slot_ms = 3000
repeats = 3
deadline_ms = 90000

[link]
kind = "sx126x"
spi = "/dev/spidev0.0"
gpio_chip = "/dev/gpiochip0"
busy_line = 20
dio1_line = 16
reset_line = 18

[radio]
frequency_hz = 868100000
spreading_factor = 9
power_dbm = 14

[autopilot]
endpoint = "udpin:127.0.0.1:0"

[geo]
origin = [-25.25, -57.39]
"#;

#[test]
fn a_real_boat_config_loads_with_its_radio_and_autopilot() {
    let c = parse(REAL).unwrap();
    let radio = c.radio.unwrap();
    assert_eq!(radio.frequency_hz, 868_100_000);
    assert_eq!(radio.lora.spreading_factor, 9);
    assert_eq!(radio.lora.bandwidth_hz, 125_000);
    // 1 % of an hour.
    assert_eq!(radio.duty_budget_us_per_hour, 36_000_000);
    let ap = c.autopilot.unwrap().settings;
    assert_eq!(ap.guided_mode, onboard::boat::autopilot::ROVER_GUIDED);
    assert_eq!(ap.step_ms, 900_000);
    assert_eq!(ap.charge, onboard::boat::autopilot::ChargeSource::Autopilot);
    // The pack voltage instead, and the echo check turned off.
    let text = REAL.replacen(
        "endpoint = \"udpin:127.0.0.1:0\"",
        "endpoint = \"udpin:127.0.0.1:0\"\nbattery_cells = 4\ncell_empty_v = 3.3\ncell_full_v = 4.15\nconfirm_within_ms = 0",
        1,
    );
    let ap = parse(&text).unwrap().autopilot.unwrap().settings;
    assert_eq!(
        ap.charge,
        onboard::boat::autopilot::ChargeSource::Voltage {
            cells: 4,
            empty_mv: 3_300,
            full_mv: 4_150
        }
    );
    assert_eq!(ap.confirm_within_ms, 0);
}

#[test]
fn broken_radio_autopilot_and_geo_keys_are_named() {
    let cases = [
        (
            "spreading_factor = 9",
            "spreading_factor = 14",
            "radio.spreading_factor",
        ),
        (
            "frequency_hz = 868100000",
            "frequency_hz = 2400000000",
            "radio.frequency_hz",
        ),
        ("power_dbm = 14", "power_dbm = 40", "radio.power_dbm"),
        (
            "power_dbm = 14",
            "power_dbm = 14\nduty_cycle_percent = 0",
            "radio.duty_cycle_percent",
        ),
        (
            "endpoint = \"udpin:127.0.0.1:0\"",
            "endpoint = \"udpin:127.0.0.1:0\"\nlost_after_ms = 0",
            "autopilot.lost_after_ms",
        ),
        (
            "origin = [-25.25, -57.39]",
            "origin = [-95.0, -57.39]",
            "geo",
        ),
        (
            "endpoint = \"udpin:127.0.0.1:0\"",
            "endpoint = \"udpin:127.0.0.1:0\"\ncell_empty_v = 3.3",
            "autopilot.battery_cells",
        ),
        (
            "endpoint = \"udpin:127.0.0.1:0\"",
            "endpoint = \"udpin:127.0.0.1:0\"\nbattery_cells = 0\ncell_empty_v = 3.3\ncell_full_v = 4.1",
            "autopilot.battery_cells",
        ),
        (
            "endpoint = \"udpin:127.0.0.1:0\"",
            "endpoint = \"udpin:127.0.0.1:0\"\nbattery_cells = 4\ncell_full_v = 4.1",
            "autopilot.cell_empty_v",
        ),
        (
            "endpoint = \"udpin:127.0.0.1:0\"",
            "endpoint = \"udpin:127.0.0.1:0\"\nbattery_cells = 4\ncell_empty_v = 4.1\ncell_full_v = 3.3",
            "autopilot.cell_full_v",
        ),
        (
            "endpoint = \"udpin:127.0.0.1:0\"",
            "endpoint = \"udpin:127.0.0.1:0\"\nbattery_cells = 4\ncell_empty_v = 3.3\ncell_full_v = nan",
            "autopilot.cell_full_v",
        ),
        ("busy_line = 20", "busy_lines = 20", "busy_lines"),
        ("t0_ms = 1796000000000", "t0_ms = 0", "timing.t0_ms"),
    ];
    for (from, to, key) in cases {
        let text = REAL.replacen(from, to, 1);
        assert_ne!(text, REAL);
        let e = parse(&text).unwrap_err();
        assert!(e.contains(key), "{to:?}: {e}");
    }
    // A real radio without [radio], a real link without an autopilot.
    let no_radio = REAL.replacen(
        "[radio]\nfrequency_hz = 868100000\nspreading_factor = 9\npower_dbm = 14\n",
        "",
        1,
    );
    assert!(parse(&no_radio).unwrap_err().starts_with("radio:"));
    let no_autopilot = REAL.replacen("[autopilot]\nendpoint = \"udpin:127.0.0.1:0\"\n", "", 1);
    assert!(parse(&no_autopilot).unwrap_err().starts_with("autopilot:"));
}

#[test]
fn onboard_run_names_a_missing_radio_device() {
    let (code, err) = run_onboard(
        "spi",
        &REAL.replacen("/dev/spidev0.0", "/nonexistent/spidev9.9", 1),
    );
    assert_eq!(code, Some(2));
    assert!(err.contains("link.spi /nonexistent/spidev9.9"), "{err}");
}

#[test]
fn an_autopilot_without_a_place_on_earth_is_refused() {
    let (code, err) = run_onboard(
        "geo",
        &REAL.replacen("[geo]\norigin = [-25.25, -57.39]\n", "", 1),
    );
    assert_eq!(code, Some(2));
    assert!(
        err.contains("geo: the autopilot speaks latitude/longitude"),
        "{err}"
    );
}

#[test]
fn a_mission_that_is_already_over_is_refused_by_name() {
    // A start in 2001: its 30 steps of 15 minutes ended long ago.
    let past = REAL
        .replacen("t0_ms = 1796000000000", "t0_ms = 1000000000000", 1)
        .replacen("kind = \"sx126x\"", "kind = \"udp\"\nbind = \"127.0.0.1:0\"\npeers = []", 1)
        .replacen("spi = \"/dev/spidev0.0\"\ngpio_chip = \"/dev/gpiochip0\"\nbusy_line = 20\ndio1_line = 16\nreset_line = 18\n", "", 1);
    let (code, err) = run_onboard("over", &past);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("timing.t0_ms: the mission (30 steps"), "{err}");
}

#[test]
fn the_planner_is_configured_by_pilot_and_its_bounds_are_named() {
    assert_eq!(parse(GOOD).unwrap().planner, None);
    let on = format!("{GOOD}\n[pilot]\nplanner = true\niterations = 5000\nseed = 9\n");
    let p = parse(&on).unwrap().planner.unwrap();
    assert_eq!(p.config.iterations, 5000);
    // The defaults docs/deploy.md states.
    assert_eq!(p.config.horizon, 16);
    assert_eq!(p.config.discount, 0.9);
    assert_eq!(p.seed, 9);
    let set = format!("{GOOD}\n[pilot]\nplanner = true\nhorizon = 8\ndiscount = 1.0\n");
    let p = parse(&set).unwrap().planner.unwrap();
    assert_eq!((p.config.horizon, p.config.discount), (8, 1.0));
    // The default cap: half the 810 000 ms from the deadline to the step's end.
    assert_eq!(p.wall_ms, 405_000);
    let off = format!("{GOOD}\n[pilot]\nplanner = false\niterations = 0\n");
    assert_eq!(parse(&off).unwrap().planner, None);
    for (table, key) in [
        ("planner = true\niterations = 0", "pilot.iterations"),
        (
            "planner = true\niterations = 4294967295",
            "pilot.iterations",
        ),
        ("planner = true\nhorizon = 65", "pilot.horizon"),
        ("planner = true\nhorizon = 0", "pilot.horizon"),
        ("planner = true\ndiscount = 0.0", "pilot.discount"),
        ("planner = true\ndiscount = 1.5", "pilot.discount"),
        ("planner = true\ndiscount = nan", "pilot.discount"),
        ("planner = true\nwall_ms = 810000", "pilot.wall_ms"),
        ("planner = true\nwall_ms = 0", "pilot.wall_ms"),
        ("planner = true\nbudget = 3", "budget"),
        ("planner = 1", "pilot.planner"),
    ] {
        let e = parse(&format!("{GOOD}\n[pilot]\n{table}\n")).unwrap_err();
        assert!(e.contains(key), "{table}: {e}");
    }
}

#[test]
fn samples_and_probes_are_checked_and_their_paths_resolved() {
    let with = |extra: &str| parse(&format!("{GOOD}\n{extra}"));
    let cfg = with(
        "[samples]\nstore_file = \"samples.store\"\n\n[probes]\nkind = \"ezo\"\nfitted = [\"temp\", \"ph\"]\naddresses = { ph = 0x70 }\n",
    )
    .unwrap();
    let s = cfg.samples.unwrap();
    assert_eq!(s.store_file, Path::new("/etc/lakepatrol/samples.store"));
    assert_eq!((s.en_route_interval_ms, s.dwell_ms), (1000, 60_000));
    let p = cfg.probes.unwrap();
    assert_eq!(p.bus, Path::new("/dev/i2c-1"));
    let addresses: Vec<(&str, u8)> = p
        .circuits
        .iter()
        .map(|c| (c.parameter.name(), c.address))
        .collect();
    assert_eq!(addresses, [("temp", 0x66), ("ph", 0x70)]);
    for (extra, start) in [
        (
            "[samples]\nstore_file = \"\"\n",
            "samples.store_file: empty",
        ),
        (
            "[samples]\nstore_file = \"s\"\ndwell_ms = 900000\n",
            "samples.dwell_ms: 900000 is not shorter",
        ),
        (
            "[samples]\nstore_file = \"s\"\nen_route_interval_ms = 0\n",
            "samples.en_route_interval_ms: must be above 0",
        ),
        (
            "[samples]\nstore_file = \"s\"\nlimit_bytes = 10\n",
            "samples.limit_bytes: 10 is below",
        ),
        (
            "[probes]\nkind = \"ezo\"\nfitted = [\"ph\"]\n",
            "probes: the probes need a [samples] table",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"sim\"\nfitted = [\"ph\"]\n",
            "probes.kind: \"sim\" is not ezo",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"ezo\"\nfitted = [\"ph\", \"ph\"]\n",
            "probes.fitted: \"ph\" twice",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"ezo\"\nfitted = [\"salt\"]\n",
            "probes.fitted: \"salt\" is not temp",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"ezo\"\nfitted = []\n",
            "probes.fitted: empty",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"ezo\"\nfitted = [\"ph\"]\naddresses = { do = 0x61 }\n",
            "probes.addresses.do: no such circuit",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"ezo\"\nfitted = [\"ph\"]\naddresses = { ph = 0x7f }\n",
            "probes.addresses.ph: 127 is not a 7-bit",
        ),
        (
            "[samples]\nstore_file = \"s\"\n[probes]\nkind = \"ezo\"\nfitted = [\"ph\", \"ec\"]\naddresses = { ph = 0x64 }\n",
            "probes.addresses: ph and ec both at 0x64",
        ),
    ] {
        let e = with(extra).unwrap_err();
        assert!(e.starts_with(start), "{extra:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}
