//! Fuzz target: whatever the EZO circuits answer on the bus (any reply
//! bytes, any bus error), a reading never panics, never holds a value its
//! flag does not allow, and a parameter without a value has its fault.
#![no_main]

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};
use libfuzzer_sys::fuzz_target;
use onboard::no_heap::ports::WaterSensor;
use onboard::no_heap::water::ezo::{Circuit, Ezo};
use onboard::no_heap::water::{Parameter, Quality};

/// A bus whose every read returns the next bytes of the input and whose
/// every operation fails when the input's next byte says so.
struct FuzzBus<'a> {
    data: &'a [u8],
}

impl FuzzBus<'_> {
    fn next(&mut self) -> u8 {
        let (&b, rest) = self.data.split_first().unwrap_or((&0, &[]));
        self.data = rest;
        b
    }
}

impl ErrorType for FuzzBus<'_> {
    type Error = ErrorKind;
}

impl I2c for FuzzBus<'_> {
    fn transaction(
        &mut self,
        _address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), ErrorKind> {
        for op in operations {
            // One byte in 16 of this value: the operation NAKs.
            if self.next() == 0xA5 {
                return Err(ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address));
            }
            if let Operation::Read(buffer) = op {
                for b in buffer.iter_mut() {
                    *b = self.next();
                }
            }
        }
        Ok(())
    }
}

struct NoDelay;

impl embedded_hal::delay::DelayNs for NoDelay {
    fn delay_ns(&mut self, _ns: u32) {}
}

fuzz_target!(|data: &[u8]| {
    let mut ezo = Ezo::new(FuzzBus { data }, NoDelay);
    for p in Parameter::ALL {
        ezo = ezo.with(Circuit::new(p));
    }
    for round in 0..2 {
        if round == 1 {
            ezo.sleep();
        }
        let r = ezo.read();
        for (p, m) in r.iter() {
            match m.quality {
                Quality::Ok => {
                    let (low, high) = p.range();
                    assert!((low..=high).contains(&m.value));
                }
                Quality::OutOfRange => assert!(m.value.is_finite()),
                Quality::SensorError => {
                    assert!(m.value.is_nan());
                    assert!(ezo.fault(p).is_some());
                }
                Quality::NotFitted => unreachable!("every circuit is fitted"),
            }
        }
    }
});
