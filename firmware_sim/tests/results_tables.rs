//! docs/RESULTS.md's paired tables of the held-out evaluation and of the
//! fleet with batteries are backed by the `firmware_sim compare --json`
//! outputs they were computed from (docs/compare/heldout_nN.json,
//! docs/compare/battery_n3.json): every cell — each policy's R̄ ± 1.96
//! standard errors, μ̄, the ratios and the paired differences — is
//! recomputed here from the stored per-episode rewards.
//! (`scripts/paired_table.py` prints the same figures for a reader.)

use serde_json::Value;

fn repo(path: &str) -> String {
    let full = format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{full}: {e}"))
}

fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, 1.96 * (var / n).sqrt())
}

/// A run's per-episode `key` ("rewards" or "mus").
fn column(run: &Value, key: &str) -> Vec<f64> {
    run[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect()
}

fn rewards(run: &Value) -> Vec<f64> {
    column(run, "rewards")
}

/// The body rows of the Markdown table whose header line is `header`,
/// first found at or after byte `from` of `doc`: each row's cells,
/// trimmed and unbolded, the empty ones outside the bars left out.
fn table_rows(doc: &str, from: usize, header: &str) -> Vec<Vec<String>> {
    let start = from + doc[from..].find(header).expect("the table");
    doc[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| {
            l.split('|')
                .map(|c| c.trim().replace("**", ""))
                .filter(|c| !c.is_empty())
                .collect()
        })
        .collect()
}

#[test]
fn the_held_out_table_is_the_stored_runs() {
    let doc = repo("docs/RESULTS.md");
    let rows = table_rows(
        &doc,
        0,
        "| N | lawn mower | greedy | DDQL (shipped nets) | planner | **DDQL + planner** |",
    );
    assert_eq!(rows.len(), 4, "{rows:?}");
    for row in rows {
        let n: usize = row[0].parse().unwrap();
        let stored: Value =
            serde_json::from_str(&repo(&format!("docs/compare/heldout_n{n}.json"))).unwrap();
        assert_eq!(stored["agents"].as_u64(), Some(n as u64));
        assert_eq!(stored["episodes"].as_u64(), Some(1000));
        assert_eq!(stored["seed"].as_u64(), Some(11));
        let runs = stored["runs"].as_array().unwrap();
        let names: Vec<&str> = runs.iter().map(|r| r["policy"].as_str().unwrap()).collect();
        let net = format!("ddql_n{n}");
        let boat = format!("ddql_n{n}+planner:3000");
        assert_eq!(
            names,
            [
                "lawnmower",
                "greedy",
                net.as_str(),
                "planner:3000",
                boat.as_str()
            ]
        );
        let r: Vec<Vec<f64>> = runs.iter().map(rewards).collect();
        for (column, run) in r.iter().enumerate() {
            let (m, ci) = mean_ci(run);
            assert_eq!(
                row[1 + column],
                format!("{m:.2} ± {ci:.2}"),
                "N = {n}, {}",
                names[column]
            );
        }
        let mean = |i: usize| mean_ci(&r[i]).0;
        assert_eq!(
            row[6],
            format!("{:.3}", mean(4) / mean(0)),
            "N = {n}: / lawn mower"
        );
        let diff: Vec<f64> = r[4].iter().zip(&r[1]).map(|(a, b)| a - b).collect();
        let (d, dci) = mean_ci(&diff);
        assert_eq!(
            row[7],
            format!("{:.3} (+{d:.2} ± {dci:.2})", mean(4) / mean(1)),
            "N = {n}: / greedy"
        );
    }
}

#[test]
fn the_battery_table_is_the_stored_runs() {
    let doc = repo("docs/RESULTS.md");
    // The table after "With the planner" (an earlier one, without it,
    // has the same header).
    let section = doc
        .find("**With the planner** (")
        .expect("the battery section with the planner");
    let rows = table_rows(
        &doc,
        section,
        "| batteries on, paired, 1000 episodes | R̄ | μ̄ | / lawn mower (paired ΔR) | / greedy (paired ΔR) |",
    );
    assert_eq!(rows.len(), 5, "{rows:?}");
    let stored: Value = serde_json::from_str(&repo("docs/compare/battery_n3.json")).unwrap();
    assert_eq!(stored["batteries"].as_bool(), Some(true));
    assert_eq!(stored["agents"].as_u64(), Some(3));
    let runs = stored["runs"].as_array().unwrap();
    let r: Vec<Vec<f64>> = runs.iter().map(rewards).collect();
    let mean = |i: usize| mean_ci(&r[i]).0;
    // Against a reference: the ratio, and the paired difference after it
    // (a reference against itself is 1).
    let against = |i: usize, reference: usize| -> String {
        if i == reference {
            return "1".into();
        }
        let ratio = format!("{:.3}", mean(i) / mean(reference));
        if i < reference {
            return ratio;
        }
        let diff: Vec<f64> = r[i].iter().zip(&r[reference]).map(|(a, b)| a - b).collect();
        let (d, dci) = mean_ci(&diff);
        format!("{ratio} (+{d:.2} ± {dci:.2})")
    };
    for (i, row) in rows.iter().enumerate() {
        let (m, ci) = mean_ci(&r[i]);
        assert_eq!(row[1], format!("{m:.2} ± {ci:.2}"), "{}", row[0]);
        let mu = column(&runs[i], "mus").iter().sum::<f64>() / 1000.0;
        assert_eq!(row[2], format!("{mu:.2}"), "{}", row[0]);
        assert_eq!(row[3], against(i, 0), "{}: / lawn mower", row[0]);
        assert_eq!(row[4], against(i, 1), "{}: / greedy", row[0]);
    }
}

/// `x` with a typographic minus, as the tables write it.
fn signed(x: f64, decimals: usize) -> String {
    let s = format!("{x:+.decimals$}");
    s.replacen('-', "−", 1)
}

#[test]
fn the_planner_budget_table_is_the_stored_runs() {
    let doc = repo("docs/RESULTS.md");
    let rows = table_rows(
        &doc,
        0,
        "| iterations | R̄ | paired ΔR over greedy | / greedy | ms per decision |",
    );
    assert_eq!(rows.len(), 4, "{rows:?}");
    let stored: Value = serde_json::from_str(&repo("docs/compare/budget_n4.json")).unwrap();
    assert_eq!(
        (
            stored["agents"].as_u64(),
            stored["episodes"].as_u64(),
            stored["seed"].as_u64()
        ),
        (Some(4), Some(300), Some(11))
    );
    let r: Vec<Vec<f64>> = stored["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(rewards)
        .collect();
    for (i, row) in rows.iter().enumerate() {
        let (m, ci) = mean_ci(&r[i]);
        assert_eq!(row[1], format!("{m:.2} ± {ci:.2}"), "{}", row[0]);
        if i == 0 {
            continue;
        }
        let diff: Vec<f64> = r[i].iter().zip(&r[0]).map(|(a, b)| a - b).collect();
        let (d, dci) = mean_ci(&diff);
        assert_eq!(row[2], format!("{} ± {dci:.2}", signed(d, 2)), "{}", row[0]);
        assert_eq!(row[3], format!("{:.3}", m / mean_ci(&r[0]).0), "{}", row[0]);
    }
}

#[test]
fn the_trefoil_table_is_the_stored_runs_of_the_shipped_policies() {
    let doc = repo("docs/RESULTS.md");
    let rows = table_rows(
        &doc,
        0,
        "| policy | training | R̄ (95 %) | μ̄ | paired ΔR vs greedy | ratio |",
    );
    let stored: Value = serde_json::from_str(&repo("docs/compare/trefoil_n3.json")).unwrap();
    assert_eq!(stored["map"].as_str(), Some("trefoil_lake"));
    let runs = stored["runs"].as_array().unwrap();
    let by_name = |name: &str| runs.iter().find(|r| r["policy"] == name).unwrap();
    let greedy = rewards(by_name("greedy"));
    // The rows of policies kept in the repository (the others' nets were
    // not kept; the text says so).
    for (row_start, policy) in [
        ("lawn mower", "lawnmower"),
        ("greedy", "greedy"),
        ("trefoil_n3: from `ddql_n3`", "trefoil_n3"),
        ("fleet planner, 3000 iterations", "planner:3000"),
    ] {
        let row = rows
            .iter()
            .find(|r| r[0] == row_start)
            .unwrap_or_else(|| panic!("{row_start}"));
        let run = by_name(policy);
        let r = rewards(run);
        let (m, ci) = mean_ci(&r);
        let cells: Vec<&str> = row.iter().map(String::as_str).collect();
        assert!(
            cells.contains(&format!("{m:.2} ± {ci:.2}").as_str()),
            "{row_start}: {cells:?}"
        );
        let mu = column(run, "mus").iter().sum::<f64>() / r.len() as f64;
        assert!(
            cells.contains(&format!("{mu:.2}").as_str()),
            "{row_start}: μ̄ {mu:.2} in {cells:?}"
        );
        if policy != "greedy" {
            let diff: Vec<f64> = r.iter().zip(&greedy).map(|(a, b)| a - b).collect();
            let (d, dci) = mean_ci(&diff);
            let want = format!("{} ± {dci:.2}", signed(d, 2));
            assert!(
                cells.contains(&want.as_str()),
                "{row_start}: {want} in {cells:?}"
            );
            let ratio = format!("{:.3}", m / mean_ci(&greedy).0);
            assert!(
                cells.contains(&ratio.as_str()),
                "{row_start}: {ratio} in {cells:?}"
            );
        }
    }
}

#[test]
fn the_map_quality_tables_are_the_stored_surveys() {
    let doc = repo("docs/RESULTS.md");
    let section = doc
        .find("## Mapping the water")
        .expect("the map-quality section");
    for file in ["do_14x10_n3", "ph_14x10_n3", "do_29x19_n3", "ph_29x19_n3"] {
        let stored: Value =
            serde_json::from_str(&repo(&format!("docs/survey/{file}.json"))).unwrap();
        assert_eq!(
            (stored["episodes"].as_u64(), stored["seed"].as_u64()),
            (Some(300), Some(11))
        );
        let header = format!(
            "| {} on {} | cells sampled | GP RMSE | GP R² | inverse distance RMSE | inverse distance R² | GP − inverse distance RMSE (paired) |",
            stored["parameter"].as_str().unwrap(),
            stored["map"].as_str().unwrap()
        );
        let rows = table_rows(&doc, section, &header);
        let runs = stored["runs"].as_array().unwrap();
        assert_eq!(rows.len(), runs.len(), "{file}");
        let f = |xs: &[f64]| {
            let (m, ci) = mean_ci(xs);
            format!("{m:.3} ± {ci:.3}").replacen('-', "−", 1)
        };
        for (row, run) in rows.iter().zip(runs) {
            let e = run["episodes"].as_array().unwrap();
            let col = |k: &str| e.iter().map(|x| x[k].as_f64().unwrap()).collect::<Vec<_>>();
            assert_eq!(row[0], run["policy"].as_str().unwrap());
            assert_eq!(row[2], f(&col("gp_rmse")), "{file} {}", row[0]);
            assert_eq!(row[3], f(&col("gp_r2")), "{file} {}", row[0]);
            assert_eq!(row[4], f(&col("idw_rmse")), "{file} {}", row[0]);
            assert_eq!(row[5], f(&col("idw_r2")), "{file} {}", row[0]);
            let diff: Vec<f64> = col("gp_rmse")
                .iter()
                .zip(col("idw_rmse"))
                .map(|(a, b)| a - b)
                .collect();
            assert_eq!(row[6], f(&diff), "{file} {}", row[0]);
        }
    }
}
