//! The sans-IO agent on its own: a Hello from a boat on another model is
//! reported and that boat is not merged; an agent never decides on a
//! fleet it was not configured for; two boats that first meet after the
//! boot's long frames (out of range until then) place each other within
//! two steps, not at the next scheduled Hello; a boat whose radio failed
//! or lost frames in a step says so in its next Report.

mod common;

use std::convert::Infallible;
use std::sync::Arc;

use onboard::boat::model::TractPolicy;
use onboard::no_heap::agent::{Agent, AgentConfig, ConfigError, Event, HelloField, Timing};
use onboard::no_heap::fleet::ViewConfig;
use onboard::no_heap::pilot::{FallbackKind, Pilot};
use onboard::no_heap::planner::PlannerConfig;
use onboard::no_heap::ports::memory::{MemRadio, MemVessel};
use onboard::no_heap::ports::{Charge, ErrorKind, ErrorType, Radio, Vessel};
use onboard::no_heap::world::Map;
use onboard::protocol::{Cell, FleetKey, MAX_FRAME_LEN, RadioHealth};

/// Every frame sent is heard by the other agent at once, except that
/// frames to boat `i` sent before `open_from[i]` ms are lost.
#[derive(Default)]
struct Air {
    to: [Vec<Vec<u8>>; 2],
    open_from: [u64; 2],
}

struct End<'a> {
    air: &'a mut Air,
    me: usize,
}

impl ErrorType for End<'_> {
    type Error = Infallible;
}

impl Radio for End<'_> {
    fn transmit(&mut self, now: u64, frame: &[u8]) -> Result<(), Infallible> {
        let to = 1 - self.me;
        if now >= self.air.open_from[to] {
            self.air.to[to].push(frame.to_vec());
        }
        Ok(())
    }
    fn receive(
        &mut self,
        _now: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Infallible> {
        let inbox = &mut self.air.to[self.me];
        if inbox.is_empty() {
            return Ok(None);
        }
        let f = inbox.remove(0);
        buf[..f.len()].copy_from_slice(&f);
        Ok(Some(f.len()))
    }
}

/// A radio whose every transmission is refused with `kind` and whose
/// receiving fails once, after one good frame.
struct Refusing {
    kind: ErrorKind,
    inbox: Vec<Vec<u8>>,
    failed_receive: bool,
}

impl ErrorType for Refusing {
    type Error = ErrorKind;
}

impl Radio for Refusing {
    fn transmit(&mut self, _now: u64, _frame: &[u8]) -> Result<(), ErrorKind> {
        Err(self.kind)
    }
    fn receive(
        &mut self,
        _now: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, ErrorKind> {
        if let Some(f) = self.inbox.pop() {
            buf[..f.len()].copy_from_slice(&f);
            return Ok(Some(f.len()));
        }
        if !self.failed_receive {
            self.failed_receive = true;
            return Err(ErrorKind::Link);
        }
        Ok(None)
    }
}

/// A helm that takes no waypoint.
struct Stuck(Cell);

impl ErrorType for Stuck {
    type Error = ErrorKind;
}

impl Vessel for Stuck {
    fn position(&mut self) -> Option<Cell> {
        Some(self.0)
    }
    fn charge(&mut self) -> Option<Charge> {
        None
    }
    fn command(&mut self, _waypoint: Cell) -> Result<(), ErrorKind> {
        Err(ErrorKind::Link)
    }
}

fn map14() -> Arc<Map> {
    Arc::from(common::map14())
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

/// An agent on the greedy fallback; idleness saturates at the mission length.
fn agent(config: AgentConfig, map: &Arc<Map>) -> TestAgent {
    let pilot = Pilot::fallback_only(FallbackKind::Greedy);
    let scratch = vec![0.0; pilot.scratch_len(map)];
    let max_idleness = config.mission_steps;
    Agent::new(config, map.clone(), pilot, scratch, max_idleness).unwrap()
}

/// Polls both agents in time order until both are done or the clock
/// reaches `until` ms.
fn run(a: &mut TestAgent, b: &mut TestAgent, air: &mut Air, map: &Map, until: u64) {
    let mut boats = [
        MemVessel::at(map.deploy_cells()[0]),
        MemVessel::at(map.deploy_cells()[1]),
    ];
    let (mut next_a, mut next_b) = (Some(0), Some(0));
    while next_a.is_some() || next_b.is_some() {
        let now = next_a.unwrap_or(u64::MAX).min(next_b.unwrap_or(u64::MAX));
        if now >= until {
            return;
        }
        if next_a == Some(now) {
            next_a = a.poll(
                now,
                &mut End {
                    air: &mut *air,
                    me: 0,
                },
                &mut boats[0],
            );
            boats[0].arrive();
        }
        if next_b == Some(now) {
            next_b = b.poll(
                now,
                &mut End {
                    air: &mut *air,
                    me: 1,
                },
                &mut boats[1],
            );
            boats[1].arrive();
        }
    }
}

#[test]
fn a_peer_on_another_model_is_reported_and_not_merged() {
    let map = map14();
    let mut a = agent(config(0, [1, 2, 3, 4], &map), &map);
    let mut b = agent(config(1, [9, 9, 9, 9], &map), &map);
    run(&mut a, &mut b, &mut Air::default(), &map, u64::MAX);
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

/// Two boats of a 20-step mission whose frames to each other are lost
/// until step `to_a` (to boat 0) and `to_b` (to boat 1): past the 10 steps
/// of long frames after boot, so they first hear short frames they cannot
/// place. Returns both agents at the start of step `at`.
fn first_contact(to_a: u32, to_b: u32, at: u32) -> (TestAgent, TestAgent) {
    let map = map14();
    let make = |me| {
        let mut c = config(me, [1, 2, 3, 4], &map);
        c.mission_steps = 20;
        agent(c, &map)
    };
    let (mut a, mut b) = (make(0), make(1));
    let step = Timing::lora_default().step_ms;
    let mut air = Air {
        open_from: [u64::from(to_a) * step, u64::from(to_b) * step],
        ..Air::default()
    };
    run(&mut a, &mut b, &mut air, &map, u64::from(at) * step);
    (a, b)
}

#[test]
fn boats_that_meet_after_the_boot_frames_exchange_hellos_at_once() {
    // Out of range of each other until step 12; the next scheduled Hello
    // is at step 20. Each answers the first frame it cannot place with its
    // Hello at its next slot (step 13), and places the other from then on.
    // (Boat 1's first slot follows boat 0's: it answers within step 12.)
    let (a, b) = first_contact(12, 12, 14);
    for (me, agent) in [(0, &a), (1, &b)] {
        let peer = 1 - me;
        let known = agent.view().known(peer).map(|(s, _)| s);
        assert!(
            known >= Some(13),
            "boat {me} knows boat {peer} at {known:?}"
        );
        // At most the frames of one step were unplaceable.
        assert!(
            agent.stats().rejected.no_context <= 4,
            "boat {me}: {:?}",
            agent.stats()
        );
    }
    assert!(b.stats().rejected.no_context >= 1, "{:?}", b.stats());
}

#[test]
fn a_boat_that_cannot_place_a_peer_asks_for_its_hello() {
    // Boat 1 heard boat 0 from the start; boat 0 hears boat 1 only from
    // step 12. Boat 1 has no reason to send a Hello, so boat 0's Hello off
    // schedule (step 13) asks for it: boat 1 answers at step 14.
    let (a, b) = first_contact(12, 0, 15);
    let known = a.view().known(1).map(|(s, _)| s);
    assert!(known >= Some(14), "boat 0 knows boat 1 at {known:?}");
    assert_eq!(b.stats().rejected.no_context, 0, "{:?}", b.stats());
    // And it stops there: up to step 19, boat 0 sent two Hellos more than
    // with an open channel (its request, and its answer to boat 1's first
    // Hello, as to any peer heard for the first time), boat 1 one.
    let (a, b) = first_contact(12, 0, 19);
    let (open_a, open_b) = first_contact(0, 0, 19);
    assert_eq!(a.stats().frames_sent, open_a.stats().frames_sent + 2);
    assert_eq!(b.stats().frames_sent, open_b.stats().frames_sent + 1);
    assert!(a.view().known(1).map(|(s, _)| s) >= Some(18));
}

#[test]
fn port_failures_are_counted_and_logged_by_kind_not_swallowed() {
    let map = map14();
    // Boat 1's Hello, sealed by a real agent, is the one frame on air.
    let mut air = Air::default();
    let mut b = agent(config(1, [0; 4], &map), &map);
    let mut boat_b = MemVessel::at(map.deploy_cells()[1]);
    b.poll(
        Timing::lora_default().slot_ms,
        &mut End {
            air: &mut air,
            me: 1,
        },
        &mut boat_b,
    );
    let hello = air.to[0].remove(0);

    let mut a = agent(config(0, [0; 4], &map), &map);
    let mut radio = Refusing {
        kind: ErrorKind::DutyCycle,
        inbox: vec![hello],
        failed_receive: false,
    };
    let mut helm = Stuck(map.deploy_cells()[0]);
    let step = Timing::lora_default().step_ms;
    a.poll(step - 1, &mut radio, &mut helm);
    let stats = *a.stats();
    // Step 0: a Hello and three Reports refused, plus the digest; none counted as sent.
    assert_eq!(stats.frames_sent, 0);
    assert_eq!(stats.transmit_errors, 5, "{stats:?}");
    // The frame before the receive error was merged; the error ended that poll's receiving.
    assert_eq!(stats.frames_accepted, 1);
    assert_eq!(stats.receive_errors, 1);
    // The decision was made, and the helm's refusal is counted too.
    assert_eq!(stats.decisions, 1);
    assert_eq!(stats.command_errors, 1);
    let events: Vec<Event> = std::iter::from_fn(|| a.pop_event()).collect();
    assert!(events.contains(&Event::Radio {
        step: 0,
        kind: ErrorKind::DutyCycle
    }));
    assert!(events.contains(&Event::Radio {
        step: 0,
        kind: ErrorKind::Link
    }));
    assert!(events.contains(&Event::Helm {
        step: 0,
        kind: ErrorKind::Link
    }));
}

/// Boat 0's radio between two agents: its transmissions in
/// `[refuse_from, refuse_until)` ms are refused (every one, or every other
/// one when `every_other`); everything else is as on [`Air`].
struct Flaky<'a> {
    end: End<'a>,
    refuse_from: u64,
    refuse_until: u64,
    every_other: bool,
    tried: &'a mut u32,
}

impl ErrorType for Flaky<'_> {
    type Error = ErrorKind;
}

impl Radio for Flaky<'_> {
    fn transmit(&mut self, now: u64, frame: &[u8]) -> Result<(), ErrorKind> {
        *self.tried += 1;
        let window = (self.refuse_from..self.refuse_until).contains(&now);
        if window && (!self.every_other || self.tried.is_multiple_of(2)) {
            return Err(ErrorKind::Busy);
        }
        let Ok(()) = self.end.transmit(now, frame);
        Ok(())
    }
    fn receive(
        &mut self,
        now: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, ErrorKind> {
        let Ok(r) = self.end.receive(now, buf);
        Ok(r)
    }
}

/// Runs boat 0 on a [`Flaky`] radio refusing in step `refuse_step`, and
/// returns boat 1's `PeerRadio` events.
fn peer_radio_events(refuse_step: u64, every_other: bool) -> Vec<Event> {
    let map = map14();
    let mut a = agent(config(0, [0; 4], &map), &map);
    let mut b = agent(config(1, [0; 4], &map), &map);
    let mut air = Air::default();
    let mut boats = [
        MemVessel::at(map.deploy_cells()[0]),
        MemVessel::at(map.deploy_cells()[1]),
    ];
    let step = Timing::lora_default().step_ms;
    let mut tried = 0;
    let (mut next_a, mut next_b) = (Some(0), Some(0));
    while next_a.is_some() || next_b.is_some() {
        let now = next_a.unwrap_or(u64::MAX).min(next_b.unwrap_or(u64::MAX));
        if next_a == Some(now) {
            let mut radio = Flaky {
                end: End {
                    air: &mut air,
                    me: 0,
                },
                refuse_from: refuse_step * step,
                refuse_until: (refuse_step + 1) * step,
                every_other,
                tried: &mut tried,
            };
            next_a = a.poll(now, &mut radio, &mut boats[0]);
        }
        if next_b == Some(now) {
            let mut radio = End {
                air: &mut air,
                me: 1,
            };
            next_b = b.poll(now, &mut radio, &mut boats[1]);
        }
    }
    std::iter::from_fn(|| b.pop_event())
        .filter(|e| matches!(e, Event::PeerRadio { .. }))
        .collect()
}

#[test]
fn a_radio_that_put_nothing_on_air_is_reported_failing_by_its_next_report() {
    // Boat 0 sends nothing in step 1; its Report of step 2 says so, and
    // its Report of step 3 (a clean step 2 behind it) says it recovered.
    assert_eq!(
        peer_radio_events(1, false),
        [
            Event::PeerRadio {
                peer: 0,
                step: 2,
                radio: RadioHealth::Failing
            },
            Event::PeerRadio {
                peer: 0,
                step: 3,
                radio: RadioHealth::Ok
            },
        ]
    );
}

#[test]
fn a_radio_that_lost_some_frames_is_reported_degraded() {
    assert_eq!(
        peer_radio_events(2, true),
        [
            Event::PeerRadio {
                peer: 0,
                step: 3,
                radio: RadioHealth::Degraded
            },
            Event::PeerRadio {
                peer: 0,
                step: 4,
                radio: RadioHealth::Ok
            },
        ]
    );
}

#[test]
fn a_planner_out_of_time_decides_carefully_and_says_so() {
    let map = map14();
    let pilot =
        Pilot::fallback_only(FallbackKind::Greedy).with_planner(PlannerConfig::default(), 3);
    let scratch = vec![0.0; pilot.scratch_len(&map)];
    let mut a: TestAgent =
        Agent::new(config(0, [0; 4], &map), map.clone(), pilot, scratch, 5).unwrap();
    let mut air = Air::default();
    let mut boat = MemVessel::at(map.deploy_cells()[0]);
    let step = Timing::lora_default().step_ms;
    let mut end = End {
        air: &mut air,
        me: 0,
    };
    a.poll_timed(step - 1, &mut end, &mut boat, &mut || true);
    let stats = *a.stats();
    assert_eq!(stats.planner_decisions, 1);
    assert_eq!(stats.planner_timeouts, 1);
    assert_eq!(stats.careful_decisions, 1);
    let events: Vec<Event> = std::iter::from_fn(|| a.pop_event()).collect();
    assert!(
        events.contains(&Event::PlannerTimedOut { step: 0 }),
        "{events:?}"
    );
    // Its move keeps out of every cell the peer is in or may move into.
    let (moves, marks) = a.last_decision();
    let to = map.target(marks[0].cell, moves[0]).unwrap_or(marks[0].cell);
    let peer = marks[1].cell;
    assert!(
        (i16::from(to.row) - i16::from(peer.row)).abs() > 1
            || (i16::from(to.col) - i16::from(peer.col)).abs() > 1,
        "{to:?} next to {peer:?}"
    );
}

/// When step `k` starts: t0 + k·T (docs/fleet.md).
fn step_start(t: &Timing, k: u64) -> u64 {
    t.t0_ms + k * t.step_ms
}

#[test]
fn a_boat_that_never_had_a_fix_says_so_sends_nothing_and_commands_nothing_until_it_has_one() {
    let map = map14();
    let mut a = agent(config(0, [0; 4], &map), &map);
    let mut radio: MemRadio<64> = MemRadio::new();
    // No fix since boot (the GPS has not locked).
    let mut vessel = MemVessel::default();
    let t = Timing::lora_default();
    let mut next = Some(0);
    while let Some(now) = next.filter(|&n| n < step_start(&t, 2)) {
        next = a.poll(now, &mut radio, &mut vessel);
    }
    let events: Vec<Event> = std::iter::from_fn(|| a.pop_event()).collect();
    assert_eq!(
        events,
        [
            Event::NoPositionYet { step: 0 },
            Event::NoPositionYet { step: 1 }
        ]
    );
    assert_eq!((radio.outbox.len(), vessel.commanded), (0, None));
    assert_eq!(a.stats().decisions, 0);
    // The first fix: it reports and decides from that step on; a fix lost
    // afterwards is the other event (it decides from its last cell).
    vessel.cell = Some(map.deploy_cells()[0]);
    while let Some(now) = next.filter(|&n| n < step_start(&t, 3)) {
        next = a.poll(now, &mut radio, &mut vessel);
    }
    assert!(!radio.outbox.is_empty());
    assert!(vessel.commanded.is_some());
    assert_eq!(a.stats().decisions, 1);
    vessel.cell = None;
    while let Some(now) = next.filter(|&n| n < step_start(&t, 4)) {
        next = a.poll(now, &mut radio, &mut vessel);
    }
    let events: Vec<Event> = std::iter::from_fn(|| a.pop_event()).collect();
    assert!(events.contains(&Event::NoFix { step: 3 }), "{events:?}");
    assert_eq!(a.stats().decisions, 2);
}
