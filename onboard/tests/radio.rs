//! The UART LoRa modem link and the duty-cycle governor, on an in-memory
//! serial line (an `embedded-io` implementation of our own).

use std::collections::VecDeque;

use onboard::no_heap::ports::{Error as _, ErrorKind, Radio};
use onboard::no_heap::radio::{DutyCycle, UartError, UartModem};
use onboard::protocol::MAX_FRAME_LEN;
use onboard::protocol::lora::LoraParams;

/// One direction of a serial line: what is written can be read back.
#[derive(Default)]
struct Line {
    bytes: VecDeque<u8>,
    fail_writes: bool,
}

#[derive(Debug)]
struct LineError;

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the serial line failed")
    }
}

impl std::error::Error for LineError {}

impl embedded_io::Error for LineError {
    fn kind(&self) -> embedded_io::ErrorKind {
        embedded_io::ErrorKind::Other
    }
}

impl embedded_io::ErrorType for Line {
    type Error = LineError;
}

impl embedded_io::Read for Line {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, LineError> {
        let mut n = 0;
        while n < buf.len() {
            match self.bytes.pop_front() {
                Some(b) => {
                    buf[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        Ok(n)
    }
}

impl embedded_io::ReadReady for Line {
    fn read_ready(&mut self) -> Result<bool, LineError> {
        Ok(!self.bytes.is_empty())
    }
}

impl embedded_io::Write for Line {
    fn write(&mut self, buf: &[u8]) -> Result<usize, LineError> {
        if self.fail_writes {
            return Err(LineError);
        }
        self.bytes.extend(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> Result<(), LineError> {
        Ok(())
    }
}

fn modem() -> UartModem<Line> {
    UartModem::new(Line::default(), DutyCycle::eu868(LoraParams::eu868(9)))
}

#[test]
fn frames_cross_the_serial_line_intact_with_zeros_inside() {
    let mut tx = modem();
    let frames: [&[u8]; 3] = [
        &[0x18, 0x2a, 0x00, 0x01, 0x00],
        &[0xff; 51],
        &[1, 2, 3, 4, 5, 6, 7, 8],
    ];
    for f in frames {
        tx.transmit(0, f).unwrap();
    }
    assert_eq!(tx.stats.sent, 3);
    // The modem's far side hands the bytes to the other boat's UART.
    let mut rx = UartModem::new(tx.into_inner(), DutyCycle::eu868(LoraParams::eu868(9)));
    let mut buf = [0u8; MAX_FRAME_LEN];
    for f in frames {
        let n = rx.receive(0, &mut buf).unwrap().expect("a frame");
        assert_eq!(&buf[..n], f);
    }
    assert_eq!(rx.receive(0, &mut buf).unwrap(), None);
    assert_eq!(rx.stats.received, 3);
}

#[test]
fn line_noise_and_overlong_runs_are_dropped_and_the_next_frame_is_read() {
    let mut line = Line::default();
    // A chunk that is not valid COBS, then 300 bytes without a delimiter,
    // then a good frame.
    line.bytes.extend([0x05, 0x01, 0x00]);
    line.bytes.extend(std::iter::repeat_n(0x42, 300));
    line.bytes.push_back(0x00);
    let mut wire = [0u8; 80];
    let n = onboard::protocol::serial::encode(&[9, 8, 7], &mut wire).unwrap();
    line.bytes.extend(&wire[..n]);
    let mut rx = UartModem::new(line, DutyCycle::eu868(LoraParams::eu868(9)));
    let mut buf = [0u8; MAX_FRAME_LEN];
    let got = rx.receive(0, &mut buf).unwrap().expect("the good frame");
    assert_eq!(&buf[..got], &[9, 8, 7]);
    assert_eq!(rx.stats.bad_framing, 1);
    assert_eq!(rx.stats.overflowed, 300, "{:?}", rx.stats);
    assert_eq!(rx.stats.received, 1);
}

#[test]
fn a_failing_line_is_counted_not_fatal() {
    let mut m = UartModem::new(
        Line {
            fail_writes: true,
            ..Line::default()
        },
        DutyCycle::eu868(LoraParams::eu868(9)),
    );
    // The line's own error comes back, wrapped, as a link failure.
    let e = m.transmit(0, &[1, 2, 3]).unwrap_err();
    assert!(matches!(e, UartError::Io(_)), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Link);
    assert_eq!((m.stats.sent, m.stats.write_errors), (0, 1));
}

#[test]
fn the_governor_keeps_one_percent_in_any_hour() {
    // SF12: 16 bytes are 1.319 s on air; 36 s per hour allows 27 of them.
    let mut m = UartModem::new(Line::default(), DutyCycle::eu868(LoraParams::eu868(12)));
    let mut refused = 0;
    for k in 0..40u64 {
        if let Err(e) = m.transmit(k * 10_000, &[7u8; 16]) {
            assert_eq!(e.kind(), ErrorKind::DutyCycle);
            refused += 1;
        }
    }
    assert_eq!(refused, 13);
    assert_eq!(m.stats.sent, 27);
    assert_eq!(m.stats.refused_duty_cycle, 13);
    let used = m.governor().used_us(399_999);
    assert!(used <= 36_000_000, "{used}");
    // An hour after the first frame, budget comes back.
    m.transmit(3_600_000, &[7u8; 16]).unwrap();
    assert_eq!(m.stats.sent, 28);
}
