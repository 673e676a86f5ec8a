//! What a mission reports: the ground truth's side ([`Recorder`], while it
//! runs), each boat's line with its agent's own counters, and the summary
//! the command line prints.

use std::fmt::Write as _;

use onboard::no_heap::agent::Stats;
use onboard::no_heap::world::reward::mean_weighted_idleness;
use onboard::protocol::{Cell, Move};
use serde::Serialize;

use super::MissionSpec;
use crate::channel::ChannelStats;
use crate::env::Env;

/// One boat's line of the report: the ground truth's side, and the
/// agent's own counters as it kept them.
#[derive(Debug, Clone, Serialize)]
pub struct BoatReport {
    pub id: usize,
    pub reward: f32,
    pub died_at: Option<u32>,
    pub airtime_s: f64,
    /// Time on air over the mission's duration.
    pub duty_cycle: f64,
    /// What the boat's agent counted (frames, rejections, decisions).
    pub stats: Stats,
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

impl<'a> From<&'a MissionReport> for shore::plot::Maps<'a> {
    fn from(r: &'a MissionReport) -> Self {
        shore::plot::Maps {
            trajectories: &r.trajectories,
            final_idleness: &r.final_idleness,
            final_visits: &r.final_visits,
        }
    }
}

impl MissionReport {
    /// The summary `firmware_sim mission` prints: the mission, reward, μ,
    /// collisions by cause, the channel, and one line per boat.
    pub fn summary(&self) -> String {
        let mut out = String::new();
        let r = self;
        let _ = writeln!(
            out,
            "mission: {} boats, {} steps, policy {}, channel {}, seed {}, batteries {}",
            r.agents,
            r.steps,
            r.policy,
            r.channel,
            r.seed,
            if r.batteries { "on" } else { "off" }
        );
        let _ = writeln!(
            out,
            "reward R {:.2}   mu {:.2}   collisions {} (stale view {}, movement failure {}, other {})   illegal moves {}",
            r.reward,
            r.mu,
            r.collisions,
            r.collisions_stale_view,
            r.collisions_movement_failure,
            r.collisions_other,
            r.illegal
        );
        let _ = writeln!(
            out,
            "view divergence {:.3} boats/decision   channel: delivered {}, lost {}, collided {}, corrupted {}, forged {} + replays {} injected",
            r.view_divergence,
            r.channel_stats.delivered,
            r.channel_stats.lost,
            r.channel_stats.collided,
            r.channel_stats.corrupted,
            r.channel_stats.forged_injected,
            r.channel_stats.replays_injected
        );
        let _ = writeln!(
            out,
            "boat  reward  died  frames  bytes  airtime_s  duty_%   accepted  bad_mic  replayed  stale  other  network  fallback  planner  careful"
        );
        for b in &r.boats {
            let s = &b.stats;
            let _ = writeln!(
                out,
                "{:>4}  {:>6.2}  {:>4}  {:>6}  {:>5}  {:>9.2}  {:>6.3}  {:>8}  {:>7}  {:>8}  {:>5}  {:>5}  {:>7}  {:>8}  {:>7}  {:>7}",
                b.id,
                b.reward,
                b.died_at.map_or("-".to_string(), |d| d.to_string()),
                s.frames_sent,
                s.bytes_sent,
                b.airtime_s,
                100.0 * b.duty_cycle,
                s.frames_accepted,
                s.rejected.bad_mic,
                s.rejected.replayed,
                s.rejected.stale,
                s.rejected.other(),
                s.network_decisions,
                s.fallback_decisions,
                s.planner_decisions,
                s.careful_decisions
            );
            if let Some(e) = &b.model_refused {
                let _ = writeln!(out, "      model refused: {e}");
            }
        }
        out
    }
}

/// Accumulates the ground truth's side of a mission report.
pub(super) struct Recorder {
    n: usize,
    pub(super) reward_per_boat: Vec<f32>,
    collisions: [u32; 4],
    illegal: u32,
    failures: u32,
    died_at: Vec<Option<u32>>,
    divergence_sum: f64,
    last_divergence: usize,
    decisions: u64,
    trajectories: Vec<Vec<Cell>>,
    pub(super) log: Vec<String>,
}

impl Recorder {
    pub(super) fn new(env: &Env, n: usize) -> Recorder {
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

    pub(super) fn step(
        &mut self,
        env: &mut Env,
        moves: &[Move],
        plans: &[Vec<Move>],
        diverged: &[usize],
    ) -> Result<(), crate::env::ConfigError> {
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
        let out = env.step(moves)?;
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

    pub(super) fn finish(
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
                    airtime_s,
                    duty_cycle: airtime_s / duration_s,
                    stats: s,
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

impl MissionReport {
    /// Writes `mission.json`, the idleness and visit maps and `index.html`
    /// into `dir`, titled with the map's name `map_name`.
    pub fn write_folder(
        &self,
        dir: &std::path::Path,
        map_name: &str,
        map: &onboard::no_heap::world::Map,
    ) -> Result<Vec<std::path::PathBuf>, shore::ShoreError> {
        let json =
            serde_json::to_string_pretty(self).map_err(|source| shore::ShoreError::Json {
                what: "mission.json",
                source,
            })?;
        let caption = shore::plot::Caption {
            map: map_name.to_string(),
            policy: self.policy.clone(),
            seed: Some(self.seed),
            died_at: self.boats.iter().map(|b| b.died_at).collect(),
        };
        let title = self.title(map_name);
        let summary = self.summary();
        shore::plot::write_folder(
            dir,
            Some(("mission.json", &json)),
            map,
            &caption,
            self.steps,
            self.into(),
            (&title, &summary),
        )
    }

    /// The title of the mission's `index.html`.
    fn title(&self, map_name: &str) -> String {
        format!(
            "Mission on {map_name}: {} boats, {}, seed {}",
            self.agents, self.policy, self.seed
        )
    }

    /// [`MissionReport::write_folder`], and the boats' samples at the dock:
    /// each boat's store in `stores` synced into `samples.db`, then
    /// `samples.csv`, `samples.geojson` and each parameter's map
    /// (`map_P.svg`, `map_P_sd.svg`) beside the mission's pictures, all in
    /// `index.html`.
    pub fn write_folder_with_samples(
        &self,
        dir: &std::path::Path,
        map_name: &str,
        map: &onboard::no_heap::world::Map,
        stores: &std::path::Path,
    ) -> Result<Vec<std::path::PathBuf>, shore::ShoreError> {
        use shore::samples::SampleDb;
        let mut written = self.write_folder(dir, map_name, map)?;
        let mut db = shore::samples::SqliteDb::open(&dir.join("samples.db"))?;
        let mut lines = String::from("\nSamples, synced from the boats' stores at the dock:\n");
        for i in 0..self.agents {
            let path = stores.join(super::store_name(i));
            if !path.is_file() {
                continue;
            }
            let got = shore::samples::import_store(&mut db, &path)?;
            lines += &format!("  boat {i}: {} samples, {} new\n", got.samples, got.new);
        }
        let all = db.all()?;
        let stations = all
            .iter()
            .filter(|s| s.kind == onboard::no_heap::water::sample::SampleKind::Station)
            .count();
        lines += &format!(
            "  {} samples ({stations} station, {} en route): samples.csv, samples.geojson; each parameter's map below\n",
            all.len(),
            all.len() - stations
        );
        written.extend(shore::exports::write(dir, &all)?);
        let maps = shore::survey::write_all(dir, map, map_name, None, &all)?;
        let mut pictures: Vec<std::path::PathBuf> = written
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "svg"))
            .cloned()
            .collect();
        pictures.extend(
            maps.iter()
                .filter(|p| p.extension().is_some_and(|e| e == "svg"))
                .cloned(),
        );
        written.extend(maps);
        shore::plot::write_index(
            dir,
            &self.title(map_name),
            &(self.summary() + &lines),
            &pictures,
        )
        .map_err(shore::ShoreError::io(dir))?;
        Ok(written)
    }
}
