//! What the onboard fuzz targets share: the 14×10 map, and how a byte
//! string is cut into the parts of an input.

use std::sync::OnceLock;

use onboard::no_heap::world::Map;
use onboard::protocol::Cell;

pub const MASK: &str = include_str!("../../../maps/ypacarai_14x10/mask.csv");
pub const IMPORTANCE: &str = include_str!("../../../maps/ypacarai_14x10/importance.csv");
pub const MAP_TOML: &str = include_str!("../../../maps/ypacarai_14x10/map.toml");

/// The shipped 14×10 map, built once per process.
pub fn map14() -> &'static Map {
    static MAP: OnceLock<Map> = OnceLock::new();
    MAP.get_or_init(|| {
        let deploy = [
            Cell::new(1, 4),
            Cell::new(6, 1),
            Cell::new(5, 6),
            Cell::new(11, 8),
            Cell::new(12, 7),
        ];
        Map::from_csv(MASK, IMPORTANCE, &deploy, 1100.0).expect("the shipped map is valid")
    })
}

/// The separator between the parts of a multi-part input.
pub const SEPARATOR: &[u8] = b"\n#--\n";

/// `data` cut at [`SEPARATOR`] into exactly `N` parts (missing ones empty).
pub fn parts<const N: usize>(data: &[u8]) -> [&[u8]; N] {
    let mut out = [&data[..0]; N];
    let mut rest = data;
    for (i, slot) in out.iter_mut().enumerate() {
        if i + 1 == N {
            *slot = rest;
            break;
        }
        match rest.windows(SEPARATOR.len()).position(|w| w == SEPARATOR) {
            Some(at) => {
                *slot = &rest[..at];
                rest = &rest[at + SEPARATOR.len()..];
            }
            None => {
                *slot = rest;
                rest = &rest[rest.len()..];
            }
        }
    }
    out
}
