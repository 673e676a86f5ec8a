//! [`AutopilotState`] on a real MAVLink connection: the boat's [`Vessel`].

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{MavConnection, MavlinkVersion};
use protocol::Cell;

use super::state::{AutopilotEvent, AutopilotState};
use crate::no_heap::ports::{self, Charge, ErrorKind, ErrorType, Vessel};

/// A MAVLink message that could not be sent, with the `mavlink` crate's
/// error (an I/O error of the UDP socket or serial port).
#[derive(Debug)]
pub struct SendError(pub mavlink::error::MessageWriteError);

impl ports::Error for SendError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Link
    }
}

impl std::fmt::Display for SendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MAVLink send failed: {}", self.0)
    }
}

/// The autopilot's endpoint could not be opened.
#[derive(Debug, thiserror::Error)]
#[error("autopilot.endpoint {endpoint:?}: {source}")]
pub struct ConnectError {
    pub endpoint: String,
    pub source: std::io::Error,
}

/// The autopilot on a MAVLink connection: the boat's [`Vessel`].
pub struct MavlinkVessel {
    connection: mavlink::Connection<MavMessage>,
    pub state: AutopilotState,
    now_ms: u64,
    outbox: Vec<MavMessage>,
}

/// At most this many messages are read per [`MavlinkVessel::service`]
/// (a flooding peer cannot keep the agent from its work).
const MAX_READS: usize = 512;

impl MavlinkVessel {
    /// Opens `endpoint` (`udpin:ADDR:PORT`, `udpout:ADDR:PORT`,
    /// `serial:DEVICE:BAUD`, the `mavlink` crate's forms).
    pub fn connect(endpoint: &str, state: AutopilotState) -> Result<MavlinkVessel, ConnectError> {
        let mut connection =
            mavlink::connect::<MavMessage>(endpoint).map_err(|source| ConnectError {
                endpoint: endpoint.to_string(),
                source,
            })?;
        connection.set_protocol_version(MavlinkVersion::V2);
        connection.set_allow_recv_any_version(true);
        Ok(MavlinkVessel {
            connection,
            state,
            now_ms: 0,
            outbox: Vec::new(),
        })
    }

    /// Reads what arrived, re-evaluates the helm at `now_ms`, sends what
    /// is due. Call it before each agent poll and every few hundred ms.
    pub fn service(&mut self, now_ms: u64) {
        self.now_ms = now_ms;
        for _ in 0..MAX_READS {
            match self.connection.try_recv() {
                Ok((header, message)) => self.state.handle(now_ms, &header, &message),
                Err(MessageReadError::Io(e))
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    break;
                }
                Err(MessageReadError::Io(_)) => {
                    self.state.stats.read_errors += 1;
                    break;
                }
                Err(MessageReadError::Parse(_)) => self.state.stats.read_errors += 1,
            }
        }
        self.state.update(now_ms);
        // Failures are counted and logged (`pop_event`); `command` returns them.
        let _ = self.flush();
    }

    /// Sends what is due; every failure is counted and logged, the first
    /// one is returned.
    fn flush(&mut self) -> Result<(), SendError> {
        self.state.outgoing(self.now_ms, &mut self.outbox);
        let header = self.state.header();
        let mut first = None;
        for message in self.outbox.drain(..) {
            if let Err(e) = self.connection.send(&header, &message) {
                self.state.stats.send_errors += 1;
                self.state
                    .events
                    .push_back(AutopilotEvent::SendFailed(e.to_string()));
                first.get_or_insert(SendError(e));
            }
        }
        first.map_or(Ok(()), Err)
    }

    pub fn pop_event(&mut self) -> Option<AutopilotEvent> {
        self.state.pop_event()
    }
}

impl ErrorType for MavlinkVessel {
    type Error = SendError;
}

impl Vessel for MavlinkVessel {
    fn position(&mut self) -> Option<Cell> {
        self.state.position(self.now_ms)
    }
    fn charge(&mut self) -> Option<Charge> {
        self.state.charge()
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), SendError> {
        self.state.set_waypoint(waypoint);
        self.flush()
    }
}
