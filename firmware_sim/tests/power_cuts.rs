//! Power-cut trials of the sample store: a writer process killed at
//! random instants loses no sample it said stored and stores none twice.

use firmware_sim::power_cuts::run;

#[test]
fn killed_writers_lose_nothing_they_said_was_stored() {
    let writer = std::path::PathBuf::from(env!("CARGO_BIN_EXE_store_writer"));
    let dir =
        std::env::temp_dir().join(format!("lakepatrol-power-cuts-test-{}", std::process::id()));
    let r = run(&writer, &dir, 20, 30, 7).unwrap();
    assert_eq!(r.trials, 20);
    assert!(r.acknowledged > 0, "{r:?}");
    assert_eq!(
        (r.lost, r.duplicates, r.writer_failures),
        (0, 0, 0),
        "{r:?}"
    );
    // Everything said stored is there, and more may be (written, killed
    // before saying so).
    assert!(r.records >= r.acknowledged, "{r:?}");
    assert!(run(&writer, &dir, 0, 30, 7).is_err());
    std::fs::remove_dir_all(dir).unwrap();
}
