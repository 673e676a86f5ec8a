//! Loopback missions: one boat process per boat (`sim_boat`: the deployed
//! boat's assembly and loop on the simulator's ports), each with a UDP
//! link on 127.0.0.1 to this simulator, which is their radio hub (the
//! channel model), their clock and their position and battery source
//! ([`crate::lockstep`], so the run is deterministic). With
//! [`Loopback::mavlink`], each boat's position, battery and helm go over
//! MAVLink 2 instead, to a stand-in autopilot per boat
//! ([`crate::autopilot_sim`]): the real MAVLink path, end to end.

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::Duration;

use onboard::boat::config::{AutopilotToml, BoatToml, GeoToml};
use onboard::no_heap::agent::Stats;
use onboard::no_heap::ports::memory::MemVessel;
use onboard::no_heap::world::{BoatMark, Map};
use onboard::protocol::{Cell, Move};

use crate::autopilot_sim::{SIM_ORIGIN, SimAutopilot};
use crate::channel::Channel;
use crate::lockstep::{BoatMessage, HubMessage, HubPoll};
use crate::mission::{
    BoatFiles, Fleet, MissionError, MissionReport, MissionSpec, boat_tomls, drive, event_log_name,
    mission_env,
};

/// How long the hub waits for a boat's answer.
const REPLY_TIMEOUT: Duration = Duration::from_secs(60);

/// Where the parts of a loopback mission are.
#[derive(Debug, Clone)]
pub struct Loopback {
    /// The boat process binary (`sim_boat`).
    pub sim_boat: PathBuf,
    /// The map folder the boats load.
    pub map_dir: PathBuf,
    /// Where the boats' configurations and logs go.
    pub workdir: PathBuf,
    /// Kill boat `.0`'s process at the start of step `.1` and start a new
    /// one (a reboot: next epoch, joining the mission under way).
    pub restart: Option<(usize, u32)>,
    /// The boats talk MAVLink to a simulated autopilot each.
    pub mavlink: bool,
    /// With `mavlink`: boat `.0`'s autopilot says nothing from step `.1`
    /// until step `.2` (lost; the boat must hold, then resume).
    pub autopilot_outage: Option<(usize, u32, u32)>,
}

/// The `sim_boat` next to this executable (`target/<profile>/sim_boat`),
/// or `$LAKEPATROL_SIM_BOAT`.
pub fn default_sim_boat() -> PathBuf {
    if let Some(p) = std::env::var_os("LAKEPATROL_SIM_BOAT") {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().unwrap_or_default();
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    // Test executables live one level down, in `deps/`.
    [dir.join("sim_boat"), dir.join("../sim_boat")]
        .into_iter()
        .find(|p| p.is_file())
        .unwrap_or_else(|| dir.join("sim_boat"))
}

struct Processes {
    socket: UdpSocket,
    addrs: Vec<SocketAddr>,
    children: Vec<Child>,
    tomls: Vec<BoatToml>,
    loopback: Loopback,
    hub: String,
    restarted: bool,
    last: Vec<(Vec<Move>, Vec<BoatMark>)>,
    stats: Vec<Stats>,
    timing: onboard::no_heap::agent::Timing,
    autopilots: Vec<SimAutopilot>,
    /// The mission's seed, for the boats' simulated probes (`--samples`).
    water_seed: Option<u64>,
}

fn io(what: &str) -> impl Fn(std::io::Error) -> MissionError + '_ {
    move |source| MissionError::Io {
        what: what.to_string(),
        source,
    }
}

fn broke(boat: usize, what: String) -> MissionError {
    MissionError::Process { boat, what }
}

impl Processes {
    fn spawn(&mut self, i: usize) -> Result<(), MissionError> {
        let path = self.loopback.workdir.join(format!("boat{i}.toml"));
        // A BoatToml is plain data: it always serialises.
        let text = toml::to_string(&self.tomls[i]).unwrap_or_default();
        std::fs::write(&path, text).map_err(io("boat config"))?;
        let log = std::fs::File::create(self.loopback.workdir.join(format!("boat{i}.log")))
            .map_err(io("boat log"))?;
        let mut command = Command::new(&self.loopback.sim_boat);
        command
            .arg("--config")
            .arg(&path)
            .arg("--hub")
            .arg(&self.hub);
        if let Some(seed) = self.water_seed {
            command.arg("--water-seed").arg(seed.to_string());
        }
        let child = command
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .map_err(|source| MissionError::Io {
                what: format!(
                    "cannot start {} (build it: cargo build --release -p firmware_sim; or pass --sim-boat PATH)",
                    self.loopback.sim_boat.display()
                ),
                source,
            })?;
        if i < self.children.len() {
            self.children[i] = child;
        } else {
            self.children.push(child);
        }
        Ok(())
    }

    /// Waits for `Ready` from boat `wanted`, failing fast (with the last
    /// line of its log) if its process exits first.
    fn await_ready(&mut self, wanted: usize) -> Result<(), MissionError> {
        let mut buf = vec![0u8; 65_536];
        let started = std::time::Instant::now();
        self.socket
            .set_read_timeout(Some(Duration::from_millis(100)))
            .map_err(io("hub socket"))?;
        let result = loop {
            if let Ok(Some(status)) = self.children[wanted].try_wait() {
                let log = std::fs::read_to_string(
                    self.loopback.workdir.join(format!("boat{wanted}.log")),
                )
                .unwrap_or_default();
                let last = log
                    .lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .unwrap_or("");
                break Err(broke(
                    wanted,
                    format!("exited ({status}) before it was ready: {last}"),
                ));
            }
            if started.elapsed() > REPLY_TIMEOUT {
                break Err(broke(
                    wanted,
                    format!("did not start within {REPLY_TIMEOUT:?}"),
                ));
            }
            let Ok((n, from)) = self.socket.recv_from(&mut buf) else {
                continue;
            };
            if let Ok(BoatMessage::Ready { boat_id, .. }) = serde_json::from_slice(&buf[..n])
                && usize::from(boat_id) == wanted
            {
                if wanted < self.addrs.len() {
                    self.addrs[wanted] = from;
                } else {
                    self.addrs.push(from);
                }
                break Ok(());
            }
        };
        self.socket
            .set_read_timeout(Some(REPLY_TIMEOUT))
            .map_err(io("hub socket"))?;
        result
    }

    fn send(&self, i: usize, m: &HubMessage) -> Result<(), MissionError> {
        // Plain data: it always serialises.
        let bytes = serde_json::to_vec(m).unwrap_or_default();
        let to = *self
            .addrs
            .get(i)
            .ok_or_else(|| broke(i, "never said it was ready".into()))?;
        self.socket
            .send_to(&bytes, to)
            .map(|_| ())
            .map_err(io("hub send"))
    }

    /// Stops every boat, telling each where it ended (`cells[i]`, when
    /// the hub is its position source).
    fn stop(&mut self, cells: &[Option<[u8; 2]>]) {
        for i in 0..self.addrs.len() {
            let cell = cells.get(i).copied().flatten();
            let cell = match self.autopilots.get_mut(i) {
                // Over MAVLink the autopilot reports where the boat ended.
                Some(ap) => {
                    if let Some([r, c]) = cell {
                        let _ = ap.report(Cell::new(r, c), None, self.timing.step_ms, false);
                    }
                    None
                }
                None => cell,
            };
            let _ = self.send(i, &HubMessage::Stop { cell });
        }
        for child in &mut self.children {
            // A boat that does not exit within a second is killed.
            for _ in 0..20 {
                if matches!(child.try_wait(), Ok(Some(_))) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        self.stop(&[]);
    }
}

impl Fleet for Processes {
    fn poll(
        &mut self,
        i: usize,
        now_ms: u64,
        channel: &mut Channel,
        vessel: &mut MemVessel,
        log: &mut Vec<String>,
    ) -> Result<Option<u64>, MissionError> {
        if let Some((boat, step)) = self.loopback.restart
            && boat == i
            && !self.restarted
            && now_ms >= self.timing.t0_ms + u64::from(step) * self.timing.step_ms
        {
            self.restarted = true;
            let _ = self.children[i].kill();
            let _ = self.children[i].wait();
            log.push(format!(
                "boat {i} at {now_ms} ms: process killed; restarting"
            ));
            self.tomls[i].join = true;
            self.tomls[i].epoch += 1;
            self.spawn(i)?;
            self.await_ready(i)?;
        }
        let mut frames = Vec::new();
        while let Some(f) = channel.receive(i, now_ms) {
            frames.push(hex::encode(f));
        }
        let t = self.timing;
        let step = (now_ms.saturating_sub(t.t0_ms) / t.step_ms) as u32;
        let mavlink = !self.autopilots.is_empty();
        if let Some(ap) = self.autopilots.get_mut(i) {
            // The boat's HEARTBEATs (and its address after a restart).
            ap.drain();
            let silent = self
                .loopback
                .autopilot_outage
                .is_some_and(|(b, from, to)| b == i && (from..to).contains(&step));
            if let Some(cell) = vessel.cell {
                ap.report(cell, vessel.charge, t.step_ms, silent)
                    .map_err(io("autopilot"))?;
            }
        }
        // Over MAVLink the hub is only the clock and the radio.
        let poll = HubPoll {
            now_ms,
            cell: vessel.cell.filter(|_| !mavlink).map(|c| [c.row, c.col]),
            charge: vessel
                .charge
                .filter(|_| !mavlink)
                .map(|c| (c.percent, c.steps_left)),
            frames,
        };
        self.send(i, &HubMessage::Poll(poll))?;
        let mut buf = vec![0u8; 65_536];
        let reply = loop {
            let (n, from) = self
                .socket
                .recv_from(&mut buf)
                .map_err(|e| broke(i, format!("did not answer (see its log): {e}")))?;
            if Some(&from) != self.addrs.get(i) {
                continue;
            }
            match serde_json::from_slice(&buf[..n]) {
                Ok(BoatMessage::Reply(r)) => break *r,
                Ok(BoatMessage::Ready { .. }) => continue,
                Err(e) => return Err(broke(i, format!("sent a malformed reply: {e}"))),
            }
        };
        for hex_frame in &reply.transmitted {
            let bytes = hex::decode(hex_frame).map_err(|e| broke(i, format!("frame {e}")))?;
            channel.transmit(i, now_ms, &bytes);
        }
        let reported = reply.command.map(|[row, col]| Cell::new(row, col));
        if let Some(ap) = self.autopilots.get_mut(i) {
            // What the autopilot received is what the boat does.
            let heard = ap.drain();
            if heard.rejected > 0 {
                return Err(broke(
                    i,
                    format!(
                        "{} MAVLink position targets the autopilot would refuse",
                        heard.rejected
                    ),
                ));
            }
            if heard.waypoint != reported {
                return Err(broke(
                    i,
                    format!(
                        "at {now_ms} ms: commanded {reported:?}, the autopilot heard {:?}",
                        heard.waypoint
                    ),
                ));
            }
            if heard.waypoint.is_some() {
                vessel.commanded = heard.waypoint;
            }
        } else if reported.is_some() {
            vessel.commanded = reported;
        }
        for e in &reply.events {
            log.push(format!("boat {i} at {now_ms} ms: {e}"));
        }
        self.last[i] = (
            reply
                .plan
                .iter()
                .map(|&c| Move::from_code(c).unwrap_or(Move::Stay))
                .collect(),
            reply
                .marks
                .iter()
                .map(|&(row, col, dead)| BoatMark {
                    cell: Cell::new(row, col),
                    dead,
                })
                .collect(),
        );
        self.stats[i] = reply.stats;
        Ok(reply.next_ms)
    }

    fn last_decision(&self, i: usize) -> (Vec<Move>, Vec<BoatMark>) {
        self.last[i].clone()
    }

    fn stats(&self, i: usize) -> Stats {
        self.stats[i]
    }
}

/// Runs the mission with one boat process per boat.
pub fn run_processes(
    map: Arc<Map>,
    spec: &MissionSpec,
    loopback: &Loopback,
) -> Result<MissionReport, MissionError> {
    let env = mission_env(map.clone(), spec)?;
    let n = spec.agents;
    std::fs::create_dir_all(&loopback.workdir).map_err(io("workdir"))?;
    if let Some(dir) = &spec.samples {
        std::fs::create_dir_all(dir).map_err(io("the samples folder"))?;
    }
    let socket = UdpSocket::bind("127.0.0.1:0").map_err(io("hub socket"))?;
    socket
        .set_read_timeout(Some(REPLY_TIMEOUT))
        .map_err(io("hub socket"))?;
    let hub = socket.local_addr().map_err(io("hub socket"))?.to_string();
    // A mission's event logs start empty (a boat restarted in it appends).
    for i in 0..n {
        let path = loopback.workdir.join(event_log_name(i));
        if path.exists() {
            std::fs::remove_file(&path).map_err(io("old event log"))?;
        }
    }
    let t = spec.timing;
    let mut autopilots = Vec::new();
    // Where the map lies on Earth: its own `[geo]` (an imported or surveyed
    // lake), else the simulator's origin, written into each boat.toml.
    let map_geo = onboard::boat::map_file::load(&loopback.map_dir)
        .ok()
        .and_then(|f| f.geo);
    if loopback.mavlink {
        let frame = match map_geo {
            Some(g) => g,
            None => onboard::no_heap::world::geo::GeoFrame::new(
                SIM_ORIGIN[0],
                SIM_ORIGIN[1],
                0.0,
                f64::from(map.cell_size_m()),
            )
            .ok_or_else(|| broke(0, "the simulator's geo origin is invalid".into()))?,
        };
        for _ in 0..n {
            autopilots.push(SimAutopilot::bind(frame).map_err(io("autopilot socket"))?);
        }
    }
    let files = BoatFiles {
        map_dir: loopback.map_dir.clone(),
        event_logs: Some(loopback.workdir.clone()),
    };
    let mut tomls = boat_tomls(&env, spec, &files);
    for (i, toml) in tomls.iter_mut().enumerate() {
        toml.autopilot = autopilots.get(i).map(|a| AutopilotToml {
            endpoint: a.endpoint(),
            target_system: Some(1),
            ..AutopilotToml::default()
        });
        toml.geo = (loopback.mavlink && map_geo.is_none()).then_some(GeoToml {
            origin: SIM_ORIGIN,
            rotation_deg: 0.0,
        });
    }
    let mut fleet = Processes {
        socket,
        addrs: Vec::new(),
        children: Vec::new(),
        tomls,
        loopback: loopback.clone(),
        hub,
        restarted: false,
        last: vec![(Vec::new(), Vec::new()); n],
        stats: vec![Stats::default(); n],
        timing: t,
        autopilots,
        water_seed: spec.samples.as_ref().map(|_| spec.seed),
    };
    for i in 0..n {
        fleet.spawn(i)?;
        fleet.await_ready(i)?;
    }
    // The refusal of a model is each process's to report (its log).
    let refused = vec![None; n];
    let report = drive(env, spec, &mut fleet, "processes", refused);
    let cells: Vec<Option<[u8; 2]>> = match &report {
        Ok(r) => r
            .trajectories
            .iter()
            .map(|t| t.last().map(|c| [c.row, c.col]))
            .collect(),
        _ => Vec::new(),
    };
    fleet.stop(&cells);
    report
}
