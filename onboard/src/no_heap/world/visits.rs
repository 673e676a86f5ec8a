//! Visit bookkeeping: idleness W, visit counts and current importance.
//!
//! Rules (seed paper §III and the authors' simulator):
//! * W starts at max W everywhere, grows by one per step, is clipped at
//!   max W, and is 0 where a boat sampled. Stored as the step of the last
//!   visit, so a step costs nothing for cells nobody visits.
//! * Each visit lowers a cell's importance by 20 % of its initial value,
//!   floored at 0: after [`DEPLETION_VISITS`] visits it is exhausted.

use crate::no_heap::capacity::MAX_CELLS;
use crate::no_heap::world::Map;

/// Visits after which a cell's importance is 0 (each takes 20 %).
pub const DEPLETION_VISITS: u8 = 5;

/// "Never visited": far enough in the past that W is max W for any mission.
const NEVER: i32 = i32::MIN / 2;

/// Per-cell visit state of one mission.
#[derive(Clone)]
pub struct VisitState {
    max_idleness: u32,
    last_visit: [i32; MAX_CELLS],
    visits: [u8; MAX_CELLS],
}

impl core::fmt::Debug for VisitState {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("VisitState")
            .field("max_idleness", &self.max_idleness)
            .finish_non_exhaustive()
    }
}

impl VisitState {
    /// Nothing visited; `max_idleness` is max W (the mission length in the
    /// paper, 30 steps).
    pub fn new(max_idleness: u32) -> Self {
        VisitState {
            max_idleness: max_idleness.max(1),
            last_visit: [NEVER; MAX_CELLS],
            visits: [0; MAX_CELLS],
        }
    }

    /// Forgets every visit (a new mission on the same map).
    pub fn clear(&mut self) {
        self.last_visit.fill(NEVER);
        self.visits.fill(0);
    }

    pub fn max_idleness(&self) -> u32 {
        self.max_idleness
    }

    /// W of a cell at step `t`: steps since its last visit, clipped at max W.
    pub fn idleness(&self, index: usize, t: u32) -> u32 {
        let since = i64::from(t) - i64::from(self.last_visit[index]);
        since.clamp(0, i64::from(self.max_idleness)) as u32
    }

    /// W / max W, in [0, 1].
    pub fn idleness_fraction(&self, index: usize, t: u32) -> f32 {
        self.idleness(index, t) as f32 / self.max_idleness as f32
    }

    /// Visits counted in a cell (saturating).
    pub fn visits(&self, index: usize) -> u8 {
        self.visits[index]
    }

    /// Whether the cell was ever visited in this mission.
    pub fn visited(&self, index: usize) -> bool {
        self.visits[index] > 0
    }

    /// The step of the last visit, `None` if never.
    pub fn last_visit(&self, index: usize) -> Option<u32> {
        let s = self.last_visit[index];
        (s != NEVER).then_some(s.max(0) as u32)
    }

    /// Current importance: the initial one less 20 % of it per visit, ≥ 0.
    pub fn importance(&self, map: &Map, index: usize) -> f32 {
        let left = DEPLETION_VISITS.saturating_sub(self.visits[index]);
        map.importance_index(index) * f32::from(left) / f32::from(DEPLETION_VISITS)
    }

    /// A boat sampled the cell at step `t`: W resets, importance drops.
    /// Visits may arrive out of order (a boat learns of them by radio): the
    /// later last visit wins, and the caller counts each (boat, step) once.
    pub fn visit(&mut self, index: usize, t: u32) {
        self.last_visit[index] = self.last_visit[index].max(t as i32);
        self.visits[index] = self.visits[index].saturating_add(1);
    }

    /// Merges what another source knows of a cell: the later last visit
    /// and the larger count win (a lattice: merging twice changes nothing).
    pub fn merge(&mut self, index: usize, last_visit: Option<u32>, visits: u8) {
        if let Some(s) = last_visit {
            self.last_visit[index] = self.last_visit[index].max(s as i32);
        }
        self.visits[index] = self.visits[index].max(visits);
    }
}
