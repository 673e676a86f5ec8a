//! The paired evaluation: its interval worked by hand, its runs equal to
//! the serial evaluation episode by episode whatever the thread count, and
//! its pairing on the same episodes.

mod common;

use firmware_sim::compare::{Interval, PolicyRun, pair, run_policy};
use firmware_sim::env::{Env, EnvConfig};
use firmware_sim::eval::evaluate;
use firmware_sim::policy::by_name;

#[test]
fn the_interval_is_1_96_standard_errors() {
    // 1, 2, 3, 4: mean 2.5, sample variance 5/3, standard error
    // sqrt(5/12) = 0.645497, half-width 1.265174.
    let i = Interval::of([1.0, 2.0, 3.0, 4.0]);
    assert_eq!(i.mean, 2.5);
    assert!((i.half_width - 1.265_174).abs() < 1e-6, "{i:?}");
    assert!(i.above_zero());
    assert!(!Interval::of([-1.0, 2.0]).above_zero());
}

#[test]
fn a_run_in_table_3_form_is_worked_by_hand() {
    // R 1, 2, 3, 4: R_max 4, R̄ 2.5, σ_R = sqrt(5/3) = 1.290994; μ 5, 3, 4,
    // 6: μ_min 3, μ̄ 4.5.
    let run = PolicyRun {
        policy: "by hand".into(),
        rewards: vec![1.0, 2.0, 3.0, 4.0],
        mus: vec![5.0, 3.0, 4.0, 6.0],
        seconds: 1.0,
    };
    let t = run.table3();
    assert_eq!(
        (t.r_max, t.r_mean.mean, t.mu_min, t.mu_mean),
        (4.0, 2.5, 3.0, 4.5)
    );
    assert!((t.r_std - 1.290_994).abs() < 1e-6, "{t:?}");
    assert_eq!(t.r_mean, Interval::of([1.0, 2.0, 3.0, 4.0]));
}

#[test]
fn runs_match_the_serial_evaluation_whatever_the_threads() {
    // The carrying planner too: its plan is carried within an episode and
    // never into the next, whichever episodes a thread's policy plays.
    let map = common::map14();
    let cfg = EnvConfig::paper(2);
    for name in ["planner:50", "planner-carry:50"] {
        let make = |env: &Env| by_name(name, env);
        let one = run_policy(&map, &cfg, &make, 12, 5, 1).unwrap();
        let three = run_policy(&map, &cfg, &make, 12, 5, 3).unwrap();
        assert_eq!(one.policy, name);
        assert_eq!(one.rewards, three.rewards, "{name}");
        assert_eq!(one.mus, three.mus, "{name}");
        let mut serial = by_name(name, &Env::new(map.clone(), cfg.clone(), 5).unwrap()).unwrap();
        let report = evaluate(
            map.clone(),
            "ypacarai_14x10",
            cfg.clone(),
            serial.as_mut(),
            12,
            5,
        )
        .unwrap();
        let mean = one.rewards.iter().sum::<f32>() / 12.0;
        assert!(
            (report.r_mean - mean).abs() < 1e-4,
            "{name}: {} vs {mean}",
            report.r_mean
        );
    }
}

#[test]
fn pairs_are_taken_episode_by_episode() {
    let map = common::map14();
    let cfg = EnvConfig::paper(3);
    let greedy = |env: &Env| by_name("greedy", env);
    let mower = |env: &Env| by_name("lawnmower", env);
    let runs = [
        run_policy(&map, &cfg, &greedy, 40, 11, 2).unwrap(),
        run_policy(&map, &cfg, &mower, 40, 11, 2).unwrap(),
    ];
    let paired = pair(&runs, &["lawnmower"]);
    assert_eq!(paired.len(), 1);
    assert_eq!(paired[0].policy, "greedy");
    let by_hand = Interval::of(
        runs[0]
            .rewards
            .iter()
            .zip(&runs[1].rewards)
            .map(|(g, l)| f64::from(*g) - f64::from(*l)),
    );
    assert_eq!(paired[0].difference, by_hand);
}

#[test]
fn a_ratio_of_paired_means_is_the_delta_method_worked_by_hand() {
    // Worked by hand: b = 10, 20, 30 (mean 20), a = 9, 18, 30 (mean 19):
    // ρ = 0.95; residuals a − 0.95 · b = −0.5, −1, 1.5 (mean 0, sample
    // variance 1.75); half-width 1.96 · √(1.75 / 3) / 20.
    let r = Interval::ratio_of_paired_means([(9.0, 10.0), (18.0, 20.0), (30.0, 30.0)]);
    assert!((r.mean - 0.95).abs() < 1e-12, "{r:?}");
    let expected = 1.96 * (1.75f64 / 3.0).sqrt() / 20.0;
    assert!(
        (r.half_width - expected).abs() < 1e-12,
        "{r:?} against {expected}"
    );
    // Equal on every pair is ratio 1, exactly, with no width.
    let same = Interval::ratio_of_paired_means([(5.0, 5.0), (7.0, 7.0)]);
    assert_eq!((same.mean, same.half_width), (1.0, 0.0));
    // No base to divide by: ratio 0, width unknown.
    for zero in [vec![(1.0, 0.0), (2.0, 0.0)], vec![]] {
        let r = Interval::ratio_of_paired_means(zero);
        assert_eq!(r.mean, 0.0);
        assert!(r.half_width.is_nan());
    }
}
