//! Reading golden-vector files (`docs/model-contract.md`): observations and
//! the training framework's Q-values, written next to each exported model.

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::no_heap::policy::QRow;

/// The JSON header of a golden file.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct GoldenHeader {
    pub format: String,
    pub version: u32,
    pub model_sha256: String,
    pub input_shape: Vec<usize>,
    pub output_shape: Vec<usize>,
    pub count: usize,
    pub rollout_count: usize,
    pub random_count: usize,
    pub producer: String,
    pub seed: u64,
}

/// A golden file: header, inputs `[count, *input_shape]` and outputs
/// `[count, *output_shape]`, flattened.
#[derive(Debug, Clone)]
pub struct Golden {
    pub header: GoldenHeader,
    pub inputs: Vec<f32>,
    pub outputs: Vec<f32>,
}

/// Why a golden file was refused.
#[derive(Debug)]
#[non_exhaustive]
pub enum GoldenError {
    Io(std::io::Error),
    BadMagic,
    Truncated,
    Header(String),
    UnsupportedVersion(u32),
    BodyLength { expected: usize, found: usize },
}

impl fmt::Display for GoldenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GoldenError::Io(e) => write!(f, "cannot read golden file: {e}"),
            GoldenError::BadMagic => f.write_str("not a lakepatrol golden file (bad magic)"),
            GoldenError::Truncated => f.write_str("golden file is truncated"),
            GoldenError::Header(e) => write!(f, "golden header is invalid: {e}"),
            GoldenError::UnsupportedVersion(v) => {
                write!(f, "golden format version {v} is not supported (1)")
            }
            GoldenError::BodyLength { expected, found } => {
                write!(
                    f,
                    "golden body has {found} values, the header says {expected}"
                )
            }
        }
    }
}

impl std::error::Error for GoldenError {}

const MAGIC: &[u8; 8] = b"LPGOLD01";

impl Golden {
    pub fn read(path: &Path) -> Result<Golden, GoldenError> {
        Golden::parse(&std::fs::read(path).map_err(GoldenError::Io)?)
    }

    pub fn parse(data: &[u8]) -> Result<Golden, GoldenError> {
        if data.len() < 12 {
            return Err(
                if data.starts_with(&MAGIC[..data.len().min(8)]) && data.len() >= 8 {
                    GoldenError::Truncated
                } else {
                    GoldenError::BadMagic
                },
            );
        }
        if &data[..8] != MAGIC {
            return Err(GoldenError::BadMagic);
        }
        let n = u32::from_le_bytes([data[8], data[9], data[10], data[11]]) as usize;
        let header_bytes = 12usize
            .checked_add(n)
            .and_then(|end| data.get(12..end))
            .ok_or(GoldenError::Truncated)?;
        let header: GoldenHeader =
            serde_json::from_slice(header_bytes).map_err(|e| GoldenError::Header(e.to_string()))?;
        if header.format != "lakepatrol-golden" {
            return Err(GoldenError::Header(format!("format {:?}", header.format)));
        }
        if header.version != 1 {
            return Err(GoldenError::UnsupportedVersion(header.version));
        }
        if header.count == 0 {
            return Err(GoldenError::Header(
                "count: 0 samples (a golden file checks nothing without any)".into(),
            ));
        }
        if header.rollout_count.checked_add(header.random_count) != Some(header.count) {
            return Err(GoldenError::Header(format!(
                "count: {} is not rollout_count {} + random_count {}",
                header.count, header.rollout_count, header.random_count
            )));
        }
        // Checked: every number comes from the file.
        let size = |key: &str, shape: &[usize]| {
            if shape.is_empty() || shape.contains(&0) {
                return Err(GoldenError::Header(format!(
                    "{key}: {shape:?} is not a shape of positive sizes"
                )));
            }
            shape
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .ok_or_else(|| GoldenError::Header(format!("{key}: {shape:?} is too large")))
        };
        let per_in = size("input_shape", &header.input_shape)?;
        let per_out = size("output_shape", &header.output_shape)?;
        let body = &data[12 + n..];
        let expected = per_in
            .checked_add(per_out)
            .and_then(|per| per.checked_mul(header.count))
            .filter(|&e| e.checked_mul(4).is_some())
            .ok_or_else(|| {
                GoldenError::Header(format!(
                    "count: {} samples of {:?} and {:?} are too large",
                    header.count, header.input_shape, header.output_shape
                ))
            })?;
        if body.len() != expected * 4 {
            return Err(GoldenError::BodyLength {
                expected,
                found: body.len() / 4,
            });
        }
        let values: Vec<f32> = body
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let (inputs, outputs) = values.split_at(header.count * per_in);
        Ok(Golden {
            inputs: inputs.to_vec(),
            outputs: outputs.to_vec(),
            header,
        })
    }

    /// The file's bytes: magic, header length, JSON header, inputs, outputs.
    pub fn to_bytes(&self) -> Vec<u8> {
        // Serialising a struct of strings and numbers cannot fail.
        let header = serde_json::to_vec(&self.header).unwrap_or_default();
        let mut out =
            Vec::with_capacity(12 + header.len() + 4 * (self.inputs.len() + self.outputs.len()));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        for v in self.inputs.iter().chain(&self.outputs) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Values of one input sample.
    pub fn input_len(&self) -> usize {
        self.header.input_shape.iter().product()
    }

    /// Values of one output sample.
    pub fn output_len(&self) -> usize {
        self.header.output_shape.iter().product()
    }
}

/// The named tolerances of the equivalence check (`docs/model-contract.md`),
/// in numpy's `allclose` form: a Q-value `a` matches the reference `b`
/// (PyTorch's) when `|a - b| <= CLOSE_ABS + CLOSE_REL * |b|`.
pub const CLOSE_ABS: f32 = 1e-4;
pub const CLOSE_REL: f32 = 1e-5;

/// The tolerance for a reference value.
fn tolerance(reference: f32) -> f32 {
    CLOSE_ABS + CLOSE_REL * reference.abs()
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

#[cfg(test)]
mod tests {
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
