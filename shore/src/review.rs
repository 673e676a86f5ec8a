//! A mission reviewed from its boats' event logs (`onboard run` with
//! `event_log`): the trajectories, the final idleness and visit maps, the
//! reward and μ replayed on the map by the core's rules, and each boat's
//! frames and decisions — the same pictures and figures a simulated
//! mission reports, drawn from what real boats wrote at sea.
//!
//! What a log cannot tell: a boat that commanded *stay* and whose move
//! failed into a collision or onto land lost 5 points it does not know
//! of; every other penalty is recovered (a boat that commanded a move and
//! did not travel collided or left the lake: −5; one whose autopilot did
//! not have the helm commanded nothing). Steps a boat did not log (its
//! process down) hold it where it was last seen.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::ShoreError;
use onboard::boat::event_log::{self, End, Record, Start, StepRecord};
use onboard::no_heap::agent::{DecisionSource as D, Event, Rejected};
use onboard::no_heap::world::reward::{COLLISION_PENALTY, mean_weighted_idleness};
use onboard::no_heap::world::step::{self, Boat};
use onboard::no_heap::world::{Map, VisitState};
use onboard::protocol::{Cell, Move};
use serde::Serialize;

/// One boat's log, read back.
#[derive(Debug, Clone)]
pub struct BoatLog {
    pub path: PathBuf,
    pub boat: u8,
    pub starts: Vec<Start>,
    /// Step records by step (a reboot's replayed step keeps the last).
    pub steps: std::collections::BTreeMap<u32, StepRecord>,
    pub end: Option<End>,
    /// The step its battery emptied (it stopped there).
    pub died_at: Option<u32>,
    /// The agent's and the autopilot's sentences, with their time.
    pub lines: Vec<(u64, String)>,
    pub torn_tail: bool,
}

impl BoatLog {
    /// Reads `path`: one boat's log (every `start` must name the same boat).
    pub fn read(path: &Path) -> Result<BoatLog, ShoreError> {
        let log = event_log::read(path)?;
        let mut out = BoatLog {
            path: path.to_path_buf(),
            boat: 0,
            starts: Vec::new(),
            steps: Default::default(),
            end: None,
            died_at: None,
            lines: Vec::new(),
            torn_tail: log.torn_tail,
        };
        for r in log.records {
            match r {
                Record::Start(s) => {
                    if let Some(first) = out.starts.first()
                        && (first.boat, first.fleet_size, first.mission_steps)
                            != (s.boat, s.fleet_size, s.mission_steps)
                    {
                        return Err(ShoreError::Log {
                            file: path.to_path_buf(),
                            what: format!(
                                "a start of boat {} ({} boats, {} steps) after one of boat {} ({} boats, {} steps): one log per boat and mission",
                                s.boat,
                                s.fleet_size,
                                s.mission_steps,
                                first.boat,
                                first.fleet_size,
                                first.mission_steps
                            ),
                        });
                    }
                    out.boat = s.boat;
                    out.starts.push(s);
                }
                Record::Step(s) => {
                    out.steps.insert(s.step, s);
                }
                Record::Agent { t_ms, event, text } => {
                    if let Event::BatteryEmpty { step } = event {
                        out.died_at = Some(step);
                    }
                    out.lines.push((t_ms, text));
                }
                Record::Autopilot { t_ms, text, .. } => out.lines.push((t_ms, text)),
                Record::End(e) => out.end = Some(e),
            }
        }
        if out.starts.is_empty() {
            return Err(ShoreError::Log {
                file: path.to_path_buf(),
                what: "no start record: not an event log of onboard run".into(),
            });
        }
        Ok(out)
    }

    fn start(&self) -> &Start {
        // `read` refuses a log without one.
        &self.starts[0]
    }
}

/// One boat's line of the review.
#[derive(Debug, Clone, Serialize)]
pub struct BoatReview {
    pub id: u8,
    pub reward: f32,
    pub died_at: Option<u32>,
    /// Boots of its process (2 or more: it rebooted).
    pub boots: usize,
    /// Steps it should have decided and has no record of.
    pub steps_missing: u32,
    /// Frames: the process's totals (one boot that ended), else summed
    /// over the steps logged.
    pub frames_sent: u32,
    pub frames_accepted: u32,
    pub rejected: Rejected,
    pub network: u32,
    pub fallback: u32,
    pub planner: u32,
    pub careful: u32,
    /// The last line was cut (a power cut while writing it).
    pub torn_tail: bool,
}

/// A mission reviewed from its logs.
#[derive(Debug, Clone, Serialize)]
pub struct Review {
    pub agents: usize,
    pub steps: u32,
    /// R of eq. (7), replayed.
    pub reward: f32,
    pub mu: f32,
    /// Boats of the fleet with no log (their samples are not counted).
    pub boats_without_log: Vec<u8>,
    pub boats: Vec<BoatReview>,
    pub trajectories: Vec<Vec<Cell>>,
    #[serde(skip)]
    pub final_idleness: Vec<u32>,
    #[serde(skip)]
    pub final_visits: Vec<u8>,
}

fn cell(c: [u8; 2]) -> Cell {
    Cell::new(c[0], c[1])
}

/// Reviews the mission of `logs` (one per boat, any order) on `map`.
pub fn review(map: &Map, logs: &[BoatLog]) -> Result<Review, ShoreError> {
    let first = logs.first().ok_or(ShoreError::NoLogs)?;
    let (fleet, steps) = (first.start().fleet_size, first.start().mission_steps);
    for l in logs {
        let s = l.start();
        if (s.fleet_size, s.mission_steps) != (fleet, steps) {
            return Err(ShoreError::Log {
                file: l.path.clone(),
                what: format!(
                    "a mission of {} boats and {} steps, {} says {fleet} and {steps}",
                    s.fleet_size,
                    s.mission_steps,
                    first.path.display()
                ),
            });
        }
        if (usize::from(s.map_rows), usize::from(s.map_cols)) != (map.rows(), map.cols())
            || s.map_fingerprint != hex::encode(map.short_fingerprint())
        {
            return Err(ShoreError::Log {
                file: l.path.clone(),
                what: format!(
                    "written on a {}×{} map (fingerprint {}), not this {}×{} one ({}): pass the boats' map with --map",
                    s.map_rows,
                    s.map_cols,
                    s.map_fingerprint,
                    map.rows(),
                    map.cols(),
                    hex::encode(map.short_fingerprint())
                ),
            });
        }
        if l.boat >= fleet {
            return Err(ShoreError::Log {
                file: l.path.clone(),
                what: format!("boat {} is not in a fleet of {fleet}", l.boat),
            });
        }
    }
    let mut logs: Vec<&BoatLog> = logs.iter().collect();
    logs.sort_by_key(|l| l.boat);
    if let Some(w) = logs.windows(2).find(|w| w[0].boat == w[1].boat) {
        return Err(ShoreError::Log {
            file: w[1].path.clone(),
            what: format!(
                "two logs of boat {}: this one and {}",
                w[0].boat,
                w[0].path.display()
            ),
        });
    }
    let n = steps as usize;
    let trajectories: Vec<Vec<Cell>> = logs.iter().map(|l| trajectory(l, n)).collect();
    // The replay: each step's travelled moves, as the core's rules play them.
    let mut visits = VisitState::new(steps);
    for t in &trajectories {
        if let Some(i) = map.index(t[0]) {
            visits.visit(i, 0);
        }
    }
    let mut reward = vec![0.0f32; logs.len()];
    for k in 0..n {
        let mut boats: Vec<Boat> = logs
            .iter()
            .zip(&trajectories)
            .map(|(l, t)| Boat {
                cell: t[k],
                battery: None,
                dead: l.died_at.is_some_and(|d| d as usize <= k),
            })
            .collect();
        let travelled: Vec<Move> = trajectories
            .iter()
            .map(|t| Move::between(t[k], t[k + 1]).unwrap_or(Move::Stay))
            .collect();
        let out = step::step(map, &mut visits, k as u32, &mut boats, &travelled);
        for (i, l) in logs.iter().enumerate() {
            let commanded = l
                .steps
                .get(&(k as u32))
                .filter(|s| s.at_helm)
                .and_then(|s| s.plan.get(usize::from(l.boat)).copied())
                .and_then(Move::from_code)
                .unwrap_or(Move::Stay);
            let r = if commanded != Move::Stay && travelled[i] == Move::Stay && !boats[i].dead {
                // It meant to move and did not: a collision or the shore.
                COLLISION_PENALTY
            } else {
                out.rewards[i]
            };
            reward[i] += r;
        }
    }
    let boats = logs
        .iter()
        .zip(&reward)
        .map(|(l, &r)| boat_review(l, r, steps))
        .collect();
    let logged: Vec<u8> = logs.iter().map(|l| l.boat).collect();
    Ok(Review {
        agents: usize::from(fleet),
        steps,
        // Summed per boat first, as the mission report does.
        reward: reward.iter().sum(),
        mu: mean_weighted_idleness(map, &visits, steps),
        boats_without_log: (0..fleet).filter(|b| !logged.contains(b)).collect(),
        boats,
        trajectories,
        final_idleness: (0..map.len()).map(|i| visits.idleness(i, steps)).collect(),
        final_visits: (0..map.len()).map(|i| visits.visits(i)).collect(),
    })
}

/// The boat's cell at each step 0..=n: its step records with a fix, its
/// end. A step it did not log, or logged without a fix, takes the next
/// cell it knew (a boat without a fix or a process holds, and is found
/// there again), or the last one after its last.
fn trajectory(l: &BoatLog, n: usize) -> Vec<Cell> {
    let mut known: Vec<Option<Cell>> = vec![None; n + 1];
    for (&k, s) in &l.steps {
        if let Some(slot) = known.get_mut(k as usize)
            && s.fix
        {
            *slot = Some(cell(s.cell));
        }
    }
    let end = l.end.as_ref().and_then(|e| e.cell).map(cell);
    if let Some(d) = l.died_at {
        // Dead from step d: it stays where its battery ended.
        for slot in known.iter_mut().skip(d as usize) {
            *slot = end.or(*slot);
        }
    }
    known[n] = end.or(known[n]);
    let mut next = known.iter().rev().flatten().next().copied();
    let mut filled: Vec<Cell> = known
        .iter()
        .rev()
        .map(|c| {
            next = c.or(next);
            next.unwrap_or(Cell::new(0, 0))
        })
        .collect();
    filled.reverse();
    filled
}

fn boat_review(l: &BoatLog, reward: f32, steps: u32) -> BoatReview {
    let mut r = BoatReview {
        id: l.boat,
        reward,
        died_at: l.died_at,
        boots: l.starts.len(),
        steps_missing: 0,
        frames_sent: 0,
        frames_accepted: 0,
        rejected: Rejected::default(),
        network: 0,
        fallback: 0,
        planner: 0,
        careful: 0,
        torn_tail: l.torn_tail,
    };
    let due = l.died_at.unwrap_or(steps).min(steps);
    r.steps_missing = (0..due).filter(|k| !l.steps.contains_key(k)).count() as u32;
    for s in l.steps.values() {
        r.frames_sent = r.frames_sent.saturating_add(s.frames_sent);
        r.frames_accepted = r.frames_accepted.saturating_add(s.frames_accepted);
        r.rejected += s.rejected;
        match s.source {
            D::Network => r.network += 1,
            D::Fallback => r.fallback += 1,
            D::Planner => r.planner += 1,
            D::None => {}
        }
        r.careful += u32::from(s.careful);
    }
    // One boot that ended: its own totals, frames after its last decision
    // (a dead boat's farewell) included.
    if let (1, Some(end)) = (l.starts.len(), &l.end) {
        r.frames_sent = end.stats.frames_sent;
        r.frames_accepted = end.stats.frames_accepted;
        r.rejected = end.stats.rejected;
    }
    r
}

impl<'a> From<&'a Review> for crate::plot::Maps<'a> {
    fn from(r: &'a Review) -> Self {
        crate::plot::Maps {
            trajectories: &r.trajectories,
            final_idleness: &r.final_idleness,
            final_visits: &r.final_visits,
        }
    }
}

impl Review {
    /// The summary `shore review` prints.
    pub fn summary(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "review: {} boats, {} steps, from {} event logs",
            self.agents,
            self.steps,
            self.boats.len()
        );
        if !self.boats_without_log.is_empty() {
            let _ = writeln!(
                out,
                "no log of boats {:?}: their samples are not counted",
                self.boats_without_log
            );
        }
        let _ = writeln!(out, "reward R {:.2}   mu {:.2}", self.reward, self.mu);
        let _ = writeln!(
            out,
            "boat  reward  died  boots  missing  frames  accepted  bad_mic  replayed  stale  other  network  fallback  planner  careful"
        );
        for b in &self.boats {
            let _ = writeln!(
                out,
                "{:>4}  {:>6.2}  {:>4}  {:>5}  {:>7}  {:>6}  {:>8}  {:>7}  {:>8}  {:>5}  {:>5}  {:>7}  {:>8}  {:>7}  {:>7}",
                b.id,
                b.reward,
                b.died_at.map_or("-".to_string(), |d| d.to_string()),
                b.boots,
                b.steps_missing,
                b.frames_sent,
                b.frames_accepted,
                b.rejected.bad_mic,
                b.rejected.replayed,
                b.rejected.stale,
                b.rejected.other(),
                b.network,
                b.fallback,
                b.planner,
                b.careful
            );
            if b.torn_tail {
                let _ = writeln!(
                    out,
                    "      its last record was cut short (a power cut while writing): left out"
                );
            }
        }
        out
    }
}

/// Writes a review's folder into `dir`: `review.json`, the idleness and
/// visit maps and `index.html`, titled with the map `map_name` and the
/// boats' policy as their logs name it. Returns the paths written.
pub fn write_folder(
    dir: &Path,
    map_name: &str,
    map: &Map,
    r: &Review,
    logs: &[BoatLog],
) -> Result<Vec<PathBuf>, ShoreError> {
    let json = serde_json::to_string_pretty(r).map_err(|source| ShoreError::Json {
        what: "review.json",
        source,
    })?;
    let start = logs.iter().min_by_key(|l| l.boat).map(|l| &l.starts[0]);
    let policy = start.map_or_else(String::new, |s| match &s.model {
        Some(m) => format!("model {m}"),
        None => format!("{} fallback", s.fallback),
    });
    let caption = crate::plot::Caption {
        map: map_name.to_string(),
        policy: policy.clone(),
        seed: None,
        died_at: r.boats.iter().map(|b| b.died_at).collect(),
    };
    let title = format!(
        "Mission on {map_name} from its event logs: {} boats, {policy}",
        r.agents
    );
    let summary = r.summary();
    crate::plot::write_folder(
        dir,
        Some(("review.json", &json)),
        map,
        &caption,
        r.steps,
        r.into(),
        (&title, &summary),
    )
}
