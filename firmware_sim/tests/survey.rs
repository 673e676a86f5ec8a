//! The survey comparison: paired (the same water, deploy and probe noise
//! for every policy), independent of its threads, every boat sampling
//! every cell it arrives in, and scores within their bounds.

use firmware_sim::env::EnvConfig;
use firmware_sim::policy::PolicyName;
use firmware_sim::survey::{SurveySpec, compare};
use onboard::no_heap::water::Parameter;

mod common;

fn spec(jobs: usize) -> SurveySpec {
    SurveySpec {
        parameter: Parameter::DissolvedOxygen,
        episodes: 6,
        seed: 3,
        step_s: 900.0,
        jobs,
    }
}

#[test]
fn a_survey_is_paired_and_does_not_depend_on_its_threads() {
    let map = common::map14();
    let cfg = EnvConfig::paper(2);
    let policies: Vec<PolicyName> = ["greedy", "greedy", "lawnmower"]
        .iter()
        .map(|p| p.parse().unwrap())
        .collect();
    let one = compare(&map, "ypacarai_14x10", &cfg, &policies, &spec(1)).unwrap();
    let two = compare(&map, "ypacarai_14x10", &cfg, &policies, &spec(2)).unwrap();
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    // The same policy twice: the same water and noise, the same scores.
    assert_eq!(one.runs[0].episodes, one.runs[1].episodes);
    for run in &one.runs {
        assert_eq!(run.episodes.len(), 6);
        for e in &run.episodes {
            // Two boats, deploy and 30 steps: at most 62 cells sampled.
            assert!((2..=2 * (cfg.mission_steps as usize + 1)).contains(&e.samples));
            assert!(e.gp_rmse.is_finite() && e.gp_rmse >= 0.0);
            assert!(e.gp_r2 <= 1.0 && e.idw_r2 <= 1.0);
        }
    }
    // Different policies visit different cells: different maps.
    assert_ne!(one.runs[0].episodes, one.runs[2].episodes);
    let md = one.markdown();
    assert!(
        md.contains("| greedy |") && md.contains("GP RMSE − greedy's (paired)"),
        "{md}"
    );
}
