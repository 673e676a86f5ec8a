//! Fuzz target: no `boat.toml` may panic its validation, and what it
//! accepts holds its promises (a fleet of 1..=8, the boat's id in it, a
//! launch plan of one distinct cell per boat, timing that fits).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match onboard::boat::config::parse(text, Path::new("/etc/lakepatrol")) {
        Ok(c) => {
            assert!((1..=8).contains(&c.fleet_size) && c.boat_id < c.fleet_size);
            assert!(c.launch.is_empty() || c.launch.len() == usize::from(c.fleet_size));
            for (i, a) in c.launch.iter().enumerate() {
                assert!(c.launch[..i].iter().all(|b| b != a));
            }
            assert!(c.timing.fits(usize::from(c.fleet_size)));
            assert!(c.mission_steps >= 1 && c.map.starts_with("/etc/lakepatrol"));
        }
        Err(e) => {
            let line = e.to_string();
            assert!(!line.is_empty() && !line.contains('\n'), "{e:?}");
        }
    }
});
