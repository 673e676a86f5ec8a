//! `onboard run --config boat.toml`: the agent on its links. The radio and
//! clock are a real link on the system clock (`udp`, `uart-modem`,
//! `sx126x`), or, in a simulator mission, the hub ([`super::sim_hub`]);
//! the position, battery and helm are the autopilot's (MAVLink) or the
//! hub's.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use log::{error, info, warn};
use mavlink::dialects::ardupilotmega::MavSeverity;
use onboard::boat::autopilot::operator::StepValues;
use onboard::boat::autopilot::{AutopilotState, MavlinkVessel};
use onboard::boat::config::{self as boat_config, BoatConfig, LinkToml};
use onboard::boat::epoch;
use onboard::boat::event_log::{FORMAT, Start};
use onboard::boat::map_file;
use onboard::boat::model::Expectations;
use onboard::no_heap::agent::{Agent, AgentConfig};
use onboard::no_heap::pilot::Pilot;
use onboard::no_heap::ports::Radio;
use onboard::no_heap::world::Map;

use super::BoatAgent;
use super::log::{Journal, peers_heard};

/// This boot's epoch: durable in `epoch_file` before the first frame
/// (`onboard::boat::epoch`), or the configured one without a file.
fn boot_epoch(cfg: &BoatConfig) -> Result<u16, String> {
    let id = cfg.boat_id;
    let Some(path) = &cfg.epoch_file else {
        return Ok(cfg.epoch);
    };
    let boot = epoch::boot(&mut epoch::Disk, path, cfg.epoch).map_err(|e| e.to_string())?;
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

pub fn run(config: &Path) -> Result<(), String> {
    let cfg = boat_config::load(config)?;
    let id = cfg.boat_id;
    let file = map_file::load(&cfg.map).map_err(|e| e.to_string())?;
    let geo = boat_config::geo_frame(&cfg, file.geo, f64::from(file.map.cell_size_m()))?;
    let map: Arc<Map> = Arc::from(file.map);
    // The autopilot first: a wrong endpoint or a map not on Earth is a
    // configuration error, before the model is even loaded.
    let mut autopilot = match &cfg.autopilot {
        None => None,
        Some(link) => {
            let frame = geo.ok_or(
                "geo: the autopilot speaks latitude/longitude; put the map on Earth with [geo] origin = [lat, lon] in boat.toml or map.toml",
            )?;
            let state = AutopilotState::new(link.settings, frame, map.rows(), map.cols());
            Some(MavlinkVessel::connect(&link.endpoint, state)?)
        }
    };
    let agents = usize::from(cfg.fleet_size);
    let (pilot, fingerprint) = match &cfg.model {
        Some(path) => {
            let (pilot, error) = onboard::boat::model::load_pilot(
                path,
                Expectations {
                    map: &map,
                    agents,
                    mission_steps: cfg.mission_steps,
                },
                cfg.fallback,
            );
            if let Some(e) = error {
                error!(
                    "boat {id}: MODEL REFUSED, patrolling on the {} fallback: {e}",
                    cfg.fallback.name()
                );
                if let Some(v) = autopilot.as_mut() {
                    let text = format!("LP{id} MODEL REFUSED: {} fallback", cfg.fallback.name());
                    v.state.say(0, MavSeverity::MAV_SEVERITY_ERROR, &text);
                }
            }
            (pilot, onboard::boat::model::short_fingerprint(path))
        }
        None => {
            warn!(
                "boat {id}: no model configured, patrolling on the {} fallback",
                cfg.fallback.name()
            );
            (Pilot::fallback_only(cfg.fallback), [0; 4])
        }
    };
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
    let epoch = boot_epoch(&cfg)?;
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
        .map_err(|e| format!("boat {id}: {e}"))?;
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
    let journal = Journal::open(map.clone(), cfg.event_log.as_deref(), start)?;
    let radio_settings = cfg.radio;
    match (&cfg.link, autopilot) {
        #[cfg(feature = "sim-hub")]
        (LinkToml::SimHub { hub }, autopilot) => {
            super::sim_hub::run(agent, journal, hub, &cfg, epoch, autopilot)
        }
        #[cfg(not(feature = "sim-hub"))]
        (LinkToml::SimHub { .. }, _) => Err(
            "link: kind = \"sim-hub\" is the simulator's hub; this boat build has none (build onboard with --features sim-hub)".into(),
        ),
        (_, None) => Err("autopilot: a real link needs an [autopilot]".into()),
        (LinkToml::Udp { bind, peers }, Some(vessel)) => {
            let radio = onboard::boat::links::UdpRadio::open(bind, peers)?;
            run_realtime(agent, journal, radio, vessel, &cfg)
        }
        (LinkToml::UartModem { device, baud }, Some(vessel)) => {
            let settings = radio_settings.ok_or("radio: missing")?;
            let radio = onboard::boat::links::open_uart_modem(device, *baud, &settings)?;
            run_realtime(agent, journal, radio, vessel, &cfg)
        }
        (
            LinkToml::Sx126x {
                spi,
                gpio_chip,
                busy_line,
                dio1_line,
                reset_line,
            },
            Some(vessel),
        ) => {
            let settings = radio_settings.ok_or("radio: missing")?;
            let radio = onboard::boat::links::open_sx126x(
                spi,
                gpio_chip,
                [*busy_line, *dio1_line, *reset_line],
                settings,
            )?;
            run_realtime(agent, journal, radio, vessel, &cfg)
        }
    }
}

/// The system clock, ms since the Unix epoch (the boats' shared clock:
/// GNSS-disciplined on a deployed boat).
fn wall_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// How often the real-time loop looks at the radio and the autopilot.
const TICK: Duration = Duration::from_millis(20);

/// A real radio's own counters, logged by the boat once a step.
trait Counters {
    fn counters(&self) -> String;
}

impl Counters for onboard::boat::links::UdpRadio {
    fn counters(&self) -> String {
        format!("udp send errors {}", self.send_errors)
    }
}

impl<U> Counters for onboard::no_heap::radio::UartModem<U> {
    fn counters(&self) -> String {
        format!("{:?}", self.stats)
    }
}

impl Counters for onboard::boat::links::LinuxSx126x {
    fn counters(&self) -> String {
        format!("{:?}", self.stats)
    }
}

/// The agent on a real radio and the autopilot, on the system clock,
/// until the mission ends.
fn run_realtime(
    mut agent: BoatAgent,
    mut journal: Journal,
    mut radio: impl Radio + Counters,
    mut vessel: MavlinkVessel,
    cfg: &BoatConfig,
) -> Result<(), String> {
    let id = cfg.boat_id;
    let t = cfg.timing;
    let now = wall_ms();
    let end = t
        .t0_ms
        .saturating_add(u64::from(cfg.mission_steps).saturating_mul(t.step_ms));
    if now >= end {
        return Err(format!(
            "timing.t0_ms: the mission ({} steps from {} ms) ended at {end} ms, before now ({now} ms)",
            cfg.mission_steps, t.t0_ms
        ));
    }
    if cfg.join || now > t.t0_ms + t.step_ms {
        info!("boat {id}: joining the mission under way at {now} ms");
        agent.join_at(now);
    }
    let step_of = |now: u64| now.saturating_sub(t.t0_ms) / t.step_ms.max(1);
    let mut logged_step = step_of(now);
    let mut last = *agent.stats();
    loop {
        let now = wall_ms();
        vessel.service(now);
        // The planner's safety net: a decision in this poll stops
        // searching `wall_ms` after it began.
        let cap = now.saturating_add(cfg.planner.map_or(u64::MAX, |p| p.wall_ms));
        let next = agent.poll_timed(now, &mut radio, &mut vessel, &mut || wall_ms() > cap);
        journal.after_poll(now, &mut agent, Some(&mut vessel));
        // Once a step: the radio's counters, and a dead radio said aloud.
        if step_of(now) != logged_step {
            let s = *agent.stats();
            let failed = s.transmit_errors.wrapping_sub(last.transmit_errors);
            if s.frames_sent == last.frames_sent && failed > 0 {
                error!(
                    "boat {id}: RADIO NOT TRANSMITTING: no frame went out in step {logged_step}, {failed} refused or failed"
                );
                let text = format!("LP{id} radio not transmitting");
                vessel
                    .state
                    .say(now, MavSeverity::MAV_SEVERITY_ERROR, &text);
            }
            let step = u32::try_from(logged_step).unwrap_or(u32::MAX);
            let values = StepValues {
                step,
                peers_heard: peers_heard(&agent, id, step),
                source: s.source_since(&last),
            };
            for (name, value) in values.named() {
                vessel.state.tell(name, value);
            }
            info!(
                "boat {id}: step {logged_step}: radio {}; agent sent {} frames, {failed} transmit errors, {} receive errors, accepted {} frames",
                radio.counters(),
                s.frames_sent.wrapping_sub(last.frames_sent),
                s.receive_errors.wrapping_sub(last.receive_errors),
                s.frames_accepted.wrapping_sub(last.frames_accepted),
            );
            logged_step = step_of(now);
            last = s;
        }
        if next.is_none() {
            let cell = vessel.state.position(now);
            let last_sent = vessel.state.last_sent();
            journal.end(now, cell, true, last_sent, *agent.stats());
            return Ok(());
        }
        std::thread::sleep(TICK);
    }
}
