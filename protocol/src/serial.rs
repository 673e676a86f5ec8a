//! COBS framing of frames for serial-line (UART) LoRa modems: each frame is
//! COBS-encoded and followed by one `0x00` delimiter.

use crate::{Error, MAX_FRAME_LEN};

/// The longest COBS-framed frame, delimiter included.
pub const MAX_SERIAL_LEN: usize = cobs::max_encoding_length(MAX_FRAME_LEN) + 1;

/// Writes `frame` COBS-encoded and delimited into `out`; returns the length.
pub fn encode(frame: &[u8], out: &mut [u8]) -> Result<usize, Error> {
    let len = cobs::try_encode(frame, out).map_err(|_| Error::CobsBufferTooSmall)?;
    *out.get_mut(len).ok_or(Error::CobsBufferTooSmall)? = 0;
    Ok(len + 1)
}

/// Decodes one delimited COBS frame (the trailing `0x00` may be present or
/// not) into `out`; returns the frame length.
pub fn decode(encoded: &[u8], out: &mut [u8]) -> Result<usize, Error> {
    let report = cobs::decode(encoded, out).map_err(|e| match e {
        cobs::DecodeError::TargetBufTooSmall => Error::CobsBufferTooSmall,
        _ => Error::CobsInvalid,
    })?;
    // A delimited frame holds exactly one message: bytes after it are junk.
    if report.parsed_size() < encoded.len() {
        return Err(Error::CobsInvalid);
    }
    Ok(report.frame_size())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_zeros_inside() {
        let frame = [0x10, 0x00, 0x07, 0x00, 0x00, 0xff];
        let mut wire = [0u8; MAX_SERIAL_LEN];
        let n = encode(&frame, &mut wire).unwrap();
        assert_eq!(
            &wire[..n],
            &[0x02, 0x10, 0x02, 0x07, 0x01, 0x02, 0xff, 0x00]
        );
        assert!(!wire[..n - 1].contains(&0));
        let mut back = [0u8; MAX_FRAME_LEN];
        let m = decode(&wire[..n], &mut back).unwrap();
        assert_eq!(&back[..m], &frame);
    }

    /// COBS adds one byte per 254 data bytes at most: a 51-byte frame
    /// without zeros is 1 + 51 bytes, and the delimiter, 53 in all.
    #[test]
    fn the_longest_frame_fills_the_longest_serial_line_exactly() {
        assert_eq!(MAX_SERIAL_LEN, 53);
        let frame = [0x11u8; MAX_FRAME_LEN];
        let mut wire = [0u8; MAX_SERIAL_LEN];
        assert_eq!(encode(&frame, &mut wire), Ok(MAX_SERIAL_LEN));
        assert_eq!(wire[0], 52);
        let mut back = [0u8; MAX_FRAME_LEN];
        assert_eq!(decode(&wire, &mut back), Ok(MAX_FRAME_LEN));
        assert_eq!(back, frame);
    }

    #[test]
    fn bytes_after_the_delimiter_are_refused() {
        let mut out = [0u8; 8];
        assert_eq!(decode(&[0x02, 0x10, 0x00], &mut out), Ok(1));
        assert_eq!(
            decode(&[0x02, 0x10, 0x00, 0x02, 0x11], &mut out),
            Err(Error::CobsInvalid)
        );
    }

    #[test]
    fn junk_and_small_buffers_are_errors() {
        let mut out = [0u8; 4];
        assert_eq!(decode(&[], &mut out), Err(Error::CobsInvalid));
        assert_eq!(
            decode(&[0x05, 1, 2, 3, 4, 0], &mut out[..2]),
            Err(Error::CobsBufferTooSmall)
        );
        assert_eq!(
            encode(&[1, 2, 3], &mut out[..3]),
            Err(Error::CobsBufferTooSmall)
        );
    }
}
