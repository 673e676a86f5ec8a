//! The frame's message integrity code: AES-128-CMAC truncated to 4 bytes.

use aes::Aes128;
use cmac::{Cmac, KeyInit, Mac};

/// Length of the MIC on air.
pub const MIC_LEN: usize = 4;

/// The fleet's shared AES-128 key. Every boat of a fleet holds the same key;
/// it authenticates frames, it does not encrypt them.
#[derive(Clone, PartialEq, Eq)]
pub struct FleetKey(pub [u8; 16]);

impl core::fmt::Debug for FleetKey {
    // Never print key material into logs.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("FleetKey(..)")
    }
}

/// The authenticated data of a frame, in MIC order: header byte 0 (version,
/// sequence form, sender), fleet id, full 32-bit sequence (big-endian), payload.
pub(crate) struct MicInput<'a> {
    pub header0: u8,
    pub fleet: u8,
    pub seq: u32,
    pub payload: &'a [u8],
}

fn keyed(key: &FleetKey, input: &MicInput<'_>) -> Cmac<Aes128> {
    let mut mac = <Cmac<Aes128> as KeyInit>::new(&key.0.into());
    mac.update(&[input.header0, input.fleet]);
    mac.update(&input.seq.to_be_bytes());
    mac.update(input.payload);
    mac
}

/// The 4-byte MIC of a frame.
pub(crate) fn compute(key: &FleetKey, input: &MicInput<'_>) -> [u8; MIC_LEN] {
    let tag = keyed(key, input).finalize().into_bytes();
    let mut mic = [0u8; MIC_LEN];
    mic.copy_from_slice(&tag[..MIC_LEN]);
    mic
}

/// Constant-time check of a received MIC.
pub(crate) fn verify(key: &FleetKey, input: &MicInput<'_>, mic: &[u8]) -> bool {
    keyed(key, input).verify_truncated_left(mic).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RFC 4493 §4, example 2: the CMAC we truncate is the standard one.
    #[test]
    fn aes_cmac_matches_rfc4493_example_2() {
        let key: [u8; 16] = [
            0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6, 0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf,
            0x4f, 0x3c,
        ];
        let msg: [u8; 16] = [
            0x6b, 0xc1, 0xbe, 0xe2, 0x2e, 0x40, 0x9f, 0x96, 0xe9, 0x3d, 0x7e, 0x11, 0x73, 0x93,
            0x17, 0x2a,
        ];
        let expected: [u8; 16] = [
            0x07, 0x0a, 0x16, 0xb4, 0x6b, 0x4d, 0x41, 0x44, 0xf7, 0x9b, 0xdd, 0x9d, 0xd0, 0x4a,
            0x28, 0x7c,
        ];
        // header0, fleet and the sequence are the first 6 bytes of the input.
        let input = MicInput {
            header0: msg[0],
            fleet: msg[1],
            seq: u32::from_be_bytes([msg[2], msg[3], msg[4], msg[5]]),
            payload: &msg[6..],
        };
        let tag = keyed(&FleetKey(key), &input).finalize().into_bytes();
        assert_eq!(tag.as_slice(), &expected);
        assert_eq!(compute(&FleetKey(key), &input), [0x07, 0x0a, 0x16, 0xb4]);
        assert!(verify(&FleetKey(key), &input, &expected[..4]));
        assert!(!verify(&FleetKey(key), &input, &[0x07, 0x0a, 0x16, 0xb5]));
    }
}
