//! The policy on the boat: shipped models load under the contract, tract
//! reproduces their golden vectors, and every mismatch is refused by name.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use onboard::boat::golden::{Golden, GoldenError};
use onboard::boat::map_file;
use onboard::boat::model::{Expectations, ModelError, TractPolicy};
use onboard::no_heap::policy::Policy;

fn models() -> Vec<PathBuf> {
    let dir = common::models_dir();
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("models/")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "onnx"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no shipped model");
    v
}

fn model(name: &str) -> PathBuf {
    common::models_dir().join(format!("{name}.onnx"))
}

fn onboard(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_onboard"))
        .args(args)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lakepatrol-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn verify_model_passes_for_every_shipped_model() {
    for m in models() {
        let out = onboard(&["verify-model", m.to_str().unwrap()]);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{}: {text}{}",
            m.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("tract:") && text.contains("PASS"), "{text}");
    }
}

#[test]
fn verify_model_fails_on_a_perturbed_golden_file() {
    let m = model("ddql_n3");
    let bytes = std::fs::read(m.with_extension("golden")).unwrap();
    // Nudge the last output value (a Q-value) by 0.01: well above tolerance.
    let mut perturbed = bytes.clone();
    let at = perturbed.len() - 4;
    let v = f32::from_le_bytes(perturbed[at..].try_into().unwrap()) + 0.01;
    perturbed[at..].copy_from_slice(&v.to_le_bytes());
    let path = tmp("perturbed.golden");
    std::fs::write(&path, perturbed).unwrap();
    let out = onboard(&[
        "verify-model",
        m.to_str().unwrap(),
        "--golden",
        path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAIL"));
}

#[test]
fn verify_model_fails_on_a_golden_file_made_for_another_model() {
    let other = model("ddql_n1").with_extension("golden");
    let out = onboard(&[
        "verify-model",
        model("ddql_n3").to_str().unwrap(),
        "--golden",
        other.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("made for another model"));
}

#[test]
fn inspect_prints_the_contract_keys_and_shapes() {
    let out = onboard(&["inspect", model("idql_n3").to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("state f32 [batch, 3, 3, 14, 10]"), "{text}");
    assert!(text.contains("q f32 [batch, 3, 8]"));
    for key in onboard::boat::model::REQUIRED_KEYS {
        assert!(text.contains(key), "{key} missing");
    }
}

#[test]
fn a_model_for_another_map_or_fleet_is_refused_by_name() {
    let maps = common::maps_dir();
    let map14 = map_file::load(&maps.join("ypacarai_14x10")).unwrap().map;
    let map29 = map_file::load(&maps.join("ypacarai_29x19")).unwrap().map;
    let m = model("ddql_n3");
    TractPolicy::load(
        &m,
        Some(Expectations {
            map: &map14,
            agents: 3,
            mission_steps: 30,
        }),
    )
    .expect("fits");
    let e = TractPolicy::load(
        &m,
        Some(Expectations {
            map: &map14,
            agents: 4,
            mission_steps: 30,
        }),
    )
    .unwrap_err();
    assert!(
        matches!(e, ModelError::AgentsMismatch { model: 3, fleet: 4 }),
        "{e}"
    );
    assert!(e.to_string().contains("commands 3 boats, the fleet has 4"));
    let e = TractPolicy::load(
        &m,
        Some(Expectations {
            map: &map29,
            agents: 3,
            mission_steps: 30,
        }),
    )
    .unwrap_err();
    assert!(matches!(e, ModelError::GridMismatch { .. }), "{e}");
    // Same grid, one importance value changed: the fingerprint tells them apart.
    let dir = maps.join("ypacarai_14x10");
    let mask = std::fs::read_to_string(dir.join("mask.csv")).unwrap();
    let importance = std::fs::read_to_string(dir.join("importance.csv")).unwrap();
    let changed = importance.replacen("5.000000000000000000e-01", "6.000000000000000000e-01", 1);
    assert_ne!(changed, importance);
    let other =
        onboard::no_heap::world::Map::from_csv(&mask, &changed, map14.deploy_cells(), 1100.0)
            .unwrap();
    let e = TractPolicy::load(
        &m,
        Some(Expectations {
            map: &other,
            agents: 3,
            mission_steps: 30,
        }),
    )
    .unwrap_err();
    assert!(matches!(e, ModelError::MapMismatch { .. }), "{e}");
    assert!(e.to_string().contains("trained on map"));
    // Trained for 30-step missions (idleness normalised by 30): a 20-step
    // mission would feed it observations scaled otherwise.
    let e = TractPolicy::load(
        &m,
        Some(Expectations {
            map: &map14,
            agents: 3,
            mission_steps: 20,
        }),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::IdlenessMismatch {
                model: 30,
                mission: 20
            }
        ),
        "{e}"
    );
}

#[test]
fn a_corrupt_or_missing_model_file_is_refused_with_a_reason() {
    let e = TractPolicy::load(Path::new("/nonexistent/model.onnx"), None).unwrap_err();
    assert!(matches!(e, ModelError::Io { .. }), "{e}");
    let bytes = std::fs::read(model("ddql_n1")).unwrap();
    let cut = tmp("truncated.onnx");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let e = TractPolicy::load(&cut, None).unwrap_err();
    assert!(matches!(e, ModelError::Onnx(_)), "{e}");
    let junk = tmp("junk.onnx");
    std::fs::write(&junk, b"definitely not a protobuf").unwrap();
    assert!(TractPolicy::load(&junk, None).is_err());
    let out = onboard(&["inspect", junk.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}

#[test]
fn q_values_refuse_wrong_buffer_lengths() {
    let mut p = TractPolicy::load(&model("ddql_n2"), None).unwrap();
    assert_eq!((p.agents(), p.observation_len()), (2, 3 * 14 * 10));
    let mut q = vec![[0.0; 8]; 2];
    assert!(matches!(
        p.q_values(&[0.0; 10], &mut q),
        Err(ModelError::BufferLength {
            what: "observation",
            ..
        })
    ));
    let mut q1 = vec![[0.0; 8]; 1];
    assert!(matches!(
        p.q_values(&vec![0.0; 420], &mut q1),
        Err(ModelError::BufferLength { what: "q", .. })
    ));
    p.q_values(&vec![0.5; 420], &mut q).unwrap();
    assert!(q.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn golden_files_are_parsed_strictly() {
    let bytes = std::fs::read(model("ddql_n1").with_extension("golden")).unwrap();
    let g = Golden::parse(&bytes).unwrap();
    assert!(
        g.header.rollout_count >= 256
            && g.header.count == g.header.rollout_count + g.header.random_count
    );
    assert!(matches!(
        Golden::parse(b"NOTGOLD!\0\0\0\0"),
        Err(GoldenError::BadMagic)
    ));
    assert!(matches!(
        Golden::parse(&bytes[..bytes.len() - 1]),
        Err(GoldenError::BodyLength { .. })
    ));
    assert!(matches!(
        Golden::parse(&bytes[..20]),
        Err(GoldenError::Truncated)
    ));
}

/// A golden file whose header is `edit` applied to ddql_n1's, body as is.
fn golden_with_header(edit: impl Fn(&mut serde_json::Value)) -> Vec<u8> {
    let bytes = std::fs::read(model("ddql_n1").with_extension("golden")).unwrap();
    let n = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[12..12 + n]).unwrap();
    edit(&mut header);
    let text = serde_json::to_vec(&header).unwrap();
    let mut out = bytes[..8].to_vec();
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&text);
    out.extend_from_slice(&bytes[12 + n..]);
    out
}

#[test]
fn hostile_golden_headers_are_refused_by_key_not_overflowed() {
    let refused = |edit: &dyn Fn(&mut serde_json::Value), key: &str| match Golden::parse(
        &golden_with_header(edit),
    ) {
        Err(GoldenError::Header(e)) => assert!(e.starts_with(key), "{key}: {e}"),
        other => panic!("{key}: {other:?}"),
    };
    // Sizes whose product or total overflows a usize.
    refused(&|h| h["count"] = (1u64 << 62).into(), "count");
    refused(
        &|h| {
            h["count"] = (1u64 << 62).into();
            h["rollout_count"] = (1u64 << 62).into();
            h["random_count"] = 0.into();
        },
        "count",
    );
    refused(
        &|h| h["input_shape"] = serde_json::json!([1u64 << 40, 1u64 << 40, 3]),
        "input_shape",
    );
    refused(
        &|h| h["output_shape"] = serde_json::json!([1, 0]),
        "output_shape",
    );
    // No samples: nothing would be checked.
    refused(
        &|h| {
            h["count"] = 0.into();
            h["rollout_count"] = 0.into();
            h["random_count"] = 0.into();
        },
        "count",
    );
    // A header length past the end of the file.
    let mut bytes = golden_with_header(|_| {});
    bytes[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(Golden::parse(&bytes), Err(GoldenError::Truncated)));
}

/// Plumbing, not agreement: tract writes the file and the same tract reads
/// it back (the cross-machine check, aarch64 against x86_64, is in the test
/// command; agreement with PyTorch and ONNX Runtime is in the tests above
/// and below).
#[test]
fn write_golden_round_trips_through_verify_model() {
    let m = model("dueling_n3");
    let written = tmp("dueling_n3.tract.golden");
    let out = onboard(&[
        "verify-model",
        m.to_str().unwrap(),
        "--runtime",
        "tract",
        "--write-golden",
        written.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let g = Golden::read(&written).unwrap();
    let reference = Golden::read(&m.with_extension("golden")).unwrap();
    assert_eq!(g.inputs, reference.inputs);
    assert_eq!(g.header.model_sha256, reference.header.model_sha256);
    assert!(g.header.producer.contains("tract"));
    let out = onboard(&[
        "verify-model",
        m.to_str().unwrap(),
        "--runtime",
        "tract",
        "--golden",
        written.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("max abs err 0.00e0"), "{text}");
}

#[cfg(feature = "ort")]
#[test]
fn onnx_runtime_reproduces_every_shipped_model() {
    assert!(
        std::env::var_os("ORT_DYLIB_PATH").is_some(),
        "set ORT_DYLIB_PATH to the onnxruntime wheel's libonnxruntime.so.* (scripts/test.sh does)"
    );
    for m in models() {
        let out = onboard(&["verify-model", m.to_str().unwrap(), "--runtime", "all"]);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{}: {text}", m.display());
        assert!(
            text.contains("tract:")
                && text
                    .lines()
                    .any(|l| l.starts_with("ort:") && l.ends_with("PASS")),
            "{text}"
        );
    }
    // ONNX Runtime against a perturbed golden file fails too.
    let bytes = std::fs::read(model("ddql_n2").with_extension("golden")).unwrap();
    let mut perturbed = bytes.clone();
    let at = perturbed.len() - 4;
    let v = f32::from_le_bytes(perturbed[at..].try_into().unwrap()) - 0.01;
    perturbed[at..].copy_from_slice(&v.to_le_bytes());
    let path = tmp("perturbed-ort.golden");
    std::fs::write(&path, perturbed).unwrap();
    let out = onboard(&[
        "verify-model",
        model("ddql_n2").to_str().unwrap(),
        "--runtime",
        "ort",
        "--golden",
        path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("ort:"));
}

#[cfg(feature = "ort")]
#[test]
fn a_missing_onnx_runtime_library_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_onboard"))
        .args([
            "verify-model",
            model("ddql_n1").to_str().unwrap(),
            "--runtime",
            "ort",
        ])
        .env("ORT_DYLIB_PATH", "/nonexistent/libonnxruntime.so")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("ORT_DYLIB_PATH=/nonexistent/libonnxruntime.so: expected the path of a file"),
        "{err}"
    );
}

#[cfg(not(feature = "ort"))]
#[test]
fn without_the_ort_feature_a_request_for_onnx_runtime_is_refused_not_narrowed() {
    for runtime in ["ort", "all"] {
        let out = onboard(&[
            "verify-model",
            model("ddql_n1").to_str().unwrap(),
            "--runtime",
            runtime,
        ]);
        assert_eq!(out.status.code(), Some(2), "{runtime}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("without ONNX Runtime (the `ort` feature)"),
            "{err}"
        );
        assert!(out.stdout.is_empty(), "{runtime}: nothing was checked");
    }
}
