//! Non-learned policies from the core: the paper's lawn-mower trajectories
//! and a greedy one-step policy. The simulator evaluates them as baselines;
//! the boat patrols on them when its model is missing or refused.

mod greedy;
mod lawnmower;

pub use greedy::{deconflict, greedy_moves, greedy_scores};
pub use lawnmower::LawnMower;
