//! Lawn-mower trajectories (the paper's Fig. 11): the lake's water is cut
//! into one zone of equal area per boat, and each boat sweeps its zone in
//! boustrophedon rows, back and forth, ignoring importance.
//!
//! Zones: the water cells in snake order (row 0 west→east, row 1 east→west,
//! …) are split into `n` contiguous runs of equal size (±1). Boats, sorted
//! by the snake rank of their start cell, take the zones in order, so a
//! northern deploy cell gets a northern zone. Each boat starts at the cell
//! of its zone nearest (over water) to its start and sweeps towards the
//! zone's farther end, then back: a cycle. Between waypoints that are not
//! adjacent it follows a shortest water path.

use protocol::{Cell, Move};

use crate::no_heap::capacity::{MAX_BOATS, MAX_CELLS};
use crate::no_heap::world::path::{UNREACHABLE, distances_to, first_step};
use crate::no_heap::world::{BoatMark, Map};

#[derive(Clone)]
struct Sweep {
    cells: heapless::Vec<u16, MAX_CELLS>,
    cursor: usize,
    forward: bool,
}

impl Sweep {
    fn advance(&mut self) {
        let last = self.cells.len().saturating_sub(1);
        if last == 0 {
            return;
        }
        if self.forward && self.cursor == last {
            self.forward = false;
        } else if !self.forward && self.cursor == 0 {
            self.forward = true;
        }
        if self.forward {
            self.cursor += 1;
        } else {
            self.cursor -= 1;
        }
    }
}

/// The lawn-mower plan of a whole fleet, and where each boat is in it.
#[derive(Clone)]
pub struct LawnMower {
    sweeps: heapless::Vec<Sweep, MAX_BOATS>,
}

impl core::fmt::Debug for LawnMower {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LawnMower")
            .field("boats", &self.sweeps.len())
            .finish_non_exhaustive()
    }
}

fn snake_rank(map: &Map, c: Cell) -> usize {
    let col = if c.row.is_multiple_of(2) {
        usize::from(c.col)
    } else {
        map.cols() - 1 - usize::from(c.col)
    };
    usize::from(c.row) * map.cols() + col
}

impl LawnMower {
    /// Plans zones for boats starting at `starts` (at most [`MAX_BOATS`]).
    pub fn new(map: &Map, starts: &[Cell]) -> LawnMower {
        let n = starts.len().min(MAX_BOATS);
        let mut order = heapless::Vec::<u16, MAX_CELLS>::new();
        for row in 0..map.rows() {
            for k in 0..map.cols() {
                let col = if row.is_multiple_of(2) {
                    k
                } else {
                    map.cols() - 1 - k
                };
                let i = row * map.cols() + col;
                if map.is_water_index(i) {
                    // At most MAX_CELLS cells exist.
                    let _ = order.push(i as u16);
                }
            }
        }
        // Boats by the snake rank of their start: boat_by_zone[z] = boat.
        let mut boat_by_zone = [0usize; MAX_BOATS];
        for (z, slot) in boat_by_zone.iter_mut().enumerate().take(n) {
            *slot = z;
        }
        boat_by_zone[..n].sort_unstable_by_key(|&b| (snake_rank(map, starts[b]), b));

        let empty = Sweep {
            cells: heapless::Vec::new(),
            cursor: 0,
            forward: true,
        };
        let mut sweeps = heapless::Vec::<Sweep, MAX_BOATS>::new();
        for _ in 0..n {
            let _ = sweeps.push(empty.clone());
        }
        let m = order.len();
        let mut dist = [UNREACHABLE; MAX_CELLS];
        for (z, &boat) in boat_by_zone[..n].iter().enumerate() {
            let zone = &order[z * m / n..(z + 1) * m / n];
            let sweep = &mut sweeps[boat];
            let _ = sweep.cells.extend_from_slice(zone);
            distances_to(map, starts[boat], &mut dist);
            // Entry: the zone cell nearest the start (first in sweep order).
            let entry = (0..zone.len())
                .min_by_key(|&k| (dist[usize::from(zone[k])], k))
                .unwrap_or(0);
            sweep.cursor = entry;
            sweep.forward = zone.len() - 1 - entry >= entry;
        }
        LawnMower { sweeps }
    }

    /// The cells of boat `boat`'s zone, in sweep order.
    pub fn zone(&self, boat: usize) -> impl Iterator<Item = usize> + '_ {
        self.sweeps
            .get(boat)
            .into_iter()
            .flat_map(|s| s.cells.iter().map(|&i| usize::from(i)))
    }

    /// The next move of every boat into `out`; advances each boat's place in
    /// its sweep when it reached its waypoint. Dead boats stay.
    pub fn next_moves(&mut self, map: &Map, boats: &[BoatMark], out: &mut [Move]) {
        let mut dist = [UNREACHABLE; MAX_CELLS];
        for (i, (sweep, slot)) in self.sweeps.iter_mut().zip(out.iter_mut()).enumerate() {
            *slot = Move::Stay;
            let Some(boat) = boats.get(i) else { break };
            if boat.dead || sweep.cells.is_empty() {
                continue;
            }
            let here = map.index(boat.cell).map(|i| i as u16);
            if here == Some(sweep.cells[sweep.cursor]) {
                sweep.advance();
            }
            let waypoint = map.cell(usize::from(sweep.cells[sweep.cursor]));
            distances_to(map, waypoint, &mut dist);
            *slot = first_step(map, boat.cell, &dist).unwrap_or(Move::Stay);
        }
    }
}
