//! `store_writer --store FILE --epoch E`: a boat's sample store under
//! power-cut trials. It opens the store as a boat does at boot (saying
//! what it recovered), then appends samples as fast as the card takes
//! them, printing `stored SEQ` after each append has returned (synced:
//! what the boat would now send, and the shore could acknowledge), until
//! it is killed. `firmware_sim power-cuts` runs it; nobody runs it by hand.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use onboard::boat::store::Store;
use onboard::no_heap::water::sample::{LatLonE7, Sample, SampleKind};
use onboard::no_heap::water::{Measurement, Parameter, Reading};
use onboard::protocol::Cell;

#[derive(Parser)]
#[command(
    name = "store_writer",
    version,
    about = "A boat's sample store written until it is killed (the power-cut trials of firmware_sim power-cuts)"
)]
struct Args {
    /// The store file (opened, its torn tail dropped, then appended to).
    #[arg(long)]
    store: PathBuf,
    /// This boot's epoch (each trial is a new boot).
    #[arg(long)]
    epoch: u16,
}

fn main() -> ExitCode {
    let args: Args = match onboard::boat::command_line::parse("store_writer") {
        Ok(args) => args,
        Err(code) => return code,
    };
    let opened = match Store::open(&args.store, u64::MAX) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("store_writer: {e}");
            return ExitCode::from(2);
        }
    };
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "opened {} {}", opened.records, opened.torn_bytes);
    let _ = out.flush();
    let mut store = opened.store;
    let mut reading = Reading::NONE_FITTED;
    reading.set(Parameter::Ph, Measurement::checked(Parameter::Ph, 7.25));
    for seq in 0u32.. {
        let sample = Sample {
            kind: if seq % 4 == 0 {
                SampleKind::Station
            } else {
                SampleKind::EnRoute
            },
            boat: 0,
            epoch: args.epoch,
            seq,
            step: seq / 10,
            utc_ms: Some(1_798_761_600_000 + u64::from(seq)),
            position: LatLonE7::new(-252_900_000, -573_100_000),
            cell: Cell::new(5, 6),
            reading,
        };
        if let Err(e) = store.append(&sample) {
            eprintln!("store_writer: {e}");
            return ExitCode::from(1);
        }
        let _ = writeln!(out, "stored {seq}");
        let _ = out.flush();
    }
    ExitCode::SUCCESS
}
