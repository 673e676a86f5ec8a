//! The autopilot as the boat knows it, without I/O: which system is ours,
//! who has the helm, where we are, how much charge is left, what to send
//! and when.

use std::collections::VecDeque;
use std::fmt;

use mavlink::MavHeader;
use mavlink::dialects::ardupilotmega::{
    HEARTBEAT_DATA, MavAutopilot, MavFrame, MavMessage, MavModeFlag, MavState, MavType,
    PositionTargetTypemask, SET_POSITION_TARGET_GLOBAL_INT_DATA,
};
use protocol::Cell;

use super::settings::AutopilotSettings;
use crate::core::ports::Charge;
use crate::core::world::geo::{CellTracker, GeoFrame};

/// Who has the helm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Helm {
    /// No autopilot heard since boot.
    NotHeard,
    /// Our autopilot stopped sending HEARTBEATs.
    Lost,
    /// Alive, but in another mode (a human or a failsafe steers).
    NotGuided { mode: u32 },
    /// Alive and in GUIDED: it follows our waypoints.
    Guided,
}

/// Something the operator should read in the log.
#[derive(Debug, Clone, PartialEq)]
pub enum AutopilotEvent {
    /// Our autopilot, the first time it is heard.
    Found { system: u8, component: u8 },
    /// The helm changed hands.
    Helm { from: Helm, to: Helm },
    /// A fix outside the map (used as no fix).
    OffMap { lat: f64, lon: f64 },
    /// A message could not be sent.
    SendFailed(String),
}

impl fmt::Display for AutopilotEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AutopilotEvent::Found { system, component } => {
                write!(f, "autopilot found: system {system}, component {component}")
            }
            AutopilotEvent::Helm { from, to } => match to {
                Helm::Guided if *from == Helm::NotHeard => {
                    write!(f, "autopilot in GUIDED: commanding")
                }
                Helm::Guided => write!(
                    f,
                    "AUTOPILOT BACK IN GUIDED: commanding again (was {from:?})"
                ),
                Helm::Lost => write!(f, "AUTOPILOT LOST (no HEARTBEAT): holding, not commanding"),
                Helm::NotGuided { mode } => write!(
                    f,
                    "AUTOPILOT NOT IN GUIDED (mode {mode}): holding, not commanding"
                ),
                Helm::NotHeard => write!(f, "autopilot not heard"),
            },
            AutopilotEvent::OffMap { lat, lon } => {
                write!(f, "position {lat:.7}, {lon:.7} is outside the map: no fix")
            }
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
    /// Waypoints the agent gave while the autopilot was lost or not in
    /// GUIDED (kept, sent when it is back).
    pub commands_held: u32,
    /// Messages from other systems, or from ours that we do not use.
    pub ignored: u32,
    pub read_errors: u32,
    pub send_errors: u32,
}

#[derive(Debug, Clone, Copy)]
struct Battery {
    /// Percent, -1 unknown.
    remaining: i8,
    /// Seconds, 0 unknown.
    time_remaining_s: i32,
}

/// The autopilot as we know it, without I/O.
#[derive(Debug, Clone)]
pub struct AutopilotState {
    pub settings: AutopilotSettings,
    frame: GeoFrame,
    rows: usize,
    cols: usize,
    tracker: CellTracker,
    target: Option<(u8, u8)>,
    heartbeat_at: Option<u64>,
    mode: u32,
    fix: Option<(u64, f64, f64)>,
    off_map: bool,
    battery: Option<Battery>,
    /// SYS_STATUS's percentage, used when no BATTERY_STATUS comes.
    sys_remaining: Option<i8>,
    waypoint: Option<Cell>,
    /// When the waypoint was last sent (`None`: due now).
    sent_at: Option<u64>,
    heartbeat_sent_at: Option<u64>,
    helm: Helm,
    boot_ms: Option<u64>,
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
            tracker: CellTracker::new(settings.border_band_m),
            settings,
            frame,
            rows,
            cols,
            target: None,
            heartbeat_at: None,
            mode: 0,
            fix: None,
            off_map: false,
            battery: None,
            sys_remaining: None,
            waypoint: None,
            sent_at: None,
            heartbeat_sent_at: None,
            helm: Helm::NotHeard,
            boot_ms: None,
            events: VecDeque::new(),
            stats: AutopilotStats::default(),
        }
    }

    /// The autopilot's (system, component), once heard.
    pub fn target(&self) -> Option<(u8, u8)> {
        self.target
    }

    /// Who has the helm at `now_ms`.
    pub fn helm_at(&self, now_ms: u64) -> Helm {
        match self.heartbeat_at {
            None => Helm::NotHeard,
            Some(at) if now_ms.saturating_sub(at) > self.settings.lost_after_ms => Helm::Lost,
            Some(_) if self.mode != self.settings.guided_mode => {
                Helm::NotGuided { mode: self.mode }
            }
            Some(_) => Helm::Guided,
        }
    }

    /// The helm as last reported (by [`AutopilotState::update`]).
    pub fn helm(&self) -> Helm {
        self.helm
    }

    /// The last waypoint the agent gave.
    pub fn waypoint(&self) -> Option<Cell> {
        self.waypoint
    }

    pub fn pop_event(&mut self) -> Option<AutopilotEvent> {
        self.events.pop_front()
    }

    /// Takes one message received at `now_ms`.
    pub fn handle(&mut self, now_ms: u64, header: &MavHeader, message: &MavMessage) {
        let Ok(system) = u8::try_from(header.system_id) else {
            self.stats.ignored += 1;
            return;
        };
        let from = (system, header.component_id);
        if let MavMessage::HEARTBEAT(h) = message {
            let is_autopilot = h.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
                && !matches!(
                    h.mavtype,
                    MavType::MAV_TYPE_GCS | MavType::MAV_TYPE_ONBOARD_CONTROLLER
                );
            if self.target.is_none()
                && is_autopilot
                && self.settings.target_system.is_none_or(|t| t == system)
            {
                self.target = Some(from);
                self.events.push_back(AutopilotEvent::Found {
                    system,
                    component: from.1,
                });
            }
            if self.target == Some(from) {
                self.stats.heartbeats += 1;
                self.heartbeat_at = Some(now_ms);
                self.mode = h.custom_mode;
                return;
            }
            self.stats.ignored += 1;
            return;
        }
        if self.target != Some(from) {
            self.stats.ignored += 1;
            return;
        }
        match message {
            MavMessage::GLOBAL_POSITION_INT(p) => {
                self.stats.positions += 1;
                self.fix = Some((now_ms, f64::from(p.lat) * 1e-7, f64::from(p.lon) * 1e-7));
            }
            MavMessage::BATTERY_STATUS(b) if b.id == 0 => {
                self.stats.batteries += 1;
                self.battery = Some(Battery {
                    remaining: b.battery_remaining,
                    time_remaining_s: b.time_remaining,
                });
            }
            MavMessage::SYS_STATUS(s) => self.sys_remaining = Some(s.battery_remaining),
            _ => self.stats.ignored += 1,
        }
    }

    /// Re-evaluates the helm at `now_ms`; a change is an event, and a
    /// return to GUIDED makes the waypoint due at once.
    pub fn update(&mut self, now_ms: u64) {
        self.boot_ms.get_or_insert(now_ms);
        let helm = self.helm_at(now_ms);
        if helm != self.helm {
            if helm != Helm::NotHeard {
                self.events.push_back(AutopilotEvent::Helm {
                    from: self.helm,
                    to: helm,
                });
            }
            if helm == Helm::Guided {
                self.sent_at = None;
            }
            self.helm = helm;
        }
    }

    /// The cell the boat is in at `now_ms` (`None`: no fresh fix on the map).
    pub fn position(&mut self, now_ms: u64) -> Option<Cell> {
        let (at, lat, lon) = self.fix?;
        if now_ms.saturating_sub(at) > self.settings.lost_after_ms {
            return None;
        }
        let cell = self.tracker.update(&self.frame, lat, lon);
        match cell {
            Some(c) if usize::from(c.row) < self.rows && usize::from(c.col) < self.cols => {
                self.off_map = false;
                Some(c)
            }
            _ => {
                if !self.off_map {
                    self.events.push_back(AutopilotEvent::OffMap { lat, lon });
                }
                self.off_map = true;
                None
            }
        }
    }

    /// The charge (`None`: the autopilot reports none).
    pub fn charge(&self) -> Option<Charge> {
        let (remaining, time_s) = match (self.battery, self.sys_remaining) {
            (Some(b), _) => (b.remaining, b.time_remaining_s),
            (None, Some(r)) => (r, 0),
            (None, None) => return None,
        };
        // -1 is "unknown" in MAVLink; anything outside 0..=100 is not a
        // charge either (a buggy or hostile monitor), never clamped into one.
        let percent = u8::try_from(remaining).ok().filter(|&p| p <= 100)?;
        let steps = if time_s > 0 {
            time_s as u64 * 1000 / self.settings.step_ms.max(1)
        } else {
            u64::from(percent) * u64::from(self.settings.full_battery_steps) / 100
        };
        let steps_left = u32::try_from(steps).unwrap_or(u32::MAX);
        Some(Charge {
            percent,
            steps_left,
        })
    }

    /// The agent's waypoint; a new one is due at once (if we command).
    pub fn set_waypoint(&mut self, cell: Cell) {
        if self.waypoint != Some(cell) {
            self.sent_at = None;
            if self.helm != Helm::Guided {
                self.stats.commands_held += 1;
            }
        }
        self.waypoint = Some(cell);
    }

    /// What to send at `now_ms`: our HEARTBEAT when due, and the waypoint
    /// when due and the autopilot is in GUIDED.
    pub fn outgoing(&mut self, now_ms: u64, out: &mut Vec<MavMessage>) {
        let due =
            |at: Option<u64>, every: u64| at.is_none_or(|t| now_ms.saturating_sub(t) >= every);
        if due(self.heartbeat_sent_at, self.settings.heartbeat_every_ms) {
            self.heartbeat_sent_at = Some(now_ms);
            out.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        let (Some(cell), Some((system, component))) = (self.waypoint, self.target) else {
            return;
        };
        if self.helm != Helm::Guided || !due(self.sent_at, self.settings.resend_every_ms) {
            return;
        }
        self.sent_at = Some(now_ms);
        self.stats.commands_sent += 1;
        let (lat, lon) = self.frame.centre(cell);
        let boot = self.boot_ms.unwrap_or(now_ms);
        out.push(MavMessage::SET_POSITION_TARGET_GLOBAL_INT(
            SET_POSITION_TARGET_GLOBAL_INT_DATA {
                time_boot_ms: now_ms.wrapping_sub(boot) as u32,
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
