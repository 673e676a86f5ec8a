//! The boat's agent, sans-IO: driven like smoltcp, it never reads a clock,
//! a socket or a sensor itself. The caller passes the time and the
//! [`Radio`] and [`Vessel`] in ([`Agent::poll`]) and is told when to call
//! next, so the simulator drives it deterministically on simulated time and
//! the boat binary drives it for real.
//!
//! Step `k` starts at `t0 + k·T` (a shared clock: GNSS time at sea). In it
//! the boat (docs/fleet.md):
//! 1. at the start, reads its position and charge;
//! 2. in its own slots (by id, so the fleet never collides with itself on
//!    air), sends its Report (or its Farewell, when the battery is empty),
//!    and a Hello at boot, every [`HELLO_EVERY`] steps, and at once when
//!    a peer's frames cannot be placed or a peer asks (docs/fleet.md);
//! 3. at the deadline — never waiting on the radio — builds the situation
//!    from its [`FleetView`], lets its [`Pilot`] decide every boat's move
//!    (the shared network's heads and the one conflict rule, avoiding cells
//!    a silent peer may reach) and commands its own next waypoint.
//!
//! Frames are merged whenever the agent is polled.

mod config;
mod report;
mod timing;

pub use config::{AgentConfig, ConfigError};
pub use report::{DecisionSource, Event, HelloField, Rejected, Stats};
pub use timing::Timing;

use protocol::{
    Cell, Error as WireError, Farewell, FarewellReason, FrameView, HISTORY_LEN, Health, Hello,
    MAX_FRAME_LEN, Message, Move, PROTOCOL_VERSION, RadioHealth, Receiver, Report, Trace,
    Transmitter, nearest_step,
};

use crate::no_heap::capacity::{MAX_BOATS, MAX_CELLS};
use crate::no_heap::fleet::{FleetView, PeerStatus};
use crate::no_heap::pilot::{Avoid, Decision, Lookahead, Pilot, PilotError, Situation};
use crate::no_heap::policy::Policy;
use crate::no_heap::ports::{Charge, Error as _, Radio, Vessel};
use crate::no_heap::world::{BoatMark, Map, VisitState};

/// A Hello goes out at boot and then every this many steps.
pub const HELLO_EVERY: u32 = 10;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Sense,
    Transmit(u32),
    Decide,
}

/// What this boat knows of itself.
#[derive(Debug, Clone, Copy)]
struct Own {
    cell: Option<Cell>,
    charge: Option<Charge>,
    history: [Move; HISTORY_LEN],
    dead_at: Option<u32>,
    fallback: bool,
    hello_sent: bool,
    /// The step of our last Hello on air.
    last_hello: Option<u32>,
    /// How our radio did in the last full step (sent in our Reports).
    radio: RadioHealth,
    /// The radio counters at the start of this step.
    radio_mark: RadioMark,
}

/// The agent's radio counters at the start of a step.
#[derive(Debug, Clone, Copy, Default)]
struct RadioMark {
    sent: u32,
    transmit_errors: u32,
    receive_errors: u32,
}

impl RadioMark {
    fn of(stats: &Stats) -> RadioMark {
        RadioMark {
            sent: stats.frames_sent,
            transmit_errors: stats.transmit_errors,
            receive_errors: stats.receive_errors,
        }
    }

    /// How the radio did between `self` and `now`: failing when it tried
    /// and nothing went out, degraded when anything was refused or failed.
    fn health_until(self, now: RadioMark) -> RadioHealth {
        let sent = now.sent.wrapping_sub(self.sent);
        let refused = now.transmit_errors.wrapping_sub(self.transmit_errors);
        let receive = now.receive_errors.wrapping_sub(self.receive_errors);
        if refused > 0 && sent == 0 {
            RadioHealth::Failing
        } else if refused > 0 || receive > 0 {
            RadioHealth::Degraded
        } else {
            RadioHealth::Ok
        }
    }
}

/// One boat's agent: its view of the fleet, its pilot, its radio state.
pub struct Agent<P, S, M> {
    config: AgentConfig,
    map: M,
    view: FleetView,
    pilot: Pilot<P>,
    scratch: S,
    tx: Transmitter,
    rx: Receiver,
    own: Own,
    step: u32,
    /// The first step this boot acts in.
    boot_step: u32,
    phase: Phase,
    /// Silence statuses at the last decision (for edge-triggered events).
    last_status: [PeerStatus; MAX_BOATS],
    /// The joint decision of the last step and the situation it saw.
    last_moves: [Move; MAX_BOATS],
    /// The last step decided and the waypoint sent for it.
    waypoint: Option<(u32, Cell)>,
    last_marks: [BoatMark; MAX_BOATS],
    decision_visits: VisitState,
    blocked: [bool; MAX_CELLS],
    /// The boot epoch each peer last announced.
    peer_epochs: [Option<u16>; MAX_BOATS],
    stats: Stats,
    events: heapless::Deque<Event, 32>,
    finished: bool,
}

impl<P, S, M> core::fmt::Debug for Agent<P, S, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Agent")
            .field("me", &self.config.me)
            .field("step", &self.step)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn hello_field(h: &Hello, config: &AgentConfig, map: &Map) -> Option<HelloField> {
    if h.protocol_version != PROTOCOL_VERSION {
        Some(HelloField::ProtocolVersion)
    } else if h.fleet_id != config.fleet_id {
        Some(HelloField::Fleet)
    } else if h.map_fingerprint != map.short_fingerprint() {
        Some(HelloField::Map)
    } else if h.model_fingerprint != config.model_fingerprint {
        Some(HelloField::Model)
    } else {
        None
    }
}

impl<P: Policy, S: AsMut<[f32]>, M: core::ops::Deref<Target = Map>> Agent<P, S, M> {
    /// An agent for `config` on `map` (a `&'static Map` on bare metal, an
    /// `Arc<Map>` on std), deciding with `pilot`, using `scratch` (at least
    /// `pilot.scratch_len(map)` values) for the observation.
    pub fn new(
        config: AgentConfig,
        map: M,
        pilot: Pilot<P>,
        scratch: S,
        max_idleness: u32,
    ) -> Result<Self, ConfigError> {
        let n = usize::from(config.fleet_size);
        if n == 0 || n > MAX_BOATS || config.me >= config.fleet_size {
            return Err(ConfigError::Fleet {
                me: config.me,
                fleet_size: config.fleet_size,
            });
        }
        if !config.timing.fits(n) {
            return Err(ConfigError::Timing);
        }
        if let Some(agents) = pilot.network_agents()
            && agents != n
        {
            return Err(ConfigError::PilotFleet {
                pilot: agents,
                fleet: n,
            });
        }
        if !config.launch.is_empty()
            && (config.launch.len() != n || config.launch.iter().any(|&c| !map.is_water(c)))
        {
            return Err(ConfigError::Launch);
        }
        let tx = Transmitter::new(config.key.clone(), config.fleet_id, config.me, config.epoch)
            .map_err(|_| ConfigError::Fleet {
                me: config.me,
                fleet_size: config.fleet_size,
            })?;
        let rx = Receiver::new(config.key.clone(), config.fleet_id, config.fleet_size);
        let mut view = FleetView::new(usize::from(config.me), n, max_idleness, config.view);
        for (boat, &cell) in config.launch.iter().enumerate() {
            view.record_position(&map, boat, 0, cell);
        }
        Ok(Agent {
            map,
            view,
            pilot,
            scratch,
            tx,
            rx,
            own: Own {
                cell: None,
                charge: None,
                history: [Move::Stay; HISTORY_LEN],
                dead_at: None,
                fallback: false,
                hello_sent: false,
                last_hello: None,
                radio: RadioHealth::Ok,
                radio_mark: RadioMark::default(),
            },
            step: 0,
            boot_step: 0,
            phase: Phase::Sense,
            last_status: [PeerStatus::Unknown; MAX_BOATS],
            last_moves: [Move::Stay; MAX_BOATS],
            waypoint: None,
            last_marks: [BoatMark {
                cell: Cell::new(u8::MAX, u8::MAX),
                dead: true,
            }; MAX_BOATS],
            decision_visits: VisitState::new(max_idleness),
            blocked: [false; MAX_CELLS],
            peer_epochs: [None; MAX_BOATS],
            stats: Stats::default(),
            events: heapless::Deque::new(),
            finished: false,
            config,
        })
    }

    /// Joins a mission already under way (after a reboot): the first step
    /// this agent will act in is the one containing `now_ms`.
    pub fn join_at(&mut self, now_ms: u64) {
        let t = &self.config.timing;
        let k = now_ms.saturating_sub(t.t0_ms) / t.step_ms;
        self.step = u32::try_from(k).unwrap_or(u32::MAX);
        self.boot_step = self.step;
        self.phase = Phase::Sense;
    }

    pub fn view(&self) -> &FleetView {
        &self.view
    }

    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The oldest event not yet taken.
    pub fn pop_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// The joint decision of the last step and the fleet as this boat saw
    /// it then (for the simulator's divergence and collision reports).
    pub fn last_decision(&self) -> (&[Move], &[BoatMark]) {
        let n = self.view.fleet_size();
        (&self.last_moves[..n], &self.last_marks[..n])
    }

    /// The last step decided and the cell this boat's helm was sent to
    /// for it (`None` before the first decision).
    pub fn waypoint(&self) -> Option<(u32, Cell)> {
        self.waypoint
    }

    /// The step under way (the next to decide); the mission's length once
    /// every step is decided.
    pub fn step(&self) -> u32 {
        self.step
    }

    /// Whether the mission is over for this boat (all steps, or dead).
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// How this boat's radio did in the last full step, by the rule its
    /// Reports carry: failing when it tried and nothing went out, degraded
    /// when anything was refused or failed.
    pub fn radio_health(&self) -> RadioHealth {
        self.own.radio
    }

    /// The rule this boat patrols on when its network cannot decide.
    pub fn fallback_kind(&self) -> crate::no_heap::pilot::FallbackKind {
        self.pilot.fallback_kind()
    }

    fn event(&mut self, e: Event) {
        if self.events.is_full() {
            self.events.pop_front();
        }
        // Not full after the pop.
        let _ = self.events.push_back(e);
    }

    fn phase_time(&self) -> u64 {
        let t = &self.config.timing;
        let start = t.step_start(self.step);
        let n = u64::from(self.config.fleet_size);
        match self.phase {
            Phase::Sense => start,
            Phase::Transmit(r) => {
                start + t.slot_ms * (u64::from(self.config.me) + u64::from(r) * n)
            }
            Phase::Decide => start + t.deadline_ms,
        }
    }

    /// Runs everything due by `now_ms`: merges received frames, then the
    /// phases of the step whose time has come. Returns when to poll next
    /// (`None`: the mission is over for this boat).
    pub fn poll(
        &mut self,
        now_ms: u64,
        radio: &mut impl Radio,
        vessel: &mut impl Vessel,
    ) -> Option<u64> {
        self.poll_timed(now_ms, radio, vessel, &mut || false)
    }

    /// [`Agent::poll`] with a wall-clock cap on the planner: `out_of_time`
    /// says when a decision must stop searching (on simulated time it
    /// never does). The iteration budget decides, identical on every
    /// boat; the cap is a safety net.
    pub fn poll_timed(
        &mut self,
        now_ms: u64,
        radio: &mut impl Radio,
        vessel: &mut impl Vessel,
        out_of_time: &mut dyn FnMut() -> bool,
    ) -> Option<u64> {
        self.receive_all(now_ms, radio);
        while !self.finished && self.phase_time() <= now_ms {
            match self.phase {
                Phase::Sense => {
                    self.sense(vessel);
                    self.phase = Phase::Transmit(0);
                }
                Phase::Transmit(r) => {
                    self.transmit(now_ms, radio);
                    self.phase = if r + 1 < self.config.timing.rounds() {
                        Phase::Transmit(r + 1)
                    } else {
                        Phase::Decide
                    };
                }
                Phase::Decide => {
                    // Frames received up to the deadline count.
                    self.receive_all(now_ms, radio);
                    self.decide(vessel, out_of_time);
                    self.step += 1;
                    self.phase = Phase::Sense;
                    if self.step >= self.config.mission_steps
                        || self.own.dead_at.is_some_and(|d| d < self.step)
                    {
                        self.finished = true;
                    }
                }
            }
        }
        (!self.finished).then(|| self.phase_time())
    }

    fn receive_all(&mut self, now_ms: u64, radio: &mut impl Radio) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        loop {
            match radio.receive(now_ms, &mut buf) {
                Ok(Some(len)) => self.handle_frame(&buf[..len.min(MAX_FRAME_LEN)]),
                Ok(None) => break,
                Err(e) => {
                    // What arrived before stays merged; the rest waits
                    // for the next poll.
                    self.stats.receive_errors += 1;
                    self.event(Event::Radio {
                        step: self.step,
                        kind: e.kind(),
                    });
                    break;
                }
            }
        }
    }

    fn handle_frame(&mut self, bytes: &[u8]) {
        // A frame of our own id never reaches the window: an echo or a replay.
        if FrameView::new_checked(bytes).is_ok_and(|f| f.sender() == self.config.me) {
            self.stats.rejected.own += 1;
            return;
        }
        let frame = match self.rx.open(bytes) {
            Ok(f) => f,
            Err(e) => {
                self.stats.rejected.count(e);
                if e == WireError::DecodeNoSequenceContext {
                    // A fleet boat in range that we never heard a long
                    // frame of (out of range while it sent them): it
                    // cannot place ours either, most likely. Our Hello
                    // gives it our context and, off schedule, asks for its own.
                    self.ask_for_context();
                }
                return;
            }
        };
        let sender = frame.header.sender;
        let boat = usize::from(sender);
        if self.view.is_uncooperative(boat) {
            self.stats.rejected.uncooperative += 1;
            return;
        }
        self.stats.frames_accepted += 1;
        let map = &*self.map;
        match frame.message {
            Message::Report(r) => {
                if let Some(step) = nearest_step(r.step, self.step) {
                    let before = self.view.record(boat).map_or(RadioHealth::Ok, |p| p.radio);
                    let merged = self
                        .view
                        .merge_report(map, boat, frame.header.seq, step, &r);
                    if !merged.stale && r.radio != before {
                        self.event(Event::PeerRadio {
                            peer: sender,
                            step,
                            radio: r.radio,
                        });
                    }
                }
            }
            Message::Farewell(f) => {
                if let Some(step) = nearest_step(f.step, self.step) {
                    self.view.merge_farewell(map, boat, step, f.cell);
                    self.event(Event::PeerFarewell { peer: sender, step });
                }
            }
            Message::Hello(h) => {
                if let Some(what) = hello_field(&h, &self.config, map) {
                    self.view.mark_uncooperative(boat);
                    self.event(Event::HelloMismatch { peer: sender, what });
                } else if self.peer_epochs[boat].is_some_and(|e| e != h.boot_epoch)
                    || self.peer_epochs[boat].is_none() && self.step > 0
                {
                    // A peer (re)joined: answer with our Hello at our next
                    // slot, so it can rebuild our short sequence numbers.
                    self.own.hello_sent = false;
                } else if !self.step.is_multiple_of(HELLO_EVERY) {
                    // A known peer's Hello off schedule: it cannot place
                    // our frames (it asks for our context).
                    self.ask_for_context();
                }
                self.peer_epochs[boat] = Some(h.boot_epoch);
            }
            Message::VisitDigest(d) => {
                if let Some(step) = nearest_step(d.step, self.step) {
                    let raised = self.view.merge_digest(map, step, &d);
                    self.stats.digest_cells_raised += raised as u32;
                }
            }
        }
    }

    fn sense(&mut self, vessel: &mut impl Vessel) {
        let k = self.step;
        // The step that just ended (or, after a join, the time since boot).
        let mark = RadioMark::of(&self.stats);
        self.own.radio = self.own.radio_mark.health_until(mark);
        self.own.radio_mark = mark;
        let fix = vessel.position();
        let previous = self.own.cell;
        match (fix, previous) {
            (None, Some(_)) => self.event(Event::NoFix { step: k }),
            (None, None) => self.event(Event::NoPositionYet { step: k }),
            (Some(_), _) => {}
        }
        let cell = fix.or(previous);
        if let Some(c) = cell {
            let executed = previous
                .and_then(|p| Move::between(p, c))
                .unwrap_or(Move::Stay);
            if k > 0 {
                self.own.history.rotate_right(1);
                self.own.history[0] = executed;
            }
            self.own.cell = Some(c);
            self.view
                .record_position(&self.map, usize::from(self.config.me), k, c);
        }
        self.own.charge = vessel.charge();
        if self.own.dead_at.is_none() && self.own.charge.is_some_and(|c| c.steps_left == 0) {
            self.own.dead_at = Some(k);
            self.view.mark_dead(usize::from(self.config.me), k);
            self.event(Event::BatteryEmpty { step: k });
        }
    }

    fn health(&self) -> Health {
        match (self.own.dead_at, self.own.charge) {
            (Some(_), _) => Health::Dead,
            (None, Some(c)) if c.steps_left <= 1 => Health::Dying,
            (None, Some(c)) if c.percent < 25 => Health::LowBattery,
            _ => Health::Active,
        }
    }

    /// Sends our Hello at our next slot, unless one went out this step or
    /// the last (a request answered by a request stops there).
    fn ask_for_context(&mut self) {
        if self
            .own
            .last_hello
            .is_none_or(|h| self.step.saturating_sub(h) > 1)
        {
            self.own.hello_sent = false;
        }
    }

    fn send(&mut self, now_ms: u64, radio: &mut impl Radio, message: &Message, long: bool) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        match self.tx.seal_as(message, long, &mut buf) {
            Ok(len) => match radio.transmit(now_ms, &buf[..len]) {
                Ok(()) => {
                    self.stats.frames_sent += 1;
                    self.stats.bytes_sent += len as u32;
                }
                Err(e) => {
                    self.stats.transmit_errors += 1;
                    self.event(Event::Radio {
                        step: self.step,
                        kind: e.kind(),
                    });
                }
            },
            Err(_) => self.event(Event::SendFailed { step: self.step }),
        }
    }

    fn transmit(&mut self, now_ms: u64, radio: &mut impl Radio) {
        let k = self.step;
        let Some(cell) = self.own.cell else {
            return;
        };
        let first_slot = matches!(self.phase, Phase::Transmit(0));
        if let Phase::Transmit(r) = self.phase
            && r >= self.config.timing.repeats
        {
            // The digest round: one chunk, cycling over the map by step.
            if self.own.dead_at.is_none() {
                let chunks = FleetView::digest_chunks(&self.map).max(1);
                let chunk = self.view.digest_chunk(&self.map, k, k as usize % chunks);
                self.send(now_ms, radio, &Message::VisitDigest(chunk), false);
            }
            return;
        }
        if first_slot && (!self.own.hello_sent || k.is_multiple_of(HELLO_EVERY)) {
            let hello = Message::Hello(Hello {
                protocol_version: PROTOCOL_VERSION,
                fleet_id: self.config.fleet_id,
                boot_epoch: self.tx.epoch(),
                model_fingerprint: self.config.model_fingerprint,
                map_fingerprint: self.map.short_fingerprint(),
            });
            self.send(now_ms, radio, &hello, true);
            self.own.hello_sent = true;
            self.own.last_hello = Some(k);
        }
        let message = match self.own.dead_at {
            Some(d) if d == k => Message::Farewell(Farewell {
                step: k as u8,
                cell,
                reason: FarewellReason::BatteryEmpty,
            }),
            Some(_) => return,
            None => Message::Report(Report {
                step: k as u8,
                cell,
                battery: self
                    .own
                    .charge
                    .map_or(u8::MAX, |c| c.steps_left.min(254) as u8),
                trace: Trace {
                    health: self.health(),
                    fallback: self.own.fallback,
                    // Reports precede the step's decision: no commitment yet.
                    next: Move::Stay,
                    history: self.own.history,
                },
                radio: self.own.radio,
            }),
        };
        // For the first steps after boot the first copy goes in the long
        // form (20 bytes, not 17): a peer that missed every long frame so
        // far could not place our short sequence numbers until our next Hello.
        let long = first_slot && k < self.boot_step + HELLO_EVERY;
        self.send(now_ms, radio, &message, long);
    }

    /// The step's decision, at its deadline: who of the fleet is silent,
    /// the fleet as this boat sees it, every boat's move by the pilot
    /// (carefully, by the fallback, when the planner ran out of time), the
    /// counters, and this boat's waypoint to the helm.
    fn decide(&mut self, vessel: &mut impl Vessel, out_of_time: &mut dyn FnMut() -> bool) {
        let k = self.step;
        if self.own.dead_at.is_some() || k >= self.config.mission_steps {
            return;
        }
        // No cell ever (no fix since boot): nothing to decide from.
        let Some(cell) = self.own.cell else {
            return;
        };
        let silent = self.note_peers(k);
        let (marks, careful) = self.see_fleet(k);
        let (moves, decision, timed_out) = self.plan(k, &marks, careful, out_of_time);
        self.tally(k, &decision, silent, careful, timed_out);
        self.commit(k, cell, moves, marks, vessel);
    }

    /// Each peer's silence status at step `k`, its changes said once;
    /// whether any peer is silent or suspect.
    fn note_peers(&mut self, k: u32) -> bool {
        let me = usize::from(self.config.me);
        let mut silent = false;
        for boat in 0..self.view.fleet_size() {
            let status = self.view.status(boat, k);
            let was = self.last_status[boat];
            let peer = boat as u8;
            match status {
                PeerStatus::Silent(_) => silent = true,
                PeerStatus::Suspect(_) => {
                    silent = true;
                    if !matches!(was, PeerStatus::Suspect(_)) {
                        self.event(Event::PeerSuspect { peer, step: k });
                    }
                }
                PeerStatus::Dead if !matches!(was, PeerStatus::Dead) && boat != me => {
                    let announced = self
                        .view
                        .record(boat)
                        .is_some_and(|r| r.health == Health::Dead)
                        || self.view.farewell(boat).is_some();
                    if !announced {
                        self.event(Event::PeerPresumedDead { peer, step: k });
                    }
                }
                _ => {}
            }
            self.last_status[boat] = status;
        }
        silent
    }

    /// The fleet as this boat believes it at step `k`: every boat's mark,
    /// the shared visit state (into `decision_visits`) and the cells a
    /// silent peer may reach (into `blocked`); whether any are blocked
    /// (then the careful rule applies).
    fn see_fleet(&mut self, k: u32) -> ([BoatMark; MAX_BOATS], bool) {
        let map = &*self.map;
        let mut marks = [BoatMark {
            cell: Cell::new(u8::MAX, u8::MAX),
            dead: true,
        }; MAX_BOATS];
        self.view
            .situation(map, k, &mut marks, &mut self.decision_visits);
        let careful = self.view.uncertain_cells(map, k, &mut self.blocked);
        (marks, careful)
    }

    /// Every boat's move at step `k` by the pilot; when the planner ran
    /// out of time, this boat's own move is its fallback's, keeping out of
    /// every cell a peer may reach (its warm start may differ from what
    /// the peers planned). Returns the moves, the pilot's decision and
    /// whether it timed out.
    fn plan(
        &mut self,
        k: u32,
        marks: &[BoatMark; MAX_BOATS],
        careful: bool,
        out_of_time: &mut dyn FnMut() -> bool,
    ) -> ([Move; MAX_BOATS], Decision<PilotError<P::Error>>, bool) {
        let me = usize::from(self.config.me);
        let n = self.view.fleet_size();
        let map = &*self.map;
        let avoid = careful.then_some(Avoid {
            boat: me,
            cells: &self.blocked,
        });
        let situation = Situation {
            map,
            visits: &self.decision_visits,
            t: k,
            boats: &marks[..n],
            avoid,
        };
        let mut batteries = [None; MAX_BOATS];
        for (boat, b) in batteries.iter_mut().enumerate().take(n) {
            *b = if boat == me {
                self.own.charge.map(|c| c.steps_left)
            } else {
                self.view.record(boat).and_then(|r| steps_left(r.battery))
            };
        }
        let ahead = Lookahead {
            steps_left: self.config.mission_steps.saturating_sub(k),
            batteries: &batteries[..n],
        };
        let mut moves = [Move::Stay; MAX_BOATS];
        let decision = self.pilot.decide_ahead(
            &situation,
            &ahead,
            self.scratch.as_mut(),
            &mut moves[..n],
            out_of_time,
        );
        let timed_out = matches!(&decision, Decision::Planner { report, .. } if report.timed_out);
        if timed_out {
            let mut cells = self.blocked;
            FleetView::reachable_by_peers(map, &marks[..n], me, &mut cells);
            let careful_situation = Situation {
                avoid: Some(Avoid {
                    boat: me,
                    cells: &cells,
                }),
                ..situation
            };
            let mut own = [Move::Stay; MAX_BOATS];
            self.pilot
                .decide_fallback(&careful_situation, &marks[..n], &mut own[..n]);
            moves[me] = own[me];
        }
        (moves, decision, timed_out)
    }

    /// The step's counters and events: who decided, carefully or not, with
    /// peers silent or not; whether the next Reports say "fallback".
    fn tally(
        &mut self,
        k: u32,
        decision: &Decision<PilotError<P::Error>>,
        silent: bool,
        careful: bool,
        timed_out: bool,
    ) {
        self.stats.decisions += 1;
        if silent {
            self.stats.decisions_with_silent_peers += 1;
        }
        if timed_out {
            self.event(Event::PlannerTimedOut { step: k });
            self.stats.planner_timeouts += 1;
        }
        if careful || timed_out {
            self.stats.careful_decisions += 1;
        }
        match decision {
            Decision::Planner { network_error, .. } => {
                self.stats.planner_decisions += 1;
                self.own.fallback = false;
                if network_error.is_some() {
                    self.event(Event::NetworkFailed { step: k });
                }
            }
            Decision::Network => {
                self.stats.network_decisions += 1;
                self.own.fallback = false;
            }
            Decision::Fallback(_) => {
                self.stats.fallback_decisions += 1;
                self.own.fallback = true;
            }
            Decision::NetworkFailed { .. } => {
                self.stats.fallback_decisions += 1;
                self.own.fallback = true;
                self.event(Event::NetworkFailed { step: k });
            }
        }
    }

    /// The joint plan recorded (the view predicts peers by it), and this
    /// boat's next waypoint to the helm: the cell its move leads to.
    fn commit(
        &mut self,
        k: u32,
        cell: Cell,
        moves: [Move; MAX_BOATS],
        marks: [BoatMark; MAX_BOATS],
        vessel: &mut impl Vessel,
    ) {
        let me = usize::from(self.config.me);
        let n = self.view.fleet_size();
        self.view.record_plan(k, &moves[..n]);
        self.last_moves = moves;
        self.last_marks = marks;
        let waypoint = self.map.target(cell, moves[me]).unwrap_or(cell);
        self.waypoint = Some((k, waypoint));
        if let Err(e) = vessel.command(waypoint) {
            self.stats.command_errors += 1;
            self.event(Event::Helm {
                step: k,
                kind: e.kind(),
            });
        }
    }
}

/// The moves a Report's battery byte says are left (255: no monitor).
fn steps_left(battery: u8) -> Option<u32> {
    (battery != u8::MAX).then_some(u32::from(battery))
}
