//! The autopilot as the boat knows it, without I/O, in one part per job:
//! [`link`] (which system is ours, is it alive), [`health`] (who has the
//! helm), [`position`] (where we are), [`waypoints`] (does it take what we
//! send), [`battery`] (how much charge is left) and [`reporting`] (what we
//! tell it and the ground station, and when). [`AutopilotState`] puts them
//! together: it routes each message to its part and asks them in turn.

mod battery;
mod health;
mod link;
mod position;
mod reporting;
mod waypoints;

use std::collections::VecDeque;
use std::fmt;

use mavlink::MavHeader;
use mavlink::dialects::ardupilotmega::{
    MavFrame, MavMessage, MavSeverity, PositionTargetTypemask, SET_POSITION_TARGET_GLOBAL_INT_DATA,
};
use protocol::Cell;

use super::settings::AutopilotSettings;
use crate::no_heap::ports::Charge;
use crate::no_heap::world::geo::GeoFrame;

/// GUIDED is believed (and commanded in) only once this many HEARTBEATs in
/// a row say it, armed: a mode the autopilot leaves at once (GUIDED refused
/// at boot for want of a position) is never reported as the helm.
pub const SETTLE_HEARTBEATS: u8 = 2;

/// Who has the helm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Helm {
    /// No autopilot of ours heard since boot.
    NotHeard,
    /// Our autopilot stopped sending HEARTBEATs.
    Lost,
    /// Alive, but in another mode (a human or a failsafe steers).
    NotGuided { mode: u32 },
    /// Alive and in GUIDED, but disarmed: it would not move.
    Disarmed,
    /// Alive, armed and in GUIDED: it follows our waypoints.
    Guided,
}

/// Something the operator should read in the log (in the event log, as
/// `{"helm": {"from": "guided", "to": "lost"}}` and so on).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AutopilotEvent {
    /// Our autopilot, the first time it is heard.
    Found { system: u8, component: u8 },
    /// An autopilot that is not ours (another boat's, forwarded by ours):
    /// ignored. Said once per system.
    OtherAutopilot { system: u8, component: u8, ours: u8 },
    /// The helm changed hands.
    Helm { from: Helm, to: Helm },
    /// The autopilot has not echoed the waypoint we send (`echoed`: the
    /// target it reports instead, if any).
    NotTaking {
        cell: Cell,
        echoed: Option<(f64, f64)>,
        system_id: u8,
        autopilot: u8,
    },
    /// It echoes our waypoint (the first time, or again after `NotTaking`).
    Taking { cell: Cell },
    /// No GPS fix (`fix_type`: GPS_RAW_INT's; `None`: the position reads
    /// 0°, 0°): positions are not used until one.
    NoFix { fix_type: Option<u8> },
    /// A fix again.
    FixBack,
    /// A fix outside the map (used as no fix).
    OffMap { lat: f64, lon: f64 },
    /// The autopilot's clock went back: it rebooted.
    Rebooted { uptime_ms: u32 },
    /// The charge read rose: the lower one is kept (a consumed-current
    /// monitor restarts at full when the autopilot reboots).
    ChargeRose { reads: u8, kept: u8 },
    /// A message could not be sent.
    SendFailed(String),
}

fn cell_text(c: Cell) -> String {
    format!("({}, {})", c.row, c.col)
}

impl fmt::Display for AutopilotEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AutopilotEvent::Found { system, component } => {
                write!(f, "autopilot found: system {system}, component {component}")
            }
            AutopilotEvent::OtherAutopilot {
                system,
                component,
                ours,
            } => write!(
                f,
                "autopilot of system {system} (component {component}) heard, ignored: ours is system {ours} ([autopilot] target_system, else system_id; a companion computer shares its vehicle's MAV_SYSID)"
            ),
            AutopilotEvent::Helm { from, to } => match to {
                Helm::Guided if *from == Helm::NotHeard => {
                    write!(f, "autopilot in GUIDED, armed: commanding")
                }
                Helm::Guided => write!(
                    f,
                    "AUTOPILOT BACK IN GUIDED, armed: commanding again (was {from:?})"
                ),
                Helm::Lost => write!(f, "AUTOPILOT LOST (no HEARTBEAT): holding, not commanding"),
                Helm::NotGuided { mode } => write!(
                    f,
                    "AUTOPILOT NOT IN GUIDED (mode {mode}): holding, not commanding"
                ),
                Helm::Disarmed => write!(
                    f,
                    "AUTOPILOT DISARMED (in GUIDED): not commanding; the waypoint goes again on arming"
                ),
                Helm::NotHeard => write!(f, "autopilot not heard"),
            },
            AutopilotEvent::NotTaking {
                cell,
                echoed: Some((lat, lon)),
                ..
            } => write!(
                f,
                "AUTOPILOT STEERING ELSEWHERE: it reports target {lat:.7}, {lon:.7}, not our waypoint {}",
                cell_text(*cell)
            ),
            AutopilotEvent::NotTaking {
                cell,
                echoed: None,
                system_id,
                autopilot,
            } => {
                write!(
                    f,
                    "AUTOPILOT NOT TAKING OUR WAYPOINTS: {} sent, no target echoed (POSITION_TARGET_GLOBAL_INT)",
                    cell_text(*cell)
                )?;
                if system_id != autopilot {
                    write!(
                        f,
                        "; we send as system {system_id}, the autopilot is system {autopilot}: ArduPilot with MAV_OPTIONS bit 0 takes commands only from its own system id and the GCS's (set [autopilot] system_id = {autopilot})"
                    )
                } else {
                    write!(
                        f,
                        "; or it reports no targets on this link (raise MAVn_EXT_STAT, or set [autopilot] confirm_within_ms = 0)"
                    )
                }
            }
            AutopilotEvent::Taking { cell } => {
                write!(f, "autopilot steering to our waypoint {}", cell_text(*cell))
            }
            AutopilotEvent::NoFix { fix_type: Some(t) } => {
                write!(f, "NO GPS FIX (fix type {t}): positions not used")
            }
            AutopilotEvent::NoFix { fix_type: None } => {
                write!(f, "NO GPS FIX (position reads 0, 0): positions not used")
            }
            AutopilotEvent::FixBack => write!(f, "GPS fix back"),
            AutopilotEvent::OffMap { lat, lon } => {
                write!(f, "position {lat:.7}, {lon:.7} is outside the map: no fix")
            }
            AutopilotEvent::Rebooted { uptime_ms } => {
                write!(f, "AUTOPILOT REBOOTED (up {} s)", uptime_ms / 1000)
            }
            AutopilotEvent::ChargeRose { reads, kept } => write!(
                f,
                "battery reads {reads} %, up from {kept} %: keeping {kept} % (an analog monitor restarts at full when the autopilot reboots)"
            ),
            AutopilotEvent::SendFailed(e) => write!(f, "MAVLink send failed: {e}"),
        }
    }
}

/// Counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AutopilotStats {
    pub heartbeats: u32,
    pub positions: u32,
    pub batteries: u32,
    pub commands_sent: u32,
    /// Waypoints the agent gave while the autopilot was lost, disarmed or
    /// not in GUIDED (kept, sent when it is back).
    pub commands_held: u32,
    /// Target echoes (POSITION_TARGET_GLOBAL_INT) of our waypoint.
    pub echoes: u32,
    /// Messages from other systems, or from ours that we do not use.
    pub ignored: u32,
    pub read_errors: u32,
    pub send_errors: u32,
    /// Operator messages (STATUSTEXT) sent, and dropped by the rate limit.
    pub statustexts: u32,
    pub statustexts_dropped: u32,
}

/// The autopilot as we know it, without I/O: its parts, the settings they
/// share, the events for the operator and the counters.
#[derive(Debug, Clone)]
pub struct AutopilotState {
    pub settings: AutopilotSettings,
    link: link::Link,
    health: health::Health,
    position: position::Position,
    waypoints: waypoints::Waypoints,
    battery: battery::Battery,
    reporting: reporting::Reporting,
    pub(super) events: VecDeque<AutopilotEvent>,
    pub stats: AutopilotStats,
}

impl AutopilotState {
    /// The state for a `rows × cols` map laid on Earth by `frame`.
    pub fn new(
        settings: AutopilotSettings,
        frame: GeoFrame,
        rows: usize,
        cols: usize,
    ) -> AutopilotState {
        AutopilotState {
            position: position::Position::new(frame, rows, cols, settings.border_band_m),
            settings,
            link: link::Link::default(),
            health: health::Health::default(),
            waypoints: waypoints::Waypoints::default(),
            battery: battery::Battery::default(),
            reporting: reporting::Reporting::default(),
            events: VecDeque::new(),
            stats: AutopilotStats::default(),
        }
    }

    /// The autopilot's (system, component), once heard.
    pub fn target(&self) -> Option<(u8, u8)> {
        self.link.target
    }

    /// The system id our autopilot must have: `target_system`, else ours
    /// (a companion computer shares its vehicle's system id).
    pub fn our_autopilot(&self) -> u8 {
        self.settings
            .target_system
            .unwrap_or(self.settings.system_id)
    }

    /// The helm as last reported (by [`AutopilotState::update`]).
    pub fn helm(&self) -> Helm {
        self.health.helm
    }

    /// The last waypoint the agent gave.
    pub fn waypoint(&self) -> Option<Cell> {
        self.waypoints.waypoint
    }

    /// The last waypoint sent to the autopilot, and whether it echoed it.
    pub fn last_sent(&self) -> Option<(Cell, bool)> {
        self.waypoints.last_sent()
    }

    /// Whether the autopilot takes our waypoints (`None`: not known yet).
    pub fn taking(&self) -> Option<bool> {
        self.waypoints.taking
    }

    pub fn pop_event(&mut self) -> Option<AutopilotEvent> {
        self.events.pop_front()
    }

    /// Takes one message received at `now_ms`, to the part it is for.
    pub fn handle(&mut self, now_ms: u64, header: &mavlink::MavHeader, message: &MavMessage) {
        let Ok(system) = u8::try_from(header.system_id) else {
            self.stats.ignored += 1;
            return;
        };
        let from = (system, header.component_id);
        if let MavMessage::HEARTBEAT(h) = message {
            let ours = self.our_autopilot();
            if self.link.heartbeat(now_ms, from, h, ours, &mut self.events) {
                self.stats.heartbeats += 1;
                self.health.heartbeat(h, self.settings.guided_mode);
            } else {
                self.stats.ignored += 1;
            }
            return;
        }
        if !self.link.is_ours(from) {
            self.stats.ignored += 1;
            return;
        }
        match message {
            MavMessage::GLOBAL_POSITION_INT(p) => {
                self.stats.positions += 1;
                self.position.global_position(now_ms, p, &mut self.events);
            }
            MavMessage::GPS_RAW_INT(g) => self.position.gps_raw(g.fix_type),
            MavMessage::POSITION_TARGET_GLOBAL_INT(t) => {
                let (lat, lon) = (f64::from(t.lat_int) * 1e-7, f64::from(t.lon_int) * 1e-7);
                if self
                    .waypoints
                    .echo(lat, lon, &self.position.frame, &mut self.events)
                {
                    self.stats.echoes += 1;
                }
            }
            MavMessage::BATTERY_STATUS(b) if b.id == 0 => {
                self.stats.batteries += 1;
                self.battery.battery_status(b);
            }
            MavMessage::SYS_STATUS(s) => self.battery.sys_status(s),
            _ => self.stats.ignored += 1,
        }
    }

    /// Re-evaluates the helm at `now_ms` (a change is an event, and a
    /// return to GUIDED makes the waypoint due at once), and whether the
    /// autopilot takes what we send.
    pub fn update(&mut self, now_ms: u64) {
        self.reporting.uptime(now_ms);
        let alive = self.link.alive(now_ms, self.settings.lost_after_ms);
        let helm = self.health.helm_now(alive, self.settings.guided_mode);
        if helm != self.health.helm {
            if helm != Helm::NotHeard {
                self.events.push_back(AutopilotEvent::Helm {
                    from: self.health.helm,
                    to: helm,
                });
            }
            self.waypoints.helm_changed();
            self.health.helm = helm;
        }
        if let (Helm::Guided, Some((autopilot, _))) = (self.health.helm, self.link.target) {
            self.waypoints.check_taken(
                now_ms,
                self.settings.confirm_within_ms,
                autopilot,
                self.settings.system_id,
                &self.position.frame,
                &mut self.events,
            );
        }
    }

    /// The cell the boat is in at `now_ms` (`None`: no fresh GPS fix on
    /// the map; the rules are [`position`]'s).
    pub fn position(&mut self, now_ms: u64) -> Option<Cell> {
        self.position
            .cell(now_ms, self.settings.lost_after_ms, &mut self.events)
    }

    /// The boat's fix in latitude/longitude × 10⁷ while it is one (the
    /// rules of [`AutopilotState::position`]; call that first each turn).
    pub fn fix(&self, now_ms: u64) -> Option<crate::no_heap::water::sample::LatLonE7> {
        let (lat, lon) = self.position.fix(now_ms, self.settings.lost_after_ms)?;
        crate::no_heap::water::sample::LatLonE7::new(
            (lat * 1e7).round() as i32,
            (lon * 1e7).round() as i32,
        )
    }

    /// The charge the boat believes (`None`: the autopilot reports none;
    /// the rules are [`battery`]'s).
    pub fn charge(&mut self) -> Option<Charge> {
        self.battery.charge(&self.settings, &mut self.events)
    }

    /// The agent's waypoint; a new one is due at once (if we command).
    pub fn set_waypoint(&mut self, cell: Cell) {
        if self.waypoints.set(cell) && self.health.helm != Helm::Guided {
            self.stats.commands_held += 1;
        }
    }

    /// Queues an operator message (STATUSTEXT, to the ground station
    /// through the autopilot): at most one a second goes, the same text
    /// at most once in 30 s, and at most 8 wait (more are dropped, counted).
    pub fn say(&mut self, now_ms: u64, severity: MavSeverity, text: &str) {
        self.reporting.say(now_ms, severity, text, &mut self.stats);
    }

    /// Queues a value for the ground station (NAMED_VALUE_INT, name at
    /// most 10 characters), sent with the next [`AutopilotState::outgoing`].
    pub fn tell(&mut self, name: &'static str, value: i32) {
        self.reporting.tell(name, value);
    }

    /// Queues a measured value for the ground station (NAMED_VALUE_FLOAT,
    /// name at most 10 characters), sent with the next outgoing.
    pub fn tell_float(&mut self, name: &'static str, value: f32) {
        self.reporting.tell_float(name, value);
    }

    /// What to send at `now_ms`: our HEARTBEAT when due, the operator's
    /// messages, and the waypoint when due and the autopilot is in GUIDED.
    pub fn outgoing(&mut self, now_ms: u64, out: &mut Vec<MavMessage>) {
        self.reporting.outgoing(
            now_ms,
            self.settings.heartbeat_every_ms,
            self.link.target.is_some(),
            &mut self.stats,
            out,
        );
        let Some((system, component)) = self.link.target else {
            return;
        };
        let Some(cell) =
            self.waypoints
                .due(now_ms, self.health.helm, self.settings.resend_every_ms)
        else {
            return;
        };
        self.stats.commands_sent += 1;
        let (lat, lon) = self.position.frame.centre(cell);
        out.push(MavMessage::SET_POSITION_TARGET_GLOBAL_INT(
            SET_POSITION_TARGET_GLOBAL_INT_DATA {
                time_boot_ms: self.reporting.uptime(now_ms),
                lat_int: degrees_e7(lat),
                lon_int: degrees_e7(lon),
                alt: 0.0,
                type_mask: position_only(),
                target_system: system,
                target_component: component,
                coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                ..Default::default()
            },
        ));
    }

    /// The header of what we send.
    pub fn header(&self) -> MavHeader {
        MavHeader {
            system_id: u32::from(self.settings.system_id),
            component_id: self.settings.component_id,
            sequence: 0,
        }
    }
}

/// Degrees as MAVLink's degE7 integers.
pub fn degrees_e7(deg: f64) -> i32 {
    libm::round(deg * 1e7) as i32
}

/// The type mask of a position-only target.
pub fn position_only() -> PositionTargetTypemask {
    use PositionTargetTypemask as T;
    T::POSITION_TARGET_TYPEMASK_VX_IGNORE
        | T::POSITION_TARGET_TYPEMASK_VY_IGNORE
        | T::POSITION_TARGET_TYPEMASK_VZ_IGNORE
        | T::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | T::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | T::POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | T::POSITION_TARGET_TYPEMASK_YAW_IGNORE
        | T::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
}
