//! Loading a map folder (`maps/<name>/`: `map.toml`, `mask.csv`,
//! `importance.csv`) from disk, with errors that name the file and the key.

use std::fmt;
use std::path::{Path, PathBuf};

use protocol::Cell;
use serde::Deserialize;

use crate::boat::toml_input::{exactly_two, named, pairs};
use crate::no_heap::world::{Map, MapError};

/// A loaded map and the name it was given.
#[derive(Debug, Clone)]
pub struct MapFile {
    pub name: String,
    pub dir: PathBuf,
    pub map: Box<Map>,
    /// Where the grid lies on Earth (`[geo]` of `map.toml`), if surveyed.
    pub geo: Option<crate::no_heap::world::geo::GeoFrame>,
}

/// Why a map folder could not be loaded.
#[derive(Debug)]
#[non_exhaustive]
pub enum MapFileError {
    /// A file could not be read.
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// `map.toml` is not valid TOML or misses or mistypes a key.
    Config { path: PathBuf, message: String },
    /// The grids or deploy cells break a map rule.
    Invalid { dir: PathBuf, error: MapError },
}

impl fmt::Display for MapFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MapFileError::Io { path, error } => {
                write!(f, "cannot read {}: {error}", path.display())
            }
            MapFileError::Config { path, message } => {
                write!(f, "{}: {message}", path.display())
            }
            MapFileError::Invalid { dir, error } => match error.file() {
                Some(file) => write!(f, "{}: {error}", dir.join(file).display()),
                None => write!(f, "map {}: {error}", dir.display()),
            },
        }
    }
}

impl std::error::Error for MapFileError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapToml {
    name: String,
    cell_size_m: f32,
    #[serde(deserialize_with = "pairs")]
    deploy: Vec<[u8; 2]>,
    #[serde(default)]
    geo: Option<GeoToml>,
}

/// `[geo]`: the latitude/longitude of the north-west corner of cell (0, 0)
/// and the bearing of the grid's "up" axis.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GeoToml {
    #[serde(deserialize_with = "exactly_two")]
    origin: [f64; 2],
    #[serde(default)]
    rotation_deg: f64,
}

fn read(path: PathBuf) -> Result<String, MapFileError> {
    std::fs::read_to_string(&path).map_err(|error| MapFileError::Io { path, error })
}

/// Loads and validates the map folder `dir` (or the folder of a `map.toml`
/// path).
pub fn load(dir: &Path) -> Result<MapFile, MapFileError> {
    let dir = if dir.is_file() {
        dir.parent().unwrap_or(Path::new(".")).to_path_buf()
    } else {
        dir.to_path_buf()
    };
    // map.toml first: a folder without it is not a map at all.
    let config = config(&dir, &read(dir.join("map.toml"))?)?;
    let mask = read(dir.join("mask.csv"))?;
    let importance = read(dir.join("importance.csv"))?;
    build(dir, config, &mask, &importance)
}

/// Validates the three files of a map folder `dir` from their text (what
/// [`load`] does after reading them; the fuzz target's entry).
pub fn parse(
    dir: &Path,
    map_toml: &str,
    mask: &str,
    importance: &str,
) -> Result<MapFile, MapFileError> {
    build(dir.to_path_buf(), config(dir, map_toml)?, mask, importance)
}

fn config(dir: &Path, text: &str) -> Result<MapToml, MapFileError> {
    toml::from_str(text).map_err(|e| MapFileError::Config {
        path: dir.join("map.toml"),
        message: named(text, &e),
    })
}

fn build(
    dir: PathBuf,
    config: MapToml,
    mask: &str,
    importance: &str,
) -> Result<MapFile, MapFileError> {
    let deploy: Vec<Cell> = config
        .deploy
        .iter()
        .map(|&[r, c]| Cell::new(r, c))
        .collect();
    let map = Map::from_csv(mask, importance, &deploy, config.cell_size_m).map_err(|error| {
        MapFileError::Invalid {
            dir: dir.clone(),
            error,
        }
    })?;
    let geo = match &config.geo {
        None => None,
        Some(g) => Some(
            crate::no_heap::world::geo::GeoFrame::new(
                g.origin[0],
                g.origin[1],
                g.rotation_deg,
                f64::from(config.cell_size_m),
            )
            .ok_or_else(|| MapFileError::Config {
                path: dir.join("map.toml"),
                message: format!(
                    "geo: origin {:?} / rotation_deg {} is not a valid position and bearing",
                    g.origin, g.rotation_deg
                ),
            })?,
        ),
    };
    Ok(MapFile {
        name: config.name,
        dir,
        map: Box::new(map),
        geo,
    })
}
