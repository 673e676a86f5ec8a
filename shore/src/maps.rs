//! Where the simulator's tools find a map by name: an existing path, or a
//! folder under `$LAKEPATROL_MAPS` or this checkout's `maps/`. A host-side
//! convenience; the boat loads only the folder its `boat.toml` names.

use std::path::{Path, PathBuf};

use onboard::boat::map_file::{self, MapFile, MapFileError};

/// The maps shipped in this repository (`<repo>/maps`), for tools and
/// tests run from a checkout.
pub fn repo_maps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps")
}

/// Resolves a `--map` argument: an existing path, or the name of a folder
/// under `$LAKEPATROL_MAPS` or the repository's `maps/`.
pub fn resolve(arg: &str) -> PathBuf {
    let path = PathBuf::from(arg);
    if path.exists() {
        return path;
    }
    let base = std::env::var_os("LAKEPATROL_MAPS")
        .map(PathBuf::from)
        .unwrap_or_else(repo_maps_dir);
    base.join(arg)
}

/// Loads the map a `--map` argument names ([`resolve`]).
pub fn load(arg: &str) -> Result<MapFile, MapFileError> {
    map_file::load(&resolve(arg))
}
