//! The frame envelope: header, payload, MIC; sealing by a [`Transmitter`]
//! and authenticated, replay-checked opening by a [`Receiver`].
//!
//! Layout (see `docs/wire-format.md`):
//!
//! ```text
//! byte 0      VVVV L SSS   version (4 bits), long-sequence flag, sender (3 bits)
//! byte 1      fleet id
//! short: byte 2           low 8 bits of the sequence number
//! long:  bytes 2..6       the full 32-bit sequence number, big-endian
//! then        postcard payload (one Message)
//! last 4      MIC = AES-128-CMAC(key, byte0 ‖ fleet ‖ seq32 BE ‖ payload)[..4]
//! ```
//!
//! A sequence number is `epoch << 16 | counter`: the boot epoch (persisted by
//! the boat, incremented at each boot) in the high half, a per-epoch frame
//! counter in the low half. So every frame of a later epoch is newer than
//! every frame of an earlier one, and a replay window keyed on the full
//! number rejects a previous life's frames.

use crate::message::{MAX_BOATS, Message};
use crate::mic::{self, FleetKey, MIC_LEN, MicInput};
use crate::replay::{Freshness, ReplayWindow};
use crate::{Error, PROTOCOL_VERSION};

/// The longest frame on air: the LoRaWAN EU868 SF10–SF12 payload limit.
/// Every message type fits in it; anything longer is refused unread.
pub const MAX_FRAME_LEN: usize = 51;

/// Header length with the 8-bit sequence.
pub const SHORT_HEADER_LEN: usize = 3;
/// Header length with the full 32-bit sequence.
pub const LONG_HEADER_LEN: usize = 6;

/// A Transmitter sends the first frames of each epoch with the full sequence
/// number, so receivers learn a new epoch even if its Hello was lost.
pub const LONG_FRAMES_PER_EPOCH: u16 = 4;

/// How many further 256-frame blocks a receiver searches, after the nearest
/// candidate, to rebuild a short sequence number from a sender it has not
/// heard for a while (so gaps of up to 2 304 frames are bridged).
pub const SEQ_SEARCH_BLOCKS: u32 = 8;

// Every message fits the smallest LoRa payload, even in long form.
const _: () = assert!(LONG_HEADER_LEN + Message::MAX_SIZE + MIC_LEN <= MAX_FRAME_LEN);

/// Whether a frame carries 8 or 32 bits of its sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqForm {
    Short,
    Long,
}

/// The envelope of an authenticated frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub version: u8,
    pub fleet: u8,
    pub sender: u8,
    /// The full sequence number (rebuilt from its low bits for short frames).
    pub seq: u32,
    pub form: SeqForm,
}

impl Header {
    /// The boot epoch of the sender (high half of the sequence number).
    pub const fn epoch(&self) -> u16 {
        (self.seq >> 16) as u16
    }

    /// Length of this header on air.
    pub const fn len(&self) -> usize {
        match self.form {
            SeqForm::Short => SHORT_HEADER_LEN,
            SeqForm::Long => LONG_HEADER_LEN,
        }
    }

    /// Never true: a header always takes bytes on air (for clippy's sake).
    pub const fn is_empty(&self) -> bool {
        false
    }
}

/// Where each field of the envelope lies in byte 0 (`VVVV L SSS`) and
/// after it: the one place the bit layout is written.
mod field {
    pub const BYTE0: usize = 0;
    pub const FLEET: usize = 1;
    pub const SEQ: usize = 2;
    pub const VERSION_SHIFT: u8 = 4;
    pub const LONG_FLAG: u8 = 0b0000_1000;
    pub const SENDER_MASK: u8 = 0b0000_0111;
}

/// A zero-copy view of a frame's bytes (smoltcp's `Packet` to
/// [`Header`]'s `Repr`): reads and writes the envelope's fields in place.
///
/// [`FrameView::new_checked`] guarantees that every accessor is in bounds;
/// a view made with [`FrameView::new_unchecked`] must be checked with
/// [`FrameView::check_len`] before its accessors are used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameView<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> FrameView<T> {
    /// A view of `buffer`, unchecked.
    pub const fn new_unchecked(buffer: T) -> FrameView<T> {
        FrameView { buffer }
    }

    /// A view of `buffer` after [`FrameView::check_len`].
    pub fn new_checked(buffer: T) -> Result<FrameView<T>, Error> {
        let view = FrameView::new_unchecked(buffer);
        view.check_len()?;
        Ok(view)
    }

    /// Whether the bytes hold a whole envelope: a header of the form byte
    /// 0 names, at least one payload byte and the MIC, and no more than
    /// [`MAX_FRAME_LEN`].
    pub fn check_len(&self) -> Result<(), Error> {
        let len = self.buffer.as_ref().len();
        if len < SHORT_HEADER_LEN + 1 + MIC_LEN {
            return Err(Error::DecodeTruncated);
        }
        if len > MAX_FRAME_LEN {
            return Err(Error::DecodeTooLong);
        }
        if len < self.header_len() + 1 + MIC_LEN {
            return Err(Error::DecodeTruncated);
        }
        Ok(())
    }

    pub fn into_inner(self) -> T {
        self.buffer
    }

    fn byte0(&self) -> u8 {
        self.buffer.as_ref()[field::BYTE0]
    }

    /// The protocol version (4 bits).
    pub fn version(&self) -> u8 {
        self.byte0() >> field::VERSION_SHIFT
    }

    pub fn form(&self) -> SeqForm {
        if self.byte0() & field::LONG_FLAG != 0 {
            SeqForm::Long
        } else {
            SeqForm::Short
        }
    }

    /// The sender's boat id (3 bits).
    pub fn sender(&self) -> u8 {
        self.byte0() & field::SENDER_MASK
    }

    pub fn fleet(&self) -> u8 {
        self.buffer.as_ref()[field::FLEET]
    }

    /// The header's length, by its form.
    pub fn header_len(&self) -> usize {
        match self.form() {
            SeqForm::Short => SHORT_HEADER_LEN,
            SeqForm::Long => LONG_HEADER_LEN,
        }
    }

    /// The sequence bits on air: the low 8 (short form) or all 32 (long).
    pub fn seq_bits(&self) -> u32 {
        let b = self.buffer.as_ref();
        match self.form() {
            SeqForm::Short => u32::from(b[field::SEQ]),
            SeqForm::Long => u32::from_be_bytes([
                b[field::SEQ],
                b[field::SEQ + 1],
                b[field::SEQ + 2],
                b[field::SEQ + 3],
            ]),
        }
    }

    /// The postcard payload, between the header and the MIC.
    pub fn payload(&self) -> &[u8] {
        let b = self.buffer.as_ref();
        &b[self.header_len()..b.len() - MIC_LEN]
    }

    /// The truncated MIC, the last [`MIC_LEN`] bytes.
    pub fn mic(&self) -> &[u8] {
        let b = self.buffer.as_ref();
        &b[b.len() - MIC_LEN..]
    }

    /// The header as a value, with `seq` the full sequence number (the
    /// caller rebuilds it from [`FrameView::seq_bits`] for short frames).
    pub fn header(&self, seq: u32) -> Header {
        Header {
            version: self.version(),
            fleet: self.fleet(),
            sender: self.sender(),
            seq,
            form: self.form(),
        }
    }
}

impl<T: AsRef<[u8]> + AsMut<[u8]>> FrameView<T> {
    /// Writes `header` (byte 0, fleet, the sequence bits of its form) into
    /// the first [`Header::len`] bytes. The buffer must hold them.
    pub fn emit_header(&mut self, header: &Header) {
        let long = match header.form {
            SeqForm::Short => 0,
            SeqForm::Long => field::LONG_FLAG,
        };
        let b = self.buffer.as_mut();
        b[field::BYTE0] =
            (header.version << field::VERSION_SHIFT) | long | (header.sender & field::SENDER_MASK);
        b[field::FLEET] = header.fleet;
        match header.form {
            SeqForm::Short => b[field::SEQ] = header.seq as u8,
            SeqForm::Long => {
                b[field::SEQ..field::SEQ + 4].copy_from_slice(&header.seq.to_be_bytes())
            }
        }
    }
}

/// An authenticated, fresh frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub header: Header,
    pub message: Message,
}

/// Seals one frame with an explicit header (stateless; a [`Transmitter`]
/// is what a boat uses). Returns the frame length.
pub fn seal(
    key: &FleetKey,
    header: &Header,
    message: &Message,
    out: &mut [u8],
) -> Result<usize, Error> {
    if usize::from(header.sender) >= MAX_BOATS {
        return Err(Error::EncodeInvalidSender(header.sender));
    }
    if header.version > 0x0f {
        return Err(Error::EncodeInvalidField);
    }
    if let Message::VisitDigest(d) = message
        && d.cells.is_empty()
    {
        return Err(Error::EncodeInvalidField);
    }
    let mut frame = [0u8; MAX_FRAME_LEN];
    let hlen = header.len();
    FrameView::new_unchecked(&mut frame[..]).emit_header(header);
    let payload_len = message
        .encode(&mut frame[hlen..MAX_FRAME_LEN - MIC_LEN])
        .map_err(|_| Error::EncodeTooLong)?;
    let mic_at = hlen + payload_len;
    let tag = mic::compute(
        key,
        &MicInput {
            header0: frame[0],
            fleet: frame[1],
            seq: header.seq,
            payload: &frame[hlen..mic_at],
        },
    );
    frame[mic_at..mic_at + MIC_LEN].copy_from_slice(&tag);
    let len = mic_at + MIC_LEN;
    let dst = out.get_mut(..len).ok_or(Error::EncodeBufferTooSmall)?;
    dst.copy_from_slice(&frame[..len]);
    Ok(len)
}

/// The sequence form a frame of `message` with sequence `seq` is sent in:
/// long for Hello and for the first [`LONG_FRAMES_PER_EPOCH`] frames of an
/// epoch, short otherwise.
pub fn default_form(message: &Message, seq: u32) -> SeqForm {
    if matches!(message, Message::Hello(_)) || (seq as u16) < LONG_FRAMES_PER_EPOCH {
        SeqForm::Long
    } else {
        SeqForm::Short
    }
}

/// One boat's sending side: its key, identity, epoch and frame counter.
#[derive(Debug, Clone)]
pub struct Transmitter {
    key: FleetKey,
    fleet: u8,
    sender: u8,
    epoch: u16,
    /// The counter of the next frame; 0x1_0000 once the epoch is used up.
    next_counter: u32,
}

impl Transmitter {
    /// A transmitter starting a fresh epoch. `epoch` must be higher than any
    /// epoch this boat used before (persist it before the first frame).
    pub fn new(key: FleetKey, fleet: u8, sender: u8, epoch: u16) -> Result<Self, Error> {
        if usize::from(sender) >= MAX_BOATS {
            return Err(Error::EncodeInvalidSender(sender));
        }
        Ok(Transmitter {
            key,
            fleet,
            sender,
            epoch,
            next_counter: 0,
        })
    }

    pub const fn epoch(&self) -> u16 {
        self.epoch
    }

    pub const fn sender(&self) -> u8 {
        self.sender
    }

    pub const fn fleet(&self) -> u8 {
        self.fleet
    }

    /// The sequence number the next frame will carry, `None` if the epoch
    /// is used up.
    pub fn next_seq(&self) -> Option<u32> {
        (self.next_counter <= u32::from(u16::MAX))
            .then(|| (u32::from(self.epoch) << 16) | self.next_counter)
    }

    /// Starts a new epoch (after the counter ran out); `epoch` must be
    /// higher than the current one and already persisted.
    pub fn begin_epoch(&mut self, epoch: u16) -> Result<(), Error> {
        if epoch <= self.epoch {
            return Err(Error::EncodeInvalidField);
        }
        self.epoch = epoch;
        self.next_counter = 0;
        Ok(())
    }

    /// Seals `message` into `out` and advances the counter; returns the
    /// frame length. On error nothing advances.
    pub fn seal(&mut self, message: &Message, out: &mut [u8]) -> Result<usize, Error> {
        self.seal_as(message, false, out)
    }

    /// [`Transmitter::seal`], in the long form even where the default is
    /// short (`long`): a frame any receiver can place without context, for
    /// a sender that wants late or unlucky listeners to catch up.
    pub fn seal_as(
        &mut self,
        message: &Message,
        long: bool,
        out: &mut [u8],
    ) -> Result<usize, Error> {
        let seq = self.next_seq().ok_or(Error::EncodeEpochExhausted)?;
        let header = Header {
            version: PROTOCOL_VERSION,
            fleet: self.fleet,
            sender: self.sender,
            seq,
            form: if long {
                SeqForm::Long
            } else {
                default_form(message, seq)
            },
        };
        let len = seal(&self.key, &header, message, out)?;
        self.next_counter += 1;
        Ok(len)
    }
}

/// One boat's receiving side: the fleet key and one replay window per peer.
#[derive(Debug, Clone)]
pub struct Receiver {
    key: FleetKey,
    fleet: u8,
    fleet_size: u8,
    windows: [Option<ReplayWindow>; MAX_BOATS],
}

impl Receiver {
    /// A receiver for a fleet of `fleet_size` boats (ids `0..fleet_size`).
    pub fn new(key: FleetKey, fleet: u8, fleet_size: u8) -> Self {
        Receiver {
            key,
            fleet,
            fleet_size: fleet_size.min(MAX_BOATS as u8),
            windows: [None; MAX_BOATS],
        }
    }

    /// The replay window of `sender`, if any frame of it was accepted.
    pub fn window(&self, sender: u8) -> Option<&ReplayWindow> {
        self.windows.get(usize::from(sender))?.as_ref()
    }

    /// Starts `sender`'s window at `next_seq`, as if frames up to it had
    /// been heard (offline decoding of a capture, tests).
    pub fn prime(&mut self, sender: u8, next_seq: u32) {
        if let Some(slot) = self.windows.get_mut(usize::from(sender)) {
            *slot = Some(ReplayWindow::primed(next_seq));
        }
    }

    /// Authenticates, replay-checks and decodes one frame. On any error the
    /// receiver's state is unchanged.
    pub fn open(&mut self, bytes: &[u8]) -> Result<Frame, Error> {
        let (frame, verdict) = self.authenticate(bytes)?;
        match verdict {
            Freshness::Fresh => {}
            Freshness::Replayed => return Err(Error::DecodeReplayed),
            Freshness::Stale => return Err(Error::DecodeStale),
        }
        let slot = &mut self.windows[usize::from(frame.header.sender)];
        match slot {
            Some(window) => window.accept(frame.header.seq),
            None => *slot = Some(ReplayWindow::accepted(frame.header.seq)),
        }
        Ok(frame)
    }

    /// Everything but the state update: the decoded frame and its freshness.
    fn authenticate(&self, bytes: &[u8]) -> Result<(Frame, Freshness), Error> {
        let view = FrameView::new_unchecked(bytes);
        // Enough bytes to read the identity first; the identity; then the
        // rest of the length, for the form byte 0 names.
        if bytes.len() < SHORT_HEADER_LEN + 1 + MIC_LEN {
            return Err(Error::DecodeTruncated);
        }
        if bytes.len() > MAX_FRAME_LEN {
            return Err(Error::DecodeTooLong);
        }
        let version = view.version();
        if version != PROTOCOL_VERSION {
            return Err(Error::DecodeWrongVersion(version));
        }
        let fleet = view.fleet();
        if fleet != self.fleet {
            return Err(Error::DecodeWrongFleet(fleet));
        }
        let sender = view.sender();
        if sender >= self.fleet_size {
            return Err(Error::DecodeUnknownSender(sender));
        }
        view.check_len()?;
        let form = view.form();
        let (payload, tag) = (view.payload(), view.mic());
        let window = self.windows[usize::from(sender)];
        let authentic = |seq: u32| {
            mic::verify(
                &self.key,
                &MicInput {
                    header0: bytes[0],
                    fleet,
                    seq,
                    payload,
                },
                tag,
            )
        };
        let seq = match form {
            SeqForm::Long => {
                let seq = view.seq_bits();
                authentic(seq).then_some(seq)
            }
            SeqForm::Short => {
                let window = window.ok_or(Error::DecodeNoSequenceContext)?;
                short_seq_candidates(view.seq_bits() as u8, window.top())
                    .find(|&seq| authentic(seq))
            }
        }
        .ok_or(Error::DecodeBadMic)?;

        let message = Message::decode(payload)?;
        if let Message::Hello(hello) = &message
            && u32::from(hello.boot_epoch) != seq >> 16
        {
            return Err(Error::DecodeEpochMismatch);
        }
        let verdict = window.map_or(Freshness::Fresh, |w| w.check(seq));
        Ok((
            Frame {
                header: view.header(seq),
                message,
            },
            verdict,
        ))
    }
}

/// The full sequence numbers a short frame may carry, most likely first:
/// the one nearest `top` with these low bits (serial-number arithmetic over
/// 8 bits), then the next [`SEQ_SEARCH_BLOCKS`] blocks of 256 above it.
fn short_seq_candidates(low: u8, top: u32) -> impl Iterator<Item = u32> {
    let delta = i32::from(low.wrapping_sub(top as u8) as i8);
    let nearest = top.checked_add_signed(delta);
    // If the nearest one would be below zero, the first valid one is a block up.
    let first = nearest.unwrap_or_else(|| top.wrapping_add_signed(delta).wrapping_add(256));
    (0..=SEQ_SEARCH_BLOCKS).map_while(move |k| first.checked_add(k * 256))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_candidates_start_nearest_and_walk_forward() {
        let c: heapless::Vec<u32, 16> = short_seq_candidates(0x05, 0x1_00FE).collect();
        assert_eq!(c[0], 0x1_0105);
        assert_eq!(c[1], 0x1_0205);
        assert_eq!(c.len(), SEQ_SEARCH_BLOCKS as usize + 1);
        let back: heapless::Vec<u32, 16> = short_seq_candidates(0xF0, 0x1_0105).collect();
        assert_eq!(back[0], 0x1_00F0);
        let low: heapless::Vec<u32, 16> = short_seq_candidates(0xF0, 3).collect();
        assert_eq!(low[0], 0xF0);
    }
}
