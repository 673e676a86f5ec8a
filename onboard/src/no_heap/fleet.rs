//! The FleetView: one boat's own copy of the fleet state, merged from what
//! it senses and what it hears, tolerant of loss, duplicates and reordering.
//!
//! Rules (docs/fleet.md):
//! * per boat, the record (cell, battery, health) is newest-wins by
//!   sequence number;
//! * per cell, the last visit is max-merged and visit counts are
//!   idempotent: a visit is (boat, step), kept in a per-boat track of the
//!   last [`TRACK`] steps, so hearing it twice counts once;
//! * gaps are filled from the move history every Report carries;
//! * a silent peer is predicted with the fleet's own joint decisions (every
//!   boat computes all heads), marked suspect after `suspect_after` silent
//!   steps and presumed dead after `dead_after`;
//! * dead boats (Farewell, or presumed) are painted dead and are obstacles;
//! * VisitDigests raise a separate floor (max-merged last visit and count
//!   per cell): the view's visit state is the max of its own counts and
//!   that floor, so a digest heard twice, or overlapping visits learned
//!   later from histories, never counts anything twice.

use protocol::{Cell, CellVisit, DIGEST_CELLS, Health, Move, RadioHealth, Report, VisitDigest};

use crate::no_heap::capacity::{MAX_BOATS, MAX_CELLS};
use crate::no_heap::world::path::{UNREACHABLE, distances_to};
use crate::no_heap::world::{BoatMark, Map, VisitState};

/// Steps of position history kept per boat (and of joint decisions).
pub const TRACK: usize = 32;

/// How sure a boat is of a peer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerStatus {
    /// Heard at the current step (or it is this boat).
    Fresh,
    /// Silent for 1.. steps, fewer than the suspect threshold: predicted.
    Silent(u32),
    /// Silent for at least the suspect threshold: predicted, and avoided.
    Suspect(u32),
    /// Announced its end (Farewell / Dead), or silent past the dead threshold.
    Dead,
    /// Never heard, and no launch position known.
    Unknown,
}

/// What a peer last said of itself in a Report (or its Farewell).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PeerRecord {
    /// Moves its battery allows, saturated at 255.
    pub battery: u8,
    pub health: Health,
    /// It is deciding with its fallback policy.
    pub fallback: bool,
    /// How its radio did in its last full step.
    pub radio: RadioHealth,
}

#[derive(Debug, Clone, Copy)]
struct Peer {
    /// The newest confirmed position: (step, cell).
    known: Option<(u32, Cell)>,
    /// Highest sequence number whose record was taken.
    last_seq: Option<u32>,
    record: PeerRecord,
    /// Announced dead (Farewell or a Dead health) from this step on.
    dead_since: Option<u32>,
    /// Positions by step: `track[s % TRACK] = Some((s, cell))`, each one a
    /// visit already counted.
    track: [Option<(u32, Cell)>; TRACK],
    /// Another model, map or protocol: heard but not merged.
    uncooperative: bool,
}

impl Peer {
    const fn new() -> Peer {
        Peer {
            known: None,
            last_seq: None,
            record: PeerRecord {
                battery: 0,
                health: Health::Active,
                fallback: false,
                radio: RadioHealth::Ok,
            },
            dead_since: None,
            track: [None; TRACK],
            uncooperative: false,
        }
    }
}

/// Tunables of the view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewConfig {
    /// Silent steps after which a peer is suspect.
    pub suspect_after: u32,
    /// Silent steps after which a peer is presumed dead.
    pub dead_after: u32,
}

impl Default for ViewConfig {
    fn default() -> Self {
        ViewConfig {
            suspect_after: 3,
            dead_after: 10,
        }
    }
}

/// What a merge did, for the boat's counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Merged {
    /// Visits newly counted (from the report and its history).
    pub new_visits: u8,
    /// The report was older than the record it would replace.
    pub stale: bool,
}

/// One boat's view of the fleet.
#[derive(Clone)]
pub struct FleetView {
    me: usize,
    n: usize,
    config: ViewConfig,
    /// Visits counted from positions, one per (boat, step).
    visits: VisitState,
    /// What peers' digests said, max-merged: a lower bound of the truth.
    floor: VisitState,
    peers: [Peer; MAX_BOATS],
    /// The joint decisions this boat took: `plans[s % TRACK] = (s, moves)`.
    plans: [Option<(u32, [Move; MAX_BOATS])>; TRACK],
}

impl core::fmt::Debug for FleetView {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("FleetView")
            .field("me", &self.me)
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

fn opposite(m: Move) -> Move {
    let (dr, dc) = m.delta();
    Move::ALL
        .into_iter()
        .find(|o| o.delta() == (-dr, -dc))
        .unwrap_or(Move::Stay)
}

impl FleetView {
    /// The view of boat `me` in a fleet of `n`, knowing nothing yet.
    pub fn new(me: usize, n: usize, max_idleness: u32, config: ViewConfig) -> FleetView {
        FleetView {
            me,
            n: n.min(MAX_BOATS),
            config,
            visits: VisitState::new(max_idleness),
            floor: VisitState::new(max_idleness),
            peers: [Peer::new(); MAX_BOATS],
            plans: [None; TRACK],
        }
    }

    pub fn me(&self) -> usize {
        self.me
    }

    pub fn fleet_size(&self) -> usize {
        self.n
    }

    /// The visits counted from positions (without digests or predictions).
    pub fn visits(&self) -> &VisitState {
        &self.visits
    }

    /// The confirmed visit state into `out`: counted visits max-merged with
    /// the digests' floor.
    pub fn confirmed_visits(&self, map: &Map, out: &mut VisitState) {
        out.clone_from(&self.visits);
        for i in map.water_indices() {
            out.merge(i, self.floor.last_visit(i), self.floor.visits(i));
        }
    }

    /// Merges a peer's digest whose step rebuilds to `step`. Returns the
    /// number of cells it raised.
    pub fn merge_digest(&mut self, map: &Map, step: u32, digest: &VisitDigest) -> usize {
        let mut raised = 0;
        let cells = map
            .water_indices()
            .skip(usize::from(digest.first_water_cell))
            .zip(digest.cells.iter());
        for (i, cv) in cells {
            let last = (cv.age != CellVisit::NEVER)
                .then(|| step.checked_sub(u32::from(cv.age)))
                .flatten();
            let before = (self.floor.last_visit(i), self.floor.visits(i));
            self.floor.merge(i, last, cv.visits);
            if (self.floor.last_visit(i), self.floor.visits(i)) != before {
                raised += 1;
            }
        }
        raised
    }

    /// Chunk `chunk` (of [`FleetView::digest_chunks`]) of this view's
    /// confirmed visit state at `step`.
    pub fn digest_chunk(&self, map: &Map, step: u32, chunk: usize) -> VisitDigest {
        let first = chunk * DIGEST_CELLS;
        let mut cells = heapless::Vec::new();
        for i in map.water_indices().skip(first).take(DIGEST_CELLS) {
            let count = self.visits.visits(i).max(self.floor.visits(i));
            let last = match (self.visits.last_visit(i), self.floor.last_visit(i)) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            let age = last.map_or(CellVisit::NEVER, |l| {
                step.saturating_sub(l).min(u32::from(CellVisit::NEVER) - 1) as u8
            });
            // At most DIGEST_CELLS cells are taken.
            let _ = cells.push(CellVisit { age, visits: count });
        }
        VisitDigest {
            step: step as u8,
            first_water_cell: first as u16,
            cells,
        }
    }

    /// How many digest chunks cover `map`'s water.
    pub fn digest_chunks(map: &Map) -> usize {
        map.water_count().div_ceil(DIGEST_CELLS)
    }

    /// Boat `boat` was at `cell` at `step` (its own sensor, a launch plan,
    /// a Report or its history): counts the visit once, and makes it the
    /// boat's newest position if it is newer.
    pub fn record_position(&mut self, map: &Map, boat: usize, step: u32, cell: Cell) -> bool {
        if boat >= self.n || !map.is_water(cell) {
            return false;
        }
        let peer = &mut self.peers[boat];
        if peer.dead_since.is_some_and(|d| step > d) {
            return false;
        }
        let newest = peer.known.map_or(0, |(s, _)| s);
        if step + (TRACK as u32) <= newest {
            // Older than the track: its visit may have been counted already.
            return false;
        }
        let slot = &mut peer.track[step as usize % TRACK];
        let fresh = match *slot {
            Some((s, _)) if s == step => false,
            Some((s, _)) if s > step => return false,
            _ => true,
        };
        if !fresh {
            return false;
        }
        *slot = Some((step, cell));
        if peer.known.is_none_or(|(s, _)| step >= s) {
            peer.known = Some((step, cell));
        }
        if let Some(i) = map.index(cell) {
            self.visits.visit(i, step);
        }
        true
    }

    /// Merges an authenticated Report of `sender` (sequence `seq`) whose
    /// step rebuilds to `step`.
    pub fn merge_report(
        &mut self,
        map: &Map,
        sender: usize,
        seq: u32,
        step: u32,
        report: &Report,
    ) -> Merged {
        let mut merged = Merged::default();
        if sender >= self.n || self.peers[sender].uncooperative {
            return merged;
        }
        // The history first (oldest steps), then the reported cell.
        let mut cells = [report.cell; protocol::HISTORY_LEN + 1];
        for (k, &m) in report.trace.history.iter().enumerate() {
            cells[k + 1] = cells[k].moved(opposite(m)).unwrap_or(cells[k]);
        }
        for k in (0..cells.len()).rev() {
            let Some(s) = step.checked_sub(k as u32) else {
                continue;
            };
            if self.record_position(map, sender, s, cells[k]) {
                merged.new_visits += 1;
            }
        }
        let peer = &mut self.peers[sender];
        if peer.last_seq.is_some_and(|last| seq <= last) {
            merged.stale = true;
            return merged;
        }
        peer.last_seq = Some(seq);
        peer.record = PeerRecord {
            battery: report.battery,
            health: report.trace.health,
            fallback: report.trace.fallback,
            radio: report.radio,
        };
        if report.trace.health == Health::Dead {
            peer.dead_since.get_or_insert(step);
        }
        merged
    }

    /// A Farewell: `sender` stopped at `cell` at `step` for good.
    pub fn merge_farewell(&mut self, map: &Map, sender: usize, step: u32, cell: Cell) {
        if sender >= self.n || self.peers[sender].uncooperative {
            return;
        }
        self.record_position(map, sender, step, cell);
        let peer = &mut self.peers[sender];
        peer.dead_since = Some(peer.dead_since.map_or(step, |d| d.min(step)));
        peer.record.health = Health::Dead;
    }

    /// This boat itself has stopped for good at `step`.
    pub fn mark_dead(&mut self, boat: usize, step: u32) {
        if boat < self.n {
            self.peers[boat].dead_since.get_or_insert(step);
        }
    }

    /// A peer on another model, map or protocol version: heard, not merged.
    pub fn mark_uncooperative(&mut self, boat: usize) {
        if boat < self.n && boat != self.me {
            self.peers[boat].uncooperative = true;
        }
    }

    pub fn is_uncooperative(&self, boat: usize) -> bool {
        self.peers.get(boat).is_some_and(|p| p.uncooperative)
    }

    /// The joint decision this boat took at `step`, kept to predict silent peers.
    pub fn record_plan(&mut self, step: u32, moves: &[Move]) {
        let mut all = [Move::Stay; MAX_BOATS];
        for (a, &m) in all.iter_mut().zip(moves) {
            *a = m;
        }
        self.plans[step as usize % TRACK] = Some((step, all));
    }

    fn plan(&self, step: u32, boat: usize) -> Move {
        match self.plans[step as usize % TRACK] {
            Some((s, moves)) if s == step => moves[boat],
            _ => Move::Stay,
        }
    }

    /// How sure this boat is of `boat` at `step`.
    pub fn status(&self, boat: usize, step: u32) -> PeerStatus {
        let Some(peer) = self.peers.get(boat).filter(|_| boat < self.n) else {
            return PeerStatus::Unknown;
        };
        if peer.dead_since.is_some_and(|d| d <= step) {
            return PeerStatus::Dead;
        }
        let Some((s, _)) = peer.known else {
            return PeerStatus::Unknown;
        };
        let silent = step.saturating_sub(s);
        if boat == self.me || silent == 0 {
            PeerStatus::Fresh
        } else if silent >= self.config.dead_after {
            PeerStatus::Dead
        } else if silent >= self.config.suspect_after {
            PeerStatus::Suspect(silent)
        } else {
            PeerStatus::Silent(silent)
        }
    }

    /// Where `boat` is believed to be at `step`: its confirmed cell, carried
    /// forward along this boat's own joint decisions while it is silent (a
    /// move the map refuses, or one into a boat, is a stay). Dead boats stay
    /// where they were last known.
    pub fn believed_cell(&self, map: &Map, boat: usize, step: u32) -> Option<Cell> {
        let (_, known) = self.peers.get(boat)?.known?;
        if matches!(self.status(boat, step), PeerStatus::Dead) {
            return Some(known);
        }
        Some(
            self.predicted_path(map, boat, step)
                .last()
                .map_or(known, |(_, c)| c),
        )
    }

    /// The cells `boat` is predicted at after its last confirmed step, up
    /// to `step`: `(t, cell)` for each step `t` it was silent in, along
    /// this boat's own joint decisions (a move the map refuses is a stay).
    fn predicted_path<'a>(
        &'a self,
        map: &'a Map,
        boat: usize,
        step: u32,
    ) -> impl Iterator<Item = (u32, Cell)> + 'a {
        let known = self.peers.get(boat).and_then(|p| p.known);
        let (from, mut cell) = known.map_or((step, Cell::new(0, 0)), |k| k);
        (from..step).map(move |t| {
            if let Some(next) = map.target(cell, self.plan(t, boat)) {
                cell = next;
            }
            (t + 1, cell)
        })
    }

    /// Writes the fleet as this boat believes it at `step` into `marks`
    /// (one per boat) and the visit state including predicted visits of
    /// silent peers into `visits`. Unknown boats are painted nowhere (dead,
    /// off the grid). Returns the number of boats written.
    pub fn situation(
        &self,
        map: &Map,
        step: u32,
        marks: &mut [BoatMark; MAX_BOATS],
        visits: &mut VisitState,
    ) -> usize {
        self.confirmed_visits(map, visits);
        for (boat, mark) in marks.iter_mut().enumerate().take(self.n) {
            let status = self.status(boat, step);
            let cell = self.believed_cell(map, boat, step);
            *mark = match (status, cell) {
                (PeerStatus::Unknown, _) | (_, None) => BoatMark {
                    cell: Cell::new(u8::MAX, u8::MAX),
                    dead: true,
                },
                (PeerStatus::Dead, Some(c)) => BoatMark {
                    cell: c,
                    dead: true,
                },
                (_, Some(c)) => BoatMark {
                    cell: c,
                    dead: false,
                },
            };
            // Predicted visits of a silent peer, for this decision only.
            if matches!(status, PeerStatus::Silent(_) | PeerStatus::Suspect(_)) {
                for (t, c) in self.predicted_path(map, boat, step) {
                    if let Some(i) = map.index(c) {
                        visits.visit(i, t);
                    }
                }
            }
        }
        self.n
    }

    /// Whether this boat's view may differ from a peer's: some live peer
    /// is silent or unknown now, or a step of some live peer within the
    /// track is missing (a gap its histories did not fill).
    pub fn uncertain(&self, step: u32) -> bool {
        let lo = (step + 1).saturating_sub(TRACK as u32);
        (0..self.n).filter(|&b| b != self.me).any(|boat| {
            let p = &self.peers[boat];
            match self.status(boat, step) {
                // Presumed dead (never announced): it may be alive out of range.
                PeerStatus::Silent(_) | PeerStatus::Suspect(_) | PeerStatus::Unknown => true,
                PeerStatus::Dead if p.dead_since.is_none() => true,
                _ => {
                    let last = p.dead_since.map_or(step, |d| d.min(step));
                    (lo..=last)
                        .any(|s| !matches!(p.track[s as usize % TRACK], Some((t, _)) if t == s))
                }
            }
        })
    }

    /// Marks in `blocked` (by cell index) the water cells this boat must
    /// not move into at `step` because a peer may be there at `step + 1`:
    /// for a silent peer, every cell within `silent + 1` moves over water of
    /// its last confirmed cell; when the view is [`uncertain`](Self::uncertain),
    /// also every cell within one move of each heard peer (its plan may
    /// differ from ours). Returns whether any cell was blocked.
    pub fn uncertain_cells(&self, map: &Map, step: u32, blocked: &mut [bool; MAX_CELLS]) -> bool {
        blocked.fill(false);
        let careful = self.uncertain(step);
        let mut any = false;
        let mut dist = [UNREACHABLE; MAX_CELLS];
        for boat in (0..self.n).filter(|&b| b != self.me) {
            let reach = match self.status(boat, step) {
                PeerStatus::Silent(s) | PeerStatus::Suspect(s) => s + 1,
                PeerStatus::Fresh if careful => 1,
                // Presumed dead: an obstacle, with a margin in case it is not.
                PeerStatus::Dead if self.peers[boat].dead_since.is_none() => 1,
                _ => continue,
            };
            let Some((_, cell)) = self.peers[boat].known else {
                continue;
            };
            distances_to(map, cell, &mut dist);
            let reach = reach.min(u32::from(u16::MAX - 1)) as u16;
            for (b, &d) in blocked.iter_mut().zip(dist.iter()) {
                if d != UNREACHABLE && d <= reach {
                    *b = true;
                    any = true;
                }
            }
        }
        any
    }

    /// Adds to `blocked` every cell a live peer in `boats` (all but `me`)
    /// is in or may move into this step: the careful rule when this boat
    /// cannot trust that its peers decided as it did.
    pub fn reachable_by_peers(
        map: &Map,
        boats: &[BoatMark],
        me: usize,
        blocked: &mut [bool; MAX_CELLS],
    ) {
        for (_, b) in boats
            .iter()
            .enumerate()
            .filter(|(j, b)| *j != me && !b.dead)
        {
            if let Some(i) = map.index(b.cell) {
                blocked[i] = true;
            }
            for m in Move::ACTIONS {
                if let Some(i) = map.target(b.cell, m).and_then(|c| map.index(c)) {
                    blocked[i] = true;
                }
            }
        }
    }

    /// The newest record `boat` sent of itself.
    pub fn record(&self, boat: usize) -> Option<PeerRecord> {
        let p = self.peers.get(boat)?;
        p.last_seq.map(|_| p.record)
    }

    /// The step `boat` announced its end at, if it did (Farewell or Dead).
    pub fn farewell(&self, boat: usize) -> Option<u32> {
        self.peers.get(boat)?.dead_since
    }

    /// The newest confirmed position of `boat`.
    pub fn known(&self, boat: usize) -> Option<(u32, Cell)> {
        self.peers.get(boat)?.known
    }

    /// The positions of `boat` this view holds, oldest first (for reports).
    pub fn track(&self, boat: usize, step: u32) -> Option<Cell> {
        match self.peers.get(boat)?.track[step as usize % TRACK] {
            Some((s, c)) if s == step => Some(c),
            _ => None,
        }
    }
}
