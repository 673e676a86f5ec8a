//! The pinned wire vectors, derived a second way: every frame's header
//! bytes from the layout of `docs/wire-format.md`, and every MIC recomputed
//! with a second AES-CMAC written here from RFC 4493 (subkeys, padding, the
//! CBC chain) over the raw AES block, apart from the `cmac` crate the
//! protocol uses. This CMAC is first checked against all four examples of
//! RFC 4493 §4.

use aes::Aes128;
use aes::cipher::{Array, BlockCipherEncrypt, KeyInit};
use protocol::vectors;
use protocol::{MIC_LEN, SeqForm};

fn encrypt(cipher: &Aes128, block: [u8; 16]) -> [u8; 16] {
    let mut b = Array::from(block);
    cipher.encrypt_block(&mut b);
    b.into()
}

/// Doubling in GF(2^128) (RFC 4493 §2.3: shift left, xor 0x87 on carry).
fn dbl(block: [u8; 16]) -> [u8; 16] {
    let mut out = [0u8; 16];
    for i in 0..16 {
        out[i] = block[i] << 1 | block.get(i + 1).map_or(0, |next| next >> 7);
    }
    if block[0] & 0x80 != 0 {
        out[15] ^= 0x87;
    }
    out
}

/// AES-CMAC (RFC 4493 §2.4).
fn cmac(key: [u8; 16], message: &[u8]) -> [u8; 16] {
    let cipher = Aes128::new(&Array::from(key));
    let k1 = dbl(encrypt(&cipher, [0; 16]));
    let k2 = dbl(k1);
    let blocks = message.len().div_ceil(16).max(1);
    let complete = !message.is_empty() && message.len().is_multiple_of(16);
    let mut x = [0u8; 16];
    for i in 0..blocks {
        let chunk = &message[(16 * i).min(message.len())..(16 * i + 16).min(message.len())];
        let mut m = [0u8; 16];
        m[..chunk.len()].copy_from_slice(chunk);
        if i == blocks - 1 {
            if complete {
                m.iter_mut().zip(k1).for_each(|(a, k)| *a ^= k);
            } else {
                m[chunk.len()] = 0x80;
                m.iter_mut().zip(k2).for_each(|(a, k)| *a ^= k);
            }
        }
        x.iter_mut().zip(m).for_each(|(a, b)| *a ^= b);
        x = encrypt(&cipher, x);
    }
    x
}

fn hex(text: &str) -> Vec<u8> {
    let clean: String = text.split_whitespace().collect();
    (0..clean.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&clean[i..i + 2], 16).unwrap())
        .collect()
}

#[test]
fn this_cmac_reproduces_all_four_rfc4493_examples() {
    let key: [u8; 16] = hex("2b7e1516 28aed2a6 abf71588 09cf4f3c")
        .try_into()
        .unwrap();
    let message = hex(
        "6bc1bee2 2e409f96 e93d7e11 7393172a ae2d8a57 1e03ac9c 9eb76fac 45af8e51
         30c81c46 a35ce411 e5fbc119 1a0a52ef f69f2445 df4f9b17 ad2b417b e66c3710",
    );
    let examples = [
        (0, "bb1d6929 e9593728 7fa37d12 9b756746"),
        (16, "070a16b4 6b4d4144 f79bdd9d d04a287c"),
        (40, "dfa66747 de9ae630 30ca3261 1497c827"),
        (64, "51f0bebf 7e3b9d92 fc497417 79363cfe"),
    ];
    for (len, tag) in examples {
        assert_eq!(cmac(key, &message[..len]).to_vec(), hex(tag), "{len} bytes");
    }
}

#[test]
fn every_vector_frame_has_the_documented_header_and_an_rfc4493_mic() {
    for v in vectors::all() {
        let f = v.frame;
        let h = &v.header;
        // Byte 0: VVVV L SSS.
        let long = u8::from(h.form == SeqForm::Long);
        assert_eq!(
            f[0],
            h.version << 4 | long << 3 | h.sender,
            "{}: byte 0",
            v.name
        );
        assert_eq!(f[1], h.fleet, "{}: fleet", v.name);
        let header_len = match h.form {
            SeqForm::Short => {
                assert_eq!(f[2], h.seq as u8, "{}: low sequence byte", v.name);
                3
            }
            SeqForm::Long => {
                assert_eq!(f[2..6], h.seq.to_be_bytes(), "{}: sequence", v.name);
                6
            }
        };
        // MIC = AES-CMAC(key, byte0 ‖ fleet ‖ seq32 BE ‖ payload)[..4].
        let payload = &f[header_len..f.len() - MIC_LEN];
        let mut authenticated = vec![f[0], f[1]];
        authenticated.extend_from_slice(&h.seq.to_be_bytes());
        authenticated.extend_from_slice(payload);
        let tag = cmac(vectors::KEY.0, &authenticated);
        assert_eq!(&f[f.len() - MIC_LEN..], &tag[..MIC_LEN], "{}: MIC", v.name);
    }
}
