//! The sans-IO agent on its own: a Hello from a boat on another model is
//! reported and that boat is not merged; an agent never decides on a
//! fleet it was not configured for.

use std::sync::Arc;

use onboard::agent::{
    Agent, AgentConfig, Charge, ConfigError, Event, HelloField, Radio, Timing, Vessel,
};
use onboard::fleet::ViewConfig;
use onboard::map_file;
use onboard::model::TractPolicy;
use onboard::pilot::{FallbackKind, Pilot};
use onboard::protocol::{Cell, FleetKey, MAX_FRAME_LEN};
use onboard::world::Map;

/// Every frame sent is heard by the other agent at once.
#[derive(Default)]
struct Air {
    to: [Vec<Vec<u8>>; 2],
}

struct End<'a> {
    air: &'a mut Air,
    me: usize,
}

impl Radio for End<'_> {
    fn transmit(&mut self, _now: u64, frame: &[u8]) {
        self.air.to[1 - self.me].push(frame.to_vec());
    }
    fn receive(&mut self, _now: u64, buf: &mut [u8; MAX_FRAME_LEN]) -> Option<usize> {
        let inbox = &mut self.air.to[self.me];
        if inbox.is_empty() {
            return None;
        }
        let f = inbox.remove(0);
        buf[..f.len()].copy_from_slice(&f);
        Some(f.len())
    }
}

struct Boat {
    cell: Cell,
}

impl Vessel for Boat {
    fn position(&mut self) -> Option<Cell> {
        Some(self.cell)
    }
    fn charge(&mut self) -> Option<Charge> {
        None
    }
    fn command(&mut self, waypoint: Cell) {
        self.cell = waypoint;
    }
}

fn map14() -> Arc<Map> {
    Arc::from(
        map_file::load(&map_file::repo_maps_dir().join("ypacarai_14x10"))
            .unwrap()
            .map,
    )
}

fn config(me: u8, model: [u8; 4], map: &Map) -> AgentConfig {
    AgentConfig {
        me,
        fleet_size: 2,
        fleet_id: 7,
        key: FleetKey([3; 16]),
        epoch: 1,
        timing: Timing::lora_default(),
        mission_steps: 5,
        view: ViewConfig::default(),
        model_fingerprint: model,
        launch: map.deploy_cells()[..2].iter().copied().collect(),
    }
}

type TestAgent = Agent<TractPolicy, Vec<f32>, Arc<Map>>;

fn agent(me: u8, model: [u8; 4], map: &Arc<Map>) -> TestAgent {
    let pilot = Pilot::fallback_only(FallbackKind::Greedy);
    let scratch = vec![0.0; pilot.scratch_len(map)];
    Agent::new(config(me, model, map), map.clone(), pilot, scratch, 5).unwrap()
}

#[test]
fn a_peer_on_another_model_is_reported_and_not_merged() {
    let map = map14();
    let mut a = agent(0, [1, 2, 3, 4], &map);
    let mut b = agent(1, [9, 9, 9, 9], &map);
    let mut air = Air::default();
    let mut boats = [
        Boat {
            cell: map.deploy_cells()[0],
        },
        Boat {
            cell: map.deploy_cells()[1],
        },
    ];
    let (mut next_a, mut next_b) = (Some(0), Some(0));
    while next_a.is_some() || next_b.is_some() {
        let now = next_a.unwrap_or(u64::MAX).min(next_b.unwrap_or(u64::MAX));
        if next_a == Some(now) {
            next_a = a.poll(
                now,
                &mut End {
                    air: &mut air,
                    me: 0,
                },
                &mut boats[0],
            );
        }
        if next_b == Some(now) {
            next_b = b.poll(
                now,
                &mut End {
                    air: &mut air,
                    me: 1,
                },
                &mut boats[1],
            );
        }
    }
    let events: Vec<Event> = std::iter::from_fn(|| a.pop_event()).collect();
    assert!(
        events.contains(&Event::HelloMismatch {
            peer: 1,
            what: HelloField::Model
        }),
        "{events:?}"
    );
    assert!(a.view().is_uncooperative(1));
    assert!(a.stats().rejected.uncooperative > 0, "{:?}", a.stats());
    // Boat 1's Reports were not merged (its Hello goes first in its first
    // slot): boat 0 knows it only from the launch plan.
    assert_eq!(a.view().known(1).map(|(s, _)| s), Some(0));
    assert_eq!(a.stats().decisions, 5);
}

#[test]
fn an_agent_refuses_a_configuration_it_cannot_keep() {
    let map = map14();
    let pilot = || Pilot::<TractPolicy>::fallback_only(FallbackKind::Greedy);
    let mut c = config(2, [0; 4], &map);
    let e = Agent::new(c.clone(), map.clone(), pilot(), vec![0.0; 420], 5).unwrap_err();
    assert_eq!(
        e,
        ConfigError::Fleet {
            me: 2,
            fleet_size: 2
        }
    );
    c.me = 0;
    c.timing.deadline_ms = 1_000;
    let e = Agent::new(c.clone(), map.clone(), pilot(), vec![0.0; 420], 5).unwrap_err();
    assert_eq!(e, ConfigError::Timing);
    c.timing = Timing::lora_default();
    c.launch = [Cell::new(0, 0), Cell::new(1, 4)].into_iter().collect();
    let e = Agent::new(c, map.clone(), pilot(), vec![0.0; 420], 5).unwrap_err();
    assert_eq!(e, ConfigError::Launch);
}
