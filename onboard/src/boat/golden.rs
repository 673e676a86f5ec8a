//! Reading golden-vector files (`docs/model-contract.md`): observations and
//! the training framework's Q-values, written next to each exported model.

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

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
