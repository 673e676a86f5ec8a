//! The battery scenario as a library: each seed runs once with batteries
//! and once without on each channel, its means are those missions' own
//! rewards, a fleet that runs flat loses reward, and its table row is the
//! one worked out by hand.

mod common;

use firmware_sim::batteries::{self, BatteryPoint};
use firmware_sim::channel::ChannelSpec;
use firmware_sim::error::SimError;
use firmware_sim::mission::{self, MissionReport, MissionSpec, PolicySpec};
use onboard::no_heap::pilot::FallbackKind;

fn greedy_mission(channel: &str, seed: u64, on: bool) -> Result<MissionReport, SimError> {
    let mut spec = MissionSpec::new(2, PolicySpec::Baseline(FallbackKind::Greedy), seed);
    spec.steps = 10;
    spec.channel = ChannelSpec::parse(channel, 9)?;
    // Boat 0 starts with a tenth of a charge: it dies within the mission.
    spec.batteries = on;
    spec.charges = on.then(|| vec![0.1, 1.0]);
    Ok(mission::run_inprocess(common::map14(), &spec)?)
}

#[test]
fn each_seed_runs_with_batteries_and_without_on_each_channel() {
    let channels = ["perfect".to_string(), "loss:0.3".to_string()];
    let mut calls = Vec::new();
    let mut rewards = Vec::new();
    let points = batteries::run(&channels, 3, |channel, seed, on| {
        calls.push((channel.to_string(), seed, on));
        let report = greedy_mission(channel, seed, on)?;
        assert_eq!(report.batteries, on);
        rewards.push(f64::from(report.reward));
        Ok(report)
    })
    .unwrap();
    let expected: Vec<_> = channels
        .iter()
        .flat_map(|c| (0..3).flat_map(move |s| [(c.clone(), s, true), (c.clone(), s, false)]))
        .collect();
    assert_eq!(calls, expected);
    assert_eq!(points.len(), 2);
    for (p, rewards) in points.iter().zip(rewards.chunks(6)) {
        let on: f64 = rewards.iter().step_by(2).sum::<f64>() / 3.0;
        let off: f64 = rewards.iter().skip(1).step_by(2).sum::<f64>() / 3.0;
        assert!((p.mean_batteries - on).abs() < 1e-9, "{p:?}");
        assert!((p.mean_no_batteries - off).abs() < 1e-9, "{p:?}");
        assert!((p.loss - (on / off - 1.0)).abs() < 1e-9, "{p:?}");
        assert!(p.loss_half_width.is_finite(), "{p:?}");
        // A boat that dies early earns nothing after: the fleet loses.
        assert!(p.loss < 0.0, "{p:?}");
    }
    assert_eq!(points[1].channel, "loss:0.3");
}

#[test]
fn a_row_is_the_one_worked_out_by_hand() {
    let point = BatteryPoint {
        channel: "loss:0.3".into(),
        seeds: 1000,
        mean_batteries: 34.054,
        mean_no_batteries: 36.946,
        loss: -0.0791,
        loss_half_width: 0.0104,
        stale_view_collisions: 0,
    };
    assert_eq!(
        batteries::table_rows("ddql_n3_battery", &[point]),
        "| ddql_n3_battery | loss:0.3 | 1000 | 34.05 | 36.95 | -7.9 ± 1.0 % | 0 |\n"
    );
    // The header has the row's seven columns.
    let header = batteries::TABLE_HEADER.lines().next().unwrap();
    assert_eq!(header.matches('|').count(), 8);
}

#[test]
fn bad_scenario_arguments_are_refused_by_name() {
    let never = |_: &str, _: u64, _: bool| -> Result<MissionReport, SimError> {
        unreachable!("no mission runs")
    };
    let e = batteries::run(&["perfect".into()], 1, never)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--seeds \"1\": expected at least 2"), "{e}");
    let e = batteries::run(&[], 5, never).unwrap_err().to_string();
    assert!(e.starts_with("--channel"), "{e}");
}
