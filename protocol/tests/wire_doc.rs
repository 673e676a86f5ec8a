//! docs/wire-format.md is the wire format's contract, and this test reads
//! it: every frame of its test-vector table is what the code seals from
//! the vector's values (and opens back to them); every payload it writes
//! out by hand, byte by byte in postcard's layout, is the frame's bytes
//! between header and MIC; and its time-on-air table agrees with a second
//! implementation of Semtech's formula (AN1200.13, in floating point here,
//! integer arithmetic in `protocol::lora`).

use protocol::frame::{self, SeqForm};
use protocol::lora::LoraParams;
use protocol::{MAX_FRAME_LEN, MIC_LEN, Message, Receiver, vectors};

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/wire-format.md");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The text of `section` (from its `## ` heading to the next one).
fn section<'a>(doc: &'a str, heading: &str) -> &'a str {
    let start = doc
        .find(&format!("## {heading}\n"))
        .unwrap_or_else(|| panic!("no section {heading:?}"));
    let rest = &doc[start + 3..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

fn hex_bytes(text: &str) -> Vec<u8> {
    let digits: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    assert!(digits.len().is_multiple_of(2), "odd hex {text:?}");
    (0..digits.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&digits[i..i + 2], 16).unwrap_or_else(|_| panic!("{text:?}")))
        .collect()
}

/// The documented frames, by vector name.
fn documented_frames(doc: &str) -> Vec<(String, Vec<u8>)> {
    section(doc, "Test vectors")
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains('`'))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].to_string(), hex_bytes(cells[3].trim_matches('`')))
        })
        .collect()
}

/// The payload written out by hand for `name`: the leading hex pairs of
/// each line of its block (up to the two spaces before the words).
fn documented_payload(doc: &str, name: &str) -> Vec<u8> {
    let text = section(doc, "Test vectors");
    let start = text
        .find(&format!("`{name}` payload:"))
        .unwrap_or_else(|| panic!("no hand layout of {name}"));
    let block = &text[start..];
    let block = &block[block.find("```text\n").unwrap() + 8..];
    let block = &block[..block.find("```").unwrap()];
    block
        .lines()
        .filter(|l| !l.starts_with(' '))
        .flat_map(|l| hex_bytes(l.split("  ").next().unwrap_or("")))
        .collect()
}

#[test]
fn the_documented_vectors_are_the_codes_frames_and_open_to_their_values() {
    let doc = doc();
    let frames = documented_frames(&doc);
    assert_eq!(frames.len(), 4, "{frames:?}");
    for v in vectors::all() {
        let (_, documented) = frames
            .iter()
            .find(|(name, _)| name == v.name)
            .unwrap_or_else(|| panic!("vector {} is not documented", v.name));
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = frame::seal(&vectors::KEY, &v.header, &v.message, &mut out).unwrap();
        assert_eq!(&out[..n], documented.as_slice(), "vector {}", v.name);
        let mut rx = Receiver::new(vectors::KEY, vectors::FLEET, 8);
        if v.header.form == SeqForm::Short {
            rx.prime(v.header.sender, v.header.seq - 3);
        }
        let opened = rx
            .open(documented)
            .unwrap_or_else(|e| panic!("{}: {e}", v.name));
        assert_eq!(opened.message, v.message, "vector {}", v.name);
    }
}

#[test]
fn each_payload_written_out_by_hand_is_the_frames_payload() {
    let doc = doc();
    for (name, frame) in documented_frames(&doc) {
        let header = match frame[0] & 0x08 {
            0 => frame::SHORT_HEADER_LEN,
            _ => frame::LONG_HEADER_LEN,
        };
        let payload = &frame[header..frame.len() - MIC_LEN];
        let by_hand = documented_payload(&doc, &name);
        assert_eq!(
            by_hand, payload,
            "{name}: the hand layout and the frame differ"
        );
        // And it is one whole message.
        assert!(Message::decode(&by_hand).is_ok(), "{name}");
    }
}

#[test]
fn the_report_trace_written_out_by_hand_is_its_base_9_sum() {
    // next E, then the history E SE S stay N NE W NW (codes 2 2 3 4 8 0 1 6 7).
    let digits = [2u32, 2, 3, 4, 8, 0, 1, 6, 7];
    let sum: u32 = digits.iter().rev().fold(0, |acc, d| acc * 9 + d);
    assert_eq!(sum, 330_611_969);
    assert_eq!(
        &documented_payload(&doc(), "report")[5..9],
        &sum.to_le_bytes()
    );
}

/// Semtech AN1200.13's time on air, in floating point: 125 kHz, CR 4/5,
/// 8-symbol preamble, explicit header, CRC on.
fn airtime_ms(bytes: usize, sf: u32) -> f64 {
    let bw = 125_000.0;
    let t_sym = f64::from(1u32 << sf) / bw;
    let de = if t_sym >= 0.016 { 1.0 } else { 0.0 };
    let sf = f64::from(sf);
    let numerator = 8.0 * bytes as f64 - 4.0 * sf + 28.0 + 16.0;
    let blocks = (numerator / (4.0 * (sf - 2.0 * de))).ceil().max(0.0);
    let symbols = 8.0 + 4.25 + 8.0 + blocks * 5.0;
    symbols * t_sym * 1e3
}

#[test]
fn the_documented_airtime_table_is_the_formulas() {
    let doc = doc();
    let rows: Vec<Vec<String>> = section(&doc, "Time on air")
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| frame") && !l.starts_with("| ---"))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    assert_eq!(rows.len(), 6, "{rows:?}");
    let mut lengths = Vec::new();
    for row in &rows {
        let bytes: usize = row[2].parse().unwrap();
        lengths.push(bytes);
        for (sf, cell) in [(7, &row[3]), (9, &row[4]), (12, &row[5])] {
            let documented: f64 = cell.parse().unwrap();
            let formula = airtime_ms(bytes, sf);
            assert!(
                (documented - formula).abs() <= 0.05 + 1e-9,
                "{} at SF{sf}: documented {documented} ms, the formula {formula:.3} ms",
                row[1]
            );
            let code = LoraParams::eu868(sf as u8).airtime(bytes).as_secs_f64() * 1e3;
            assert!((code - formula).abs() < 1e-6, "{} at SF{sf}", row[1]);
        }
    }
    // The frames' lengths are the sealed vectors' (a Report is 17 bytes
    // short, 20 long) and the limit.
    assert_eq!(lengths[0], vectors::report().frame.len());
    assert_eq!(lengths[1], vectors::report().frame.len() + 3);
    assert_eq!(lengths[2], vectors::farewell().frame.len());
    assert_eq!(lengths[5], MAX_FRAME_LEN);
}
