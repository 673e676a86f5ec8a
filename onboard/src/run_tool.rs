//! `onboard run --config boat.toml`: the agent on its links. The radio and
//! clock are the simulator's hub (`sim-hub`, lock-step over loopback UDP)
//! or a real link on the system clock (`udp`, `uart-modem`, `sx126x`); the
//! position, battery and helm are the hub's or the autopilot's (MAVLink).

use std::collections::VecDeque;
use std::net::UdpSocket;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use onboard::agent::{Agent, AgentConfig, Charge, Radio, Vessel};
use onboard::autopilot::{AutopilotState, MavlinkVessel};
use onboard::boat_config::{self, BoatConfig, LinkToml};
use onboard::map_file;
use onboard::model::Expectations;
use onboard::pilot::{self, Pilot};
use onboard::protocol::{Cell, MAX_FRAME_LEN};
use onboard::sim_link::{BoatMessage, BoatReply, HubMessage};
use onboard::world::Map;

/// How long the boat waits for its hub before giving up.
const HUB_TIMEOUT: Duration = Duration::from_secs(30);

struct HubRadio {
    inbox: VecDeque<Vec<u8>>,
    sent: Vec<String>,
}

impl Radio for HubRadio {
    fn transmit(&mut self, _now_ms: u64, frame: &[u8]) {
        self.sent.push(hex::encode(frame));
    }
    fn receive(&mut self, _now_ms: u64, buf: &mut [u8; MAX_FRAME_LEN]) -> Option<usize> {
        let frame = self.inbox.pop_front()?;
        let n = frame.len().min(MAX_FRAME_LEN);
        buf[..n].copy_from_slice(&frame[..n]);
        Some(n)
    }
}

struct HubVessel {
    cell: Option<Cell>,
    charge: Option<Charge>,
    command: Option<Cell>,
}

impl Vessel for HubVessel {
    fn position(&mut self) -> Option<Cell> {
        self.cell
    }
    fn charge(&mut self) -> Option<Charge> {
        self.charge
    }
    fn command(&mut self, waypoint: Cell) {
        self.command = Some(waypoint);
    }
}

/// This boot's epoch: above the one in `epoch_file` (written before the
/// first frame), or the configured one.
fn boot_epoch(cfg: &BoatConfig) -> Result<u16, String> {
    let Some(path) = &cfg.raw.epoch_file else {
        return Ok(cfg.raw.epoch);
    };
    let last: u16 = match std::fs::read_to_string(path) {
        Ok(text) => text.trim().parse().map_err(|_| {
            format!(
                "epoch_file {}: {:?} is not an epoch",
                path.display(),
                text.trim()
            )
        })?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => 0,
        Err(e) => return Err(format!("epoch_file {}: {e}", path.display())),
    };
    let epoch = last
        .checked_add(1)
        .ok_or("epoch_file: all 65 536 epochs are used; re-key the fleet")?
        .max(cfg.raw.epoch);
    std::fs::write(path, epoch.to_string())
        .map_err(|e| format!("epoch_file {}: {e}", path.display()))?;
    Ok(epoch)
}

pub fn run(config: &Path) -> Result<(), String> {
    let cfg = boat_config::load(config)?;
    let id = cfg.raw.boat_id;
    let file = map_file::load(&map_file::resolve(&cfg.raw.map)).map_err(|e| e.to_string())?;
    let geo = boat_config::geo_frame(&cfg, file.geo, f64::from(file.map.cell_size_m()))?;
    let map: Arc<Map> = Arc::from(file.map);
    // The autopilot first: a wrong endpoint or a map not on Earth is a
    // configuration error, before the model is even loaded.
    let autopilot = match &cfg.autopilot {
        None => None,
        Some(link) => {
            let frame = geo.ok_or(
                "geo: the autopilot speaks latitude/longitude; put the map on Earth with [geo] origin = [lat, lon] in boat.toml or map.toml",
            )?;
            let state = AutopilotState::new(link.settings, frame, map.rows(), map.cols());
            Some(MavlinkVessel::connect(&link.endpoint, state)?)
        }
    };
    let agents = usize::from(cfg.raw.fleet_size);
    let (pilot, fingerprint) = match &cfg.raw.model {
        Some(path) => {
            let (pilot, error) =
                pilot::load(path, Expectations { map: &map, agents }, cfg.fallback);
            if let Some(e) = error {
                eprintln!(
                    "onboard: boat {id}: MODEL REFUSED, patrolling on the {} fallback: {e}",
                    cfg.fallback.name()
                );
            }
            (pilot, onboard::model::short_fingerprint(path))
        }
        None => {
            eprintln!(
                "onboard: boat {id}: no model configured, patrolling on the {} fallback",
                cfg.fallback.name()
            );
            (Pilot::fallback_only(cfg.fallback), [0; 4])
        }
    };
    let epoch = boot_epoch(&cfg)?;
    let scratch = vec![0.0f32; pilot.scratch_len(&map)];
    let agent_config = AgentConfig {
        me: id,
        fleet_size: cfg.raw.fleet_size,
        fleet_id: cfg.raw.fleet_id,
        key: cfg.key.clone(),
        epoch,
        timing: cfg.timing,
        mission_steps: cfg.raw.mission_steps,
        view: cfg.view,
        model_fingerprint: fingerprint,
        launch: if cfg.raw.join {
            heapless::Vec::new()
        } else {
            cfg.launch.clone()
        },
    };
    let agent = Agent::new(
        agent_config,
        map.clone(),
        pilot,
        scratch,
        cfg.raw.mission_steps,
    )
    .map_err(|e| format!("boat {id}: {e}"))?;
    let radio_settings = cfg.radio;
    match (&cfg.raw.link, autopilot) {
        (LinkToml::SimHub { hub }, autopilot) => run_sim_hub(agent, hub, &cfg, epoch, autopilot),
        (_, None) => Err("autopilot: a real link needs an [autopilot]".into()),
        (LinkToml::Udp { bind, peers }, Some(vessel)) => {
            let radio = onboard::hw::UdpRadio::open(bind, peers)?;
            run_realtime(agent, radio, vessel, &cfg)
        }
        (LinkToml::UartModem { device, baud }, Some(vessel)) => {
            let settings = radio_settings.ok_or("radio: missing")?;
            let radio = onboard::hw::open_uart_modem(device, *baud, &settings)?;
            run_realtime(agent, radio, vessel, &cfg)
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
            let radio = onboard::hw::open_sx126x(
                spi,
                gpio_chip,
                [*busy_line, *dio1_line, *reset_line],
                settings,
            )?;
            run_realtime(agent, radio, vessel, &cfg)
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

fn log_events<P, S, M>(
    id: u8,
    agent: &mut Agent<P, S, M>,
    vessel: &mut MavlinkVessel,
) -> Vec<String>
where
    P: onboard::policy::Policy,
    S: AsMut<[f32]>,
    M: core::ops::Deref<Target = Map>,
{
    let mut out = Vec::new();
    while let Some(e) = vessel.pop_event() {
        eprintln!("onboard: boat {id}: {e}");
        out.push(e.to_string());
    }
    out.extend(agent_events(id, agent));
    out
}

/// The agent's events, logged and returned in their Debug form.
fn agent_events<P, S, M>(id: u8, agent: &mut Agent<P, S, M>) -> Vec<String>
where
    P: onboard::policy::Policy,
    S: AsMut<[f32]>,
    M: core::ops::Deref<Target = Map>,
{
    let mut out = Vec::new();
    while let Some(e) = agent.pop_event() {
        eprintln!("onboard: boat {id}: {e:?}");
        out.push(format!("{e:?}"));
    }
    out
}

/// The agent on a real radio and the autopilot, on the system clock,
/// until the mission ends.
fn run_realtime<P, S, M>(
    mut agent: Agent<P, S, M>,
    mut radio: impl Radio,
    mut vessel: MavlinkVessel,
    cfg: &BoatConfig,
) -> Result<(), String>
where
    P: onboard::policy::Policy,
    S: AsMut<[f32]>,
    M: core::ops::Deref<Target = Map>,
{
    let id = cfg.raw.boat_id;
    let t = cfg.timing;
    let now = wall_ms();
    let end = t.t0_ms + u64::from(cfg.raw.mission_steps) * t.step_ms;
    if now >= end {
        return Err(format!(
            "timing.t0_ms: the mission ({} steps from {} ms) ended at {end} ms, before now ({now} ms)",
            cfg.raw.mission_steps, t.t0_ms
        ));
    }
    if cfg.raw.join || now > t.t0_ms + t.step_ms {
        eprintln!("onboard: boat {id}: joining the mission under way at {now} ms");
        agent.join_at(now);
    }
    loop {
        let now = wall_ms();
        vessel.service(now);
        let next = agent.poll(now, &mut radio, &mut vessel);
        log_events(id, &mut agent, &mut vessel);
        if next.is_none() {
            eprintln!(
                "onboard: boat {id}: mission over; the autopilot keeps the last waypoint ({:?})",
                vessel.state.waypoint()
            );
            return Ok(());
        }
        std::thread::sleep(TICK);
    }
}

fn run_sim_hub<P, S, M>(
    mut agent: Agent<P, S, M>,
    hub: &str,
    cfg: &BoatConfig,
    epoch: u16,
    mut autopilot: Option<MavlinkVessel>,
) -> Result<(), String>
where
    P: onboard::policy::Policy,
    S: AsMut<[f32]>,
    M: core::ops::Deref<Target = Map>,
{
    let id = cfg.raw.boat_id;
    let socket = UdpSocket::bind("127.0.0.1:0")
        .map_err(|e| format!("link: cannot bind a UDP socket: {e}"))?;
    socket
        .connect(hub)
        .map_err(|e| format!("link.hub {hub:?}: {e}"))?;
    socket
        .set_read_timeout(Some(HUB_TIMEOUT))
        .map_err(|e| e.to_string())?;
    let send = |m: &BoatMessage| -> Result<(), String> {
        let bytes = serde_json::to_vec(m).map_err(|e| e.to_string())?;
        socket
            .send(&bytes)
            .map(|_| ())
            .map_err(|e| format!("link: send to hub: {e}"))
    };
    // Our first HEARTBEAT goes out before Ready, so that an autopilot
    // listening (`udpin`) knows where we are when the mission starts.
    if let Some(v) = autopilot.as_mut() {
        v.service(0);
    }
    send(&BoatMessage::Ready { boat_id: id, epoch })?;
    let mut buf = vec![0u8; 65_536];
    let mut joined = !cfg.raw.join;
    loop {
        let n = socket
            .recv(&mut buf)
            .map_err(|e| format!("link: no word from the hub for {HUB_TIMEOUT:?}: {e}"))?;
        let message: HubMessage = match serde_json::from_slice(&buf[..n]) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("onboard: boat {id}: ignoring a malformed hub datagram: {e}");
                continue;
            }
        };
        let poll = match message {
            HubMessage::Stop => return Ok(()),
            HubMessage::Poll(p) => p,
        };
        if !joined {
            agent.join_at(poll.now_ms);
            joined = true;
        }
        let mut radio = HubRadio {
            inbox: poll
                .frames
                .iter()
                .filter_map(|h| hex::decode(h).ok())
                .collect(),
            sent: Vec::new(),
        };
        let (next_ms, command, events) = match autopilot.as_mut() {
            // The position, battery and helm are the autopilot's: what it
            // sent before this poll (loopback delivers in order).
            Some(v) => {
                let before = v.state.stats.commands_sent;
                v.service(poll.now_ms);
                let next_ms = agent.poll(poll.now_ms, &mut radio, v);
                let sent = v.state.stats.commands_sent > before;
                let events = log_events(id, &mut agent, v);
                (next_ms, v.state.waypoint().filter(|_| sent), events)
            }
            None => {
                let mut vessel = HubVessel {
                    cell: poll.cell.map(|[r, c]| Cell::new(r, c)),
                    charge: poll.charge.map(|(percent, steps_left)| Charge {
                        percent,
                        steps_left,
                    }),
                    command: None,
                };
                let next_ms = agent.poll(poll.now_ms, &mut radio, &mut vessel);
                (next_ms, vessel.command, agent_events(id, &mut agent))
            }
        };
        let (plan, marks) = agent.last_decision();
        let reply = BoatReply {
            next_ms,
            transmitted: radio.sent,
            command: command.map(|c| [c.row, c.col]),
            plan: plan.iter().map(|m| m.code()).collect(),
            marks: marks
                .iter()
                .map(|m| (m.cell.row, m.cell.col, m.dead))
                .collect(),
            events,
            stats: *agent.stats(),
        };
        send(&BoatMessage::Reply(reply))?;
    }
}
