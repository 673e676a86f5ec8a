//! A UART LoRa modem (Ebyte E22 / RN2483 class in transparent mode):
//! frames COBS-framed over `embedded-io`, line noise and overruns counted
//! and skipped.

use protocol::MAX_FRAME_LEN;
use protocol::serial::{self, MAX_SERIAL_LEN};

use super::DutyCycle;
use crate::no_heap::ports::{self, ErrorKind, ErrorType, Radio};

/// What a UART modem link did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UartStats {
    pub sent: u32,
    /// Frames the duty-cycle governor held back.
    pub refused_duty_cycle: u32,
    pub write_errors: u32,
    pub received: u32,
    /// Delimited chunks that were not valid COBS.
    pub bad_framing: u32,
    /// Bytes dropped because no delimiter came within a frame's length.
    pub overflowed: u32,
    pub read_errors: u32,
}

/// Why a UART modem did not carry a frame: the serial line's own error
/// (`E`, embedded-io's), or the driver's reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UartError<E> {
    Io(E),
    /// The duty-cycle governor holds the frame back.
    DutyCycle,
    /// The frame does not fit one serial chunk.
    TooLong,
}

impl<E: embedded_io::Error> ports::Error for UartError<E> {
    fn kind(&self) -> ErrorKind {
        match self {
            UartError::Io(_) => ErrorKind::Link,
            UartError::DutyCycle => ErrorKind::DutyCycle,
            UartError::TooLong => ErrorKind::TooLong,
        }
    }
}

impl<E: core::fmt::Debug> core::fmt::Display for UartError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            UartError::Io(e) => write!(f, "serial line failed ({e:?})"),
            UartError::DutyCycle => f.write_str("the duty-cycle budget is spent"),
            UartError::TooLong => f.write_str("the frame does not fit a serial chunk"),
        }
    }
}

/// A LoRa modem on a serial line: each frame COBS-encoded and delimited by
/// `0x00` (`protocol::serial`), in both directions.
#[derive(Debug)]
pub struct UartModem<U> {
    uart: U,
    governor: DutyCycle,
    rx: heapless::Vec<u8, MAX_SERIAL_LEN>,
    /// Dropping bytes until the next delimiter (after an overflow).
    resync: bool,
    pub stats: UartStats,
}

impl<U> UartModem<U> {
    pub fn new(uart: U, governor: DutyCycle) -> UartModem<U> {
        UartModem {
            uart,
            governor,
            rx: heapless::Vec::new(),
            resync: false,
            stats: UartStats::default(),
        }
    }

    pub fn into_inner(self) -> U {
        self.uart
    }

    pub fn governor(&mut self) -> &mut DutyCycle {
        &mut self.governor
    }
}

impl<U: embedded_io::ErrorType> ErrorType for UartModem<U> {
    type Error = UartError<U::Error>;
}

impl<U> Radio for UartModem<U>
where
    U: embedded_io::Read + embedded_io::ReadReady + embedded_io::Write,
{
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), Self::Error> {
        if !self.governor.allow(now_ms, frame.len()) {
            self.stats.refused_duty_cycle += 1;
            return Err(UartError::DutyCycle);
        }
        let mut wire = [0u8; MAX_SERIAL_LEN];
        let Ok(n) = serial::encode(frame, &mut wire) else {
            self.stats.write_errors += 1;
            return Err(UartError::TooLong);
        };
        if let Err(e) = self
            .uart
            .write_all(&wire[..n])
            .and_then(|()| self.uart.flush())
        {
            self.stats.write_errors += 1;
            return Err(UartError::Io(e));
        }
        self.stats.sent += 1;
        Ok(())
    }

    fn receive(
        &mut self,
        _now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Self::Error> {
        loop {
            match self.uart.read_ready() {
                Ok(true) => {}
                Ok(false) => return Ok(None),
                Err(e) => {
                    self.stats.read_errors += 1;
                    return Err(UartError::Io(e));
                }
            }
            let mut byte = [0u8; 1];
            match self.uart.read(&mut byte) {
                Ok(1) => {}
                Ok(_) => return Ok(None),
                Err(e) => {
                    self.stats.read_errors += 1;
                    return Err(UartError::Io(e));
                }
            }
            if byte[0] != 0 {
                if self.resync {
                    self.stats.overflowed += 1;
                    continue;
                }
                if self.rx.push(byte[0]).is_err() {
                    self.stats.overflowed += self.rx.len() as u32 + 1;
                    self.rx.clear();
                    self.resync = true;
                }
                continue;
            }
            // A delimiter: one frame ends here.
            if self.resync {
                self.resync = false;
                continue;
            }
            if self.rx.is_empty() {
                continue;
            }
            let decoded = serial::decode(&self.rx, buf);
            self.rx.clear();
            match decoded {
                Ok(n) => {
                    self.stats.received += 1;
                    return Ok(Some(n));
                }
                // Line noise: counted, skipped; the link itself is fine.
                Err(_) => self.stats.bad_framing += 1,
            }
        }
    }
}
