//! The messages a boat sends, as postcard payloads, with their size bounds.
//!
//! Every type here is `Copy`-cheap, fixed-capacity and heap-free. Each message
//! type states `MAX_SIZE`, the largest postcard encoding of its body; the
//! tests pin it against real encodings. Steps travel as their low 8 bits
//! (`step`): every boat shares the step clock (GNSS time at sea), so a
//! receiver rebuilds the full step as the one nearest its own, see
//! [`nearest_step`].

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::Error;

/// The most boats one fleet can hold (sender ids are `0..MAX_BOATS`; the
/// frame header gives the id three bits).
pub const MAX_BOATS: usize = 8;

/// How many past moves each [`Report`] carries (`history[0]` is the newest).
pub const HISTORY_LEN: usize = 8;

/// How many cells one [`VisitDigest`] chunk carries, so that a digest frame
/// fits the smallest LoRa payload (51 bytes).
pub const DIGEST_CELLS: usize = 16;

/// A grid cell, `row` 0 is north. One byte each: maps up to 255×255.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Cell {
    pub row: u8,
    pub col: u8,
}

impl Cell {
    pub const fn new(row: u8, col: u8) -> Self {
        Cell { row, col }
    }

    /// The cell reached by `m`, `None` if it would leave the 0..=255 range
    /// (the map decides whether it is inside the grid).
    pub fn moved(self, m: Move) -> Option<Cell> {
        let (dr, dc) = m.delta();
        let row = u8::try_from(i32::from(self.row) + dr).ok()?;
        let col = u8::try_from(i32::from(self.col) + dc).ok()?;
        Some(Cell { row, col })
    }
}

/// One move of a boat: the 8 headings in the model's action order
/// (codes 0..=7, clockwise from north) and `Stay` (code 8).
///
/// The action index of the policy network *is* the code of its move, so a
/// move decoded from the air and an action chosen by the network never need
/// a translation table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Move {
    N = 0,
    NE = 1,
    E = 2,
    SE = 3,
    S = 4,
    SW = 5,
    W = 6,
    NW = 7,
    Stay = 8,
}

impl Move {
    /// All nine codes, in code order: the eight actions, then `Stay`.
    pub const ALL: [Move; 9] = {
        let mut all = [Move::Stay; 9];
        let mut i = 0;
        while i < Self::ACTIONS.len() {
            all[i] = Self::ACTIONS[i];
            i += 1;
        }
        all
    };

    /// The eight moves a boat can be commanded, in action order (the index
    /// of a move here is the policy network's output index).
    pub const ACTIONS: [Move; 8] = [
        Move::N,
        Move::NE,
        Move::E,
        Move::SE,
        Move::S,
        Move::SW,
        Move::W,
        Move::NW,
    ];

    /// The action order as written into model metadata.
    pub const ACTION_ORDER: &'static str = "N,NE,E,SE,S,SW,W,NW";

    /// (row, col) displacement; row 0 is north.
    pub const fn delta(self) -> (i32, i32) {
        match self {
            Move::N => (-1, 0),
            Move::NE => (-1, 1),
            Move::E => (0, 1),
            Move::SE => (1, 1),
            Move::S => (1, 0),
            Move::SW => (1, -1),
            Move::W => (0, -1),
            Move::NW => (-1, -1),
            Move::Stay => (0, 0),
        }
    }

    pub const fn is_diagonal(self) -> bool {
        matches!(self, Move::NE | Move::SE | Move::SW | Move::NW)
    }

    /// The move from `from` to an adjacent-or-same `to`, `None` if they are
    /// further apart.
    pub fn between(from: Cell, to: Cell) -> Option<Move> {
        let dr = i32::from(to.row) - i32::from(from.row);
        let dc = i32::from(to.col) - i32::from(from.col);
        Self::ALL.into_iter().find(|m| m.delta() == (dr, dc))
    }

    /// The wire code (0..=8).
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The move of a wire code, `None` above 8.
    pub const fn from_code(code: u8) -> Option<Move> {
        if (code as usize) < Self::ALL.len() {
            Some(Self::ALL[code as usize])
        } else {
            None
        }
    }
}

/// The life state of a boat, as it reports itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Health {
    /// Patrolling normally.
    Active = 0,
    /// The battery is low; the boat still patrols.
    LowBattery = 1,
    /// The battery ends within a step or two; a Farewell follows.
    Dying = 2,
    /// The boat has stopped for good and is an obstacle.
    Dead = 3,
}

impl Health {
    const ALL: [Health; 4] = [
        Health::Active,
        Health::LowBattery,
        Health::Dying,
        Health::Dead,
    ];
}

/// How the sender's radio did in its last full step, as it reports
/// itself: peers and the operator learn of a failing radio from the
/// frames that still get through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[repr(u8)]
pub enum RadioHealth {
    /// Every frame it tried went out and receiving raised no error.
    #[default]
    Ok = 0,
    /// Some frames went out; others were refused or failed (duty cycle,
    /// busy channel, link or timeout), or receiving raised an error.
    Degraded = 1,
    /// It tried and not one frame went out: this report is the first to
    /// get through since.
    Failing = 2,
}

/// Health, fallback flag, intended next move and the last [`HISTORY_LEN`]
/// moves of a boat, packed in 4 bytes on air.
///
/// Packing (little-endian `u32`): bits 31..30 health, bit 29 "running the
/// fallback policy", bits 28..0 the nine move codes in base 9
/// (`next + 9·history[0] + 9²·history[1] + …`; 9⁹ < 2²⁹). Any other value
/// (a base-9 part ≥ 9⁹) is refused on decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Trace {
    pub health: Health,
    pub fallback: bool,
    /// The move the boat has committed to for the next step (`Stay` if
    /// none): its intended next cell is its current cell moved by it.
    pub next: Move,
    /// Executed moves, newest first (`Stay` for a step it did not move).
    pub history: [Move; HISTORY_LEN],
}

const BASE9_LIMIT: u32 = 387_420_489; // 9^9

impl Trace {
    /// The 4-byte packed form (see the type's documentation).
    pub fn pack(&self) -> u32 {
        let mut moves = 0u32;
        for m in self.history.iter().rev() {
            moves = moves * 9 + u32::from(m.code());
        }
        moves = moves * 9 + u32::from(self.next.code());
        (u32::from(self.health as u8) << 30) | (u32::from(self.fallback) << 29) | moves
    }

    /// Inverse of [`Trace::pack`]; `None` for a word no trace packs to.
    pub fn unpack(word: u32) -> Option<Trace> {
        let mut moves = word & ((1 << 29) - 1);
        if moves >= BASE9_LIMIT {
            return None;
        }
        let health = Health::ALL[(word >> 30) as usize];
        let fallback = (word >> 29) & 1 == 1;
        let next = Move::ALL[(moves % 9) as usize];
        moves /= 9;
        let mut history = [Move::Stay; HISTORY_LEN];
        for slot in history.iter_mut() {
            *slot = Move::ALL[(moves % 9) as usize];
            moves /= 9;
        }
        Some(Trace {
            health,
            fallback,
            next,
            history,
        })
    }
}

/// The human-readable (JSON) shape of a [`Trace`]; binary formats get the
/// packed word.
#[derive(Serialize, Deserialize)]
struct TraceFields {
    health: Health,
    fallback: bool,
    next: Move,
    history: [Move; HISTORY_LEN],
}

impl Serialize for Trace {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        if serializer.is_human_readable() {
            TraceFields {
                health: self.health,
                fallback: self.fallback,
                next: self.next,
                history: self.history,
            }
            .serialize(serializer)
        } else {
            self.pack().to_le_bytes().serialize(serializer)
        }
    }
}

impl<'de> Deserialize<'de> for Trace {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        if deserializer.is_human_readable() {
            let t = TraceFields::deserialize(deserializer)?;
            Ok(Trace {
                health: t.health,
                fallback: t.fallback,
                next: t.next,
                history: t.history,
            })
        } else {
            let bytes = <[u8; 4]>::deserialize(deserializer)?;
            Trace::unpack(u32::from_le_bytes(bytes))
                .ok_or_else(|| serde::de::Error::custom("invalid packed trace"))
        }
    }
}

/// What every boat sends every step (9 bytes of body, 17 on air).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Report {
    /// Low 8 bits of the step this report is about.
    pub step: u8,
    /// The cell the boat is in at the start of that step.
    pub cell: Cell,
    /// Moves the battery still allows, saturated at 254; 255: the boat has
    /// no battery monitor.
    pub battery: u8,
    pub trace: Trace,
    /// How the sender's radio did in its last full step.
    pub radio: RadioHealth,
}

impl Report {
    /// Largest postcard encoding of the body (it is also the smallest: a
    /// Report is fixed-size).
    pub const MAX_SIZE: usize = 1 + 2 + 1 + 4 + 1;
}

/// Why a boat says goodbye.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FarewellReason {
    /// The battery is about to end; the boat stops at `cell` for good.
    BatteryEmpty,
    /// An operator shut the boat down.
    Shutdown,
    /// The boat hit a fault it cannot patrol through.
    Fault,
}

/// The last message of a boat that is about to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Farewell {
    /// Low 8 bits of the step at which the boat stops.
    pub step: u8,
    /// The cell it stops in (an obstacle from then on).
    pub cell: Cell,
    pub reason: FarewellReason,
}

impl Farewell {
    pub const MAX_SIZE: usize = 1 + 2 + 1;
}

/// Sent at start and periodically: who the sender is and what it runs, so a
/// boat on another model, map or protocol is detected, not mixed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hello {
    pub protocol_version: u8,
    pub fleet_id: u8,
    /// The sender's boot epoch; it must equal the high 16 bits of the
    /// frame's sequence number (checked on receipt).
    pub boot_epoch: u16,
    /// First 4 bytes of the SHA-256 of the model file the sender runs.
    pub model_fingerprint: [u8; 4],
    /// First 4 bytes of the map fingerprint the sender runs.
    pub map_fingerprint: [u8; 4],
}

impl Hello {
    pub const MAX_SIZE: usize = 1 + 1 + 3 + 4 + 4;
}

/// What the sender knows of one water cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellVisit {
    /// Steps since the last visit the sender knows of, relative to the
    /// digest's `step`; 255 means "never, or 255 steps ago or more".
    pub age: u8,
    /// Visits the sender has counted in this cell, saturated at 255.
    pub visits: u8,
}

impl CellVisit {
    /// The age that means "not visited within the last 254 steps".
    pub const NEVER: u8 = u8::MAX;
}

/// One chunk of the anti-entropy digest: the visit state of
/// `cells.len()` consecutive water cells (row-major order over the map's
/// water cells), starting at water cell number `first_water_cell`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct VisitDigest {
    /// Low 8 bits of the step the ages are relative to.
    pub step: u8,
    pub first_water_cell: u16,
    pub cells: heapless::Vec<CellVisit, DIGEST_CELLS>,
}

impl VisitDigest {
    pub const MAX_SIZE: usize = 1 + 3 + 1 + 2 * DIGEST_CELLS;
}

/// Any message, as carried in a frame's payload (postcard enum: the tag is
/// one byte).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Message {
    Report(Report),
    Farewell(Farewell),
    Hello(Hello),
    VisitDigest(VisitDigest),
}

impl Message {
    /// Largest payload of any message (tag included).
    pub const MAX_SIZE: usize = 1 + max(
        max(Report::MAX_SIZE, Farewell::MAX_SIZE),
        max(Hello::MAX_SIZE, VisitDigest::MAX_SIZE),
    );

    /// Largest payload of this message's type (tag included).
    pub fn max_size(&self) -> usize {
        1 + match self {
            Message::Report(_) => Report::MAX_SIZE,
            Message::Farewell(_) => Farewell::MAX_SIZE,
            Message::Hello(_) => Hello::MAX_SIZE,
            Message::VisitDigest(_) => VisitDigest::MAX_SIZE,
        }
    }

    /// Encodes the payload into `out`, returning its length.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, Error> {
        postcard::to_slice(self, out)
            .map(|written| written.len())
            .map_err(|_| Error::EncodeBufferTooSmall)
    }

    /// Decodes a whole payload; every byte must belong to the message.
    pub fn decode(payload: &[u8]) -> Result<Message, Error> {
        let (message, rest) =
            postcard::take_from_bytes(payload).map_err(|_| Error::DecodeMalformedPayload)?;
        if rest.is_empty() {
            Ok(message)
        } else {
            Err(Error::DecodeTrailingBytes)
        }
    }
}

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// Rebuilds a full step number from its low 8 bits: the one nearest to
/// `local_step` (serial-number arithmetic, RFC 1982, over 8 bits). Valid
/// while sender and receiver clocks agree within ±127 steps.
/// `None` when the nearest step would be before step 0.
pub fn nearest_step(low: u8, local_step: u32) -> Option<u32> {
    let delta = i32::from(low.wrapping_sub(local_step as u8) as i8);
    local_step.checked_add_signed(delta)
}

#[cfg(test)]
mod tests {
    /// The size bounds above are built from it: the larger of two, either way round.
    #[test]
    fn max_is_the_larger_either_way_round() {
        assert_eq!(super::max(3, 2), 3);
        assert_eq!(super::max(2, 3), 3);
        assert_eq!(super::max(4, 4), 4);
    }
}
