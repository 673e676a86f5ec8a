//! The sample store: its framing against a second CRC-32 written here
//! from the polynomial, a power cut at every byte of a file, a corrupt
//! record, acknowledgements across a reboot, its bound, and the sample
//! layout's refusals.

use onboard::boat::store::{Ack, HEADER_LEN, Record, SAMPLE_RECORD_LEN, Store, StoreError, parse};
use onboard::no_heap::water::sample::{LatLonE7, SAMPLE_LEN, Sample, SampleError, SampleKind};
use onboard::no_heap::water::{Measurement, Parameter, Quality, Reading};
use protocol::Cell;

/// CRC-32/ISO-HDLC bit by bit: reflected polynomial 0xEDB88320, initial
/// and final XOR 0xFFFFFFFF (ISO 3309, the CRC of Ethernet and zip).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn sample(kind: SampleKind, seq: u32) -> Sample {
    let mut reading = Reading::NONE_FITTED;
    reading.set(
        Parameter::Temperature,
        Measurement::checked(Parameter::Temperature, 21.5),
    );
    reading.set(Parameter::Ph, Measurement::checked(Parameter::Ph, 14.2));
    reading.set(Parameter::DissolvedOxygen, Measurement::SENSOR_ERROR);
    reading.set(
        Parameter::Conductivity,
        Measurement::checked(Parameter::Conductivity, 212.0),
    );
    Sample {
        kind,
        boat: 2,
        epoch: 7,
        seq,
        step: seq / 2,
        utc_ms: (!seq.is_multiple_of(3)).then_some(1_798_000_000_000 + u64::from(seq)),
        position: LatLonE7::new(-252_900_000, -573_100_000),
        cell: Cell::new(3, 4 + (seq % 5) as u8),
        reading,
    }
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lakepatrol-store-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("samples.store")
}

#[test]
fn the_second_crc_agrees_with_the_check_value() {
    // The catalogue's check value of CRC-32/ISO-HDLC.
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
}

#[test]
fn a_record_is_its_length_its_crc_and_its_body() {
    let path = temp("frame");
    let mut store = Store::open(&path, 1 << 20).unwrap().store;
    let s = sample(SampleKind::Station, 0);
    store.append(&s).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), SAMPLE_RECORD_LEN);
    let body = &bytes[HEADER_LEN..];
    assert_eq!(
        u16::from_le_bytes([bytes[0], bytes[1]]) as usize,
        1 + SAMPLE_LEN
    );
    assert_eq!(
        u32::from_le_bytes(bytes[2..6].try_into().unwrap()),
        crc32(body)
    );
    assert_eq!(body[0], 1, "the sample tag");
    assert!(same(&Sample::decode(&body[1..]).unwrap(), &s));
}

/// The same sample (NaN != NaN, so compared by their layouts).
fn same(a: &Sample, b: &Sample) -> bool {
    a.encode() == b.encode()
}

#[test]
fn the_layout_is_the_documented_one() {
    let s = sample(SampleKind::EnRoute, 5);
    let b = s.encode();
    assert_eq!(b.len(), 56);
    assert_eq!(&b[..3], &[1, 2, 2], "version, kind (en route), boat");
    assert_eq!(&b[3..5], &7u16.to_le_bytes(), "epoch");
    assert_eq!(&b[5..9], &5u32.to_le_bytes(), "seq");
    assert_eq!(&b[9..13], &2u32.to_le_bytes(), "step");
    assert_eq!(&b[13..21], &1_798_000_000_005u64.to_le_bytes(), "utc ms");
    assert_eq!(&b[21..25], &(-252_900_000i32).to_le_bytes(), "lat");
    assert_eq!(&b[25..29], &(-573_100_000i32).to_le_bytes(), "lon");
    assert_eq!(&b[29..31], &[3, 4], "cell");
    // temperature ok 21.5; pH out of range 14.2; DO sensor error (NaN);
    // ORP not fitted (NaN); EC ok 212.
    assert_eq!(b[31], 0);
    assert_eq!(&b[32..36], &21.5f32.to_le_bytes());
    assert_eq!(b[36], 1);
    assert_eq!(&b[37..41], &14.2f32.to_le_bytes());
    assert_eq!(b[41], 2);
    assert!(f32::from_le_bytes(b[42..46].try_into().unwrap()).is_nan());
    assert_eq!(b[46], 3);
    assert!(f32::from_le_bytes(b[47..51].try_into().unwrap()).is_nan());
    assert_eq!(b[51], 0);
    assert_eq!(&b[52..56], &212.0f32.to_le_bytes());
    let back = Sample::decode(&b).unwrap();
    assert!(same(&back, &s));
    assert_eq!(back.reading.get(Parameter::Ph).quality, Quality::OutOfRange);
    assert_eq!(back.utc_ms, Some(1_798_000_000_005));
    // No time, no position: the markers, and back to None.
    let mut bare = s;
    bare.utc_ms = None;
    bare.position = None;
    let b = bare.encode();
    assert_eq!(&b[13..21], &[0; 8]);
    assert_eq!(&b[21..29], &[0, 0, 0, 0x80, 0, 0, 0, 0x80]);
    let back = Sample::decode(&b).unwrap();
    assert_eq!((back.utc_ms, back.position), (None, None));
}

#[test]
fn a_layout_that_lies_is_refused_whole() {
    let good = sample(SampleKind::Station, 1).encode();
    let with = |i: usize, bytes: &[u8]| {
        let mut b = good;
        b[i..i + bytes.len()].copy_from_slice(bytes);
        Sample::decode(&b)
    };
    assert_eq!(Sample::decode(&good[..55]), Err(SampleError::Length(55)));
    assert_eq!(with(0, &[2]), Err(SampleError::Version(2)));
    assert_eq!(with(1, &[0]), Err(SampleError::Kind(0)));
    assert_eq!(
        with(21, &910_000_000i32.to_le_bytes()),
        Err(SampleError::Position)
    );
    // Temperature "ok" but NaN; "ok" outside its range; "out of range"
    // inside it; a "sensor error" with a number; quality code 4.
    let t = Err(SampleError::Measurement(Parameter::Temperature));
    assert_eq!(with(32, &f32::NAN.to_le_bytes()), t);
    assert_eq!(with(32, &2000.0f32.to_le_bytes()), t);
    let ph = Err(SampleError::Measurement(Parameter::Ph));
    assert_eq!(with(37, &7.0f32.to_le_bytes()), ph);
    assert_eq!(
        with(41, &[2, 0, 0, 0, 0]),
        Err(SampleError::Measurement(Parameter::DissolvedOxygen))
    );
    assert_eq!(with(31, &[4]), t);
}

#[test]
fn a_power_cut_at_any_byte_keeps_every_whole_record_and_only_those() {
    let path = temp("cut");
    let mut store = Store::open(&path, 1 << 20).unwrap().store;
    let samples: Vec<Sample> = (0..4).map(|i| sample(SampleKind::Station, i)).collect();
    for s in &samples[..3] {
        store.append(s).unwrap();
    }
    store
        .acknowledge(Ack {
            epoch: 7,
            cumulative: 1,
            bitmap: 0,
        })
        .unwrap();
    store.append(&samples[3]).unwrap();
    drop(store);
    let full = std::fs::read(&path).unwrap();
    // Record ends: three samples, the ack, the fourth sample.
    let ack_len = HEADER_LEN + 1 + 10;
    let r = SAMPLE_RECORD_LEN;
    let ends = [r, 2 * r, 3 * r, 3 * r + ack_len, 4 * r + ack_len];
    assert_eq!(full.len(), ends[4]);
    let cut_path = temp("cut-at");
    for cut in 0..=full.len() {
        std::fs::write(&cut_path, &full[..cut]).unwrap();
        let opened = Store::open(&cut_path, 1 << 20).unwrap();
        let whole = ends.iter().filter(|&&e| e <= cut).count();
        let good = if whole == 0 { 0 } else { ends[whole - 1] };
        assert_eq!(opened.records, whole, "cut at {cut}");
        assert_eq!(opened.torn_bytes, (cut - good) as u64, "cut at {cut}");
        assert_eq!(
            std::fs::metadata(&cut_path).unwrap().len(),
            good as u64,
            "truncated"
        );
        // What is not acknowledged: the samples kept, less seq 0 once the
        // ack (every seq below 1) is in.
        let expected: Vec<u32> = (0..4u32)
            .filter(|&q| ends[q as usize + usize::from(q == 3)] <= cut)
            .filter(|&q| !(q == 0 && whole >= 4))
            .collect();
        let unacked: Vec<u32> = opened.store.unacknowledged().map(|s| s.seq).collect();
        assert_eq!(unacked, expected, "cut at {cut}");
        // New records follow the good ones.
        let mut store = opened.store;
        store.append(&samples[0]).unwrap();
        drop(store);
        assert_eq!(Store::open(&cut_path, 1 << 20).unwrap().records, whole + 1);
    }
}

#[test]
fn a_corrupt_record_ends_the_file_there() {
    let path = temp("corrupt");
    let mut store = Store::open(&path, 1 << 20).unwrap().store;
    for i in 0..3 {
        store.append(&sample(SampleKind::EnRoute, i)).unwrap();
    }
    drop(store);
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[SAMPLE_RECORD_LEN + 20] ^= 0x01;
    let c = parse(&bytes);
    assert_eq!(c.records.len(), 1);
    assert_eq!(c.torn_bytes, 2 * SAMPLE_RECORD_LEN as u64);
    // A CRC that holds over a body this boat does not read is skipped.
    let mut body = vec![9u8, 1, 2, 3];
    let mut odd = (body.len() as u16).to_le_bytes().to_vec();
    odd.extend_from_slice(&crc32(&body).to_le_bytes());
    odd.append(&mut body);
    let mut file = std::fs::read(&path).unwrap();
    file.splice(SAMPLE_RECORD_LEN..SAMPLE_RECORD_LEN, odd);
    let c = parse(&file);
    assert_eq!((c.records.len(), c.unreadable, c.torn_bytes), (3, 1, 0));
    assert!(matches!(c.records[2], Record::Sample(s) if s.seq == 2));
}

#[test]
fn what_the_shore_has_not_acknowledged_survives_a_reboot() {
    let path = temp("ack");
    let mut store = Store::open(&path, 1 << 20).unwrap().store;
    for i in 0..6 {
        store.append(&sample(SampleKind::Station, i)).unwrap();
        store.append(&sample(SampleKind::EnRoute, i)).unwrap();
    }
    // Every seq below 2, and 2 + 1 + {0, 2} = 3 and 5.
    let ack = Ack {
        epoch: 7,
        cumulative: 2,
        bitmap: 0b101,
    };
    assert_eq!(store.acknowledge(ack).unwrap(), 4);
    // The same ack again covers nothing and writes nothing.
    let before = store.bytes();
    assert_eq!(store.acknowledge(ack).unwrap(), 0);
    assert_eq!(store.bytes(), before);
    // Another epoch's ack covers nothing of this one.
    assert_eq!(
        store
            .acknowledge(Ack {
                epoch: 8,
                cumulative: 99,
                bitmap: !0
            })
            .unwrap(),
        0
    );
    drop(store);
    let store = Store::open(&path, 1 << 20).unwrap().store;
    let left: Vec<u32> = store.unacknowledged().map(|s| s.seq).collect();
    assert_eq!(left, vec![2, 4]);
    // En-route samples are never waiting on the radio; numbering goes on.
    assert_eq!(store.next_seq(7, SampleKind::Station), 6);
    assert_eq!(store.next_seq(7, SampleKind::EnRoute), 6);
    assert_eq!(store.next_seq(8, SampleKind::Station), 0);
}

#[test]
fn a_full_store_keeps_its_last_tenth_for_station_samples() {
    let path = temp("full");
    let limit = (10 * SAMPLE_RECORD_LEN) as u64;
    let mut store = Store::open(&path, limit).unwrap().store;
    let mut en_route = 0;
    while store.append(&sample(SampleKind::EnRoute, en_route)).is_ok() {
        en_route += 1;
    }
    assert_eq!(en_route, 9, "nine tenths");
    store.append(&sample(SampleKind::Station, 0)).unwrap();
    let e = store.append(&sample(SampleKind::Station, 1)).unwrap_err();
    assert!(
        matches!(
            e,
            StoreError::Full {
                what: "station sample",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("samples.store: full"), "{e}");
    assert_eq!(std::fs::metadata(&path).unwrap().len(), limit);
    // Nothing stored was lost to the refusals.
    assert_eq!(Store::open(&path, limit).unwrap().records, 10);
}

#[test]
fn acks_at_the_edges_of_the_numbers() {
    let top = Ack {
        epoch: 1,
        cumulative: u32::MAX,
        bitmap: !0,
    };
    assert!(top.covers(1, u32::MAX - 1));
    assert!(!top.covers(1, u32::MAX));
    let bits = Ack {
        epoch: 1,
        cumulative: 0,
        bitmap: 1 << 31,
    };
    assert!(bits.covers(1, 32));
    assert!(!bits.covers(1, 0) && !bits.covers(1, 31) && !bits.covers(1, 33));
}
