//! The boat, assembled from its `boat.toml`: the one place a boat is put
//! together, whoever runs it — `onboard run` on a Raspberry Pi, a
//! simulator's in-process mission, a simulator's mission of boat
//! processes. [`assemble`] turns a validated [`BoatConfig`] and its map
//! into a [`Boat`] (the agent with its pilot, its epoch and its journal);
//! [`Boat::poll`] is one turn of the boat's loop, which
//! [`drive`](crate::boat::drive::drive) runs on a clock.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use log::{Level, error, info, warn};
use mavlink::dialects::ardupilotmega::MavSeverity;
use protocol::{Cell, RadioHealth};

use crate::boat::BoatAgent;
use crate::boat::autopilot::operator::StepValues;
use crate::boat::autopilot::{AutopilotState, MavlinkVessel};
use crate::boat::config::BoatConfig;
use crate::boat::epoch;
use crate::boat::error::BoatError;
use crate::boat::event_log::{FORMAT, Start};
use crate::boat::journal::{Journal, peers_heard};
use crate::boat::model::{Expectations, TractPolicy};
pub use crate::boat::ports::{BoatRadio, BoatVessel};
use crate::boat::sampling::{Probes, Sampler, Where};
use crate::no_heap::agent::{Agent, AgentConfig, Stats, Timing};
use crate::no_heap::pilot::Pilot;
use crate::no_heap::world::Map;
use crate::no_heap::world::geo::GeoFrame;

/// The models a process has loaded, by file: a simulator's fleet loads
/// its model once, a boat its own. Each entry is the pilot as loaded (the
/// network, or the fallback and why the network was refused) and the
/// file's short fingerprint.
#[derive(Default)]
pub struct Models {
    loaded: Vec<Loaded>,
}

struct Loaded {
    path: PathBuf,
    agents: usize,
    mission_steps: u32,
    fallback: crate::no_heap::pilot::FallbackKind,
    map_fingerprint: [u8; 4],
    pilot: Pilot<TractPolicy>,
    refused: Option<String>,
    fingerprint: [u8; 4],
}

impl Models {
    fn pilot(
        &mut self,
        cfg: &BoatConfig,
        map: &Map,
    ) -> (Pilot<TractPolicy>, [u8; 4], Option<String>) {
        let Some(path) = &cfg.model else {
            return (Pilot::fallback_only(cfg.fallback), [0; 4], None);
        };
        let agents = usize::from(cfg.fleet_size);
        let found = self.loaded.iter().find(|l| {
            l.path == *path
                && l.agents == agents
                && l.mission_steps == cfg.mission_steps
                && l.fallback == cfg.fallback
                && l.map_fingerprint == map.short_fingerprint()
        });
        let entry = match found {
            Some(l) => l,
            None => {
                let expect = Expectations {
                    map,
                    agents,
                    mission_steps: cfg.mission_steps,
                };
                let (pilot, error) = crate::boat::model::load_pilot(path, expect, cfg.fallback);
                self.loaded.push(Loaded {
                    path: path.clone(),
                    agents,
                    mission_steps: cfg.mission_steps,
                    fallback: cfg.fallback,
                    map_fingerprint: map.short_fingerprint(),
                    pilot,
                    refused: error.map(|e| e.to_string()),
                    fingerprint: crate::boat::model::short_fingerprint(path),
                });
                // Just pushed.
                &self.loaded[self.loaded.len() - 1]
            }
        };
        (
            entry.pilot.clone(),
            entry.fingerprint,
            entry.refused.clone(),
        )
    }
}

/// What a simulator watches of a boat after each poll: the poll's time,
/// the agent, and the events' sentences of that poll (the autopilot's, then the agent's). A deployed
/// boat has no tap.
pub type Tap = Box<dyn FnMut(u64, &BoatAgent, &[String])>;

/// One boat: its agent, its journal, and the boat's own rules around the
/// agent (joining a mission under way, the radio said dead aloud, the
/// step's values for the ground station).
pub struct Boat {
    agent: BoatAgent,
    journal: Journal,
    id: u8,
    epoch: u16,
    timing: Timing,
    join: bool,
    planner_wall_ms: Option<u64>,
    model_refused: Option<String>,
    /// Whether the first poll has run (the join and the refusal's notice).
    started: bool,
    /// The step of the last once-a-step line, and the counters then.
    logged_step: u64,
    last: Stats,
    tap: Option<Tap>,
    sampler: Option<Sampler>,
}

impl std::fmt::Debug for Boat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Boat")
            .field("id", &self.id)
            .field("epoch", &self.epoch)
            .field("agent", &self.agent)
            .finish_non_exhaustive()
    }
}

/// This boot's epoch: durable in `epoch_file` before the first frame
/// (`crate::boat::epoch`), or the configured one without a file.
fn boot_epoch(cfg: &BoatConfig) -> Result<u16, BoatError> {
    let id = cfg.boat_id;
    let Some(path) = &cfg.epoch_file else {
        return Ok(cfg.epoch);
    };
    let boot = epoch::boot(&mut epoch::Disk, path, cfg.epoch)?;
    if boot.lost {
        error!(
            "boat {id}: EPOCH FILE {} UNREADABLE (both copies): starting at the configured epoch {}; if this boat booted with a higher one, peers drop its frames until it passes it: raise `epoch` in boat.toml",
            path.display(),
            boot.epoch
        );
    } else if boot.skipped {
        warn!(
            "boat {id}: one copy of the epoch file {} was missing or unreadable: epoch {} (one skipped, to be safe)",
            path.display(),
            boot.epoch
        );
    }
    Ok(boot.epoch)
}

/// The map folder `cfg` names, loaded, and where it lies on Earth (its
/// `map.toml`'s `[geo]` or `boat.toml`'s; both present must agree).
pub fn load_map(cfg: &BoatConfig) -> Result<(Arc<Map>, Option<GeoFrame>), BoatError> {
    let file = crate::boat::map_file::load(&cfg.map)?;
    let geo = crate::boat::config::geo_frame(cfg, file.geo, f64::from(file.map.cell_size_m()))?;
    Ok((Arc::from(file.map), geo))
}

/// The autopilot of `cfg`'s `[autopilot]` over MAVLink, if it has one: its
/// connection opened, on the map laid on Earth by `geo` (which it needs:
/// the autopilot speaks latitude and longitude).
pub fn open_autopilot(
    cfg: &BoatConfig,
    map: &Map,
    geo: Option<GeoFrame>,
) -> Result<Option<MavlinkVessel>, BoatError> {
    let Some(link) = &cfg.autopilot else {
        return Ok(None);
    };
    let frame = geo.ok_or_else(|| BoatError::Missing {
        key: "geo",
        expected: "the autopilot speaks latitude/longitude; put the map on Earth with [geo] origin = [lat, lon] in boat.toml or map.toml".into(),
    })?;
    let state = AutopilotState::new(link.settings, frame, map.rows(), map.cols());
    Ok(Some(MavlinkVessel::connect(&link.endpoint, state)?))
}

/// The system clock, ms since the Unix epoch.
pub(crate) fn wall_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// The boat `cfg` describes, on `map` (the map folder `cfg.map` names,
/// loaded): its pilot (the model from `models`, or the fallback and why;
/// the fleet planner when configured), this boot's epoch (durable first),
/// its agent and its journal (the event log opened, its start written).
pub fn assemble(cfg: &BoatConfig, map: Arc<Map>, models: &mut Models) -> Result<Boat, BoatError> {
    let id = cfg.boat_id;
    let (pilot, fingerprint, refused) = models.pilot(cfg, &map);
    match (&cfg.model, &refused) {
        (Some(_), Some(e)) => error!(
            "boat {id}: MODEL REFUSED, patrolling on the {} fallback: {e}",
            cfg.fallback.name()
        ),
        (None, _) => warn!(
            "boat {id}: no model configured, patrolling on the {} fallback",
            cfg.fallback.name()
        ),
        _ => {}
    }
    let pilot = match cfg.planner {
        Some(p) => {
            info!(
                "boat {id}: the fleet planner decides ({} iterations, {} steps ahead, capped at {} ms)",
                p.config.iterations, p.config.horizon, p.wall_ms
            );
            pilot.with_planner(p.config, p.seed)
        }
        None => pilot,
    };
    let epoch = boot_epoch(cfg)?;
    let scratch = vec![0.0f32; pilot.scratch_len(&map)];
    let agent_config = AgentConfig {
        me: id,
        fleet_size: cfg.fleet_size,
        fleet_id: cfg.fleet_id,
        key: cfg.key.clone(),
        epoch,
        timing: cfg.timing,
        mission_steps: cfg.mission_steps,
        view: cfg.view,
        model_fingerprint: fingerprint,
        launch: if cfg.join {
            heapless::Vec::new()
        } else {
            cfg.launch.clone()
        },
    };
    let agent = Agent::new(agent_config, map.clone(), pilot, scratch, cfg.mission_steps)
        .map_err(|source| BoatError::Agent { boat: id, source })?;
    let start = Start {
        wall_ms: wall_ms(),
        format: FORMAT,
        version: env!("CARGO_PKG_VERSION").into(),
        boat: id,
        fleet_size: cfg.fleet_size,
        mission_steps: cfg.mission_steps,
        t0_ms: cfg.timing.t0_ms,
        step_ms: cfg.timing.step_ms,
        epoch,
        map_rows: u8::try_from(map.rows()).unwrap_or(u8::MAX),
        map_cols: u8::try_from(map.cols()).unwrap_or(u8::MAX),
        cell_size_m: map.cell_size_m(),
        map_fingerprint: hex::encode(map.short_fingerprint()),
        model: cfg.model.as_ref().map(|_| hex::encode(fingerprint)),
        fallback: cfg.fallback.name().into(),
        planner: cfg.planner.is_some(),
        join: cfg.join,
    };
    let journal = Journal::open(map, cfg.event_log.as_deref(), start)?;
    let sampler = match &cfg.samples {
        Some(setup) => {
            let (sampler, notes) = Sampler::open(setup, id, epoch)?;
            for n in notes {
                journal.say(Level::Info, format_args!("{n}"));
            }
            Some(sampler)
        }
        None => None,
    };
    Ok(Boat {
        agent,
        journal,
        id,
        epoch,
        timing: cfg.timing,
        join: cfg.join,
        planner_wall_ms: cfg.planner.map(|p| p.wall_ms),
        model_refused: refused.filter(|_| cfg.model.is_some()),
        started: false,
        logged_step: 0,
        last: Stats::default(),
        tap: None,
        sampler,
    })
}

impl Boat {
    pub fn id(&self) -> u8 {
        self.id
    }

    /// This boot's epoch.
    pub fn epoch(&self) -> u16 {
        self.epoch
    }

    pub fn agent(&self) -> &BoatAgent {
        &self.agent
    }

    /// Why the configured model was refused (the boat patrols on its
    /// fallback), if it was.
    pub fn model_refused(&self) -> Option<&str> {
        self.model_refused.as_deref()
    }

    /// The planner's wall-clock cap per decision, ms (no planner: none).
    pub fn planner_wall_ms(&self) -> Option<u64> {
        self.planner_wall_ms
    }

    /// Fits the probes the sampler reads (`[samples]` must be configured:
    /// without it the probes are not read, and `false` says so).
    pub fn set_probes(&mut self, probes: Box<dyn Probes>) -> bool {
        match self.sampler.as_mut() {
            Some(s) => {
                s.set_probes(probes);
                true
            }
            None => false,
        }
    }

    /// The sampler, when `[samples]` is configured.
    pub fn sampler(&self) -> Option<&Sampler> {
        self.sampler.as_ref()
    }

    /// Watches every poll (a simulator's hook; see [`Tap`]).
    pub fn set_tap(&mut self, tap: Tap) {
        self.tap = Some(tap);
    }

    fn step_of(&self, now_ms: u64) -> u64 {
        now_ms.saturating_sub(self.timing.t0_ms) / self.timing.step_ms.max(1)
    }

    /// One turn of the boat's loop at `now_ms`: the vessel serviced, the
    /// agent polled (a decision stops searching when `out_of_time` says
    /// so), the journal written, and once a step the radio's health said
    /// and the step's values told to the ground station. Returns when to
    /// poll next (`None`: the mission is over for this boat).
    pub fn poll(
        &mut self,
        now_ms: u64,
        radio: &mut impl BoatRadio,
        vessel: &mut impl BoatVessel,
        out_of_time: &mut dyn FnMut() -> bool,
    ) -> Option<u64> {
        if !self.started {
            self.start(now_ms, vessel);
        }
        vessel.service(now_ms);
        let next = self.agent.poll_timed(now_ms, radio, vessel, out_of_time);
        let events = self
            .journal
            .after_poll(now_ms, &mut self.agent, vessel.autopilot());
        let step = u32::try_from(self.step_of(now_ms)).unwrap_or(u32::MAX);
        if let Some(sampler) = self.sampler.as_mut() {
            let here = Where {
                cell: vessel.position(),
                position: vessel.fix(now_ms),
            };
            for note in sampler.poll(now_ms, step, self.agent.waypoint(), here) {
                self.journal.say(Level::Error, format_args!("{note}"));
            }
            // Each station sample's good values to the ground station.
            if let Some(sample) = sampler.take_station()
                && let Some(v) = vessel.autopilot()
            {
                for (p, m) in sample.reading.iter() {
                    if let Some(value) = m.ok() {
                        v.state.tell_float(p.name(), value);
                    }
                }
            }
        }
        if self.step_of(now_ms) != self.logged_step {
            self.once_a_step(now_ms, radio, vessel);
        }
        if let Some(tap) = self.tap.as_mut() {
            tap(now_ms, &self.agent, &events);
        }
        next
    }

    /// The first poll: a boat that boots into a mission under way (told
    /// to join, or past the first step) joins at `now_ms`; a refused model
    /// is said to the operator.
    fn start(&mut self, now_ms: u64, vessel: &mut impl BoatVessel) {
        self.started = true;
        let t = self.timing;
        if self.join || now_ms > t.t0_ms.saturating_add(t.step_ms) {
            info!(
                "boat {}: joining the mission under way at {now_ms} ms",
                self.id
            );
            self.agent.join_at(now_ms);
        }
        self.logged_step = self.step_of(now_ms);
        if self.sampler.as_ref().is_some_and(|s| !s.has_probes()) {
            warn!(
                "boat {}: [samples] is configured but no probes are fitted ([probes]): no samples will be taken",
                self.id
            );
        }
        if self.model_refused.is_some()
            && let Some(v) = vessel.autopilot()
        {
            let text = format!(
                "LP{} MODEL REFUSED: {} fallback",
                self.id,
                self.agent.fallback_kind().name()
            );
            v.state.say(now_ms, MavSeverity::MAV_SEVERITY_ERROR, &text);
        }
    }

    /// Once a step: a radio that sent nothing in the last step (the
    /// agent's own rule, the one its Reports carry) said aloud, the
    /// step's values told to the ground station, the counters logged.
    fn once_a_step(&mut self, now_ms: u64, radio: &impl BoatRadio, vessel: &mut impl BoatVessel) {
        let id = self.id;
        let logged = self.logged_step;
        let s = *self.agent.stats();
        let last = self.last;
        let failed = s.transmit_errors.wrapping_sub(last.transmit_errors);
        if self.agent.radio_health() == RadioHealth::Failing {
            error!(
                "boat {id}: RADIO NOT TRANSMITTING: no frame went out in step {logged}, {failed} refused or failed"
            );
            if let Some(v) = vessel.autopilot() {
                let text = format!("LP{id} radio not transmitting");
                v.state.say(now_ms, MavSeverity::MAV_SEVERITY_ERROR, &text);
            }
        }
        let step = u32::try_from(logged).unwrap_or(u32::MAX);
        if let Some(v) = vessel.autopilot() {
            let values = StepValues {
                step,
                peers_heard: peers_heard(&self.agent, id, step),
                source: s.source_since(&last),
            };
            for (name, value) in values.named() {
                v.state.tell(name, value);
            }
        }
        // A radio that keeps no counters of its own (UDP, the simulator's
        // hub) says nothing of them.
        let counters = radio.counters();
        let counters = if counters.is_empty() {
            String::new()
        } else {
            format!("radio {counters}; ")
        };
        self.journal.say(
            Level::Info,
            format_args!(
                "step {logged}: {counters}agent sent {} frames, {failed} transmit errors, {} receive errors, accepted {} frames",
                s.frames_sent.wrapping_sub(last.frames_sent),
                s.receive_errors.wrapping_sub(last.receive_errors),
                s.frames_accepted.wrapping_sub(last.frames_accepted),
            ),
        );
        self.logged_step = self.step_of(now_ms);
        self.last = s;
    }

    /// The mission is over for this boat at `now_ms`: where it ended (the
    /// autopilot's last position, else the vessel's), the last waypoint
    /// the autopilot was sent, and the end record.
    pub fn end(&mut self, now_ms: u64, vessel: &mut impl BoatVessel) {
        let (cell, last_sent, autopilot): (Option<Cell>, _, bool) = match vessel.autopilot() {
            Some(v) => {
                // The autopilot's last report may still be unread.
                v.service(now_ms);
                (v.state.position(now_ms), v.state.last_sent(), true)
            }
            None => (vessel.position(), None, false),
        };
        let stats = *self.agent.stats();
        if let Some(s) = &self.sampler {
            let c = s.counts();
            self.journal.say(
                Level::Info,
                format_args!(
                    "samples: {} station and {} en route stored in {} ({} station samples not yet acknowledged); {} refused by the store, {} readings skipped without a fix",
                    c.station,
                    c.en_route,
                    s.store().path().display(),
                    s.store().unacknowledged().count(),
                    c.refused,
                    c.no_fix
                ),
            );
        }
        self.journal.end(now_ms, cell, autopilot, last_sent, stats);
    }
}
