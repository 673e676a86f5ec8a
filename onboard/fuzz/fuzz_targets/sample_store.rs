//! Fuzz target: no store file may panic its reader; what it reads back
//! accounts for every byte (whole records, then the torn tail), and every
//! sample it accepts is one whose layout writes back to the same bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use onboard::boat::store::{Record, parse};
use onboard::no_heap::water::Quality;
use onboard::no_heap::water::sample::Sample;

fuzz_target!(|data: &[u8]| {
    let c = parse(data);
    assert_eq!(c.good_bytes + c.torn_bytes, data.len() as u64);
    for r in &c.records {
        if let Record::Sample(s) = r {
            let bytes = s.encode();
            let again = Sample::decode(&bytes).expect("a sample read back decodes");
            assert_eq!(again.encode(), bytes);
            for (p, m) in s.reading.iter() {
                match m.quality {
                    Quality::Ok => {
                        let (low, high) = p.range();
                        assert!((low..=high).contains(&m.value));
                    }
                    Quality::OutOfRange => assert!(m.value.is_finite()),
                    Quality::SensorError | Quality::NotFitted => assert!(m.value.is_nan()),
                }
            }
        }
    }
});
