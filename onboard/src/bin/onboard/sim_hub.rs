//! `onboard run` with a `sim-hub` link (feature `sim-hub`, simulator
//! missions only): the simulator's hub is the boat's radio, clock and,
//! without an autopilot, its position and battery — lock-step over
//! loopback UDP, so a process mission is as deterministic as an
//! in-process one.

use std::collections::VecDeque;
use std::convert::Infallible;
use std::net::UdpSocket;
use std::time::Duration;

use onboard::boat::autopilot::MavlinkVessel;
use onboard::boat::config::BoatConfig;
use onboard::boat::sim_link::{BoatMessage, BoatReply, HubMessage};
use onboard::no_heap::ports::{Charge, ErrorType, Radio, Vessel};
use onboard::protocol::{Cell, MAX_FRAME_LEN};

use super::BoatAgent;
use super::log::Journal;

/// How long the boat waits for its hub before giving up.
const HUB_TIMEOUT: Duration = Duration::from_secs(30);

struct HubRadio {
    inbox: VecDeque<Vec<u8>>,
    sent: Vec<String>,
}

impl ErrorType for HubRadio {
    type Error = Infallible;
}

impl Radio for HubRadio {
    fn transmit(&mut self, _now_ms: u64, frame: &[u8]) -> Result<(), Infallible> {
        self.sent.push(hex::encode(frame));
        Ok(())
    }
    fn receive(
        &mut self,
        _now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Infallible> {
        let Some(frame) = self.inbox.pop_front() else {
            return Ok(None);
        };
        let n = frame.len().min(MAX_FRAME_LEN);
        buf[..n].copy_from_slice(&frame[..n]);
        Ok(Some(n))
    }
}

struct HubVessel {
    cell: Option<Cell>,
    charge: Option<Charge>,
    command: Option<Cell>,
}

impl ErrorType for HubVessel {
    type Error = Infallible;
}

impl Vessel for HubVessel {
    fn position(&mut self) -> Option<Cell> {
        self.cell
    }
    fn charge(&mut self) -> Option<Charge> {
        self.charge
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), Infallible> {
        self.command = Some(waypoint);
        Ok(())
    }
}

/// The agent in lock-step with the hub at `hub`, until it says Stop.
pub fn run(
    mut agent: BoatAgent,
    mut journal: Journal,
    hub: &str,
    cfg: &BoatConfig,
    epoch: u16,
    mut autopilot: Option<MavlinkVessel>,
) -> Result<(), String> {
    let id = cfg.boat_id;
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
    let mut joined = !cfg.join;
    // The hub's clock at its last poll (the end record's time).
    let mut last_ms = 0;
    loop {
        let n = socket
            .recv(&mut buf)
            .map_err(|e| format!("link: no word from the hub for {HUB_TIMEOUT:?}: {e}"))?;
        let message: HubMessage = match serde_json::from_slice(&buf[..n]) {
            Ok(m) => m,
            Err(e) => {
                log::warn!("boat {id}: ignoring a malformed hub datagram: {e}");
                continue;
            }
        };
        let poll = match message {
            HubMessage::Stop { cell } => {
                let now = last_ms;
                let (cell, last_sent) = match autopilot.as_mut() {
                    Some(v) => {
                        // The autopilot's last report came before Stop.
                        v.service(now);
                        (v.state.position(now), v.state.last_sent())
                    }
                    None => (cell.map(|[r, c]| Cell::new(r, c)), None),
                };
                journal.end(now, cell, autopilot.is_some(), last_sent, *agent.stats());
                return Ok(());
            }
            HubMessage::Poll(p) => p,
        };
        last_ms = poll.now_ms;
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
                let events = journal.after_poll(poll.now_ms, &mut agent, Some(v));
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
                let events = journal.after_poll(poll.now_ms, &mut agent, None);
                (next_ms, vessel.command, events)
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
        send(&BoatMessage::Reply(Box::new(reply)))?;
    }
}
