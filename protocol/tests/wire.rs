//! The wire format against its contract: exact vectors, size bounds,
//! round trips, and every way a frame must be refused.

use proptest::prelude::*;
use protocol::frame::{
    self, LONG_FRAMES_PER_EPOCH, LONG_HEADER_LEN, SEQ_SEARCH_BLOCKS, SHORT_HEADER_LEN,
};
use protocol::{
    Cell, CellVisit, DIGEST_CELLS, Error, Farewell, FarewellReason, FleetKey, HISTORY_LEN, Health,
    Hello, MAX_FRAME_LEN, MIC_LEN, Message, Move, PROTOCOL_VERSION, RadioHealth, Receiver, Report,
    SeqForm, Trace, Transmitter, VisitDigest, vectors,
};

const FLEET: u8 = vectors::FLEET;

fn receiver() -> Receiver {
    Receiver::new(vectors::KEY, FLEET, 8)
}

fn sample_report(step: u8) -> Message {
    Message::Report(Report {
        step,
        cell: Cell { row: 3, col: 4 },
        battery: 30,
        trace: Trace {
            health: Health::Active,
            fallback: false,
            next: Move::S,
            history: [Move::N; HISTORY_LEN],
        },
        radio: RadioHealth::Ok,
    })
}

fn seal(tx: &mut Transmitter, message: &Message) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME_LEN];
    let n = tx.seal(message, &mut out).expect("seal");
    out[..n].to_vec()
}

/// A short-form frame of `len` bytes from boat 2 (the report vector's
/// envelope) with a payload of zeros and a MIC of zeros.
fn short_frame_of(len: usize) -> Vec<u8> {
    let mut f = vec![0u8; len];
    f[..SHORT_HEADER_LEN].copy_from_slice(&vectors::report().frame[..SHORT_HEADER_LEN]);
    f
}

/// A transmitter already past its long-form frames, so it sends short ones.
fn warmed_transmitter(sender: u8, epoch: u16, rx: &mut Receiver) -> Transmitter {
    let mut tx = Transmitter::new(vectors::KEY, FLEET, sender, epoch).unwrap();
    for step in 0..LONG_FRAMES_PER_EPOCH {
        let f = seal(&mut tx, &sample_report(step as u8));
        assert_eq!(f.len(), LONG_HEADER_LEN + 1 + Report::MAX_SIZE + MIC_LEN);
        rx.open(&f).expect("long frames open");
    }
    tx
}

mod vectors_are_exact {
    use super::*;

    #[test]
    fn each_vector_seals_to_its_bytes_and_opens_to_its_value() {
        for v in vectors::all() {
            let mut out = [0u8; MAX_FRAME_LEN];
            let n = frame::seal(&vectors::KEY, &v.header, &v.message, &mut out).unwrap();
            assert_eq!(&out[..n], v.frame, "vector {}", v.name);

            let mut rx = receiver();
            if v.header.form == SeqForm::Short {
                rx.prime(v.header.sender, v.header.seq - 3);
            }
            let opened = rx
                .open(v.frame)
                .unwrap_or_else(|e| panic!("{}: {e}", v.name));
            assert_eq!(opened.header, v.header, "vector {}", v.name);
            assert_eq!(opened.message, v.message, "vector {}", v.name);
        }
    }

    #[test]
    fn a_report_seals_to_17_bytes_on_air() {
        // 3 header bytes + 10 of postcard payload + 4 of MIC: the sealer's
        // length, not the pinned constant's.
        let v = vectors::report();
        let mut out = [0u8; MAX_FRAME_LEN];
        let len = frame::seal(&vectors::KEY, &v.header, &v.message, &mut out).unwrap();
        assert_eq!(len, 17);
        assert_eq!(v.message.encode(&mut [0u8; MAX_FRAME_LEN]).unwrap(), 10);
    }
}

mod sizes {
    use super::*;

    fn payload_len(m: &Message) -> usize {
        let mut buf = [0u8; 64];
        m.encode(&mut buf).unwrap()
    }

    fn frame_len(m: &Message, form: SeqForm) -> usize {
        let h = match form {
            SeqForm::Short => SHORT_HEADER_LEN,
            SeqForm::Long => LONG_HEADER_LEN,
        };
        h + payload_len(m) + MIC_LEN
    }

    fn worst_trace() -> Trace {
        Trace {
            health: Health::Dead,
            fallback: true,
            next: Move::Stay,
            history: [Move::Stay; HISTORY_LEN],
        }
    }

    /// 14×10 map (rows 0..14, cols 0..10) and the 58×38 one: a Report is
    /// fixed-size, so its frame is 17 bytes on both.
    #[test]
    fn report_is_17_bytes_on_air_for_14x10_and_58x38() {
        for (rows, cols) in [(14u8, 10u8), (58, 38)] {
            for row in 0..rows {
                for col in 0..cols {
                    let m = Message::Report(Report {
                        step: 255,
                        cell: Cell { row, col },
                        battery: 255,
                        trace: worst_trace(),
                        radio: RadioHealth::Failing,
                    });
                    assert_eq!(payload_len(&m), 1 + Report::MAX_SIZE);
                    assert_eq!(frame_len(&m, SeqForm::Short), 17);
                }
            }
        }
    }

    #[test]
    fn max_size_is_the_worst_case_encoding_of_each_type() {
        let report = Message::Report(Report {
            step: 255,
            cell: Cell { row: 255, col: 255 },
            battery: 255,
            trace: worst_trace(),
            radio: RadioHealth::Failing,
        });
        let farewell = Message::Farewell(Farewell {
            step: 255,
            cell: Cell { row: 255, col: 255 },
            reason: FarewellReason::Fault,
        });
        let hello = Message::Hello(Hello {
            protocol_version: 15,
            fleet_id: 255,
            boot_epoch: u16::MAX,
            model_fingerprint: [0xff; 4],
            map_fingerprint: [0xff; 4],
        });
        let mut cells = heapless::Vec::new();
        for _ in 0..DIGEST_CELLS {
            cells
                .push(CellVisit {
                    age: 255,
                    visits: 255,
                })
                .unwrap();
        }
        let digest = Message::VisitDigest(VisitDigest {
            step: 255,
            first_water_cell: u16::MAX,
            cells,
        });
        assert_eq!(payload_len(&report), 1 + Report::MAX_SIZE);
        assert_eq!(payload_len(&farewell), 1 + Farewell::MAX_SIZE);
        assert_eq!(payload_len(&hello), 1 + Hello::MAX_SIZE);
        assert_eq!(payload_len(&digest), 1 + VisitDigest::MAX_SIZE);
        assert_eq!(Message::MAX_SIZE, 1 + VisitDigest::MAX_SIZE);
        for m in [&report, &farewell, &hello, &digest] {
            assert_eq!(payload_len(m), m.max_size());
            assert!(
                frame_len(m, SeqForm::Long) <= MAX_FRAME_LEN,
                "{m:?} is {} bytes in long form",
                frame_len(m, SeqForm::Long)
            );
        }
    }
}

fn arb_move() -> impl Strategy<Value = Move> {
    (0u8..9).prop_map(|c| Move::from_code(c).unwrap())
}

fn arb_trace() -> impl Strategy<Value = Trace> {
    (
        prop_oneof![
            Just(Health::Active),
            Just(Health::LowBattery),
            Just(Health::Dying),
            Just(Health::Dead)
        ],
        any::<bool>(),
        arb_move(),
        proptest::array::uniform8(arb_move()),
    )
        .prop_map(|(health, fallback, next, history)| Trace {
            health,
            fallback,
            next,
            history,
        })
}

fn arb_cell() -> impl Strategy<Value = Cell> {
    (any::<u8>(), any::<u8>()).prop_map(|(row, col)| Cell { row, col })
}

fn arb_message() -> impl Strategy<Value = Message> {
    prop_oneof![
        (
            any::<u8>(),
            arb_cell(),
            any::<u8>(),
            arb_trace(),
            prop_oneof![
                Just(RadioHealth::Ok),
                Just(RadioHealth::Degraded),
                Just(RadioHealth::Failing)
            ]
        )
            .prop_map(|(step, cell, battery, trace, radio)| {
                Message::Report(Report {
                    step,
                    cell,
                    battery,
                    trace,
                    radio,
                })
            }),
        (
            any::<u8>(),
            arb_cell(),
            prop_oneof![
                Just(FarewellReason::BatteryEmpty),
                Just(FarewellReason::Shutdown),
                Just(FarewellReason::Fault)
            ]
        )
            .prop_map(|(step, cell, reason)| Message::Farewell(Farewell {
                step,
                cell,
                reason
            })),
        (
            any::<u8>(),
            any::<u16>(),
            any::<[u8; 4]>(),
            any::<[u8; 4]>()
        )
            .prop_map(
                |(fleet_id, boot_epoch, model_fingerprint, map_fingerprint)| {
                    Message::Hello(Hello {
                        protocol_version: PROTOCOL_VERSION,
                        fleet_id,
                        boot_epoch,
                        model_fingerprint,
                        map_fingerprint,
                    })
                }
            ),
        (
            any::<u8>(),
            any::<u16>(),
            proptest::collection::vec((any::<u8>(), any::<u8>()), 1..=DIGEST_CELLS)
        )
            .prop_map(|(step, first_water_cell, entries)| {
                let mut cells = heapless::Vec::new();
                for (age, visits) in entries {
                    cells.push(CellVisit { age, visits }).unwrap();
                }
                Message::VisitDigest(VisitDigest {
                    step,
                    first_water_cell,
                    cells,
                })
            }),
    ]
}

proptest! {
    #[test]
    fn trace_pack_round_trips(trace in arb_trace()) {
        prop_assert_eq!(Trace::unpack(trace.pack()), Some(trace));
    }

    #[test]
    fn every_message_round_trips_through_postcard_and_json(m in arb_message()) {
        let mut buf = [0u8; 64];
        let n = m.encode(&mut buf).unwrap();
        prop_assert!(n <= m.max_size());
        prop_assert_eq!(Message::decode(&buf[..n]).unwrap(), m.clone());
        let json = serde_json::to_string(&m).unwrap();
        prop_assert_eq!(serde_json::from_str::<Message>(&json).unwrap(), m);
    }

    #[test]
    fn every_message_round_trips_through_a_frame(m in arb_message(), sender in 0u8..8, epoch in any::<u16>()) {
        let m = match m {
            Message::Hello(h) => Message::Hello(Hello { boot_epoch: epoch, fleet_id: FLEET, ..h }),
            other => other,
        };
        let mut tx = Transmitter::new(vectors::KEY, FLEET, sender, epoch).unwrap();
        let mut rx = receiver();
        let f = seal(&mut tx, &m);
        prop_assert!(f.len() <= MAX_FRAME_LEN);
        let opened = rx.open(&f).unwrap();
        prop_assert_eq!(opened.message, m);
        prop_assert_eq!(opened.header.sender, sender);
        prop_assert_eq!(opened.header.epoch(), epoch);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..80), primed in any::<bool>()) {
        let mut rx = receiver();
        if primed {
            for s in 0..8 { rx.prime(s, 0x0001_0100); }
        }
        let _ = rx.open(&bytes);
        let _ = Message::decode(&bytes);
        let mut out = [0u8; 64];
        let _ = protocol::serial::decode(&bytes, &mut out);
    }

    #[test]
    fn truncating_a_frame_is_always_refused(m in arb_message(), cut in 1usize..51) {
        let m = match m {
            Message::Hello(h) => Message::Hello(Hello { boot_epoch: 0, ..h }),
            other => other,
        };
        let mut tx = Transmitter::new(vectors::KEY, FLEET, 1, 0).unwrap();
        let f = seal(&mut tx, &m);
        let cut = cut.min(f.len());
        let mut rx = receiver();
        prop_assert!(rx.open(&f[..f.len() - cut]).is_err());
    }
}

mod rejections {
    use super::*;

    #[test]
    fn forged_mic_is_refused() {
        let mut rx = receiver();
        let mut forger = Transmitter::new(FleetKey([0x55; 16]), FLEET, 0, 1).unwrap();
        let f = seal(&mut forger, &sample_report(1));
        assert_eq!(rx.open(&f), Err(Error::DecodeBadMic));
        assert!(rx.window(0).is_none(), "a refused frame changes nothing");
    }

    #[test]
    fn wrong_fleet_is_refused() {
        let mut other = Transmitter::new(vectors::KEY, FLEET + 1, 0, 1).unwrap();
        let f = seal(&mut other, &sample_report(1));
        assert_eq!(receiver().open(&f), Err(Error::DecodeWrongFleet(FLEET + 1)));
    }

    #[test]
    fn wrong_version_is_refused() {
        let mut f = vectors::hello().frame.to_vec();
        f[0] = (f[0] & 0x0f) | ((PROTOCOL_VERSION + 1) << 4);
        assert_eq!(
            receiver().open(&f),
            Err(Error::DecodeWrongVersion(PROTOCOL_VERSION + 1))
        );
    }

    #[test]
    fn sender_outside_the_fleet_is_refused() {
        let mut rx = Receiver::new(vectors::KEY, FLEET, 3);
        let mut tx = Transmitter::new(vectors::KEY, FLEET, 5, 1).unwrap();
        assert_eq!(
            rx.open(&seal(&mut tx, &sample_report(0))),
            Err(Error::DecodeUnknownSender(5))
        );
        assert_eq!(
            Transmitter::new(vectors::KEY, FLEET, 8, 1).unwrap_err(),
            Error::EncodeInvalidSender(8)
        );
    }

    #[test]
    fn duplicate_and_replay_are_refused() {
        let mut rx = receiver();
        let mut tx = warmed_transmitter(2, 1, &mut rx);
        let f = seal(&mut tx, &sample_report(9));
        assert!(rx.open(&f).is_ok());
        assert_eq!(rx.open(&f), Err(Error::DecodeReplayed));
        // Much later, the same frame is outside the window.
        for step in 0..100u8 {
            rx.open(&seal(&mut tx, &sample_report(step))).unwrap();
        }
        let replayed = rx.open(&f);
        assert!(
            matches!(replayed, Err(Error::DecodeStale | Error::DecodeBadMic)),
            "{replayed:?}"
        );
    }

    #[test]
    fn truncated_and_oversized_frames_are_refused() {
        let f = vectors::report().frame;
        let mut rx = receiver();
        rx.prime(2, vectors::report().header.seq);
        assert_eq!(rx.open(&f[..7]), Err(Error::DecodeTruncated));
        assert_eq!(rx.open(&[]), Err(Error::DecodeTruncated));
        assert_eq!(rx.open(&f[..15]), Err(Error::DecodeBadMic));
        let long = [0x10u8; MAX_FRAME_LEN + 1];
        assert_eq!(rx.open(&long), Err(Error::DecodeTooLong));
        // The edges: 3 header + 1 payload + 4 MIC = 8 bytes and 51 bytes
        // are long enough, so it is the MIC that refuses them.
        let shortest = SHORT_HEADER_LEN + 1 + MIC_LEN;
        assert_eq!(shortest, 8);
        assert_eq!(rx.open(&short_frame_of(shortest)), Err(Error::DecodeBadMic));
        assert_eq!(
            rx.open(&short_frame_of(MAX_FRAME_LEN)),
            Err(Error::DecodeBadMic)
        );
        assert_eq!(
            rx.open(&short_frame_of(MAX_FRAME_LEN + 1)),
            Err(Error::DecodeTooLong)
        );
        // A long-form header needs 11 bytes before the MIC can even be read.
        assert_eq!(
            rx.open(&vectors::hello().frame[..10]),
            Err(Error::DecodeTruncated)
        );
    }

    #[test]
    fn every_single_bit_flip_of_every_vector_is_refused() {
        for v in vectors::all() {
            for bit in 0..v.frame.len() * 8 {
                let mut f = v.frame.to_vec();
                f[bit / 8] ^= 1 << (bit % 8);
                let mut rx = receiver();
                rx.prime(v.header.sender, v.header.seq);
                let r = rx.open(&f);
                assert!(r.is_err(), "{} bit {bit} accepted: {r:?}", v.name);
            }
        }
    }

    #[test]
    fn short_frame_from_an_unknown_sender_waits_for_context() {
        assert_eq!(
            receiver().open(vectors::report().frame),
            Err(Error::DecodeNoSequenceContext)
        );
    }

    #[test]
    fn hello_whose_epoch_disagrees_with_its_sequence_is_refused() {
        let v = vectors::hello();
        let Message::Hello(h) = v.message else {
            unreachable!()
        };
        let lying = Message::Hello(Hello { boot_epoch: 7, ..h });
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = frame::seal(&vectors::KEY, &v.header, &lying, &mut out).unwrap();
        assert_eq!(receiver().open(&out[..n]), Err(Error::DecodeEpochMismatch));
    }

    #[test]
    fn trailing_bytes_after_an_authentic_payload_are_refused() {
        // An authentic MIC over a payload with one byte too many.
        let mut payload = [0u8; 64];
        let n = sample_report(3).encode(&mut payload).unwrap();
        assert_eq!(
            Message::decode(&payload[..n + 1]),
            Err(Error::DecodeTrailingBytes)
        );
        assert_eq!(
            Message::decode(&payload[..n - 1]),
            Err(Error::DecodeMalformedPayload)
        );
        // A radio health past Failing (the body's last byte).
        let mut unknown_radio = payload;
        assert_eq!(unknown_radio[n - 1], RadioHealth::Ok as u8);
        unknown_radio[n - 1] = 3;
        assert_eq!(
            Message::decode(&unknown_radio[..n]),
            Err(Error::DecodeMalformedPayload)
        );
        // A base-9 move word no trace packs to.
        payload[5..9].copy_from_slice(&0x1fff_ffffu32.to_le_bytes());
        assert_eq!(
            Message::decode(&payload[..n]),
            Err(Error::DecodeMalformedPayload)
        );
    }

    #[test]
    fn empty_digest_is_not_sent() {
        let mut tx = Transmitter::new(vectors::KEY, FLEET, 0, 0).unwrap();
        let empty = Message::VisitDigest(VisitDigest {
            step: 0,
            first_water_cell: 0,
            cells: heapless::Vec::new(),
        });
        let mut out = [0u8; MAX_FRAME_LEN];
        assert_eq!(tx.seal(&empty, &mut out), Err(Error::EncodeInvalidField));
        assert_eq!(
            tx.next_seq(),
            Some(0),
            "a refused frame does not use a sequence number"
        );
    }

    #[test]
    fn small_output_buffer_is_an_error() {
        let mut tx = Transmitter::new(vectors::KEY, FLEET, 0, 0).unwrap();
        let mut out = [0u8; 10];
        assert_eq!(
            tx.seal(&sample_report(0), &mut out),
            Err(Error::EncodeBufferTooSmall)
        );
    }
}

mod sequence_and_epoch {
    use super::*;

    #[test]
    fn reordered_frames_in_the_window_are_accepted_once_each() {
        let mut rx = receiver();
        let mut tx = warmed_transmitter(4, 1, &mut rx);
        let frames: Vec<Vec<u8>> = (0..10).map(|s| seal(&mut tx, &sample_report(s))).collect();
        for i in [3usize, 1, 0, 2, 9, 5, 4, 8, 6, 7] {
            assert!(rx.open(&frames[i]).is_ok(), "frame {i}");
        }
        for f in &frames {
            assert_eq!(rx.open(f), Err(Error::DecodeReplayed));
        }
    }

    #[test]
    fn a_long_silence_is_bridged_by_the_sequence_search() {
        let mut rx = receiver();
        let mut tx = warmed_transmitter(1, 3, &mut rx);
        let gap = 256 * SEQ_SEARCH_BLOCKS as usize;
        for s in 0..gap {
            let _ = seal(&mut tx, &sample_report(s as u8)); // never heard
        }
        let f = seal(&mut tx, &sample_report(0));
        let opened = rx.open(&f).expect("gap is bridged");
        assert_eq!(
            opened.header.seq,
            (3 << 16) | (u32::from(LONG_FRAMES_PER_EPOCH) + gap as u32)
        );
    }

    #[test]
    fn beyond_the_search_a_hello_resynchronises() {
        let mut rx = receiver();
        let mut tx = warmed_transmitter(1, 3, &mut rx);
        for s in 0..(256 * (SEQ_SEARCH_BLOCKS as usize + 2)) {
            let _ = seal(&mut tx, &sample_report(s as u8));
        }
        assert_eq!(
            rx.open(&seal(&mut tx, &sample_report(0))),
            Err(Error::DecodeBadMic)
        );
        let hello = Message::Hello(Hello {
            protocol_version: PROTOCOL_VERSION,
            fleet_id: FLEET,
            boot_epoch: 3,
            model_fingerprint: [0; 4],
            map_fingerprint: [0; 4],
        });
        rx.open(&seal(&mut tx, &hello))
            .expect("hello carries the full sequence");
        rx.open(&seal(&mut tx, &sample_report(1)))
            .expect("short frames follow again");
    }

    /// A boat reboots with its next persisted epoch: its new frames are
    /// accepted, every frame of its previous life stays refused.
    #[test]
    fn reboot_with_a_new_epoch_rejoins_and_old_frames_stay_refused() {
        let mut rx = receiver();
        let mut old_life = Transmitter::new(vectors::KEY, FLEET, 2, 7).unwrap();
        let old_frames: Vec<Vec<u8>> = (0..20)
            .map(|s| seal(&mut old_life, &sample_report(s)))
            .collect();
        for f in &old_frames[..10] {
            rx.open(f).unwrap();
        }
        // Reboot: epoch 8. Its first frames are long, so no Hello is needed.
        let mut new_life = Transmitter::new(vectors::KEY, FLEET, 2, 8).unwrap();
        let first = seal(&mut new_life, &sample_report(0));
        assert_eq!(rx.open(&first).unwrap().header.epoch(), 8);
        for f in &old_frames {
            let r = rx.open(f);
            assert!(
                matches!(r, Err(Error::DecodeStale | Error::DecodeBadMic)),
                "{r:?}"
            );
        }
        for s in 1..10 {
            rx.open(&seal(&mut new_life, &sample_report(s))).unwrap();
        }
    }

    /// The 16-bit frame counter ends; the boat must move to a new epoch and
    /// the receiver follows without a gap.
    #[test]
    fn counter_wraparound_moves_to_the_next_epoch() {
        let mut rx = receiver();
        let mut tx = Transmitter::new(vectors::KEY, FLEET, 6, 41).unwrap();
        let mut out = [0u8; MAX_FRAME_LEN];
        for i in 0..=u16::MAX as u32 {
            let n = tx.seal(&sample_report(i as u8), &mut out).unwrap();
            assert_eq!(rx.open(&out[..n]).unwrap().header.seq, (41 << 16) | i);
        }
        assert_eq!(
            tx.seal(&sample_report(0), &mut out),
            Err(Error::EncodeEpochExhausted)
        );
        assert_eq!(tx.begin_epoch(41), Err(Error::EncodeInvalidField));
        tx.begin_epoch(42).unwrap();
        let n = tx.seal(&sample_report(0), &mut out).unwrap();
        let opened = rx.open(&out[..n]).unwrap();
        assert_eq!(opened.header.seq, 42 << 16);
    }
}

mod serial_framing {
    use super::*;

    #[test]
    fn every_vector_survives_cobs_framing() {
        for v in vectors::all() {
            let mut wire = [0u8; protocol::serial::MAX_SERIAL_LEN];
            let n = protocol::serial::encode(v.frame, &mut wire).unwrap();
            assert_eq!(wire[n - 1], 0);
            assert!(!wire[..n - 1].contains(&0));
            let mut back = [0u8; MAX_FRAME_LEN];
            let m = protocol::serial::decode(&wire[..n], &mut back).unwrap();
            assert_eq!(&back[..m], v.frame);
        }
    }
}

mod moves {
    use super::*;

    #[test]
    fn actions_are_the_first_eight_codes_clockwise_from_north() {
        for (i, m) in Move::ACTIONS.iter().enumerate() {
            assert_eq!(usize::from(m.code()), i);
        }
        let names: Vec<String> = Move::ACTIONS.iter().map(|m| format!("{m:?}")).collect();
        assert_eq!(names.join(","), Move::ACTION_ORDER);
        // Clockwise: each delta is the previous one turned by 45 degrees.
        let angle = |m: Move| {
            let (dr, dc) = m.delta();
            (f64::from(dc))
                .atan2(f64::from(-dr))
                .to_degrees()
                .rem_euclid(360.0)
        };
        for (i, m) in Move::ACTIONS.iter().enumerate() {
            assert!((angle(*m) - 45.0 * i as f64).abs() < 1e-9, "{m:?}");
            assert_eq!(m.is_diagonal(), i % 2 == 1);
        }
    }

    #[test]
    fn between_inverts_moved() {
        let c = Cell::new(5, 5);
        for m in Move::ALL {
            assert_eq!(Move::between(c, c.moved(m).unwrap()), Some(m));
        }
        assert_eq!(Move::between(c, Cell::new(7, 5)), None);
        assert_eq!(Cell::new(0, 3).moved(Move::N), None);
    }
}

mod frame_view {
    use super::*;
    use protocol::FrameView;

    #[test]
    fn the_view_reads_each_vectors_envelope_in_place() {
        for v in vectors::all() {
            let view = FrameView::new_checked(v.frame).unwrap();
            assert_eq!(view.version(), v.header.version, "{}", v.name);
            assert_eq!(view.fleet(), v.header.fleet, "{}", v.name);
            assert_eq!(view.sender(), v.header.sender, "{}", v.name);
            assert_eq!(view.form(), v.header.form, "{}", v.name);
            assert_eq!(view.header_len(), v.header.len(), "{}", v.name);
            let low = match v.header.form {
                SeqForm::Short => v.header.seq & 0xff,
                SeqForm::Long => v.header.seq,
            };
            assert_eq!(view.seq_bits(), low, "{}", v.name);
            assert_eq!(view.header(v.header.seq), v.header, "{}", v.name);
            assert_eq!(
                view.header_len() + view.payload().len() + view.mic().len(),
                v.frame.len()
            );
        }
    }

    #[test]
    fn emitting_a_header_writes_the_vectors_bytes() {
        for v in vectors::all() {
            let mut buf = [0u8; MAX_FRAME_LEN];
            FrameView::new_unchecked(&mut buf[..]).emit_header(&v.header);
            assert_eq!(
                &buf[..v.header.len()],
                &v.frame[..v.header.len()],
                "{}",
                v.name
            );
        }
    }

    #[test]
    fn a_checked_view_takes_exactly_what_its_accessors_can_read() {
        assert_eq!(FrameView::new_checked(&[][..]), Err(Error::DecodeTruncated));
        let short = SHORT_HEADER_LEN + 1 + MIC_LEN;
        assert!(FrameView::new_checked(&short_frame_of(short)[..]).is_ok());
        assert_eq!(
            FrameView::new_checked(&short_frame_of(short - 1)[..]),
            Err(Error::DecodeTruncated)
        );
        assert!(FrameView::new_checked(&short_frame_of(MAX_FRAME_LEN)[..]).is_ok());
        let hello = vectors::hello().frame;
        // A long-form header (6 bytes) with one payload byte and the MIC;
        // one byte less and the header is announced, not there.
        let long = LONG_HEADER_LEN + 1 + MIC_LEN;
        assert_eq!(long, 11);
        assert!(FrameView::new_checked(&hello[..long]).is_ok());
        assert_eq!(
            FrameView::new_checked(&hello[..LONG_HEADER_LEN + MIC_LEN]),
            Err(Error::DecodeTruncated)
        );
        assert_eq!(
            FrameView::new_checked(&[0x10u8; MAX_FRAME_LEN + 1][..]),
            Err(Error::DecodeTooLong)
        );
    }
}

/// The edges of the field checks: the last value taken and the first
/// refused, so that a check one off in either direction fails (the length
/// edges are with the truncation and view tests).
mod edges {
    use super::*;
    use protocol::FrameView;

    /// The long form carries all 32 sequence bits big-endian: epoch 0x1234,
    /// counter 0x0056 is 12 34 00 56 on air (bytes 2..6), read back whole.
    #[test]
    fn the_long_form_carries_the_epoch_in_its_first_two_sequence_bytes() {
        let header = protocol::frame::Header {
            version: PROTOCOL_VERSION,
            fleet: FLEET,
            sender: 3,
            seq: 0x1234_0056,
            form: SeqForm::Long,
        };
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = frame::seal(&vectors::KEY, &header, &sample_report(1), &mut out).unwrap();
        assert_eq!(&out[2..6], &[0x12, 0x34, 0x00, 0x56]);
        let view = FrameView::new_checked(&out[..n]).unwrap();
        assert_eq!(view.seq_bits(), 0x1234_0056);
        let mut rx = receiver();
        assert_eq!(rx.open(&out[..n]).unwrap().header, header);
        let window = rx.window(3).expect("the accepted frame opened a window");
        assert_eq!(window.top(), 0x1234_0056);
    }

    /// The version is four bits: 15 fits, 16 does not.
    #[test]
    fn seal_takes_every_four_bit_version_and_no_more() {
        let mut header = vectors::report().header;
        let mut out = [0u8; MAX_FRAME_LEN];
        header.version = 0x0f;
        let n = frame::seal(&vectors::KEY, &header, &sample_report(1), &mut out).unwrap();
        assert_eq!(out[0] >> 4, 0x0f);
        assert_eq!(n, SHORT_HEADER_LEN + Report::MAX_SIZE + 1 + MIC_LEN);
        header.version = 0x10;
        assert_eq!(
            frame::seal(&vectors::KEY, &header, &sample_report(1), &mut out),
            Err(Error::EncodeInvalidField)
        );
    }

    #[test]
    fn the_first_frames_of_an_epoch_and_every_hello_go_long() {
        let report = sample_report(1);
        let last_long = u32::from(LONG_FRAMES_PER_EPOCH) - 1;
        assert_eq!(frame::default_form(&report, 0x7_0000), SeqForm::Long);
        assert_eq!(
            frame::default_form(&report, 0x7_0000 | last_long),
            SeqForm::Long
        );
        assert_eq!(
            frame::default_form(&report, 0x7_0000 | (last_long + 1)),
            SeqForm::Short
        );
        assert_eq!(
            frame::default_form(&vectors::hello().message, 0x7_0100),
            SeqForm::Long
        );
    }

    #[test]
    fn a_transmitter_reports_the_identity_it_was_made_with() {
        let tx = Transmitter::new(vectors::KEY, 0x51, 6, 0x0203).unwrap();
        assert_eq!((tx.fleet(), tx.sender(), tx.epoch()), (0x51, 6, 0x0203));
        assert_eq!(tx.next_seq(), Some(0x0203_0000));
        assert!(!vectors::report().header.is_empty());
    }
}

mod numbers {
    use super::*;
    use protocol::nearest_step;

    #[test]
    fn codes_past_the_nine_moves_are_no_move() {
        assert_eq!(Move::from_code(8), Some(Move::Stay));
        for code in [9u8, 10, 0x7f, u8::MAX] {
            assert_eq!(Move::from_code(code), None, "code {code}");
        }
    }

    /// Serial-number arithmetic over 8 bits (RFC 1982): the step whose low
    /// byte is `low` nearest to the receiver's step, up to 127 ahead and 128
    /// behind. Worked by hand around step 1000 (0x3E8, low byte 0xE8).
    #[test]
    fn a_step_is_rebuilt_from_its_low_byte_nearest_to_ours() {
        assert_eq!(nearest_step(0xE8, 1000), Some(1000));
        assert_eq!(nearest_step(0xE9, 1000), Some(1001));
        assert_eq!(nearest_step(0xE7, 1000), Some(999));
        // Across the byte's wrap: 0x02 just after 0x3FF is 0x402.
        assert_eq!(nearest_step(0x02, 0x3FF), Some(0x402));
        assert_eq!(nearest_step(0xFE, 0x401), Some(0x3FE));
        // 127 ahead is ahead; 128 away counts as behind.
        assert_eq!(nearest_step(0xE8u8.wrapping_add(127), 1000), Some(1127));
        assert_eq!(nearest_step(0xE8u8.wrapping_add(128), 1000), Some(872));
        // Near the start of a mission, nothing before step 0.
        assert_eq!(nearest_step(200, 10), None);
        assert_eq!(nearest_step(0, 0), Some(0));
    }
}

mod messages {
    use super::*;

    /// Every refusal reads as one line naming its phase; no two alike.
    #[test]
    fn every_error_reads_as_one_line_naming_its_phase() {
        let all = [
            Error::EncodeBufferTooSmall,
            Error::EncodeTooLong,
            Error::EncodeEpochExhausted,
            Error::EncodeInvalidSender(9),
            Error::EncodeInvalidField,
            Error::DecodeTruncated,
            Error::DecodeTooLong,
            Error::DecodeWrongVersion(3),
            Error::DecodeWrongFleet(7),
            Error::DecodeUnknownSender(5),
            Error::DecodeNoSequenceContext,
            Error::DecodeBadMic,
            Error::DecodeReplayed,
            Error::DecodeStale,
            Error::DecodeMalformedPayload,
            Error::DecodeTrailingBytes,
            Error::DecodeEpochMismatch,
            Error::CobsInvalid,
            Error::CobsBufferTooSmall,
        ];
        let mut seen = std::collections::BTreeSet::new();
        for e in all {
            let text = e.to_string();
            let phase = match format!("{e:?}") {
                d if d.starts_with("Encode") => "encode: ",
                d if d.starts_with("Decode") => "decode: ",
                _ => "cobs: ",
            };
            assert!(text.starts_with(phase), "{e:?}: {text:?}");
            assert!(
                text.len() > phase.len() + 8 && !text.contains('\n'),
                "{e:?}: {text:?}"
            );
            assert!(
                seen.insert(text.clone()),
                "{e:?} reads like another: {text:?}"
            );
        }
        assert_eq!(
            Error::DecodeTooLong.to_string(),
            "decode: frame longer than the 51-byte limit"
        );
        assert!(Error::DecodeWrongFleet(7).to_string().contains("id 7"));
    }

    #[test]
    fn a_fleet_key_never_prints_its_bytes() {
        let key = FleetKey([0xab; 16]);
        assert_eq!(format!("{key:?}"), "FleetKey(..)");
        assert_eq!(format!("{:?}", Some(key)), "Some(FleetKey(..))");
    }
}
