//! `firmware_sim`: evaluate policies on the ground-truth simulator and
//! measure its throughput. Thin: flags become a validated configuration,
//! the work is in the library. Exit codes: 0 success, 2 invalid input.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};
use firmware_sim::channel::ChannelSpec;
use firmware_sim::env::{
    DEFAULT_FAILURE_PROBABILITY, DEFAULT_FULL_BATTERY_MOVES, DEFAULT_MISSION_STEPS, EnvConfig,
};
use firmware_sim::loopback::{Loopback, default_sim_boat, run_processes};
use firmware_sim::mission::{self, MissionReport, MissionSpec, PolicySpec};
use firmware_sim::sweep::{self, LossKind};
use firmware_sim::{batteries, bench, eval, policy};
use onboard::no_heap::planner::PlannerConfig;
use shore::plot;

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
    /// Several policies on the same episodes: R̄, μ̄ and the paired
    /// difference to the references with a 95 % interval.
    Compare(CompareArgs),
    /// Environment throughput (no neural network), agent-steps per second.
    Bench(BenchArgs),
    /// Write the observations of one scripted episode (a cross-check for
    /// other front ends of the environment, e.g. the trainer's binding).
    Rollout(RolloutArgs),
    /// One mission of real onboard agents over the channel model; prints a
    /// summary, writes a JSON report and SVG maps into --out.
    Mission(MissionArgs),
    /// Missions over loss rates × seeds: a CSV and a retention plot.
    Sweep(SweepArgs),
    /// The same missions with batteries and without, seed for seed: the
    /// reward the batteries cost on each channel (a Markdown row each).
    Batteries(BatteriesArgs),
}

#[derive(Args)]
struct FleetArgs {
    /// A map folder, or the name of one under maps/.
    #[arg(long, default_value = "ypacarai_14x10")]
    map: String,
    #[arg(long, default_value_t = 3)]
    agents: usize,
    /// An exported model FILE.onnx, or lawnmower / greedy.
    #[arg(long, default_value = "models/ddql_n3.onnx")]
    policy: String,
    /// Batteries on.
    #[arg(long)]
    battery: bool,
    /// Every boat decides with the fleet planner, this many iterations
    /// per decision (the policy is its fallback).
    #[arg(long)]
    planner: Option<u32>,
    /// Initial charges (fractions, one per boat), e.g. 1,0.85,0.7; default:
    /// the paper's spread, permuted by the seed.
    #[arg(long, value_delimiter = ',')]
    charges: Option<Vec<f64>>,
    #[arg(long, default_value_t = DEFAULT_MISSION_STEPS)]
    steps: u32,
    /// LoRa spreading factor (7..=12) for time on air.
    #[arg(long, default_value_t = 9)]
    sf: u8,
    /// inprocess (the boats polled in this process) or processes (one
    /// boat process per boat over loopback UDP).
    #[arg(long, default_value = "inprocess")]
    runner: String,
    /// The boat process binary for --runner processes (default: the
    /// sim_boat next to this one).
    #[arg(long, value_name = "PATH")]
    sim_boat: Option<PathBuf>,
}

#[derive(Args)]
struct MissionArgs {
    #[command(flatten)]
    fleet: FleetArgs,
    /// perfect, or impairments joined by +: loss:P, burst:ENTER:LEAVE[:LOSS],
    /// range:CELLS, partition:0,1:FROM-TO, corrupt:P, dup:P, delay:MS, attack:P.
    #[arg(long, default_value = "perfect")]
    channel: String,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Folder for mission.json, idleness.svg and visits.svg.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the JSON report instead of the summary.
    #[arg(long)]
    json: bool,
    /// With --runner processes: kill boat B's process at the start of step
    /// S and start it again (a reboot), as B:S.
    #[arg(long)]
    restart: Option<String>,
    /// With --runner processes: where each boat's position, battery and
    /// helm come from: `hub` (the simulator's hub datagrams) or `mavlink`
    /// (MAVLink 2 over loopback UDP to a simulated autopilot per boat).
    #[arg(long, default_value = "hub")]
    autopilot: String,
    /// With --autopilot mavlink: boat B's autopilot falls silent from step
    /// FROM until step TO, as B:FROM-TO (the boat holds, then resumes).
    #[arg(long)]
    autopilot_outage: Option<String>,
}

#[derive(Args)]
struct SweepArgs {
    #[command(flatten)]
    fleet: FleetArgs,
    /// Loss rates (i.i.d. and, with --burst, Gilbert–Elliott of the same
    /// mean loss).
    #[arg(long, value_delimiter = ',', default_value = "0,0.1,0.2,0.3,0.4,0.5")]
    losses: Vec<f64>,
    /// Seeds 0..SEEDS per point.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
    /// Also sweep bursty loss (mean burst of 1/LEAVE = 3 frames).
    #[arg(long)]
    burst: bool,
    /// Folder for sweep.csv and retention.svg.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
struct BatteriesArgs {
    /// The fleet; its batteries start at --charges (default: the paper's
    /// spread, permuted by the seed) in the half with batteries.
    #[command(flatten)]
    fleet: FleetArgs,
    /// A channel as `mission --channel` spells it; repeat for several.
    #[arg(long = "channel", default_values_t = [String::from("perfect"), String::from("loss:0.3")])]
    channels: Vec<String>,
    /// Seeds 0..SEEDS per channel (at least 2).
    #[arg(long, default_value_t = 50)]
    seeds: u64,
    /// Print the table's header first.
    #[arg(long)]
    header: bool,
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
    /// lawnmower, greedy, random, rollout[:SAMPLES] (a planner on the ground
    /// truth: the headroom over greedy), planner[:ITERATIONS] (the boat's
    /// fleet planner, greedy its warm start), planner-carry[:ITERATIONS]
    /// (the same, its last plan carried on as a warm start: a teacher on
    /// the ground truth, not a boat), an exported model FILE.onnx, or
    /// FILE.onnx+planner[:ITERATIONS] (the planner, the network's move a
    /// second warm start).
    #[arg(long)]
    policy: String,
    /// The fleet planner decides, this many iterations per decision, the
    /// policy (a FILE.onnx, or greedy) its warm start: the same as
    /// --policy FILE.onnx+planner:I (or planner:I).
    #[arg(long)]
    planner: Option<u32>,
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
struct CompareArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// The policies, comma-separated (as for evaluate --policy).
    #[arg(long, value_delimiter = ',', default_value = "lawnmower,greedy")]
    policies: Vec<String>,
    /// The policies every other one is paired with (those in --policies).
    #[arg(long, value_delimiter = ',', default_value = "lawnmower,greedy")]
    references: Vec<String>,
    #[arg(long, default_value_t = 1000)]
    episodes: u64,
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// Threads (episodes in parallel; the results do not depend on it).
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Print the JSON report (every episode's R and μ) instead of the tables.
    #[arg(long)]
    json: bool,
}

fn compare(args: CompareArgs) -> Result<(), String> {
    let (map, name, cfg) = load(&args.world)?;
    let mut runs = Vec::new();
    for p in &args.policies {
        let make = |env: &firmware_sim::env::Env| policy::by_name(p, env);
        let run = firmware_sim::compare::run_policy(
            &map,
            &cfg,
            &make,
            args.episodes,
            args.seed,
            args.jobs,
        )?;
        eprintln!("{}: {:.1} s", run.policy, run.seconds);
        runs.push(run);
    }
    // References by the name their runs carry (`planner` is `planner:3000`).
    let env = firmware_sim::env::Env::new(map.clone(), cfg.clone(), args.seed)
        .map_err(|e| e.to_string())?;
    let reference_names = args
        .references
        .iter()
        .map(|r| policy::by_name(r, &env).map(|p| p.name()))
        .collect::<Result<Vec<_>, String>>()?;
    let references: Vec<&str> = reference_names.iter().map(String::as_str).collect();
    let report = firmware_sim::compare::Comparison {
        map: name,
        agents: cfg.agents,
        episodes: args.episodes,
        seed: args.seed,
        batteries: cfg.batteries,
        paired: firmware_sim::compare::pair(&runs, &references),
        runs,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", report.markdown());
    }
    Ok(())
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

fn load(
    world: &WorldArgs,
) -> Result<(Arc<onboard::no_heap::world::Map>, String, EnvConfig), String> {
    let file = shore::maps::load(&world.map).map_err(|e| e.to_string())?;
    let mut cfg = EnvConfig::paper(world.agents);
    cfg.batteries = world.battery;
    cfg.failure_probability = world.failure_probability;
    cfg.mission_steps = world.steps;
    cfg.full_battery_moves = DEFAULT_FULL_BATTERY_MOVES;
    Ok((Arc::from(file.map), file.name, cfg))
}

fn evaluate(args: EvaluateArgs) -> Result<(), String> {
    let (map, name, cfg) = load(&args.world)?;
    let env = firmware_sim::env::Env::new(map.clone(), cfg.clone(), args.seed)
        .map_err(|e| e.to_string())?;
    let spec = match args.planner {
        None => args.policy.clone(),
        Some(i) if args.policy.ends_with(".onnx") => format!("{}+planner:{i}", args.policy),
        Some(i) if args.policy == "greedy" => format!("planner:{i}"),
        Some(_) => {
            return Err(format!(
                "--planner with --policy {}: expected a FILE.onnx or greedy as the planner's warm start",
                args.policy
            ));
        }
    };
    let mut policy = policy::by_name(&spec, &env)?;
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
        let best = &report.best;
        let caption = plot::Caption {
            map: name.clone(),
            policy: report.policy.clone(),
            seed: Some(best.seed),
            died_at: best.died_at.clone(),
        };
        let title = format!(
            "{} on {}: the best of {} episodes (episode {}, R {:.2})",
            report.policy, name, report.episodes, best.index, best.reward
        );
        let summary = format!(
            "{}\n{}\n",
            eval::EvalReport::TABLE_HEADER,
            report.table_row()
        );
        let page = (title.as_str(), summary.as_str());
        say_written(&plot::write_folder(
            &dir,
            None,
            &map,
            &caption,
            max_w,
            best.into(),
            page,
        )?);
    }
    Ok(())
}

/// Says each file written, on stderr.
fn say_written(paths: &[std::path::PathBuf]) {
    for p in paths {
        eprintln!("wrote {}", p.display());
    }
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
    use onboard::no_heap::world::observation::View;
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

/// The map of a mission (loaded once per command).
fn fleet_map(fleet: &FleetArgs) -> Result<(Arc<onboard::no_heap::world::Map>, String), String> {
    let file = shore::maps::load(&fleet.map).map_err(|e| e.to_string())?;
    Ok((Arc::from(file.map), file.name))
}

fn mission_spec(fleet: &FleetArgs, channel: &str, seed: u64) -> Result<MissionSpec, String> {
    if fleet.runner != "inprocess" && fleet.runner != "processes" {
        return Err(format!(
            "--runner {:?}: expected inprocess or processes",
            fleet.runner
        ));
    }
    if !(7..=12).contains(&fleet.sf) {
        return Err(format!(
            "--sf {}: LoRa spreading factors are 7..=12",
            fleet.sf
        ));
    }
    let policy = PolicySpec::parse(&fleet.policy).map_err(|e| format!("--policy: {e}"))?;
    let mut spec = MissionSpec::new(fleet.agents, policy, seed);
    spec.channel = ChannelSpec::parse(channel, fleet.sf).map_err(|e| format!("--channel: {e}"))?;
    spec.steps = fleet.steps;
    spec.planner = fleet.planner.map(|iterations| PlannerConfig {
        iterations,
        ..PlannerConfig::default()
    });
    spec.batteries = fleet.battery || fleet.charges.is_some();
    spec.charges = fleet.charges.clone();
    if let Some(c) = &spec.charges
        && (c.len() != fleet.agents || c.iter().any(|x| !(0.0..=1.0).contains(x)))
    {
        return Err(format!(
            "--charges: need {} fractions in [0, 1], got {c:?}",
            fleet.agents
        ));
    }
    Ok(spec)
}

fn run_any(
    fleet: &FleetArgs,
    map: Arc<onboard::no_heap::world::Map>,
    spec: &MissionSpec,
    workdir: Option<&std::path::Path>,
    restart: Option<(usize, u32)>,
    autopilot: &AutopilotArgs,
) -> Result<MissionReport, String> {
    if fleet.runner == "inprocess" {
        if restart.is_some() {
            return Err("--restart needs --runner processes".into());
        }
        if autopilot.mavlink {
            return Err("--autopilot mavlink needs --runner processes".into());
        }
        return mission::run_inprocess(map, spec);
    }
    let workdir = workdir.map(|d| d.join("boats")).unwrap_or_else(|| {
        std::env::temp_dir().join(format!("lakepatrol-mission-{}", std::process::id()))
    });
    let loopback = Loopback {
        sim_boat: fleet.sim_boat.clone().unwrap_or_else(default_sim_boat),
        map_dir: shore::maps::resolve(&fleet.map),
        workdir,
        restart,
        mavlink: autopilot.mavlink,
        autopilot_outage: autopilot.outage,
    };
    run_processes(map, spec, &loopback)
}

/// `--autopilot` and `--autopilot-outage`, parsed.
#[derive(Default)]
struct AutopilotArgs {
    mavlink: bool,
    outage: Option<(usize, u32, u32)>,
}

fn parse_autopilot(kind: &str, outage: Option<&str>) -> Result<AutopilotArgs, String> {
    let mavlink = match kind {
        "hub" => false,
        "mavlink" => true,
        other => return Err(format!("--autopilot {other:?}: expected hub or mavlink")),
    };
    let outage = match outage {
        None => None,
        Some(_) if !mavlink => return Err("--autopilot-outage needs --autopilot mavlink".into()),
        Some(text) => Some(
            text.split_once(':')
                .and_then(|(b, r)| {
                    let (from, to) = r.split_once('-')?;
                    Some((b.parse().ok()?, from.parse().ok()?, to.parse().ok()?))
                })
                .filter(|&(_, from, to)| from < to)
                .ok_or_else(|| {
                    format!("--autopilot-outage {text:?}: expected BOAT:FROM-TO, e.g. 1:10-14")
                })?,
        ),
    };
    Ok(AutopilotArgs { mavlink, outage })
}

fn parse_restart(text: &str) -> Result<(usize, u32), String> {
    text.split_once(':')
        .and_then(|(b, s)| Some((b.parse().ok()?, s.parse().ok()?)))
        .ok_or_else(|| format!("--restart {text:?}: expected BOAT:STEP, e.g. 1:12"))
}

fn run_mission(args: MissionArgs) -> Result<(), String> {
    let mut spec = mission_spec(&args.fleet, &args.channel, args.seed)?;
    let (map, map_name) = fleet_map(&args.fleet)?;
    spec.progress = !args.json;
    let restart = args.restart.as_deref().map(parse_restart).transpose()?;
    let autopilot = parse_autopilot(&args.autopilot, args.autopilot_outage.as_deref())?;
    let report = run_any(
        &args.fleet,
        map.clone(),
        &spec,
        args.out.as_deref(),
        restart,
        &autopilot,
    )?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    if args.json {
        println!("{json}");
    } else {
        print!("{}", report.summary());
    }
    if let Some(dir) = &args.out {
        let caption = plot::Caption {
            map: map_name.clone(),
            policy: report.policy.clone(),
            seed: Some(report.seed),
            died_at: report.boats.iter().map(|b| b.died_at).collect(),
        };
        let title = format!(
            "Mission on {map_name}: {} boats, {}, seed {}",
            report.agents, report.policy, report.seed
        );
        let summary = report.summary();
        say_written(&plot::write_folder(
            dir,
            Some(("mission.json", &json)),
            &map,
            &caption,
            spec.steps,
            (&report).into(),
            (&title, &summary),
        )?);
    }
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), String> {
    let mut kinds = vec![LossKind::Iid];
    if args.burst {
        kinds.push(LossKind::Burst);
    }
    let (map, map_name) = fleet_map(&args.fleet)?;
    // Sweeps run on the hub's positions (the MAVLink path does not change
    // a mission: tests/mission.rs).
    let result = sweep::run(&kinds, &args.losses, args.seeds, |channel, seed| {
        run_any(
            &args.fleet,
            map.clone(),
            &mission_spec(&args.fleet, channel, seed)?,
            None,
            None,
            &AutopilotArgs::default(),
        )
    })?;
    print!("{}", result.table());
    std::fs::create_dir_all(&args.out).map_err(|e| format!("--out: {e}"))?;
    let csv_path = args.out.join("sweep.csv");
    std::fs::write(&csv_path, result.csv()).map_err(|e| format!("{}: {e}", csv_path.display()))?;
    let svg = args.out.join("retention.svg");
    let what = format!(
        "map {} · {} · {} boats · seeds 0..{} per point · reward / the same seed's perfect-channel reward",
        map_name, args.fleet.policy, args.fleet.agents, args.seeds
    );
    plot::write_retention(&svg, &what, &result.series())
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    eprintln!("wrote {} and {}", csv_path.display(), svg.display());
    Ok(())
}

fn run_batteries(args: BatteriesArgs) -> Result<(), String> {
    let (map, _) = fleet_map(&args.fleet)?;
    let points = batteries::run(&args.channels, args.seeds, |channel, seed, on| {
        let mut spec = mission_spec(&args.fleet, channel, seed)?;
        spec.batteries = on;
        if !on {
            spec.charges = None;
        }
        run_any(
            &args.fleet,
            map.clone(),
            &spec,
            None,
            None,
            &AutopilotArgs::default(),
        )
    })?;
    // A model by its file's stem, as `compare` names it; a baseline as given.
    let policy = std::path::Path::new(&args.fleet.policy);
    let mut name = policy
        .file_stem()
        .unwrap_or(policy.as_os_str())
        .to_string_lossy()
        .into_owned();
    if let Some(iterations) = args.fleet.planner {
        name += &format!("+planner:{iterations}");
    }
    if args.header {
        print!("{}", batteries::TABLE_HEADER);
    }
    print!("{}", batteries::table_rows(&name, &points));
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Evaluate(args) => evaluate(args),
        Command::Compare(args) => compare(args),
        Command::Bench(args) => run_bench(args),
        Command::Rollout(args) => rollout(args),
        Command::Mission(args) => run_mission(args),
        Command::Sweep(args) => run_sweep(args),
        Command::Batteries(args) => run_batteries(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("firmware_sim: {message}");
            ExitCode::from(2)
        }
    }
}
