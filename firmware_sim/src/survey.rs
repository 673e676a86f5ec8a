//! How well a fleet maps the water: each policy patrols the same episodes
//! (the same deploy, failures and water for every policy), each boat takes
//! a station sample of the truth at every cell it arrives in (its deploy
//! cell at the start included), with the probes' datasheet noise, and the
//! shore's estimates (Gaussian process, and inverse distance on the same
//! samples) are scored against the truth: the water's mean over the
//! mission at every water cell's centre. RMSE and R² per episode, paired
//! between policies and between the two estimates.

use std::sync::Arc;

use onboard::no_heap::water::Parameter;
use onboard::no_heap::world::Map;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use shore::estimate::{Observation, gaussian_process, inverse_distance, per_cell, rmse_r2};

use crate::compare::{Interval, per_episode};
use crate::env::{Env, EnvConfig, episode_seed};
use crate::error::SimError;
use crate::eval::run_episode;
use crate::ezo_sim::accuracy;
use crate::policy::PolicyName;
use crate::water::{Truth, WaterSpec};

/// What a survey comparison runs.
#[derive(Debug, Clone)]
pub struct SurveySpec {
    pub parameter: Parameter,
    pub episodes: u64,
    pub seed: u64,
    /// Seconds a step lasts (the truth moves with them).
    pub step_s: f64,
    pub jobs: usize,
}

/// One episode of one policy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeScore {
    pub episode: u64,
    /// Cells sampled (the samples averaged per cell).
    pub samples: usize,
    pub gp_rmse: f64,
    pub gp_r2: f64,
    pub idw_rmse: f64,
    pub idw_r2: f64,
}

/// A policy's scores over the episodes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PolicyScores {
    pub policy: String,
    pub episodes: Vec<EpisodeScore>,
}

impl PolicyScores {
    fn column(&self, f: impl Fn(&EpisodeScore) -> f64) -> Vec<f64> {
        self.episodes.iter().map(f).collect()
    }
}

/// The comparison, as `--json` prints it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SurveyComparison {
    pub map: String,
    pub agents: usize,
    pub parameter: String,
    pub episodes: u64,
    pub seed: u64,
    pub step_s: f64,
    pub runs: Vec<PolicyScores>,
}

/// The truth's mean over the mission (steps 0..=n) at each water cell's
/// centre (`points`).
fn mean_truth(
    points: &[(f64, f64)],
    truth: &Truth,
    p: Parameter,
    steps: u32,
    step_s: f64,
) -> Vec<f64> {
    let mut sum = vec![0.0; points.len()];
    for k in 0..=steps {
        let t = f64::from(k) * step_s;
        for (s, &(x, y)) in sum.iter_mut().zip(points) {
            *s += truth.value(p, x, y, t);
        }
    }
    sum.iter().map(|s| s / f64::from(steps + 1)).collect()
}

/// Scores `policy` on episode `k`.
fn score_episode(
    env: &mut Env,
    policy: &mut dyn crate::policy::SimPolicy,
    spec: &SurveySpec,
    k: u64,
) -> Result<EpisodeScore, SimError> {
    let seed = episode_seed(spec.seed, k);
    let r = run_episode(env, policy, k, seed);
    let map = env.map();
    let cell = f64::from(map.cell_size_m());
    let steps = env.config().mission_steps;
    let truth = Truth::new(
        map.cols() as f64 * cell,
        map.rows() as f64 * cell,
        WaterSpec {
            mission_s: f64::from(steps) * spec.step_s,
            ..WaterSpec::new(seed)
        },
    );
    // The probes' noise: seeded by the episode and the boat, so that two
    // policies visiting the same cell at the same step read the same.
    let p = spec.parameter;
    let mut obs = Vec::new();
    for (boat, cells) in r.trajectories.iter().enumerate() {
        let mut rng = Pcg64Mcg::seed_from_u64(seed ^ (0x5A4D_0000 + boat as u64));
        let dead_from = r.died_at.get(boat).copied().flatten();
        for (step, c) in cells.iter().enumerate() {
            if dead_from.is_some_and(|d| step as u32 > d) {
                break;
            }
            let (x, y) = (
                (f64::from(c.col) + 0.5) * cell,
                (f64::from(c.row) + 0.5) * cell,
            );
            let v = truth.value(p, x, y, step as f64 * spec.step_s);
            let sd = (accuracy(p, v) / 2.0).max(1e-12);
            let noise = Normal::new(0.0, sd)
                .map(|n| n.sample(&mut rng))
                .unwrap_or(0.0);
            obs.push(Observation {
                x_m: x,
                y_m: y,
                value: v + noise,
            });
        }
    }
    let points = shore::survey::water_centres(map);
    let target = mean_truth(&points, &truth, p, steps, spec.step_s);
    let unfit = |e: shore::estimate::EstimateError| {
        SimError::Arg(crate::error::ArgError::new(
            "--parameter",
            p.name(),
            format!("samples a map can be made from (episode {k}: {e})"),
        ))
    };
    // As the shore maps them: averaged per cell.
    let obs = per_cell(&obs, cell);
    let gp = gaussian_process(&obs, &points).map_err(unfit)?;
    let idw = inverse_distance(&obs, &points, 2.0).map_err(unfit)?;
    let (gp_rmse, gp_r2) = rmse_r2(&gp.mean, &target);
    let (idw_rmse, idw_r2) = rmse_r2(&idw.mean, &target);
    Ok(EpisodeScore {
        episode: k,
        samples: obs.len(),
        gp_rmse,
        gp_r2,
        idw_rmse,
        idw_r2,
    })
}

/// Runs every policy on episodes `0..spec.episodes` of `spec.seed`.
pub fn compare(
    map: &Arc<Map>,
    map_name: &str,
    cfg: &EnvConfig,
    policies: &[PolicyName],
    spec: &SurveySpec,
) -> Result<SurveyComparison, SimError> {
    let mut runs = Vec::new();
    for name in policies {
        let make = |env: &Env| name.build(env);
        let score = |env: &mut Env, policy: &mut dyn crate::policy::SimPolicy, k: u64| {
            score_episode(env, policy, spec, k)
        };
        let (policy, episodes) =
            per_episode(map, cfg, &make, spec.episodes, spec.seed, spec.jobs, &score)?;
        eprintln!("{policy}: {} episodes", episodes.len());
        runs.push(PolicyScores { policy, episodes });
    }
    Ok(SurveyComparison {
        map: map_name.to_string(),
        agents: cfg.agents,
        parameter: spec.parameter.name().to_string(),
        episodes: spec.episodes,
        seed: spec.seed,
        step_s: spec.step_s,
        runs,
    })
}

impl SurveyComparison {
    /// The Markdown tables: each policy's GP and inverse-distance scores,
    /// the GP against inverse distance paired, and every policy against
    /// the first, paired on the GP's RMSE.
    pub fn markdown(&self) -> String {
        let unit = Parameter::from_name(&self.parameter).map_or("", Parameter::unit);
        let f = |i: Interval| format!("{:.3} ± {:.3}", i.mean, i.half_width);
        let mut s = format!(
            "{} boats on {}, {}, {} episodes of seed {} ({} s a step); RMSE in {unit}, 95 % intervals\n\n\
             | {} on {} | cells sampled | GP RMSE | GP R² | inverse distance RMSE | inverse distance R² | GP − inverse distance RMSE (paired) |\n\
             | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
            self.agents,
            self.map,
            self.parameter,
            self.episodes,
            self.seed,
            self.step_s,
            self.parameter,
            self.map
        );
        for r in &self.runs {
            let diff = r
                .episodes
                .iter()
                .map(|e| e.gp_rmse - e.idw_rmse)
                .collect::<Vec<_>>();
            s += &format!(
                "| {} | {:.0} | {} | {} | {} | {} | {} |\n",
                r.policy,
                Interval::of(r.column(|e| e.samples as f64)).mean,
                f(Interval::of(r.column(|e| e.gp_rmse))),
                f(Interval::of(r.column(|e| e.gp_r2))),
                f(Interval::of(r.column(|e| e.idw_rmse))),
                f(Interval::of(r.column(|e| e.idw_r2))),
                f(Interval::of(diff)),
            );
        }
        if let Some(base) = self.runs.first() {
            s += &format!(
                "\n| policy | GP RMSE − {}'s (paired) | GP R² − {}'s (paired) |\n| --- | ---: | ---: |\n",
                base.policy, base.policy
            );
            for r in self.runs.iter().skip(1) {
                let d = |g: fn(&EpisodeScore) -> f64| {
                    Interval::of(
                        r.episodes
                            .iter()
                            .zip(&base.episodes)
                            .map(|(a, b)| g(a) - g(b)),
                    )
                };
                s += &format!(
                    "| {} | {} | {} |\n",
                    r.policy,
                    f(d(|e| e.gp_rmse)),
                    f(d(|e| e.gp_r2))
                );
            }
        }
        s
    }
}
