//! `shore`: the crew's tools on the shore. Thin: flags become a validated
//! request, the work is in the library, the result is printed. Exit
//! codes: 0 success, 2 invalid input (said in one line on stderr).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use shore::{ShoreError, exports, lake_import, maps, review, samples, survey};

#[derive(Parser)]
#[command(
    name = "shore",
    version,
    about = "lakepatrol on the shore: import a lake, review a mission from its boats' logs, keep and export the fleet's water samples",
    after_help = "Exit codes: 0 success; 2 invalid input (bad flags or files), said in one line on stderr. Every input and its errors: docs/inputs.md."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Map folders: `map import` makes one from a GIS outline.
    #[command(subcommand)]
    Map(MapCommand),
    /// A mission from its boats' event logs (`event_log` in boat.toml):
    /// the summary, and with --out review.json, the idleness and visit
    /// maps and index.html, as `firmware_sim mission --out` draws them.
    Review(ReviewArgs),
    /// The fleet's water samples: the shore's database, a boat's store
    /// file synced into it at the dock, the tables a lake authority opens.
    #[command(subcommand)]
    Samples(SamplesCommand),
}

#[derive(Subcommand)]
enum SamplesCommand {
    /// The dock sync: each boat's sample store file
    /// into the database; a sample already there is not stored twice.
    /// With --out, samples.csv and samples.geojson are written afresh.
    Import(SamplesImportArgs),
    /// samples.csv (ISO 8601 UTC times, units in the column names) and
    /// samples.geojson (RFC 7946 points; QGIS opens it) from the database.
    Export(SamplesExportArgs),
    /// Each parameter's map from the samples: a Gaussian-process estimate
    /// over the water cells, as map_P.svg (samples marked), map_P_sd.svg
    /// (its uncertainty) and map_P.geojson (the cells as polygons, for
    /// QGIS; needs the map's [geo] frame).
    Map(SamplesMapArgs),
}

#[derive(Args)]
struct SamplesMapArgs {
    /// The shore's sample database (SQLite).
    #[arg(long, default_value = "samples.db")]
    db: PathBuf,
    /// The boats' map: a map folder, or the name of one under maps/.
    #[arg(long, default_value = "ypacarai_14x10")]
    map: String,
    /// Folder for the pictures and grids.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
struct SamplesImportArgs {
    /// The shore's sample database (SQLite; created if missing).
    #[arg(long, default_value = "samples.db")]
    db: PathBuf,
    /// Folder for samples.csv and samples.geojson after the import.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The boats' store files.
    #[arg(required = true)]
    stores: Vec<PathBuf>,
}

#[derive(Args)]
struct SamplesExportArgs {
    /// The shore's sample database (SQLite).
    #[arg(long, default_value = "samples.db")]
    db: PathBuf,
    /// Folder for samples.csv and samples.geojson.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Subcommand)]
enum MapCommand {
    /// A map folder (mask.csv, importance.csv, map.toml with [geo]) from a
    /// lake outline: GeoJSON Polygon or MultiPolygon, WGS84, islands as holes.
    Import(ImportArgs),
}

/// `LAT,LON` in degrees.
fn lat_lon(pair: &str) -> Result<(f64, f64), String> {
    pair.split_once(',')
        .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)))
        .filter(|&(a, b): &(f64, f64)| a.is_finite() && b.is_finite())
        .ok_or_else(|| format!("{pair:?}: expected LAT,LON in degrees"))
}

/// `LAT,LON;LAT,LON;…`.
fn lat_lons(text: &str) -> Result<Vec<(f64, f64)>, String> {
    text.split(';').map(lat_lon).collect()
}

#[derive(Args)]
struct ImportArgs {
    /// The outline: GeoJSON (a geometry, feature or feature collection),
    /// or an ESRI shapefile of polygons (FILE.shp, its .shx beside it).
    #[arg(long)]
    outline: PathBuf,
    /// The cell size in metres.
    #[arg(long)]
    cell_size_m: f64,
    /// The map folder to write.
    #[arg(long)]
    out: PathBuf,
    /// The map's name (default: the folder's).
    #[arg(long)]
    name: Option<String>,
    /// Sample points, CSV `lat,lon,value` a line: interpolated (inverse
    /// distance squared) and normalised to [0, 1]; default uniform.
    #[arg(long)]
    importance: Option<PathBuf>,
    /// Deploy points `LAT,LON;LAT,LON;…`, each snapped to the nearest water
    /// cell; default up to eight shore cells spread around the lake.
    #[arg(long, value_parser = lat_lons)]
    deploy: Option<Vec<(f64, f64)>>,
    /// The grid's north-west corner `LAT,LON` (to line up with another
    /// survey); default the outline's north-west corner.
    #[arg(long, value_parser = lat_lon)]
    origin: Option<(f64, f64)>,
}

#[derive(Args)]
struct ReviewArgs {
    /// The boats' map: a map folder, or the name of one under maps/.
    #[arg(long, default_value = "ypacarai_14x10")]
    map: String,
    /// Folder for review.json, idleness.svg, visits.svg and index.html.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The event logs, one per boat.
    #[arg(required = true)]
    logs: Vec<PathBuf>,
}

fn run_import(args: ImportArgs) -> Result<(), ShoreError> {
    let started = Instant::now();
    let name = args.name.clone().unwrap_or_else(|| {
        args.out
            .file_name()
            .map_or("lake".into(), |n| n.to_string_lossy().into_owned())
    });
    let request = lake_import::ImportRequest {
        outline: args.outline,
        importance: args.importance,
        name,
        cell_size_m: args.cell_size_m,
        deploy: args.deploy,
        origin: args.origin,
        out: args.out,
    };
    let (lake, written) = lake_import::import(&request)?;
    println!(
        "{}, in {:.2} s",
        lake_import::summary(&lake),
        started.elapsed().as_secs_f64()
    );
    say_written(&written);
    Ok(())
}

fn run_review(args: ReviewArgs) -> Result<(), ShoreError> {
    let file = maps::load(&args.map)?;
    let logs = args
        .logs
        .iter()
        .map(|p| review::BoatLog::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let r = review::review(&file.map, &logs)?;
    print!("{}", r.summary());
    if let Some(dir) = &args.out {
        say_written(&review::write_folder(
            dir, &file.name, &file.map, &r, &logs,
        )?);
    }
    Ok(())
}

fn run_samples_import(args: SamplesImportArgs) -> Result<(), ShoreError> {
    let mut db = samples::SqliteDb::open(&args.db)?;
    for store in &args.stores {
        let i = samples::import_store(&mut db, store)?;
        println!(
            "{}: {} samples, {} new, {} already in {}",
            store.display(),
            i.samples,
            i.new,
            i.samples - i.new,
            args.db.display()
        );
        if i.torn_bytes > 0 {
            eprintln!(
                "{}: {} bytes after the last whole record (a power cut mid-write) were not read",
                store.display(),
                i.torn_bytes
            );
        }
        if i.unreadable > 0 {
            eprintln!(
                "{}: {} records of a layout this shore does not read were skipped (update the shore)",
                store.display(),
                i.unreadable
            );
        }
    }
    if let Some(out) = &args.out {
        say_written(&exports::write(out, &samples::SampleDb::all(&db)?)?);
    }
    Ok(())
}

fn run_samples_export(args: SamplesExportArgs) -> Result<(), ShoreError> {
    if !args.db.is_file() {
        return Err(ShoreError::Arg {
            key: "--db",
            what: format!("{}: no such database", args.db.display()),
        });
    }
    let db = samples::SqliteDb::open(&args.db)?;
    let all = samples::SampleDb::all(&db)?;
    println!("{} samples from {}", all.len(), args.db.display());
    say_written(&exports::write(&args.out, &all)?);
    Ok(())
}

fn run_samples_map(args: SamplesMapArgs) -> Result<(), ShoreError> {
    if !args.db.is_file() {
        return Err(ShoreError::Arg {
            key: "--db",
            what: format!("{}: no such database", args.db.display()),
        });
    }
    let file = maps::load(&args.map)?;
    let db = samples::SqliteDb::open(&args.db)?;
    let all = samples::SampleDb::all(&db)?;
    let written = survey::write_all(&args.out, &file.map, &file.name, file.geo.as_ref(), &all)?;
    println!(
        "{} samples from {}: {} files",
        all.len(),
        args.db.display(),
        written.len()
    );
    if file.geo.is_none() {
        eprintln!(
            "{}: no [geo] frame: no GeoJSON grid, samples placed at their cells' centres",
            file.name
        );
    }
    say_written(&written);
    Ok(())
}

/// Says each file written, on stderr.
fn say_written(paths: &[PathBuf]) {
    for p in paths {
        eprintln!("wrote {}", p.display());
    }
}

fn main() -> ExitCode {
    let cli: Cli = match onboard::boat::command_line::parse("shore") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Map(MapCommand::Import(args)) => run_import(args),
        Command::Review(args) => run_review(args),
        Command::Samples(SamplesCommand::Import(args)) => run_samples_import(args),
        Command::Samples(SamplesCommand::Export(args)) => run_samples_export(args),
        Command::Samples(SamplesCommand::Map(args)) => run_samples_map(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("shore: {message}");
            ExitCode::from(2)
        }
    }
}
