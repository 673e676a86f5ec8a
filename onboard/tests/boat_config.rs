//! `boat.toml`: a good file loads; each broken key gets an error naming it,
//! and `onboard run` refuses it with exit code 2 before doing anything.

use onboard::boat_config::parse;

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
step_ms = 900000
slot_ms = 3000
repeats = 3
deadline_ms = 90000

[link]
kind = "sim-hub"
hub = "127.0.0.1:40000"
"#;

#[test]
fn a_good_config_loads() {
    let c = parse(GOOD).unwrap();
    assert_eq!(c.raw.boat_id, 1);
    assert_eq!(c.key.0[15], 0x0f);
    assert_eq!(c.launch.len(), 3);
    assert_eq!(c.raw.epoch, 1);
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
            "kind = \"sim-hub\"",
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
fn onboard_run_refuses_a_broken_config_with_one_sentence() {
    let dir = std::env::temp_dir().join(format!("lakepatrol-boatcfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("boat.toml");
    std::fs::write(&path, GOOD.replacen("fleet_size = 3", "fleet_size = 0", 1)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_onboard"))
        .args(["run", "--config", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("fleet_size"), "{err}");
}
