//! Missions of real agents on the channel model: a perfect channel
//! reproduces the centralized simulator step for step; hostile frames
//! never change a view; lossy channels keep the fleet patrolling safely;
//! dead boats become obstacles.

mod common;

use std::path::Path;

use firmware_sim::channel::ChannelSpec;
use firmware_sim::mission::{
    MissionError, MissionSpec, PolicySpec, run_centralized, run_inprocess,
};
use onboard::no_heap::pilot::FallbackKind;
use onboard::no_heap::planner::PlannerConfig;

use common::map14;

fn model(name: &str) -> PolicySpec {
    PolicySpec::Model(Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../models/{name}.onnx")))
}

#[test]
fn a_perfect_channel_reproduces_the_centralized_trajectory_step_for_step() {
    let map = map14();
    let cases = [
        (3, model("ddql_n3"), false),
        (2, model("ddql_n2"), false),
        (3, model("idql_n3"), false),
        (3, model("ddql_n3_battery"), true),
        (4, PolicySpec::Baseline(FallbackKind::Greedy), false),
        (3, PolicySpec::Baseline(FallbackKind::LawnMower), true),
        // The fleet planner on every boat (greedy is only its fallback;
        // with a model, the network's move is its second warm start).
        (3, PolicySpec::Baseline(FallbackKind::Greedy), false),
        (4, PolicySpec::Baseline(FallbackKind::Greedy), true),
        (3, model("ddql_n3"), false),
    ];
    for (case, (agents, policy, batteries)) in cases.into_iter().enumerate() {
        for seed in [1u64, 7] {
            let mut spec = MissionSpec::new(agents, policy.clone(), seed);
            spec.batteries = batteries;
            if case >= 6 {
                spec.planner = Some(PlannerConfig {
                    iterations: 300,
                    ..PlannerConfig::default()
                });
            }
            let central = run_centralized(map.clone(), &spec).unwrap();
            let fleet = run_inprocess(map.clone(), &spec).unwrap();
            let what = format!(
                "{} N={agents} seed {seed} batteries {batteries} planner {:?}",
                policy.name(),
                spec.planner
            );
            assert_eq!(fleet.trajectories, central.trajectories, "{what}");
            assert_eq!(fleet.reward, central.reward, "{what}");
            assert_eq!(fleet.view_divergence, 0.0, "{what}");
            assert_eq!(fleet.collisions_stale_view, 0, "{what}");
            for b in &fleet.boats {
                assert_eq!(b.stats.decisions_with_silent_peers, 0, "{what}");
                let planned = spec.planner.is_some();
                assert_eq!(b.stats.planner_decisions > 0, planned, "{what}");
                assert_eq!(b.stats.planner_timeouts, 0, "{what}");
                assert_eq!(
                    b.stats.rejected.bad_mic + b.stats.rejected.replayed + b.stats.rejected.other(),
                    0
                );
            }
        }
    }
}

#[test]
fn forged_replayed_and_corrupted_frames_are_rejected_and_change_no_view() {
    let map = map14();
    let mut clean = MissionSpec::new(3, model("ddql_n3"), 5);
    clean.channel = ChannelSpec::perfect(9);
    let reference = run_inprocess(map.clone(), &clean).unwrap();
    let mut hostile = clean.clone();
    hostile.channel = ChannelSpec::parse("attack:1", 9).unwrap();
    let attacked = run_inprocess(map.clone(), &hostile).unwrap();
    let c = &attacked.channel_stats;
    assert!(c.forged_injected > 50 && c.replays_injected > 50, "{c:?}");
    let mic: u32 = attacked
        .boats
        .iter()
        .map(|b| b.stats.rejected.bad_mic)
        .sum();
    let replayed: u32 = attacked
        .boats
        .iter()
        .map(|b| b.stats.rejected.replayed + b.stats.rejected.stale)
        .sum();
    // Every injected frame reaches the two boats other than the one it was
    // made from (that one drops it as its own).
    assert_eq!(
        u64::from(mic),
        2 * c.forged_injected,
        "{:?}",
        attacked.boats
    );
    assert_eq!(
        u64::from(replayed),
        2 * c.replays_injected,
        "{:?}",
        attacked.boats
    );
    assert_eq!(attacked.trajectories, reference.trajectories);
    assert_eq!(attacked.view_divergence, 0.0);

    // Bit flips: every corrupted copy fails its MIC; none is merged.
    let mut noisy = clean.clone();
    noisy.channel = ChannelSpec::parse("corrupt:0.3", 9).unwrap();
    let r = run_inprocess(map.clone(), &noisy).unwrap();
    let rejected: u64 = r
        .boats
        .iter()
        .map(|b| u64::from(b.stats.rejected.bad_mic + b.stats.rejected.other()))
        .sum();
    assert_eq!(rejected, r.channel_stats.corrupted);
    assert!(r.channel_stats.corrupted > 10);
}

#[test]
fn duplicates_and_reordering_count_each_visit_once() {
    let map = map14();
    let mut spec = MissionSpec::new(3, model("ddql_n3"), 11);
    let reference = run_inprocess(map.clone(), &spec).unwrap();
    spec.channel = ChannelSpec::parse("dup:0.5+delay:2500", 9).unwrap();
    let r = run_inprocess(map.clone(), &spec).unwrap();
    assert!(r.channel_stats.duplicated > 10);
    let replayed: u32 = r.boats.iter().map(|b| b.stats.rejected.replayed).sum();
    assert!(u64::from(replayed) >= r.channel_stats.duplicated / 2);
    // Delays stay inside the step, so the views are complete at every deadline.
    assert_eq!(r.trajectories, reference.trajectories);
    assert_eq!(r.reward, reference.reward);
}

#[test]
fn lossy_channels_keep_patrolling_without_stale_view_collisions() {
    let map = map14();
    for channel in [
        "loss:0.3",
        "loss:0.5",
        "burst:0.1:0.3",
        "partition:0:5-12",
        "range:4",
    ] {
        for seed in 0..4u64 {
            let mut spec = MissionSpec::new(3, model("ddql_n3"), seed);
            spec.channel = ChannelSpec::parse(channel, 9).unwrap();
            let r = run_inprocess(map.clone(), &spec).unwrap();
            eprintln!(
                "{channel} seed {seed}: R {} collisions {} (stale {}, failure {}) illegal {} divergence {:.2} careful {:?}",
                r.reward,
                r.collisions,
                r.collisions_stale_view,
                r.collisions_movement_failure,
                r.illegal,
                r.view_divergence,
                r.boats
                    .iter()
                    .map(|b| b.stats.careful_decisions)
                    .collect::<Vec<_>>()
            );
            assert_eq!(
                r.collisions_stale_view, 0,
                "{channel} seed {seed}: {:?}",
                r.log
            );
            assert!(r.reward > 0.0, "{channel} seed {seed}");
            assert!(r.boats.iter().all(|b| b.stats.decisions == 30));
        }
    }
}

#[test]
fn dead_boats_stop_and_are_obstacles_in_every_view() {
    // The paper's Fig. 19: 100 / 85 / 70 % for three boats.
    let map = map14();
    let mut spec = MissionSpec::new(3, model("ddql_n3_battery"), 3);
    spec.batteries = true;
    spec.charges = Some(vec![1.0, 0.85, 0.70]);
    spec.steps = 30;
    let r = run_inprocess(map.clone(), &spec).unwrap();
    // 0.70 · 30 = 21 moves, 0.85 · 30 = 25.
    assert_eq!(r.boats[2].died_at, Some(21));
    assert_eq!(r.boats[1].died_at, Some(25));
    // A full battery lasts the 30-step mission exactly.
    assert_eq!(r.boats[0].died_at, Some(30));
    for (i, t) in r.trajectories.iter().enumerate() {
        if let Some(d) = r.boats[i].died_at {
            assert!(
                t[d as usize..].iter().all(|&c| c == t[d as usize]),
                "boat {i} moved after death"
            );
        }
    }
    assert!(
        r.log.iter().any(|l| l.contains("said farewell")),
        "{:?}",
        r.log
    );
    // The survivor keeps earning after the others stopped.
    let central = run_centralized(map.clone(), &spec).unwrap();
    assert_eq!(r.trajectories, central.trajectories);
    assert!(r.boats[0].reward > 0.0);
    let moved_late = r.trajectories[0][25..].windows(2).any(|w| w[0] != w[1]);
    assert!(moved_late, "the survivor patrols after step 25");
}

#[test]
fn a_refused_model_patrols_on_the_fallback_and_says_so() {
    let map = map14();
    // A model for 2 boats in a fleet of 3.
    let spec = MissionSpec::new(3, model("ddql_n2"), 2);
    let r = run_inprocess(map.clone(), &spec).unwrap();
    assert!(r.boats.iter().all(|b| b.model_refused.is_some()));
    assert!(
        r.boats
            .iter()
            .all(|b| b.stats.fallback_decisions == 30 && b.stats.network_decisions == 0)
    );
    assert!(r.log[0].contains("model refused"), "{:?}", r.log);
    let lawnmower = run_inprocess(
        map.clone(),
        &MissionSpec::new(3, PolicySpec::Baseline(FallbackKind::LawnMower), 2),
    )
    .unwrap();
    assert_eq!(r.trajectories, lawnmower.trajectories);
}

mod loopback {
    //! The same missions with one boat process per boat over loopback UDP
    //! (`sim_boat`, the deployed boat's assembly and loop on the hub's
    //! ports, from this workspace's target dir).
    use super::*;
    use firmware_sim::loopback::{Loopback, default_sim_boat, run_processes};
    use firmware_sim::mission::MissionReport;
    use firmware_sim::mission::event_log_name;
    use shore::review::{BoatLog, Review, review};

    /// The mission reviewed from the boats' event logs is the mission the
    /// ground truth ran: the same trajectories, final maps, μ and reward,
    /// deaths, and each boat's frames and decisions.
    fn reviewed_as_run(r: &MissionReport, lb: &Loopback) -> Review {
        let logs: Vec<BoatLog> = (0..r.agents)
            .map(|i| BoatLog::read(&lb.workdir.join(event_log_name(i))).unwrap())
            .collect();
        let v = review(&map14(), &logs).unwrap();
        assert_eq!(v.trajectories, r.trajectories);
        assert_eq!(v.final_idleness, r.final_idleness);
        assert_eq!(v.final_visits, r.final_visits);
        assert_eq!(v.mu, r.mu);
        assert_eq!(v.reward, r.reward);
        for (b, t) in v.boats.iter().zip(&r.boats) {
            // A battery that ends with the last step is never seen aboard.
            assert_eq!(b.died_at, t.died_at.filter(|&d| d < r.steps));
            if b.boots == 1 {
                assert_eq!(b.network + b.fallback + b.planner, t.stats.decisions);
                assert_eq!(b.frames_sent, t.stats.frames_sent);
                assert_eq!(b.rejected, t.stats.rejected);
                assert_eq!(b.steps_missing, 0);
            }
        }
        v
    }

    fn loopback(name: &str, restart: Option<(usize, u32)>) -> Loopback {
        let sim_boat = default_sim_boat();
        assert!(
            sim_boat.is_file(),
            "{} is not built: run `cargo test --workspace` (or cargo build -p firmware_sim)",
            sim_boat.display()
        );
        Loopback {
            sim_boat,
            map_dir: shore::maps::repo_maps_dir().join("ypacarai_14x10"),
            workdir: std::env::temp_dir()
                .join(format!("lakepatrol-loopback-{}-{name}", std::process::id())),
            restart,
            mavlink: false,
            autopilot_outage: None,
        }
    }

    #[test]
    fn processes_reproduce_the_centralized_trajectory_and_the_in_process_run() {
        let map = map14();
        for (policy, channel) in [
            (model("ddql_n3"), "perfect"),
            (PolicySpec::Baseline(FallbackKind::Greedy), "perfect"),
            // A deterministic (seeded) lossy channel: both runners agree.
            (model("ddql_n3"), "loss:0.3+dup:0.1"),
        ] {
            let mut spec = MissionSpec::new(3, policy.clone(), 9);
            spec.channel = ChannelSpec::parse(channel, 9).unwrap();
            let lb = loopback("same", None);
            let processes = run_processes(map.clone(), &spec, &lb).unwrap();
            reviewed_as_run(&processes, &lb);
            let inprocess = run_inprocess(map.clone(), &spec).unwrap();
            let what = format!("{} over {channel}", policy.name());
            assert_eq!(processes.runner, "processes");
            assert_eq!(processes.trajectories, inprocess.trajectories, "{what}");
            assert_eq!(processes.reward, inprocess.reward, "{what}");
            assert_eq!(processes.channel_stats, inprocess.channel_stats, "{what}");
            if channel == "perfect" {
                let central = run_centralized(map.clone(), &spec).unwrap();
                assert_eq!(processes.trajectories, central.trajectories, "{what}");
            }
        }
    }

    #[test]
    fn a_boat_process_that_dies_at_start_is_an_error_not_a_hang() {
        let map = map14();
        let spec = MissionSpec::new(3, model("ddql_n3"), 1);
        let mut lb = loopback("dies", None);
        lb.sim_boat = std::path::PathBuf::from("/bin/false");
        // An error, not a hang: it comes back, well within a generous
        // bound (how fast is a benchmark's question, not this test's).
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(run_processes(map, &spec, &lb));
        });
        let e = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .expect("the mission did not come back: it hangs on a dead boat")
            .unwrap_err();
        assert!(matches!(e, MissionError::Process { boat: 0, .. }), "{e:?}");
        assert!(e.to_string().contains("boat 0: exited"), "{e}");
    }

    #[test]
    fn a_killed_and_restarted_boat_rejoins_and_its_old_frames_stay_rejected() {
        let map = map14();
        let mut spec = MissionSpec::new(3, model("ddql_n3"), 3);
        // The attacker replays captured frames, old-epoch ones of boat 1 too.
        spec.channel = ChannelSpec::parse("attack:0.5", 9).unwrap();
        let lb = loopback("restart", Some((1, 12)));
        let r = run_processes(map.clone(), &spec, &lb).unwrap();
        // Its log holds both boots; every step was decided by one of them.
        let v = reviewed_as_run(&r, &lb);
        assert_eq!(v.boats[1].boots, 2);
        assert_eq!(v.boats[1].network, 30);
        assert!(
            r.log.iter().any(|l| l.contains("process killed")),
            "{:?}",
            r.log
        );
        // The mission completes; the new process decides the remaining steps.
        assert_eq!(r.trajectories[1].len(), 31);
        assert_eq!(r.boats[1].stats.decisions, 18);
        assert_eq!(r.boats[0].stats.decisions, 30);
        // Its new frames are accepted: at the end every view is the truth.
        assert_eq!(r.divergence_last_step, 0, "{:?}", r.log);
        // Replays of old-epoch frames are refused as stale by the others.
        assert!(r.boats[0].stats.rejected.stale + r.boats[2].stats.rejected.stale > 0);
        assert_eq!(r.collisions_stale_view, 0);
    }

    #[test]
    fn over_mavlink_the_boats_fly_the_same_mission() {
        // Position, battery and helm over MAVLink 2 to a simulated
        // autopilot per boat: the same trajectory as the in-process run,
        // batteries and a lossy channel included.
        let map = map14();
        let mut spec = MissionSpec::new(3, model("ddql_n3"), 4);
        spec.batteries = true;
        spec.channel = ChannelSpec::parse("loss:0.2+dup:0.05", 4).unwrap();
        let mut lb = loopback("mavlink", None);
        lb.mavlink = true;
        let over_mavlink = run_processes(map.clone(), &spec, &lb).unwrap();
        reviewed_as_run(&over_mavlink, &lb);
        let inprocess = run_inprocess(map.clone(), &spec).unwrap();
        assert_eq!(over_mavlink.trajectories, inprocess.trajectories);
        assert_eq!(over_mavlink.reward, inprocess.reward);
        assert_eq!(
            over_mavlink
                .boats
                .iter()
                .map(|b| b.died_at)
                .collect::<Vec<_>>(),
            inprocess
                .boats
                .iter()
                .map(|b| b.died_at)
                .collect::<Vec<_>>()
        );
        assert!(inprocess.boats.iter().any(|b| b.died_at.is_some()));
        for i in 0..3 {
            let found = format!("boat {i} at 0 ms: autopilot found: system 1, component 1");
            assert!(over_mavlink.log.contains(&found), "{:?}", over_mavlink.log);
        }
    }

    #[test]
    fn an_imported_lake_flies_over_mavlink_on_its_own_frame() {
        // trefoil_lake's map.toml has its [geo]: the boats and their
        // autopilots take the map's frame, not the simulator's origin.
        let map = common::load_map("trefoil_lake");
        let spec = MissionSpec::new(3, PolicySpec::Baseline(FallbackKind::Greedy), 2);
        let mut lb = loopback("imported", None);
        lb.map_dir = shore::maps::repo_maps_dir().join("trefoil_lake");
        lb.mavlink = true;
        let r = run_processes(map.clone(), &spec, &lb).unwrap();
        let inprocess = run_inprocess(map.clone(), &spec).unwrap();
        assert_eq!(r.trajectories, inprocess.trajectories);
        assert_eq!(r.reward, inprocess.reward);
        let toml = std::fs::read_to_string(lb.workdir.join("boat0.toml")).unwrap();
        assert!(!toml.contains("[geo]"), "{toml}");
    }

    #[test]
    fn a_silent_autopilot_makes_the_boat_hold_and_it_resumes() {
        let map = map14();
        let mut spec = MissionSpec::new(3, model("ddql_n3"), 0);
        // No movement failures: a boat that is not commanded stays put.
        spec.failure_probability = 0.0;
        let mut lb = loopback("outage", None);
        lb.mavlink = true;
        lb.autopilot_outage = Some((1, 10, 14));
        let r = run_processes(map.clone(), &spec, &lb).unwrap();
        reviewed_as_run(&r, &lb);
        let boat1: Vec<&String> = r.log.iter().filter(|l| l.starts_with("boat 1 ")).collect();
        let at = |needle: &str| {
            boat1
                .iter()
                .position(|l| l.contains(needle))
                .unwrap_or_else(|| panic!("no {needle:?} in {boat1:?}"))
        };
        let lost = at("AUTOPILOT LOST");
        let back = at("AUTOPILOT BACK IN GUIDED");
        assert!(lost < back);
        // No fix for exactly the four silent steps.
        let no_fix: Vec<&&String> = boat1
            .iter()
            .filter(|l| l.contains("no position fix"))
            .collect();
        assert_eq!(no_fix.len(), 4, "{no_fix:?}");
        for step in 10..14 {
            assert!(no_fix.iter().any(|l| l.contains(&format!("step {step}: "))));
        }
        // It held: no command reached the autopilot in steps 10..14, so it
        // stayed in its cell; before and after, it moved.
        let t = &r.trajectories[1];
        assert!(t[10..=14].iter().all(|&c| c == t[10]), "{:?}", &t[8..17]);
        assert_ne!(t[14], t[16], "it resumed");
        assert_eq!(r.boats[1].stats.decisions, 30);
        // The others never lost theirs.
        assert!(
            !r.log
                .iter()
                .any(|l| l.starts_with("boat 0 ") && l.contains("LOST"))
        );
    }
}

#[test]
fn the_summary_names_the_mission_and_each_boat() {
    let mut spec = MissionSpec::new(2, PolicySpec::Baseline(FallbackKind::Greedy), 4);
    spec.steps = 6;
    let r = run_inprocess(map14(), &spec).unwrap();
    let text = r.summary();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("mission: 2 boats, 6 steps, policy greedy"),
        "{text}"
    );
    assert!(
        lines[1].contains(&format!("reward R {:.2}", r.reward)),
        "{text}"
    );
    // A header, then one line per boat: id, reward, frames sent.
    assert_eq!(lines.len(), 4 + 2, "{text}");
    for (b, line) in r.boats.iter().zip(&lines[4..]) {
        let fields: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(fields[0], b.id.to_string());
        assert_eq!(fields[1], format!("{:.2}", b.reward));
        assert_eq!(fields[3], b.stats.frames_sent.to_string());
    }
}
