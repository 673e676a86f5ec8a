//! Every fixed capacity of the no-alloc core, in one place.

/// The most boats in a fleet (the wire format gives sender ids 3 bits).
pub const MAX_BOATS: usize = protocol::MAX_BOATS;

/// The most cells a map may have (rows × cols). Covers the 58×38 map
/// (2 204 cells) with room; rows and cols are each at most 255 (one byte
/// per coordinate on air).
pub const MAX_CELLS: usize = 2304;

/// The most deploy cells a map may list.
pub const MAX_DEPLOY: usize = 16;
