//! Lock-step missions of boat processes: the simulator's hub is each
//! boat's clock, radio and (without an autopilot) its position and
//! battery, over JSON datagrams on 127.0.0.1. This is where the simulator
//! plugs into the boat: [`HubClock`], [`HubRadio`] and [`HubVessel`]
//! implement the boat's ports, and [`run_boat`] runs the deployed boat's
//! own assembly and loop (`onboard::boat::assemble`, `onboard::boat::drive`)
//! on them — the `sim_boat` binary. The boat binary that ships holds none
//! of this.
//!
//! The hub sends a [`HubPoll`] (the time, the boat's cell and charge, the
//! frames heard by then) and the boat answers with a [`BoatReply`] (when to
//! poll next, the frames it put on air, the waypoint it commanded, its
//! decision and counters), so a mission of processes is as deterministic
//! as an in-process one.

use std::cell::RefCell;
use std::convert::Infallible;
use std::net::UdpSocket;
use std::path::Path;
use std::rc::Rc;
use std::time::Duration;

use onboard::boat::assemble::{
    Boat, BoatRadio, BoatVessel, Models, assemble, load_map, open_autopilot,
};
use onboard::boat::autopilot::MavlinkVessel;
use onboard::boat::config as boat_config;
use onboard::boat::drive::drive;
use onboard::boat::error::BoatError;
use onboard::no_heap::ports::memory::{MemRadio, MemVessel};
use onboard::no_heap::ports::{Charge, Clock, ErrorType, Radio, Vessel};
use onboard::protocol::{Cell, MAX_FRAME_LEN};

use serde::{Deserialize, Serialize};

/// Hub → boat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "t", rename_all = "snake_case")]
pub enum HubMessage {
    Poll(HubPoll),
    /// The mission is over: exit. `cell`: where the boat ended (`None`
    /// when its autopilot is its position source, or never known).
    Stop {
        #[serde(default)]
        cell: Option<[u8; 2]>,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HubPoll {
    pub now_ms: u64,
    /// `[row, col]`, `None` without a fix (and always `None` when the
    /// boat's autopilot, over MAVLink, is its position source).
    pub cell: Option<[u8; 2]>,
    /// `[percent, steps_left]`, `None` without battery monitoring (or
    /// over MAVLink).
    pub charge: Option<(u8, u32)>,
    /// Frames heard by `now_ms`, hex.
    pub frames: Vec<String>,
}

/// Boat → hub.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "t", rename_all = "snake_case")]
pub enum BoatMessage {
    /// Sent once at start: who this is.
    Ready {
        boat_id: u8,
        epoch: u16,
    },
    Reply(Box<BoatReply>),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoatReply {
    pub next_ms: Option<u64>,
    /// Frames put on air during this poll, in order, hex.
    pub transmitted: Vec<String>,
    /// The waypoint commanded during this poll, `[row, col]`.
    pub command: Option<[u8; 2]>,
    /// The joint decision of the last step (move codes) and the fleet as
    /// the boat saw it (`[row, col, dead]`).
    pub plan: Vec<u8>,
    pub marks: Vec<(u8, u8, bool)>,
    /// Events of this poll (their Debug form).
    pub events: Vec<String>,
    pub stats: onboard::no_heap::agent::Stats,
}

/// How long a boat waits for its hub before giving up.
const HUB_TIMEOUT: Duration = Duration::from_secs(30);

/// Frames a boat's hub radio holds each way between two polls.
const HUB_FRAMES: usize = 256;

/// The boat's end of the hub: the socket, and what the ports and the
/// boat's tap fill in during one poll for the reply.
struct Hub {
    socket: UdpSocket,
    radio: MemRadio<HUB_FRAMES>,
    /// The position and battery the hub gives (no autopilot).
    vessel: MemVessel,
    /// The waypoint commanded in this poll (to the hub, or to the autopilot).
    command: Option<Cell>,
    /// The autopilot's count of waypoints sent when this poll began.
    sent_before: u32,
    reply: BoatReply,
}

impl Hub {
    fn send(&self, m: &BoatMessage) -> Result<(), HubError> {
        let bytes = serde_json::to_vec(m).map_err(|e| HubError(format!("reply: {e}")))?;
        self.socket
            .send(&bytes)
            .map(|_| ())
            .map_err(|e| HubError(format!("send to hub: {e}")))
    }
}

/// The hub went quiet or its socket failed.
#[derive(Debug)]
pub struct HubError(pub String);

impl std::fmt::Display for HubError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "hub: {}", self.0)
    }
}

impl std::error::Error for HubError {}

impl onboard::no_heap::ports::Error for HubError {
    fn kind(&self) -> onboard::no_heap::ports::ErrorKind {
        onboard::no_heap::ports::ErrorKind::Link
    }
}

type Shared = Rc<RefCell<Hub>>;

/// The hub's clock: the time of its polls. `now_ms` waits for the next
/// poll (stopping at the hub's Stop); `wait` answers the poll with what
/// the boat did.
pub struct HubClock {
    hub: Shared,
    /// The hub is the position source (no autopilot).
    positions: bool,
    /// One datagram from the hub is read into this.
    buf: Vec<u8>,
}

impl ErrorType for HubClock {
    type Error = HubError;
}

impl Clock for HubClock {
    fn now_ms(&mut self) -> Result<Option<u64>, HubError> {
        let buf = &mut self.buf;
        let mut hub = self.hub.borrow_mut();
        loop {
            let n = hub
                .socket
                .recv(buf)
                .map_err(|e| HubError(format!("no word for {HUB_TIMEOUT:?}: {e}")))?;
            let message: HubMessage = match serde_json::from_slice(&buf[..n]) {
                Ok(m) => m,
                Err(e) => {
                    log::warn!("ignoring a malformed hub datagram: {e}");
                    continue;
                }
            };
            match message {
                HubMessage::Stop { cell } => {
                    if self.positions {
                        hub.vessel.cell = cell.map(|[r, c]| Cell::new(r, c));
                    }
                    return Ok(None);
                }
                HubMessage::Poll(poll) => {
                    hub.radio.inbox.clear();
                    for frame in poll.frames.iter().filter_map(|h| hex::decode(h).ok()) {
                        hub.radio.deliver(&frame);
                    }
                    if self.positions {
                        hub.vessel.cell = poll.cell.map(|[r, c]| Cell::new(r, c));
                        hub.vessel.charge = poll.charge.map(|(percent, steps_left)| Charge {
                            percent,
                            steps_left,
                        });
                    }
                    hub.command = None;
                    return Ok(Some(poll.now_ms));
                }
            }
        }
    }

    fn wait(&mut self, next_ms: Option<u64>) -> Result<(), HubError> {
        let mut hub = self.hub.borrow_mut();
        let mut transmitted = Vec::new();
        while let Some(frame) = hub.radio.take_sent() {
            transmitted.push(hex::encode(&frame));
        }
        let reply = BoatReply {
            next_ms,
            transmitted,
            command: hub.command.map(|c| [c.row, c.col]),
            ..std::mem::replace(&mut hub.reply, empty_reply())
        };
        hub.send(&BoatMessage::Reply(Box::new(reply)))
    }

    fn out_of_time(&self, _since_ms: u64, _budget_ms: u64) -> bool {
        // Simulated time: the iteration budget alone decides.
        false
    }
}

fn empty_reply() -> BoatReply {
    BoatReply {
        next_ms: None,
        transmitted: Vec::new(),
        command: None,
        plan: Vec::new(),
        marks: Vec::new(),
        events: Vec::new(),
        stats: Default::default(),
    }
}

/// The hub's radio: frames heard by the poll's time, frames put on air.
pub struct HubRadio(Shared);

impl ErrorType for HubRadio {
    type Error = Infallible;
}

impl Radio for HubRadio {
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), Infallible> {
        self.0.borrow_mut().radio.transmit(now_ms, frame)
    }
    fn receive(
        &mut self,
        now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Infallible> {
        self.0.borrow_mut().radio.receive(now_ms, buf)
    }
}

impl BoatRadio for HubRadio {
    fn counters(&self) -> String {
        self.0.borrow().radio.counters()
    }
}

/// The hub's vessel: the ground truth's position and battery, the helm
/// the hub executes.
pub struct HubVessel(Shared);

impl ErrorType for HubVessel {
    type Error = Infallible;
}

impl Vessel for HubVessel {
    fn position(&mut self) -> Option<Cell> {
        self.0.borrow_mut().vessel.position()
    }
    fn charge(&mut self) -> Option<Charge> {
        self.0.borrow_mut().vessel.charge()
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), Infallible> {
        let mut hub = self.0.borrow_mut();
        hub.command = Some(waypoint);
        hub.vessel.command(waypoint)
    }
}

impl BoatVessel for HubVessel {}

/// The boat's autopilot over MAVLink, watched for the hub: the waypoint it
/// was sent in a poll (by the agent, or re-sent while serviced) is the
/// reply's command, which the hub checks against what its autopilot heard.
pub struct WatchedAutopilot {
    autopilot: MavlinkVessel,
    hub: Shared,
}

impl WatchedAutopilot {
    fn note(&mut self) {
        let mut hub = self.hub.borrow_mut();
        let state = &self.autopilot.state;
        if state.stats.commands_sent > hub.sent_before {
            hub.command = state.waypoint();
        }
    }
}

impl ErrorType for WatchedAutopilot {
    type Error = <MavlinkVessel as ErrorType>::Error;
}

impl Vessel for WatchedAutopilot {
    fn position(&mut self) -> Option<Cell> {
        self.autopilot.position()
    }
    fn charge(&mut self) -> Option<Charge> {
        self.autopilot.charge()
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), Self::Error> {
        let result = self.autopilot.command(waypoint);
        self.note();
        result
    }
}

impl BoatVessel for WatchedAutopilot {
    fn service(&mut self, now_ms: u64) {
        self.hub.borrow_mut().sent_before = self.autopilot.state.stats.commands_sent;
        self.autopilot.service(now_ms);
        self.note();
    }
    fn autopilot(&mut self) -> Option<&mut MavlinkVessel> {
        Some(&mut self.autopilot)
    }
    fn fix(&mut self, now_ms: u64) -> Option<onboard::no_heap::water::sample::LatLonE7> {
        self.autopilot.state.fix(now_ms)
    }
}

/// [`drive`], the vessel watched for the simulated probes when the boat
/// has them.
fn drive_tracked<V: BoatVessel>(
    boat: &mut Boat,
    clock: &mut HubClock,
    radio: &mut HubRadio,
    vessel: &mut V,
    probes_at: Option<crate::ezo_sim::ProbesAt>,
) -> Result<(), HubError> {
    match probes_at {
        Some(at) => drive(
            boat,
            clock,
            radio,
            &mut crate::ezo_sim::ProbeTracking { vessel, at },
        ),
        None => drive(boat, clock, radio, vessel),
    }
}

/// Why a boat process of a mission stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimBoatError {
    #[error(transparent)]
    Boat(#[from] BoatError),
    #[error(transparent)]
    Hub(#[from] HubError),
}

/// One boat of a lock-step mission: `config` (a `boat.toml` as a real boat
/// reads it; its `[link]`, if any, is not opened) assembled and driven on
/// the hub at `hub`, with its `[autopilot]` over MAVLink when it has one,
/// else the hub's position and battery.
///
/// With `water_seed`, a boat whose `boat.toml` has `[samples]` is fitted
/// with simulated probes in that mission's water (the in-process runner's
/// water and probe noise, so both runners store the same samples).
pub fn run_boat(
    config: &Path,
    hub_addr: &str,
    water_seed: Option<u64>,
) -> Result<(), SimBoatError> {
    let cfg = boat_config::load(config).map_err(BoatError::from)?;
    let (map, geo) = load_map(&cfg)?;
    let socket = UdpSocket::bind("127.0.0.1:0")
        .map_err(|e| HubError(format!("cannot bind a UDP socket: {e}")))?;
    socket
        .connect(hub_addr)
        .map_err(|e| HubError(format!("{hub_addr:?}: {e}")))?;
    socket
        .set_read_timeout(Some(HUB_TIMEOUT))
        .map_err(|e| HubError(e.to_string()))?;
    let hub = Rc::new(RefCell::new(Hub {
        socket,
        radio: MemRadio::new(),
        vessel: MemVessel::default(),
        command: None,
        sent_before: 0,
        reply: empty_reply(),
    }));
    let autopilot = open_autopilot(&cfg, &map, geo)?.map(|autopilot| WatchedAutopilot {
        autopilot,
        hub: hub.clone(),
    });
    let cell_m = f64::from(map.cell_size_m());
    // The mission's water, when this boat samples it.
    let water = water_seed.filter(|_| cfg.samples.is_some()).map(|seed| {
        let truth = crate::water::mission_truth(&map, seed, cfg.mission_steps, cfg.timing.step_ms);
        (seed, Rc::new(truth))
    });
    let mut boat = assemble(&cfg, map, &mut Models::default())?;
    let probes_at = water.map(|(seed, truth)| {
        let (probes, at) = crate::ezo_sim::boat_probes(
            truth,
            crate::water::probe_seed(seed, cfg.boat_id),
            cell_m,
            cfg.timing.t0_ms,
        );
        boat.set_probes(Box::new(probes));
        at
    });
    let sink = hub.clone();
    boat.set_tap(Box::new(move |_now_ms, agent, events| {
        let (plan, marks) = agent.last_decision();
        let mut hub = sink.borrow_mut();
        hub.reply.plan = plan.iter().map(|m| m.code()).collect();
        hub.reply.marks = marks
            .iter()
            .map(|m| (m.cell.row, m.cell.col, m.dead))
            .collect();
        hub.reply.events = events.to_vec();
        hub.reply.stats = *agent.stats();
    }));
    let mut clock = HubClock {
        hub: hub.clone(),
        positions: autopilot.is_none(),
        buf: vec![0u8; 65_536],
    };
    let mut radio = HubRadio(hub.clone());
    let ready = BoatMessage::Ready {
        boat_id: cfg.boat_id,
        epoch: boat.epoch(),
    };
    match autopilot {
        Some(mut vessel) => {
            // Our first HEARTBEAT goes out before Ready, so that an
            // autopilot listening (`udpin`) knows where we are when the
            // mission starts.
            vessel.autopilot.service(0);
            hub.borrow().send(&ready)?;
            drive_tracked(&mut boat, &mut clock, &mut radio, &mut vessel, probes_at)?;
        }
        None => {
            hub.borrow().send(&ready)?;
            let mut vessel = HubVessel(hub.clone());
            drive_tracked(&mut boat, &mut clock, &mut radio, &mut vessel, probes_at)?;
        }
    }
    Ok(())
}
