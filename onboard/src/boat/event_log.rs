//! The boat's event log: one JSON object a line (JSON Lines), appended and
//! flushed a record at a time, so a power cut loses at most the line being
//! written. What a boat did at sea is reviewed from it with the same tools
//! as a simulated mission (`shore review`).
//!
//! Records, each with its `kind`:
//! - `start`: a boot of the process (a reboot appends another);
//! - `step`: a step decided — the boat's cell, the fleet as it saw it, the
//!   joint plan, the waypoint, who decided, the frames of the step
//!   (accepted, rejected by reason);
//! - `agent`: an agent event (a peer suspect, the battery empty, …);
//! - `autopilot`: an autopilot event (the helm, the fix, the echo, …);
//! - `end`: the mission is over for this process: its last cell, counters.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::no_heap::agent::{DecisionSource, Event, Rejected, Stats};

/// The format of the records; a reader refuses another.
pub const FORMAT: u32 = 1;

/// One line of the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Record {
    Start(Start),
    Step(StepRecord),
    Agent {
        t_ms: u64,
        /// The event, by its name (`event`) and fields.
        event: Event,
        /// The sentence the text log carries.
        text: String,
    },
    Autopilot {
        t_ms: u64,
        /// The event, by its name and fields (as the autopilot module
        /// writes them).
        event: serde_json::Value,
        text: String,
    },
    End(End),
}

/// A boot of `onboard run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    /// The host's clock at boot, Unix ms (the other records' `t_ms` is the
    /// boat's mission clock: the same on a real link, the simulator's
    /// hub's time in a simulated mission).
    pub wall_ms: u64,
    pub format: u32,
    /// The `onboard` version that wrote the log.
    pub version: String,
    pub boat: u8,
    pub fleet_size: u8,
    pub mission_steps: u32,
    /// The mission's start and step length (the shared clock).
    pub t0_ms: u64,
    pub step_ms: u64,
    pub epoch: u16,
    /// The map: rows, columns, cell size and its fingerprint (hex, the
    /// one a Hello carries).
    pub map_rows: u8,
    pub map_cols: u8,
    pub cell_size_m: f32,
    pub map_fingerprint: String,
    /// What decides: a model's short fingerprint (hex), or `None` for the
    /// fallback alone; the fallback's name; whether the planner is on.
    pub model: Option<String>,
    pub fallback: String,
    pub planner: bool,
    /// Joined a mission under way (after a reboot).
    pub join: bool,
}

/// A step decided.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub t_ms: u64,
    pub step: u32,
    /// The boat's own cell at the step's start, `[row, col]`: the fix of
    /// the step, or without one (`fix` false) the last the boat had.
    pub cell: [u8; 2],
    pub fix: bool,
    /// The fleet as the boat saw it, `[row, col, dead]` per boat.
    pub fleet: Vec<(u8, u8, bool)>,
    /// The joint decision, one move code per boat (0 stay, 1 N, 2 NE, …).
    pub plan: Vec<u8>,
    /// The waypoint the boat commanded.
    pub waypoint: [u8; 2],
    /// The helm took it at once (false: the autopilot was lost, out of
    /// GUIDED or disarmed: the boat held, the waypoint waiting for it).
    pub at_helm: bool,
    pub source: DecisionSource,
    /// Decided avoiding the cells a silent peer may reach.
    pub careful: bool,
    /// Peers whose position for this step was heard (not predicted).
    pub peers_heard: u8,
    /// Frames since the last step record: sent, accepted, rejected by reason.
    pub frames_sent: u32,
    pub frames_accepted: u32,
    pub rejected: Rejected,
}

/// The mission is over for this process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct End {
    pub t_ms: u64,
    /// The boat's cell at the end, if it knew it.
    pub cell: Option<[u8; 2]>,
    /// The last waypoint sent and whether the autopilot confirmed it.
    pub last_waypoint: Option<[u8; 2]>,
    pub confirmed: bool,
    /// The agent's counters over this process's life.
    pub stats: Stats,
}

/// An open log: each record is one `write` of a whole line, flushed.
pub struct EventLog {
    file: File,
    path: PathBuf,
}

/// The event log could not be opened for appending.
#[derive(Debug, thiserror::Error)]
#[error("event_log {}: {source}", path.display())]
pub struct OpenError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

impl EventLog {
    /// Opens `path` for appending (created if missing).
    pub fn open(path: &Path) -> Result<EventLog, OpenError> {
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|source| OpenError {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(EventLog {
            file,
            path: path.to_path_buf(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `record` as one line.
    pub fn write(&mut self, record: &Record) -> Result<(), WriteError> {
        // A record is plain data: serialising it to memory cannot fail.
        let mut line = serde_json::to_vec(record).unwrap_or_default();
        line.push(b'\n');
        self.file
            .write_all(&line)
            .and_then(|()| self.file.flush())
            .map_err(|source| WriteError {
                path: self.path.clone(),
                source,
            })
    }
}

/// A record that could not be written (a full disk, a removed file).
#[derive(Debug, thiserror::Error)]
#[error("event_log {}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

/// A log that could not be read back: the file (when read from one), the
/// line (when a line is the matter), and what was wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ReadError {
    pub file: Option<PathBuf>,
    pub line: Option<usize>,
    pub what: String,
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}: ", file.display())?;
        }
        if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        f.write_str(&self.what)
    }
}

/// A log read back.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadLog {
    pub records: Vec<Record>,
    /// The last line was cut short (a power cut while writing it) and was
    /// left out.
    pub torn_tail: bool,
}

/// Reads a log. A malformed line is an error naming the file and the line
/// (nothing is guessed), except a last line without its newline that does
/// not parse: a record cut by a power cut, left out and said.
pub fn read(path: &Path) -> Result<ReadLog, ReadError> {
    let in_file = |e: ReadError| ReadError {
        file: Some(path.to_path_buf()),
        ..e
    };
    let text = std::fs::read_to_string(path).map_err(|e| {
        in_file(ReadError {
            file: None,
            line: None,
            what: e.to_string(),
        })
    })?;
    parse(&text).map_err(in_file)
}

/// [`read`] of the text of a log.
pub fn parse(text: &str) -> Result<ReadLog, ReadError> {
    let mut records = Vec::new();
    let mut torn_tail = false;
    let complete = text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Record>(line) {
            Ok(Record::Start(s)) if s.format != FORMAT => {
                return Err(ReadError {
                    file: None,
                    line: Some(i + 1),
                    what: format!("format {} (this build reads format {FORMAT})", s.format),
                });
            }
            Ok(r) => records.push(r),
            Err(_) if i + 1 == lines.len() && !complete => torn_tail = true,
            Err(e) => {
                return Err(ReadError {
                    file: None,
                    line: Some(i + 1),
                    what: format!("not an event record: {e}"),
                });
            }
        }
    }
    Ok(ReadLog { records, torn_tail })
}
