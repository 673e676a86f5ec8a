//! `sim_boat --config boat.toml --hub ADDR`: one boat of a simulator
//! mission of boat processes. It reads the `boat.toml` a real boat would,
//! assembles the boat and runs its loop exactly as `onboard run` does, on
//! the simulator hub's clock and radio (and its position and battery when
//! the boat has no `[autopilot]`). `firmware_sim mission --runner
//! processes` starts one per boat; nobody runs it by hand.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

#[derive(Parser)]
#[command(
    name = "sim_boat",
    version,
    about = "One boat of a simulator mission of boat processes, on the simulator's lock-step hub"
)]
struct Args {
    /// The boat's boat.toml (its [link] is not opened: the hub is the radio).
    #[arg(long)]
    config: PathBuf,
    /// The simulator hub's UDP address (127.0.0.1:PORT).
    #[arg(long)]
    hub: String,
    /// The mission's seed, when the boat's [samples] are to be taken with
    /// simulated probes in that mission's water.
    #[arg(long)]
    water_seed: Option<u64>,
}

fn main() -> ExitCode {
    let args: Args = match onboard::boat::command_line::parse("sim_boat") {
        Ok(args) => args,
        Err(code) => return code,
    };
    let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info"))
        .format(|buf, r| writeln!(buf, "{:<5} {}", r.level(), r.args()))
        .try_init();
    match firmware_sim::lockstep::run_boat(&args.config, &args.hub, args.water_seed) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            log::error!("sim_boat: {e}");
            ExitCode::from(2)
        }
    }
}
