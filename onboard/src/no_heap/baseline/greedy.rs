//! Choosing one move per boat from per-boat scores, with the one
//! deterministic conflict rule every boat applies identically; and the
//! greedy baseline, which scores moves by their immediate reward.

use protocol::Move;

use crate::no_heap::world::reward::travel_reward;
use crate::no_heap::world::{BoatMark, Map, VisitState};

/// Chooses one move per boat into `out` from `scores[i][a]` (boat i, action
/// a in action order): Q-values of a policy network, or immediate rewards.
///
/// Boats decide in id order. Boat `i` takes its best-scoring legal move
/// (ties: lowest action index) among those that cannot collide with what is
/// already known: not a target claimed by a lower id, and not the current
/// cell of any other boat — a boat never follows another into the cell it
/// is leaving (if the leader does not leave, because its move failed or its
/// view of the fleet differs, the follower would hit it; this also rules
/// out swaps). So a lower id keeps its choice and a higher id takes its
/// next-best allowed move (the paper's "second highest Q-value"). A boat
/// with no allowed move, and a dead boat, stays (`Move::Stay`). NaN scores
/// are never chosen.
///
/// `boats`, `scores` and `out` have one entry per boat (extra entries of
/// the longer ones are ignored).
pub fn deconflict(map: &Map, boats: &[BoatMark], scores: &[[f32; 8]], out: &mut [Move]) {
    let n = boats.len().min(out.len()).min(scores.len());
    for i in 0..n {
        out[i] = Move::Stay;
        if boats[i].dead {
            continue;
        }
        let here = boats[i].cell;
        let mut best: Option<(f32, Move)> = None;
        for (a, m) in Move::ACTIONS.into_iter().enumerate() {
            let Some(to) = map.target(here, m) else {
                continue;
            };
            let blocked = (0..n).any(|j| {
                if j == i {
                    return false;
                }
                let other = &boats[j];
                if to == other.cell {
                    return true;
                }
                // A lower id's decided target (a dead boat has no target).
                j < i && !other.dead && to == other.cell.moved(out[j]).unwrap_or(other.cell)
            });
            let value = scores[i][a];
            if blocked || value.is_nan() {
                continue;
            }
            if best.is_none_or(|(v, _)| value > v) {
                best = Some((value, m));
            }
        }
        if let Some((_, m)) = best {
            out[i] = m;
        }
    }
}

/// The greedy score of every boat's moves: the immediate reward
/// ([`travel_reward`]) of each legal move, NaN for a move off the water.
pub fn greedy_scores(
    map: &Map,
    visits: &VisitState,
    t: u32,
    boats: &[BoatMark],
    scores: &mut [[f32; 8]],
) {
    for (score, boat) in scores.iter_mut().zip(boats) {
        *score = [f32::NAN; 8];
        for (a, m) in Move::ACTIONS.into_iter().enumerate() {
            if let Some(index) = map.target(boat.cell, m).and_then(|c| map.index(c)) {
                score[a] = travel_reward(map, visits, index, t, m);
            }
        }
    }
}

/// The greedy baseline: [`deconflict`] with each move scored by its
/// immediate reward ([`greedy_scores`]).
pub fn greedy_moves(map: &Map, visits: &VisitState, t: u32, boats: &[BoatMark], out: &mut [Move]) {
    let mut scores = [[f32::NAN; 8]; crate::no_heap::capacity::MAX_BOATS];
    let n = boats.len().min(scores.len());
    greedy_scores(map, visits, t, &boats[..n], &mut scores[..n]);
    deconflict(map, boats, &scores[..n], out);
}
