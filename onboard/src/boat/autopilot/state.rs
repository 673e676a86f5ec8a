//! The autopilot as the boat knows it, without I/O: which system is ours,
//! who has the helm, whether it takes our waypoints, where we are, how much
//! charge is left, what to send and when.

use std::collections::VecDeque;
use std::fmt;

use mavlink::MavHeader;
use mavlink::dialects::ardupilotmega::{
    GpsFixType, HEARTBEAT_DATA, MavAutopilot, MavFrame, MavMessage, MavModeFlag, MavSeverity,
    MavState, MavType, NAMED_VALUE_INT_DATA, PositionTargetTypemask,
    SET_POSITION_TARGET_GLOBAL_INT_DATA, STATUSTEXT_DATA,
};
use protocol::Cell;

use super::settings::{AutopilotSettings, ChargeSource};
use crate::no_heap::ports::Charge;
use crate::no_heap::world::geo::{CellTracker, GeoFrame};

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

#[derive(Debug, Clone, Copy)]
struct Battery {
    /// Percent, -1 unknown.
    remaining: i8,
    /// Seconds, 0 unknown.
    time_remaining_s: i32,
}

/// The waypoint as last sent while in GUIDED.
#[derive(Debug, Clone, Copy)]
struct Sent {
    cell: Cell,
    first_at: u64,
    confirmed: bool,
}

/// At most this many operator messages wait; more are dropped (counted).
const STATUS_QUEUE: usize = 8;
/// One operator message per this many ms at most; the same text at most
/// once per [`STATUS_REPEAT_MS`].
const STATUS_EVERY_MS: u64 = 1_000;
const STATUS_REPEAT_MS: u64 = 30_000;

/// The autopilot as we know it, without I/O.
#[derive(Debug, Clone)]
pub struct AutopilotState {
    pub settings: AutopilotSettings,
    frame: GeoFrame,
    rows: usize,
    cols: usize,
    tracker: CellTracker,
    target: Option<(u8, u8)>,
    /// Systems whose (foreign) autopilot was reported, one bit each.
    others: [u64; 4],
    heartbeat_at: Option<u64>,
    mode: u32,
    armed: bool,
    /// HEARTBEATs in a row in GUIDED, armed.
    guided_beats: u8,
    fix: Option<(u64, f64, f64)>,
    /// The last GPS_RAW_INT fix type.
    gps_fix: Option<GpsFixType>,
    no_fix: bool,
    off_map: bool,
    /// The autopilot's uptime in its last GLOBAL_POSITION_INT.
    uptime_ms: Option<u32>,
    battery: Option<Battery>,
    /// SYS_STATUS's percentage (used when no BATTERY_STATUS comes) and
    /// voltage (mV, `u16::MAX`: not sent).
    sys_remaining: Option<i8>,
    sys_voltage_mv: Option<u16>,
    /// The lowest charge read: a battery does not charge on the water.
    charge_floor: Option<u8>,
    charge_rose: bool,
    waypoint: Option<Cell>,
    sent: Option<Sent>,
    /// The last target the autopilot reported (lat, lon).
    echo: Option<(f64, f64)>,
    /// Whether the autopilot takes our waypoints, as last said.
    taking: Option<bool>,
    /// When the waypoint was last sent (`None`: due now).
    sent_at: Option<u64>,
    heartbeat_sent_at: Option<u64>,
    helm: Helm,
    boot_ms: Option<u64>,
    status: VecDeque<(MavSeverity, String)>,
    status_sent_at: Option<u64>,
    status_recent: VecDeque<(u64, String)>,
    named: Vec<(&'static str, i32)>,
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
            others: [0; 4],
            heartbeat_at: None,
            mode: 0,
            armed: false,
            guided_beats: 0,
            fix: None,
            gps_fix: None,
            no_fix: false,
            off_map: false,
            uptime_ms: None,
            battery: None,
            sys_remaining: None,
            sys_voltage_mv: None,
            charge_floor: None,
            charge_rose: false,
            waypoint: None,
            sent: None,
            echo: None,
            taking: None,
            sent_at: None,
            heartbeat_sent_at: None,
            helm: Helm::NotHeard,
            boot_ms: None,
            status: VecDeque::new(),
            status_sent_at: None,
            status_recent: VecDeque::new(),
            named: Vec::new(),
            events: VecDeque::new(),
            stats: AutopilotStats::default(),
        }
    }

    /// The autopilot's (system, component), once heard.
    pub fn target(&self) -> Option<(u8, u8)> {
        self.target
    }

    /// The system id our autopilot must have: `target_system`, else ours
    /// (a companion computer shares its vehicle's system id).
    pub fn our_autopilot(&self) -> u8 {
        self.settings
            .target_system
            .unwrap_or(self.settings.system_id)
    }

    /// Who has the helm at `now_ms`, from what was last heard (GUIDED
    /// counts only once it has held for [`SETTLE_HEARTBEATS`]).
    fn helm_at(&self, now_ms: u64) -> Helm {
        match self.heartbeat_at {
            None => Helm::NotHeard,
            Some(at) if now_ms.saturating_sub(at) > self.settings.lost_after_ms => Helm::Lost,
            Some(_) if self.mode != self.settings.guided_mode => {
                Helm::NotGuided { mode: self.mode }
            }
            Some(_) if !self.armed => Helm::Disarmed,
            Some(_) if self.guided_beats < SETTLE_HEARTBEATS => self.helm,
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

    /// The last waypoint sent to the autopilot, and whether it echoed it.
    pub fn last_sent(&self) -> Option<(Cell, bool)> {
        self.sent.map(|s| (s.cell, s.confirmed))
    }

    /// Whether the autopilot takes our waypoints (`None`: not known yet).
    pub fn taking(&self) -> Option<bool> {
        self.taking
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
            self.heartbeat(now_ms, from, h);
            return;
        }
        if self.target != Some(from) {
            self.stats.ignored += 1;
            return;
        }
        match message {
            MavMessage::GLOBAL_POSITION_INT(p) => {
                self.stats.positions += 1;
                if self.uptime_ms.is_some_and(|u| p.time_boot_ms < u) {
                    self.events.push_back(AutopilotEvent::Rebooted {
                        uptime_ms: p.time_boot_ms,
                    });
                }
                self.uptime_ms = Some(p.time_boot_ms);
                self.fix = Some((now_ms, f64::from(p.lat) * 1e-7, f64::from(p.lon) * 1e-7));
            }
            MavMessage::GPS_RAW_INT(g) => self.gps_fix = Some(g.fix_type),
            MavMessage::POSITION_TARGET_GLOBAL_INT(t) => {
                let (lat, lon) = (f64::from(t.lat_int) * 1e-7, f64::from(t.lon_int) * 1e-7);
                self.echo = Some((lat, lon));
                let Some(sent) = &mut self.sent else {
                    return;
                };
                if self.frame.cell_at(lat, lon) != Some(sent.cell) {
                    return;
                }
                self.stats.echoes += 1;
                if !sent.confirmed {
                    sent.confirmed = true;
                    if self.taking != Some(true) {
                        self.taking = Some(true);
                        let cell = sent.cell;
                        self.events.push_back(AutopilotEvent::Taking { cell });
                    }
                }
            }
            MavMessage::BATTERY_STATUS(b) if b.id == 0 => {
                self.stats.batteries += 1;
                self.battery = Some(Battery {
                    remaining: b.battery_remaining,
                    time_remaining_s: b.time_remaining,
                });
            }
            MavMessage::SYS_STATUS(s) => {
                self.sys_remaining = Some(s.battery_remaining);
                self.sys_voltage_mv = Some(s.voltage_battery);
            }
            _ => self.stats.ignored += 1,
        }
    }

    fn heartbeat(&mut self, now_ms: u64, from: (u8, u8), h: &HEARTBEAT_DATA) {
        let is_autopilot = h.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
            && !matches!(
                h.mavtype,
                MavType::MAV_TYPE_GCS | MavType::MAV_TYPE_ONBOARD_CONTROLLER
            );
        let (system, component) = from;
        if self.target.is_none() && is_autopilot && system == self.our_autopilot() {
            self.target = Some(from);
            self.events
                .push_back(AutopilotEvent::Found { system, component });
        }
        if self.target == Some(from) {
            self.stats.heartbeats += 1;
            self.heartbeat_at = Some(now_ms);
            self.mode = h.custom_mode;
            self.armed = h
                .base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
            self.guided_beats = if self.mode == self.settings.guided_mode && self.armed {
                self.guided_beats.saturating_add(1)
            } else {
                0
            };
            return;
        }
        self.stats.ignored += 1;
        let (word, bit) = (usize::from(system / 64), system % 64);
        if is_autopilot
            && self.target.map(|t| t.0) != Some(system)
            && (self.others[word] >> bit) & 1 == 0
        {
            self.others[word] |= 1 << bit;
            self.events.push_back(AutopilotEvent::OtherAutopilot {
                system,
                component,
                ours: self.our_autopilot(),
            });
        }
    }

    /// Re-evaluates the helm at `now_ms` (a change is an event, and a
    /// return to GUIDED makes the waypoint due at once), and whether the
    /// autopilot takes what we send.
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
            // In GUIDED again: the waypoint goes at once, and its echo is
            // awaited afresh (ArduPilot forgets its target out of GUIDED).
            self.sent_at = None;
            self.sent = None;
            self.helm = helm;
        }
        let within = self.settings.confirm_within_ms;
        if let (Helm::Guided, Some(s), Some((autopilot, _))) = (self.helm, self.sent, self.target)
            && within > 0
            && !s.confirmed
            && now_ms.saturating_sub(s.first_at) >= within
            && self.taking != Some(false)
        {
            self.taking = Some(false);
            let echoed = self
                .echo
                .filter(|&(lat, lon)| self.frame.cell_at(lat, lon) != Some(s.cell));
            self.events.push_back(AutopilotEvent::NotTaking {
                cell: s.cell,
                echoed,
                system_id: self.settings.system_id,
                autopilot,
            });
        }
    }

    /// The cell the boat is in at `now_ms` (`None`: no fresh GPS fix on
    /// the map). A fix is a GLOBAL_POSITION_INT younger than
    /// `lost_after_ms`, not at 0°, 0° (what ArduPilot reports before its
    /// first fix), while the last GPS_RAW_INT (if any came) says 3D or
    /// better.
    pub fn position(&mut self, now_ms: u64) -> Option<Cell> {
        let (at, lat, lon) = self.fix?;
        if now_ms.saturating_sub(at) > self.settings.lost_after_ms {
            return None;
        }
        let gps = self
            .gps_fix
            .filter(|&t| (t as u8) < GpsFixType::GPS_FIX_TYPE_3D_FIX as u8);
        if gps.is_some() || (lat == 0.0 && lon == 0.0) {
            if !self.no_fix {
                self.no_fix = true;
                self.events.push_back(AutopilotEvent::NoFix {
                    fix_type: gps.map(|t| t as u8),
                });
            }
            return None;
        }
        if self.no_fix {
            self.no_fix = false;
            self.events.push_back(AutopilotEvent::FixBack);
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

    /// The charge the boat believes (`None`: the autopilot reports none):
    /// from [`ChargeSource`], never above the lowest read so far (a rise
    /// is an event, once).
    pub fn charge(&mut self) -> Option<Charge> {
        let (read, time_s) = self.charge_read()?;
        let percent = match self.charge_floor {
            Some(floor) if read > floor => {
                if !self.charge_rose && read >= floor.saturating_add(5) {
                    self.charge_rose = true;
                    self.events.push_back(AutopilotEvent::ChargeRose {
                        reads: read,
                        kept: floor,
                    });
                }
                floor
            }
            _ => {
                self.charge_rose = false;
                read
            }
        };
        self.charge_floor = Some(percent);
        let steps = match time_s {
            Some(t) if percent == read => t * 1000 / self.settings.step_ms.max(1),
            _ => u64::from(percent) * u64::from(self.settings.full_battery_steps) / 100,
        };
        let steps_left = u32::try_from(steps).unwrap_or(u32::MAX);
        Some(Charge {
            percent,
            steps_left,
        })
    }

    /// The charge as read now, in percent, and the autopilot's time left
    /// (seconds) where it gives one.
    fn charge_read(&self) -> Option<(u8, Option<u64>)> {
        if let ChargeSource::Voltage {
            cells,
            empty_mv,
            full_mv,
        } = self.settings.charge
        {
            let total = self.sys_voltage_mv.filter(|&v| v != u16::MAX)?;
            let per_cell = u32::from(total) / u32::from(cells.max(1));
            let (empty, full) = (u32::from(empty_mv), u32::from(full_mv));
            let span = full.saturating_sub(empty).max(1);
            let percent = per_cell.saturating_sub(empty).min(span) * 100 / span;
            return Some((percent as u8, None));
        }
        let (remaining, time_s) = match (self.battery, self.sys_remaining) {
            (Some(b), _) => (b.remaining, b.time_remaining_s),
            (None, Some(r)) => (r, 0),
            (None, None) => return None,
        };
        // -1 is "unknown" in MAVLink; anything outside 0..=100 is not a
        // charge either (a buggy or hostile monitor), never clamped into one.
        let percent = u8::try_from(remaining).ok().filter(|&p| p <= 100)?;
        // 0 s is "unknown" (an analog monitor sends it), not "empty".
        let time_s = u64::try_from(time_s).ok().filter(|&t| t > 0);
        Some((percent, time_s))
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

    /// Queues an operator message (STATUSTEXT, to the ground station
    /// through the autopilot): at most one a second goes, the same text
    /// at most once in 30 s, and at most 8 wait (more are dropped, counted).
    pub fn say(&mut self, now_ms: u64, severity: MavSeverity, text: &str) {
        let text: String = text.chars().filter(char::is_ascii).take(50).collect();
        while self
            .status_recent
            .front()
            .is_some_and(|(at, _)| now_ms.saturating_sub(*at) >= STATUS_REPEAT_MS)
        {
            self.status_recent.pop_front();
        }
        if self.status_recent.iter().any(|(_, t)| *t == text) {
            return;
        }
        if self.status.len() >= STATUS_QUEUE {
            self.stats.statustexts_dropped += 1;
            return;
        }
        self.status_recent.push_back((now_ms, text.clone()));
        self.status.push_back((severity, text));
    }

    /// Queues a value for the ground station (NAMED_VALUE_INT, name at
    /// most 10 characters), sent with the next [`AutopilotState::outgoing`].
    pub fn tell(&mut self, name: &'static str, value: i32) {
        self.named.retain(|(n, _)| *n != name);
        self.named.push((name, value));
    }

    /// What to send at `now_ms`: our HEARTBEAT when due, the waypoint when
    /// due and the autopilot is in GUIDED, and the operator's messages.
    pub fn outgoing(&mut self, now_ms: u64, out: &mut Vec<MavMessage>) {
        let due =
            |at: Option<u64>, every: u64| at.is_none_or(|t| now_ms.saturating_sub(t) >= every);
        let boot = *self.boot_ms.get_or_insert(now_ms);
        let uptime = now_ms.wrapping_sub(boot) as u32;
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
        // Operator lines wait for the autopilot: it is what carries them to
        // the ground station.
        if self.target.is_some()
            && due(self.status_sent_at, STATUS_EVERY_MS)
            && let Some((severity, text)) = self.status.pop_front()
        {
            self.status_sent_at = Some(now_ms);
            self.stats.statustexts += 1;
            out.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: text.as_str().into(),
                id: 0,
                chunk_seq: 0,
            }));
        }
        for (name, value) in self.named.drain(..) {
            out.push(MavMessage::NAMED_VALUE_INT(NAMED_VALUE_INT_DATA {
                time_boot_ms: uptime,
                value,
                name: name.into(),
            }));
        }
        let (Some(cell), Some((system, component))) = (self.waypoint, self.target) else {
            return;
        };
        if self.helm != Helm::Guided || !due(self.sent_at, self.settings.resend_every_ms) {
            return;
        }
        self.sent_at = Some(now_ms);
        if self.sent.is_none_or(|s| s.cell != cell) {
            self.sent = Some(Sent {
                cell,
                first_at: now_ms,
                confirmed: false,
            });
        }
        self.stats.commands_sent += 1;
        let (lat, lon) = self.frame.centre(cell);
        out.push(MavMessage::SET_POSITION_TARGET_GLOBAL_INT(
            SET_POSITION_TARGET_GLOBAL_INT_DATA {
                time_boot_ms: uptime,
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
