//! `onboard run` on its real-time loop, on a UART LoRa modem link (a
//! pseudo-terminal pair stands in for the modem's serial line) with its
//! autopilot over MAVLink/UDP (the `mavlink` crate playing ArduPilot): what
//! goes down the serial line is COBS-framed, authenticated frames from this
//! boat; a peer's frame written into the line is heard; the autopilot is
//! commanded; the process exits 0 when the mission ends.

mod common;

use std::io::{Read, Write};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::ardupilot;
use mavlink::MavConnection;
use mavlink::dialects::ardupilotmega::MavMessage;
use onboard::boat::autopilot::{ROVER_GUIDED, degrees_e7};
use onboard::boat::map_file;
use onboard::no_heap::world::geo::GeoFrame;
use onboard::protocol::{
    FleetKey, Hello, MAX_FRAME_LEN, Message, PROTOCOL_VERSION, Receiver, Transmitter, serial,
};
use serialport::{SerialPort, TTYPort};

const KEY: [u8; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];
const ORIGIN: [f64; 2] = [-25.25, -57.39];

#[test]
fn onboard_run_on_a_uart_modem_and_a_mavlink_autopilot() {
    let (mut modem, line) = TTYPort::pair().expect("a pseudo-terminal pair");
    modem.set_timeout(Duration::from_millis(10)).unwrap();
    let line_path = line.name().expect("the pty's name");
    let probe = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let ap_port = probe.local_addr().unwrap().port();
    drop(probe);
    let autopilot = mavlink::connect::<MavMessage>(&format!("udpin:127.0.0.1:{ap_port}")).unwrap();
    let maps = common::maps_dir().join("ypacarai_14x10");
    let map = map_file::load(&maps).unwrap().map;
    let steps = 4u64;
    let step_ms = 2_000u64;
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_millis() as u64;
    let t0 = now + 1_500;
    let dir = std::env::temp_dir().join(format!("lakepatrol-realtime-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("boat.toml");
    std::fs::write(
        &config,
        format!(
            r#"
boat_id = 0
fleet_size = 2
fleet_id = 7
fleet_key = "000102030405060708090a0b0c0d0e0f"
map = "{maps}"
mission_steps = {steps}
launch = [[1, 4], [6, 1]]
event_log = "events.jsonl"

[timing]
t0_ms = {t0}
step_ms = {step_ms}
slot_ms = 200
repeats = 1
deadline_ms = 1000

[link]
kind = "uart-modem"
device = "{line_path}"
baud = 9600

[radio]
frequency_hz = 868100000
spreading_factor = 7
power_dbm = 14

[autopilot]
endpoint = "udpout:127.0.0.1:{ap_port}"

[geo]
origin = [{}, {}]
"#,
            ORIGIN[0],
            ORIGIN[1],
            maps = maps.display()
        ),
    )
    .unwrap();
    let log = std::fs::File::create(dir.join("onboard.log")).unwrap();
    let mut boat = std::process::Command::new(env!("CARGO_BIN_EXE_onboard"))
        .args(["run", "--config", config.to_str().unwrap()])
        // As under systemd: stderr is the journal.
        .env("JOURNAL_STREAM", "8:12345")
        .env_remove("RUST_LOG")
        .stderr(log)
        .spawn()
        .unwrap();
    // Boat 1 says Hello with another model: boat 0 must hear and report it.
    let mut peer = Transmitter::new(FleetKey(KEY), 7, 1, 1).unwrap();
    let hello = Message::Hello(Hello {
        protocol_version: PROTOCOL_VERSION,
        fleet_id: 7,
        boot_epoch: 1,
        model_fingerprint: [9, 9, 9, 9],
        map_fingerprint: map.short_fingerprint(),
    });
    let mut frame = [0u8; MAX_FRAME_LEN];
    let n = peer.seal(&hello, &mut frame).unwrap();
    let mut wire = [0u8; serial::MAX_SERIAL_LEN];
    let w = serial::encode(&frame[..n], &mut wire).unwrap();
    let frame_geo = GeoFrame::new(ORIGIN[0], ORIGIN[1], 0.0, 1100.0).unwrap();
    let (mut lat, mut lon) = frame_geo.centre(onboard::protocol::Cell::new(1, 4));
    // Drive: the autopilot answers the boat's HEARTBEAT and reports at
    // 10 Hz, and goes where it is told; the serial line is read and its
    // frames collected.
    let mut got = Vec::new();
    let mut heard_boat = false;
    let mut targets = 0;
    let mut hello_sent = false;
    let mut last_report = Instant::now() - Duration::from_secs(1);
    let deadline = Instant::now() + Duration::from_millis(1_500 + steps * step_ms + 15_000);
    let (tx, rx) = std::sync::mpsc::channel();
    let ap = std::sync::Arc::new(autopilot);
    let reader = {
        let ap = ap.clone();
        std::thread::spawn(move || {
            while let Ok((_, m)) = ap.recv() {
                if tx.send(m).is_err() {
                    break;
                }
            }
        })
    };
    while boat.try_wait().unwrap().is_none() && Instant::now() < deadline {
        while let Ok(m) = rx.try_recv() {
            match m {
                MavMessage::HEARTBEAT(_) => heard_boat = true,
                // The boat gets there.
                MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => {
                    targets += 1;
                    (lat, lon) = (f64::from(t.lat_int) * 1e-7, f64::from(t.lon_int) * 1e-7);
                }
                _ => {}
            }
        }
        if heard_boat && last_report.elapsed() > Duration::from_millis(100) {
            last_report = Instant::now();
            let header = mavlink::MavHeader {
                system_id: 1,
                component_id: 1,
                sequence: 0,
            };
            for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
                ap.send(&header, &m).unwrap();
            }
            // What it steers to, as ArduPilot reports it.
            if targets > 0 {
                let echo = MavMessage::POSITION_TARGET_GLOBAL_INT(
                    mavlink::dialects::ardupilotmega::POSITION_TARGET_GLOBAL_INT_DATA {
                        lat_int: degrees_e7(lat),
                        lon_int: degrees_e7(lon),
                        ..Default::default()
                    },
                );
                ap.send(&header, &echo).unwrap();
            }
        }
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_millis() as u64;
        if !hello_sent && now > t0 + 500 {
            modem.write_all(&wire[..w]).unwrap();
            hello_sent = true;
        }
        let mut buf = [0u8; 256];
        if let Ok(k) = modem.read(&mut buf) {
            got.extend_from_slice(&buf[..k]);
        }
    }
    let status = boat.wait().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    while let Ok(m) = rx.try_recv() {
        if let MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) = m {
            targets += 1;
            (lat, lon) = (f64::from(t.lat_int) * 1e-7, f64::from(t.lon_int) * 1e-7);
        }
    }
    drop(reader);
    let text = std::fs::read_to_string(dir.join("onboard.log")).unwrap();
    assert!(status.success(), "{status}: {text}");
    // What came down the line: 0x00-delimited COBS frames, each an
    // authentic frame of boat 0 of fleet 7.
    let mut receiver = Receiver::new(FleetKey(KEY), 7, 2);
    let mut frames = 0;
    for chunk in got.split(|&b| b == 0).filter(|c| !c.is_empty()) {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = serial::decode(chunk, &mut out).expect("COBS");
        let f = receiver.open(&out[..n]).expect("an authentic, fresh frame");
        assert_eq!(f.header.sender, 0);
        frames += 1;
    }
    // A Report (and a digest) per step, and the Hello at boot.
    assert!(frames > steps as usize, "{frames} frames: {text}");
    // It moved, through the autopilot: several waypoints, the last one the
    // boat names when the mission ends.
    assert!(targets >= 2, "{targets} targets: {text}");
    let last = frame_geo.cell_at(lat, lon).unwrap();
    assert!(
        text.contains(&format!(
            "last waypoint sent, cell ({}, {}) (it confirmed it)",
            last.row, last.col
        )),
        "{last:?}: {text}"
    );
    assert!(
        text.contains("autopilot found: system 1, component 1"),
        "{text}"
    );
    // Each line with its syslog priority for journald: the mismatch is an
    // error (3), the step's counters information (6).
    assert!(
        text.contains("<3>boat 0: boat 1 announces another model"),
        "{text}"
    );
    assert!(text.lines().all(|l| l.starts_with('<')), "{text}");
    assert!(text.contains("mission over"), "{text}");
    // The radio's own counters, once a step.
    assert!(
        text.contains("<6>boat 0: step 0: radio UartStats { sent: ")
            && text.contains("agent sent "),
        "{text}"
    );
    // The event log, next to boat.toml: a start, a step record per step
    // (the peer's frames counted), the autopilot found, the mismatch, and
    // the end with the last waypoint, confirmed.
    let events = onboard::boat::event_log::read(&dir.join("events.jsonl")).unwrap();
    assert!(!events.torn_tail);
    use onboard::boat::event_log::Record;
    let records = &events.records;
    assert!(
        matches!(&records[0], Record::Start(s) if s.boat == 0 && s.fleet_size == 2 && s.mission_steps == steps as u32)
    );
    let decided: Vec<u32> = records
        .iter()
        .filter_map(|r| match r {
            Record::Step(s) => Some(s.step),
            _ => None,
        })
        .collect();
    assert_eq!(
        decided,
        (0..steps as u32).collect::<Vec<_>>(),
        "{records:?}"
    );
    assert!(
        records
            .iter()
            .any(|r| matches!(r, Record::Step(s) if s.frames_accepted > 0))
    );
    assert!(
        records
            .iter()
            .any(|r| matches!(r, Record::Autopilot { event, .. } if event.get("found").is_some())),
        "{records:?}"
    );
    assert!(records.iter().any(|r| matches!(
        r,
        Record::Agent {
            event: onboard::no_heap::agent::Event::HelloMismatch { peer: 1, .. },
            ..
        }
    )));
    match records.last() {
        Some(Record::End(e)) => {
            assert_eq!(e.last_waypoint, Some([last.row, last.col]));
            assert!(e.confirmed);
            assert_eq!(e.stats.decisions, steps as u32);
        }
        other => panic!("the log ends with {other:?}"),
    }
}
