//! `firmware_sim`: evaluate and compare policies on the ground-truth
//! simulator, run missions of boats over the channel model, measure its
//! throughput. Thin: flags are parsed into typed values (policies in the
//! one grammar of [`PolicyName`], sets of choices as enums), validated
//! into a spec, the work is the library's, and the result is printed.
//! Exit codes: 0 success, 2 invalid input.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use clap::{Args, Parser, Subcommand, ValueEnum};
use firmware_sim::channel::ChannelSpec;
use firmware_sim::env::{
    DEFAULT_FAILURE_PROBABILITY, DEFAULT_FULL_BATTERY_MOVES, DEFAULT_MISSION_STEPS, Env, EnvConfig,
};
use firmware_sim::error::{ArgError, SimError};
use firmware_sim::loopback::{Loopback, default_sim_boat, run_processes};
use firmware_sim::mission::{self, MissionReport, MissionSpec, PolicySpec};
use firmware_sim::policy::PolicyName;
use firmware_sim::rollout::Views;
use firmware_sim::sweep::{self, LossKind};
use firmware_sim::water::{self, Truth, WaterSpec};
use firmware_sim::{batteries, bench, eval};
use onboard::no_heap::water::Parameter;
use onboard::no_heap::world::Map;

#[derive(Parser)]
#[command(
    name = "firmware_sim",
    version,
    about = "lakepatrol ground-truth simulator",
    after_help = "Policies, everywhere one is named: lawnmower, greedy, random, rollout[:K], planner[:I[:H[:D]]], planner-carry[:…], FILE.onnx, FILE.onnx+planner[:I[:H[:D]]]. Exit codes: 0 success; 2 invalid input, said in one line on stderr."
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
    /// One mission of boats over the channel model (in this process, or
    /// one boat process each); prints a summary, writes a JSON report and
    /// the mission's pictures into --out.
    Mission(MissionArgs),
    /// Missions over loss rates × seeds: a CSV and a retention plot.
    Sweep(SweepArgs),
    /// The same missions with batteries and without, seed for seed: the
    /// reward the batteries cost on each channel (a Markdown row each).
    Batteries(BatteriesArgs),
    /// The lake's ground-truth water of a seed (background and drifting
    /// algae blooms): pictures of each parameter at the mission's start,
    /// middle and end, and the blooms' list.
    Water(WaterArgs),
    /// How well each policy maps the water: every boat samples each cell
    /// it arrives in, the Gaussian-process and inverse-distance estimates
    /// are scored against the truth (RMSE, R²), paired over the episodes.
    Survey(SurveyArgs),
    /// The boat's sample store under power cuts: a writer process killed
    /// at random instants, the store reopened as a rebooting boat does;
    /// every sample said stored must survive, none twice.
    PowerCuts(PowerCutsArgs),
}

#[derive(Args)]
struct PowerCutsArgs {
    /// Kills (each a boot with its own epoch).
    #[arg(long, default_value_t = 1000)]
    trials: u32,
    /// Each kill comes 1..=MAX_MS ms after the writer starts.
    #[arg(long, default_value_t = 40)]
    max_ms: u64,
    /// The seed of the kill instants.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Folder for the store (default: a temporary one).
    #[arg(long)]
    dir: Option<PathBuf>,
    /// The store_writer binary (default: beside this one).
    #[arg(long)]
    writer: Option<PathBuf>,
    /// Print the JSON report instead of the line.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct SurveyArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// The policies, comma-separated (the first is the one the others are
    /// paired with).
    #[arg(long, value_delimiter = ',', default_value = "lawnmower,greedy")]
    policies: Vec<PolicyName>,
    /// The parameter mapped (temp, ph, do, orp, ec).
    #[arg(long, default_value = "do")]
    parameter: String,
    /// Episodes 0..EPISODES of --seed, the same (deploy, failures, water)
    /// for every policy.
    #[arg(long, default_value_t = 300)]
    episodes: u64,
    /// The episodes' seed.
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// Seconds a step lasts (the water changes with them).
    #[arg(long, default_value_t = 900.0)]
    step_s: f64,
    /// Threads (the results do not depend on it).
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Print the JSON report (every episode's scores) instead of the tables.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct WaterArgs {
    /// A map folder, or the name of one under maps/.
    #[arg(long, default_value = "ypacarai_14x10")]
    map: String,
    /// The water's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Blooms over the mission.
    #[arg(long, default_value_t = 2)]
    blooms: usize,
    /// Where the wind drives the blooms, degrees clockwise from north.
    #[arg(long, default_value_t = 45.0)]
    wind_deg: f64,
    /// How fast the blooms drift, m/s.
    #[arg(long, default_value_t = 0.1)]
    drift_m_per_s: f64,
    /// The mission's length, hours.
    #[arg(long, default_value_t = 7.5)]
    hours: f64,
    /// Parameters to draw (temp, ph, do, orp, ec), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [String::from("do"), String::from("ph")])]
    parameters: Vec<String>,
    /// Folder for truth_PARAM_K.svg (K = 0 start, 1 middle, 2 end).
    #[arg(long)]
    out: PathBuf,
}

/// How a mission's boats run.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Runner {
    /// The boats polled in this process.
    Inprocess,
    /// One boat process (sim_boat) per boat, over loopback UDP.
    Processes,
}

/// Where each boat's position, battery and helm come from (processes).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Autopilot {
    /// The simulator's hub datagrams.
    Hub,
    /// MAVLink 2 over loopback UDP to a simulated autopilot per boat.
    Mavlink,
}

/// Whose observation `rollout` writes.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum View {
    /// The shared image.
    Shared,
    /// Each boat's ego image.
    #[value(name = "per_boat")]
    PerBoat,
}

/// `B:S`: a boat and a step.
fn boat_step(text: &str) -> Result<(usize, u32), String> {
    text.split_once(':')
        .and_then(|(b, s)| Some((b.parse().ok()?, s.parse().ok()?)))
        .ok_or_else(|| format!("{text:?}: expected BOAT:STEP, e.g. 1:12"))
}

/// `B:FROM-TO`: a boat and the steps from FROM until TO.
fn boat_steps(text: &str) -> Result<(usize, u32, u32), String> {
    text.split_once(':')
        .and_then(|(b, r)| {
            let (from, to) = r.split_once('-')?;
            Some((b.parse().ok()?, from.parse().ok()?, to.parse().ok()?))
        })
        .filter(|&(_, from, to)| from < to)
        .ok_or_else(|| format!("{text:?}: expected BOAT:FROM-TO, e.g. 1:10-14"))
}

/// A LoRa spreading factor, 7..=12.
fn spreading_factor(text: &str) -> Result<u8, String> {
    text.parse::<u8>()
        .ok()
        .filter(|sf| (7..=12).contains(sf))
        .ok_or_else(|| format!("{text:?}: LoRa spreading factors are 7..=12"))
}

#[derive(Args)]
struct FleetArgs {
    /// A map folder, or the name of one under maps/.
    #[arg(long, default_value = "ypacarai_14x10")]
    map: String,
    /// Number of boats (1..=8, at most the map's deploy cells).
    #[arg(long, default_value_t = 3)]
    agents: usize,
    /// What the boats patrol with: lawnmower, greedy, planner[:I[:H[:D]]],
    /// FILE.onnx or FILE.onnx+planner[:I[:H[:D]]] (a model that is
    /// refused leaves its boats on the lawn mower).
    #[arg(long, default_value = "models/ddql_n3.onnx")]
    policy: PolicyName,
    /// Batteries on.
    #[arg(long)]
    battery: bool,
    /// Every boat decides with the fleet planner, this many iterations
    /// per decision, the policy (a FILE.onnx, or greedy) its warm start:
    /// the same as --policy FILE.onnx+planner:I (or planner:I).
    #[arg(long, value_name = "I")]
    planner: Option<u32>,
    /// Initial charges (fractions, one per boat), e.g. 1,0.85,0.7; default:
    /// the paper's spread, permuted by the seed.
    #[arg(long, value_delimiter = ',')]
    charges: Option<Vec<f64>>,
    /// Steps of the mission.
    #[arg(long, default_value_t = DEFAULT_MISSION_STEPS)]
    steps: u32,
    /// LoRa spreading factor (7..=12) for time on air.
    #[arg(long, default_value = "9", value_parser = spreading_factor)]
    sf: u8,
    /// How the boats run.
    #[arg(long, value_enum, default_value_t = Runner::Inprocess)]
    runner: Runner,
    /// The boat process binary for --runner processes (default: the
    /// sim_boat next to this one, or $LAKEPATROL_SIM_BOAT).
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
    /// The mission's seed: deploy cells, charges, move failures, the
    /// channel's draws and the planner's.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Folder for mission.json, idleness.svg, visits.svg and index.html
    /// (and, with --runner processes, the boats' files under boats/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the JSON report instead of the summary.
    #[arg(long)]
    json: bool,
    /// With --runner processes: kill boat B's process at the start of step
    /// S and start it again (a reboot), as B:S.
    #[arg(long, value_name = "B:S", value_parser = boat_step)]
    restart: Option<(usize, u32)>,
    /// With --runner processes: where each boat's position, battery and
    /// helm come from.
    #[arg(long, value_enum, default_value_t = Autopilot::Hub)]
    autopilot: Autopilot,
    /// With --autopilot mavlink: boat B's autopilot falls silent from step
    /// FROM until step TO, as B:FROM-TO (the boat holds, then resumes).
    #[arg(long, value_name = "B:FROM-TO", value_parser = boat_steps)]
    autopilot_outage: Option<(usize, u32, u32)>,
    /// The boats sample the simulated water (every circuit, read by the
    /// boat's own EZO driver) into their stores under --out/boats/; at the
    /// end they are synced at the dock into --out/samples.db, with
    /// samples.csv, samples.geojson and each parameter's map. Needs --out
    /// and --runner inprocess.
    #[arg(long)]
    samples: bool,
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
    /// The shared image, or the ego image of each boat.
    #[arg(long, value_enum, default_value_t = View::Shared)]
    view: View,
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
    /// Any policy (see the list below): e.g. greedy, planner:3000,
    /// models/ddql_n3.onnx, models/ddql_n3.onnx+planner.
    #[arg(long)]
    policy: PolicyName,
    /// The fleet planner decides, this many iterations per decision, the
    /// policy (a FILE.onnx, or greedy) its warm start: the same as
    /// --policy FILE.onnx+planner:I (or planner:I).
    #[arg(long, value_name = "I")]
    planner: Option<u32>,
    /// Episodes 0..EPISODES of --seed.
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    /// The episodes' seed (episode i runs from episode_seed(seed, i)).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of the table row.
    #[arg(long)]
    json: bool,
    /// Write the pictures of the best episode into this folder.
    #[arg(long)]
    plot: Option<PathBuf>,
}

#[derive(Args)]
struct CompareArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// The policies, comma-separated (see the list below).
    #[arg(long, value_delimiter = ',', default_value = "lawnmower,greedy")]
    policies: Vec<PolicyName>,
    /// The policies every other one is paired with (those in --policies).
    #[arg(long, value_delimiter = ',', default_value = "lawnmower,greedy")]
    references: Vec<PolicyName>,
    /// Episodes 0..EPISODES of --seed, the same for every policy.
    #[arg(long, default_value_t = 1000)]
    episodes: u64,
    /// The episodes' seed (11 is the held-out one of docs/RESULTS.md).
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// Threads (episodes in parallel; the results do not depend on it).
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Print the JSON report (every episode's R and μ) instead of the tables.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct BenchArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// Seconds per measurement.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Print one JSON object per measurement.
    #[arg(long)]
    json: bool,
}

/// The map and the environment's configuration of `world`.
fn world(world: &WorldArgs) -> Result<(Arc<Map>, String, EnvConfig), SimError> {
    let file = shore::maps::load(&world.map).map_err(shore::ShoreError::from)?;
    let mut cfg = EnvConfig::paper(world.agents);
    cfg.batteries = world.battery;
    cfg.failure_probability = world.failure_probability;
    cfg.mission_steps = world.steps;
    cfg.full_battery_moves = DEFAULT_FULL_BATTERY_MOVES;
    Ok((Arc::from(file.map), file.name, cfg))
}

fn json<T: serde::Serialize>(value: &T) -> Result<String, SimError> {
    serde_json::to_string(value).map_err(|source| SimError::Json {
        what: "--json",
        source,
    })
}

/// Says each file written, on stderr.
fn say_written(paths: &[PathBuf]) {
    for p in paths {
        eprintln!("wrote {}", p.display());
    }
}

fn evaluate(args: EvaluateArgs) -> Result<(), SimError> {
    let (map, name, cfg) = world(&args.world)?;
    let env = Env::new(map.clone(), cfg.clone(), args.seed)?;
    let policy = match args.planner {
        None => args.policy,
        Some(i) => args.policy.with_planner(i)?,
    };
    let mut policy = policy.build(&env)?;
    let max_w = cfg.mission_steps;
    let report = eval::evaluate(
        map.clone(),
        &name,
        cfg,
        policy.as_mut(),
        args.episodes,
        args.seed,
    )?;
    if args.json {
        println!("{}", json(&report)?);
    } else {
        println!(
            "{} on {}, {} episodes, seed {}",
            report.policy, name, report.episodes, report.seed
        );
        println!("{}", eval::EvalReport::TABLE_HEADER);
        println!("{}", report.table_row());
    }
    if let Some(dir) = args.plot {
        say_written(&report.write_best(&dir, &map, max_w)?);
    }
    Ok(())
}

fn compare(args: CompareArgs) -> Result<(), SimError> {
    let (map, name, cfg) = world(&args.world)?;
    let mut runs = Vec::new();
    for p in &args.policies {
        let make = |env: &Env| p.build(env);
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
    let env = Env::new(map.clone(), cfg.clone(), args.seed)?;
    let reference_names = args
        .references
        .iter()
        .map(|r| r.build(&env).map(|p| p.name()))
        .collect::<Result<Vec<_>, SimError>>()?;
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
        println!("{}", json(&report)?);
    } else {
        print!("{}", report.markdown());
    }
    Ok(())
}

fn run_bench(args: BenchArgs) -> Result<(), SimError> {
    let (map, name, cfg) = world(&args.world)?;
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        let value = args.seconds.to_string();
        return Err(ArgError::new("--seconds", value, "a positive number of seconds").into());
    }
    let duration = Duration::from_secs_f64(args.seconds);
    for observe in [false, true] {
        let r = bench::throughput(map.clone(), cfg.clone(), duration, observe)?;
        if args.json {
            println!("{}", json(&r)?);
        } else {
            println!("{name}, {}", r.line(observe));
        }
    }
    Ok(())
}

fn rollout(args: RolloutArgs) -> Result<(), SimError> {
    let (map, _, cfg) = world(&args.world)?;
    let views = match args.view {
        View::Shared => Views::Shared,
        View::PerBoat => Views::PerBoat,
    };
    firmware_sim::rollout::write(map, cfg, args.seed, views, &args.out)
}

/// A fleet's flags, validated into the spec of one mission on `channel`
/// from `seed`.
fn mission_spec(fleet: &FleetArgs, channel: &str, seed: u64) -> Result<MissionSpec, SimError> {
    let name = match fleet.planner {
        None => fleet.policy.clone(),
        Some(i) => fleet.policy.clone().with_planner(i)?,
    };
    let (policy, planner) = PolicySpec::from_name(&name)?;
    let mut spec = MissionSpec::new(fleet.agents, policy, seed);
    spec.planner = planner;
    spec.channel = ChannelSpec::parse(channel, fleet.sf)?;
    spec.steps = fleet.steps;
    spec.batteries = fleet.battery || fleet.charges.is_some();
    spec.charges = fleet.charges.clone();
    if let Some(c) = &spec.charges
        && (c.len() != fleet.agents || c.iter().any(|x| !(0.0..=1.0).contains(x)))
    {
        let expected = format!("{} fractions in [0, 1], one a boat", fleet.agents);
        return Err(ArgError::new("--charges", format!("{c:?}"), expected).into());
    }
    Ok(spec)
}

/// What a mission of processes adds: the boats' folder, a restart, the
/// autopilot over MAVLink and its outage.
#[derive(Default)]
struct ProcessArgs {
    workdir: Option<PathBuf>,
    restart: Option<(usize, u32)>,
    mavlink: bool,
    outage: Option<(usize, u32, u32)>,
}

/// The map a fleet's flags name.
fn fleet_map(fleet: &FleetArgs) -> Result<(Arc<Map>, String), SimError> {
    let file = shore::maps::load(&fleet.map).map_err(shore::ShoreError::from)?;
    Ok((Arc::from(file.map), file.name))
}

fn run_any(
    fleet: &FleetArgs,
    map: Arc<Map>,
    spec: &MissionSpec,
    processes: ProcessArgs,
) -> Result<MissionReport, SimError> {
    if fleet.runner == Runner::Inprocess {
        let needs_processes =
            |key, value: String| ArgError::new(key, value, "--runner processes beside it").into();
        if let Some((boat, step)) = processes.restart {
            return Err(needs_processes("--restart", format!("{boat}:{step}")));
        }
        if processes.mavlink {
            return Err(needs_processes("--autopilot", "mavlink".into()));
        }
        return Ok(mission::run_inprocess(map, spec)?);
    }
    let workdir = processes.workdir.unwrap_or_else(|| {
        std::env::temp_dir().join(format!("lakepatrol-mission-{}", std::process::id()))
    });
    let loopback = Loopback {
        sim_boat: fleet.sim_boat.clone().unwrap_or_else(default_sim_boat),
        map_dir: shore::maps::resolve(&fleet.map),
        workdir,
        restart: processes.restart,
        mavlink: processes.mavlink,
        autopilot_outage: processes.outage,
    };
    Ok(run_processes(map, spec, &loopback)?)
}

fn run_mission(args: MissionArgs) -> Result<(), SimError> {
    let mut spec = mission_spec(&args.fleet, &args.channel, args.seed)?;
    let (map, map_name) = fleet_map(&args.fleet)?;
    spec.progress = !args.json;
    let mavlink = args.autopilot == Autopilot::Mavlink;
    if args.autopilot_outage.is_some() && !mavlink {
        let expected = "--autopilot mavlink beside it";
        return Err(ArgError::new("--autopilot-outage", "", expected).into());
    }
    if args.samples {
        let Some(out) = &args.out else {
            return Err(ArgError::new(
                "--samples",
                "",
                "--out beside it (where the stores and tables go)",
            )
            .into());
        };
        spec.samples = Some(out.join("boats"));
    }
    let processes = ProcessArgs {
        workdir: args.out.as_deref().map(|d| d.join("boats")),
        restart: args.restart,
        mavlink,
        outage: args.autopilot_outage,
    };
    let report = run_any(&args.fleet, map.clone(), &spec, processes)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|source| SimError::Json {
                what: "--json",
                source,
            })?
        );
    } else {
        print!("{}", report.summary());
    }
    if let Some(dir) = &args.out {
        let written = match &spec.samples {
            Some(stores) => report.write_folder_with_samples(dir, &map_name, &map, stores)?,
            None => report.write_folder(dir, &map_name, &map)?,
        };
        say_written(&written);
    }
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), SimError> {
    let mut kinds = vec![LossKind::Iid];
    if args.burst {
        kinds.push(LossKind::Burst);
    }
    let (map, map_name) = fleet_map(&args.fleet)?;
    // Sweeps run on the hub's positions (the MAVLink path does not change
    // a mission: tests/mission.rs).
    let result = sweep::run(&kinds, &args.losses, args.seeds, |channel, seed| {
        let spec = mission_spec(&args.fleet, channel, seed)?;
        run_any(&args.fleet, map.clone(), &spec, ProcessArgs::default())
    })?;
    print!("{}", result.table());
    let what = format!(
        "map {} · {} · {} boats · seeds 0..{} per point · reward / the same seed's perfect-channel reward",
        map_name,
        batteries::policy_label(&args.fleet.policy, args.fleet.planner),
        args.fleet.agents,
        args.seeds
    );
    say_written(&result.write(&args.out, &what)?);
    Ok(())
}

fn run_batteries(args: BatteriesArgs) -> Result<(), SimError> {
    let (map, _) = fleet_map(&args.fleet)?;
    let points = batteries::run(&args.channels, args.seeds, |channel, seed, on| {
        let mut spec = mission_spec(&args.fleet, channel, seed)?;
        spec.batteries = on;
        if !on {
            spec.charges = None;
        }
        run_any(&args.fleet, map.clone(), &spec, ProcessArgs::default())
    })?;
    if args.header {
        print!("{}", batteries::TABLE_HEADER);
    }
    let name = batteries::policy_label(&args.fleet.policy, args.fleet.planner);
    print!("{}", batteries::table_rows(&name, &points));
    Ok(())
}

fn run_water(args: WaterArgs) -> Result<(), SimError> {
    let file = shore::maps::load(&args.map).map_err(shore::ShoreError::from)?;
    if !(args.hours.is_finite() && args.hours > 0.0) {
        let expected = "a positive number of hours";
        return Err(ArgError::new("--hours", args.hours.to_string(), expected).into());
    }
    if !(args.drift_m_per_s.is_finite() && args.drift_m_per_s >= 0.0 && args.wind_deg.is_finite()) {
        let value = format!("{} m/s to {}°", args.drift_m_per_s, args.wind_deg);
        return Err(ArgError::new("--drift-m-per-s", value, "a speed ≥ 0 and a direction").into());
    }
    let parameters = args
        .parameters
        .iter()
        .map(|name| {
            Parameter::from_name(name).ok_or_else(|| {
                ArgError::new("--parameters", name.as_str(), "temp, ph, do, orp or ec")
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let spec = WaterSpec {
        seed: args.seed,
        blooms: args.blooms,
        wind_deg: args.wind_deg,
        drift_m_per_s: args.drift_m_per_s,
        mission_s: args.hours * 3600.0,
    };
    let map = &file.map;
    let cell = f64::from(map.cell_size_m());
    let truth = Truth::new(map.cols() as f64 * cell, map.rows() as f64 * cell, spec);
    for (i, b) in truth.blooms().iter().enumerate() {
        println!(
            "bloom {i}: from {:.1} h to {:.1} h, radius {:.0} m, starting at cell ({:.1}, {:.1})",
            b.start_s / 3600.0,
            b.end_s / 3600.0,
            b.radius_m,
            b.y_m / cell,
            b.x_m / cell
        );
    }
    say_written(&water::write_pictures(
        &args.out,
        map,
        &file.name,
        &truth,
        &parameters,
    )?);
    Ok(())
}

fn run_survey(args: SurveyArgs) -> Result<(), SimError> {
    let (map, name, cfg) = world(&args.world)?;
    let parameter = Parameter::from_name(&args.parameter).ok_or_else(|| {
        ArgError::new(
            "--parameter",
            args.parameter.as_str(),
            "temp, ph, do, orp or ec",
        )
    })?;
    if !(args.step_s.is_finite() && args.step_s > 0.0) {
        return Err(ArgError::new(
            "--step-s",
            args.step_s.to_string(),
            "a positive number of seconds",
        )
        .into());
    }
    if args.episodes < 2 {
        return Err(ArgError::new(
            "--episodes",
            args.episodes.to_string(),
            "at least 2 (an interval needs two)",
        )
        .into());
    }
    let spec = firmware_sim::survey::SurveySpec {
        parameter,
        episodes: args.episodes,
        seed: args.seed,
        step_s: args.step_s,
        jobs: args.jobs,
    };
    let report = firmware_sim::survey::compare(&map, &name, &cfg, &args.policies, &spec)?;
    if args.json {
        println!("{}", json(&report)?);
    } else {
        print!("{}", report.markdown());
    }
    Ok(())
}

fn run_power_cuts(args: PowerCutsArgs) -> Result<(), SimError> {
    let writer = args.writer.unwrap_or_else(|| {
        let exe = std::env::current_exe().unwrap_or_default();
        exe.with_file_name("store_writer")
    });
    let dir = args.dir.unwrap_or_else(|| {
        std::env::temp_dir().join(format!("lakepatrol-power-cuts-{}", std::process::id()))
    });
    let report = firmware_sim::power_cuts::run(&writer, &dir, args.trials, args.max_ms, args.seed)?;
    if args.json {
        println!("{}", json(&report)?);
    } else {
        println!("{}", report.line());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli: Cli = match onboard::boat::command_line::parse("firmware_sim") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Evaluate(args) => evaluate(args),
        Command::Compare(args) => compare(args),
        Command::Bench(args) => run_bench(args),
        Command::Rollout(args) => rollout(args),
        Command::Mission(args) => run_mission(args),
        Command::Sweep(args) => run_sweep(args),
        Command::Batteries(args) => run_batteries(args),
        Command::Water(args) => run_water(args),
        Command::Survey(args) => run_survey(args),
        Command::PowerCuts(args) => run_power_cuts(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("firmware_sim: {message}");
            ExitCode::from(2)
        }
    }
}
