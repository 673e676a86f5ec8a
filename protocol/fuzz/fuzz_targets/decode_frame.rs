//! Fuzz target: no byte string may panic the frame decoder, the payload
//! decoder or the COBS deframer, whatever the receiver's state.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::{Message, Receiver, vectors};

fuzz_target!(|data: &[u8]| {
    // A fresh receiver, and one that knows every sender near the vectors'
    // sequence numbers, so short frames reach MIC and payload decoding.
    let mut fresh = Receiver::new(vectors::KEY, vectors::FLEET, 8);
    let _ = fresh.open(data);
    let mut primed = Receiver::new(vectors::KEY, vectors::FLEET, 8);
    for v in vectors::all() {
        primed.prime(v.header.sender, v.header.seq.saturating_sub(1));
    }
    if let Ok(frame) = primed.open(data) {
        // Anything accepted must re-seal to the same bytes (one encoding).
        let mut out = [0u8; protocol::MAX_FRAME_LEN];
        let n = protocol::frame::seal(&vectors::KEY, &frame.header, &frame.message, &mut out)
            .expect("an accepted frame re-seals");
        assert_eq!(&out[..n], data);
    }
    let _ = Message::decode(data);
    let mut out = [0u8; protocol::serial::MAX_SERIAL_LEN];
    let _ = protocol::serial::decode(data, &mut out);
});
