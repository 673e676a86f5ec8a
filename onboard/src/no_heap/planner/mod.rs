//! The fleet planner: a search over the fleet's joint paths for the next
//! steps (the horizon), played with the core's step rules, whose objective
//! counts the expected cost of random move failures (and may discount the
//! far steps).
//! Every boat with the same view computes the same plan: the search is
//! seeded from the mission and the step only, and the iteration budget —
//! identical on every boat — decides when it ends.
//!
//! The search: the warm start is the greedy rule played forward (its first
//! step under the careful rule's mask when the view is uncertain), or a
//! joint first move the caller offers (the network's) with the greedy rule
//! after it, whichever scores better; then late-acceptance hill climbing
//! (Burke & Bykov) over joint plans. On a boat nothing but the view, the
//! mission's seed and the step goes in: no plan is carried from step to
//! step, since two boats whose views differed once would then plan apart on
//! equal views. A teacher that plans from the ground truth alone (one view,
//! nothing to disagree with) may offer the plan it chose one step before
//! ([`Planner::carried`]) as a third warm start: a fleet that keeps to its
//! plan instead of re-deciding it from scratch. Each iteration changes one
//! boat's move at one step and either keeps the rest of the plan, lets that
//! boat or the whole fleet re-plan greedily after it, or swaps two of its
//! consecutive moves. The best plan found is returned: never worse than the
//! warm start on the objective.
//!
//! No heap: a [`Planner`] holds its plans and scratch (under 16 KiB).

mod rollout;

pub use rollout::{MAX_HORIZON, Plan, Start, Tail, play, play_discounted};

use protocol::Move;

use crate::no_heap::baseline::{deconflict, greedy_scores};
use crate::no_heap::capacity::{MAX_BOATS, MAX_CELLS};
use crate::no_heap::world::step::marks;
use crate::no_heap::world::{Map, VisitState};

/// What bounds and tunes a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Candidate plans evaluated per decision: what decides, identical on
    /// every boat.
    pub iterations: u32,
    /// Steps looked ahead (capped by the mission's end and [`MAX_HORIZON`]).
    pub horizon: u32,
    /// The weight of step `k` ahead is `discount`^k (in (0, 1]; 1: every
    /// step counts fully).
    pub discount: f32,
    /// The chance that a commanded move fails into a random one (the
    /// environment's p).
    pub failure_probability: f32,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            iterations: 3000,
            horizon: 16,
            discount: 0.9,
            failure_probability: 0.05,
        }
    }
}

/// Cells (by index) one boat must not move into at the first step (the
/// careful rule, when the view of a peer is uncertain).
#[derive(Debug, Clone, Copy)]
pub struct FirstStepMask<'a> {
    pub boat: usize,
    pub cells: &'a [bool; MAX_CELLS],
}

impl FirstStepMask<'_> {
    fn blocks(&self, map: &Map, start: &Start<'_>, m: Move) -> bool {
        start
            .boats
            .get(self.boat)
            .and_then(|b| map.target(b.cell, m))
            .and_then(|c| map.index(c))
            .is_some_and(|i| self.cells[i])
    }
}

/// What a search is asked, besides where the fleet stands.
#[derive(Debug, Clone, Copy)]
pub struct PlanRequest<'a> {
    /// Steps left in the mission, this one included (the horizon's cap).
    pub steps_left: u32,
    /// The careful rule's cells for one boat's first move, if any.
    pub mask: Option<FirstStepMask<'a>>,
    /// The mission's seed (the step is mixed in by the planner).
    pub seed: u64,
    /// A joint first move to warm-start from (one per boat, e.g. the
    /// network's), the greedy rule after it; `None`: greedy only.
    pub first: Option<&'a [Move]>,
    /// The plan chosen one step before, one step on ([`Planner::carried`]),
    /// the greedy rule after its end: a third warm start. For a teacher on
    /// the ground truth only; a boat passes `None` (see the module's
    /// documentation).
    pub carried: Option<&'a Plan>,
}

/// Which warm start the search began from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WarmStart {
    /// The greedy rule played forward.
    Greedy,
    /// The offered first move ([`PlanRequest::first`]), then greedy.
    Offered,
    /// The plan carried from the step before ([`PlanRequest::carried`]).
    Carried,
}

/// What a search did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanReport {
    /// The objective of the plan returned.
    pub objective: f32,
    /// The objective of the better warm start.
    pub warm_start: f32,
    /// Which warm start that was.
    pub warm: WarmStart,
    /// Candidate plans evaluated.
    pub iterations: u32,
    /// Steps looked ahead.
    pub horizon: u32,
    /// The wall-clock cap stopped the search: the better warm start's
    /// moves were returned.
    pub timed_out: bool,
}

/// A fleet planner with its buffers.
#[derive(Clone)]
pub struct Planner {
    config: PlannerConfig,
    current: Plan,
    candidate: Plan,
    best: Plan,
    visits: VisitState,
}

impl core::fmt::Debug for Planner {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Planner")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

/// History length of the late-acceptance rule.
const LATE_ACCEPTANCE: usize = 32;
/// The clock is asked once per this many iterations.
const CLOCK_EVERY: u32 = 16;

impl Planner {
    pub fn new(config: PlannerConfig) -> Planner {
        Planner {
            config,
            current: Plan::empty(),
            candidate: Plan::empty(),
            best: Plan::empty(),
            visits: VisitState::new(1),
        }
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Plans the fleet's moves from `start` for the next
    /// `request.steps_left` steps at most and writes the first joint move
    /// into `out` (one per boat). `out_of_time` is asked now and then; once
    /// it says yes the search stops and the better warm start's moves are
    /// returned (`timed_out`).
    pub fn plan(
        &mut self,
        start: &Start<'_>,
        request: &PlanRequest<'_>,
        out_of_time: &mut dyn FnMut() -> bool,
        out: &mut [Move],
    ) -> PlanReport {
        let n = start.boats.len().min(MAX_BOATS).min(out.len());
        let horizon = self
            .config
            .horizon
            .min(request.steps_left)
            .min(MAX_HORIZON as u32)
            .max(1);
        let len = horizon as usize;
        let discount = self.config.discount;
        let map = start.map;
        let mask = request.mask;

        // The warm start: greedy, its first step masked, played forward.
        let mut warm = Plan::empty();
        warm.len = len;
        let marks = marks(&start.boats[..n]);
        let mut scores = [[f32::NAN; 8]; MAX_BOATS];
        greedy_scores(map, start.visits, start.t, &marks[..n], &mut scores[..n]);
        if let Some(mask) = mask
            && let Some(row) = scores.get_mut(mask.boat)
        {
            for (a, m) in Move::ACTIONS.into_iter().enumerate() {
                if mask.blocks(map, start, m) {
                    row[a] = f32::NAN;
                }
            }
        }
        deconflict(map, &marks[..n], &scores[..n], &mut warm.moves[0][..n]);
        let mut warm_start = play_discounted(
            start,
            &mut warm,
            Tail::Fleet { from: 1 },
            discount,
            &mut self.visits,
        );
        let mut which = WarmStart::Greedy;
        // Another warm start, `from` its first steps on greedy: kept if
        // it scores better.
        let mut consider = |mut plan: Plan, from: usize, kind: WarmStart| {
            let tail = Tail::Fleet { from };
            let value = play_discounted(start, &mut plan, tail, discount, &mut self.visits);
            if value > warm_start {
                warm = plan;
                warm_start = value;
                which = kind;
            }
        };
        // Whether the careful rule's mask forbids a joint first move.
        let blocked = |first: &[Move]| {
            mask.is_some_and(|m| first.get(m.boat).is_some_and(|&f| m.blocks(map, start, f)))
        };
        // The offered first move (unless the mask forbids it).
        if let Some(first) = request.first
            && first.len() >= n
            && !blocked(first)
        {
            let mut offered = Plan::empty();
            offered.len = len;
            offered.moves[0][..n].copy_from_slice(&first[..n]);
            consider(offered, 1, WarmStart::Offered);
        }
        // The carried plan, as far as it reaches (the same).
        if let Some(carried) = request.carried
            && carried.len > 0
            && !blocked(&carried.moves[0])
        {
            let keep = carried.len.min(len);
            let mut kept = Plan::empty();
            kept.len = len;
            kept.moves[..keep].copy_from_slice(&carried.moves[..keep]);
            consider(kept, keep, WarmStart::Carried);
        }
        self.current = warm;
        let mut now = warm_start;
        self.best = self.current;
        let mut best = now;
        let mut history = [now; LATE_ACCEPTANCE];
        let mut rng =
            SplitMix64(request.seed ^ u64::from(start.t).wrapping_mul(0xD1B5_4A32_D192_ED03));
        let live: heapless::Vec<usize, MAX_BOATS> =
            (0..n).filter(|&i| !start.boats[i].dead).collect();

        let mut report = PlanReport {
            objective: warm_start,
            warm_start,
            warm: which,
            iterations: 0,
            horizon,
            timed_out: false,
        };
        if live.is_empty() {
            out[..n].copy_from_slice(&warm.moves[0][..n]);
            return report;
        }
        for it in 0..self.config.iterations {
            if it % CLOCK_EVERY == 0 && out_of_time() {
                report.timed_out = true;
                break;
            }
            report.iterations = it + 1;
            let boat = live[rng.below(live.len())];
            let k = rng.below(len).min(rng.below(len));
            self.candidate = self.current;
            let c = &mut self.candidate;
            let tail = match rng.below(4) {
                0 => {
                    c.moves[k][boat] = random_move(&mut rng);
                    Tail::None
                }
                1 => {
                    c.moves[k][boat] = random_move(&mut rng);
                    Tail::Boat { boat, from: k + 1 }
                }
                2 => {
                    c.moves[k][boat] = random_move(&mut rng);
                    Tail::Fleet { from: k + 1 }
                }
                _ => {
                    if k + 1 < len {
                        let (a, b) = (c.moves[k][boat], c.moves[k + 1][boat]);
                        c.moves[k][boat] = b;
                        c.moves[k + 1][boat] = a;
                    }
                    Tail::None
                }
            };
            if let Some(mask) = mask
                && mask.blocks(map, start, self.candidate.moves[0][mask.boat])
            {
                continue;
            }
            let value =
                play_discounted(start, &mut self.candidate, tail, discount, &mut self.visits);
            let slot = it as usize % LATE_ACCEPTANCE;
            if value >= now || value >= history[slot] {
                self.current = self.candidate;
                now = value;
                if value > best {
                    best = value;
                    self.best = self.current;
                }
            }
            history[slot] = now;
        }
        if report.timed_out {
            self.best = warm;
            best = warm_start;
        }
        out[..n].copy_from_slice(&self.best.moves[0][..n]);
        report.objective = best;
        report
    }

    /// What each first move of each boat is worth to the plan the last
    /// [`Planner::plan`] from `start` chose: `out[i][a]` is the best
    /// objective of three plans whose first step is the chosen one with
    /// boat `i`'s move changed to `Move::ACTIONS[a]` — the rest of the plan
    /// kept, boat `i` re-planning greedily after it, the whole fleet
    /// re-planning greedily after it. A lower bound on what a search given
    /// that first move would find; the chosen move's entry is at least the
    /// plan's objective. NaN for a dead boat, and for every boat before any
    /// plan. The careful rule's mask is not applied: for a teacher that
    /// plans from the ground truth (labels richer than the chosen move).
    pub fn first_move_values(&mut self, start: &Start<'_>, out: &mut [[f32; 8]]) {
        let n = start.boats.len().min(MAX_BOATS);
        for (i, row) in out.iter_mut().enumerate() {
            *row = [f32::NAN; 8];
            if i >= n || start.boats[i].dead || self.best.len == 0 {
                continue;
            }
            let tails = [
                Tail::None,
                Tail::Boat { boat: i, from: 1 },
                Tail::Fleet { from: 1 },
            ];
            for (a, m) in Move::ACTIONS.into_iter().enumerate() {
                for tail in tails {
                    self.candidate = self.best;
                    self.candidate.moves[0][i] = m;
                    let value = play_discounted(
                        start,
                        &mut self.candidate,
                        tail,
                        self.config.discount,
                        &mut self.visits,
                    );
                    if row[a].is_nan() || value > row[a] {
                        row[a] = value;
                    }
                }
            }
        }
    }

    /// The plan the last [`Planner::plan`] chose, one step on: its moves
    /// from the second step, one step shorter (empty after a one-step plan
    /// or before any). What a teacher offers as [`PlanRequest::carried`]
    /// at the next step of the same episode.
    pub fn carried(&self) -> Plan {
        let mut next = Plan::empty();
        next.len = self.best.len.saturating_sub(1);
        next.moves[..next.len].copy_from_slice(&self.best.moves[1..=next.len]);
        next
    }
}

/// Any of the 9 moves, uniformly.
fn random_move(rng: &mut SplitMix64) -> Move {
    Move::from_code(rng.below(9) as u8).unwrap_or(Move::Stay)
}

/// SplitMix64 (Steele, Lea & Flood 2014): a few lines, no dependency, and
/// the same stream on every boat for the same seed.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n` ≥ 1; Lemire's multiply-shift, bias < 2⁻³²
    /// for the small `n` used here).
    fn below(&mut self, n: usize) -> usize {
        ((self.next() >> 32).wrapping_mul(n as u64) >> 32) as usize
    }
}
