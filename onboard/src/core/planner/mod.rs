//! The fleet planner: a search over the fleet's joint paths for the rest
//! of the mission (up to a horizon), played with the core's step rules,
//! whose objective counts the expected cost of random move failures.
//! Every boat with the same view computes the same plan: the search is
//! seeded from the mission and the step only, and the iteration budget —
//! identical on every boat — decides when it ends.
//!
//! The search: the warm start is the greedy rule played forward (its first
//! step under the careful rule's mask when the view is uncertain); then
//! late-acceptance hill climbing (Burke & Bykov) over joint plans. Each
//! iteration changes one boat's move at one step and either keeps the
//! rest of the plan, lets that boat or the whole fleet re-plan greedily
//! after it, or swaps two of its consecutive moves. The best plan found
//! is returned: never worse than the warm start on the objective.
//!
//! No heap: a [`Planner`] holds its plans and scratch (about 14 KiB).

mod rollout;

pub use rollout::{MAX_HORIZON, Plan, Start, Tail, play};

use protocol::Move;

use crate::core::baseline::{deconflict, greedy_scores};
use crate::core::capacity::{MAX_BOATS, MAX_CELLS};
use crate::core::world::step::marks;
use crate::core::world::{Map, VisitState};

/// What bounds and tunes a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Candidate plans evaluated per decision: what decides, identical on
    /// every boat.
    pub iterations: u32,
    /// Steps looked ahead (capped by the mission's end and [`MAX_HORIZON`]).
    pub horizon: u32,
    /// The chance that a commanded move fails into a random one (the
    /// environment's p).
    pub failure_probability: f32,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            iterations: 3000,
            horizon: 30,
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

/// What a search did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanReport {
    /// The objective of the plan returned.
    pub objective: f32,
    /// The objective of the warm start.
    pub warm_start: f32,
    /// Candidate plans evaluated.
    pub iterations: u32,
    /// Steps looked ahead.
    pub horizon: u32,
    /// The wall-clock cap stopped the search: the warm start's moves were
    /// returned.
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
    /// The plan returned last and its step: one step on, it is a second
    /// warm start (whether or not the fleet followed it).
    kept: Option<(u32, Plan)>,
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
            kept: None,
        }
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Plans the fleet's moves from `start` for the next `steps_left` steps
    /// at most and writes the first joint move into `out` (one per boat).
    /// `seed` is the mission's; the step is mixed in here. `out_of_time`
    /// is asked now and then; once it says yes the search stops and the
    /// warm start's moves are returned (`timed_out`).
    pub fn plan(
        &mut self,
        start: &Start<'_>,
        steps_left: u32,
        mask: Option<FirstStepMask<'_>>,
        seed: u64,
        out_of_time: &mut dyn FnMut() -> bool,
        out: &mut [Move],
    ) -> PlanReport {
        let n = start.boats.len().min(MAX_BOATS).min(out.len());
        let horizon = self
            .config
            .horizon
            .min(steps_left)
            .min(MAX_HORIZON as u32)
            .max(1);
        let len = horizon as usize;
        let map = start.map;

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
        let warm_start = play(start, &mut warm, Tail::Fleet { from: 1 }, &mut self.visits);
        self.current = warm;
        let mut now = warm_start;
        // The last plan, one step on (each boat's moves from where it is).
        if let Some((kt, kept)) = self.kept.take()
            && kt.checked_add(1) == Some(start.t)
            && kept.len >= 2
        {
            let mut shifted = Plan::empty();
            shifted.len = len;
            let have = (kept.len - 1).min(len);
            shifted.moves[..have].copy_from_slice(&kept.moves[1..=have]);
            let masked = mask.is_some_and(|m| m.blocks(map, start, shifted.moves[0][m.boat]));
            if !masked {
                let value = play(
                    start,
                    &mut shifted,
                    Tail::Fleet { from: have },
                    &mut self.visits,
                );
                if value > now {
                    self.current = shifted;
                    now = value;
                }
            }
        }
        self.best = self.current;
        let mut best = now;
        let mut history = [now; LATE_ACCEPTANCE];
        let mut rng = SplitMix64(seed ^ u64::from(start.t).wrapping_mul(0xD1B5_4A32_D192_ED03));
        let live: heapless::Vec<usize, MAX_BOATS> =
            (0..n).filter(|&i| !start.boats[i].dead).collect();

        let mut report = PlanReport {
            objective: warm_start,
            warm_start,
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
            let value = play(start, &mut self.candidate, tail, &mut self.visits);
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
        let chosen = if report.timed_out { warm } else { self.best };
        out[..n].copy_from_slice(&chosen.moves[0][..n]);
        self.kept = Some((start.t, chosen));
        report.objective = if report.timed_out { warm_start } else { best };
        report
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
