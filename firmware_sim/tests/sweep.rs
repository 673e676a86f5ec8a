//! The loss sweep as a library: the channels it asks for lose what they
//! say (checked against the Gilbert–Elliott stationary loss worked out by
//! hand), the perfect runs are the reference seed for seed, and every
//! retention is the mean of its rows over the perfect mean.

mod common;

use firmware_sim::channel::{ChannelSpec, Impairment};
use firmware_sim::error::SimError;
use firmware_sim::mission::{self, MissionSpec, PolicySpec};
use firmware_sim::sweep::{self, BURST_LEAVE, LossKind};
use onboard::no_heap::pilot::FallbackKind;

#[test]
fn each_loss_is_the_channel_it_names() {
    assert_eq!(sweep::channel_for(LossKind::Iid, 0.0), "perfect");
    assert_eq!(sweep::channel_for(LossKind::Burst, 0.0), "perfect");
    let iid = ChannelSpec::parse(&sweep::channel_for(LossKind::Iid, 0.3), 9).unwrap();
    assert_eq!(iid.impairments, vec![Impairment::Loss(0.3)]);
    // A two-state chain that loses every frame in its bad state: the
    // stationary share of bad is enter / (enter + leave). For a mean loss
    // of 1/4 with leave = 1/3: enter = (1/4)(1/3)/(3/4) = 1/9.
    let burst = ChannelSpec::parse(&sweep::channel_for(LossKind::Burst, 0.25), 9).unwrap();
    let [
        Impairment::Burst {
            enter,
            leave,
            loss_bad,
        },
    ] = burst.impairments[..]
    else {
        panic!("{burst:?}");
    };
    assert!((enter - 1.0 / 9.0).abs() < 1e-12, "{enter}");
    assert!((leave - 1.0 / 3.0).abs() < 1e-12 && leave == BURST_LEAVE);
    assert_eq!(loss_bad, 1.0);
    assert!((enter / (enter + leave) - 0.25).abs() < 1e-12);
}

#[test]
fn a_sweep_of_real_missions_keeps_its_books() {
    let map = common::map14();
    let mut calls = Vec::new();
    let result = sweep::run(
        &[LossKind::Iid, LossKind::Burst],
        &[0.0, 0.4],
        2,
        |channel, seed| {
            calls.push((channel.to_string(), seed));
            let mut spec = MissionSpec::new(2, PolicySpec::Baseline(FallbackKind::Greedy), seed);
            spec.steps = 8;
            spec.channel = ChannelSpec::parse(channel, 9)?;
            Ok(mission::run_inprocess(map.clone(), &spec)?)
        },
    )
    .unwrap();
    // The perfect channel once per seed, then each lossy point per seed;
    // loss 0 reuses the perfect runs.
    assert_eq!(calls.len(), 2 + 2 * 2);
    assert_eq!(calls.iter().filter(|(c, _)| c == "perfect").count(), 2);
    assert_eq!(result.rows.len(), 2 * 2 * 2);
    assert_eq!(result.points.len(), 4);
    let perfect_mean = (result.rows[0].perfect_reward + result.rows[1].perfect_reward) as f64 / 2.0;
    assert!((result.perfect_mean - perfect_mean).abs() < 1e-4);
    for p in &result.points {
        let rows: Vec<_> = result
            .rows
            .iter()
            .filter(|r| r.kind == p.kind && r.loss == p.loss)
            .collect();
        assert_eq!(rows.len(), 2);
        let mean = rows.iter().map(|r| f64::from(r.reward)).sum::<f64>() / 2.0;
        assert!((p.mean_reward - mean).abs() < 1e-9);
        assert!((p.retention - mean / perfect_mean).abs() < 1e-9);
        if p.loss == 0.0 {
            assert_eq!(p.retention, 1.0);
            assert_eq!(p.retention_half_width, 0.0);
            assert!(rows.iter().all(|r| r.reward == r.perfect_reward));
        }
    }
    // The CSV has a header and a line per mission; the series a curve per kind.
    assert_eq!(result.csv().lines().count(), 1 + 8);
    let series = result.series();
    assert_eq!(series.len(), 2);
    assert_eq!(series[1].0, "burst");
    assert_eq!(series[1].1.len(), 2);
}

#[test]
fn bad_sweep_arguments_are_refused_by_name() {
    let never = |_: &str, _: u64| -> Result<mission::MissionReport, SimError> {
        unreachable!("no mission runs")
    };
    let e = sweep::run(&[LossKind::Iid], &[0.1, 1.0], 2, never)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--losses"), "{e}");
    let e = sweep::run(&[LossKind::Iid], &[0.1], 0, never)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--seeds"), "{e}");
}
