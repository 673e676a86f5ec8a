//! The reward of eq. (6) and the metrics of eqs. (7) and (8), as pure
//! functions.

use protocol::Move;

use crate::no_heap::world::{Map, VisitState};

/// Reward of a move that causes a collision (same target, swap, or moving
/// into a boat that stays).
pub const COLLISION_PENALTY: f32 = -5.0;
/// Reward of a move out of the lake (onto land or off the grid).
pub const ILLEGAL_MOVE_PENALTY: f32 = -5.0;
/// Added to the reward of a diagonal move actually travelled.
pub const DIAGONAL_PENALTY: f32 = -0.1;

/// What a boat earns for arriving at a cell (eq. 6, cases 3 and 4): the
/// current importance if the cell was never visited, else importance ×
/// W / max W. Uses the state *before* this step's visits.
pub fn arrival_reward(map: &Map, visits: &VisitState, index: usize, t: u32) -> f32 {
    let importance = visits.importance(map, index);
    if visits.visited(index) {
        importance * visits.idleness_fraction(index, t)
    } else {
        importance
    }
}

/// The reward of a legal move that was travelled to `index` by `executed`.
pub fn travel_reward(map: &Map, visits: &VisitState, index: usize, t: u32, executed: Move) -> f32 {
    let diagonal = if executed.is_diagonal() {
        DIAGONAL_PENALTY
    } else {
        0.0
    };
    arrival_reward(map, visits, index, t) + diagonal
}

/// Mean weighted idleness μ at step `t` (eq. 8): the mean over water cells
/// of W × I, with I the *initial* importance (the map's, not the depleted
/// one: μ measures how long important water went unsampled).
pub fn mean_weighted_idleness(map: &Map, visits: &VisitState, t: u32) -> f32 {
    let sum: f32 = map
        .water_indices()
        .map(|i| visits.idleness(i, t) as f32 * map.importance_index(i))
        .sum();
    sum / map.water_count() as f32
}
