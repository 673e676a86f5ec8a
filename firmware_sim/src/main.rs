//! `firmware_sim`: evaluate policies on the ground-truth simulator and
//! measure its throughput. Thin: flags become a validated configuration,
//! the work is in the library. Exit codes: 0 success, 2 invalid input.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};
use firmware_sim::env::{
    DEFAULT_FAILURE_PROBABILITY, DEFAULT_FULL_BATTERY_MOVES, DEFAULT_MISSION_STEPS, EnvConfig,
};
use firmware_sim::{bench, eval, plot, policy};
use onboard::map_file;

#[derive(Parser)]
#[command(
    name = "firmware_sim",
    version,
    about = "lakepatrol ground-truth simulator"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a policy for many seeded episodes; print a Table-3 row.
    Evaluate(EvaluateArgs),
    /// Environment throughput (no neural network), agent-steps per second.
    Bench(BenchArgs),
    /// Write the observations of one scripted episode (a cross-check for
    /// other front ends of the environment, e.g. the trainer's binding).
    Rollout(RolloutArgs),
}

#[derive(Args)]
struct RolloutArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// The episode runs from `episode_seed(seed, 0)`, as environment 0 of a
    /// batch seeded `seed`.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Shared image, or the ego image of each boat ("per_boat").
    #[arg(long, default_value = "shared")]
    view: String,
    /// Output file: the observations after reset and after every step, f32
    /// little-endian, concatenated. Boat i's move at step k is action
    /// (3k + 5i) mod 8.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
struct WorldArgs {
    /// A map folder, or the name of one under maps/ (e.g. ypacarai_14x10).
    #[arg(long, default_value = "ypacarai_14x10")]
    map: String,
    /// Number of boats (1..=8, at most the map's deploy cells).
    #[arg(long, default_value_t = 3)]
    agents: usize,
    /// Batteries on: initial charges spread over 70–100 %.
    #[arg(long)]
    battery: bool,
    /// Probability that a move fails into a random one.
    #[arg(long, default_value_t = DEFAULT_FAILURE_PROBABILITY)]
    failure_probability: f64,
    /// Steps per mission (also max idleness W).
    #[arg(long, default_value_t = DEFAULT_MISSION_STEPS)]
    steps: u32,
}

#[derive(Args)]
struct EvaluateArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// lawnmower, greedy, random, or an exported model FILE.onnx.
    #[arg(long)]
    policy: String,
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of the table row.
    #[arg(long)]
    json: bool,
    /// Write SVG maps of the best episode into this folder.
    #[arg(long)]
    plot: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// Seconds per measurement.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    #[arg(long)]
    json: bool,
}

fn load(world: &WorldArgs) -> Result<(Arc<onboard::world::Map>, String, EnvConfig), String> {
    let file = map_file::load(&map_file::resolve(&world.map)).map_err(|e| e.to_string())?;
    let mut cfg = EnvConfig::paper(world.agents);
    cfg.batteries = world.battery;
    cfg.failure_probability = world.failure_probability;
    cfg.mission_steps = world.steps;
    cfg.full_battery_moves = DEFAULT_FULL_BATTERY_MOVES;
    Ok((Arc::from(file.map), file.name, cfg))
}

fn evaluate(args: EvaluateArgs) -> Result<(), String> {
    let (map, name, cfg) = load(&args.world)?;
    let mut policy: Box<dyn policy::SimPolicy> = if args.policy.ends_with(".onnx") {
        let env = firmware_sim::env::Env::new(map.clone(), cfg.clone(), args.seed)
            .map_err(|e| e.to_string())?;
        Box::new(
            policy::ModelPolicy::load(std::path::Path::new(&args.policy), &env)
                .map_err(|e| format!("--policy {}: {e}", args.policy))?,
        )
    } else {
        policy::baseline(&args.policy).ok_or_else(|| {
            format!(
                "unknown --policy {:?}: expected lawnmower, greedy, random or a FILE.onnx",
                args.policy
            )
        })?
    };
    let max_w = cfg.mission_steps;
    let report = eval::evaluate(
        map.clone(),
        &name,
        cfg,
        policy.as_mut(),
        args.episodes,
        args.seed,
    )
    .map_err(|e| e.to_string())?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "{} on {}, {} episodes, seed {}",
            report.policy, name, report.episodes, report.seed
        );
        println!("{}", eval::EvalReport::TABLE_HEADER);
        println!("{}", report.table_row());
    }
    if let Some(dir) = args.plot {
        let written = plot::write_episode(&dir, &map, max_w, &report.best)
            .map_err(|e| format!("--plot: {e}"))?;
        for p in written {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}

fn run_bench(args: BenchArgs) -> Result<(), String> {
    let (map, name, cfg) = load(&args.world)?;
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err("--seconds must be a positive number".into());
    }
    let duration = Duration::from_secs_f64(args.seconds);
    for observe in [false, true] {
        let r = bench::throughput(map.clone(), cfg.clone(), duration, observe)
            .map_err(|e| e.to_string())?;
        if args.json {
            println!("{}", serde_json::to_string(&r).map_err(|e| e.to_string())?);
        } else {
            println!(
                "{name}, {} boats, {}: {:.2} M agent-steps/s ({} env steps in {:.2} s)",
                r.agents,
                if observe {
                    "step + observation"
                } else {
                    "step only"
                },
                r.agent_steps_per_second / 1e6,
                r.env_steps,
                r.seconds
            );
        }
    }
    Ok(())
}

fn rollout(args: RolloutArgs) -> Result<(), String> {
    use firmware_sim::env::{Env, episode_seed};
    use onboard::world::observation::View;
    let (map, _, cfg) = load(&args.world)?;
    let per_boat = match args.view.as_str() {
        "shared" => false,
        "per_boat" => true,
        other => return Err(format!("--view {other:?}: expected shared or per_boat")),
    };
    let n = cfg.agents;
    let mut env = Env::new(map, cfg, episode_seed(args.seed, 0)).map_err(|e| e.to_string())?;
    let one = env.observation_len();
    let mut bytes = Vec::new();
    let mut obs = vec![0.0f32; one];
    let mut record = |env: &Env, bytes: &mut Vec<u8>| {
        let views: Vec<View> = if per_boat {
            (0..n).map(View::Ego).collect()
        } else {
            vec![View::Shared]
        };
        for v in views {
            env.observe(v, &mut obs);
            bytes.extend(obs.iter().flat_map(|x| x.to_le_bytes()));
        }
    };
    record(&env, &mut bytes);
    let mut k = 0usize;
    while !env.done() {
        let moves: Vec<protocol::Move> = (0..n)
            .map(|i| protocol::Move::ACTIONS[(3 * k + 5 * i) % 8])
            .collect();
        env.step(&moves).map_err(|e| e.to_string())?;
        record(&env, &mut bytes);
        k += 1;
    }
    std::fs::write(&args.out, bytes)
        .map_err(|e| format!("cannot write {}: {e}", args.out.display()))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Evaluate(args) => evaluate(args),
        Command::Bench(args) => run_bench(args),
        Command::Rollout(args) => rollout(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("firmware_sim: {message}");
            ExitCode::from(2)
        }
    }
}
