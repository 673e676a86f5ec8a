//! Prints each test vector sealed by this build, as hex (used to fill
//! `src/vectors.rs` when the wire format changes on purpose).
use protocol::{frame, vectors};

fn main() {
    for v in vectors::all() {
        let mut out = [0u8; protocol::MAX_FRAME_LEN];
        let n = frame::seal(&vectors::KEY, &v.header, &v.message, &mut out).expect("vector seals");
        let hex: Vec<String> = out[..n].iter().map(|b| format!("0x{b:02x}")).collect();
        println!("{} ({n} bytes): [{}]", v.name, hex.join(", "));
    }
}
