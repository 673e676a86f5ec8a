//! The mission loop every runner shares: simulated time, the channel, the
//! ground truth stepping the boats' commands at each step's end. A runner
//! is a [`Fleet`]: agents in this process, or `onboard` processes.

use onboard::no_heap::agent::Stats;
use onboard::no_heap::world::BoatMark;
use onboard::protocol::{Cell, Move};

use super::report::Recorder;
use onboard::no_heap::ports::memory::MemVessel;

use super::sim_io::charge_of;
use super::{MissionError, MissionReport, MissionSpec};
use crate::channel::Channel;
use crate::env::Env;

/// The boats of a mission, however they run.
pub(crate) trait Fleet {
    /// Polls boat `i` at `now_ms` (its radio is `channel`, its sensors and
    /// helm `vessel`); returns when to poll it next.
    fn poll(
        &mut self,
        i: usize,
        now_ms: u64,
        channel: &mut Channel,
        vessel: &mut MemVessel,
        log: &mut Vec<String>,
    ) -> Result<Option<u64>, MissionError>;
    /// Boat `i`'s last joint decision and the fleet as it saw it then.
    fn last_decision(&self, i: usize) -> (Vec<Move>, Vec<BoatMark>);
    fn stats(&self, i: usize) -> Stats;
}

/// The mission loop shared by every runner: simulated time, the channel,
/// the ground truth stepping the boats' commands at each step's end.
pub(crate) fn drive(
    mut env: Env,
    spec: &MissionSpec,
    fleet: &mut dyn Fleet,
    runner: &str,
    refused: Vec<Option<String>>,
) -> Result<MissionReport, MissionError> {
    let n = spec.agents;
    let timing = spec.timing;
    let mut channel = Channel::new(
        spec.channel.clone(),
        n,
        spec.seed,
        timing.t0_ms,
        timing.step_ms,
    );
    let mut vessels: Vec<MemVessel> = (0..n)
        .map(|i| MemVessel {
            cell: Some(env.boats()[i].cell),
            charge: charge_of(&env, i),
            commanded: None,
        })
        .collect();
    let mut next: Vec<Option<u64>> = vec![Some(timing.t0_ms); n];
    let mut report = Recorder::new(&env, n);
    for (i, r) in refused.iter().enumerate() {
        if let Some(e) = r {
            report.log.push(format!(
                "boat {i}: model refused, patrolling on {}: {e}",
                spec.fallback.name()
            ));
        }
    }
    let bar = if spec.progress {
        indicatif::ProgressBar::new(u64::from(spec.steps))
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} step {pos}/{len} {bar:30} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("{runner}, {n} boats, {}", spec.channel));
    for k in 0..spec.steps {
        let step_end = timing.t0_ms + u64::from(k + 1) * timing.step_ms;
        bar.set_position(u64::from(k));
        bar.set_message(format!(
            "R {:.2}",
            report.reward_per_boat.iter().sum::<f32>()
        ));
        for (i, v) in vessels.iter_mut().enumerate() {
            v.cell = Some(env.boats()[i].cell);
            v.charge = charge_of(&env, i);
            v.commanded = None;
        }
        let cells: Vec<Cell> = env.boats().iter().map(|b| b.cell).collect();
        channel.set_positions(&cells);
        // Simulated time: always the earliest due boat (ties by id).
        while let Some((i, now)) = next
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (i, t)))
            .filter(|&(_, t)| t < step_end)
            .min_by_key(|&(i, t)| (t, i))
        {
            next[i] = fleet.poll(i, now, &mut channel, &mut vessels[i], &mut report.log)?;
        }
        let moves: Vec<Move> = (0..n)
            .map(|i| {
                vessels[i]
                    .commanded
                    .and_then(|to| Move::between(env.boats()[i].cell, to))
                    .unwrap_or(Move::Stay)
            })
            .collect();
        let decisions: Vec<(Vec<Move>, Vec<BoatMark>)> =
            (0..n).map(|i| fleet.last_decision(i)).collect();
        let truth = env.marks();
        let diverged: Vec<usize> = decisions
            .iter()
            .map(|(_, marks)| {
                marks
                    .iter()
                    .zip(&truth)
                    .filter(|(m, t)| m.dead != t.dead || (!t.dead && m.cell != t.cell))
                    .count()
            })
            .collect();
        let plans: Vec<Vec<Move>> = decisions.into_iter().map(|(p, _)| p).collect();
        report.step(&mut env, &moves, &plans, &diverged)?;
    }
    bar.finish_and_clear();
    let stats: Vec<Stats> = (0..n).map(|i| fleet.stats(i)).collect();
    Ok(report.finish(&env, spec, runner, &stats, &refused, channel.stats))
}
