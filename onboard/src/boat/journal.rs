//! What a boat logs: text lines through the `log` crate (the binary picks
//! the logger: levels, a `RUST_LOG` filter, journald's priorities), the
//! event log's JSON lines when `event_log` is set, and, for what changes
//! the patrol, STATUSTEXT to the operator through the autopilot.

use std::sync::Arc;

use log::Level;
use mavlink::dialects::ardupilotmega::MavSeverity;
use protocol::{Cell, Move};

use crate::boat::BoatAgent;
use crate::boat::autopilot::operator::{agent_notice, autopilot_notice};
use crate::boat::autopilot::{Helm, MavlinkVessel};
use crate::boat::event_log::{End, EventLog, Record, Start, StepRecord};
use crate::no_heap::agent::{Event, Stats};
use crate::no_heap::fleet::PeerStatus;
use crate::no_heap::world::Map;

/// The log level of an operator severity.
fn level(severity: MavSeverity) -> Level {
    use MavSeverity::*;
    match severity {
        MAV_SEVERITY_EMERGENCY
        | MAV_SEVERITY_ALERT
        | MAV_SEVERITY_CRITICAL
        | MAV_SEVERITY_ERROR => Level::Error,
        MAV_SEVERITY_WARNING => Level::Warn,
        MAV_SEVERITY_NOTICE | MAV_SEVERITY_INFO => Level::Info,
        MAV_SEVERITY_DEBUG => Level::Debug,
    }
}

/// The level of an agent event the operator is not told of.
fn quiet_level(e: &Event) -> Level {
    match e {
        Event::NoFix { .. } | Event::NoPositionYet { .. } | Event::Helm { .. } => Level::Warn,
        _ => Level::Info,
    }
}

/// Peers of `me` whose position for `step` was heard, not predicted.
pub fn peers_heard(agent: &BoatAgent, me: u8, step: u32) -> u8 {
    let n = agent.view().fleet_size();
    let heard = (0..n)
        .filter(|&b| b != usize::from(me))
        .filter(|&b| agent.view().status(b, step) == PeerStatus::Fresh)
        .count();
    u8::try_from(heard).unwrap_or(u8::MAX)
}

/// A boat's logs: its id, the event log if configured, and the counters
/// at the last step record (each record carries the frames since).
pub struct Journal {
    id: u8,
    map: Arc<Map>,
    events: Option<EventLog>,
    last: Stats,
    /// The last step that began without a position fix.
    no_fix: Option<u32>,
}

impl Journal {
    /// Opens the event log (if `start`'s boat has one) and writes `start`.
    pub fn open(
        map: Arc<Map>,
        path: Option<&std::path::Path>,
        start: Start,
    ) -> Result<Journal, crate::boat::event_log::OpenError> {
        let events = path.map(EventLog::open).transpose()?;
        let mut journal = Journal {
            id: start.boat,
            map,
            events,
            last: Stats::default(),
            no_fix: None,
        };
        journal.record(&Record::Start(start));
        Ok(journal)
    }

    /// Appends a record; a log that fails (a full disk) is said once and
    /// dropped: the patrol goes on.
    fn record(&mut self, r: &Record) {
        if let Some(log) = &mut self.events
            && let Err(e) = log.write(r)
        {
            log::error!("boat {}: EVENT LOG FAILED, no more records: {e}", self.id);
            self.events = None;
        }
    }

    /// One text line at `level`.
    pub fn say(&self, level: Level, text: std::fmt::Arguments<'_>) {
        log::log!(level, "boat {}: {text}", self.id);
    }

    /// After a poll at `now_ms`: the autopilot's events, then the agent's
    /// (text log, event log, operator), then a step record if the agent
    /// decided. Returns the events' sentences (for the simulator's hub).
    pub fn after_poll(
        &mut self,
        now_ms: u64,
        agent: &mut BoatAgent,
        mut vessel: Option<&mut MavlinkVessel>,
    ) -> Vec<String> {
        let id = self.id;
        let mut out = Vec::new();
        if let Some(v) = vessel.as_deref_mut() {
            while let Some(e) = v.pop_event() {
                let text = e.to_string();
                let notice = autopilot_notice(id, &e);
                let lvl = notice.as_ref().map_or(Level::Info, |(s, _)| level(*s));
                self.say(lvl, format_args!("{text}"));
                if let Some((severity, line)) = notice {
                    v.state.say(now_ms, severity, &line);
                }
                let event = serde_json::to_value(&e).unwrap_or(serde_json::Value::Null);
                self.record(&Record::Autopilot {
                    t_ms: now_ms,
                    event,
                    text: text.clone(),
                });
                out.push(text);
            }
        }
        while let Some(e) = agent.pop_event() {
            if let Event::NoFix { step } | Event::NoPositionYet { step } = e {
                self.no_fix = Some(step);
            }
            let text = e.to_string();
            let notice = agent_notice(id, &e);
            let lvl = notice.as_ref().map_or(quiet_level(&e), |(s, _)| level(*s));
            self.say(lvl, format_args!("{text}"));
            if let (Some(v), Some((severity, line))) = (vessel.as_deref_mut(), notice) {
                v.state.say(now_ms, severity, &line);
            }
            self.record(&Record::Agent {
                t_ms: now_ms,
                event: e,
                text: text.clone(),
            });
            out.push(text);
        }
        let stats = *agent.stats();
        if stats.decisions != self.last.decisions {
            let at_helm = vessel.is_none_or(|v| v.state.helm() == Helm::Guided);
            self.step_record(now_ms, agent, &stats, at_helm);
        }
        out
    }

    fn step_record(&mut self, now_ms: u64, agent: &BoatAgent, stats: &Stats, at_helm: bool) {
        let me = usize::from(self.id);
        let step = agent.step().saturating_sub(1);
        let (plan, marks) = agent.last_decision();
        let Some(own) = marks.get(me) else {
            return;
        };
        let mv = plan.get(me).copied().unwrap_or(Move::Stay);
        let waypoint: Cell = self.map.target(own.cell, mv).unwrap_or(own.cell);
        let last = self.last;
        let record = StepRecord {
            t_ms: now_ms,
            step,
            cell: [own.cell.row, own.cell.col],
            fix: self.no_fix != Some(step),
            fleet: marks
                .iter()
                .map(|m| (m.cell.row, m.cell.col, m.dead))
                .collect(),
            plan: plan.iter().map(|m| m.code()).collect(),
            waypoint: [waypoint.row, waypoint.col],
            at_helm,
            source: stats.source_since(&last),
            careful: stats.careful_decisions != last.careful_decisions,
            peers_heard: peers_heard(agent, self.id, step),
            frames_sent: stats.frames_sent.wrapping_sub(last.frames_sent),
            frames_accepted: stats.frames_accepted.wrapping_sub(last.frames_accepted),
            rejected: stats.rejected.since(&last.rejected),
        };
        self.record(&Record::Step(record));
        self.last = *stats;
    }

    /// The mission is over for this process: the end record and its line.
    pub fn end(
        &mut self,
        now_ms: u64,
        cell: Option<Cell>,
        autopilot: bool,
        last_sent: Option<(Cell, bool)>,
        stats: Stats,
    ) {
        match last_sent {
            Some((c, confirmed)) => self.say(
                Level::Info,
                format_args!(
                    "mission over; the autopilot keeps the last waypoint sent, cell ({}, {}){}",
                    c.row,
                    c.col,
                    if confirmed {
                        " (it confirmed it)"
                    } else {
                        " (not confirmed by the autopilot)"
                    }
                ),
            ),
            None if autopilot => self.say(
                Level::Info,
                format_args!("mission over; no waypoint was sent to the autopilot"),
            ),
            None => self.say(Level::Info, format_args!("mission over")),
        }
        self.record(&Record::End(End {
            t_ms: now_ms,
            cell: cell.map(|c| [c.row, c.col]),
            last_waypoint: last_sent.map(|(c, _)| [c.row, c.col]),
            confirmed: last_sent.is_some_and(|(_, c)| c),
            stats,
        }));
    }
}
