//! The simulator standing in for each boat's autopilot over MAVLink 2 on
//! loopback UDP (`mission --autopilot mavlink`): it sends what ArduPilot
//! sends (HEARTBEAT in GUIDED, GPS_RAW_INT, GLOBAL_POSITION_INT,
//! BATTERY_STATUS, SYS_STATUS, and the target it steers to as
//! POSITION_TARGET_GLOBAL_INT) from the ground truth before each of the
//! boat's polls, and takes the boat's SET_POSITION_TARGET_GLOBAL_INT as
//! its command.

use std::net::{SocketAddr, UdpSocket};

use mavlink::dialects::ardupilotmega::{MavFrame, MavMessage, POSITION_TARGET_GLOBAL_INT_DATA};
use mavlink::{MavHeader, MavlinkReader, MavlinkVersion};
use onboard::boat::autopilot::ROVER_GUIDED;
use onboard::boat::autopilot::ardupilot::Report;
use onboard::no_heap::ports::Charge;
use onboard::no_heap::world::geo::GeoFrame;
use onboard::protocol::Cell;

/// Where the simulated lake lies on Earth: the north-west corner of the
/// 14×10 grid near Lake Ypacaraí (Paraguay), rows running north to south.
/// Not a survey: the shipped maps carry no `[geo]`; a deployment adds its
/// own to `map.toml` or `boat.toml`.
pub const SIM_ORIGIN: [f64; 2] = [-25.2500, -57.3900];

/// ArduPilot's system and component id.
const AUTOPILOT: (u32, u8) = (1, 1);

/// One boat's autopilot.
pub struct SimAutopilot {
    socket: UdpSocket,
    /// The boat's address, learned from its first datagram.
    peer: Option<SocketAddr>,
    frame: GeoFrame,
    sequence: u8,
    /// The boat's last accepted target (degE7), echoed as ArduPilot does.
    target: Option<(i32, i32)>,
    /// Datagrams that were not MAVLink 2 from the boat.
    pub malformed: u32,
}

/// What the boat said in a poll.
#[derive(Debug, Default)]
pub struct FromBoat {
    /// The last waypoint commanded, as a cell.
    pub waypoint: Option<Cell>,
    /// Commands that were not a position target in the global frame for
    /// us (wrong target, wrong frame, off the grid).
    pub rejected: u32,
}

impl SimAutopilot {
    pub fn bind(frame: GeoFrame) -> Result<SimAutopilot, std::io::Error> {
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        socket.set_nonblocking(true)?;
        Ok(SimAutopilot {
            socket,
            peer: None,
            frame,
            sequence: 0,
            target: None,
            malformed: 0,
        })
    }

    /// `udpout:127.0.0.1:PORT`, for the boat's `[autopilot] endpoint`.
    pub fn endpoint(&self) -> String {
        let addr = self.socket.local_addr().map(|a| a.to_string());
        format!("udpout:{}", addr.unwrap_or_default())
    }

    /// Reads everything the boat sent so far.
    pub fn drain(&mut self) -> FromBoat {
        let mut out = FromBoat::default();
        let mut buf = [0u8; 2048];
        while let Ok((n, from)) = self.socket.recv_from(&mut buf) {
            self.peer = Some(from);
            let mut reader = MavlinkReader::new(&buf[..n]);
            match reader.read_message::<MavMessage>(MavlinkVersion::V2) {
                Ok((_, MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t))) => {
                    let frame_ok = matches!(
                        t.coordinate_frame,
                        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT | MavFrame::MAV_FRAME_GLOBAL
                    );
                    let cell = self
                        .frame
                        .cell_at(f64::from(t.lat_int) * 1e-7, f64::from(t.lon_int) * 1e-7);
                    match cell {
                        Some(c)
                            if frame_ok
                                && u32::from(t.target_system) == AUTOPILOT.0
                                && t.target_component == AUTOPILOT.1 =>
                        {
                            out.waypoint = Some(c);
                            self.target = Some((t.lat_int, t.lon_int));
                        }
                        _ => out.rejected += 1,
                    }
                }
                Ok(_) => {}
                Err(_) => self.malformed += 1,
            }
        }
        out
    }

    /// Sends the autopilot's report of `cell` and `charge` (nothing when
    /// `silent`: an autopilot that stopped answering).
    pub fn report(
        &mut self,
        cell: Cell,
        charge: Option<Charge>,
        step_ms: u64,
        silent: bool,
    ) -> Result<(), std::io::Error> {
        let Some(peer) = self.peer else {
            return Ok(());
        };
        if silent {
            return Ok(());
        }
        let (lat, lon) = self.frame.centre(cell);
        let mut messages = autopilot_report(ROVER_GUIDED, lat, lon, charge, step_ms);
        if let Some((lat_int, lon_int)) = self.target {
            messages.push(MavMessage::POSITION_TARGET_GLOBAL_INT(
                POSITION_TARGET_GLOBAL_INT_DATA {
                    lat_int,
                    lon_int,
                    ..Default::default()
                },
            ));
        }
        for message in messages {
            let header = MavHeader {
                system_id: AUTOPILOT.0,
                component_id: AUTOPILOT.1,
                sequence: self.sequence,
            };
            self.sequence = self.sequence.wrapping_add(1);
            let mut bytes = Vec::new();
            mavlink::write_versioned_msg(&mut bytes, MavlinkVersion::V2, header, &message)
                .map_err(std::io::Error::other)?;
            self.socket.send_to(&bytes, peer)?;
        }
        Ok(())
    }
}

/// The messages an autopilot sends about itself (what this stand-in
/// sends): HEARTBEAT (`mode`, armed), GPS_RAW_INT (a 3D fix),
/// GLOBAL_POSITION_INT, and BATTERY_STATUS with SYS_STATUS, ArduPilot's
/// set (`onboard::boat::autopilot::ardupilot`).
pub fn autopilot_report(
    mode: u32,
    lat: f64,
    lon: f64,
    battery: Option<Charge>,
    step_ms: u64,
) -> Vec<MavMessage> {
    Report {
        // 0 s means "unknown" in MAVLink: an empty battery reads 0 %.
        battery: battery.map(|c| {
            (
                c.percent.min(100) as i8,
                (u64::from(c.steps_left) * step_ms / 1000) as i32,
            )
        }),
        ..Report::at(mode, lat, lon)
    }
    .messages()
}
