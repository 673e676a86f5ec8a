//! Helpers shared by the simulator's tests.
// Each test file uses some of these.
#![allow(dead_code)]

use std::sync::Arc;

use onboard::no_heap::world::Map;

/// A shipped map by name.
pub fn load_map(name: &str) -> Arc<Map> {
    Arc::from(
        shore::maps::load(name)
            .unwrap_or_else(|e| panic!("map {name}: {e}"))
            .map,
    )
}

/// The 14×10 map every small test runs on.
pub fn map14() -> Arc<Map> {
    load_map("ypacarai_14x10")
}

/// The binary `name` of the same build as this package's (`onboard` and
/// `shore` beside `firmware_sim`; `cargo test --workspace` builds them);
/// `None`, said, when only this package was built (an error on CI).
pub fn sibling_binary(name: &str) -> Option<std::path::PathBuf> {
    let path = std::path::PathBuf::from(env!("CARGO_BIN_EXE_firmware_sim")).with_file_name(name);
    if path.is_file() {
        return Some(path);
    }
    let message = format!(
        "{} is not built (cargo test --workspace builds it)",
        path.display()
    );
    assert!(std::env::var_os("CI").is_none(), "{message}");
    eprintln!("SKIPPED: {message}");
    None
}
