//! Power-cut trials of the boat's sample store: a writer process
//! (`store_writer`) appends samples to one store file and says each one it
//! has stored (synced); it is killed at a seeded random instant, and the
//! next trial opens the same file as a rebooting boat does. After every
//! kill the file is read back: every sample said stored must be in it,
//! none twice, and the writer must never have failed on opening what the
//! last kill left. (A killed process leaves the kernel's page cache to
//! finish its writes; a cut of the power itself also drops what the card
//! had not written, which the CRC and the torn-tail rule handle, tested at
//! every byte in `onboard/tests/store.rs`.)

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use onboard::boat::store::{self, Record};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::error::{ArgError, SimError};

/// What the trials found.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct PowerCutReport {
    pub trials: u32,
    /// Samples the writer said stored, over all trials.
    pub acknowledged: u64,
    /// Of them, missing from the file after the kill.
    pub lost: u64,
    /// Samples in the file more than once.
    pub duplicates: u64,
    /// Trials whose kill left a torn record (dropped at the next open).
    pub torn: u32,
    /// Writers that failed or exited by themselves (a panic on a torn file).
    pub writer_failures: u32,
    /// Whole samples in the file at the end.
    pub records: u64,
}

impl PowerCutReport {
    pub fn line(&self) -> String {
        format!(
            "{} power cuts: {} samples acknowledged, {} lost, {} stored twice, {} torn records dropped at the next boot, {} writer failures; {} samples in the store",
            self.trials,
            self.acknowledged,
            self.lost,
            self.duplicates,
            self.torn,
            self.writer_failures,
            self.records
        )
    }
}

/// Runs `trials` kills of `writer` on `dir/samples.store` (created fresh),
/// each after 1–`max_ms` ms, drawn from `seed`.
pub fn run(
    writer: &Path,
    dir: &Path,
    trials: u32,
    max_ms: u64,
    seed: u64,
) -> Result<PowerCutReport, SimError> {
    if trials == 0 || trials > u32::from(u16::MAX) {
        return Err(ArgError::new(
            "--trials",
            trials.to_string(),
            "1 to 65535 (one boot epoch each)",
        )
        .into());
    }
    std::fs::create_dir_all(dir).map_err(SimError::io(dir))?;
    let path = dir.join("samples.store");
    let _ = std::fs::remove_file(&path);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut report = PowerCutReport {
        trials,
        ..PowerCutReport::default()
    };
    for trial in 0..trials {
        let epoch = (trial + 1) as u16;
        let mut child = Command::new(writer)
            .arg("--store")
            .arg(&path)
            .arg("--epoch")
            .arg(epoch.to_string())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(SimError::io(writer))?;
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| SimError::io(writer)(std::io::Error::other("no standard output")))?;
        let said: Arc<Mutex<(Option<u64>, Vec<u32>)>> = Arc::default();
        let sink = Arc::clone(&said);
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let mut s = sink.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(rest) = line.strip_prefix("opened ") {
                    s.0 = rest.split(' ').nth(1).and_then(|t| t.parse().ok());
                } else if let Some(seq) = line.strip_prefix("stored ").and_then(|q| q.parse().ok())
                {
                    s.1.push(seq);
                }
            }
        });
        std::thread::sleep(Duration::from_millis(rng.random_range(1..=max_ms.max(1))));
        let exited = child.try_wait().map_err(SimError::io(writer))?;
        let _ = child.kill();
        let _ = child.wait();
        let _ = reader.join();
        let (torn, stored) = std::mem::take(&mut *said.lock().unwrap_or_else(|e| e.into_inner()));
        if exited.is_some() {
            report.writer_failures += 1;
        }
        if torn.is_some_and(|t| t > 0) {
            report.torn += 1;
        }
        // Read back as the shore's dock sync would (the file unchanged).
        let contents = store::read(&path)
            .map_err(|e| SimError::io(&path)(std::io::Error::other(e.to_string())))?;
        let mut seen = BTreeSet::new();
        let mut mine = BTreeSet::new();
        let mut duplicates = 0;
        for r in &contents.records {
            if let Record::Sample(s) = r {
                if !seen.insert((s.epoch, s.kind as u8, s.seq)) {
                    duplicates += 1;
                }
                if s.epoch == epoch {
                    mine.insert(s.seq);
                }
            }
        }
        report.duplicates = duplicates;
        report.acknowledged += stored.len() as u64;
        report.lost += stored.iter().filter(|q| !mine.contains(q)).count() as u64;
        report.records = seen.len() as u64;
    }
    Ok(report)
}
