//! One scripted episode's observations, written for other front ends of
//! the environment to check themselves against (the trainer's binding):
//! boat `i`'s move at step `k` is action `(3k + 5i) mod 8`.

use std::path::Path;
use std::sync::Arc;

use onboard::no_heap::world::Map;
use onboard::no_heap::world::observation::View;
use protocol::Move;

use crate::env::{Env, EnvConfig, episode_seed};
use crate::error::SimError;

/// Whose observation is written each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Views {
    /// The shared image.
    Shared,
    /// Each boat's ego image, in boat order.
    PerBoat,
}

/// Runs the scripted episode from `episode_seed(seed, 0)` (environment 0
/// of a batch seeded `seed`) and writes the observations after reset and
/// after every step to `out`, f32 little-endian, concatenated.
pub fn write(
    map: Arc<Map>,
    cfg: EnvConfig,
    seed: u64,
    views: Views,
    out: &Path,
) -> Result<(), SimError> {
    let n = cfg.agents;
    let mut env = Env::new(map, cfg, episode_seed(seed, 0))?;
    let mut bytes = Vec::new();
    let mut obs = vec![0.0f32; env.observation_len()];
    let mut record = |env: &Env, bytes: &mut Vec<u8>| {
        let views: Vec<View> = match views {
            Views::PerBoat => (0..n).map(View::Ego).collect(),
            Views::Shared => vec![View::Shared],
        };
        for v in views {
            env.observe(v, &mut obs);
            bytes.extend(obs.iter().flat_map(|x| x.to_le_bytes()));
        }
    };
    record(&env, &mut bytes);
    let mut k = 0usize;
    while !env.done() {
        let moves: Vec<Move> = (0..n).map(|i| Move::ACTIONS[(3 * k + 5 * i) % 8]).collect();
        env.step(&moves)?;
        record(&env, &mut bytes);
        k += 1;
    }
    std::fs::write(out, bytes).map_err(SimError::io(out))
}
