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
pub(crate) use sim_io::SimVessel;

use std::path::PathBuf;
use std::sync::Arc;

use onboard::boat::model::{Expectations, TractPolicy};
use onboard::no_heap::agent::{Agent, AgentConfig, Stats, Timing};
use onboard::no_heap::fleet::ViewConfig;
use onboard::no_heap::pilot::{FallbackKind, Pilot};
use onboard::no_heap::planner::PlannerConfig;
use onboard::no_heap::world::{BoatMark, Map};
use onboard::protocol::{Cell, FleetKey, Move};

use crate::channel::{Channel, ChannelSpec};
use crate::env::{Charges, Deploy, Env, EnvConfig};
use crate::eval::{EpisodeResult, run_episode};
use crate::policy::{GreedyPolicy, LawnMowerPolicy, ModelPolicy, PlannerPolicy, SimPolicy};
use sim_io::SimRadio;

/// What the boats patrol with.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicySpec {
    /// An exported model (every boat loads it; refused ⇒ its fallback).
    Model(PathBuf),
    /// A core baseline, as a fallback-only pilot.
    Baseline(FallbackKind),
}

impl PolicySpec {
    pub fn parse(text: &str) -> Result<PolicySpec, String> {
        match text {
            "lawnmower" | "lawn-mower" | "lmt" => Ok(PolicySpec::Baseline(FallbackKind::LawnMower)),
            "greedy" => Ok(PolicySpec::Baseline(FallbackKind::Greedy)),
            t if t.ends_with(".onnx") => Ok(PolicySpec::Model(PathBuf::from(t))),
            t => Err(format!(
                "unknown policy {t:?}: expected lawnmower, greedy or a FILE.onnx"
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

type SimAgent = Agent<TractPolicy, Vec<f32>, Arc<Map>>;

/// The pilot of one boat: the model if it loads and fits, else the fallback.
fn pilot_for(spec: &MissionSpec, map: &Map) -> (Pilot<TractPolicy>, [u8; 4], Option<String>) {
    let (pilot, fingerprint, error) = policy_pilot(spec, map);
    match spec.planner {
        Some(config) => (pilot.with_planner(config, spec.seed), fingerprint, error),
        None => (pilot, fingerprint, error),
    }
}

fn policy_pilot(spec: &MissionSpec, map: &Map) -> (Pilot<TractPolicy>, [u8; 4], Option<String>) {
    match &spec.policy {
        PolicySpec::Baseline(kind) => (Pilot::fallback_only(*kind), [0; 4], None),
        PolicySpec::Model(path) => {
            let expect = Expectations {
                map,
                agents: spec.agents,
                mission_steps: spec.steps,
            };
            let (pilot, error) = onboard::boat::model::load_pilot(path, expect, spec.fallback);
            let fingerprint = onboard::boat::model::short_fingerprint(path);
            (pilot, fingerprint, error.map(|e| e.to_string()))
        }
    }
}

/// The mission's ground truth, reset for the spec's seed.
pub fn mission_env(map: Arc<Map>, spec: &MissionSpec) -> Result<Env, String> {
    Env::new(map, spec.env_config(), spec.seed).map_err(|e| e.to_string())
}

/// The reference: the same policy deciding for the whole fleet from the
/// ground truth (a central server with a perfect link).
pub fn run_centralized(map: Arc<Map>, spec: &MissionSpec) -> Result<EpisodeResult, String> {
    let mut env = mission_env(map, spec)?;
    let mut policy: Box<dyn SimPolicy> = match &spec.policy {
        PolicySpec::Model(path) => {
            let model =
                ModelPolicy::load(path, &env).map_err(|e| format!("{}: {e}", path.display()))?;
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

struct InProcess {
    agents: Vec<SimAgent>,
}

impl Fleet for InProcess {
    fn poll(
        &mut self,
        i: usize,
        now_ms: u64,
        channel: &mut Channel,
        vessel: &mut SimVessel,
        log: &mut Vec<String>,
    ) -> Result<Option<u64>, String> {
        let mut radio = SimRadio { channel, me: i };
        let next = self.agents[i].poll(now_ms, &mut radio, vessel);
        while let Some(e) = self.agents[i].pop_event() {
            log.push(format!("boat {i} at {now_ms} ms: {e}"));
        }
        Ok(next)
    }

    fn last_decision(&self, i: usize) -> (Vec<Move>, Vec<BoatMark>) {
        let (plan, marks) = self.agents[i].last_decision();
        (plan.to_vec(), marks.to_vec())
    }

    fn stats(&self, i: usize) -> Stats {
        *self.agents[i].stats()
    }
}

/// Runs the mission with one in-process agent per boat.
pub fn run_inprocess(map: Arc<Map>, spec: &MissionSpec) -> Result<MissionReport, String> {
    let env = mission_env(map.clone(), spec)?;
    let n = spec.agents;
    let launch: heapless::Vec<Cell, { onboard::no_heap::capacity::MAX_BOATS }> =
        env.boats().iter().map(|b| b.cell).collect();
    // One load and plan for the fleet; each boat gets its own session.
    let (pilot, model_fingerprint, error) = pilot_for(spec, &map);
    let mut agents: Vec<SimAgent> = Vec::with_capacity(n);
    let mut refused = Vec::with_capacity(n);
    for me in 0..n {
        let pilot = pilot.clone();
        let scratch = vec![0.0f32; pilot.scratch_len(&map)];
        let config = AgentConfig {
            me: me as u8,
            fleet_size: n as u8,
            fleet_id: spec.fleet_id,
            key: spec.key.clone(),
            epoch: 1,
            timing: spec.timing,
            mission_steps: spec.steps,
            view: spec.view,
            model_fingerprint,
            launch: launch.clone(),
        };
        let agent = Agent::new(config, map.clone(), pilot, scratch, spec.steps)
            .map_err(|e| format!("boat {me}: {e}"))?;
        agents.push(agent);
        refused.push(error.clone());
    }
    let mut fleet = InProcess { agents };
    drive(env, spec, &mut fleet, "inprocess", refused)
}
