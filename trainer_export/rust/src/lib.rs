//! `trainer_export._env`: the firmware_sim environment for the Python
//! trainers, batched, numpy arrays in and out. No environment rule lives
//! here or in Python: this module only moves arrays across.

use std::path::Path;
use std::sync::Arc;

use firmware_sim::batch::{BatchEnv as RustBatchEnv, BatchView, FIELD_PLANES};
use firmware_sim::env::{Charges, EnvConfig, episode_seed};
use firmware_sim::policy::PlannerPolicy;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3};
use onboard::boat::map_file;
use onboard::no_heap::planner::PlannerConfig;
use onboard::no_heap::world::Map;
use onboard::no_heap::world::observation::{
    AGENT_COLOURS, CHANNELS, EGO_ENCODING, SHARED_ENCODING,
};
use protocol::Move;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Loads a map folder; returns its description as a dict (name, rows,
/// cols, water_cells, fingerprint, deploy).
#[pyfunction]
fn map_info<'py>(py: Python<'py>, map_dir: &str) -> PyResult<Bound<'py, PyDict>> {
    let file = map_file::load(Path::new(map_dir)).map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("name", &file.name)?;
    d.set_item("rows", file.map.rows())?;
    d.set_item("cols", file.map.cols())?;
    d.set_item("water_cells", file.map.water_count())?;
    d.set_item("fingerprint", hex::encode(file.map.fingerprint()))?;
    let deploy: Vec<(u8, u8)> = file
        .map
        .deploy_cells()
        .iter()
        .map(|c| (c.row, c.col))
        .collect();
    d.set_item("deploy", deploy)?;
    Ok(d)
}

/// The environment constants the trainers and the model contract use.
#[pyfunction]
fn contract<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("action_order", Move::ACTION_ORDER)?;
    d.set_item("channels", CHANNELS)?;
    d.set_item("agent_colours", AGENT_COLOURS.map(|c| c.to_vec()).to_vec())?;
    d.set_item("shared_encoding", SHARED_ENCODING.name)?;
    d.set_item("shared_encoding_version", SHARED_ENCODING.version)?;
    d.set_item("ego_encoding", EGO_ENCODING.name)?;
    d.set_item("ego_encoding_version", EGO_ENCODING.version)?;
    Ok(d)
}

/// The seed of episode `k` of a run seeded `base` (as `firmware_sim
/// evaluate` uses it).
#[pyfunction]
fn episode_seed_of(base: u64, k: u64) -> u64 {
    episode_seed(base, k)
}

/// `batch` environments stepped together.
///
/// Observations are float32 `[batch, 3, rows, cols]` (view "shared") or
/// `[batch, agents, 3, rows, cols]` (view "per_boat"); actions int64
/// `[batch, agents]` in 0..8; rewards float32 `[batch, agents]`; dones bool
/// `[batch]`. A finished environment restarts at once with the next
/// episode seed; the observation returned for it is the new episode's.
#[pyclass(name = "BatchEnv", module = "trainer_export._env")]
struct PyBatchEnv {
    inner: RustBatchEnv,
    map: Arc<Map>,
    obs: Vec<f32>,
    /// One fleet planner per environment (`plan_fleet`), made on first use.
    planners: Vec<PlannerPolicy>,
}

#[pymethods]
impl PyBatchEnv {
    #[new]
    #[pyo3(signature = (map_dir, agents, batch, seed, batteries=false, view="shared", failure_probability=0.05, mission_steps=30, charges=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        map_dir: &str,
        agents: usize,
        batch: usize,
        seed: u64,
        batteries: bool,
        view: &str,
        failure_probability: f64,
        mission_steps: u32,
        charges: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let file = map_file::load(Path::new(map_dir)).map_err(value_error)?;
        let map: Arc<Map> = Arc::from(file.map);
        let view = match view {
            "shared" => BatchView::Shared,
            "per_boat" => BatchView::PerBoat,
            other => {
                return Err(value_error(format!(
                    "view {other:?}: expected \"shared\" or \"per_boat\""
                )));
            }
        };
        if batch == 0 {
            return Err(value_error("batch must be at least 1"));
        }
        let mut cfg = EnvConfig::paper(agents);
        cfg.batteries = batteries;
        cfg.failure_probability = failure_probability;
        cfg.mission_steps = mission_steps;
        if let Some(levels) = charges {
            cfg.charges = Charges::Fixed(levels);
        }
        let inner = RustBatchEnv::new(map.clone(), cfg, batch, seed, view).map_err(value_error)?;
        let obs = vec![0.0; inner.observation_stride() * batch];
        Ok(PyBatchEnv {
            inner,
            map,
            obs,
            planners: Vec::new(),
        })
    }

    #[getter]
    fn batch(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn agents(&self) -> usize {
        self.inner.agents()
    }

    /// `(channels, rows, cols)` of one image.
    #[getter]
    fn image_shape(&self) -> (usize, usize, usize) {
        (CHANNELS, self.map.rows(), self.map.cols())
    }

    #[getter]
    fn map_fingerprint(&self) -> String {
        hex::encode(self.map.fingerprint())
    }

    /// Every environment's current observation.
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.inner.observe(&mut self.obs).map_err(value_error)?;
        self.obs_array(py)
    }

    /// Every environment's field, the two numbers the image's gray holds
    /// as one product, apart: float32 `[batch, 2, rows, cols]`, plane 0
    /// the idleness as a share of its maximum, plane 1 the current
    /// (depleted) importance, both 0 on land.
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.inner.len();
        let mut out = vec![0.0; self.inner.field_stride() * b];
        self.inner.fields(&mut out).map_err(value_error)?;
        let shape = vec![b, FIELD_PLANES, self.map.rows(), self.map.cols()];
        Ok(PyArray1::from_vec(py, out).reshape(shape)?.into_any())
    }

    /// Restarts every environment on a fresh episode; returns observations.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.inner.reset();
        self.observe(py)
    }

    /// Move codes int64 `[batch, agents]` (0..8, 8 = stay) from per-boat
    /// scores float32 `[batch, agents, 8]` (Q-values), by the boats' one
    /// conflict rule: in id order, each boat's best legal move that cannot
    /// collide with what is already decided.
    fn decide<'py>(
        &self,
        py: Python<'py>,
        scores: PyReadonlyArray3<'py, f32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (b, n) = (self.inner.len(), self.inner.agents());
        let scores = scores.as_slice().map_err(value_error)?;
        let mut out = vec![0i64; b * n];
        self.inner.decide(scores, &mut out).map_err(value_error)?;
        Ok(PyArray1::from_vec(py, out).reshape([b, n])?.into_any())
    }

    /// Which moves each boat may take now: bool `[batch, agents, 8]`
    /// (true: the move stays on the water; a dead boat has none).
    fn legal_moves<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (b, n) = (self.inner.len(), self.inner.agents());
        let mut out = vec![false; b * n * 8];
        self.inner.legal_moves(&mut out).map_err(value_error)?;
        Ok(PyArray1::from_vec(py, out).reshape([b, n, 8])?.into_any())
    }

    /// The fleet planner's move codes int64 `[batch, agents]` (0..8, 8 =
    /// stay): what a boat with the ground truth's view decides with
    /// `iterations` per decision (`firmware_sim evaluate --policy
    /// planner:I` in the same episode), the environments split over
    /// `jobs` threads. With `carry`, each environment's planner also
    /// offers the plan it chose at the episode's step before as a warm
    /// start (`planner-carry:I`): a teacher that keeps to its plan, which
    /// only one view of the whole fleet may be. With `values`, returns
    /// `(moves, values)`: `values` float32 `[batch, agents, 8]` is what each
    /// of a boat's 8 moves is worth to the chosen plan as its first move
    /// (the planner's objective, NaN for a dead boat). With `first`
    /// (int64 `[batch, agents]` move codes, e.g. the network's moves through
    /// the conflict rule, `decide`), each environment's joint move there is
    /// offered as a warm start too: the planner a boat runs beside its
    /// network (`firmware_sim evaluate --policy NET --planner I`).
    #[pyo3(signature = (iterations, jobs=2, carry=false, values=false, first=None))]
    fn plan_fleet<'py>(
        &mut self,
        py: Python<'py>,
        iterations: u32,
        jobs: usize,
        carry: bool,
        values: bool,
        first: Option<PyReadonlyArray2<'py, i64>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (b, n) = (self.inner.len(), self.inner.agents());
        let first = first
            .as_ref()
            .map(|f| f.as_slice())
            .transpose()
            .map_err(value_error)?;
        let config = PlannerConfig {
            iterations,
            ..PlannerConfig::default()
        };
        if self.planners.len() != b
            || self
                .planners
                .first()
                .is_some_and(|p| p.config().iterations != iterations || p.carries() != carry)
        {
            let make = if carry {
                PlannerPolicy::carrying
            } else {
                PlannerPolicy::new
            };
            self.planners = (0..b).map(|_| make(config)).collect();
        }
        let mut out = vec![0i64; b * n];
        let mut worth = values.then(|| vec![0f32; b * n * 8]);
        let (inner, planners) = (&self.inner, &mut self.planners);
        py.detach(|| inner.planner_moves(planners, jobs, first, &mut out, worth.as_deref_mut()))
            .map_err(value_error)?;
        let moves = PyArray1::from_vec(py, out).reshape([b, n])?.into_any();
        match worth {
            None => Ok(moves),
            Some(worth) => {
                let worth = PyArray1::from_vec(py, worth).reshape([b, n, 8])?.into_any();
                Ok((moves, worth).into_pyobject(py)?.into_any())
            }
        }
    }

    /// The rollout planner's move codes int64 `[batch, agents]` (0..8, 8 =
    /// stay), `samples` rollouts per candidate move, each environment
    /// planned with its episode's seed (the moves of `evaluate_baseline`'s
    /// `rollout:K` in the same episode).
    fn plan<'py>(&self, py: Python<'py>, samples: u64) -> PyResult<Bound<'py, PyAny>> {
        if samples == 0 {
            return Err(value_error("samples must be at least 1"));
        }
        let (b, n) = (self.inner.len(), self.inner.agents());
        let mut out = vec![0i64; b * n];
        let mut planner = firmware_sim::policy::RolloutPolicy::new(samples);
        self.inner
            .rollout_moves(&mut planner, &mut out)
            .map_err(value_error)?;
        Ok(PyArray1::from_vec(py, out).reshape([b, n])?.into_any())
    }

    /// Steps all environments: returns `(observations, rewards, dones,
    /// finished)` where `finished` lists `(env, reward, mu, collisions,
    /// illegal)` for each episode that ended in this step.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, i64>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<bool>>,
        Vec<(usize, f32, f32, u32, u32)>,
    )> {
        let (b, n) = (self.inner.len(), self.inner.agents());
        let actions = actions.as_slice().map_err(value_error)?;
        let mut rewards = vec![0.0f32; b * n];
        let mut dones = vec![false; b];
        let finished = self
            .inner
            .step(actions, &mut rewards, &mut dones, &mut self.obs)
            .map_err(value_error)?;
        let rewards = PyArray1::from_vec(py, rewards).reshape([b, n])?.into_any();
        let finished = finished
            .into_iter()
            .map(|f| (f.env, f.total_reward, f.mu, f.collisions, f.illegal))
            .collect();
        Ok((
            self.obs_array(py)?,
            rewards,
            PyArray1::from_vec(py, dones),
            finished,
        ))
    }
}

impl PyBatchEnv {
    fn obs_array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (c, h, w) = self.image_shape();
        let b = self.inner.len();
        let flat = PyArray1::from_slice(py, &self.obs);
        // By the view, not by the length: one boat's per-boat images are
        // as long as a shared one and still carry the boat axis.
        let shaped = match self.inner.view() {
            BatchView::Shared => flat.reshape(vec![b, c, h, w])?,
            BatchView::PerBoat => flat.reshape(vec![b, self.inner.agents(), c, h, w])?,
        };
        Ok(shaped.into_any())
    }
}

/// Evaluates a baseline (`lawnmower`, `greedy`, `random`, `rollout[:K]`) exactly as
/// `firmware_sim evaluate` does; returns the Table-3 row as a dict.
#[pyfunction]
#[pyo3(signature = (map_dir, agents, policy, episodes=100, seed=0, batteries=false))]
fn evaluate_baseline<'py>(
    py: Python<'py>,
    map_dir: &str,
    agents: usize,
    policy: &str,
    episodes: u64,
    seed: u64,
    batteries: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let file = map_file::load(Path::new(map_dir)).map_err(value_error)?;
    let mut p = firmware_sim::policy::baseline(policy)
        .ok_or_else(|| value_error(format!("unknown baseline {policy:?}")))?;
    let mut cfg = EnvConfig::paper(agents);
    cfg.batteries = batteries;
    let r = firmware_sim::eval::evaluate(
        Arc::from(file.map),
        &file.name,
        cfg,
        p.as_mut(),
        episodes,
        seed,
    )
    .map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("policy", r.policy)?;
    d.set_item("agents", r.agents)?;
    d.set_item("episodes", r.episodes)?;
    d.set_item("r_max", r.r_max)?;
    d.set_item("r_mean", r.r_mean)?;
    d.set_item("r_std", r.r_std)?;
    d.set_item("mu_min", r.mu_min)?;
    d.set_item("mu_mean", r.mu_mean)?;
    d.set_item("collisions_per_episode", r.collisions_per_episode)?;
    d.set_item("illegal_per_episode", r.illegal_per_episode)?;
    Ok(d)
}

#[pymodule]
fn _env(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyBatchEnv>()?;
    m.add_function(wrap_pyfunction!(map_info, m)?)?;
    m.add_function(wrap_pyfunction!(contract, m)?)?;
    m.add_function(wrap_pyfunction!(episode_seed_of, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_baseline, m)?)?;
    Ok(())
}
