//! The `firmware_sim` command line, run as a real process (and, on a
//! simulated mission's logs, the `shore` binary beside it).

mod common;

use std::process::Command;

fn sim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_firmware_sim"))
        .args(args)
        .output()
        .expect("firmware_sim runs")
}

#[test]
fn evaluate_json_is_one_object_with_the_table_3_fields() {
    let out = sim(&[
        "evaluate",
        "--agents",
        "2",
        "--policy",
        "lawnmower",
        "--episodes",
        "5",
        "--seed",
        "3",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "r_max",
        "r_mean",
        "r_std",
        "mu_min",
        "mu_mean",
        "collisions_per_episode",
        "illegal_per_episode",
        "failures_per_episode",
    ] {
        assert!(v[key].is_number(), "{key} missing");
    }
    assert_eq!(v["episodes"], 5);
    assert_eq!(v["agents"], 2);
    assert!(v["r_max"].as_f64().unwrap() >= v["r_mean"].as_f64().unwrap());
    // Same seed, same numbers.
    let again = sim(&[
        "evaluate",
        "--agents",
        "2",
        "--policy",
        "lawnmower",
        "--episodes",
        "5",
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(out.stdout, again.stdout);
}

#[test]
fn evaluate_plot_writes_the_two_maps_of_the_best_episode_readable_alone() {
    let dir = std::env::temp_dir().join(format!("lakepatrol-plot-{}", std::process::id()));
    let out = sim(&[
        "evaluate",
        "--agents",
        "3",
        "--policy",
        "greedy",
        "--battery",
        "--episodes",
        "3",
        "--plot",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    for (name, title, unit, top) in [
        (
            "idleness.svg",
            "Idleness at the end of the mission",
            "W: steps since sampled",
            "30",
        ),
        (
            "visits.svg",
            "Samples per cell over the mission",
            "visits",
            "",
        ),
    ] {
        let svg = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(svg.starts_with("<svg"));
        // 140 cells drawn, and three trajectories (the only lines of more
        // than two points: the legend's and markers' have two).
        assert!(svg.matches("<rect").count() >= 280);
        let trajectories = svg
            .split("<polyline")
            .skip(1)
            .filter(|l| {
                l.split("points=\"")
                    .nth(1)
                    .and_then(|p| p.split('"').next())
                    .is_some_and(|p| p.split_whitespace().count() > 2)
            })
            .count();
        assert_eq!(trajectories, 3, "{name}");
        // Readable alone: the title and what it is of, the colour scale's
        // unit and top, the legend, the distance bar.
        let text = |t: &str| {
            svg.contains(&format!(">{t}</text>")) || svg.contains(&format!(">\n{t}\n</text>"))
        };
        for t in [
            title,
            unit,
            "boat 0",
            "boat 1",
            "start",
            "end",
            "battery empty",
            "land",
            "2.2 km (2 cells)",
        ] {
            assert!(svg.contains(t), "{name}: no {t:?}");
        }
        assert!(
            svg.contains("map ypacarai_14x10 · greedy · seed "),
            "{name}"
        );
        assert!(svg.contains(" · 3 boats · cell 1100 m"), "{name}");
        // Batteries on, 30 steps: the boat with the least charge dies.
        assert!(svg.contains("(battery empty, step "), "{name}");
        if !top.is_empty() {
            assert!(text(top), "{name}: scale top {top}");
        }
    }
    // One page for the operator: the summary table and both pictures.
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.starts_with("<!doctype html>"), "{html}");
    let row = table.lines().last().unwrap();
    assert!(html.contains(row), "{html}");
    assert!(
        html.contains(r#"<img src="idleness.svg""#) && html.contains(r#"<img src="visits.svg""#)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let out = sim(&["evaluate", "--policy", "clever"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--policy <POLICY>': \"clever\" is not a policy"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let out = sim(&["evaluate", "--policy", "greedy", "--agents", "9"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("9 boats"));
    let out = sim(&["evaluate", "--policy", "greedy", "--map", "no_such_lake"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_lake"));
}

#[test]
fn evaluate_runs_an_exported_model_with_tract_and_refuses_a_mismatched_one() {
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/ddql_n2.onnx");
    let out = sim(&[
        "evaluate",
        "--agents",
        "2",
        "--policy",
        model,
        "--episodes",
        "5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["policy"], "ddql_n2");
    assert!(
        v["r_mean"].as_f64().unwrap() > 0.0,
        "a trained policy earns reward"
    );
    let out = sim(&["evaluate", "--agents", "3", "--policy", model]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("model commands 2 boats, the fleet has 3")
    );
}

/// A process mission with `--out`, then `shore review` of the event logs
/// its boats wrote: the same maps, byte for byte, and the same reward and μ.
#[test]
fn review_of_a_missions_event_logs_draws_the_missions_maps() {
    let Some(shore) = common::sibling_binary("shore") else {
        return;
    };
    let review = |args: &[&str]| {
        Command::new(&shore)
            .args(args)
            .output()
            .expect("shore runs")
    };
    let dir = std::env::temp_dir().join(format!("lakepatrol-cli-review-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (mission, reviewed) = (dir.join("mission"), dir.join("review"));
    let out = sim(&[
        "mission",
        "--runner",
        "processes",
        "--policy",
        "greedy",
        "--channel",
        "loss:0.2",
        "--seed",
        "5",
        "--out",
        mission.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let logs: Vec<String> = (0..3)
        .map(|i| {
            let p = mission.join("boats").join(format!("boat{i}.events.jsonl"));
            p.to_str().unwrap().to_string()
        })
        .collect();
    let mut args = vec!["review", "--out", reviewed.to_str().unwrap()];
    args.extend(logs.iter().map(String::as_str).rev());
    let out = review(&args);
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        summary.starts_with("review: 3 boats, 30 steps, from 3 event logs"),
        "{summary}"
    );
    // The drawing is the same, element for element (the captions differ:
    // a log knows no seed, and names the fallback as such).
    let drawing = |path: std::path::PathBuf| -> Vec<String> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| {
                ["<rect", "<polyline", "<circle"]
                    .iter()
                    .any(|e| l.starts_with(e))
            })
            .map(str::to_string)
            .collect()
    };
    for svg in ["idleness.svg", "visits.svg"] {
        let (a, b) = (drawing(mission.join(svg)), drawing(reviewed.join(svg)));
        assert!(a.len() > 280, "{svg}");
        assert_eq!(a, b, "{svg}");
    }
    let index = std::fs::read_to_string(reviewed.join("index.html")).unwrap();
    assert!(index.contains("from its event logs") && index.contains(r#"<img src="visits.svg""#));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(mission.join("mission.json")).unwrap()).unwrap();
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(reviewed.join("review.json")).unwrap()).unwrap();
    assert_eq!(m["reward"], r["reward"]);
    assert_eq!(m["mu"], r["mu"]);
    assert_eq!(m["trajectories"], r["trajectories"]);

    // Refused by name: another map, the same boat twice, a broken line.
    let out = review(&["review", "--map", "ypacarai_58x38", &logs[0]]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("boat0.events.jsonl: written on a 14×10 map"),
        "{err}"
    );
    let out = review(&["review", &logs[1], &logs[1]]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("two logs of boat 1"), "{err}");
    let broken = dir.join("broken.jsonl");
    let mut text = std::fs::read_to_string(&logs[2]).unwrap();
    text.insert_str(text.find('\n').unwrap() + 1, "{\"kind\":\"step\"}\n");
    std::fs::write(&broken, text).unwrap();
    let out = review(&["review", broken.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("broken.jsonl: line 2: not an event record"),
        "{err}"
    );
}

#[test]
fn batteries_prints_the_means_of_the_missions_it_pairs() {
    let fleet = [
        "--agents",
        "2",
        "--policy",
        "greedy",
        "--steps",
        "10",
        "--channel",
        "loss:0.3",
    ];
    let charges = ["--charges", "0.1,1"];
    let out = sim(&[
        &["batteries", "--seeds", "2", "--header"][..],
        &fleet,
        &charges,
    ]
    .concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(
        lines[0].starts_with("| policy | channel | seeds |"),
        "{text}"
    );
    let cells: Vec<&str> = lines[2].split('|').map(str::trim).collect();
    assert_eq!(&cells[1..4], ["greedy", "loss:0.3", "2"], "{text}");
    // The same missions run one by one through `mission`.
    let reward = |seed: &str, batteries: bool| -> f64 {
        let mut args = [&["mission", "--seed", seed, "--json"][..], &fleet].concat();
        if batteries {
            args.extend(charges);
        }
        let out = sim(&args);
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["reward"].as_f64().unwrap()
    };
    let on = (reward("0", true) + reward("1", true)) / 2.0;
    let off = (reward("0", false) + reward("1", false)) / 2.0;
    assert_eq!(cells[4], format!("{on:.2}"), "{text}");
    assert_eq!(cells[5], format!("{off:.2}"), "{text}");
    let loss = format!("{:+.1}", 100.0 * (on / off - 1.0));
    assert!(cells[6].starts_with(&loss), "{} against {loss}", cells[6]);
}
