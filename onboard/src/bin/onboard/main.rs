//! The `onboard` binary (feature `cli`; the boat ships it with `boat`, the default): a thin clap front end over the
//! library. May use everything of `onboard::no_heap` and `onboard::boat`, and
//! `clap`; holds no rule of its own.
//!
//! Each subcommand turns its flags into validated values, does its work and
//! prints one clear sentence on failure. Exit codes: 0 success, 1 a model
//! that fails verification, 2 invalid input (bad flags, key, frame, file).

mod frame;
mod logger;
mod model;
mod run;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "onboard",
    version,
    about = "lakepatrol boat agent and field tools",
    after_help = "Exit codes: 0 success; 1 a model that fails verification; 2 invalid input (bad flags, key, frame or file), said in one line on stderr. Every input and its errors: docs/inputs.md."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Decode or encode captured radio frames.
    #[command(subcommand)]
    Frame(frame::FrameCommand),
    /// Run the boat's agent on the links of a boat.toml.
    Run {
        /// The boat's boat.toml (docs/deploy.md): its links, map, model,
        /// fleet and mission.
        #[arg(long)]
        config: PathBuf,
    },
    /// Print a model's metadata and shapes (after checking the contract).
    Inspect {
        /// The exported model, NAME.onnx.
        model: PathBuf,
    },
    /// Recompute a model's golden vectors; exit 0 only if every runtime
    /// reproduces them within the tolerance with the same greedy actions.
    VerifyModel {
        /// The exported model, NAME.onnx.
        model: PathBuf,
        /// Default: the model's path with the `.golden` extension.
        #[arg(long)]
        golden: Option<PathBuf>,
        /// The runtimes to check. Default: all with `ort`, tract without.
        #[arg(long, value_enum, default_value_t = if cfg!(feature = "ort") { model::Runtime::All } else { model::Runtime::Tract })]
        runtime: model::Runtime,
        /// Also write a golden file with the same inputs and this build's
        /// tract outputs (to check another machine's build against this one).
        #[arg(long, value_name = "FILE")]
        write_golden: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli: Cli = match onboard::boat::command_line::parse("onboard") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result: Result<(), Box<dyn std::error::Error>> = match cli.command {
        Command::Frame(cmd) => frame::run(cmd).map_err(Into::into),
        Command::Inspect { model } => model::inspect(&model).map_err(Into::into),
        Command::Run { config } => {
            logger::init();
            match run::run(&config) {
                Ok(()) => Ok(()),
                Err(message) => {
                    // Through the logger: under systemd, with its priority.
                    ::log::error!("onboard: {message}");
                    return ExitCode::from(2);
                }
            }
        }
        Command::VerifyModel {
            model,
            golden,
            runtime,
            write_golden,
        } => match model::verify(&model, golden, runtime, write_golden) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(1),
            Err(e) => Err(e.into()),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("onboard: {message}");
            ExitCode::from(2)
        }
    }
}
