//! The `onboard frame` field tool, run as a real process.

use std::process::{Command, Output};

use protocol::vectors;

fn key_hex() -> String {
    vectors::KEY.0.iter().map(|b| format!("{b:02x}")).collect()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn onboard(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_onboard"))
        .args(args)
        .output()
        .expect("onboard runs")
}

fn decode(frames: &[&str], extra: &[&str]) -> Output {
    let key = key_hex();
    let mut args = vec!["frame", "decode", "--key", key.as_str()];
    args.extend_from_slice(extra);
    args.extend_from_slice(frames);
    onboard(&args)
}

#[test]
fn decode_prints_each_vector_as_json_and_exits_0() {
    for v in vectors::all() {
        let hint = (v.header.seq - 1).to_string();
        let out = decode(&[&hex(v.frame)], &["--seq-hint", &hint]);
        assert!(
            out.status.success(),
            "{}: {}",
            v.name,
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
        assert_eq!(json["sender"], u64::from(v.header.sender));
        assert_eq!(json["seq"], u64::from(v.header.seq));
        assert_eq!(json["length"], v.frame.len() as u64);
        let message: protocol::Message = serde_json::from_value(json["message"].clone()).unwrap();
        assert_eq!(message, v.message, "{}", v.name);
    }
}

#[test]
fn encode_is_the_inverse_of_decode() {
    for v in vectors::all() {
        let hint = (v.header.seq - 1).to_string();
        let decoded = decode(&[&hex(v.frame)], &["--seq-hint", &hint]);
        let json = String::from_utf8(decoded.stdout).unwrap();
        let key = key_hex();
        let out = onboard(&["frame", "encode", "--key", &key, json.trim()]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            String::from_utf8(out.stdout).unwrap().trim(),
            hex(v.frame),
            "{}",
            v.name
        );
    }
}

#[test]
fn a_hello_gives_context_to_the_short_frames_after_it() {
    let mut tx = protocol::Transmitter::new(vectors::KEY, vectors::FLEET, 5, 9).unwrap();
    let hello = vectors::hello().message;
    let hello = match hello {
        protocol::Message::Hello(h) => {
            protocol::Message::Hello(protocol::Hello { boot_epoch: 9, ..h })
        }
        _ => unreachable!(),
    };
    let mut frames = Vec::new();
    let mut buf = [0u8; protocol::MAX_FRAME_LEN];
    for m in [hello, vectors::farewell().message] {
        let n = tx.seal(&m, &mut buf).unwrap();
        frames.push(hex(&buf[..n]));
    }
    let out = decode(&[&frames[0], &frames[1]], &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 2);
}

#[test]
fn invalid_frames_exit_2_with_the_reason() {
    let v = vectors::report();
    let hint = (v.header.seq - 1).to_string();
    let mut flipped = v.frame.to_vec();
    flipped[6] ^= 0x40;
    let cases: [(String, &str); 4] = [
        (hex(&flipped), "bad MIC"),
        (hex(&v.frame[..6]), "truncated"),
        (hex(&[0x10u8; 60]), "longer than"),
        ("0g".to_string(), "not hex"),
    ];
    for (frame, reason) in cases {
        let out = decode(&[&frame], &["--seq-hint", &hint]);
        assert_eq!(out.status.code(), Some(2), "{reason}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(reason), "{reason}: {stderr}");
        assert!(out.stdout.is_empty());
    }
    let replay = decode(&[&hex(v.frame), &hex(v.frame)], &["--seq-hint", &hint]);
    assert_eq!(replay.status.code(), Some(2));
    assert!(
        String::from_utf8(replay.stderr)
            .unwrap()
            .contains("frame 2: decode: replayed")
    );
    let other_fleet = decode(&[&hex(v.frame)], &["--seq-hint", &hint, "--fleet", "7"]);
    assert!(
        String::from_utf8(other_fleet.stderr)
            .unwrap()
            .contains("another fleet")
    );
}

#[test]
fn a_bad_key_or_bad_json_is_a_clear_error() {
    let out = onboard(&["frame", "decode", "--key", "0011", "00"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("16 bytes"));
    let key = key_hex();
    let out = onboard(&["frame", "encode", "--key", &key, "{\"fleet\":1}"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("invalid frame JSON")
    );
    let out = onboard(&[
        "frame",
        "encode",
        "--key",
        &key,
        r#"{"fleet":1,"sender":9,"seq":0,"message":{"Farewell":{"step":1,"cell":{"row":1,"col":1},"reason":"Shutdown"}}}"#,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("sender id 9")
    );
}
