//! The MAVLink autopilot logic: who the autopilot is, lost / not GUIDED →
//! hold and resume, positions to cells (with the border band), charge, and
//! what goes on the wire (real MAVLink 2 bytes, decoded back by the crate).

mod common;

use common::ardupilot;
use mavlink::dialects::ardupilotmega::{
    BATTERY_STATUS_DATA, GLOBAL_POSITION_INT_DATA, GPS_RAW_INT_DATA, GpsFixType, HEARTBEAT_DATA,
    MavAutopilot, MavFrame, MavMessage, MavModeFlag, MavSeverity, MavType,
    POSITION_TARGET_GLOBAL_INT_DATA, SYS_STATUS_DATA,
};
use mavlink::{MavConnection, MavHeader};
use onboard::boat::autopilot::operator::{agent_notice, autopilot_notice};
use onboard::boat::autopilot::{
    AutopilotEvent, AutopilotSettings, AutopilotState, ChargeSource, Helm, MavlinkVessel,
    ROVER_GUIDED, SETTLE_HEARTBEATS, degrees_e7, position_only,
};
use onboard::no_heap::ports::{Charge, Vessel};
use onboard::no_heap::world::geo::GeoFrame;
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

/// What ArduPilot sends, at `cell`'s centre, in `mode` (armed), over
/// [`SETTLE_HEARTBEATS`] HEARTBEATs: enough for GUIDED to count.
fn feed(s: &mut AutopilotState, now: u64, mode: u32, cell: Cell) {
    let (lat, lon) = frame().centre(cell);
    for _ in 0..SETTLE_HEARTBEATS {
        for m in ardupilot(mode, lat, lon, None) {
            s.handle(now, &AP, &m);
        }
    }
}

/// One HEARTBEAT of our autopilot.
fn heartbeat(s: &mut AutopilotState, now: u64, mode: u32, armed: bool) {
    let mut base_mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        base_mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    let h = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: mode,
        mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode,
        ..Default::default()
    });
    s.handle(now, &AP, &h);
}

/// ArduPilot's report of the target it steers to.
fn echo(cell: Cell) -> MavMessage {
    let (lat, lon) = frame().centre(cell);
    MavMessage::POSITION_TARGET_GLOBAL_INT(POSITION_TARGET_GLOBAL_INT_DATA {
        lat_int: degrees_e7(lat),
        lon_int: degrees_e7(lon),
        ..Default::default()
    })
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
    let (lat, lon) = f.to_lat_lon(onboard::no_heap::world::geo::GridPoint {
        row: 3.5,
        col: 5.0 + 10.0 / 1100.0,
    });
    for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
        s.handle(1, &AP, &m);
    }
    assert_eq!(s.position(1), Some(Cell::new(3, 4)));
    // 30 m past it: (3, 5).
    let (lat, lon) = f.to_lat_lon(onboard::no_heap::world::geo::GridPoint {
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
    // Each reading on a fresh boat (the charge believed never rises: that
    // rule has its own test).
    let read = |remaining: i8, time_remaining: i32| {
        let mut s = state();
        feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
        assert_eq!(s.charge(), None);
        s.handle(
            0,
            &AP,
            &MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                battery_remaining: remaining,
                time_remaining,
                ..Default::default()
            }),
        );
        s.charge()
    };
    // time_remaining 2 h at 15-min steps: 8 steps.
    assert_eq!(
        read(40, 7_200),
        Some(Charge {
            percent: 40,
            steps_left: 8
        })
    );
    // No time_remaining (0 is "unknown", what an analog monitor sends):
    // estimated from the percentage (30 steps full).
    assert_eq!(
        read(50, 0),
        Some(Charge {
            percent: 50,
            steps_left: 15
        })
    );
    // -1: unknown.
    assert_eq!(read(-1, 0), None);
    // Absurd values from a buggy or hostile monitor are no charge, not a
    // clamped one; a huge time left saturates instead of wrapping.
    assert_eq!(read(120, 0), None);
    assert_eq!(read(-50, 0), None);
    // 2^31 s at 900 s steps: 2 386 092 steps, well inside a u32.
    assert_eq!(read(90, i32::MAX).unwrap().steps_left, 2_386_092);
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
    // 80 %, 5 hours left: 20 steps of 15 minutes (two reports: GUIDED
    // counts once it holds).
    for _ in 0..SETTLE_HEARTBEATS {
        for m in ardupilot(ROVER_GUIDED, lat, lon, Some((80, 18_000))) {
            autopilot.send(&AP, &m).unwrap();
        }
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
    assert_eq!(e.endpoint, "carrier-pigeon:1");
    let line = e.to_string();
    assert!(
        line.starts_with("autopilot.endpoint \"carrier-pigeon:1\": "),
        "{line}"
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
    for _ in 0..SETTLE_HEARTBEATS {
        for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
            mavlink::write_versioned_msg(&mut uart, mavlink::MavlinkVersion::V2, AP, &m).unwrap();
        }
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
    for m in ardupilot(ROVER_GUIDED, lat, lon, None)
        .into_iter()
        .cycle()
        .take(2 * usize::from(SETTLE_HEARTBEATS))
    {
        let mut bytes = Vec::new();
        mavlink::write_versioned_msg(&mut bytes, mavlink::MavlinkVersion::V2, AP, &m).unwrap();
        far.send_to(&bytes, boat).unwrap();
    }
    std::thread::sleep(std::time::Duration::from_millis(50));
    vessel.service(10);
    assert_eq!(vessel.state.helm(), Helm::Guided);
    assert_eq!(vessel.position(), Some(Cell::new(4, 4)));
}

#[test]
fn disarmed_in_guided_is_not_commanded_and_arming_sends_the_waypoint_fresh() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    s.set_waypoint(Cell::new(3, 5));
    let mut out = Vec::new();
    s.outgoing(0, &mut out);
    assert_eq!(targets(&out).len(), 1);
    events(&mut s);
    // Disarmed (a kill switch, a failsafe): still GUIDED, but it would not
    // move. Nothing is sent, however long.
    heartbeat(&mut s, 1_000, ROVER_GUIDED, false);
    s.update(1_000);
    assert_eq!(s.helm(), Helm::Disarmed);
    let e = events(&mut s);
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].to_string().contains("DISARMED"), "{}", e[0]);
    s.set_waypoint(Cell::new(4, 5));
    out.clear();
    for t in [1_000, 6_000, 11_000] {
        heartbeat(&mut s, t, ROVER_GUIDED, false);
        s.update(t);
        s.outgoing(t, &mut out);
    }
    assert!(targets(&out).is_empty(), "nothing while disarmed");
    // Armed again: one HEARTBEAT is not yet enough, the second is, and the
    // current waypoint (not the one it had) goes at once.
    heartbeat(&mut s, 12_000, ROVER_GUIDED, true);
    s.update(12_000);
    s.outgoing(12_000, &mut out);
    assert!(targets(&out).is_empty());
    heartbeat(&mut s, 13_000, ROVER_GUIDED, true);
    s.update(13_000);
    assert_eq!(s.helm(), Helm::Guided);
    s.outgoing(13_000, &mut out);
    let (lat, lon) = frame().centre(Cell::new(4, 5));
    assert_eq!(targets(&out), vec![(degrees_e7(lat), degrees_e7(lon))]);
}

#[test]
fn a_guided_mode_the_autopilot_leaves_at_once_is_never_reported() {
    // At boot a GUIDED request is taken and dropped a second later (HOLD,
    // mode 4: no position yet), as the real firmware does.
    let mut s = state();
    heartbeat(&mut s, 0, 0, true);
    s.update(0);
    heartbeat(&mut s, 1_000, ROVER_GUIDED, true);
    s.update(1_000);
    s.set_waypoint(Cell::new(3, 5));
    let mut out = Vec::new();
    s.outgoing(1_000, &mut out);
    heartbeat(&mut s, 2_000, 4, true);
    s.update(2_000);
    s.outgoing(2_000, &mut out);
    assert!(targets(&out).is_empty(), "never commanded");
    let said = events(&mut s);
    assert!(
        !said.iter().any(|e| matches!(
            e,
            AutopilotEvent::Helm {
                to: Helm::Guided,
                ..
            }
        )),
        "{said:?}"
    );
    assert!(
        said.last()
            .unwrap()
            .to_string()
            .contains("NOT IN GUIDED (mode 4)"),
        "{said:?}"
    );
}

#[test]
fn a_waypoint_not_echoed_is_said_with_the_system_id_that_explains_it() {
    // The vehicle is MAV_SYSID 3 and takes commands only from its own
    // system (MAV_OPTIONS 1); the boat was told target_system = 3 but
    // still sends as system 1.
    let mut s = AutopilotState::new(
        AutopilotSettings {
            target_system: Some(3),
            // HEARTBEATs are not repeated here: it must not be lost.
            lost_after_ms: 60_000,
            ..AutopilotSettings::default()
        },
        frame(),
        14,
        10,
    );
    let ap3 = MavHeader { system_id: 3, ..AP };
    let (lat, lon) = frame().centre(Cell::new(3, 4));
    for _ in 0..SETTLE_HEARTBEATS {
        for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
            s.handle(0, &ap3, &m);
        }
    }
    s.update(0);
    events(&mut s);
    s.set_waypoint(Cell::new(3, 5));
    let mut out = Vec::new();
    s.outgoing(0, &mut out);
    s.update(4_999);
    assert!(events(&mut s).is_empty(), "within confirm_within_ms (5 s)");
    s.update(5_000);
    let e = events(&mut s);
    assert_eq!(
        e,
        vec![AutopilotEvent::NotTaking {
            cell: Cell::new(3, 5),
            echoed: None,
            system_id: 1,
            autopilot: 3,
        }]
    );
    let text = e[0].to_string();
    assert!(
        text.contains("MAV_OPTIONS") && text.contains("system_id = 3"),
        "{text}"
    );
    assert_eq!(s.taking(), Some(false));
    s.update(20_000);
    assert!(events(&mut s).is_empty(), "said once");
    // Fixed on the vehicle: the echo comes, and that is said too.
    s.handle(21_000, &ap3, &echo(Cell::new(3, 5)));
    assert_eq!(
        events(&mut s),
        vec![AutopilotEvent::Taking {
            cell: Cell::new(3, 5)
        }]
    );
    assert_eq!(s.last_sent(), Some((Cell::new(3, 5), true)));
}

#[test]
fn an_echo_of_our_waypoint_is_taking_and_of_another_is_steering_elsewhere() {
    let mut s = AutopilotState::new(
        AutopilotSettings {
            lost_after_ms: 60_000,
            ..AutopilotSettings::default()
        },
        frame(),
        14,
        10,
    );
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    s.set_waypoint(Cell::new(3, 5));
    let mut out = Vec::new();
    s.outgoing(0, &mut out);
    s.handle(500, &AP, &echo(Cell::new(3, 5)));
    s.update(10_000);
    let e = events(&mut s);
    assert!(e.contains(&AutopilotEvent::Taking {
        cell: Cell::new(3, 5)
    }));
    assert!(
        !e.iter()
            .any(|e| matches!(e, AutopilotEvent::NotTaking { .. }))
    );
    assert_eq!(s.stats.echoes, 1);
    // A new waypoint, but the autopilot keeps reporting the old target
    // (someone else set it): after 5 s that is said, naming where it goes.
    s.set_waypoint(Cell::new(4, 5));
    s.outgoing(10_000, &mut out);
    s.handle(11_000, &AP, &echo(Cell::new(3, 5)));
    s.update(15_000);
    let e = events(&mut s);
    let (lat, lon) = frame().centre(Cell::new(3, 5));
    match &e[..] {
        [
            AutopilotEvent::NotTaking {
                cell,
                echoed: Some((elat, elon)),
                ..
            },
        ] => {
            assert_eq!(*cell, Cell::new(4, 5));
            assert!((elat - lat).abs() < 1e-6 && (elon - lon).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    assert!(e[0].to_string().contains("STEERING ELSEWHERE"));
}

#[test]
fn another_systems_autopilot_is_ignored_and_never_bound() {
    // ArduPilot forwards the HEARTBEATs and positions of other vehicles on
    // its network to the companion link; ours is system 1 (our own id).
    let mut s = state();
    let other = MavHeader { system_id: 2, ..AP };
    let (lat, lon) = frame().centre(Cell::new(8, 8));
    for _ in 0..3 {
        for m in ardupilot(ROVER_GUIDED, lat, lon, None) {
            s.handle(0, &other, &m);
        }
    }
    s.update(0);
    assert_eq!(s.target(), None);
    assert_eq!(s.position(0), None);
    let e = events(&mut s);
    assert_eq!(
        e,
        vec![AutopilotEvent::OtherAutopilot {
            system: 2,
            component: 1,
            ours: 1
        }],
        "said once"
    );
    assert!(e[0].to_string().contains("target_system"));
    feed(&mut s, 1_000, ROVER_GUIDED, Cell::new(3, 4));
    s.update(1_000);
    assert_eq!(s.target(), Some((1, 1)));
    // System 2 keeps talking: still ignored, never bound, nothing more said.
    for m in ardupilot(0, lat, lon, None) {
        s.handle(1_500, &other, &m);
    }
    s.update(1_500);
    assert_eq!(s.target(), Some((1, 1)));
    assert_eq!(s.helm(), Helm::Guided);
    assert_eq!(s.position(1_500), Some(Cell::new(3, 4)));
    assert!(
        !events(&mut s)
            .iter()
            .any(|e| matches!(e, AutopilotEvent::OtherAutopilot { .. }))
    );
}

#[test]
fn no_gps_fix_is_no_position_whatever_the_coordinates() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    assert_eq!(s.position(0), Some(Cell::new(3, 4)));
    events(&mut s);
    let gps = |fix_type| {
        MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
            fix_type,
            ..Default::default()
        })
    };
    // The receiver loses its fix (the position message still comes).
    s.handle(100, &AP, &gps(GpsFixType::GPS_FIX_TYPE_NO_FIX));
    feed(&mut s, 100, ROVER_GUIDED, Cell::new(3, 4));
    assert_eq!(s.position(100), None);
    assert_eq!(s.position(100), None);
    s.handle(200, &AP, &gps(GpsFixType::GPS_FIX_TYPE_2D_FIX));
    assert_eq!(s.position(200), None);
    s.handle(300, &AP, &gps(GpsFixType::GPS_FIX_TYPE_3D_FIX));
    assert_eq!(s.position(300), Some(Cell::new(3, 4)));
    assert_eq!(
        events(&mut s),
        vec![
            AutopilotEvent::NoFix { fix_type: Some(1) },
            AutopilotEvent::FixBack
        ]
    );
    // Before the first fix ArduPilot reports 0°, 0°: that is no fix, not a
    // position off the map.
    let zero = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA::default());
    s.handle(400, &AP, &zero);
    assert_eq!(s.position(400), None);
    assert_eq!(
        events(&mut s),
        vec![AutopilotEvent::NoFix { fix_type: None }]
    );
}

#[test]
fn the_charge_never_rises_and_a_reboot_is_said() {
    let mut s = state();
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    let position = |uptime_ms| {
        let (lat, lon) = frame().centre(Cell::new(3, 4));
        MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: uptime_ms,
            lat: degrees_e7(lat),
            lon: degrees_e7(lon),
            ..Default::default()
        })
    };
    let battery = |remaining| {
        MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
            battery_remaining: remaining,
            // An analog monitor: time left unknown.
            time_remaining: 0,
            ..Default::default()
        })
    };
    s.handle(0, &AP, &position(600_000));
    s.handle(0, &AP, &battery(43));
    events(&mut s);
    // 43 % of 30 steps: 12.9, so 12 whole steps.
    assert_eq!(
        s.charge(),
        Some(Charge {
            percent: 43,
            steps_left: 12
        })
    );
    // The autopilot reboots (its clock restarts) and its consumed-current
    // count with it: it reads 100 %.
    s.handle(1_000, &AP, &position(2_000));
    s.handle(1_000, &AP, &battery(100));
    assert_eq!(
        s.charge(),
        Some(Charge {
            percent: 43,
            steps_left: 12
        })
    );
    assert_eq!(s.charge().unwrap().percent, 43);
    assert_eq!(
        events(&mut s),
        vec![
            AutopilotEvent::Rebooted { uptime_ms: 2_000 },
            AutopilotEvent::ChargeRose {
                reads: 100,
                kept: 43
            }
        ]
    );
    // Falling again below the kept value counts.
    s.handle(2_000, &AP, &battery(40));
    assert_eq!(s.charge().unwrap().percent, 40);
}

#[test]
fn the_charge_from_the_pack_voltage() {
    let mut s = AutopilotState::new(
        AutopilotSettings {
            charge: ChargeSource::Voltage {
                cells: 4,
                empty_mv: 3_300,
                full_mv: 4_100,
            },
            ..AutopilotSettings::default()
        },
        frame(),
        14,
        10,
    );
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    let sys = |mv| {
        MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            voltage_battery: mv,
            battery_remaining: 100,
            ..Default::default()
        })
    };
    // 15.0 V over 4 cells: 3.75 V a cell, (3.75 − 3.3) / 0.8 = 56.25 %;
    // 56 % of 30 steps is 16.8: 16 steps. The autopilot's 100 % is not used.
    s.handle(0, &AP, &sys(15_000));
    assert_eq!(
        s.charge(),
        Some(Charge {
            percent: 56,
            steps_left: 16
        })
    );
    // Below empty is 0 %, not a wrap; "not sent" is no charge.
    let mut fresh = s.clone();
    fresh.handle(0, &AP, &sys(12_000));
    assert_eq!(fresh.charge().unwrap().percent, 0);
    let mut unknown = AutopilotState::new(s.settings, frame(), 14, 10);
    feed(&mut unknown, 0, ROVER_GUIDED, Cell::new(3, 4));
    unknown.handle(0, &AP, &sys(u16::MAX));
    assert_eq!(unknown.charge(), None);
}

#[test]
fn operator_lines_go_once_a_second_wait_for_the_autopilot_and_repeat_at_most_every_30_s() {
    let mut s = state();
    let statustexts = |out: &[MavMessage]| -> Vec<(MavSeverity, String)> {
        out.iter()
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(t) => {
                    Some((t.severity, t.text.to_str().unwrap().to_string()))
                }
                _ => None,
            })
            .collect()
    };
    s.say(0, MavSeverity::MAV_SEVERITY_ERROR, "LP0 one");
    s.say(0, MavSeverity::MAV_SEVERITY_WARNING, "LP0 two");
    s.say(0, MavSeverity::MAV_SEVERITY_WARNING, "LP0 two");
    let mut out = Vec::new();
    s.outgoing(0, &mut out);
    assert!(statustexts(&out).is_empty(), "no autopilot to carry it yet");
    feed(&mut s, 0, ROVER_GUIDED, Cell::new(3, 4));
    s.update(0);
    out.clear();
    s.outgoing(0, &mut out);
    s.outgoing(500, &mut out);
    s.outgoing(1_000, &mut out);
    s.outgoing(2_000, &mut out);
    assert_eq!(
        statustexts(&out),
        vec![
            (MavSeverity::MAV_SEVERITY_ERROR, "LP0 one".to_string()),
            (MavSeverity::MAV_SEVERITY_WARNING, "LP0 two".to_string()),
        ]
    );
    // The same line within 30 s is not said again; after, it is.
    out.clear();
    s.say(10_000, MavSeverity::MAV_SEVERITY_ERROR, "LP0 one");
    s.outgoing(11_000, &mut out);
    assert!(statustexts(&out).is_empty());
    s.say(30_000, MavSeverity::MAV_SEVERITY_ERROR, "LP0 one");
    s.outgoing(31_000, &mut out);
    assert_eq!(statustexts(&out).len(), 1);
    // A flood: 8 wait, the rest are dropped and counted.
    for i in 0..20 {
        s.say(40_000, MavSeverity::MAV_SEVERITY_INFO, &format!("LP0 {i}"));
    }
    assert_eq!(s.stats.statustexts_dropped, 12);
    // A value goes once, with the next message batch.
    s.tell("LP_STEP", 7);
    out.clear();
    s.outgoing(50_000, &mut out);
    s.outgoing(50_001, &mut out);
    let named: Vec<(String, i32)> = out
        .iter()
        .filter_map(|m| match m {
            MavMessage::NAMED_VALUE_INT(v) => Some((v.name.to_str().unwrap().to_string(), v.value)),
            _ => None,
        })
        .collect();
    assert_eq!(named, vec![("LP_STEP".to_string(), 7)]);
}

#[test]
fn every_operator_line_fits_a_statustext() {
    use onboard::no_heap::agent::{Event, HelloField};
    use onboard::no_heap::ports::ErrorKind;
    use onboard::protocol::RadioHealth;
    // MAVLink's STATUSTEXT carries 50 characters; the longest ids.
    let c = Cell::new(99, 99);
    let autopilot = [
        AutopilotEvent::OtherAutopilot {
            system: 255,
            component: 255,
            ours: 255,
        },
        AutopilotEvent::Helm {
            from: Helm::Guided,
            to: Helm::NotGuided { mode: u32::MAX },
        },
        AutopilotEvent::Helm {
            from: Helm::Guided,
            to: Helm::Disarmed,
        },
        AutopilotEvent::Helm {
            from: Helm::Guided,
            to: Helm::Lost,
        },
        AutopilotEvent::NotTaking {
            cell: c,
            echoed: None,
            system_id: 255,
            autopilot: 254,
        },
        AutopilotEvent::NotTaking {
            cell: c,
            echoed: Some((0.0, 0.0)),
            system_id: 1,
            autopilot: 1,
        },
        AutopilotEvent::NoFix { fix_type: Some(1) },
        AutopilotEvent::ChargeRose {
            reads: 100,
            kept: 100,
        },
        AutopilotEvent::Rebooted { uptime_ms: 0 },
    ];
    let agent = [
        Event::NetworkFailed { step: u32::MAX },
        Event::HelloMismatch {
            peer: 255,
            what: HelloField::ProtocolVersion,
        },
        Event::PeerSuspect { peer: 255, step: 0 },
        Event::PeerPresumedDead { peer: 255, step: 0 },
        Event::PeerRadio {
            peer: 255,
            step: 0,
            radio: RadioHealth::Failing,
        },
        Event::PeerFarewell { peer: 255, step: 0 },
        Event::BatteryEmpty { step: u32::MAX },
        Event::PlannerTimedOut { step: 0 },
        Event::SendFailed { step: 0 },
        Event::Radio {
            step: 0,
            kind: ErrorKind::DutyCycle,
        },
    ];
    let lines: Vec<_> = autopilot
        .iter()
        .map(|e| autopilot_notice(255, e).expect("said to the operator"))
        .chain(agent.iter().map(|e| agent_notice(255, e).expect("said")))
        .collect();
    for (_, text) in &lines {
        assert!(
            text.len() <= 50 && text.is_ascii(),
            "{text:?} ({})",
            text.len()
        );
        assert!(text.starts_with("LP255 "), "{text}");
    }
    // The battery farewell is the most severe line a boat sends.
    let farewell = agent_notice(0, &Event::BatteryEmpty { step: 3 }).unwrap();
    assert_eq!(farewell.0, MavSeverity::MAV_SEVERITY_CRITICAL);
}
