//! The decision benchmark: one boat step on the boat's own code
//! path (observe + infer with tract + choose, `Pilot::decide`) against ONNX
//! Runtime's bare inference of the same model on the same observations, one
//! thread each, interleaved in one run; and the heap allocations of one
//! decision, ours and tract's, counted by an instrumented allocator.
//!
//! ```text
//! ORT_DYLIB_PATH=.../onnxruntime/capi/libonnxruntime.so.1.32.0 \
//!   cargo run --release -p onboard --features ort --example decision_latency -- models/ddql_n3.onnx
//! ```

use std::alloc::System;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use onboard::boat::map_file;
use onboard::boat::model::{Expectations, TractPolicy};
use onboard::boat::ort_runtime::OrtPolicy;
use onboard::no_heap::baseline::deconflict;
use onboard::no_heap::pilot::{
    Decision, FallbackKind, Pilot, Situation, write_network_observation,
};
use onboard::no_heap::policy::Policy;
use onboard::no_heap::world::{BoatMark, Map, VisitState};
use onboard::protocol::Move;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

const WARMUP: usize = 50;
const EPISODE: u32 = 100;

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// The boats' state between decisions: they follow their own decisions.
struct Fleet {
    boats: Vec<BoatMark>,
    visits: VisitState,
    t: u32,
}

impl Fleet {
    fn new(map: &Map, agents: usize, max_idleness: u32) -> Fleet {
        let boats: Vec<BoatMark> = map
            .deploy_cells()
            .iter()
            .take(agents)
            .map(|&cell| BoatMark { cell, dead: false })
            .collect();
        let mut visits = VisitState::new(max_idleness);
        for b in &boats {
            visits.visit(map.index(b.cell).unwrap_or(0), 0);
        }
        Fleet {
            boats,
            visits,
            t: 0,
        }
    }

    fn advance(&mut self, map: &Map, moves: &[Move], agents: usize, max_idleness: u32) {
        self.t += 1;
        if self.t == EPISODE {
            *self = Fleet::new(map, agents, max_idleness);
            return;
        }
        for (b, &m) in self.boats.iter_mut().zip(moves) {
            if let Some(to) = map.target(b.cell, m) {
                b.cell = to;
            }
            if let Some(i) = map.index(b.cell) {
                self.visits.visit(i, self.t);
            }
        }
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let model = PathBuf::from(
        args.next()
            .ok_or("usage: decision_latency MODEL [DECISIONS]")?,
    );
    let decisions: usize = match args.next() {
        Some(n) => n
            .parse()
            .map_err(|_| format!("DECISIONS {n:?} is not a count"))?,
        None => 2000,
    };
    let probe = TractPolicy::load(&model, None).map_err(|e| e.to_string())?;
    let info = probe.info().clone();
    drop(probe);
    let map_name = info.props.get("map_name").cloned().unwrap_or_default();
    let map = map_file::load(
        &std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../maps")).join(&map_name),
    )
    .map_err(|e| e.to_string())?
    .map;
    let agents = info.agents;
    let expect = Expectations {
        map: &map,
        agents,
        mission_steps: 30,
    };
    let tract = TractPolicy::load(&model, Some(expect)).map_err(|e| e.to_string())?;
    let mut tract_alone = TractPolicy::load(&model, Some(expect)).map_err(|e| e.to_string())?;
    let mut ort = OrtPolicy::load(&model, &info).map_err(|e| e.to_string())?;
    let mut pilot = Pilot::network(tract, FallbackKind::Greedy);

    let mut scratch = vec![0.0f32; pilot.scratch_len(&map)];
    let mut obs = vec![0.0f32; info.input_len()];
    let mut q = vec![[0.0f32; 8]; agents];
    let mut moves = vec![Move::Stay; agents];
    let mut fleet = Fleet::new(&map, agents, info.max_idleness);

    let mut t_decide = Vec::with_capacity(decisions);
    let mut t_ort = Vec::with_capacity(decisions);
    let (mut allocs_decide, mut allocs_tract, mut allocs_ours) = (0usize, 0usize, 0usize);
    for k in 0..WARMUP + decisions {
        let s = Situation {
            map: &map,
            visits: &fleet.visits,
            t: fleet.t,
            boats: &fleet.boats,
            avoid: None,
        };
        // The boat's decision, timed and counted as one.
        let region = Region::new(GLOBAL);
        let start = Instant::now();
        let decision = pilot.decide(&s, &mut scratch, &mut moves);
        let elapsed = start.elapsed();
        let decide_allocs = region.change().allocations;
        if !matches!(decision, Decision::Network) {
            return Err(format!("the network did not decide: {decision:?}"));
        }

        // The same observation for ONNX Runtime (not timed: its bare inference).
        write_network_observation(&s, s.boats, &mut obs);
        let start = Instant::now();
        ort.q_values(&obs, &mut q).map_err(|e| e.to_string())?;
        let ort_elapsed = start.elapsed();

        // Allocations split: tract's inference alone, and our observe + choose.
        let region = Region::new(GLOBAL);
        tract_alone
            .q_values(&obs, &mut q)
            .map_err(|e| e.to_string())?;
        let tract_allocs = region.change().allocations;
        let region = Region::new(GLOBAL);
        write_network_observation(&s, s.boats, &mut obs);
        let mut chosen = [Move::Stay; 8];
        deconflict(&map, s.boats, &q, &mut chosen[..agents]);
        let ours = region.change().allocations;

        if k >= WARMUP {
            t_decide.push(elapsed);
            t_ort.push(ort_elapsed);
            allocs_decide += decide_allocs;
            allocs_tract += tract_allocs;
            allocs_ours += ours;
        }
        fleet.advance(&map, &moves, agents, info.max_idleness);
    }
    t_decide.sort();
    t_ort.sort();
    let n = decisions as f64;
    let (d50, d99) = (percentile(&t_decide, 0.5), percentile(&t_decide, 0.99));
    let (o50, o99) = (percentile(&t_ort, 0.5), percentile(&t_ort, 0.99));
    println!(
        "model {} ({} boats, {}x{} map), {decisions} decisions after {WARMUP} warm-up, 1 thread",
        model.display(),
        agents,
        map.rows(),
        map.cols()
    );
    println!(
        "decision (observe + tract + choose): p50 {:8.1} us  p99 {:8.1} us",
        us(d50),
        us(d99)
    );
    println!(
        "ONNX Runtime bare inference:        p50 {:8.1} us  p99 {:8.1} us",
        us(o50),
        us(o99)
    );
    println!(
        "ratio decision / ORT:               p50 {:8.3}     p99 {:8.3}",
        us(d50) / us(o50),
        us(d99) / us(o99)
    );
    println!(
        "heap allocations per decision: ours (observe + choose) {:.2}, tract's inference {:.2}, whole decision {:.2}",
        allocs_ours as f64 / n,
        allocs_tract as f64 / n,
        allocs_decide as f64 / n
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("decision_latency: {e}");
            ExitCode::from(2)
        }
    }
}
