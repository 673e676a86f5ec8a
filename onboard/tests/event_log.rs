//! The event log: what is written is read back, record for record; a line
//! cut by a power cut is left out and said, any other malformed line is an
//! error naming it; another format is refused.

use onboard::boat::event_log::{self, End, EventLog, FORMAT, Record, Start, StepRecord};
use onboard::no_heap::agent::{DecisionSource, Event, Rejected, Stats};

fn start() -> Start {
    Start {
        wall_ms: 1_797_000_000_000,
        format: FORMAT,
        version: "0.1.0".into(),
        boat: 2,
        fleet_size: 3,
        mission_steps: 30,
        t0_ms: 1_797_000_000_000,
        step_ms: 900_000,
        epoch: 4,
        map_rows: 14,
        map_cols: 10,
        cell_size_m: 1100.0,
        map_fingerprint: "93b69414".into(),
        model: Some("0a0b0c0d".into()),
        fallback: "lawnmower".into(),
        planner: true,
        join: false,
    }
}

fn records() -> Vec<Record> {
    vec![
        Record::Start(start()),
        Record::Step(StepRecord {
            t_ms: 1_797_000_100_000,
            step: 0,
            cell: [6, 1],
            fix: true,
            fleet: vec![(6, 1, false), (12, 7, false), (1, 4, true)],
            plan: vec![3, 0, 5],
            waypoint: [7, 2],
            at_helm: true,
            source: DecisionSource::Planner,
            careful: false,
            peers_heard: 1,
            frames_sent: 5,
            frames_accepted: 9,
            rejected: Rejected {
                bad_mic: 2,
                stale: 1,
                ..Rejected::default()
            },
        }),
        Record::Agent {
            t_ms: 1_797_000_200_000,
            event: Event::PeerSuspect { peer: 1, step: 3 },
            text: Event::PeerSuspect { peer: 1, step: 3 }.to_string(),
        },
        Record::Autopilot {
            t_ms: 1_797_000_300_000,
            event: serde_json::json!({"helm": {"from": "guided", "to": "lost"}}),
            text: "AUTOPILOT LOST".into(),
        },
        Record::End(End {
            t_ms: 1_797_027_000_000,
            cell: Some([8, 2]),
            last_waypoint: Some([8, 2]),
            confirmed: true,
            stats: Stats {
                decisions: 30,
                ..Stats::default()
            },
        }),
    ]
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lakepatrol-eventlog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

#[test]
fn what_is_written_is_read_back_and_a_reopened_log_appends() {
    let path = temp("roundtrip.jsonl");
    let all = records();
    let mut log = EventLog::open(&path).unwrap();
    for r in &all[..3] {
        log.write(r).unwrap();
    }
    drop(log);
    // A reboot appends to the same file.
    let mut log = EventLog::open(&path).unwrap();
    for r in &all[3..] {
        log.write(r).unwrap();
    }
    let back = event_log::read(&path).unwrap();
    assert_eq!(back.records, all);
    assert!(!back.torn_tail);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), all.len());
    // The fields a reader greps for, spelled as documented.
    assert!(
        text.lines()
            .next()
            .unwrap()
            .starts_with(r#"{"kind":"start","#)
    );
    assert!(text.contains(r#""source":"planner""#), "{text}");
    assert!(
        text.contains(r#""event":{"event":"peer_suspect","peer":1,"step":3}"#),
        "{text}"
    );
}

#[test]
fn a_line_cut_by_a_power_cut_is_left_out_and_said() {
    let mut text = String::new();
    for r in &records()[..2] {
        text += &serde_json::to_string(r).unwrap();
        text.push('\n');
    }
    let whole = serde_json::to_string(&records()[2]).unwrap();
    text += &whole[..whole.len() / 2];
    let back = event_log::parse(&text).unwrap();
    assert_eq!(back.records, records()[..2].to_vec());
    assert!(back.torn_tail);
}

#[test]
fn a_malformed_line_is_an_error_naming_it() {
    let good = serde_json::to_string(&records()[0]).unwrap();
    let text = format!("{good}\n{{\"kind\":\"step\",\"step\":\"three\"}}\n{good}\n");
    let e = event_log::parse(&text).unwrap_err();
    assert_eq!(e.line, Some(2));
    assert!(
        e.to_string().starts_with("line 2: not an event record"),
        "{e}"
    );
    // A whole last line (its newline written) that does not parse was not
    // cut by a power cut: it is an error too.
    let e = event_log::parse(&format!("{good}\nnot json\n")).unwrap_err();
    assert_eq!(e.line, Some(2), "{e}");
    let path = temp("bad.jsonl");
    std::fs::write(&path, &text).unwrap();
    let e = event_log::read(&path).unwrap_err();
    assert!(e.to_string().contains("bad.jsonl: line 2"), "{e}");
}

#[test]
fn another_format_is_refused() {
    let mut s = start();
    s.format = FORMAT + 1;
    let text = serde_json::to_string(&Record::Start(s)).unwrap() + "\n";
    let e = event_log::parse(&text).unwrap_err();
    assert!(
        e.what.contains(&format!("format {}", FORMAT + 1)) && e.what.contains("reads format"),
        "{e}"
    );
}

#[test]
fn an_unwritable_log_names_its_path() {
    let e = match EventLog::open(std::path::Path::new("/nonexistent-dir/events.jsonl")) {
        Err(e) => e,
        Ok(_) => panic!("opened a log in a folder that does not exist"),
    };
    assert!(
        e.to_string()
            .starts_with("event_log /nonexistent-dir/events.jsonl: "),
        "{e}"
    );
}
