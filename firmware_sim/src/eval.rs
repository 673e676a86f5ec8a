//! Evaluation in the paper's Table-3 form: run a policy for many seeded
//! episodes and summarise reward (eq. 7) and mean weighted idleness (eq. 8).

use std::sync::Arc;

use onboard::no_heap::world::Map;
use onboard::no_heap::world::reward::mean_weighted_idleness;
use protocol::{Cell, Move};
use serde::Serialize;

use crate::env::{ConfigError, Env, EnvConfig, episode_seed};
use crate::policy::SimPolicy;
use onboard::no_heap::world::step::CollisionKind;

/// One episode, summarised.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeResult {
    pub index: u64,
    pub seed: u64,
    /// R of eq. (7): rewards summed over boats and steps.
    pub reward: f32,
    pub reward_per_boat: Vec<f32>,
    /// μ of eq. (8) at the end of the mission.
    pub mu: f32,
    pub collisions: u32,
    pub same_target: u32,
    pub swaps: u32,
    pub into_stayer: u32,
    pub illegal: u32,
    pub failures: u32,
    pub deaths: u32,
    /// The step each boat's battery ended, if it did.
    #[serde(skip)]
    pub died_at: Vec<Option<u32>>,
    /// Cells of each boat, from deploy to the end.
    #[serde(skip)]
    pub trajectories: Vec<Vec<Cell>>,
    /// Final idleness W and visit count per cell (row-major).
    #[serde(skip)]
    pub final_idleness: Vec<u32>,
    #[serde(skip)]
    pub final_visits: Vec<u8>,
}

/// The Table-3 row and the counts per episode.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub policy: String,
    pub map: String,
    pub agents: usize,
    pub episodes: u64,
    pub seed: u64,
    pub batteries: bool,
    pub r_max: f32,
    pub r_mean: f32,
    /// Sample standard deviation (n − 1) of R.
    pub r_std: f32,
    pub mu_min: f32,
    pub mu_mean: f32,
    pub collisions_per_episode: f32,
    pub illegal_per_episode: f32,
    pub failures_per_episode: f32,
    pub deaths_per_episode: f32,
    /// The episode with the highest R (the first one on ties).
    pub best: EpisodeResult,
}

/// Runs one episode of `policy` on `env` from `seed`.
pub fn run_episode(
    env: &mut Env,
    policy: &mut dyn SimPolicy,
    index: u64,
    seed: u64,
) -> EpisodeResult {
    env.reset(seed);
    policy.reset(env, seed);
    let n = env.boats().len();
    let mut r = EpisodeResult {
        index,
        seed,
        reward: 0.0,
        reward_per_boat: vec![0.0; n],
        mu: 0.0,
        collisions: 0,
        same_target: 0,
        swaps: 0,
        into_stayer: 0,
        illegal: 0,
        failures: 0,
        deaths: 0,
        died_at: vec![None; n],
        trajectories: env.boats().iter().map(|b| vec![b.cell]).collect(),
        final_idleness: Vec::new(),
        final_visits: Vec::new(),
    };
    let mut moves = vec![Move::Stay; n];
    while !env.done() {
        policy.act(env, &mut moves);
        let out = env.step(&moves).expect("one move per boat");
        for i in 0..n {
            r.reward_per_boat[i] += out.rewards[i];
            let e = out.events[i];
            r.failures += u32::from(e.failed);
            r.illegal += u32::from(e.illegal);
            r.deaths += u32::from(e.died);
            if e.died {
                r.died_at[i] = Some(env.t());
            }
            match e.collision {
                Some(CollisionKind::SameTarget) => r.same_target += 1,
                Some(CollisionKind::Swap) => r.swaps += 1,
                Some(CollisionKind::IntoStayer) => r.into_stayer += 1,
                None => {}
            }
            r.trajectories[i].push(env.boats()[i].cell);
        }
    }
    r.collisions = r.same_target + r.swaps + r.into_stayer;
    r.reward = r.reward_per_boat.iter().sum();
    let t = env.t();
    r.mu = mean_weighted_idleness(env.map(), env.visits(), t);
    r.final_idleness = (0..env.map().len())
        .map(|i| env.visits().idleness(i, t))
        .collect();
    r.final_visits = (0..env.map().len())
        .map(|i| env.visits().visits(i))
        .collect();
    r
}

/// Evaluates `policy` over `episodes` episodes seeded from `seed`.
pub fn evaluate(
    map: Arc<Map>,
    map_name: &str,
    cfg: EnvConfig,
    policy: &mut dyn SimPolicy,
    episodes: u64,
    seed: u64,
) -> Result<EvalReport, ConfigError> {
    let batteries = cfg.batteries;
    let agents = cfg.agents;
    let mut env = Env::new(map, cfg, seed)?;
    let mut results = Vec::with_capacity(episodes as usize);
    for k in 0..episodes.max(1) {
        let mut r = run_episode(&mut env, policy, k, episode_seed(seed, k));
        // Only the best episode keeps its pictures' data.
        if results.iter().any(|b: &EpisodeResult| b.reward >= r.reward) {
            r.trajectories.clear();
            r.final_idleness.clear();
            r.final_visits.clear();
        }
        results.push(r);
    }
    let n = results.len() as f32;
    let rewards: Vec<f32> = results.iter().map(|r| r.reward).collect();
    let r_mean = rewards.iter().sum::<f32>() / n;
    let r_std = if results.len() > 1 {
        (rewards.iter().map(|r| (r - r_mean).powi(2)).sum::<f32>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    let per = |f: fn(&EpisodeResult) -> u32| results.iter().map(|r| f(r) as f32).sum::<f32>() / n;
    let best = results
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.reward.total_cmp(&b.1.reward).then(b.0.cmp(&a.0)))
        .map(|(_, r)| r.clone())
        .expect("at least one episode");
    Ok(EvalReport {
        policy: policy.name(),
        map: map_name.to_string(),
        agents,
        episodes: results.len() as u64,
        seed,
        batteries,
        r_max: rewards.iter().copied().fold(f32::MIN, f32::max),
        r_mean,
        r_std,
        mu_min: results.iter().map(|r| r.mu).fold(f32::MAX, f32::min),
        mu_mean: results.iter().map(|r| r.mu).sum::<f32>() / n,
        collisions_per_episode: per(|r| r.collisions),
        illegal_per_episode: per(|r| r.illegal),
        failures_per_episode: per(|r| r.failures),
        deaths_per_episode: per(|r| r.deaths),
        best,
    })
}

impl EvalReport {
    /// The Table-3 header line for [`EvalReport::table_row`].
    pub const TABLE_HEADER: &'static str = "| policy | N | battery | R_max | R̄ | σ_R | μ_min | μ̄ | collisions/ep | illegal/ep | failures/ep |\n| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |";

    /// One Markdown row in the paper's Table-3 form.
    pub fn table_row(&self) -> String {
        format!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            self.policy,
            self.agents,
            if self.batteries { "on" } else { "off" },
            self.r_max,
            self.r_mean,
            self.r_std,
            self.mu_min,
            self.mu_mean,
            self.collisions_per_episode,
            self.illegal_per_episode,
            self.failures_per_episode
        )
    }
}

impl<'a> From<&'a EpisodeResult> for shore::plot::Maps<'a> {
    fn from(e: &'a EpisodeResult) -> Self {
        shore::plot::Maps {
            trajectories: &e.trajectories,
            final_idleness: &e.final_idleness,
            final_visits: &e.final_visits,
        }
    }
}

impl EvalReport {
    /// Writes the best episode's pictures and `index.html` into `dir`, on
    /// `map` (its name in the report) with idleness capped at `max_w`.
    pub fn write_best(
        &self,
        dir: &std::path::Path,
        map: &onboard::no_heap::world::Map,
        max_w: u32,
    ) -> Result<Vec<std::path::PathBuf>, shore::ShoreError> {
        let best = &self.best;
        let caption = shore::plot::Caption {
            map: self.map.clone(),
            policy: self.policy.clone(),
            seed: Some(best.seed),
            died_at: best.died_at.clone(),
        };
        let title = format!(
            "{} on {}: the best of {} episodes (episode {}, R {:.2})",
            self.policy, self.map, self.episodes, best.index, best.reward
        );
        let summary = format!("{}\n{}\n", EvalReport::TABLE_HEADER, self.table_row());
        shore::plot::write_folder(
            dir,
            None,
            map,
            &caption,
            max_w,
            best.into(),
            (&title, &summary),
        )
    }
}
