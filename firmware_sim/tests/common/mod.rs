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
