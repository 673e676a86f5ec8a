//! Shortest paths over water (8-connected, every move costs one step),
//! without allocation: a breadth-first search into fixed arrays.

use protocol::{Cell, Move};

use crate::no_heap::capacity::MAX_CELLS;
use crate::no_heap::world::Map;

/// Distance value of a cell that cannot be reached.
pub const UNREACHABLE: u16 = u16::MAX;

/// Steps from every cell to `target` over water; land is [`UNREACHABLE`].
pub fn distances_to(map: &Map, target: Cell, dist: &mut [u16; MAX_CELLS]) {
    dist.fill(UNREACHABLE);
    let Some(start) = map.index(target).filter(|&i| map.is_water_index(i)) else {
        return;
    };
    let mut queue = [0u16; MAX_CELLS];
    let (mut head, mut tail) = (0usize, 0usize);
    dist[start] = 0;
    queue[tail] = start as u16;
    tail += 1;
    while head < tail {
        let i = usize::from(queue[head]);
        head += 1;
        let here = map.cell(i);
        for m in Move::ACTIONS {
            if let Some(next) = map.target(here, m) {
                // `target` only returns cells of the grid.
                let j = map.index(next).unwrap_or(i);
                if dist[j] == UNREACHABLE {
                    dist[j] = dist[i] + 1;
                    queue[tail] = j as u16;
                    tail += 1;
                }
            }
        }
    }
}

/// The first move of a shortest water path from `from` towards the cell
/// whose distances are `dist` (lowest action index among equals); `None`
/// if already there or unreachable.
pub fn first_step(map: &Map, from: Cell, dist: &[u16; MAX_CELLS]) -> Option<Move> {
    let here = dist[map.index(from)?];
    if here == 0 || here == UNREACHABLE {
        return None;
    }
    Move::ACTIONS.into_iter().find(|&m| {
        map.target(from, m)
            .and_then(|c| map.index(c))
            .is_some_and(|j| dist[j] + 1 == here)
    })
}
