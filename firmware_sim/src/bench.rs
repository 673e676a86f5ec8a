//! Environment throughput without a neural network: agent-steps per second
//! on one core, stepping a fixed table of pre-drawn random moves (so the
//! policy costs nothing), with and without writing the observation.

use std::sync::Arc;
use std::time::{Duration, Instant};

use onboard::no_heap::world::Map;
use onboard::no_heap::world::observation::View;
use protocol::Move;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::env::{ConfigError, Env, EnvConfig, episode_seed};

/// One throughput measurement.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub agents: usize,
    pub observe: bool,
    pub env_steps: u64,
    pub seconds: f64,
    pub agent_steps_per_second: f64,
}

impl BenchResult {
    /// The measurement in one line, as `firmware_sim bench` prints it.
    pub fn line(&self, observe: bool) -> String {
        format!(
            "{} boats, {}: {:.2} M agent-steps/s ({} env steps in {:.2} s)",
            self.agents,
            if observe {
                "step + observation"
            } else {
                "step only"
            },
            self.agent_steps_per_second / 1e6,
            self.env_steps,
            self.seconds
        )
    }
}

/// Steps one environment for about `duration`, resetting it after each
/// mission; `observe` also writes the shared observation every step.
pub fn throughput(
    map: Arc<Map>,
    cfg: EnvConfig,
    duration: Duration,
    observe: bool,
) -> Result<BenchResult, ConfigError> {
    let agents = cfg.agents;
    let mut env = Env::new(map, cfg, 0)?;
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let table: Vec<Move> = (0..4096 * agents)
        .map(|_| Move::ACTIONS[rng.random_range(0..8u32) as usize])
        .collect();
    let mut obs = vec![0.0f32; env.observation_len()];
    let mut steps = 0u64;
    let mut episode = 0u64;
    let mut cursor = 0usize;
    let start = Instant::now();
    // Check the clock only every 1024 steps so timing is not the cost.
    while start.elapsed() < duration {
        for _ in 0..1024 {
            if env.done() {
                episode += 1;
                env.reset(episode_seed(0, episode));
            }
            let moves = &table[cursor..cursor + agents];
            cursor = (cursor + agents) % (table.len() - agents);
            let out = env.step(moves)?;
            std::hint::black_box(&out);
            if observe {
                env.observe(View::Shared, &mut obs);
                std::hint::black_box(&obs);
            }
            steps += 1;
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(BenchResult {
        agents,
        observe,
        env_steps: steps,
        seconds,
        agent_steps_per_second: (steps * agents as u64) as f64 / seconds,
    })
}
