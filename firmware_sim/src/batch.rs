//! Many environments stepped at once, with observations written into one
//! contiguous buffer: the form the trainer's binding uses.
//!
//! Layout: moves are `[batch, agents]` move codes (0..8 in the model's
//! action order, 8 = stay); rewards `[batch, agents]`; observations `[batch, C, H, W]`
//! for the shared view or `[batch, agents, C, H, W]` for the per-boat (ego)
//! views of IDQL. An environment that finishes its mission is reset at
//! once with the next episode seed (`episode_seed(seed, k)`, k counting
//! episodes in the order they start), and the observation written for it
//! is the new episode's first one; `dones` tells which. `fields` writes
//! `[batch, 2, H, W]`: each cell's idleness share and current importance,
//! the two numbers whose product the image's gray shows (for diagnostics).

use std::sync::Arc;

use onboard::no_heap::world::Map;
use onboard::no_heap::world::observation::View;
use onboard::no_heap::world::reward::mean_weighted_idleness;
use protocol::Move;

use crate::env::{ConfigError, Env, EnvConfig, episode_seed};
use crate::policy::{PlannerPolicy, RolloutPolicy, SimPolicy};
use onboard::no_heap::world::step::StepOutcome;

/// Planes of [`BatchEnv::fields`]: idleness and importance.
pub const FIELD_PLANES: usize = 2;

/// Which observations the batch writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatchView {
    /// One shared image per environment.
    Shared,
    /// One ego image per boat per environment.
    PerBoat,
}

/// Why a batched call was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BatchError {
    /// A buffer has the wrong length.
    Length {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A move code outside 0..=8.
    Action { index: usize, value: i64 },
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Length {
                what,
                expected,
                got,
            } => write!(f, "{what}: expected {expected} values, got {got}"),
            BatchError::Action { index, value } => {
                write!(
                    f,
                    "action {value} at position {index} is not a move code (0..=8)"
                )
            }
        }
    }
}

impl std::error::Error for BatchError {}

/// `batch` environments on one map.
#[derive(Debug, Clone)]
pub struct BatchEnv {
    envs: Vec<Env>,
    /// The episode seed each environment was last reset with.
    episode_seeds: Vec<u64>,
    seed: u64,
    episodes_started: u64,
    view: BatchView,
    /// Episode rewards, collisions and illegal moves so far, per environment.
    running: Vec<Running>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Running {
    reward: f32,
    collisions: u32,
    illegal: u32,
}

/// Per-environment summary of an episode that just ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finished {
    pub env: usize,
    /// R (eq. 7) of the episode.
    pub total_reward: f32,
    /// μ (eq. 8) at its end.
    pub mu: f32,
    pub collisions: u32,
    pub illegal: u32,
}

fn check(what: &'static str, expected: usize, got: usize) -> Result<(), BatchError> {
    if expected == got {
        Ok(())
    } else {
        Err(BatchError::Length {
            what,
            expected,
            got,
        })
    }
}

impl BatchEnv {
    pub fn new(
        map: Arc<Map>,
        cfg: EnvConfig,
        batch: usize,
        seed: u64,
        view: BatchView,
    ) -> Result<BatchEnv, ConfigError> {
        let mut envs = Vec::with_capacity(batch);
        let episode_seeds: Vec<u64> = (0..batch as u64).map(|k| episode_seed(seed, k)).collect();
        for &s in &episode_seeds {
            envs.push(Env::new(map.clone(), cfg.clone(), s)?);
        }
        Ok(BatchEnv {
            envs,
            episode_seeds,
            seed,
            episodes_started: batch as u64,
            view,
            running: vec![Running::default(); batch],
        })
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    pub fn agents(&self) -> usize {
        self.envs.first().map_or(0, |e| e.config().agents)
    }

    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Which observations the batch writes.
    pub fn view(&self) -> BatchView {
        self.view
    }

    /// Values of one environment's observation.
    pub fn observation_stride(&self) -> usize {
        let one = self.envs.first().map_or(0, Env::observation_len);
        match self.view {
            BatchView::Shared => one,
            BatchView::PerBoat => one * self.agents(),
        }
    }

    /// Writes every environment's current observation.
    pub fn observe(&self, out: &mut [f32]) -> Result<(), BatchError> {
        let stride = self.observation_stride();
        check("observations", stride * self.len(), out.len())?;
        for (env, chunk) in self.envs.iter().zip(out.chunks_mut(stride)) {
            write_views(env, self.view, chunk);
        }
        Ok(())
    }

    /// Values of one environment's field planes ([`BatchEnv::fields`]).
    pub fn field_stride(&self) -> usize {
        FIELD_PLANES * self.envs.first().map_or(0, |e| e.map().len())
    }

    /// Writes every environment's field, the two numbers the image's gray
    /// holds as one product, apart: `[batch, 2, rows, cols]`, plane 0 the
    /// idleness as a share of its maximum (W / max W, in [0, 1]) and plane
    /// 1 the current (depleted) importance, both 0 on land.
    pub fn fields(&self, out: &mut [f32]) -> Result<(), BatchError> {
        let stride = self.field_stride();
        check("fields", stride * self.len(), out.len())?;
        // `max(1)`: an empty batch has stride 0, which `chunks_mut` refuses.
        for (env, chunk) in self.envs.iter().zip(out.chunks_mut(stride.max(1))) {
            let (map, visits, t) = (env.map(), env.visits(), env.t());
            let (idleness, importance) = chunk.split_at_mut(map.len());
            for (i, (w, v)) in idleness.iter_mut().zip(importance).enumerate() {
                (*w, *v) = if map.is_water_index(i) {
                    (visits.idleness_fraction(i, t), visits.importance(map, i))
                } else {
                    (0.0, 0.0)
                };
            }
        }
        Ok(())
    }

    /// Starts every environment on a fresh episode.
    pub fn reset(&mut self) {
        for k in 0..self.envs.len() {
            self.restart(k);
        }
    }

    fn restart(&mut self, k: usize) {
        let seed = episode_seed(self.seed, self.episodes_started);
        self.episodes_started += 1;
        self.envs[k].reset(seed);
        self.episode_seeds[k] = seed;
        self.running[k] = Running::default();
    }

    /// Steps every environment with its row of `actions`; writes rewards,
    /// done flags and the next observations; resets finished ones.
    /// Returns the environments whose episode ended, with their return.
    pub fn step(
        &mut self,
        actions: &[i64],
        rewards: &mut [f32],
        dones: &mut [bool],
        observations: &mut [f32],
    ) -> Result<Vec<Finished>, BatchError> {
        let n = self.agents();
        let b = self.len();
        check("actions", b * n, actions.len())?;
        check("rewards", b * n, rewards.len())?;
        check("dones", b, dones.len())?;
        check(
            "observations",
            self.observation_stride() * b,
            observations.len(),
        )?;
        check_codes(actions)?;
        let stride = self.observation_stride();
        let mut finished = Vec::new();
        let mut moves = vec![Move::Stay; n];
        for k in 0..b {
            read_codes(&actions[k * n..(k + 1) * n], &mut moves);
            let outcome: StepOutcome =
                self.envs[k].step(&moves).map_err(|_| BatchError::Length {
                    what: "moves",
                    expected: n,
                    got: moves.len(),
                })?;
            rewards[k * n..(k + 1) * n].copy_from_slice(&outcome.rewards[..n]);
            let run = &mut self.running[k];
            run.reward += outcome.rewards[..n].iter().sum::<f32>();
            for e in &outcome.events[..n] {
                run.collisions += u32::from(e.collision.is_some());
                run.illegal += u32::from(e.illegal);
            }
            let done = self.envs[k].done();
            dones[k] = done;
            if done {
                let env = &self.envs[k];
                finished.push(Finished {
                    env: k,
                    total_reward: run.reward,
                    mu: mean_weighted_idleness(env.map(), env.visits(), env.t()),
                    collisions: run.collisions,
                    illegal: run.illegal,
                });
                self.restart(k);
            }
            write_views(
                &self.envs[k],
                self.view,
                &mut observations[k * stride..(k + 1) * stride],
            );
        }
        Ok(finished)
    }
}

impl BatchEnv {
    /// Turns per-boat scores (`[batch, agents, 8]`, e.g. a network's
    /// Q-values) into move codes `[batch, agents]` with the boats' one
    /// conflict rule ([`onboard::no_heap::baseline::deconflict`]).
    pub fn decide(&self, scores: &[f32], out: &mut [i64]) -> Result<(), BatchError> {
        let n = self.agents();
        check("scores", self.len() * n * 8, scores.len())?;
        check("moves", self.len() * n, out.len())?;
        let mut rows = [[0.0f32; 8]; onboard::no_heap::capacity::MAX_BOATS];
        let mut moves = [Move::Stay; onboard::no_heap::capacity::MAX_BOATS];
        for (k, env) in self.envs.iter().enumerate() {
            for (i, row) in rows.iter_mut().enumerate().take(n) {
                row.copy_from_slice(&scores[(k * n + i) * 8..(k * n + i + 1) * 8]);
            }
            let marks = env.marks();
            onboard::no_heap::baseline::deconflict(
                env.map(),
                &marks[..n],
                &rows[..n],
                &mut moves[..n],
            );
            write_codes(&moves[..n], &mut out[k * n..(k + 1) * n]);
        }
        Ok(())
    }
}

impl BatchEnv {
    /// Which of the 8 moves (`Move::ACTIONS` order) each boat may take now,
    /// into `out` (`[batch, agents, 8]`): the move stays on the water. A
    /// dead boat, or one with no such move, has none.
    pub fn legal_moves(&self, out: &mut [bool]) -> Result<(), BatchError> {
        let n = self.agents();
        check("legal moves", self.len() * n * 8, out.len())?;
        for (env, rows) in self.envs.iter().zip(out.chunks_mut(n * 8)) {
            for (boat, row) in env.boats().iter().zip(rows.chunks_mut(8)) {
                for (slot, m) in row.iter_mut().zip(Move::ACTIONS) {
                    *slot = !boat.dead && env.map().target(boat.cell, m).is_some();
                }
            }
        }
        Ok(())
    }
}

impl BatchEnv {
    /// The rollout planner's move codes `[batch, agents]` for every
    /// environment, each planned with its episode's seed: the moves
    /// `firmware_sim evaluate --policy rollout:K` makes in that episode.
    pub fn rollout_moves(
        &self,
        planner: &mut RolloutPolicy,
        out: &mut [i64],
    ) -> Result<(), BatchError> {
        let n = self.agents();
        check("moves", self.len() * n, out.len())?;
        let mut moves = [Move::Stay; onboard::no_heap::capacity::MAX_BOATS];
        for (k, env) in self.envs.iter().enumerate() {
            planner.reset(env, self.episode_seeds[k]);
            planner.act(env, &mut moves[..n]);
            write_codes(&moves[..n], &mut out[k * n..(k + 1) * n]);
        }
        Ok(())
    }
}

impl BatchEnv {
    /// The fleet planner's move codes for every environment into `out`
    /// (`[batch, agents]`, 8 = stay), `planners[k]` planning environment
    /// `k` with its episode's seed (a carrying one,
    /// [`PlannerPolicy::carrying`], also offers its plan of that episode's
    /// step before). With `values` (`[batch, agents, 8]`), also what each
    /// first move of each boat is worth to that plan
    /// ([`PlannerPolicy::first_move_values`]). With `offered` (move codes
    /// `[batch, agents]`, e.g. the network's joint move), each
    /// environment's offered joint move is a warm start too
    /// ([`PlannerPolicy::act_offered`]): the planner a boat runs beside its
    /// network. The environments are split over `jobs` threads; nothing
    /// depends on `jobs`.
    pub fn planner_moves(
        &self,
        planners: &mut [PlannerPolicy],
        jobs: usize,
        offered: Option<&[i64]>,
        out: &mut [i64],
        values: Option<&mut [f32]>,
    ) -> Result<(), BatchError> {
        let n = self.agents();
        check("moves", self.len() * n, out.len())?;
        check("planners", self.len(), planners.len())?;
        if let Some(values) = values.as_deref() {
            check("move values", self.len() * n * 8, values.len())?;
        }
        if let Some(offered) = offered {
            check("offered moves", self.len() * n, offered.len())?;
            check_codes(offered)?;
        }
        let per = self.len().div_ceil(jobs.max(1)).max(1);
        let mut value_chunks = values.map(|v| v.chunks_mut(per * n * 8));
        let mut offered_chunks = offered.map(|o| o.chunks(per * n));
        std::thread::scope(|s| {
            for ((envs, seeds), (planners, out)) in self
                .envs
                .chunks(per)
                .zip(self.episode_seeds.chunks(per))
                .zip(planners.chunks_mut(per).zip(out.chunks_mut(per * n)))
            {
                let mut values = value_chunks.as_mut().and_then(|c| c.next());
                let offered = offered_chunks.as_mut().and_then(|c| c.next());
                s.spawn(move || {
                    let mut moves = [Move::Stay; onboard::no_heap::capacity::MAX_BOATS];
                    let mut offered_moves = [Move::Stay; onboard::no_heap::capacity::MAX_BOATS];
                    let mut rows = [[f32::NAN; 8]; onboard::no_heap::capacity::MAX_BOATS];
                    for (k, (env, planner)) in envs.iter().zip(planners.iter_mut()).enumerate() {
                        planner.reset(env, seeds[k]);
                        let first = offered.map(|codes| {
                            read_codes(&codes[k * n..(k + 1) * n], &mut offered_moves[..n]);
                            &offered_moves[..n]
                        });
                        planner.act_offered(env, first, &mut moves[..n]);
                        write_codes(&moves[..n], &mut out[k * n..(k + 1) * n]);
                        if let Some(values) = values.as_deref_mut() {
                            planner.first_move_values(env, &mut rows[..n]);
                            let slot = &mut values[k * n * 8..(k + 1) * n * 8];
                            for (chunk, row) in slot.chunks_mut(8).zip(&rows[..n]) {
                                chunk.copy_from_slice(row);
                            }
                        }
                    }
                });
            }
        });
        Ok(())
    }
}

/// Every code is a move code (0..=8), or the first that is not.
fn check_codes(codes: &[i64]) -> Result<(), BatchError> {
    match codes.iter().position(|a| !(0..=8).contains(a)) {
        Some(index) => Err(BatchError::Action {
            index,
            value: codes[index],
        }),
        None => Ok(()),
    }
}

/// One environment's move codes (checked by [`check_codes`]) as moves.
fn read_codes(codes: &[i64], out: &mut [Move]) {
    for (m, &a) in out.iter_mut().zip(codes) {
        *m = u8::try_from(a)
            .ok()
            .and_then(Move::from_code)
            .unwrap_or(Move::Stay);
    }
}

/// One environment's moves as move codes.
fn write_codes(moves: &[Move], out: &mut [i64]) {
    for (slot, m) in out.iter_mut().zip(moves) {
        *slot = i64::from(m.code());
    }
}

fn write_views(env: &Env, view: BatchView, out: &mut [f32]) {
    match view {
        BatchView::Shared => env.observe(View::Shared, out),
        BatchView::PerBoat => {
            let one = env.observation_len();
            for (i, chunk) in out.chunks_mut(one).enumerate() {
                env.observe(View::Ego(i), chunk);
            }
        }
    }
}
