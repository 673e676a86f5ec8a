//! Fuzz target: a buggy or hostile autopilot. The input is a sequence of
//! MAVLink messages with arbitrary field values (message id, sender, then
//! the payload) interleaved with time steps, plus a raw byte stream for
//! the MAVLink parser; nothing may panic the autopilot logic, and what it
//! tells the agent holds its promises (a position on the map or none, a
//! charge of at most 100 %).
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavHeader, MavlinkReader, MavlinkVersion, Message};
use onboard::boat::autopilot::{AutopilotSettings, AutopilotState};
use onboard::no_heap::world::geo::GeoFrame;

/// The message ids the boat reads, and one it does not.
const IDS: [u32; 7] = [0, 1, 33, 147, 24, 87, 30];

fuzz_target!(|data: &[u8]| {
    let [messages, stream] = onboard_fuzz::parts::<2>(data);
    let frame = GeoFrame::new(-25.25, -57.39, 0.0, 1100.0).expect("a valid frame");
    let mut state = AutopilotState::new(AutopilotSettings::default(), frame, 14, 10);
    let mut now = 0u64;
    let mut out = Vec::new();
    let check = |state: &mut AutopilotState, now: u64, out: &mut Vec<MavMessage>| {
        state.update(now);
        if let Some(c) = state.position(now) {
            assert!(c.row < 14 && c.col < 10, "{c:?}");
        }
        if let Some(c) = state.charge() {
            assert!(c.percent <= 100, "{c:?}");
        }
        out.clear();
        state.outgoing(now, out);
        while state.pop_event().is_some() {}
    };
    let mut rest = messages;
    while let [op, system, len, tail @ ..] = rest {
        let n = usize::from(*len).min(tail.len());
        let (payload, next) = tail.split_at(n);
        rest = next;
        now = now.saturating_add(u64::from(*op >> 3) * 100);
        let id = IDS[usize::from(*op & 7) % IDS.len()];
        let header = MavHeader {
            system_id: u32::from(*system % 4),
            component_id: 1,
            sequence: 0,
        };
        if let Ok(m) = MavMessage::parse(MavlinkVersion::V2, id, payload) {
            state.handle(now, &header, &m);
        }
        if *op & 0x04 != 0 {
            state.set_waypoint(onboard::protocol::Cell::new(
                payload.first().copied().unwrap_or(0) % 14,
                3,
            ));
        }
        check(&mut state, now, &mut out);
    }
    let mut reader = MavlinkReader::new(stream);
    for _ in 0..64 {
        match reader.read_any_message::<MavMessage>() {
            Ok((header, m)) => state.handle(now, &header, &m),
            Err(_) => break,
        }
        check(&mut state, now, &mut out);
    }
});
