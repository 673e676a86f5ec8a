//! Missions: real onboard agents against the ground truth, through the
//! channel model, on simulated time. The simulator is each boat's position
//! and battery source and the radio hub; each agent decides on its own
//! view of the fleet (docs/fleet.md).
//!
//! [`run_inprocess`] drives the agents directly; the reference it is
//! checked against is [`run_centralized`], the same policy deciding for the
//! whole fleet from the ground truth.

mod drive;
mod report;
mod sim_io;

pub(crate) use drive::{Fleet, drive};
pub use report::{BoatReport, MissionReport};

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;

use onboard::boat::assemble::{Boat, Models, assemble};
use onboard::boat::config::{BoatToml, KeyHex, PilotToml, SamplesToml};
use onboard::no_heap::agent::{Stats, Timing};
use onboard::no_heap::fleet::ViewConfig;
use onboard::no_heap::pilot::FallbackKind;
use onboard::no_heap::planner::PlannerConfig;
use onboard::no_heap::ports::memory::MemVessel;
use onboard::no_heap::world::{BoatMark, Map};
use onboard::protocol::{FleetKey, Move};

use crate::channel::{Channel, ChannelSpec};
use crate::env::{Charges, Deploy, Env, EnvConfig};
use crate::eval::{EpisodeResult, run_episode};
use crate::policy::{
    GreedyPolicy, LawnMowerPolicy, ModelPolicy, PlannerPolicy, PolicyName, SimPolicy,
};
use sim_io::SimRadio;

pub use crate::error::MissionError;

/// What the boats patrol with.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicySpec {
    /// An exported model (every boat loads it; refused ⇒ its fallback).
    Model(PathBuf),
    /// A core baseline, as a fallback-only pilot.
    Baseline(FallbackKind),
}

impl PolicySpec {
    /// What a boat patrols with for a policy named in the one grammar
    /// ([`PolicyName`]): a model or a fallback, and the fleet planner when
    /// the name asks for it. A yardstick on the ground truth (random,
    /// rollout, a carrying planner) is no boat's policy.
    pub fn from_name(
        name: &PolicyName,
    ) -> Result<(PolicySpec, Option<PlannerConfig>), crate::error::ArgError> {
        match name {
            PolicyName::LawnMower => Ok((PolicySpec::Baseline(FallbackKind::LawnMower), None)),
            PolicyName::Greedy => Ok((PolicySpec::Baseline(FallbackKind::Greedy), None)),
            PolicyName::Planner {
                config,
                carry: false,
            } => Ok((PolicySpec::Baseline(FallbackKind::Greedy), Some(*config))),
            PolicyName::Model { path, planner } => Ok((PolicySpec::Model(path.clone()), *planner)),
            other => Err(crate::error::ArgError::new(
                "--policy",
                format!("{other:?}"),
                "a policy a boat runs: lawnmower, greedy, planner[:…], a FILE.onnx or FILE.onnx+planner[:…]",
            )),
        }
    }

    pub fn name(&self) -> String {
        match self {
            PolicySpec::Model(p) => p.display().to_string(),
            PolicySpec::Baseline(k) => k.name().to_string(),
        }
    }
}

/// Everything that decides a mission.
#[derive(Debug, Clone)]
pub struct MissionSpec {
    pub agents: usize,
    pub policy: PolicySpec,
    /// The fallback each boat patrols on if its model is refused.
    pub fallback: FallbackKind,
    /// Every boat decides with the fleet planner (seeded with `seed`).
    pub planner: Option<PlannerConfig>,
    pub channel: ChannelSpec,
    pub steps: u32,
    pub seed: u64,
    pub batteries: bool,
    /// Initial charges (fractions), one per boat; `None`: the paper's spread.
    pub charges: Option<Vec<f64>>,
    pub timing: Timing,
    pub key: FleetKey,
    pub fleet_id: u8,
    pub view: ViewConfig,
    pub failure_probability: f64,
    /// Draw a progress bar on stderr (hidden when it is not a terminal).
    pub progress: bool,
    /// The boats sample the simulated water into stores in this folder
    /// (`boatN.store`); `None`: no probes.
    pub samples: Option<PathBuf>,
}

impl MissionSpec {
    /// 3 boats, 30 steps, perfect SF9 channel, the default LoRa timing.
    pub fn new(agents: usize, policy: PolicySpec, seed: u64) -> MissionSpec {
        MissionSpec {
            agents,
            policy,
            fallback: FallbackKind::LawnMower,
            planner: None,
            channel: ChannelSpec::perfect(9),
            steps: crate::env::DEFAULT_MISSION_STEPS,
            seed,
            batteries: false,
            charges: None,
            timing: Timing::lora_default(),
            key: FleetKey([0x1a; 16]),
            fleet_id: 0x2a,
            view: ViewConfig::default(),
            failure_probability: crate::env::DEFAULT_FAILURE_PROBABILITY,
            progress: false,
            samples: None,
        }
    }

    pub fn env_config(&self) -> EnvConfig {
        let mut cfg = EnvConfig::paper(self.agents);
        cfg.mission_steps = self.steps;
        cfg.batteries = self.batteries;
        cfg.failure_probability = self.failure_probability;
        if let Some(levels) = &self.charges {
            cfg.charges = Charges::Fixed(levels.clone());
        }
        cfg.deploy = Deploy::Random;
        cfg
    }
}

/// The mission's ground truth, reset for the spec's seed.
pub fn mission_env(map: Arc<Map>, spec: &MissionSpec) -> Result<Env, MissionError> {
    Ok(Env::new(map, spec.env_config(), spec.seed)?)
}

/// The reference: the same policy deciding for the whole fleet from the
/// ground truth (a central server with a perfect link).
pub fn run_centralized(map: Arc<Map>, spec: &MissionSpec) -> Result<EpisodeResult, MissionError> {
    let mut env = mission_env(map, spec)?;
    let mut policy: Box<dyn SimPolicy> = match &spec.policy {
        PolicySpec::Model(path) => {
            let model = ModelPolicy::load(path, &env).map_err(|source| MissionError::Model {
                path: path.clone(),
                source,
            })?;
            match spec.planner {
                Some(config) => Box::new(model.with_planner(config)),
                None => Box::new(model),
            }
        }
        _ if let Some(config) = spec.planner => Box::new(PlannerPolicy::new(config)),
        PolicySpec::Baseline(FallbackKind::Greedy) => Box::new(GreedyPolicy),
        PolicySpec::Baseline(FallbackKind::LawnMower) => Box::<LawnMowerPolicy>::default(),
    };
    Ok(run_episode(&mut env, policy.as_mut(), 0, spec.seed))
}

/// Where a mission's boats find their files, as their `boat.toml`s say.
#[derive(Debug, Clone)]
pub struct BoatFiles {
    /// The map folder.
    pub map_dir: PathBuf,
    /// Where each boat's event log goes (`None`: no event logs).
    pub event_logs: Option<PathBuf>,
}

/// Boat `i`'s event log in a mission's folder.
pub fn event_log_name(i: usize) -> String {
    format!("boat{i}.events.jsonl")
}

/// The `boat.toml` of every boat of the mission: what a real boat of the
/// same fleet would read, the links left to the runner (the simulator is
/// each boat's radio and clock). Both runners build their boats from it:
/// the in-process runner validates and assembles it here, the process
/// runner writes it for each boat process.
pub fn boat_tomls(env: &Env, spec: &MissionSpec, files: &BoatFiles) -> Vec<BoatToml> {
    let n = spec.agents;
    let absolute = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let model = match &spec.policy {
        PolicySpec::Model(p) => Some(absolute(p)),
        PolicySpec::Baseline(_) => None,
    };
    let fallback = match &spec.policy {
        PolicySpec::Baseline(kind) => *kind,
        PolicySpec::Model(_) => spec.fallback,
    };
    let launch: Vec<[u8; 2]> = env
        .boats()
        .iter()
        .map(|b| [b.cell.row, b.cell.col])
        .collect();
    (0..n)
        .map(|i| BoatToml {
            boat_id: i as u8,
            fleet_size: n as u8,
            fleet_id: spec.fleet_id,
            fleet_key: KeyHex(hex::encode(spec.key.0)),
            epoch: 1,
            epoch_file: None,
            event_log: files
                .event_logs
                .as_ref()
                .map(|dir| absolute(dir).join(event_log_name(i))),
            map: absolute(&files.map_dir),
            model: model.clone(),
            fallback: fallback.name().to_string(),
            mission_steps: spec.steps,
            launch: launch.clone(),
            join: false,
            timing: spec.timing,
            link: None,
            autopilot: None,
            geo: None,
            radio: None,
            pilot: spec.planner.map(|c| PilotToml {
                planner: true,
                iterations: Some(c.iterations),
                horizon: Some(c.horizon),
                discount: Some(c.discount),
                wall_ms: None,
                seed: Some(spec.seed),
            }),
            samples: spec.samples.as_ref().map(|dir| SamplesToml {
                store_file: absolute(dir).join(store_name(i)),
                limit_bytes: None,
                en_route_interval_ms: None,
                dwell_ms: None,
            }),
            // The simulator fits its own probes (no simulator kind here).
            probes: None,
        })
        .collect()
}

/// Boat `i`'s sample store in a mission's folder.
pub fn store_name(i: usize) -> String {
    format!("boat{i}.store")
}

/// The mission's water: the truth of `spec`'s seed over `map`, living
/// over the mission's length.
pub fn mission_water(map: &Map, spec: &MissionSpec) -> crate::water::Truth {
    crate::water::mission_truth(map, spec.seed, spec.steps, spec.timing.step_ms)
}

/// The boats of an in-process mission, polled by simulated time; each
/// one's events go to the mission's log through its tap.
struct InProcess {
    boats: Vec<Boat>,
    /// Where each boat's simulated probes are (its cell), when it has them.
    probes_at: Vec<Option<crate::ezo_sim::ProbesAt>>,
    events: Rc<RefCell<Vec<String>>>,
}

impl Fleet for InProcess {
    fn poll(
        &mut self,
        i: usize,
        now_ms: u64,
        channel: &mut Channel,
        vessel: &mut MemVessel,
        log: &mut Vec<String>,
    ) -> Result<Option<u64>, MissionError> {
        let mut radio = SimRadio { channel, me: i };
        if let Some(Some(at)) = self.probes_at.get(i) {
            at.set(vessel.cell);
        }
        let next = self.boats[i].poll(now_ms, &mut radio, vessel, &mut || false);
        log.append(&mut self.events.borrow_mut());
        Ok(next)
    }

    fn last_decision(&self, i: usize) -> (Vec<Move>, Vec<BoatMark>) {
        let (plan, marks) = self.boats[i].agent().last_decision();
        (plan.to_vec(), marks.to_vec())
    }

    fn stats(&self, i: usize) -> Stats {
        *self.boats[i].agent().stats()
    }
}

/// Runs the mission with one in-process boat per boat, each assembled
/// from its `boat.toml` ([`boat_tomls`]) as a real boat is; the fleet
/// loads its model once.
pub fn run_inprocess(map: Arc<Map>, spec: &MissionSpec) -> Result<MissionReport, MissionError> {
    let env = mission_env(map.clone(), spec)?;
    let files = BoatFiles {
        map_dir: PathBuf::from("(the mission's map, in memory)"),
        event_logs: None,
    };
    let mut models = Models::default();
    let events = Rc::new(RefCell::new(Vec::new()));
    let mut boats = Vec::with_capacity(spec.agents);
    let mut refused = Vec::with_capacity(spec.agents);
    let mut probes_at = Vec::with_capacity(spec.agents);
    if let Some(dir) = &spec.samples {
        std::fs::create_dir_all(dir).map_err(|source| MissionError::Io {
            what: format!("the samples folder {}", dir.display()),
            source,
        })?;
    }
    let water = spec
        .samples
        .as_ref()
        .map(|_| Rc::new(mission_water(&map, spec)));
    for (i, toml) in boat_tomls(&env, spec, &files).into_iter().enumerate() {
        let mut cfg = onboard::boat::config::validate(toml, Path::new(""))
            .map_err(|source| MissionError::BoatToml { boat: i, source })?;
        cfg.view = spec.view;
        let mut boat = assemble(&cfg, map.clone(), &mut models)?;
        let sink = events.clone();
        boat.set_tap(Box::new(move |now_ms, _agent, lines| {
            let mut sink = sink.borrow_mut();
            for e in lines {
                sink.push(format!("boat {i} at {now_ms} ms: {e}"));
            }
        }));
        refused.push(boat.model_refused().map(str::to_string));
        probes_at.push(water.as_ref().map(|truth| {
            let (probes, at) = crate::ezo_sim::boat_probes(
                Rc::clone(truth),
                crate::water::probe_seed(spec.seed, i as u8),
                f64::from(map.cell_size_m()),
                spec.timing.t0_ms,
            );
            boat.set_probes(Box::new(probes));
            at
        }));
        boats.push(boat);
    }
    let mut fleet = InProcess {
        boats,
        probes_at,
        events,
    };
    drive(env, spec, &mut fleet, "inprocess", refused)
}
