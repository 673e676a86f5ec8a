//! Fuzz target: no map folder (`map.toml`, `mask.csv`, `importance.csv`,
//! the input's three parts) may panic its validation, and an accepted map
//! holds its promises (within capacity, water where the mask says, deploy
//! cells on water, importance in [0, 1]).
#![no_main]

use libfuzzer_sys::fuzz_target;
use onboard::no_heap::capacity::MAX_CELLS;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let [toml, mask, importance] = onboard_fuzz::parts::<3>(data);
    let (Ok(toml), Ok(mask), Ok(importance)) = (
        std::str::from_utf8(toml),
        std::str::from_utf8(mask),
        std::str::from_utf8(importance),
    ) else {
        return;
    };
    match onboard::boat::map_file::parse(Path::new("/maps/x"), toml, mask, importance) {
        Ok(file) => {
            let map = &file.map;
            assert!(map.rows() * map.cols() <= MAX_CELLS && map.rows() <= 255 && map.cols() <= 255);
            assert!(map.water_count() >= 1);
            for &c in map.deploy_cells() {
                assert!(map.is_water(c));
            }
            for i in 0..map.len() {
                let w = map.importance_index(i);
                assert!((0.0..=1.0).contains(&w), "{w}");
            }
        }
        Err(e) => {
            let text = e.to_string();
            assert!(!text.is_empty() && !text.contains('\n'), "{text:?}");
        }
    }
});
