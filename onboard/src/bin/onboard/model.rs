//! `onboard inspect` and `onboard verify-model`: a model file checked on the
//! device itself against the contract and its golden vectors.

use std::path::{Path, PathBuf};

use onboard::boat::golden::Golden;
use onboard::boat::model::TractPolicy;
use onboard::no_heap::policy::{Policy, QRow};

/// The named tolerances of the equivalence check (`docs/model-contract.md`),
/// in numpy's `allclose` form: a Q-value `a` matches the reference `b`
/// (PyTorch's) when `|a - b| <= CLOSE_ABS + CLOSE_REL * |b|`.
pub const CLOSE_ABS: f32 = 1e-4;
pub const CLOSE_REL: f32 = 1e-5;

/// The tolerance for a reference value.
fn tolerance(reference: f32) -> f32 {
    CLOSE_ABS + CLOSE_REL * reference.abs()
}

pub fn inspect(path: &Path) -> Result<(), String> {
    let policy = TractPolicy::load(path, None).map_err(|e| e.to_string())?;
    let info = policy.info();
    println!("model      {}", info.path.display());
    println!("sha256     {}", info.sha256);
    println!(
        "input      state f32 [batch, {}]",
        join(&info.input_shape())
    );
    println!("output     q f32 [batch, {}, 8]", info.agents);
    for (k, v) in &info.props {
        println!("{k:<22} {v}");
    }
    Ok(())
}

fn join(v: &[usize]) -> String {
    v.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The result of one runtime against the golden vectors.
#[derive(Debug)]
pub struct Verdict {
    pub samples: usize,
    pub max_abs: f32,
    pub max_rel: f32,
    /// The largest error as a share of its tolerance (≤ 1 passes).
    pub worst: f32,
    pub actions: usize,
    pub identical: usize,
    pub ambiguous: usize,
}

impl Verdict {
    pub fn pass(&self) -> bool {
        self.samples > 0 && self.worst <= 1.0 && self.identical + self.ambiguous == self.actions
    }
}

/// Compares one runtime's Q-values with the reference, sample by sample.
pub fn compare(
    golden: &Golden,
    agents: usize,
    mut run: impl FnMut(&[f32], &mut [QRow]) -> Result<(), String>,
) -> Result<Verdict, String> {
    let n_in = golden.input_len();
    let n_out = golden.output_len();
    let mut q = vec![[0.0f32; 8]; agents];
    let mut v = Verdict {
        samples: golden.header.count,
        max_abs: 0.0,
        max_rel: 0.0,
        worst: 0.0,
        actions: 0,
        identical: 0,
        ambiguous: 0,
    };
    for k in 0..golden.header.count {
        run(&golden.inputs[k * n_in..(k + 1) * n_in], &mut q)?;
        let reference = &golden.outputs[k * n_out..(k + 1) * n_out];
        for (i, row) in q.iter().enumerate() {
            let want = &reference[i * 8..(i + 1) * 8];
            for (a, b) in row.iter().zip(want) {
                let abs = (a - b).abs();
                v.max_abs = v.max_abs.max(abs);
                v.max_rel = v.max_rel.max(abs / b.abs().max(1e-3));
                // NaN anywhere fails: it is never within a tolerance.
                let share = abs / tolerance(*b);
                v.worst = if share.is_nan() {
                    f32::INFINITY
                } else {
                    v.worst.max(share)
                };
            }
            v.actions += 1;
            let argmax =
                |xs: &[f32]| (0..8).fold(0, |best, j| if xs[j] > xs[best] { j } else { best });
            if argmax(row) == argmax(want) {
                v.identical += 1;
            } else {
                let mut sorted = want.to_vec();
                sorted.sort_by(f32::total_cmp);
                if sorted[7] - sorted[6] < tolerance(sorted[7]) {
                    v.ambiguous += 1;
                }
            }
        }
    }
    Ok(v)
}

/// The golden inputs with this runtime's outputs in place of the
/// reference's: a golden file another machine can be checked against (the
/// aarch64 build against the x86_64 one).
fn write_outputs(golden: &Golden, policy: &mut TractPolicy, to: &Path) -> Result<(), String> {
    let agents = policy.agents();
    let mut q = vec![[0.0f32; 8]; agents];
    let mut mine = golden.clone();
    let n_in = golden.input_len();
    for (k, out) in mine.outputs.chunks_exact_mut(agents * 8).enumerate() {
        policy
            .q_values(&golden.inputs[k * n_in..(k + 1) * n_in], &mut q)
            .map_err(|e| e.to_string())?;
        out.copy_from_slice(q.as_flattened());
    }
    mine.header.producer = format!(
        "onboard {} tract {}",
        env!("CARGO_PKG_VERSION"),
        std::env::consts::ARCH
    );
    std::fs::write(to, mine.to_bytes()).map_err(|e| format!("{}: {e}", to.display()))
}

pub fn verify(
    path: &Path,
    golden_path: Option<PathBuf>,
    runtime: &str,
    write_golden: Option<PathBuf>,
) -> Result<bool, String> {
    let golden_path = golden_path.unwrap_or_else(|| path.with_extension("golden"));
    let golden =
        Golden::read(&golden_path).map_err(|e| format!("{}: {e}", golden_path.display()))?;
    let mut policy = TractPolicy::load(path, None).map_err(|e| e.to_string())?;
    let info = policy.info().clone();
    if golden.header.model_sha256 != info.sha256 {
        println!(
            "golden file {} was made for another model (sha256 {}), not {} (sha256 {}): FAIL",
            golden_path.display(),
            golden.header.model_sha256,
            path.display(),
            info.sha256
        );
        return Ok(false);
    }
    if golden.header.input_shape != info.input_shape()
        || golden.header.output_shape != vec![info.agents, 8]
    {
        println!(
            "golden shapes {:?} → {:?} do not fit the model ({:?} → [{}, 8]): FAIL",
            golden.header.input_shape,
            golden.header.output_shape,
            info.input_shape(),
            info.agents
        );
        return Ok(false);
    }
    let runtimes: Vec<&str> = match runtime {
        "tract" => vec!["tract"],
        "ort" if cfg!(feature = "ort") => vec!["ort"],
        "all" if cfg!(feature = "ort") => vec!["tract", "ort"],
        "ort" | "all" => {
            return Err(format!(
                "--runtime {runtime}: this onboard was built without ONNX Runtime (the `ort` feature); check with --runtime tract, or build with --features ort"
            ));
        }
        other => return Err(format!("--runtime {other:?}: expected tract, ort or all")),
    };
    if let Some(to) = write_golden {
        write_outputs(&golden, &mut policy, &to)?;
        println!("tract outputs written to {}", to.display());
    }
    let mut all = true;
    for name in runtimes {
        let v = match name {
            "tract" => compare(&golden, info.agents, |obs, q| {
                policy.q_values(obs, q).map_err(|e| e.to_string())
            })?,
            _ => ort_verdict(path, &info, &golden)?,
        };
        let pass = v.pass();
        all &= pass;
        println!(
            "{name}: {} samples, max abs err {:.2e}, max rel err {:.2e} (tolerance {CLOSE_ABS:.0e} + {CLOSE_REL:.0e}·|q|: worst {:.2} of it), greedy actions identical {}/{} ({} within tolerance of a tie): {}",
            v.samples,
            v.max_abs,
            v.max_rel,
            v.worst,
            v.identical,
            v.actions,
            v.ambiguous,
            if pass { "PASS" } else { "FAIL" }
        );
    }
    Ok(all)
}

#[cfg(feature = "ort")]
fn ort_verdict(
    path: &Path,
    info: &onboard::boat::model::ModelInfo,
    golden: &Golden,
) -> Result<Verdict, String> {
    let mut ort =
        onboard::boat::ort_runtime::OrtPolicy::load(path, info).map_err(|e| e.to_string())?;
    compare(golden, info.agents, |obs, q| {
        ort.q_values(obs, q).map_err(|e| e.to_string())
    })
}

#[cfg(not(feature = "ort"))]
fn ort_verdict(
    _path: &Path,
    _info: &onboard::boat::model::ModelInfo,
    _golden: &Golden,
) -> Result<Verdict, String> {
    Err("--runtime ort: this onboard was built without the `ort` feature".to_string())
}

#[cfg(test)]
mod tests {
    use onboard::boat::golden::{Golden, GoldenHeader};

    use super::*;

    /// One sample of one boat whose reference Q-values are `q`.
    fn golden(q: [f32; 8]) -> Golden {
        Golden {
            header: GoldenHeader {
                format: "lakepatrol-golden".into(),
                version: 1,
                model_sha256: String::new(),
                input_shape: vec![1],
                output_shape: vec![1, 8],
                count: 1,
                rollout_count: 1,
                random_count: 0,
                producer: "test".into(),
                seed: 0,
            },
            inputs: vec![0.0],
            outputs: q.to_vec(),
        }
    }

    fn verdict(reference: [f32; 8], got: [f32; 8]) -> Verdict {
        compare(&golden(reference), 1, |_, q| {
            q[0] = got;
            Ok(())
        })
        .unwrap()
    }

    #[test]
    fn the_tolerance_is_absolute_plus_relative_as_allclose() {
        let big = [130.0, 120.0, 110.0, 100.0, 90.0, 80.0, 70.0, 60.0];
        // 1.6e-4 off at |q| = 130: within 1e-4 + 1e-5 * 130 = 1.4e-3.
        let close = big.map(|x| x + 1.6e-4);
        assert!(verdict(big, close).pass());
        // 2e-3 off at 130: outside it.
        let far = big.map(|x| x + 2e-3);
        assert!(!verdict(big, far).pass());
        // Near zero the absolute part rules: 1.5e-4 off at 0.5 fails.
        let small = [0.5, 0.4, 0.3, 0.2, 0.1, 0.0, -0.1, -0.2];
        assert!(!verdict(small, small.map(|x| x + 1.5e-4)).pass());
        assert!(verdict(small, small.map(|x| x + 5e-5)).pass());
    }

    #[test]
    fn a_nan_or_another_greedy_action_fails() {
        let q = [1.0, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0, -0.1];
        let mut nan = q;
        nan[3] = f32::NAN;
        assert!(!verdict(q, nan).pass());
        // Every value within 0.8e-4 of its reference (tolerance 1.1e-4),
        // but the top two, 1.5e-4 apart (more than the tolerance, so not a
        // tie), change places.
        let reference = [1.0, 1.0 - 1.5e-4, 0.4, 0.3, 0.2, 0.1, 0.0, -0.1];
        let mut flipped = reference;
        flipped[0] -= 0.8e-4;
        flipped[1] += 0.8e-4;
        let v = verdict(reference, flipped);
        assert!(
            v.worst <= 1.0 && v.identical == 0 && v.ambiguous == 0,
            "{v:?}"
        );
        assert!(!v.pass());
    }
}
