//! The observation image the policy network sees (seed paper §IV-D,
//! Fig. 9 and 18): three channels-first f32 planes of rows × cols.
//!
//! Encoding `lakepatrol-rgb` version 1, per cell:
//! * land: (0.4, 0.2, 0.2);
//! * water: gray g = 1 − (W / max W) · clip(I, 0, 1), with W the idleness
//!   and I the *current* (depleted) importance: (g, g, g);
//! * a boat: its colour ([`AGENT_COLOURS`], by boat id), or the dead-boat
//!   colour (0.8, 0.3, 0.8). Boats are painted in id order (a later one
//!   covers an earlier one in the same cell, which the rules never allow).
//!
//! `lakepatrol-rgb-ego` version 1 (IDQL, Fig. 10) is the same image seen by
//! one boat: itself in [`AGENT_COLOURS`]`[0]`, every other live boat in
//! [`OTHER_BOAT_COLOUR`], dead boats as above.

use core::fmt;

use protocol::Cell;

use crate::no_heap::world::{Map, VisitState};

/// Channels of the image.
pub const CHANNELS: usize = 3;

/// Land colour.
pub const LAND_COLOUR: [f32; 3] = [0.4, 0.2, 0.2];
/// A dead boat's colour.
pub const DEAD_COLOUR: [f32; 3] = [0.8, 0.3, 0.8];
/// Other live boats in the ego view.
pub const OTHER_BOAT_COLOUR: [f32; 3] = [0.0, 0.0, 1.0];
/// Boat colours by id (the authors' six, then orange and violet).
pub const AGENT_COLOURS: [[f32; 3]; 8] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 1.0],
    [1.0, 0.5, 0.0],
    [0.5, 0.0, 1.0],
];

/// The name and version of an observation encoding, as written into the
/// model metadata (`observation_encoding`, `observation_version`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObservationEncoding {
    pub name: &'static str,
    pub version: u32,
}

impl fmt::Display for ObservationEncoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} v{}", self.name, self.version)
    }
}

/// The shared (centralised) image: every boat in its own colour.
pub const SHARED_ENCODING: ObservationEncoding = ObservationEncoding {
    name: "lakepatrol-rgb",
    version: 1,
};

/// One boat's image for IDQL: itself distinguished from the others.
pub const EGO_ENCODING: ObservationEncoding = ObservationEncoding {
    name: "lakepatrol-rgb-ego",
    version: 1,
};

/// Whose image to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// The centralised image (DDQL, dueling).
    Shared,
    /// Boat `i`'s own image (IDQL).
    Ego(usize),
}

impl View {
    pub const fn encoding(self) -> ObservationEncoding {
        match self {
            View::Shared => SHARED_ENCODING,
            View::Ego(_) => EGO_ENCODING,
        }
    }
}

/// A boat as the image shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoatMark {
    pub cell: Cell,
    pub dead: bool,
}

/// Number of f32 values of one image of `map`.
pub fn observation_len(map: &Map) -> usize {
    CHANNELS * map.len()
}

/// The colour of water cell `index` at step `t`: gray
/// g = 1 − (W / max W) · clip(I, 0, 1), the same on the three planes.
pub fn water_gray(map: &Map, visits: &VisitState, index: usize, t: u32) -> f32 {
    let importance = visits.importance(map, index).clamp(0.0, 1.0);
    1.0 - visits.idleness_fraction(index, t) * importance
}

/// Writes the image without its boats (land and water) into `out`
/// (length [`observation_len`]); `None` (nothing written) on a wrong length.
pub fn write_background(map: &Map, visits: &VisitState, t: u32, out: &mut [f32]) -> Option<()> {
    let plane = map.len();
    if out.len() != CHANNELS * plane {
        return None;
    }
    for i in 0..plane {
        paint_cell(map, visits, t, i, out);
    }
    Some(())
}

/// Repaints cell `index` of a background image (`out` of
/// [`observation_len`], checked by the caller).
pub fn paint_cell(map: &Map, visits: &VisitState, t: u32, index: usize, out: &mut [f32]) {
    let plane = map.len();
    let colour = if map.is_water_index(index) {
        let g = water_gray(map, visits, index, t);
        [g, g, g]
    } else {
        LAND_COLOUR
    };
    for (k, v) in colour.into_iter().enumerate() {
        out[k * plane + index] = v;
    }
}

/// Paints the boats over a background image (`out` of
/// [`observation_len`]), in id order; boats off the grid are skipped.
pub fn paint_boats(map: &Map, boats: &[BoatMark], view: View, out: &mut [f32]) -> Option<()> {
    let plane = map.len();
    if out.len() != CHANNELS * plane {
        return None;
    }
    for (id, boat) in boats.iter().enumerate() {
        let Some(i) = map.index(boat.cell) else {
            continue;
        };
        let colour = if boat.dead {
            DEAD_COLOUR
        } else {
            match view {
                View::Shared => AGENT_COLOURS[id % AGENT_COLOURS.len()],
                View::Ego(me) if me == id => AGENT_COLOURS[0],
                View::Ego(_) => OTHER_BOAT_COLOUR,
            }
        };
        for (k, v) in colour.into_iter().enumerate() {
            out[k * plane + i] = v;
        }
    }
    Some(())
}

/// Writes the image into `out` (length [`observation_len`]), channels first:
/// `out[c * rows * cols + row * cols + col]`. Returns `None` (and writes
/// nothing) if `out` has the wrong length.
pub fn write_observation(
    map: &Map,
    visits: &VisitState,
    t: u32,
    boats: &[BoatMark],
    view: View,
    out: &mut [f32],
) -> Option<()> {
    write_background(map, visits, t, out)?;
    paint_boats(map, boats, view, out)
}
