//! The `onboard` binary: a thin clap front end over the library.
//!
//! Each subcommand turns its flags into validated values, does its work and
//! prints one clear sentence on failure. Exit codes: 0 success, 2 invalid
//! input (bad flags, bad key, invalid frame).

mod frame_tool;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "onboard",
    version,
    about = "lakepatrol boat agent and field tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Decode or encode captured radio frames.
    #[command(subcommand)]
    Frame(frame_tool::FrameCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Frame(cmd) => frame_tool::run(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("onboard: {message}");
            ExitCode::from(2)
        }
    }
}
