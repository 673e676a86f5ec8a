//! Fuzz target, stateful: one boat's agent (boat 0 of 3) hears a sequence
//! of frames — authentic ones sealed by its two peers from fuzzed
//! messages, raw forged bytes, replays and bit-flipped copies — with the
//! clock advancing between them. Nothing may panic the agent, and after
//! every poll its fleet view keeps its invariants: every believed cell is
//! water, no land cell is ever visited, and the joint decision puts every
//! live boat on water.
#![no_main]

use std::convert::Infallible;

use libfuzzer_sys::fuzz_target;
use onboard::no_heap::agent::{Agent, AgentConfig, Timing};
use onboard::no_heap::fleet::ViewConfig;
use onboard::no_heap::pilot::{FallbackKind, Pilot};
use onboard::no_heap::policy::{Policy, QRow};
use onboard::no_heap::ports::memory::{MemRadio, MemVessel};
use onboard::protocol::{FleetKey, MAX_FRAME_LEN, Message, Transmitter};

const KEY: FleetKey = FleetKey([7; 16]);
const FLEET: u8 = 9;
const STEPS: u32 = 30;

/// No network: the boat patrols on its greedy fallback.
struct NoNetwork;

impl Policy for NoNetwork {
    type Error = Infallible;
    fn agents(&self) -> usize {
        3
    }
    fn observation_len(&self) -> usize {
        0
    }
    fn q_values(&mut self, _: &[f32], _: &mut [QRow]) -> Result<(), Infallible> {
        Ok(())
    }
}

fuzz_target!(|data: &[u8]| {
    let map = onboard_fuzz::map14();
    let config = AgentConfig {
        me: 0,
        fleet_size: 3,
        fleet_id: FLEET,
        key: KEY,
        epoch: 1,
        timing: Timing::lora_default(),
        mission_steps: STEPS,
        view: ViewConfig::default(),
        model_fingerprint: [0; 4],
        launch: map.deploy_cells()[..3].iter().copied().collect(),
    };
    let pilot: Pilot<NoNetwork> = Pilot::fallback_only(FallbackKind::Greedy);
    let scratch = vec![0.0f32; pilot.scratch_len(map)];
    let Ok(mut agent) = Agent::new(config, map, pilot, scratch, STEPS) else {
        panic!("the agent's configuration is valid");
    };
    let mut peers = [1u8, 2].map(|id| Transmitter::new(KEY, FLEET, id, 1).expect("a peer"));
    let mut sent: Vec<Vec<u8>> = Vec::new();
    // Frames pushed in a turn are all heard at its poll.
    let mut air: MemRadio<64> = MemRadio::new();
    let mut boat = MemVessel::at(map.deploy_cells()[0]);
    let mut now = 0u64;
    let mut rest = data;
    while let [op, len, tail @ ..] = rest {
        let n = usize::from(*len).min(tail.len()).min(64);
        let (payload, next) = tail.split_at(n);
        rest = next;
        match op % 4 {
            // An authentic frame from a peer, of whatever message decodes.
            0 => {
                if let Ok(m) = Message::decode(payload) {
                    let peer = &mut peers[usize::from(op >> 7)];
                    let mut out = [0u8; MAX_FRAME_LEN];
                    if let Ok(len) = peer.seal_as(&m, op & 0x40 != 0, &mut out) {
                        sent.push(out[..len].to_vec());
                        air.deliver(&out[..len]);
                    }
                }
            }
            // Raw bytes: forged, truncated, foreign.
            1 => {
                air.deliver(payload);
            }
            // A replay, or a copy with one bit flipped.
            2 => {
                if let ([pick, bit, ..], false) = (payload, sent.is_empty()) {
                    let mut f = sent[usize::from(*pick) % sent.len()].clone();
                    if op & 0x80 != 0 {
                        let at = usize::from(*bit) % (f.len() * 8);
                        f[at / 8] ^= 1 << (at % 8);
                    }
                    air.deliver(&f);
                }
            }
            // Time passes.
            _ => {
                now = now.saturating_add(u64::from(payload.first().copied().unwrap_or(1)) * 30_000)
            }
        }
        agent.poll(now, &mut air, &mut boat);
        boat.arrive();
        while air.take_sent().is_some() {}
        let view = agent.view();
        let step = (now / Timing::lora_default().step_ms) as u32;
        for b in 0..3 {
            if let Some(c) = view.believed_cell(map, b, step) {
                assert!(map.is_water(c), "boat {b} believed on land at {c:?}");
            }
        }
        for i in 0..map.len() {
            if !map.is_water_index(i) {
                assert!(!view.visits().visited(i), "land cell {i} visited");
            }
        }
        let (_, marks) = agent.last_decision();
        for m in marks {
            assert!(m.dead || map.is_water(m.cell), "{m:?}");
        }
        let cell = boat.cell.expect("the boat always has a fix here");
        assert!(map.is_water(cell), "commanded onto land: {cell:?}");
        if agent.finished() {
            break;
        }
    }
});
