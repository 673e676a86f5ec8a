//! The battery scenario (`firmware_sim batteries`): the same missions with
//! batteries and without, seed for seed, on each channel, and the share of
//! the reward the batteries cost with its 95 % interval, paired by seed.
//!
//! A pair shares its seed, so its deploy cells, failure draws and channel
//! are the same with batteries as without: the difference is what the
//! charges did. The interval is the delta method for a ratio of paired
//! means ([`Interval::ratio_of_paired_means`]), as the loss sweep's.

use std::fmt::Write as _;

use crate::compare::Interval;
use crate::error::{ArgError, SimError};
use crate::mission::MissionReport;

/// One channel of the scenario, over seeds `0..seeds`.
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryPoint {
    /// As `mission --channel` spells it.
    pub channel: String,
    pub seeds: u64,
    /// Mean reward with batteries.
    pub mean_batteries: f64,
    /// Mean reward of the same seeds without.
    pub mean_no_batteries: f64,
    /// R̄(batteries) / R̄(no batteries) − 1: negative is reward lost.
    pub loss: f64,
    /// Half-width of its 95 % interval.
    pub loss_half_width: f64,
    /// Stale-view collisions of both halves together.
    pub stale_view_collisions: u32,
}

/// Runs the scenario: `mission(channel, seed, batteries)` for each channel
/// and seed `0..seeds`, with batteries and without.
pub fn run(
    channels: &[String],
    seeds: u64,
    mut mission: impl FnMut(&str, u64, bool) -> Result<MissionReport, SimError>,
) -> Result<Vec<BatteryPoint>, SimError> {
    if seeds < 2 {
        let expected = "at least 2 (the interval needs two pairs)";
        return Err(ArgError::new("--seeds", seeds.to_string(), expected).into());
    }
    if channels.is_empty() {
        return Err(ArgError::new("--channel", "", "at least one").into());
    }
    let mut points = Vec::with_capacity(channels.len());
    for channel in channels {
        let mut pairs = Vec::new();
        let mut stale = 0;
        for seed in 0..seeds {
            let on = mission(channel, seed, true)?;
            let off = mission(channel, seed, false)?;
            stale += on.collisions_stale_view + off.collisions_stale_view;
            pairs.push((f64::from(on.reward), f64::from(off.reward)));
        }
        let ratio = Interval::ratio_of_paired_means(pairs.iter().copied());
        points.push(BatteryPoint {
            channel: channel.clone(),
            seeds,
            mean_batteries: Interval::of(pairs.iter().map(|p| p.0)).mean,
            mean_no_batteries: Interval::of(pairs.iter().map(|p| p.1)).mean,
            loss: ratio.mean - 1.0,
            loss_half_width: ratio.half_width,
            stale_view_collisions: stale,
        });
    }
    Ok(points)
}

/// The Markdown header of [`table_rows`].
pub const TABLE_HEADER: &str = "| policy | channel | seeds | R̄ batteries | R̄ no batteries | reward loss (95 %) | stale-view collisions |\n| --- | --- | ---: | ---: | ---: | ---: | ---: |\n";

/// One Markdown row per point, `policy` naming what decided.
pub fn table_rows(policy: &str, points: &[BatteryPoint]) -> String {
    let mut out = String::new();
    for p in points {
        let _ = writeln!(
            out,
            "| {policy} | {} | {} | {:.2} | {:.2} | {:+.1} ± {:.1} % | {} |",
            p.channel,
            p.seeds,
            p.mean_batteries,
            p.mean_no_batteries,
            100.0 * p.loss,
            100.0 * p.loss_half_width,
            p.stale_view_collisions
        );
    }
    out
}

/// The policy as the table names it: a model by its file's stem (as
/// `compare` does), a baseline by its name, `+planner:I` when the planner
/// decides.
pub fn policy_label(policy: &crate::policy::PolicyName, planner: Option<u32>) -> String {
    use crate::policy::PolicyName;
    let (mut name, budget) = match policy {
        PolicyName::Model { path, planner } => (
            path.file_stem()
                .unwrap_or(path.as_os_str())
                .to_string_lossy()
                .into_owned(),
            planner.map(|c| c.iterations),
        ),
        PolicyName::LawnMower => ("lawnmower".into(), None),
        PolicyName::Greedy => ("greedy".into(), None),
        PolicyName::Random => ("random".into(), None),
        PolicyName::Rollout(k) => (format!("rollout:{k}"), None),
        // The planner's warm start is greedy; a carried plan says so.
        PolicyName::Planner { config, carry } => (
            if *carry { "greedy-carry" } else { "greedy" }.into(),
            Some(config.iterations),
        ),
    };
    if let Some(iterations) = planner.or(budget) {
        name += &format!("+planner:{iterations}");
    }
    name
}
