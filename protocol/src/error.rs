//! The one error type of the wire format: every way a frame can be refused.

use core::fmt;

/// Why a frame could not be encoded or was refused on receipt.
///
/// Variants are named by phase (`Encode…`, `Decode…`, `Cobs…`). A receiver
/// that gets any `Decode…` error has changed no state: the frame is dropped
/// and counted, nothing else.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// The output buffer cannot hold the frame.
    EncodeBufferTooSmall,
    /// The encoded frame would exceed [`crate::MAX_FRAME_LEN`].
    EncodeTooLong,
    /// The sender's 16-bit frame counter for this boot epoch is used up;
    /// start a new epoch (persist it first) before sending again.
    EncodeEpochExhausted,
    /// The sender id does not fit in the header (ids are `0..MAX_BOATS`).
    EncodeInvalidSender(u8),
    /// A message field is out of its documented range (e.g. a digest chunk
    /// that would not fit in one frame).
    EncodeInvalidField,
    /// Fewer bytes than a header and a MIC.
    DecodeTruncated,
    /// More bytes than any valid frame ([`crate::MAX_FRAME_LEN`]).
    DecodeTooLong,
    /// The frame announces a protocol version this build does not speak.
    DecodeWrongVersion(u8),
    /// The frame belongs to another fleet.
    DecodeWrongFleet(u8),
    /// The sender id is not part of this fleet.
    DecodeUnknownSender(u8),
    /// A short-sequence frame from a sender we have no sequence state for:
    /// its full sequence number cannot be rebuilt until its next Hello.
    DecodeNoSequenceContext,
    /// The message integrity code does not match: corrupted or forged.
    DecodeBadMic,
    /// The sequence number was already accepted from this sender.
    DecodeReplayed,
    /// The sequence number is older than the sender's replay window
    /// (an old frame, or one from a previous boot epoch).
    DecodeStale,
    /// The authenticated payload is not a valid message.
    DecodeMalformedPayload,
    /// The payload decoded but bytes were left over.
    DecodeTrailingBytes,
    /// A Hello's boot epoch differs from the epoch in its own sequence number.
    DecodeEpochMismatch,
    /// The COBS framing of a serial-line frame is invalid.
    CobsInvalid,
    /// The output buffer cannot hold the COBS-framed bytes.
    CobsBufferTooSmall,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::EncodeBufferTooSmall => f.write_str("encode: output buffer too small"),
            Error::EncodeTooLong => write!(
                f,
                "encode: frame longer than the {}-byte limit",
                crate::MAX_FRAME_LEN
            ),
            Error::EncodeEpochExhausted => {
                f.write_str("encode: frame counter exhausted, a new boot epoch is needed")
            }
            Error::EncodeInvalidSender(id) => write!(
                f,
                "encode: sender id {id} is out of range (0..{})",
                crate::MAX_BOATS
            ),
            Error::EncodeInvalidField => f.write_str("encode: a message field is out of range"),
            Error::DecodeTruncated => f.write_str("decode: truncated frame"),
            Error::DecodeTooLong => write!(
                f,
                "decode: frame longer than the {}-byte limit",
                crate::MAX_FRAME_LEN
            ),
            Error::DecodeWrongVersion(v) => write!(
                f,
                "decode: protocol version {v}, this build speaks {}",
                crate::PROTOCOL_VERSION
            ),
            Error::DecodeWrongFleet(id) => write!(f, "decode: frame of another fleet (id {id})"),
            Error::DecodeUnknownSender(id) => {
                write!(f, "decode: sender {id} is not part of this fleet")
            }
            Error::DecodeNoSequenceContext => f.write_str(
                "decode: short sequence number from a sender not heard before (waiting for its Hello)",
            ),
            Error::DecodeBadMic => f.write_str("decode: bad MIC (corrupted or forged frame)"),
            Error::DecodeReplayed => f.write_str("decode: replayed or duplicate frame"),
            Error::DecodeStale => {
                f.write_str("decode: stale frame (older than the replay window or a previous epoch)")
            }
            Error::DecodeMalformedPayload => f.write_str("decode: malformed payload"),
            Error::DecodeTrailingBytes => f.write_str("decode: trailing bytes after the payload"),
            Error::DecodeEpochMismatch => {
                f.write_str("decode: Hello boot epoch disagrees with its sequence number")
            }
            Error::CobsInvalid => f.write_str("cobs: invalid COBS framing"),
            Error::CobsBufferTooSmall => f.write_str("cobs: output buffer too small"),
        }
    }
}

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
impl std::error::Error for Error {}
