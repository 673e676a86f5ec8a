//! The centralised environment: the lake's ground truth, as the seed
//! paper's simulator, with every random draw seeded.
//!
//! One step (`docs/environment.md` has the full rule list): every live
//! boat's commanded move fails with probability `p` into a uniformly drawn
//! one of the 8 moves (both draws are made for every live boat every step,
//! so the random stream does not depend on the policy: all policies see
//! the same failures for the same seed); then the core's rules
//! (`onboard::no_heap::world::step`: legality, collisions, reward, sampling,
//! battery) play the executed moves. This module keeps the ground truth
//! and the draws; it writes no rule of its own.

use std::fmt;
use std::sync::Arc;

use onboard::no_heap::capacity::MAX_BOATS;
use onboard::no_heap::world::observation::{
    View, observation_len, paint_boats, paint_cell, write_background,
};
use onboard::no_heap::world::step::{self, Boat, StepOutcome};
use onboard::no_heap::world::{BoatMark, Map, VisitState};
use protocol::{Cell, Move};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// The paper's probability that a move fails into a random one.
pub const DEFAULT_FAILURE_PROBABILITY: f64 = 0.05;
/// The paper's mission length (and max idleness W).
pub const DEFAULT_MISSION_STEPS: u32 = 30;
/// Moves a full battery lasts (paper: 30 cells, about 4 h at full speed).
pub const DEFAULT_FULL_BATTERY_MOVES: u32 = 30;
/// Lowest initial charge when batteries are on (paper: 70 %).
pub const MIN_INITIAL_CHARGE: f64 = 0.7;

/// Where boats start.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Deploy {
    /// Distinct deploy cells of the map, drawn by the episode seed.
    Random,
    /// These cells, boat `i` at `cells[i]`.
    Fixed(Vec<Cell>),
}

/// How initial charges are chosen when batteries are on.
#[derive(Debug, Clone, PartialEq)]
pub enum Charges {
    /// A permutation, drawn by the episode seed, of `n` evenly spaced levels
    /// from 100 % down to 70 % (paper: 100/85/70 % for three boats).
    Spread,
    /// These fractions of a full battery, boat `i` gets `levels[i]`.
    Fixed(Vec<f64>),
}

/// Everything `reset` needs besides the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    pub agents: usize,
    pub deploy: Deploy,
    pub batteries: bool,
    pub charges: Charges,
    pub failure_probability: f64,
    /// Steps per mission; also max W.
    pub mission_steps: u32,
    pub full_battery_moves: u32,
}

impl EnvConfig {
    /// The paper's settings for `agents` boats, batteries off.
    pub fn paper(agents: usize) -> Self {
        EnvConfig {
            agents,
            deploy: Deploy::Random,
            batteries: false,
            charges: Charges::Spread,
            failure_probability: DEFAULT_FAILURE_PROBABILITY,
            mission_steps: DEFAULT_MISSION_STEPS,
            full_battery_moves: DEFAULT_FULL_BATTERY_MOVES,
        }
    }
}

/// A configuration that cannot run on the map.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    Agents {
        agents: usize,
        deploy_cells: usize,
    },
    FixedDeploy(String),
    FailureProbability(f64),
    MissionSteps,
    Charges(String),
    /// `step` got another number of moves than there are boats.
    ActionCount {
        expected: usize,
        got: usize,
    },
    /// `step` was called after the mission's last step.
    MissionOver,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Agents {
                agents,
                deploy_cells,
            } => write!(
                f,
                "{agents} boats: need 1..={MAX_BOATS} and at most the map's {deploy_cells} deploy cells"
            ),
            ConfigError::FixedDeploy(why) => write!(f, "fixed deploy cells: {why}"),
            ConfigError::FailureProbability(p) => {
                write!(f, "failure probability {p} is not in [0, 1]")
            }
            ConfigError::MissionSteps => f.write_str("a mission needs at least one step"),
            ConfigError::Charges(why) => write!(f, "initial charges: {why}"),
            ConfigError::ActionCount { expected, got } => {
                write!(f, "step needs {expected} moves, got {got}")
            }
            ConfigError::MissionOver => f.write_str("the mission is over: reset before stepping"),
        }
    }
}

impl std::error::Error for ConfigError {}

/// The seed of episode `k` of a run seeded `base` (SplitMix64 of both), so
/// episodes are independent yet reproducible one by one.
pub fn episode_seed(base: u64, k: u64) -> u64 {
    let mut z = base ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The environment: map, boats, visit state, step counter and RNG.
#[derive(Clone)]
pub struct Env {
    map: Arc<Map>,
    cfg: EnvConfig,
    rng: Pcg64Mcg,
    t: u32,
    boats: Vec<Boat>,
    visits: VisitState,
    /// The observation without its boats, kept up to date by `reset` and
    /// `step`: a cell's colour changes only while its W grows (sampled in
    /// the last max W steps, listed in `changing`) or when it is sampled;
    /// every other cell keeps its colour, so a step repaints a few cells,
    /// not the map.
    background: Vec<f32>,
    changing: Vec<usize>,
}

impl fmt::Debug for Env {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Env")
            .field("t", &self.t)
            .field("boats", &self.boats)
            .finish_non_exhaustive()
    }
}

impl Env {
    /// An environment on `map`, reset with `seed`.
    pub fn new(map: Arc<Map>, cfg: EnvConfig, seed: u64) -> Result<Env, ConfigError> {
        validate(&map, &cfg)?;
        let mut env = Env {
            visits: VisitState::new(cfg.mission_steps),
            map,
            cfg,
            rng: Pcg64Mcg::seed_from_u64(seed),
            t: 0,
            boats: Vec::new(),
            background: Vec::new(),
            changing: Vec::new(),
        };
        env.reset(seed);
        Ok(env)
    }

    /// Starts a new mission: boats on their deploy cells (which they sample
    /// at t = 0, without reward), charges drawn, nothing else visited.
    pub fn reset(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
        self.t = 0;
        self.visits.clear();
        let n = self.cfg.agents;
        let cells: Vec<Cell> = match &self.cfg.deploy {
            Deploy::Fixed(cells) => cells.clone(),
            Deploy::Random => {
                let mut pool = self.map.deploy_cells().to_vec();
                shuffle(&mut self.rng, &mut pool);
                pool.truncate(n);
                pool
            }
        };
        let levels: Vec<f64> = match &self.cfg.charges {
            Charges::Fixed(levels) => levels.clone(),
            Charges::Spread => {
                let mut levels: Vec<f64> = (0..n)
                    .map(|i| {
                        if n == 1 {
                            1.0
                        } else {
                            1.0 - (1.0 - MIN_INITIAL_CHARGE) * i as f64 / (n - 1) as f64
                        }
                    })
                    .collect();
                shuffle(&mut self.rng, &mut levels);
                levels
            }
        };
        let full = self.cfg.full_battery_moves;
        self.boats = cells
            .iter()
            .zip(levels)
            .map(|(&cell, level)| Boat {
                cell,
                battery: self
                    .cfg
                    .batteries
                    .then(|| (level * f64::from(full) + 1e-9).floor() as u32),
                dead: false,
            })
            .collect();
        for b in &self.boats {
            if let Some(i) = self.map.index(b.cell) {
                self.visits.visit(i, 0);
            }
        }
        self.background.resize(observation_len(&self.map), 0.0);
        // The length is the map's: this cannot fail.
        let _ = write_background(&self.map, &self.visits, 0, &mut self.background);
        self.changing.clear();
        self.note_samples();
    }

    /// Adds the cells sampled at this step to `changing`.
    fn note_samples(&mut self) {
        for b in &self.boats {
            if let Some(i) = self.map.index(b.cell)
                && self.visits.last_visit(i) == Some(self.t)
                && !self.changing.contains(&i)
            {
                self.changing.push(i);
            }
        }
    }

    /// Repaints the cells whose colour changed this step, and forgets those
    /// whose W reached max W (constant until sampled again).
    fn repaint(&mut self) {
        self.note_samples();
        let (map, visits, t) = (&self.map, &self.visits, self.t);
        for &i in &self.changing {
            paint_cell(map, visits, t, i, &mut self.background);
        }
        let max = visits.max_idleness();
        self.changing.retain(|&i| visits.idleness(i, t) < max);
    }

    /// Replaces the random stream that draws the move failures from here
    /// on, leaving the mission as it is: a planner that plays a clone
    /// forward with this must not know the real future failures.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
    }

    pub fn map(&self) -> &Map {
        &self.map
    }

    pub fn shared_map(&self) -> &Arc<Map> {
        &self.map
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Steps done in this mission.
    pub fn t(&self) -> u32 {
        self.t
    }

    pub fn done(&self) -> bool {
        self.t >= self.cfg.mission_steps
    }

    pub fn boats(&self) -> &[Boat] {
        &self.boats
    }

    pub fn visits(&self) -> &VisitState {
        &self.visits
    }

    /// The boats as the observation paints them.
    pub fn marks(&self) -> [BoatMark; MAX_BOATS] {
        step::marks(&self.boats)
    }

    /// Length of one observation image.
    pub fn observation_len(&self) -> usize {
        observation_len(&self.map)
    }

    /// Writes the current observation for `view` into `out`.
    pub fn observe(&self, view: View, out: &mut [f32]) {
        debug_assert_eq!(
            out.len(),
            self.background.len(),
            "observation buffer of the wrong length"
        );
        if out.len() != self.background.len() {
            return;
        }
        out.copy_from_slice(&self.background);
        let marks = self.marks();
        let _ = paint_boats(&self.map, &marks[..self.boats.len()], view, out);
    }

    /// Executes one joint move (one per boat, in boat order; `Stay` is
    /// allowed, a dead boat's move is ignored).
    pub fn step(&mut self, moves: &[Move]) -> Result<StepOutcome, ConfigError> {
        let n = self.boats.len();
        if moves.len() != n {
            return Err(ConfigError::ActionCount {
                expected: n,
                got: moves.len(),
            });
        }
        if self.done() {
            return Err(ConfigError::MissionOver);
        }
        let mut executed = [Move::Stay; MAX_BOATS];
        let mut failed = [false; MAX_BOATS];
        for (i, boat) in self.boats.iter().enumerate() {
            if boat.dead {
                continue;
            }
            failed[i] = self.rng.random::<f64>() < self.cfg.failure_probability;
            let random_move = Move::ACTIONS[self.rng.random_range(0..8u32) as usize];
            executed[i] = if failed[i] { random_move } else { moves[i] };
        }
        let mut out = step::step(
            &self.map,
            &mut self.visits,
            self.t,
            &mut self.boats,
            &executed[..n],
        );
        for (events, &f) in out.events.iter_mut().zip(&failed) {
            events.failed = f;
        }
        self.t += 1;
        self.repaint();
        Ok(out)
    }
}

/// Fisher–Yates with the environment's RNG (so the order is part of the
/// seeded stream, independent of any library's shuffle algorithm).
fn shuffle<T>(rng: &mut Pcg64Mcg, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = rng.random_range(0..=i as u32) as usize;
        items.swap(i, j);
    }
}

fn validate(map: &Map, cfg: &EnvConfig) -> Result<(), ConfigError> {
    let deploy_cells = map.deploy_cells().len();
    if cfg.agents == 0 || cfg.agents > MAX_BOATS {
        return Err(ConfigError::Agents {
            agents: cfg.agents,
            deploy_cells,
        });
    }
    match &cfg.deploy {
        Deploy::Random if cfg.agents > deploy_cells => {
            return Err(ConfigError::Agents {
                agents: cfg.agents,
                deploy_cells,
            });
        }
        Deploy::Random => {}
        Deploy::Fixed(cells) => {
            if cells.len() != cfg.agents {
                return Err(ConfigError::FixedDeploy(format!(
                    "{} cells for {} boats",
                    cells.len(),
                    cfg.agents
                )));
            }
            for (k, c) in cells.iter().enumerate() {
                if !map.is_water(*c) {
                    return Err(ConfigError::FixedDeploy(format!(
                        "({}, {}) is not a water cell",
                        c.row, c.col
                    )));
                }
                if cells[..k].contains(c) {
                    return Err(ConfigError::FixedDeploy(format!(
                        "({}, {}) is used twice",
                        c.row, c.col
                    )));
                }
            }
        }
    }
    if !(0.0..=1.0).contains(&cfg.failure_probability) {
        return Err(ConfigError::FailureProbability(cfg.failure_probability));
    }
    if cfg.mission_steps == 0 {
        return Err(ConfigError::MissionSteps);
    }
    if let Charges::Fixed(levels) = &cfg.charges {
        if levels.len() != cfg.agents {
            return Err(ConfigError::Charges(format!(
                "{} levels for {} boats",
                levels.len(),
                cfg.agents
            )));
        }
        if let Some(l) = levels.iter().find(|l| !(0.0..=1.0).contains(*l)) {
            return Err(ConfigError::Charges(format!("{l} is not in [0, 1]")));
        }
    }
    Ok(())
}
