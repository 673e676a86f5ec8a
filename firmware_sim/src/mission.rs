//! Missions: real onboard agents against the ground truth, through the
//! channel model, on simulated time. The simulator is each boat's position
//! and battery source and the radio hub; each agent decides on its own
//! view of the fleet (docs/fleet.md).
//!
//! [`run_inprocess`] drives the agents directly; the reference it is
//! checked against is [`run_centralized`], the same policy deciding for the
//! whole fleet from the ground truth.

use std::path::PathBuf;
use std::sync::Arc;

use onboard::agent::{Agent, AgentConfig, Charge, Radio, Stats, Timing, Vessel};
use onboard::fleet::ViewConfig;
use onboard::model::{Expectations, TractPolicy};
use onboard::pilot::{FallbackKind, Pilot};
use onboard::protocol::{Cell, FleetKey, MAX_FRAME_LEN, Move};
use onboard::world::reward::mean_weighted_idleness;
use onboard::world::{BoatMark, Map};
use serde::Serialize;

use crate::channel::{Channel, ChannelSpec, ChannelStats};
use crate::env::{Charges, Deploy, Env, EnvConfig};
use crate::eval::{EpisodeResult, run_episode};
use crate::policy::{GreedyPolicy, LawnMowerPolicy, ModelPolicy, SimPolicy};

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

/// One boat's line of the report.
#[derive(Debug, Clone, Serialize)]
pub struct BoatReport {
    pub id: usize,
    pub reward: f32,
    pub died_at: Option<u32>,
    pub frames_sent: u32,
    pub bytes_sent: u64,
    pub airtime_s: f64,
    /// Time on air over the mission's duration.
    pub duty_cycle: f64,
    pub frames_accepted: u32,
    pub rejected_bad_mic: u32,
    pub rejected_replayed: u32,
    pub rejected_stale: u32,
    pub rejected_other: u32,
    pub decisions: u32,
    pub network_decisions: u32,
    pub fallback_decisions: u32,
    pub decisions_with_silent_peers: u32,
    pub careful_decisions: u32,
    /// Cells whose visit state a peer's VisitDigest raised.
    pub digest_cells_raised: u32,
    /// The model was refused at load: why (the boat patrolled on its fallback).
    pub model_refused: Option<String>,
}

/// A mission, summarised.
#[derive(Debug, Clone, Serialize)]
pub struct MissionReport {
    pub runner: String,
    pub policy: String,
    pub channel: String,
    pub agents: usize,
    pub steps: u32,
    pub seed: u64,
    pub batteries: bool,
    /// R of eq. (7): rewards summed over boats and steps.
    pub reward: f32,
    pub mu: f32,
    pub collisions: u32,
    /// Collisions where a colliding boat's view differed from the truth
    /// (and no move failed).
    pub collisions_stale_view: u32,
    /// Collisions where a colliding boat's move failed into a random one.
    pub collisions_movement_failure: u32,
    pub collisions_other: u32,
    pub illegal: u32,
    pub failures: u32,
    /// Mean number of boats per decision whose believed cell or life
    /// differed from the truth.
    pub view_divergence: f64,
    /// The same, summed over the live boats' views at the last step.
    pub divergence_last_step: usize,
    pub boats: Vec<BoatReport>,
    pub channel_stats: ChannelStats,
    /// Cells of each boat, from deploy to the end.
    pub trajectories: Vec<Vec<Cell>>,
    /// Log lines of the agents (`boat i step k: …`).
    pub log: Vec<String>,
    /// Final idleness W and visit count per cell (row-major), for the maps.
    #[serde(skip)]
    pub final_idleness: Vec<u32>,
    #[serde(skip)]
    pub final_visits: Vec<u8>,
}

/// A boat as the simulator presents it to its agent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SimVessel {
    pub(crate) cell: Cell,
    pub(crate) charge: Option<Charge>,
    pub(crate) commanded: Option<Cell>,
}

impl Vessel for SimVessel {
    fn position(&mut self) -> Option<Cell> {
        Some(self.cell)
    }
    fn charge(&mut self) -> Option<Charge> {
        self.charge
    }
    fn command(&mut self, waypoint: Cell) {
        self.commanded = Some(waypoint);
    }
}

/// One boat's radio: its end of the shared channel.
struct SimRadio<'a> {
    channel: &'a mut Channel,
    me: usize,
}

impl Radio for SimRadio<'_> {
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) {
        self.channel.transmit(self.me, now_ms, frame);
    }
    fn receive(&mut self, now_ms: u64, buf: &mut [u8; MAX_FRAME_LEN]) -> Option<usize> {
        let bytes = self.channel.receive(self.me, now_ms)?;
        let n = bytes.len().min(MAX_FRAME_LEN);
        buf[..n].copy_from_slice(&bytes[..n]);
        Some(n)
    }
}

fn charge_of(env: &Env, boat: usize) -> Option<Charge> {
    let b = env.boats()[boat];
    let full = env.config().full_battery_moves.max(1);
    b.battery.map(|left| Charge {
        percent: (left * 100 / full).min(100) as u8,
        steps_left: if b.dead { 0 } else { left },
    })
}

type SimAgent = Agent<TractPolicy, Vec<f32>, Arc<Map>>;

/// The pilot of one boat: the model if it loads and fits, else the fallback.
fn pilot_for(spec: &MissionSpec, map: &Map) -> (Pilot<TractPolicy>, [u8; 4], Option<String>) {
    match &spec.policy {
        PolicySpec::Baseline(kind) => (Pilot::fallback_only(*kind), [0; 4], None),
        PolicySpec::Model(path) => {
            let expect = Expectations {
                map,
                agents: spec.agents,
            };
            let (pilot, error) = onboard::pilot::load(path, expect, spec.fallback);
            let fingerprint = onboard::model::short_fingerprint(path);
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
            Box::new(ModelPolicy::load(path, &env).map_err(|e| format!("{}: {e}", path.display()))?)
        }
        PolicySpec::Baseline(FallbackKind::Greedy) => Box::new(GreedyPolicy),
        PolicySpec::Baseline(FallbackKind::LawnMower) => Box::<LawnMowerPolicy>::default(),
    };
    Ok(run_episode(&mut env, policy.as_mut(), 0, spec.seed))
}

/// The boats of a mission, however they run.
pub(crate) trait Fleet {
    /// Polls boat `i` at `now_ms` (its radio is `channel`, its sensors and
    /// helm `vessel`); returns when to poll it next.
    fn poll(
        &mut self,
        i: usize,
        now_ms: u64,
        channel: &mut Channel,
        vessel: &mut SimVessel,
        log: &mut Vec<String>,
    ) -> Result<Option<u64>, String>;
    /// Boat `i`'s last joint decision and the fleet as it saw it then.
    fn last_decision(&self, i: usize) -> (Vec<Move>, Vec<BoatMark>);
    fn stats(&self, i: usize) -> Stats;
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
            log.push(format!("boat {i} at {now_ms} ms: {e:?}"));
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
    let launch: heapless::Vec<Cell, { onboard::capacity::MAX_BOATS }> =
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

/// The mission loop shared by every runner: simulated time, the channel,
/// the ground truth stepping the boats' commands at each step's end.
pub(crate) fn drive(
    mut env: Env,
    spec: &MissionSpec,
    fleet: &mut dyn Fleet,
    runner: &str,
    refused: Vec<Option<String>>,
) -> Result<MissionReport, String> {
    let n = spec.agents;
    let timing = spec.timing;
    let mut channel = Channel::new(
        spec.channel.clone(),
        n,
        spec.seed,
        timing.t0_ms,
        timing.step_ms,
    );
    let mut vessels: Vec<SimVessel> = (0..n)
        .map(|i| SimVessel {
            cell: env.boats()[i].cell,
            charge: charge_of(&env, i),
            commanded: None,
        })
        .collect();
    let mut next: Vec<Option<u64>> = vec![Some(timing.t0_ms); n];
    let mut report = Recorder::new(&env, n);
    for (i, r) in refused.iter().enumerate() {
        if let Some(e) = r {
            report.log.push(format!(
                "boat {i}: model refused, patrolling on {}: {e}",
                spec.fallback.name()
            ));
        }
    }
    let bar = if spec.progress {
        indicatif::ProgressBar::new(u64::from(spec.steps))
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} step {pos}/{len} {bar:30} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("{runner}, {n} boats, {}", spec.channel));
    for k in 0..spec.steps {
        let step_end = timing.t0_ms + u64::from(k + 1) * timing.step_ms;
        bar.set_position(u64::from(k));
        bar.set_message(format!(
            "R {:.2}",
            report.reward_per_boat.iter().sum::<f32>()
        ));
        for (i, v) in vessels.iter_mut().enumerate() {
            v.cell = env.boats()[i].cell;
            v.charge = charge_of(&env, i);
            v.commanded = None;
        }
        let cells: Vec<Cell> = env.boats().iter().map(|b| b.cell).collect();
        channel.set_positions(&cells);
        // Simulated time: always the earliest due boat (ties by id).
        while let Some((i, now)) = next
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (i, t)))
            .filter(|&(_, t)| t < step_end)
            .min_by_key(|&(i, t)| (t, i))
        {
            next[i] = fleet.poll(i, now, &mut channel, &mut vessels[i], &mut report.log)?;
        }
        let moves: Vec<Move> = (0..n)
            .map(|i| {
                vessels[i]
                    .commanded
                    .and_then(|to| Move::between(env.boats()[i].cell, to))
                    .unwrap_or(Move::Stay)
            })
            .collect();
        let decisions: Vec<(Vec<Move>, Vec<BoatMark>)> =
            (0..n).map(|i| fleet.last_decision(i)).collect();
        let truth = env.marks();
        let diverged: Vec<usize> = decisions
            .iter()
            .map(|(_, marks)| {
                marks
                    .iter()
                    .zip(&truth)
                    .filter(|(m, t)| m.dead != t.dead || (!t.dead && m.cell != t.cell))
                    .count()
            })
            .collect();
        let plans: Vec<Vec<Move>> = decisions.into_iter().map(|(p, _)| p).collect();
        report.step(&mut env, &moves, &plans, &diverged)?;
    }
    bar.finish_and_clear();
    let stats: Vec<Stats> = (0..n).map(|i| fleet.stats(i)).collect();
    Ok(report.finish(&env, spec, runner, &stats, &refused, channel.stats))
}

/// Accumulates the ground truth's side of a mission report.
struct Recorder {
    n: usize,
    reward_per_boat: Vec<f32>,
    collisions: [u32; 4],
    illegal: u32,
    failures: u32,
    died_at: Vec<Option<u32>>,
    divergence_sum: f64,
    last_divergence: usize,
    decisions: u64,
    trajectories: Vec<Vec<Cell>>,
    log: Vec<String>,
}

impl Recorder {
    fn new(env: &Env, n: usize) -> Recorder {
        Recorder {
            n,
            reward_per_boat: vec![0.0; n],
            collisions: [0; 4],
            illegal: 0,
            failures: 0,
            died_at: vec![None; n],
            divergence_sum: 0.0,
            last_divergence: 0,
            decisions: 0,
            trajectories: env.boats().iter().map(|b| vec![b.cell]).collect(),
            log: Vec::new(),
        }
    }

    fn step(
        &mut self,
        env: &mut Env,
        moves: &[Move],
        plans: &[Vec<Move>],
        diverged: &[usize],
    ) -> Result<(), String> {
        let t = env.t();
        let alive: Vec<bool> = env.boats().iter().map(|b| !b.dead).collect();
        self.last_divergence = diverged
            .iter()
            .zip(&alive)
            .filter(|(_, a)| **a)
            .map(|(d, _)| d)
            .sum();
        for (i, &d) in diverged.iter().enumerate() {
            if alive[i] {
                self.divergence_sum += d as f64;
                self.decisions += 1;
            }
        }
        let out = env.step(moves).map_err(|e| e.to_string())?;
        let colliding: Vec<usize> = (0..self.n)
            .filter(|&i| out.events[i].collision.is_some())
            .collect();
        let failed = colliding.iter().any(|&i| out.events[i].failed);
        // A view that differed from the truth, or a plan for the colliding
        // boats that differed from what they actually commanded.
        let stale = colliding.iter().any(|&i| {
            diverged[i] > 0
                || colliding
                    .iter()
                    .any(|&j| plans[i].get(j).is_some_and(|&m| m != moves[j]))
        });
        for _ in &colliding {
            self.collisions[0] += 1;
            if failed {
                self.collisions[2] += 1;
            } else if stale {
                self.collisions[1] += 1;
            } else {
                self.collisions[3] += 1;
            }
        }
        for i in 0..self.n {
            self.reward_per_boat[i] += out.rewards[i];
            self.illegal += u32::from(out.events[i].illegal);
            self.failures += u32::from(out.events[i].failed);
            if out.events[i].died {
                self.died_at[i] = Some(t + 1);
            }
            self.trajectories[i].push(env.boats()[i].cell);
        }
        Ok(())
    }

    fn finish(
        self,
        env: &Env,
        spec: &MissionSpec,
        runner: &str,
        stats: &[Stats],
        refused: &[Option<String>],
        channel: ChannelStats,
    ) -> MissionReport {
        let duration_s = spec.timing.step_ms as f64 * f64::from(spec.steps) / 1000.0;
        let boats = (0..self.n)
            .map(|i| {
                let s = stats.get(i).copied().unwrap_or_default();
                let airtime_s = channel.airtime_ms.get(i).copied().unwrap_or(0.0) / 1000.0;
                BoatReport {
                    id: i,
                    reward: self.reward_per_boat[i],
                    died_at: self.died_at[i],
                    frames_sent: s.frames_sent,
                    bytes_sent: u64::from(s.bytes_sent),
                    airtime_s,
                    duty_cycle: airtime_s / duration_s,
                    frames_accepted: s.frames_accepted,
                    rejected_bad_mic: s.rejected.bad_mic,
                    rejected_replayed: s.rejected.replayed,
                    rejected_stale: s.rejected.stale,
                    rejected_other: s.rejected.total()
                        - s.rejected.bad_mic
                        - s.rejected.replayed
                        - s.rejected.stale,
                    decisions: s.decisions,
                    network_decisions: s.network_decisions,
                    fallback_decisions: s.fallback_decisions,
                    decisions_with_silent_peers: s.decisions_with_silent_peers,
                    careful_decisions: s.careful_decisions,
                    digest_cells_raised: s.digest_cells_raised,
                    model_refused: refused.get(i).cloned().flatten(),
                }
            })
            .collect();
        MissionReport {
            runner: runner.into(),
            policy: spec.policy.name(),
            channel: spec.channel.to_string(),
            agents: self.n,
            steps: spec.steps,
            seed: spec.seed,
            batteries: spec.batteries,
            // Summed per boat first, as `eval` does (the same float result).
            reward: self.reward_per_boat.iter().sum(),
            mu: mean_weighted_idleness(env.map(), env.visits(), env.t()),
            collisions: self.collisions[0],
            collisions_stale_view: self.collisions[1],
            collisions_movement_failure: self.collisions[2],
            collisions_other: self.collisions[3],
            illegal: self.illegal,
            failures: self.failures,
            divergence_last_step: self.last_divergence,
            view_divergence: if self.decisions == 0 {
                0.0
            } else {
                self.divergence_sum / self.decisions as f64
            },
            boats,
            channel_stats: channel,
            trajectories: self.trajectories,
            log: self.log,
            final_idleness: (0..env.map().len())
                .map(|i| env.visits().idleness(i, env.t()))
                .collect(),
            final_visits: (0..env.map().len())
                .map(|i| env.visits().visits(i))
                .collect(),
        }
    }
}
