//! ONNX Runtime, through the `ort` crate, as the second runtime that
//! `verify-model` and the latency benchmark hold tract against (feature
//! `ort`).
//!
//! The library is loaded at run time (`load-dynamic`) from the path in
//! `ORT_DYLIB_PATH`: the `libonnxruntime.so.*` shipped in the `onnxruntime`
//! PyPI wheel (`site-packages/onnxruntime/capi/`). Nothing is downloaded.
//! The boat itself never needs it; it runs tract.

use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::TensorRef;

use crate::boat::model::{ModelError, ModelInfo};
use crate::no_heap::policy::{Policy, QRow};

/// The environment variable naming the ONNX Runtime shared library.
pub const DYLIB_ENV: &str = "ORT_DYLIB_PATH";

fn ort_error(e: impl std::fmt::Display) -> ModelError {
    ModelError::Runtime(e.to_string())
}

/// Why the ONNX Runtime library cannot be found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DylibError {
    #[error(
        "{DYLIB_ENV} is not set: point it at libonnxruntime.so.* of the onnxruntime \
         wheel (site-packages/onnxruntime/capi/)"
    )]
    NotSet,
    #[error("{DYLIB_ENV}={}: expected the path of a file", .0.display())]
    NotAFile(PathBuf),
}

/// Where the ONNX Runtime library is, or why it is not.
pub fn dylib_path() -> Result<PathBuf, DylibError> {
    let path = std::env::var_os(DYLIB_ENV)
        .filter(|p| !p.is_empty())
        .ok_or(DylibError::NotSet)?;
    let path = PathBuf::from(path);
    if !path.is_file() {
        return Err(DylibError::NotAFile(path));
    }
    Ok(path)
}

/// A model run by ONNX Runtime on one thread, for batch 1.
pub struct OrtPolicy {
    session: Session,
    /// `[1, *info.input_shape()]`.
    shape: Vec<i64>,
    input_len: usize,
    agents: usize,
}

impl std::fmt::Debug for OrtPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OrtPolicy")
            .field("shape", &self.shape)
            .field("agents", &self.agents)
            .finish_non_exhaustive()
    }
}

impl OrtPolicy {
    /// Opens `path` (already checked against the contract as `info`) in
    /// ONNX Runtime with one intra-op and one inter-op thread.
    pub fn load(path: &Path, info: &ModelInfo) -> Result<OrtPolicy, ModelError> {
        let lib = dylib_path().map_err(ort_error)?;
        let environment = ort::init_from(&lib)
            .map_err(|e| ModelError::Runtime(format!("cannot load the library: {e}")))?
            .with_name("onboard")
            .build()
            .map_err(ort_error)?;
        let session = Session::builder(&environment)
            .map_err(ort_error)?
            .with_optimization_level(GraphOptimizationLevel::All)
            .map_err(ort_error)?
            .with_intra_threads(1)
            .map_err(ort_error)?
            .with_inter_threads(1)
            .map_err(ort_error)?
            .commit_from_file(path)
            .map_err(ort_error)?;
        let mut shape = vec![1i64];
        shape.extend(info.input_shape().iter().map(|&d| d as i64));
        Ok(OrtPolicy {
            session,
            shape,
            input_len: info.input_len(),
            agents: info.agents,
        })
    }
}

impl Policy for OrtPolicy {
    type Error = ModelError;

    fn agents(&self) -> usize {
        self.agents
    }

    fn observation_len(&self) -> usize {
        self.input_len
    }

    fn q_values(&mut self, observation: &[f32], q: &mut [QRow]) -> Result<(), ModelError> {
        if observation.len() != self.input_len {
            return Err(ModelError::BufferLength {
                what: "observation",
                expected: self.input_len,
                found: observation.len(),
            });
        }
        if q.len() != self.agents {
            return Err(ModelError::BufferLength {
                what: "q",
                expected: self.agents,
                found: q.len(),
            });
        }
        let input =
            TensorRef::from_array_view((self.shape.as_slice(), observation)).map_err(ort_error)?;
        let outputs = self
            .session
            .run(ort::inputs!["state" => input])
            .map_err(ort_error)?;
        let q_out = outputs
            .get("q")
            .ok_or_else(|| ModelError::OutputShape("no output named \"q\"".into()))?;
        let (_, values) = q_out.try_extract_tensor::<f32>().map_err(ort_error)?;
        if values.len() != self.agents * 8 {
            return Err(ModelError::OutputShape(format!(
                "ONNX Runtime returned {} values, expected {}",
                values.len(),
                self.agents * 8
            )));
        }
        for (row, chunk) in q.iter_mut().zip(values.chunks_exact(8)) {
            row.copy_from_slice(chunk);
        }
        Ok(())
    }
}
