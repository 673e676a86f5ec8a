//! `--help` tells the truth for every subcommand of every binary: each one
//! the top-level help lists answers its own `--help` (exit 0, its usage
//! line), every option and argument it shows is described, every choice
//! of an enum flag is named, and the policies `firmware_sim --help` names
//! are the ones `evaluate` accepts. The binaries are this build's:
//! `firmware_sim` and `sim_boat`, and `onboard` and `shore` beside them
//! (built by `cargo test --workspace`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn help(binary: &Path, path: &[&str]) -> String {
    let out = Command::new(binary)
        .args(path)
        .arg("--help")
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", binary.display()));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{} {path:?} --help: {}",
        binary.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

/// The subcommands a help text lists under `Commands:` (not `help`).
fn subcommands(text: &str) -> Vec<String> {
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// Every option or argument entry of a help text has a description: text
/// after its name on the same line, or on the next line.
fn undescribed(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let entry = line.starts_with("  -") || line.starts_with("      --");
        let positional = line.starts_with("  <") || line.starts_with("  [");
        if !(entry || positional) || line.contains("--help") || line.contains("--version") {
            continue;
        }
        let same_line = line.trim().split("  ").filter(|s| !s.is_empty()).count() > 1;
        let next_line = lines
            .get(i + 1)
            .is_some_and(|n| n.starts_with("          ") && !n.trim().is_empty());
        if !same_line && !next_line {
            out.push(line.trim().to_string());
        }
    }
    out
}

/// Checks `binary`'s help and every subcommand's, recursively; returns
/// how many helps were read.
fn check_tree(binary: &Path, path: &mut Vec<String>) -> usize {
    let args: Vec<&str> = path.iter().map(String::as_str).collect();
    let text = help(binary, &args);
    let name = binary.file_name().unwrap().to_string_lossy();
    let usage = format!(
        "Usage: {name}{}",
        if args.is_empty() {
            String::new()
        } else {
            format!(" {}", args.join(" "))
        }
    );
    assert!(text.contains(&usage), "{usage:?} not in:\n{text}");
    let missing = undescribed(&text);
    assert!(
        missing.is_empty(),
        "{name} {args:?}: undescribed {missing:?}\n{text}"
    );
    let mut read = 1;
    for sub in subcommands(&text) {
        path.push(sub);
        read += check_tree(binary, path);
        path.pop();
    }
    read
}

#[test]
fn every_subcommand_of_firmware_sim_and_sim_boat_has_a_true_help() {
    let sim = PathBuf::from(env!("CARGO_BIN_EXE_firmware_sim"));
    assert_eq!(check_tree(&sim, &mut Vec::new()), 11);
    assert_eq!(
        check_tree(Path::new(env!("CARGO_BIN_EXE_sim_boat")), &mut Vec::new()),
        1
    );
    assert_eq!(
        check_tree(
            Path::new(env!("CARGO_BIN_EXE_store_writer")),
            &mut Vec::new()
        ),
        1
    );
    // The choices of the enum flags are named, with what each does.
    let mission = help(&sim, &["mission"]);
    for choice in ["inprocess:", "processes:", "hub:", "mavlink:"] {
        assert!(mission.contains(choice), "{choice} not in:\n{mission}");
    }
    assert!(help(&sim, &["rollout"]).contains("per_boat:"));
}

#[test]
fn every_subcommand_of_onboard_and_shore_has_a_true_help() {
    if let Some(onboard) = common::sibling_binary("onboard") {
        assert_eq!(check_tree(&onboard, &mut Vec::new()), 7);
        let verify = help(&onboard, &["verify-model"]);
        for choice in ["tract:", "ort:", "all:"] {
            assert!(verify.contains(choice), "{choice} not in:\n{verify}");
        }
    }
    if let Some(shore) = common::sibling_binary("shore") {
        assert_eq!(check_tree(&shore, &mut Vec::new()), 8);
    }
}

#[test]
fn the_policies_the_help_names_are_the_ones_evaluate_runs() {
    let sim = PathBuf::from(env!("CARGO_BIN_EXE_firmware_sim"));
    let text = help(&sim, &[]);
    let list = text
        .split("Policies, everywhere one is named: ")
        .nth(1)
        .and_then(|t| t.split(". Exit codes").next())
        .unwrap_or_else(|| panic!("no policy list in:\n{text}"));
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddql_n3.onnx");
    let model = model.to_str().unwrap();
    let mut ran = 0;
    for spelled in list.split(", ") {
        // The placeholders, filled in: K, I, H, D and FILE.
        let name = spelled
            .replace("[:K]", ":2")
            .replace("[:I[:H[:D]]]", ":50:4:0.9")
            .replace("[:…]", ":50")
            .replace("FILE.onnx", model);
        let out = Command::new(&sim)
            .args([
                "evaluate",
                "--agents",
                "3",
                "--episodes",
                "1",
                "--policy",
                &name,
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{spelled} ({name}): {}",
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert_eq!(ran, 8, "{list}");
}
