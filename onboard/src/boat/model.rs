//! The exported policy on the boat: an ONNX file run by tract, checked
//! against the model contract (`docs/model-contract.md`) when loaded.
//!
//! tract is kept behind this module and the core's [`Policy`] trait: a
//! fixed batch-1 plan is built once; each call feeds one observation.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

use crate::no_heap::pilot::{FallbackKind, Pilot};
use crate::no_heap::policy::{Policy, QRow};
use crate::no_heap::world::Map;
use crate::no_heap::world::observation::{CHANNELS, EGO_ENCODING, SHARED_ENCODING};

/// The contract version this build runs.
pub const CONTRACT_VERSION: u32 = 1;

/// Every metadata key a model must carry.
pub const REQUIRED_KEYS: [&str; 13] = [
    "contract_version",
    "observation_encoding",
    "observation_version",
    "input_layout",
    "grid_rows",
    "grid_cols",
    "map_name",
    "map_fingerprint",
    "agents",
    "action_order",
    "max_idleness",
    "architecture",
    "training",
];

/// Why a model was refused. One variant per mismatch, each with a sentence.
#[derive(Debug)]
#[non_exhaustive]
pub enum ModelError {
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// tract could not read or plan the file.
    Onnx(String),
    MissingKey(&'static str),
    BadValue {
        key: &'static str,
        value: String,
    },
    ContractVersion(u32),
    ObservationEncoding {
        found: String,
        expected: String,
    },
    ObservationVersion {
        found: u32,
        expected: u32,
    },
    ActionOrder(String),
    MapMismatch {
        model: String,
        boat: String,
    },
    GridMismatch {
        model: (usize, usize),
        boat: (usize, usize),
    },
    AgentsMismatch {
        model: usize,
        fleet: usize,
    },
    /// The network was trained with idleness normalised to another
    /// mission length (its observations would be scaled otherwise).
    IdlenessMismatch {
        model: u32,
        mission: u32,
    },
    InputShape(String),
    OutputShape(String),
    /// Running the network failed.
    Inference(String),
    /// A second runtime (ONNX Runtime) could not be started.
    Runtime(String),
    /// An observation or output buffer of the wrong length.
    BufferLength {
        what: &'static str,
        expected: usize,
        found: usize,
    },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Io { path, error } => {
                write!(f, "cannot read model {}: {error}", path.display())
            }
            ModelError::Onnx(e) => write!(f, "not a usable ONNX model: {e}"),
            ModelError::MissingKey(k) => write!(f, "model metadata has no {k:?} key"),
            ModelError::BadValue { key, value } => {
                write!(f, "model metadata {key:?} = {value:?} is invalid")
            }
            ModelError::ContractVersion(v) => {
                write!(
                    f,
                    "model contract version {v}, this boat runs version {CONTRACT_VERSION}"
                )
            }
            ModelError::ObservationEncoding { found, expected } => {
                write!(
                    f,
                    "model observation encoding {found:?}, expected {expected:?}"
                )
            }
            ModelError::ObservationVersion { found, expected } => {
                write!(
                    f,
                    "model observation encoding version {found}, this boat writes version {expected}"
                )
            }
            ModelError::ActionOrder(o) => write!(
                f,
                "model action order {o:?} differs from {:?}",
                protocol::Move::ACTION_ORDER
            ),
            ModelError::MapMismatch { model, boat } => {
                write!(
                    f,
                    "model was trained on map {model}, this boat runs map {boat}"
                )
            }
            ModelError::GridMismatch { model, boat } => write!(
                f,
                "model grid is {}×{}, the map is {}×{}",
                model.0, model.1, boat.0, boat.1
            ),
            ModelError::AgentsMismatch { model, fleet } => {
                write!(f, "model commands {model} boats, the fleet has {fleet}")
            }
            ModelError::IdlenessMismatch { model, mission } => write!(
                f,
                "model max_idleness is {model} steps (the mission length it was trained for), the mission has {mission}"
            ),
            ModelError::InputShape(s) => write!(f, "model input: {s}"),
            ModelError::OutputShape(s) => write!(f, "model output: {s}"),
            ModelError::Inference(e) => write!(f, "inference failed: {e}"),
            ModelError::Runtime(e) => write!(f, "ONNX Runtime: {e}"),
            ModelError::BufferLength {
                what,
                expected,
                found,
            } => write!(f, "{what} has {found} values, expected {expected}"),
        }
    }
}

impl std::error::Error for ModelError {}

/// How the model's input is laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputLayout {
    /// `[batch, 3, rows, cols]`, the shared image.
    Shared,
    /// `[batch, agents, 3, rows, cols]`, one ego image per boat (IDQL).
    PerBoat,
}

/// The validated metadata of a model.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    pub path: PathBuf,
    pub sha256: String,
    pub props: BTreeMap<String, String>,
    pub layout: InputLayout,
    pub rows: usize,
    pub cols: usize,
    pub agents: usize,
    pub max_idleness: u32,
    pub map_fingerprint: String,
    pub architecture: String,
}

impl ModelInfo {
    /// The per-sample input shape (without the batch axis).
    pub fn input_shape(&self) -> Vec<usize> {
        match self.layout {
            InputLayout::Shared => vec![CHANNELS, self.rows, self.cols],
            InputLayout::PerBoat => vec![self.agents, CHANNELS, self.rows, self.cols],
        }
    }

    pub fn input_len(&self) -> usize {
        let per_boat = CHANNELS * self.rows * self.cols;
        match self.layout {
            InputLayout::Shared => per_boat,
            InputLayout::PerBoat => self.agents * per_boat,
        }
    }
}

/// What the boat expects of a model: its map, fleet size and mission
/// length (the idleness the observation is normalised by).
#[derive(Debug, Clone, Copy)]
pub struct Expectations<'a> {
    pub map: &'a Map,
    pub agents: usize,
    pub mission_steps: u32,
}

fn get<'a>(props: &'a BTreeMap<String, String>, key: &'static str) -> Result<&'a str, ModelError> {
    props
        .get(key)
        .map(String::as_str)
        .ok_or(ModelError::MissingKey(key))
}

fn number<T: std::str::FromStr>(
    props: &BTreeMap<String, String>,
    key: &'static str,
) -> Result<T, ModelError> {
    let v = get(props, key)?;
    v.parse().map_err(|_| ModelError::BadValue {
        key,
        value: v.to_string(),
    })
}

/// The first 4 bytes of the SHA-256 of the model file at `path`, as the
/// Hello announces it (zeros if the file cannot be read).
pub fn short_fingerprint(path: &Path) -> [u8; 4] {
    std::fs::read(path)
        .map(|b| {
            let d = Sha256::digest(&b);
            [d[0], d[1], d[2], d[3]]
        })
        .unwrap_or([0; 4])
}

/// A contract-checked model with its batch-1 tract plan and the plan's
/// state, built once and reused by every call.
pub struct TractPolicy {
    info: ModelInfo,
    /// The batch-1 input tensor, `[1, *info.input_shape()]`, allocated once:
    /// each call writes the observation into it and hands tract a second
    /// reference, which tract drops by the end of the run.
    input: Arc<Tensor>,
    state: TypedSimpleState,
}

/// A second session on the same plan (the plan is shared, the state and
/// the input tensor are the clone's own): one load for a fleet of boats.
impl Clone for TractPolicy {
    fn clone(&self) -> Self {
        TractPolicy {
            info: self.info.clone(),
            input: Arc::new(self.input.as_ref().clone()),
            state: self.state.clone(),
        }
    }
}

impl fmt::Debug for TractPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TractPolicy")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// Reads a model's metadata and checks it against the contract (and
/// against `expect`, when given: the boat's map and fleet size).
pub fn inspect(
    path: &Path,
    expect: Option<Expectations<'_>>,
) -> Result<(ModelInfo, InferenceModel), ModelError> {
    let bytes = std::fs::read(path).map_err(|error| ModelError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let sha256 = hex::encode(Sha256::digest(&bytes));
    let model = tract_onnx::onnx()
        .model_for_read(&mut bytes.as_slice())
        .map_err(|e| ModelError::Onnx(format!("{e:#}")))?;
    let mut props = BTreeMap::new();
    for (k, v) in &model.properties {
        if let Some(key) = k.strip_prefix("onnx.metadata_props.")
            && let Ok(s) = v
                .try_as_plain_ram()
                .and_then(|p| p.to_scalar::<String>().cloned())
        {
            props.insert(key.to_string(), s);
        }
    }
    for key in REQUIRED_KEYS {
        get(&props, key)?;
    }
    let contract: u32 = number(&props, "contract_version")?;
    if contract != CONTRACT_VERSION {
        return Err(ModelError::ContractVersion(contract));
    }
    let layout = match get(&props, "input_layout")? {
        "shared" => InputLayout::Shared,
        "per_boat" => InputLayout::PerBoat,
        other => {
            return Err(ModelError::BadValue {
                key: "input_layout",
                value: other.into(),
            });
        }
    };
    let encoding = match layout {
        InputLayout::Shared => SHARED_ENCODING,
        InputLayout::PerBoat => EGO_ENCODING,
    };
    let found = get(&props, "observation_encoding")?;
    if found != encoding.name {
        return Err(ModelError::ObservationEncoding {
            found: found.into(),
            expected: encoding.name.into(),
        });
    }
    let version: u32 = number(&props, "observation_version")?;
    if version != encoding.version {
        return Err(ModelError::ObservationVersion {
            found: version,
            expected: encoding.version,
        });
    }
    let order = get(&props, "action_order")?;
    if order != protocol::Move::ACTION_ORDER {
        return Err(ModelError::ActionOrder(order.into()));
    }
    let rows: usize = number(&props, "grid_rows")?;
    let cols: usize = number(&props, "grid_cols")?;
    // A grid the core can hold: sides of a u8 cell, cells within capacity.
    for (key, side) in [("grid_rows", rows), ("grid_cols", cols)] {
        if side == 0 || side > usize::from(u8::MAX) {
            return Err(ModelError::BadValue {
                key,
                value: side.to_string(),
            });
        }
    }
    if rows * cols > crate::no_heap::capacity::MAX_CELLS {
        return Err(ModelError::BadValue {
            key: "grid_rows",
            value: format!(
                "{rows} × grid_cols {cols}, above the core's {} cells",
                crate::no_heap::capacity::MAX_CELLS
            ),
        });
    }
    let agents: usize = number(&props, "agents")?;
    if agents == 0 || agents > crate::no_heap::capacity::MAX_BOATS {
        return Err(ModelError::BadValue {
            key: "agents",
            value: agents.to_string(),
        });
    }
    let max_idleness: u32 = number(&props, "max_idleness")?;
    let map_fingerprint = get(&props, "map_fingerprint")?.to_string();
    if let Some(e) = expect {
        let boat = hex::encode(e.map.fingerprint());
        if (rows, cols) != (e.map.rows(), e.map.cols()) {
            return Err(ModelError::GridMismatch {
                model: (rows, cols),
                boat: (e.map.rows(), e.map.cols()),
            });
        }
        if map_fingerprint != boat {
            return Err(ModelError::MapMismatch {
                model: map_fingerprint,
                boat,
            });
        }
        if agents != e.agents {
            return Err(ModelError::AgentsMismatch {
                model: agents,
                fleet: e.agents,
            });
        }
        if max_idleness != e.mission_steps {
            return Err(ModelError::IdlenessMismatch {
                model: max_idleness,
                mission: e.mission_steps,
            });
        }
    }
    let info = ModelInfo {
        path: path.to_path_buf(),
        sha256,
        layout,
        rows,
        cols,
        agents,
        max_idleness,
        map_fingerprint,
        architecture: get(&props, "architecture")?.to_string(),
        props,
    };
    Ok((info, model))
}

/// The graph's declared input against the metadata's: the same rank, and
/// every size the graph fixes the same (the batch axis may be symbolic).
fn check_declared_input(declared: &InferenceFact, info: &ModelInfo) -> Result<(), ModelError> {
    let expected = info.input_shape();
    // A graph that declares nothing about its input leaves it to us.
    if declared.shape.is_open() && declared.shape.dims().next().is_none() {
        return Ok(());
    }
    let dims: Vec<Option<i64>> = declared
        .shape
        .dims()
        .map(|d| d.concretize().and_then(|t| t.to_i64().ok()))
        .collect();
    let fits = (dims.len() == expected.len() + 1
        || declared.shape.is_open() && dims.len() <= expected.len() + 1)
        && dims
            .iter()
            .skip(1)
            .zip(&expected)
            .all(|(d, &want)| d.is_none_or(|n| n == want as i64));
    if fits {
        return Ok(());
    }
    let show = |v: &[String]| v.join(", ");
    let declared: Vec<String> = dims
        .iter()
        .map(|d| d.map_or("?".to_string(), |n| n.to_string()))
        .collect();
    let expected: Vec<String> = expected.iter().map(usize::to_string).collect();
    Err(ModelError::InputShape(format!(
        "the graph declares [{}], the metadata (grid_rows {}, grid_cols {}) gives [batch, {}]",
        show(&declared),
        info.rows,
        info.cols,
        show(&expected)
    )))
}

impl TractPolicy {
    /// Loads, checks and plans a model for batch 1.
    pub fn load(path: &Path, expect: Option<Expectations<'_>>) -> Result<TractPolicy, ModelError> {
        let (info, model) = inspect(path, expect)?;
        let mut shape = vec![1usize];
        shape.extend(info.input_shape());
        let onnx = |e: TractError| ModelError::Onnx(format!("{e:#}"));
        // The graph's own declared input must be the one the metadata
        // describes (tract would override it silently).
        let declared = model
            .input_fact(0)
            .map_err(|e| ModelError::InputShape(format!("{e:#}")))?
            .clone();
        check_declared_input(&declared, &info)?;
        let model = model
            .with_input_fact(0, f32::fact(&shape).into())
            .map_err(|e| ModelError::InputShape(format!("{e:#}")))?;
        let typed = model.into_optimized().map_err(|e| {
            ModelError::InputShape(format!(
                "the graph does not compute on the metadata's input {shape:?} (grid_rows × grid_cols {} × {}, {} boats): {e}",
                info.rows, info.cols, info.agents
            ))
        })?;
        let out = typed.output_fact(0).map_err(onnx)?;
        let expected_out = [1usize, info.agents, 8];
        let out_shape: Option<Vec<usize>> = out.shape.as_concrete().map(|s| s.to_vec());
        if out_shape.as_deref() != Some(&expected_out[..]) {
            return Err(ModelError::OutputShape(format!(
                "shape {:?}, expected [1, {}, 8]",
                out.shape, info.agents
            )));
        }
        let plan = typed.into_runnable().map_err(onnx)?;
        let state = TypedSimpleState::new(&plan).map_err(onnx)?;
        let input = Arc::new(Tensor::zero::<f32>(&shape).map_err(onnx)?);
        Ok(TractPolicy { info, input, state })
    }

    pub fn info(&self) -> &ModelInfo {
        &self.info
    }
}

impl Policy for TractPolicy {
    type Error = ModelError;

    fn agents(&self) -> usize {
        self.info.agents
    }

    fn observation_len(&self) -> usize {
        self.info.input_len()
    }

    fn q_values(&mut self, observation: &[f32], q: &mut [QRow]) -> Result<(), ModelError> {
        let len = self.observation_len();
        if observation.len() != len {
            return Err(ModelError::BufferLength {
                what: "observation",
                expected: len,
                found: observation.len(),
            });
        }
        if q.len() != self.info.agents {
            return Err(ModelError::BufferLength {
                what: "q",
                expected: self.info.agents,
                found: q.len(),
            });
        }
        let inference = |e: TractError| ModelError::Inference(format!("{e:#}"));
        // Exclusive again once tract has dropped the previous run's values;
        // if tract ever kept a reference, a fresh tensor keeps us correct.
        if Arc::get_mut(&mut self.input).is_none() {
            self.input = Arc::new(self.input.as_ref().clone());
        }
        if let Some(tensor) = Arc::get_mut(&mut self.input) {
            let mut plain = tensor.try_as_plain_ram_mut().map_err(inference)?;
            plain
                .as_slice_mut::<f32>()
                .map_err(inference)?
                .copy_from_slice(observation);
        }
        let outputs = self
            .state
            .run(tvec!(TValue::from_const(self.input.clone())))
            .map_err(inference)?;
        let plain = outputs[0]
            .try_as_plain_ram()
            .map_err(|e| ModelError::Inference(format!("{e:#}")))?;
        let values = plain
            .as_slice::<f32>()
            .map_err(|e| ModelError::Inference(format!("{e:#}")))?;
        for (row, chunk) in q.iter_mut().zip(values.chunks_exact(8)) {
            row.copy_from_slice(chunk);
        }
        Ok(())
    }
}

/// The pilot of a boat whose model is at `path`: the network if it loads
/// and fits the boat's map and fleet, otherwise `fallback`, with the reason
/// the model was refused (which the caller must report).
pub fn load_pilot(
    path: &Path,
    expect: Expectations<'_>,
    fallback: FallbackKind,
) -> (Pilot<TractPolicy>, Option<ModelError>) {
    match TractPolicy::load(path, Some(expect)) {
        Ok(network) => (Pilot::network(network, fallback), None),
        Err(e) => (Pilot::fallback_only(fallback), Some(e)),
    }
}
