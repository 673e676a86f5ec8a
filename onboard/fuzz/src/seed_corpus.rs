//! Writes the seed corpus of every onboard fuzz target from the real files:
//! `seed_corpus DIR` makes `DIR/<target>/` for each.

use std::path::{Path, PathBuf};
use std::{env, fs};

use mavlink::{MavHeader, MavlinkVersion, Message};
use onboard::boat::golden::Golden;
use onboard::boat::store::{Ack, Store};
use onboard::no_heap::water::ezo::REPLY_LEN;
use onboard::no_heap::water::sample::{LatLonE7, Sample, SampleKind};
use onboard::no_heap::water::{Measurement, Parameter, Reading};
use onboard::protocol::{Cell, Message as Wire, vectors};
use onboard_fuzz::SEPARATOR;

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    fs::create_dir_all(dir).expect("create corpus dir");
    fs::write(dir.join(name), bytes).expect("write seed");
}

fn main() {
    let out = PathBuf::from(env::args().nth(1).expect("usage: seed_corpus DIR"));
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // boat.toml: the example of docs/deploy.md and a simulator mission's.
    let deploy = fs::read_to_string(repo.join("docs/deploy.md")).expect("docs/deploy.md");
    if let Some(example) = deploy
        .split("```toml\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
    {
        write(&out.join("boat_toml"), "deploy_md.toml", example.as_bytes());
    }
    write(
        &out.join("boat_toml"),
        "udp.toml",
        b"boat_id = 1\nfleet_size = 3\nfleet_id = 42\nfleet_key = \"000102030405060708090a0b0c0d0e0f\"\nmap = \"ypacarai_14x10\"\nmission_steps = 30\nlaunch = [[1, 4], [6, 1], [5, 6]]\n\n[timing]\nt0_ms = 1798761600000\nstep_ms = 900000\nslot_ms = 3000\nrepeats = 3\ndeadline_ms = 90000\n\n[link]\nkind = \"udp\"\nbind = \"127.0.0.1:40000\"\npeers = [\"127.0.0.1:40001\"]\n\n[autopilot]\nendpoint = \"udpin:127.0.0.1:14550\"\n",
    );
    // Map folders: every shipped one, its three files joined.
    for entry in fs::read_dir(repo.join("maps")).expect("maps/") {
        let dir = entry.expect("a map folder").path();
        if !dir.join("map.toml").is_file() {
            continue;
        }
        let mut seed = fs::read(dir.join("map.toml")).expect("map.toml");
        for file in ["mask.csv", "importance.csv"] {
            seed.extend_from_slice(SEPARATOR);
            seed.extend(fs::read(dir.join(file)).expect("a grid"));
        }
        let name = dir
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        write(&out.join("map_folder"), &name, &seed);
    }
    // Golden files: each shipped one cut to its first two samples (a
    // whole one is larger than the fuzzer's inputs).
    for entry in fs::read_dir(repo.join("models")).expect("models/") {
        let path = entry.expect("a model file").path();
        if path.extension().is_some_and(|e| e == "golden") {
            let mut g = Golden::read(&path).expect("a shipped golden file");
            let (n_in, n_out) = (g.input_len(), g.output_len());
            g.inputs.truncate(2 * n_in);
            g.outputs.truncate(2 * n_out);
            g.header.count = 2;
            g.header.rollout_count = 2;
            g.header.random_count = 0;
            let name = path
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            write(&out.join("golden"), &name, &g.to_bytes());
        }
    }
    // MAVLink: what ArduPilot sends, as fields and as a byte stream.
    let report = onboard::boat::autopilot::ardupilot::Report {
        gps: None,
        battery: Some((80, 18_000)),
        ..onboard::boat::autopilot::ardupilot::Report::at(15, -25.255, -57.385)
    }
    .messages();
    // HEARTBEAT, GLOBAL_POSITION_INT, BATTERY_STATUS.
    let messages = [report[0].clone(), report[1].clone(), report[2].clone()];
    let header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let (mut fields, mut stream) = (Vec::new(), Vec::new());
    for (op, m) in [(0u8, &messages[0]), (3, &messages[1]), (4, &messages[2])] {
        let mut payload = [0u8; 255];
        let n = m.ser(MavlinkVersion::V2, &mut payload);
        fields.extend_from_slice(&[op | 8, 1, n as u8]);
        fields.extend_from_slice(&payload[..n]);
        mavlink::write_versioned_msg(&mut stream, MavlinkVersion::V2, header, m).expect("encode");
    }
    let mut seed = fields;
    seed.extend_from_slice(SEPARATOR);
    seed.extend_from_slice(&stream);
    write(&out.join("autopilot"), "ardupilot", &seed);
    // The agent: each vector's message from peer 1, then time passing.
    let mut seed = Vec::new();
    for v in vectors::all() {
        let mut payload = [0u8; 64];
        let n = v.message.encode(&mut payload).expect("encode");
        seed.extend_from_slice(&[0, n as u8]);
        seed.extend_from_slice(&payload[..n]);
        seed.extend_from_slice(&[3, 1, 4]);
    }
    let _ = Wire::decode(&seed[2..]);
    write(&out.join("agent"), "vectors", &seed);
    // The sample store: samples of both kinds and an acknowledgement, as
    // the boat writes them.
    let path = env::temp_dir().join(format!("lakepatrol-seed-{}.store", std::process::id()));
    let _ = fs::remove_file(&path);
    let mut store = Store::open(&path, 1 << 20).expect("a store").store;
    let mut reading = Reading::NONE_FITTED;
    reading.set(
        Parameter::Temperature,
        Measurement::checked(Parameter::Temperature, 24.1),
    );
    reading.set(Parameter::Ph, Measurement::checked(Parameter::Ph, 8.9));
    reading.set(Parameter::DissolvedOxygen, Measurement::SENSOR_ERROR);
    for (seq, kind) in [
        (0, SampleKind::Station),
        (0, SampleKind::EnRoute),
        (1, SampleKind::Station),
    ] {
        let sample = Sample {
            kind,
            boat: 1,
            epoch: 3,
            seq,
            step: seq,
            utc_ms: Some(1_798_761_600_000),
            position: LatLonE7::new(-252_900_000, -573_100_000),
            cell: Cell::new(4, 5),
            reading,
        };
        store.append(&sample).expect("append");
    }
    store
        .acknowledge(Ack {
            epoch: 3,
            cumulative: 1,
            bitmap: 0,
        })
        .expect("ack");
    drop(store);
    write(
        &out.join("sample_store"),
        "three_and_an_ack",
        &fs::read(&path).expect("the store"),
    );
    let _ = fs::remove_file(&path);
    // The EZO bus: one good reading of all five circuits (a byte before
    // each operation, 0: it succeeds; then each read's 32 bytes).
    let reply = |text: &str| {
        let mut bytes = vec![0u8, 1];
        bytes.extend_from_slice(text.as_bytes());
        bytes.resize(2 + REPLY_LEN - 1, 0);
        bytes
    };
    let mut seed = Vec::new();
    for text in [
        "25.104",
        "",
        "9.560",
        "",
        "8.42",
        "209.4",
        "",
        "1413,707,0.71,1.000",
    ] {
        seed.push(0); // the write
        seed.extend(reply(text));
    }
    write(&out.join("ezo"), "five_circuits", &seed);
}
