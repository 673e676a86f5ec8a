//! Policies the simulator can run: the core's baselines (lawn mower,
//! greedy) and uniformly random legal moves.

use onboard::no_heap::baseline::{LawnMower, greedy_moves};
use onboard::no_heap::capacity::MAX_BOATS;
use onboard::no_heap::pilot::{Decision, FallbackKind, Lookahead, Pilot, Situation};
use onboard::no_heap::planner::{Plan, PlanRequest, Planner, PlannerConfig, Start};
use protocol::Move;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::env::Env;
use crate::error::{ArgError, SimError, UnknownPolicy};

/// A policy that commands every boat of an environment.
pub trait SimPolicy {
    /// A short name for reports.
    fn name(&self) -> String;
    /// Called after every `Env::reset`, with that episode's seed.
    fn reset(&mut self, env: &Env, seed: u64);
    /// One move per boat into `out` (`out.len()` = number of boats).
    fn act(&mut self, env: &Env, out: &mut [Move]);
}

/// The paper's lawn-mower trajectories, planned anew for each episode's
/// deploy cells.
#[derive(Debug, Default)]
pub struct LawnMowerPolicy {
    plan: Option<LawnMower>,
}

impl SimPolicy for LawnMowerPolicy {
    fn name(&self) -> String {
        "lawnmower".into()
    }

    fn reset(&mut self, env: &Env, _seed: u64) {
        let starts: Vec<_> = env.boats().iter().map(|b| b.cell).collect();
        self.plan = Some(LawnMower::new(env.map(), &starts));
    }

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        let marks = env.marks();
        if let Some(plan) = self.plan.as_mut() {
            plan.next_moves(env.map(), &marks[..out.len()], out);
        } else {
            out.fill(Move::Stay);
        }
    }
}

/// The best immediate reward per boat, deconflicted in id order.
#[derive(Debug, Default)]
pub struct GreedyPolicy;

impl SimPolicy for GreedyPolicy {
    fn name(&self) -> String {
        "greedy".into()
    }

    fn reset(&mut self, _env: &Env, _seed: u64) {}

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        let marks = env.marks();
        greedy_moves(env.map(), env.visits(), env.t(), &marks[..out.len()], out);
    }
}

/// A uniformly random legal move per live boat (its own RNG, seeded from
/// the episode seed).
#[derive(Debug)]
pub struct RandomPolicy {
    rng: Pcg64Mcg,
}

impl Default for RandomPolicy {
    fn default() -> Self {
        RandomPolicy {
            rng: Pcg64Mcg::seed_from_u64(0),
        }
    }
}

impl SimPolicy for RandomPolicy {
    fn name(&self) -> String {
        "random".into()
    }

    fn reset(&mut self, _env: &Env, seed: u64) {
        // A stream distinct from the environment's own.
        self.rng = Pcg64Mcg::seed_from_u64(seed ^ 0x05EE_D0F7_A11D_u64);
    }

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        for (slot, boat) in out.iter_mut().zip(env.boats()) {
            let legal: Vec<Move> = Move::ACTIONS
                .into_iter()
                .filter(|&m| env.map().target(boat.cell, m).is_some())
                .collect();
            *slot = if boat.dead || legal.is_empty() {
                Move::Stay
            } else {
                legal[self.rng.random_range(0..legal.len() as u32) as usize]
            };
        }
    }
}

/// One step of policy improvement over greedy, by simulation: a centralised
/// planner on the ground truth, the measure of what a learned policy could
/// still gain over greedy (not something a boat runs: it simulates the
/// whole fleet thousands of times per decision).
///
/// At every step, boat by boat in id order (the others on their current
/// plan, greedy's to start with), each of the eight moves is tried on clones
/// of the environment, the mission played to its end greedily; the boat
/// keeps the move with the best mean total over `samples` rollouts. Each
/// rollout draws its own move failures ([`Env::reseed`]; the same draws for
/// every candidate of a step), so the planner does not know the real ones.
#[derive(Debug)]
pub struct RolloutPolicy {
    samples: u64,
    seed: u64,
    plan: Vec<Move>,
    moves: Vec<Move>,
}

impl RolloutPolicy {
    /// The samples the `rollout` baseline averages per candidate move.
    pub const DEFAULT_SAMPLES: u64 = 128;

    /// A planner averaging `samples` (at least one) rollouts per move.
    pub fn new(samples: u64) -> RolloutPolicy {
        RolloutPolicy {
            samples: samples.max(1),
            seed: 0,
            plan: Vec::new(),
            moves: Vec::new(),
        }
    }

    /// The mean total reward of `env` after `first`, played greedily to its end.
    fn value(&mut self, env: &Env, first: &[Move]) -> f32 {
        self.moves.resize(first.len(), Move::Stay);
        let mut sum = 0.0;
        for k in 0..self.samples {
            let mut sim = env.clone();
            sim.reseed(crate::env::episode_seed(
                self.seed ^ (u64::from(env.t()) << 32),
                k,
            ));
            let mut total: f32 = sim.step(first).map_or(0.0, |o| o.rewards.iter().sum());
            while !sim.done() {
                GreedyPolicy.act(&sim, &mut self.moves);
                total += sim
                    .step(&self.moves)
                    .map_or(0.0, |o| o.rewards.iter().sum());
            }
            sum += total;
        }
        sum / self.samples as f32
    }
}

impl SimPolicy for RolloutPolicy {
    fn name(&self) -> String {
        "rollout".into()
    }

    fn reset(&mut self, _env: &Env, seed: u64) {
        // A stream distinct from the environment's own.
        self.seed = seed ^ 0x0A11_0075_u64;
    }

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        GreedyPolicy.act(env, out);
        let mut plan = std::mem::take(&mut self.plan);
        plan.clear();
        plan.extend_from_slice(out);
        let mut best = self.value(env, &plan);
        for i in 0..out.len() {
            if env.boats()[i].dead {
                continue;
            }
            for m in Move::ACTIONS {
                plan[i] = m;
                let v = self.value(env, &plan);
                if v > best {
                    best = v;
                    out[i] = m;
                }
            }
            plan[i] = out[i];
        }
        self.plan = plan;
    }
}

/// The boat's fleet planner (`onboard::no_heap::planner`) on the ground
/// truth's state: what a boat with a perfect view of the fleet decides.
/// Seeded from the episode seed, so a run is reproducible.
/// [`PlannerPolicy::carrying`]: a teacher that also offers the plan it
/// chose one step before as a warm start (a fleet that keeps to its plan;
/// allowed here, where one view plans for the whole fleet, and never on a
/// boat).
#[derive(Debug)]
pub struct PlannerPolicy {
    planner: Planner,
    seed: u64,
    carry: bool,
    /// The plan chosen at step `t` of the episode seeded `seed`, one step
    /// on: offered at step `t + 1` of that episode only.
    carried: Option<(u64, u32, Plan)>,
}

impl PlannerPolicy {
    pub fn new(config: PlannerConfig) -> PlannerPolicy {
        PlannerPolicy {
            planner: Planner::new(config),
            seed: 0,
            carry: false,
            carried: None,
        }
    }

    /// The same planner, its plan carried from step to step.
    pub fn carrying(config: PlannerConfig) -> PlannerPolicy {
        PlannerPolicy {
            carry: true,
            ..PlannerPolicy::new(config)
        }
    }

    pub fn config(&self) -> &PlannerConfig {
        self.planner.config()
    }

    /// Whether it carries its plan from step to step.
    pub fn carries(&self) -> bool {
        self.carry
    }

    /// What each first move of each boat is worth to the plan the last
    /// [`SimPolicy::act`] chose in `env` (`out[i][a]`, `Move::ACTIONS`
    /// order; see [`Planner::first_move_values`]).
    pub fn first_move_values(&mut self, env: &Env, out: &mut [[f32; 8]]) {
        self.planner.first_move_values(&start(env), out);
    }

    /// [`SimPolicy::act`], with `first` (one move per boat, e.g. the
    /// network's joint move) offered as a warm start, as a boat's planner
    /// offers its network's ([`onboard::no_heap::pilot::Pilot::decide_ahead`]).
    pub fn act_offered(&mut self, env: &Env, first: Option<&[Move]>, out: &mut [Move]) {
        let start = start(env);
        let steps_left = env.config().mission_steps.saturating_sub(env.t());
        // Only the plan of this episode's step before: the key, not a
        // reset, tells (a batch asks for one step of many episodes).
        let carried = self
            .carried
            .as_ref()
            .filter(|(seed, t, _)| *seed == self.seed && t.checked_add(1) == Some(env.t()))
            .map(|(_, _, plan)| plan);
        let request = PlanRequest {
            steps_left,
            mask: None,
            seed: self.seed,
            first,
            carried,
        };
        self.planner.plan(&start, &request, &mut || false, out);
        self.carried = self
            .carry
            .then(|| (self.seed, env.t(), self.planner.carried()));
    }
}

/// Where the fleet stands in `env`, as the planner sees it.
fn start(env: &Env) -> Start<'_> {
    Start {
        map: env.map(),
        visits: env.visits(),
        t: env.t(),
        boats: env.boats(),
        failure_probability: env.config().failure_probability as f32,
    }
}

impl SimPolicy for PlannerPolicy {
    fn name(&self) -> String {
        let kind = if self.carry {
            "planner-carry"
        } else {
            "planner"
        };
        format!("{kind}:{}", budget_name(self.planner.config()))
    }

    fn reset(&mut self, _env: &Env, seed: u64) {
        self.seed = seed;
    }

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        self.act_offered(env, None, out);
    }
}

/// `ITERATIONS`, then `:HORIZON` and `:DISCOUNT` where off the defaults.
fn budget_name(config: &PlannerConfig) -> String {
    let d = PlannerConfig::default();
    let mut name = config.iterations.to_string();
    if config.horizon != d.horizon || config.discount != d.discount {
        name += &format!(":{}", config.horizon);
    }
    if config.discount != d.discount {
        name += &format!(":{}", config.discount);
    }
    name
}

/// A planner budget `ITERATIONS[:HORIZON[:DISCOUNT]]` (the rest at its
/// defaults; HORIZON ≥ 1, DISCOUNT in (0, 1]).
fn planner_config(budget: &str) -> Option<PlannerConfig> {
    let mut parts = budget.split(':');
    let mut config = PlannerConfig {
        iterations: parts.next()?.parse().ok()?,
        ..PlannerConfig::default()
    };
    if let Some(h) = parts.next() {
        config.horizon = h.parse().ok().filter(|&h| h >= 1)?;
    }
    if let Some(d) = parts.next() {
        config.discount = d.parse().ok().filter(|&d: &f32| d > 0.0 && d <= 1.0)?;
    }
    parts.next().is_none().then_some(config)
}

/// A policy as every command names it (`--policy`, `--policies`,
/// `--references`): the one grammar.
///
/// * `lawnmower` (also `lawn-mower`, `lmt`), `greedy`: the boat's fallbacks;
/// * `random`: a uniformly random move per boat;
/// * `rollout[:K]`: the ground-truth rollout planner, K rollouts a move
///   (default [`RolloutPolicy::DEFAULT_SAMPLES`]; a yardstick on the truth,
///   not a boat);
/// * `planner[:I[:H[:D]]]`: the boat's fleet planner, greedy its warm start
///   (I iterations, H steps ahead, step k weighted D^k);
///   `planner-carry[:…]`: the same with its last plan carried on (the
///   trainer's teacher, not a boat);
/// * `FILE.onnx`: an exported model; `FILE.onnx+planner[:I[:H[:D]]]`: the
///   planner with the network's move a second warm start, as a boat with
///   a model and `[pilot] planner = true` decides.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicyName {
    LawnMower,
    Greedy,
    Random,
    Rollout(u64),
    Planner {
        config: PlannerConfig,
        carry: bool,
    },
    Model {
        path: std::path::PathBuf,
        planner: Option<PlannerConfig>,
    },
}

/// What [`PolicyName`] accepts, for its errors.
pub const POLICY_GRAMMAR: &str = "lawnmower, greedy, random, rollout[:SAMPLES ≥ 1], planner[:ITERATIONS[:HORIZON ≥ 1[:DISCOUNT in (0, 1]]]], planner-carry[:…], a FILE.onnx or FILE.onnx+planner[:…]";

impl std::str::FromStr for PolicyName {
    type Err = UnknownPolicy;

    fn from_str(name: &str) -> Result<PolicyName, UnknownPolicy> {
        let unknown = || UnknownPolicy {
            name: name.to_string(),
            expected: POLICY_GRAMMAR,
        };
        let budget = |rest: &str| -> Result<PlannerConfig, UnknownPolicy> {
            match rest.strip_prefix(':') {
                None if rest.is_empty() => Ok(PlannerConfig::default()),
                Some(b) => planner_config(b).ok_or_else(unknown),
                None => Err(unknown()),
            }
        };
        if let Some((model, planner)) = name.split_once("+planner")
            && model.ends_with(".onnx")
        {
            return Ok(PolicyName::Model {
                path: model.into(),
                planner: Some(budget(planner)?),
            });
        }
        if name.ends_with(".onnx") {
            return Ok(PolicyName::Model {
                path: name.into(),
                planner: None,
            });
        }
        if let Some(rest) = name.strip_prefix("planner-carry") {
            return Ok(PolicyName::Planner {
                config: budget(rest)?,
                carry: true,
            });
        }
        if let Some(rest) = name.strip_prefix("planner") {
            return Ok(PolicyName::Planner {
                config: budget(rest)?,
                carry: false,
            });
        }
        if let Some(rest) = name.strip_prefix("rollout") {
            return match rest.strip_prefix(':') {
                None if rest.is_empty() => Ok(PolicyName::Rollout(RolloutPolicy::DEFAULT_SAMPLES)),
                Some(k) => match k.parse::<u64>() {
                    Ok(k) if k >= 1 => Ok(PolicyName::Rollout(k)),
                    _ => Err(unknown()),
                },
                None => Err(unknown()),
            };
        }
        match onboard::no_heap::pilot::FallbackKind::from_name(name) {
            Some(onboard::no_heap::pilot::FallbackKind::LawnMower) => Ok(PolicyName::LawnMower),
            Some(onboard::no_heap::pilot::FallbackKind::Greedy) => Ok(PolicyName::Greedy),
            None if name == "random" => Ok(PolicyName::Random),
            None => Err(unknown()),
        }
    }
}

impl PolicyName {
    /// The policy on `env`'s map and fleet (a model is checked against them).
    pub fn build(&self, env: &Env) -> Result<Box<dyn SimPolicy>, SimError> {
        let PolicyName::Model { path, planner } = self else {
            // Every policy but a model is a baseline: this never refuses.
            return self.baseline().ok_or_else(|| {
                ArgError::new("--policy", format!("{self:?}"), "a baseline").into()
            });
        };
        let model = ModelPolicy::load(path, env).map_err(|source| SimError::Model {
            path: path.clone(),
            source,
        })?;
        Ok(match planner {
            Some(config) => Box::new(model.with_planner(*config)),
            None => Box::new(model),
        })
    }

    /// The policy when it needs no environment to be made: every one but
    /// an exported model.
    pub fn baseline(&self) -> Option<Box<dyn SimPolicy>> {
        Some(match self {
            PolicyName::Model { .. } => return None,
            PolicyName::LawnMower => Box::<LawnMowerPolicy>::default(),
            PolicyName::Greedy => Box::new(GreedyPolicy),
            PolicyName::Random => Box::<RandomPolicy>::default(),
            PolicyName::Rollout(k) => Box::new(RolloutPolicy::new(*k)),
            PolicyName::Planner {
                config,
                carry: false,
            } => Box::new(PlannerPolicy::new(*config)),
            PolicyName::Planner {
                config,
                carry: true,
            } => Box::new(PlannerPolicy::carrying(*config)),
        })
    }

    /// With the fleet planner deciding at `iterations` a decision (the
    /// `--planner I` flag): a model or greedy becomes its warm start; the
    /// other policies cannot be one.
    pub fn with_planner(self, iterations: u32) -> Result<PolicyName, ArgError> {
        let config = PlannerConfig {
            iterations,
            ..PlannerConfig::default()
        };
        match self {
            PolicyName::Model {
                path,
                planner: None,
            } => Ok(PolicyName::Model {
                path,
                planner: Some(config),
            }),
            PolicyName::Greedy => Ok(PolicyName::Planner {
                config,
                carry: false,
            }),
            other => Err(ArgError::new(
                "--planner",
                iterations.to_string(),
                format!(
                    "a --policy of FILE.onnx or greedy as the planner's warm start, not {other:?}"
                ),
            )),
        }
    }
}

/// A baseline by name (any [`PolicyName`] but a model), for callers that
/// have no environment yet.
pub fn baseline(name: &str) -> Option<Box<dyn SimPolicy>> {
    name.parse::<PolicyName>().ok()?.baseline()
}

/// An exported model run by tract on the boat's own code path
/// ([`onboard::no_heap::pilot::Pilot`]): the observation its layout asks for (one
/// shared image or one ego image per boat), the network's Q-values, then
/// the boats' conflict rule. [`ModelPolicy::with_planner`]: the boat's
/// fleet planner decides, the network's move its second warm start.
#[derive(Debug)]
pub struct ModelPolicy {
    name: String,
    pilot: Pilot<onboard::boat::model::TractPolicy>,
    scratch: Vec<f32>,
    planner: Option<PlannerConfig>,
}

impl ModelPolicy {
    /// Loads `path`, checked against the map and fleet size it will run on.
    pub fn load(
        path: &std::path::Path,
        env: &Env,
    ) -> Result<ModelPolicy, onboard::boat::model::ModelError> {
        let network = onboard::boat::model::TractPolicy::load(
            path,
            Some(onboard::boat::model::Expectations {
                map: env.map(),
                agents: env.config().agents,
                mission_steps: env.config().mission_steps,
            }),
        )?;
        let pilot = Pilot::network(network, FallbackKind::Greedy);
        let scratch = vec![0.0; pilot.scratch_len(env.map())];
        Ok(ModelPolicy {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "model".into()),
            pilot,
            scratch,
            planner: None,
        })
    }

    /// This policy with the fleet planner deciding (seeded from each
    /// episode's seed, as a mission seeds its boats).
    pub fn with_planner(mut self, config: PlannerConfig) -> ModelPolicy {
        self.name = format!("{}+planner:{}", self.name, budget_name(&config));
        self.pilot = self.pilot.with_planner(config, 0);
        self.planner = Some(config);
        self
    }
}

impl SimPolicy for ModelPolicy {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self, _env: &Env, seed: u64) {
        if let Some(config) = self.planner {
            self.pilot.set_planner(config, seed);
        }
    }

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        let marks = env.marks();
        let situation = Situation {
            map: env.map(),
            visits: env.visits(),
            t: env.t(),
            boats: &marks[..out.len()],
            avoid: None,
        };
        // A fixed array, as on the boat: no allocation per step.
        let mut batteries = [None; MAX_BOATS];
        for (slot, b) in batteries.iter_mut().zip(env.boats()) {
            *slot = b.battery;
        }
        let ahead = Lookahead {
            steps_left: env.config().mission_steps.saturating_sub(env.t()),
            batteries: &batteries[..env.boats().len().min(MAX_BOATS)],
        };
        let decision =
            self.pilot
                .decide_ahead(&situation, &ahead, &mut self.scratch, out, &mut || false);
        match decision {
            Decision::Network | Decision::Fallback(_) => {}
            Decision::Planner {
                network_error: None,
                ..
            } => {}
            // A model that loaded never fails on a well-sized buffer; if it
            // does, that step is the fallback's (or greedy's warm start),
            // as on the boat, and said.
            Decision::NetworkFailed { error, .. }
            | Decision::Planner {
                network_error: Some(error),
                ..
            } => {
                eprintln!("firmware_sim: {error}; step decided without the network");
            }
        }
    }
}

/// A policy by name ([`PolicyName`]), on `env`'s map and fleet.
pub fn by_name(name: &str, env: &Env) -> Result<Box<dyn SimPolicy>, SimError> {
    name.parse::<PolicyName>()?.build(env)
}
