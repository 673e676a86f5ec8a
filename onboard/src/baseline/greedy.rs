//! Greedy: each boat takes the legal move with the highest immediate reward,
//! deciding in id order so conflicts resolve the same way everywhere.

use protocol::Move;

use crate::world::reward::travel_reward;
use crate::world::{BoatMark, Map, VisitState};

/// Chooses one move per boat into `out` (same length as `boats`).
///
/// Boat `i` (in id order) considers its legal moves and skips any that
/// could collide with what is already known: a target claimed by a lower id,
/// the cell of a dead boat, the cell of a boat not yet decided (it may fail
/// to leave), the cell of a lower-id boat that stays, or a swap with a
/// lower-id boat. Among the rest it takes the highest
/// [`travel_reward`] (ties: lowest action index). A boat with no safe move,
/// and a dead boat, stays (`Move::Stay`).
pub fn greedy_moves(map: &Map, visits: &VisitState, t: u32, boats: &[BoatMark], out: &mut [Move]) {
    let n = boats.len().min(out.len());
    for i in 0..n {
        out[i] = Move::Stay;
        if boats[i].dead {
            continue;
        }
        let here = boats[i].cell;
        let mut best: Option<(f32, Move)> = None;
        for m in Move::ACTIONS {
            let Some(to) = map.target(here, m) else {
                continue;
            };
            let blocked = (0..n).any(|j| {
                if j == i {
                    return false;
                }
                let other = &boats[j];
                if j < i {
                    let decided_to = other.cell.moved(out[j]).unwrap_or(other.cell);
                    let swap = decided_to == here && to == other.cell;
                    to == decided_to || swap || (to == other.cell && out[j] == Move::Stay)
                } else {
                    to == other.cell
                }
            });
            if blocked {
                continue;
            }
            let Some(index) = map.index(to) else {
                continue;
            };
            let value = travel_reward(map, visits, index, t, m);
            if best.is_none_or(|(v, _)| value > v) {
                best = Some((value, m));
            }
        }
        if let Some((_, m)) = best {
            out[i] = m;
        }
    }
}
