//! The channel model's physics and impairments, one test each.

use firmware_sim::channel::{Channel, ChannelSpec, Impairment};
use protocol::Cell;

const STEP: u64 = 900_000;

fn channel(spec: &str, n: usize) -> Channel {
    Channel::new(ChannelSpec::parse(spec, 9).unwrap(), n, 1, 0, STEP)
}

#[test]
fn specs_parse_print_and_refuse_by_name() {
    let s = ChannelSpec::parse("loss:0.3+burst:0.1:0.3+range:4+partition:0,1:5-12+corrupt:0.01+dup:0.1+delay:500+attack:0.5", 9).unwrap();
    assert_eq!(s.impairments.len(), 8);
    assert_eq!(s.impairments[2], Impairment::Range(4));
    assert_eq!(ChannelSpec::parse(&s.to_string(), 9).unwrap(), s);
    assert!(ChannelSpec::parse("perfect", 9).unwrap().is_perfect());
    for (bad, word) in [
        ("loss:1.5", "a probability in [0, 1]"),
        ("loss:x", "a probability in [0, 1]"),
        ("teleport:1", "parts joined by +"),
        ("partition:0:5", "FROM-TO"),
    ] {
        let e = ChannelSpec::parse(&format!("dup:0.1+{bad}"), 9).unwrap_err();
        // The refused part is named, not the whole spec.
        assert_eq!((e.key, e.value.as_str()), ("--channel", bad));
        assert!(e.expected.contains(word), "{bad}: {e}");
    }
}

#[test]
fn a_frame_arrives_after_its_time_on_air_and_not_at_its_sender() {
    let mut c = channel("perfect", 3);
    c.transmit(0, 1_000, &[0u8; 16]);
    // 16 bytes at SF9/125 kHz/CR 4/5: 164.864 ms.
    assert!(c.receive(1, 1_164).is_none());
    assert_eq!(c.receive(1, 1_165).unwrap().len(), 16);
    assert_eq!(c.receive(2, 1_165).unwrap().len(), 16);
    assert!(c.receive(0, 10_000).is_none());
    assert!((c.stats.airtime_ms[0] - 164.864).abs() < 1e-6);
}

#[test]
fn overlapping_transmissions_collide_and_a_sender_queues_its_own() {
    let mut c = channel("perfect", 3);
    // Boats 0 and 1 at the same moment: both lost at boat 2, and each at
    // the other (half-duplex: it was transmitting).
    c.transmit(0, 0, &[1u8; 16]);
    c.transmit(1, 50, &[2u8; 16]);
    for to in 0..3 {
        assert!(c.receive(to, 1_000).is_none(), "boat {to}");
    }
    assert_eq!(c.stats.collided, 4);
    // One boat's two frames go out back to back: both arrive.
    c.transmit(0, 10_000, &[3u8; 24]);
    c.transmit(0, 10_000, &[4u8; 16]);
    assert_eq!(c.receive(1, 11_000).unwrap()[0], 3);
    assert_eq!(c.receive(1, 11_000).unwrap()[0], 4);
}

#[test]
fn range_and_partitions_cut_links() {
    let mut c = channel("range:3", 3);
    c.set_positions(&[Cell::new(1, 1), Cell::new(4, 4), Cell::new(5, 1)]);
    c.transmit(0, 0, &[9u8; 16]);
    assert!(c.receive(1, 1_000).is_some(), "3 cells apart: in range");
    assert!(c.receive(2, 1_000).is_none(), "4 cells apart: out of range");
    let mut p = channel("partition:0:1-2", 2);
    p.transmit(0, 0, &[9u8; 16]);
    assert!(p.receive(1, 1_000).is_some(), "step 0: together");
    p.transmit(0, STEP + 10, &[9u8; 16]);
    assert!(p.receive(1, STEP + 1_000).is_none(), "step 1: apart");
}

#[test]
fn impairments_are_seeded() {
    let run = || {
        let mut c = channel("loss:0.3+corrupt:0.2+dup:0.2+delay:300", 4);
        let mut heard = Vec::new();
        for k in 0..50u64 {
            c.transmit((k % 4) as usize, k * 3_000, &[k as u8; 16]);
            for to in 0..4 {
                while let Some(f) = c.receive(to, k * 3_000 + 2_500) {
                    heard.push((to, f));
                }
            }
        }
        (heard, c.stats.clone())
    };
    let (a, sa) = run();
    let (b, sb) = run();
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert!(
        sa.lost > 20 && sa.corrupted > 5 && sa.duplicated > 5,
        "{sa:?}"
    );
}
