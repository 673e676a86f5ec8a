//! Writes the protocol's test vectors (and their COBS forms) as the seed
//! corpus of `decode_frame`: `seed_corpus DIR`.

use std::{env, fs, path::PathBuf};

fn main() {
    let dir = PathBuf::from(env::args().nth(1).expect("usage: seed_corpus DIR"));
    fs::create_dir_all(&dir).expect("create corpus dir");
    for v in protocol::vectors::all() {
        fs::write(dir.join(v.name), v.frame).expect("write seed");
        let mut wire = [0u8; protocol::serial::MAX_SERIAL_LEN];
        let n = protocol::serial::encode(v.frame, &mut wire).expect("cobs");
        fs::write(dir.join(format!("{}.cobs", v.name)), &wire[..n]).expect("write seed");
    }
}
