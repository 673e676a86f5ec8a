//! The boat binary holds no simulator code: the symbol table of the
//! `onboard` binary this workspace built names nothing of `firmware_sim`
//! or its lock-step hub, while the symbol table of `sim_boat` (the
//! simulator's boat process, built from the same boat library) does — so
//! the check sees simulator code where there is some. The stripped aarch64
//! boat build is checked by `scripts/test.sh` (its strings and its
//! dependency tree).

mod common;

use std::path::PathBuf;
use std::process::Command;

/// The demangled symbols of `binary` (by binutils' `nm`).
fn symbols(binary: &PathBuf) -> Vec<String> {
    let out = Command::new("nm")
        .arg("--demangle")
        .arg(binary)
        .output()
        .unwrap_or_else(|e| panic!("nm {}: {e} (binutils is needed)", binary.display()));
    assert!(
        out.status.success(),
        "nm {}: {}",
        binary.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

const SIMULATOR: [&str; 3] = ["firmware_sim::", "lockstep", "HubClock"];

fn simulator_symbols(symbols: &[String]) -> Vec<&String> {
    symbols
        .iter()
        .filter(|s| SIMULATOR.iter().any(|m| s.contains(m)))
        .collect()
}

#[test]
fn the_boat_binary_has_no_simulator_symbols_and_the_simulators_boat_does() {
    let sim_boat = PathBuf::from(env!("CARGO_BIN_EXE_sim_boat"));
    let Some(onboard) = common::sibling_binary("onboard") else {
        return;
    };
    let ours = symbols(&sim_boat);
    assert!(
        simulator_symbols(&ours).len() > 10,
        "sim_boat should carry the lock-step hub: {} symbols, none of it",
        ours.len()
    );
    let boat = symbols(&onboard);
    assert!(
        boat.len() > 1000,
        "onboard has {} symbols: stripped?",
        boat.len()
    );
    let found = simulator_symbols(&boat);
    assert!(
        found.is_empty(),
        "the boat binary holds simulator code: {found:#?}"
    );
}
