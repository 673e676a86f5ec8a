//! Reward retention against frame loss (`firmware_sim sweep`): the same
//! missions on a perfect channel and on lossy ones, seed for seed, and the
//! mean reward of each loss over the perfect channel's.
//!
//! The loss is i.i.d., or bursty with the same mean: a Gilbert–Elliott
//! link that loses every frame in its bad state, leaves it with
//! probability [`BURST_LEAVE`] per frame (bursts of 3 on average) and
//! enters it with the probability that makes the stationary loss,
//! `enter / (enter + leave)`, the one asked for.

use std::fmt::Write as _;

use crate::compare::Interval;
use crate::error::{ArgError, SimError};
use crate::mission::MissionReport;

/// The bad state's exit probability per frame: bursts of 1 / 0.333… = 3.
pub const BURST_LEAVE: f64 = 1.0 / 3.0;

/// How frames are lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LossKind {
    Iid,
    Burst,
}

impl LossKind {
    pub fn name(self) -> &'static str {
        match self {
            LossKind::Iid => "iid",
            LossKind::Burst => "burst",
        }
    }
}

/// The channel (as `--channel` spells it) that loses `loss` of the frames
/// in the way of `kind`; loss 0 is the perfect channel.
pub fn channel_for(kind: LossKind, loss: f64) -> String {
    if loss == 0.0 {
        return "perfect".into();
    }
    match kind {
        LossKind::Iid => format!("loss:{loss}"),
        LossKind::Burst => {
            let enter = loss * BURST_LEAVE / (1.0 - loss);
            format!("burst:{enter}:{BURST_LEAVE}")
        }
    }
}

/// One mission of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    pub kind: LossKind,
    pub loss: f64,
    pub seed: u64,
    pub reward: f32,
    /// The same seed on the perfect channel.
    pub perfect_reward: f32,
    pub collisions: u32,
    pub stale_view_collisions: u32,
    pub movement_failure_collisions: u32,
    pub view_divergence: f64,
}

/// One point of the curve: a loss rate over all seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub kind: LossKind,
    pub loss: f64,
    pub mean_reward: f64,
    /// Mean reward over the perfect channel's mean reward.
    pub retention: f64,
    /// Half-width of its 95 % confidence interval, paired by seed
    /// ([`Interval::ratio_of_paired_means`]).
    pub retention_half_width: f64,
    pub collisions: u32,
    pub stale_view_collisions: u32,
}

/// A whole sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub perfect_mean: f64,
    pub rows: Vec<SweepRow>,
    pub points: Vec<SweepPoint>,
}

/// Runs the sweep: `mission(channel, seed)` for seeds `0..seeds` on the
/// perfect channel once, then for every kind and loss (loss 0 reuses the
/// perfect runs). Loss rates must be in [0, 1).
pub fn run(
    kinds: &[LossKind],
    losses: &[f64],
    seeds: u64,
    mut mission: impl FnMut(&str, u64) -> Result<MissionReport, SimError>,
) -> Result<Sweep, SimError> {
    if let Some(bad) = losses.iter().find(|p| !(0.0..1.0).contains(*p)) {
        return Err(ArgError::new("--losses", bad.to_string(), "each in [0, 1)").into());
    }
    if seeds == 0 {
        return Err(ArgError::new("--seeds", "0", "at least 1").into());
    }
    let perfect = (0..seeds)
        .map(|seed| mission("perfect", seed))
        .collect::<Result<Vec<_>, _>>()?;
    let perfect_mean = mean(perfect.iter().map(|r| f64::from(r.reward)));
    let mut rows = Vec::new();
    let mut points = Vec::new();
    for &kind in kinds {
        for &loss in losses {
            let channel = channel_for(kind, loss);
            let first = rows.len();
            for (seed, reference) in (0..seeds).zip(&perfect) {
                let r = if loss == 0.0 {
                    reference.clone()
                } else {
                    mission(&channel, seed)?
                };
                rows.push(SweepRow {
                    kind,
                    loss,
                    seed,
                    reward: r.reward,
                    perfect_reward: reference.reward,
                    collisions: r.collisions,
                    stale_view_collisions: r.collisions_stale_view,
                    movement_failure_collisions: r.collisions_movement_failure,
                    view_divergence: r.view_divergence,
                });
            }
            let these = &rows[first..];
            let mean_reward = mean(these.iter().map(|r| f64::from(r.reward)));
            let retention = Interval::ratio_of_paired_means(
                these
                    .iter()
                    .map(|r| (f64::from(r.reward), f64::from(r.perfect_reward))),
            );
            points.push(SweepPoint {
                kind,
                loss,
                mean_reward,
                retention: retention.mean,
                retention_half_width: retention.half_width,
                collisions: these.iter().map(|r| r.collisions).sum(),
                stale_view_collisions: these.iter().map(|r| r.stale_view_collisions).sum(),
            });
        }
    }
    Ok(Sweep {
        perfect_mean,
        rows,
        points,
    })
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n.max(1) as f64
}

impl Sweep {
    /// `sweep.csv`: one line per mission.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "kind,loss,seed,reward,perfect_reward,collisions,stale_view_collisions,movement_failure_collisions,view_divergence\n",
        );
        for r in &self.rows {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                r.kind.name(),
                r.loss,
                r.seed,
                r.reward,
                r.perfect_reward,
                r.collisions,
                r.stale_view_collisions,
                r.movement_failure_collisions,
                r.view_divergence
            );
        }
        out
    }

    /// The table the command prints: one line per point.
    pub fn table(&self) -> String {
        let mut out =
            String::from("kind   loss  mean_reward  retention (95 %)  collisions  stale_view\n");
        for p in &self.points {
            let _ = writeln!(
                out,
                "{:<5}  {:>4.2}  {:>11.2}  {:>7.3} ± {:<5.3}   {:>10}  {:>10}",
                p.kind.name(),
                p.loss,
                p.mean_reward,
                p.retention,
                p.retention_half_width,
                p.collisions,
                p.stale_view_collisions
            );
        }
        out
    }

    /// Retention against loss, one series per kind (for the plot).
    pub fn series(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        let mut out: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for p in &self.points {
            match out.iter_mut().find(|(k, _)| k == p.kind.name()) {
                Some((_, points)) => points.push((p.loss, p.retention)),
                None => out.push((p.kind.name().to_string(), vec![(p.loss, p.retention)])),
            }
        }
        out
    }
}

impl Sweep {
    /// Writes `sweep.csv` and `retention.svg` into `dir`, the picture
    /// captioned with `what` (the map, policy, fleet and seeds).
    pub fn write(
        &self,
        dir: &std::path::Path,
        what: &str,
    ) -> Result<Vec<std::path::PathBuf>, SimError> {
        std::fs::create_dir_all(dir).map_err(SimError::io(dir))?;
        let csv = dir.join("sweep.csv");
        std::fs::write(&csv, self.csv()).map_err(SimError::io(&csv))?;
        let svg = dir.join("retention.svg");
        shore::plot::write_retention(&svg, what, &self.series()).map_err(|e| {
            SimError::Lake(shore::ShoreError::Picture {
                path: svg.clone(),
                what: e.to_string(),
            })
        })?;
        Ok(vec![csv, svg])
    }
}
