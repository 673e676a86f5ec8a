//! Policies the simulator can run: the core's baselines (lawn mower,
//! greedy) and uniformly random legal moves.

use onboard::baseline::{LawnMower, greedy_moves};
use onboard::pilot::{Decision, FallbackKind, Pilot, Situation};
use protocol::Move;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::env::Env;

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

/// A baseline by name: `lawnmower`, `greedy` or `random`.
pub fn baseline(name: &str) -> Option<Box<dyn SimPolicy>> {
    match name {
        "lawnmower" | "lawn-mower" | "lmt" => Some(Box::new(LawnMowerPolicy::default())),
        "greedy" => Some(Box::new(GreedyPolicy)),
        "random" => Some(Box::new(RandomPolicy::default())),
        _ => None,
    }
}

/// An exported model run by tract on the boat's own code path
/// ([`onboard::pilot::Pilot`]): the observation its layout asks for (one
/// shared image or one ego image per boat), the network's Q-values, then
/// the boats' conflict rule.
#[derive(Debug)]
pub struct ModelPolicy {
    name: String,
    pilot: Pilot<onboard::model::TractPolicy>,
    scratch: Vec<f32>,
}

impl ModelPolicy {
    /// Loads `path`, checked against the map and fleet size it will run on.
    pub fn load(
        path: &std::path::Path,
        env: &Env,
    ) -> Result<ModelPolicy, onboard::model::ModelError> {
        let network = onboard::model::TractPolicy::load(
            path,
            Some(onboard::model::Expectations {
                map: env.map(),
                agents: env.config().agents,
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
        })
    }
}

impl SimPolicy for ModelPolicy {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self, _env: &Env, _seed: u64) {}

    fn act(&mut self, env: &Env, out: &mut [Move]) {
        let marks = env.marks();
        let situation = Situation {
            map: env.map(),
            visits: env.visits(),
            t: env.t(),
            boats: &marks[..out.len()],
            avoid: None,
        };
        match self.pilot.decide(&situation, &mut self.scratch, out) {
            Decision::Network => {}
            // A model that loaded never fails on a well-sized buffer; if it
            // does, that step is the fallback's, as on the boat, and said.
            Decision::NetworkFailed { fallback, error } => {
                eprintln!("firmware_sim: {error}; step decided by {}", fallback.name());
            }
            Decision::Fallback(_) => {}
        }
    }
}
