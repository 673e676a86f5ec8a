//! The MAVLink autopilot logic: who the autopilot is, lost / not GUIDED →
//! hold and resume, positions to cells (with the border band), charge, and
//! what goes on the wire (real MAVLink 2 bytes, decoded back by the crate).

mod common;

use common::ardupilot;
use mavlink::dialects::ardupilotmega::{
    BATTERY_STATUS_DATA, HEARTBEAT_DATA, MavAutopilot, MavFrame, MavMessage, MavType,
};
use mavlink::{MavConnection, MavHeader};
use onboard::boat::autopilot::{
    AutopilotEvent, AutopilotSettings, AutopilotState, Helm, MavlinkVessel, ROVER_GUIDED,
    degrees_e7, position_only,
};
use onboard::core::ports::{Charge, Vessel};
use onboard::core::world::geo::GeoFrame;
use onboard::protocol::Cell;

const AP: MavHeader = MavHeader {
    system_id: 1,
    component_id: 1,
    sequence: 0,
};

fn frame() -> GeoFrame {
    GeoFrame::new(-25.25, -57.39, 0.0, 1100.0).unwrap()
}

fn state() -> AutopilotState {
    AutopilotState::new(AutopilotSettings::default(), frame(), 14, 10)
}

/// What ArduPilot sends, at `cell`'s centre, in `mode`.
fn feed(s: &mut AutopilotState, now: u64, mode: u32, cell: Cell) {
    let (lat, lon) = frame().centre(cell);
    for m in ardupilot(mode, lat, lon, None) {
        s.handle(now, &AP, &m);
    }
}

fn events(s: &mut AutopilotState) -> Vec<AutopilotEvent> {
    std::iter::from_fn(|| s.pop_event()).collect()
}

fn targets(out: &[MavMessage]) -> Vec<(i32, i32)> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => Some((t.lat_int, t.lon_int)),
            _ => None,
        })
        .collect()
}

#[test]
fn guided_autopilot_gets_the_waypoint_at_the_cell_centre() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    assert_eq!(s.target(), Some((1, 1)));
    assert_eq!(s.helm(), Helm::Guided);
    assert_eq!(s.position(0), Some(Cell::new(3, 4)));
    s.set_waypoint(Cell::new(4, 5));
    let mut out = Vec::new();
    s.outgoing(0, &mut out);
    let (lat, lon) = frame().centre(Cell::new(4, 5));
    assert_eq!(targets(&out), vec![(degrees_e7(lat), degrees_e7(lon))]);
    let t = out
        .iter()
        .find_map(|m| match m {
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => Some(t.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!((t.target_system, t.target_component), (1, 1));
    assert_eq!(t.type_mask, position_only());
    assert_eq!(t.coordinate_frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT);
    // Our own HEARTBEAT says we are an onboard computer, not an autopilot.
    assert!(out.iter().any(|m| matches!(m, MavMessage::HEARTBEAT(h)
        if h.mavtype == MavType::MAV_TYPE_ONBOARD_CONTROLLER
            && h.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID)));
    // Not again until the resend period; then again.
    out.clear();
    s.outgoing(1_000, &mut out);
    assert!(targets(&out).is_empty());
    s.outgoing(5_000, &mut out);
    assert_eq!(targets(&out).len(), 1);
}

#[test]
fn a_lost_autopilot_is_not_commanded_and_gets_the_waypoint_when_back() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    events(&mut s);
    // Silence for more than 3 s: lost, no fix, hold.
    s.update(3_001);
    assert_eq!(s.helm(), Helm::Lost);
    assert_eq!(s.position(3_001), None);
    assert_eq!(
        events(&mut s),
        vec![AutopilotEvent::Helm {
            from: Helm::Guided,
            to: Helm::Lost
        }]
    );
    s.set_waypoint(Cell::new(4, 4));
    let mut out = Vec::new();
    s.outgoing(3_001, &mut out);
    assert!(targets(&out).is_empty(), "held");
    assert_eq!(s.stats.commands_held, 1);
    // Back: the kept waypoint goes at once.
    feed(&mut s, 10_000, ROVER_GUIDED, Cell::new(3, 4));
    s.update(10_000);
    let e = events(&mut s);
    assert_eq!(e.len(), 1);
    assert!(e[0].to_string().contains("BACK IN GUIDED"), "{}", e[0]);
    s.outgoing(10_000, &mut out);
    assert_eq!(targets(&out).len(), 1);
}

#[test]
fn leaving_guided_holds_but_the_position_still_counts() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    s.set_waypoint(Cell::new(3, 5));
    let mut out = Vec::new();
    s.outgoing(0, &mut out);
    out.clear();
    events(&mut s);
    // A human takes over in MANUAL (mode 0) and drives to (5, 5).
    feed(&mut s, 1_000, 0, Cell::new(5, 5));
    s.update(1_000);
    assert_eq!(s.helm(), Helm::NotGuided { mode: 0 });
    let e = events(&mut s);
    assert!(e[0].to_string().contains("NOT IN GUIDED (mode 0): holding"));
    assert_eq!(s.position(1_000), Some(Cell::new(5, 5)));
    s.set_waypoint(Cell::new(5, 6));
    s.outgoing(6_000, &mut out);
    assert!(targets(&out).is_empty());
    feed(&mut s, 7_000, ROVER_GUIDED, Cell::new(5, 5));
    s.update(7_000);
    s.outgoing(7_000, &mut out);
    let (lat, lon) = frame().centre(Cell::new(5, 6));
    assert_eq!(targets(&out), vec![(degrees_e7(lat), degrees_e7(lon))]);
}

#[test]
fn only_our_autopilot_counts() {
    let mut s = AutopilotState::new(
        AutopilotSettings {
            target_system: Some(2),
            ..AutopilotSettings::default()
        },
        frame(),
        14,
        10,
    );
    // A ground station's HEARTBEAT, and another vehicle's report.
    let gcs = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..Default::default()
    });
    s.handle(
        0,
        &MavHeader {
            system_id: 255,
            ..AP
        },
        &gcs,
    );
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(1, 1));
    s.update(0);
    assert_eq!(s.target(), None);
    assert_eq!(s.helm(), Helm::NotHeard);
    assert_eq!(s.position(0), None);
    assert!(s.stats.ignored >= 3);
    let (lat, lon) = frame().centre(Cell::new(2, 2));
    for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
        s.handle(0, &MavHeader { system_id: 2, ..AP }, &m);
    }
    s.update(0);
    assert_eq!(s.target(), Some((2, 1)));
    assert_eq!(s.position(0), Some(Cell::new(2, 2)));
}

#[test]
fn gnss_noise_at_a_border_does_not_flip_the_cell_and_off_map_is_no_fix() {
    let mut s = state();
    let f = frame();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    assert_eq!(s.position(0), Some(Cell::new(3, 4)));
    // 10 m past the eastern border (band 20 m): still (3, 4).
    let (lat, lon) = f.to_lat_lon(onboard::core::world::geo::GridPoint {
        row: 3.5,
        col: 5.0 + 10.0 / 1100.0,
    });
    for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
        s.handle(1, &AP, &m);
    }
    assert_eq!(s.position(1), Some(Cell::new(3, 4)));
    // 30 m past it: (3, 5).
    let (lat, lon) = f.to_lat_lon(onboard::core::world::geo::GridPoint {
        row: 3.5,
        col: 5.0 + 30.0 / 1100.0,
    });
    for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
        s.handle(2, &AP, &m);
    }
    assert_eq!(s.position(2), Some(Cell::new(3, 5)));
    // Outside the 14×10 grid: no fix, said once.
    events(&mut s);
    feed(&mut s, 3, ROVER_GUIDED, Cell::new(20, 4));
    assert_eq!(s.position(3), None);
    assert_eq!(s.position(3), None);
    let e = events(&mut s);
    assert_eq!(e.len(), 1);
    assert!(matches!(e[0], AutopilotEvent::OffMap { .. }));
}

#[test]
fn charge_from_battery_status() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    assert_eq!(s.charge(), None);
    // time_remaining 2 h at 15-min steps: 8 steps.
    let b = |remaining: i8, time_remaining: i32| {
        MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
            battery_remaining: remaining,
            time_remaining,
            ..Default::default()
        })
    };
    s.handle(0, &AP, &b(40, 7_200));
    assert_eq!(
        s.charge(),
        Some(Charge {
            percent: 40,
            steps_left: 8
        })
    );
    // No time_remaining: estimated from the percentage (30 steps full).
    s.handle(0, &AP, &b(50, 0));
    assert_eq!(
        s.charge(),
        Some(Charge {
            percent: 50,
            steps_left: 15
        })
    );
    // -1: unknown.
    s.handle(0, &AP, &b(-1, 0));
    assert_eq!(s.charge(), None);
    // Absurd values from a buggy or hostile monitor are no charge, not a
    // clamped one; a huge time left saturates instead of wrapping.
    s.handle(0, &AP, &b(120, 0));
    assert_eq!(s.charge(), None);
    s.handle(0, &AP, &b(-50, 0));
    assert_eq!(s.charge(), None);
    s.handle(0, &AP, &b(90, i32::MAX));
    // 2^31 s at 900 s steps: 2 386 092 steps, well inside a u32.
    assert_eq!(s.charge().unwrap().steps_left, 2_386_092);
}

#[test]
fn mavlink_vessel_talks_real_mavlink_over_udp() {
    // The far end is the `mavlink` crate's own UDP connection, as an
    // autopilot would be (udpin: it answers whoever spoke first).
    let probe = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = probe.local_addr().unwrap().port();
    drop(probe);
    let autopilot = mavlink::connect::<MavMessage>(&format!("udpin:127.0.0.1:{port}")).unwrap();
    let mut vessel = MavlinkVessel::connect(&format!("udpout:127.0.0.1:{port}"), state()).unwrap();
    vessel.service(0);
    // The autopilot hears our HEARTBEAT first, then answers.
    let (h, m) = autopilot.recv().unwrap();
    assert_eq!((h.system_id, h.component_id), (1, 191));
    assert!(matches!(m, MavMessage::HEARTBEAT(_)));
    let (lat, lon) = frame().centre(Cell::new(6, 2));
    // 80 %, 5 hours left: 20 steps of 15 minutes.
    for m in ardupilot(ROVER_GUIDED, lat, lon, Some((80, 18_000))) {
        autopilot.send(&AP, &m).unwrap();
    }
    std::thread::sleep(std::time::Duration::from_millis(50));
    vessel.service(100);
    assert_eq!(vessel.position(), Some(Cell::new(6, 2)));
    assert_eq!(
        vessel.charge(),
        Some(Charge {
            percent: 80,
            steps_left: 20
        })
    );
    vessel.command(Cell::new(6, 3)).unwrap();
    let target = loop {
        let (_, m) = autopilot.recv().unwrap();
        if let MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) = m {
            break t;
        }
    };
    let (lat, lon) = frame().centre(Cell::new(6, 3));
    assert_eq!(
        (target.lat_int, target.lon_int),
        (degrees_e7(lat), degrees_e7(lon))
    );
    assert_eq!(vessel.state.stats.commands_sent, 1);
}

#[test]
fn a_bad_endpoint_is_a_named_error() {
    let e = MavlinkVessel::connect("carrier-pigeon:1", state())
        .err()
        .unwrap();
    assert!(
        e.starts_with("autopilot.endpoint \"carrier-pigeon:1\""),
        "{e}"
    );
}

#[test]
fn mavlink_vessel_talks_over_a_serial_line() {
    use serialport::{SerialPort, TTYPort};
    // A pseudo-terminal pair: the boat opens one end as a serial port, the
    // other end is the autopilot's UART.
    let (mut uart, line) = TTYPort::pair().unwrap();
    uart.set_timeout(std::time::Duration::from_secs(2)).unwrap();
    let name = line.name().unwrap();
    let mut vessel = MavlinkVessel::connect(&format!("serial:{name}:57600"), state()).unwrap();
    let (lat, lon) = frame().centre(Cell::new(9, 5));
    for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
        mavlink::write_versioned_msg(&mut uart, mavlink::MavlinkVersion::V2, AP, &m).unwrap();
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    vessel.service(0);
    assert_eq!(vessel.position(), Some(Cell::new(9, 5)));
    vessel.command(Cell::new(8, 5)).unwrap();
    let mut reader = mavlink::MavlinkReader::new(uart);
    let target = loop {
        let (_, m) = reader
            .read_message::<MavMessage>(mavlink::MavlinkVersion::V2)
            .unwrap();
        if let MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) = m {
            break t;
        }
    };
    let (lat, lon) = frame().centre(Cell::new(8, 5));
    assert_eq!(
        (target.lat_int, target.lon_int),
        (degrees_e7(lat), degrees_e7(lon))
    );
}

#[test]
fn garbage_on_the_link_is_skipped_and_the_next_message_counts() {
    let far = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = far.local_addr().unwrap();
    let mut vessel = MavlinkVessel::connect(&format!("udpout:{addr}"), state()).unwrap();
    vessel.service(0);
    let mut buf = [0u8; 512];
    let (_, boat) = far.recv_from(&mut buf).unwrap();
    // Noise, a MAVLink 2 start byte with a broken frame behind it, then a
    // real report.
    far.send_to(&[0x55; 40], boat).unwrap();
    far.send_to(&[0xFD, 9, 0, 0, 7, 1, 1, 0, 0, 0, 1, 2, 3], boat)
        .unwrap();
    let (lat, lon) = frame().centre(Cell::new(4, 4));
    for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
        let mut bytes = Vec::new();
        mavlink::write_versioned_msg(&mut bytes, mavlink::MavlinkVersion::V2, AP, &m).unwrap();
        far.send_to(&bytes, boat).unwrap();
    }
    std::thread::sleep(std::time::Duration::from_millis(50));
    vessel.service(10);
    assert_eq!(vessel.state.helm(), Helm::Guided);
    assert_eq!(vessel.position(), Some(Cell::new(4, 4)));
}
