//! The rollout planner: one step of policy improvement over greedy, so
//! never worse than greedy where its rollouts are exact; blind to the real
//! move failures; deterministic for a seed.

mod common;

use firmware_sim::env::{Env, EnvConfig, episode_seed};
use firmware_sim::eval::{evaluate, run_episode};
use firmware_sim::policy::{GreedyPolicy, RolloutPolicy, baseline};

use common::map14;

#[test]
fn without_failures_the_planner_never_does_worse_than_greedy() {
    // No failures: one rollout is the exact value of greedy after a move,
    // and the planner only leaves greedy's move for a better one, so each
    // episode's R is at least greedy's (the policy improvement theorem).
    let mut cfg = EnvConfig::paper(3);
    cfg.failure_probability = 0.0;
    let mut env = Env::new(map14(), cfg, 0).unwrap();
    let (mut greedy, mut rollout) = (GreedyPolicy, RolloutPolicy::new(1));
    let mut gained = 0.0;
    for k in 0..6 {
        let seed = episode_seed(7, k);
        let g = run_episode(&mut env, &mut greedy, k, seed).reward;
        let r = run_episode(&mut env, &mut rollout, k, seed).reward;
        assert!(r >= g - 1e-3, "episode {k}: rollout {r} < greedy {g}");
        gained += r - g;
    }
    assert!(
        gained > 1.0,
        "the planner found nothing over greedy in 6 episodes ({gained})"
    );
}

#[test]
fn the_planner_does_not_see_or_change_the_real_failures_and_repeats_for_a_seed() {
    let cfg = EnvConfig::paper(2);
    let run = |policy: &mut dyn firmware_sim::policy::SimPolicy| {
        evaluate(map14(), "ypacarai_14x10", cfg.clone(), policy, 4, 3).unwrap()
    };
    let greedy = run(&mut GreedyPolicy);
    let a = run(&mut RolloutPolicy::new(4));
    let b = run(baseline("rollout:4").unwrap().as_mut());
    // Same episodes, same failure draws in the real environment: the
    // planner's rollouts run on clones with their own streams.
    assert_eq!(a.failures_per_episode, greedy.failures_per_episode);
    assert_eq!(
        (a.r_mean, a.best.trajectories.clone()),
        (b.r_mean, b.best.trajectories.clone())
    );
    assert_ne!(
        a.r_mean, greedy.r_mean,
        "the planner played greedy's episodes move for move"
    );
}

#[test]
fn rollout_baseline_names() {
    assert_eq!(baseline("rollout").unwrap().name(), "rollout");
    assert!(baseline("rollout:16").is_some());
    for bad in ["rollout:0", "rollout:", "rollout:x", "rollout:-1"] {
        assert!(baseline(bad).is_none(), "{bad} accepted");
    }
}
