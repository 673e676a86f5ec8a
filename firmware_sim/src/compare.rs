//! Paired evaluation: every policy plays the same episodes (the same
//! seeds, so the same deploy cells, charges and move-failure draws: the
//! environment draws them whatever the policy does), and each policy is
//! compared with each reference by the per-episode difference of R, with
//! a 95 % confidence interval. Episodes run on several threads; the
//! results are those of a serial run, episode by episode.

use std::sync::Arc;

use onboard::no_heap::world::Map;
use serde::Serialize;

use crate::env::{Env, EnvConfig, episode_seed};
use crate::error::SimError;
use crate::eval::run_episode;
use crate::policy::SimPolicy;

/// R and μ of one policy on every episode, in episode order.
#[derive(Debug, Clone, Serialize)]
pub struct PolicyRun {
    pub policy: String,
    pub rewards: Vec<f32>,
    pub mus: Vec<f32>,
    /// Wall time of the whole run (all threads), seconds.
    pub seconds: f64,
}

/// A run in the seed paper's Table 3 form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Table3Row {
    pub r_max: f64,
    pub r_mean: Interval,
    /// The sample standard deviation of R (σ_R).
    pub r_std: f64,
    pub mu_min: f64,
    pub mu_mean: f64,
}

impl PolicyRun {
    /// R_max, R̄ (with its 95 % interval), σ_R, μ_min and μ̄ of the run.
    pub fn table3(&self) -> Table3Row {
        let rewards = || self.rewards.iter().map(|&x| f64::from(x));
        let mus = || self.mus.iter().map(|&x| f64::from(x));
        let r_mean = Interval::of(rewards());
        let n = self.rewards.len() as f64;
        let r_std = if self.rewards.len() > 1 {
            (rewards().map(|x| (x - r_mean.mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Table3Row {
            r_max: rewards().fold(f64::NEG_INFINITY, f64::max),
            r_mean,
            r_std,
            mu_min: mus().fold(f64::INFINITY, f64::min),
            mu_mean: Interval::of(mus()).mean,
        }
    }
}

/// A mean and the half-width of its 95 % confidence interval (normal
/// approximation: 1.96 standard errors; the runs are ≥ 300 episodes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    pub mean: f64,
    pub half_width: f64,
}

impl Interval {
    /// Of `xs` (at least two values; a single value gets half-width 0).
    pub fn of(xs: impl IntoIterator<Item = f64>) -> Interval {
        let xs: Vec<f64> = xs.into_iter().collect();
        let n = xs.len() as f64;
        if xs.is_empty() {
            return Interval {
                mean: f64::NAN,
                half_width: f64::NAN,
            };
        }
        let mean = xs.iter().sum::<f64>() / n;
        let half_width = if xs.len() > 1 {
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            1.96 * (var / n).sqrt()
        } else {
            0.0
        };
        Interval { mean, half_width }
    }

    /// The ratio ρ = mean(a) / mean(b) of `(a, b)` pairs (the same seed
    /// under two conditions), and its 95 % interval by the delta method
    /// for a ratio of paired means: the half-width of the mean of
    /// `a − ρ · b` over |mean(b)|. ρ is 0 (and the width NaN) where
    /// mean(b) is 0.
    pub fn ratio_of_paired_means(pairs: impl IntoIterator<Item = (f64, f64)>) -> Interval {
        let pairs: Vec<(f64, f64)> = pairs.into_iter().collect();
        let base = Interval::of(pairs.iter().map(|p| p.1)).mean;
        if base.is_nan() || base.abs() <= f64::EPSILON {
            return Interval {
                mean: 0.0,
                half_width: f64::NAN,
            };
        }
        let rho = Interval::of(pairs.iter().map(|p| p.0)).mean / base;
        let residual = Interval::of(pairs.iter().map(|(a, b)| a - rho * b));
        Interval {
            mean: rho,
            half_width: residual.half_width / base.abs(),
        }
    }

    /// The whole interval is above zero.
    pub fn above_zero(&self) -> bool {
        self.mean - self.half_width > 0.0
    }
}

/// One policy against one reference, episode by episode.
#[derive(Debug, Clone, Serialize)]
pub struct Paired {
    pub policy: String,
    pub reference: String,
    /// R(policy) − R(reference), per episode.
    pub difference: Interval,
    /// R̄(policy) / R̄(reference).
    pub ratio: f64,
}

/// The comparison's report.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub map: String,
    pub agents: usize,
    pub episodes: u64,
    pub seed: u64,
    pub batteries: bool,
    pub runs: Vec<PolicyRun>,
    pub paired: Vec<Paired>,
}

/// Runs a policy (made afresh on each of `jobs` threads by `make`) on
/// episodes `0..episodes` of `seed`: thread j takes episodes j, j + jobs,
/// j + 2·jobs, …, each scored by `score(env, policy, k)`. Returns the
/// policy's name and the scores in episode order; the result does not
/// depend on `jobs`.
pub fn per_episode<F, S, T>(
    map: &Arc<Map>,
    cfg: &EnvConfig,
    make: &F,
    episodes: u64,
    seed: u64,
    jobs: usize,
    score: &S,
) -> Result<(String, Vec<T>), SimError>
where
    F: Fn(&Env) -> Result<Box<dyn SimPolicy>, SimError> + Sync,
    S: Fn(&mut Env, &mut dyn SimPolicy, u64) -> Result<T, SimError> + Sync,
    T: Send,
{
    let jobs = jobs.clamp(1, episodes.max(1) as usize);
    type Share<T> = Result<(String, Vec<(u64, T)>), SimError>;
    let chunks: Vec<Share<T>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..jobs)
            .map(|j| {
                s.spawn(move || {
                    let mut env = Env::new(map.clone(), cfg.clone(), seed)?;
                    let mut policy = make(&env)?;
                    let mut out = Vec::new();
                    for k in (j as u64..episodes).step_by(jobs) {
                        out.push((k, score(&mut env, policy.as_mut(), k)?));
                    }
                    Ok((policy.name(), out))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or(Err(SimError::Panicked)))
            .collect()
    });
    let mut name = String::new();
    let mut all = Vec::new();
    for chunk in chunks {
        let (n, scores) = chunk?;
        name = n;
        all.extend(scores);
    }
    all.sort_by_key(|e| e.0);
    Ok((name, all.into_iter().map(|(_, t)| t).collect()))
}

/// Runs `policy` (made afresh on each of `jobs` threads by `make`) for
/// episodes `0..episodes` of `seed`.
pub fn run_policy<F>(
    map: &Arc<Map>,
    cfg: &EnvConfig,
    make: &F,
    episodes: u64,
    seed: u64,
    jobs: usize,
) -> Result<PolicyRun, SimError>
where
    F: Fn(&Env) -> Result<Box<dyn SimPolicy>, SimError> + Sync,
{
    let started = std::time::Instant::now();
    // Each episode from its own seed.
    let score = |env: &mut Env, policy: &mut dyn SimPolicy, k: u64| {
        let r = run_episode(env, policy, k, episode_seed(seed, k));
        Ok((r.reward, r.mu))
    };
    let (policy, all) = per_episode(map, cfg, make, episodes, seed, jobs, &score)?;
    Ok(PolicyRun {
        policy,
        rewards: all.iter().map(|e| e.0).collect(),
        mus: all.iter().map(|e| e.1).collect(),
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Each run against each reference run (by policy name) on the same episodes.
pub fn pair(runs: &[PolicyRun], references: &[&str]) -> Vec<Paired> {
    let mut out = Vec::new();
    for reference in references {
        let Some(base) = runs.iter().find(|r| r.policy == *reference) else {
            continue;
        };
        for run in runs.iter().filter(|r| r.policy != *reference) {
            let difference = Interval::of(
                run.rewards
                    .iter()
                    .zip(&base.rewards)
                    .map(|(a, b)| f64::from(*a) - f64::from(*b)),
            );
            let mean = |xs: &[f32]| xs.iter().map(|&x| f64::from(x)).sum::<f64>() / xs.len() as f64;
            out.push(Paired {
                policy: run.policy.clone(),
                reference: reference.to_string(),
                difference,
                ratio: mean(&run.rewards) / mean(&base.rewards),
            });
        }
    }
    out
}

impl Comparison {
    /// The report as Markdown tables: each policy in the Table 3 form
    /// (R_max, R̄ ± 95 %, σ_R, μ_min, μ̄), then each paired difference.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "{} boats on {}, episodes 0..{} of seed {}{}\n\n| policy | R_max | R̄ (95 %) | σ_R | μ_min | μ̄ | s/episode |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
            self.agents,
            self.map,
            self.episodes,
            self.seed,
            if self.batteries { ", batteries on" } else { "" }
        );
        for r in &self.runs {
            let t = r.table3();
            s += &format!(
                "| {} | {:.2} | {:.2} ± {:.2} | {:.2} | {:.2} | {:.2} | {:.4} |\n",
                r.policy,
                t.r_max,
                t.r_mean.mean,
                t.r_mean.half_width,
                t.r_std,
                t.mu_min,
                t.mu_mean,
                r.seconds / r.rewards.len().max(1) as f64
            );
        }
        s += "\n| policy | vs | paired ΔR (95 %) | ratio | above zero |\n| --- | --- | ---: | ---: | --- |\n";
        for p in &self.paired {
            s += &format!(
                "| {} | {} | {:+.2} ± {:.2} | {:.3} | {} |\n",
                p.policy,
                p.reference,
                p.difference.mean,
                p.difference.half_width,
                p.ratio,
                if p.difference.above_zero() {
                    "yes"
                } else {
                    "no"
                }
            );
        }
        s
    }
}
