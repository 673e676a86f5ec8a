//! The lakepatrol wire format: what boats say to each other over LoRa.
//!
//! `#![no_std]`, no allocator, no panics on any input. Four messages
//! ([`Report`], [`Farewell`], [`Hello`], [`VisitDigest`]) travel as postcard
//! payloads inside an authenticated [`frame`]: a 3- or 6-byte header, the
//! payload, and a 4-byte AES-128-CMAC MIC. A [`Transmitter`] seals frames;
//! a [`Receiver`] authenticates them, rebuilds their sequence numbers and
//! refuses duplicates, replays and frames of a previous boot epoch.
//!
//! The byte layout, the versioning rule and the sequence/epoch/replay rules
//! are specified in `docs/wire-format.md`; the test vectors in [`vectors`]
//! pin them byte for byte.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_debug_implementations)]

mod error;
pub mod frame;
pub mod lora;
pub mod message;
pub mod mic;
pub mod replay;
pub mod serial;
pub mod vectors;

pub use error::Error;
pub use frame::{Frame, FrameView, Header, MAX_FRAME_LEN, Receiver, SeqForm, Transmitter};
pub use message::{
    Cell, CellVisit, DIGEST_CELLS, Farewell, FarewellReason, HISTORY_LEN, Health, Hello, MAX_BOATS,
    Message, Move, RadioHealth, Report, Trace, VisitDigest, nearest_step,
};
pub use mic::{FleetKey, MIC_LEN};

/// The protocol version this build speaks (4 bits on air). Any change to a
/// byte of any frame bumps it; see `docs/wire-format.md`.
pub const PROTOCOL_VERSION: u8 = 2;
