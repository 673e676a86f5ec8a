//! Real radios behind the agent's [`Radio`] trait (issue 7, started): a
//! UART LoRa modem (Ebyte E22 / RN2483 class in transparent mode: frames
//! COBS-framed over `embedded-io`), and the duty-cycle governor every
//! transmission goes through, using the same time-on-air function as the
//! simulator (`protocol::lora`).

use protocol::MAX_FRAME_LEN;
use protocol::lora::LoraParams;
use protocol::serial::{self, MAX_SERIAL_LEN};

use crate::agent::Radio;

/// How many past transmissions the governor remembers (one hour of a
/// boat's frames at the default timing is under 20).
const HISTORY: usize = 64;

/// A sliding-window duty-cycle limit: at most `budget_us` of time on air
/// in any `window_ms`.
#[derive(Debug, Clone)]
pub struct DutyCycle {
    pub lora: LoraParams,
    pub window_ms: u64,
    pub budget_us: u64,
    sent: heapless::Deque<(u64, u64), HISTORY>,
}

impl DutyCycle {
    /// EU868 868.0–868.6 MHz: 1 % (36 s of transmission per hour).
    pub fn eu868(lora: LoraParams) -> DutyCycle {
        DutyCycle {
            lora,
            window_ms: 3_600_000,
            budget_us: 36_000_000,
            sent: heapless::Deque::new(),
        }
    }

    /// Time on air used in the window ending at `now_ms`.
    pub fn used_us(&mut self, now_ms: u64) -> u64 {
        while let Some(&(at, _)) = self.sent.front() {
            if at + self.window_ms <= now_ms {
                self.sent.pop_front();
            } else {
                break;
            }
        }
        self.sent.iter().map(|&(_, us)| us).sum()
    }

    /// Whether a `len`-byte frame may go out at `now_ms`; if so it is
    /// counted. A full history refuses (conservative).
    pub fn allow(&mut self, now_ms: u64, len: usize) -> bool {
        let air = self.lora.airtime(len).as_micros() as u64;
        if self.used_us(now_ms) + air > self.budget_us || self.sent.is_full() {
            return false;
        }
        // Not full: checked above.
        let _ = self.sent.push_back((now_ms, air));
        true
    }
}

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

impl<U> Radio for UartModem<U>
where
    U: embedded_io::Read + embedded_io::ReadReady + embedded_io::Write,
{
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) {
        if !self.governor.allow(now_ms, frame.len()) {
            self.stats.refused_duty_cycle += 1;
            return;
        }
        let mut wire = [0u8; MAX_SERIAL_LEN];
        let Ok(n) = serial::encode(frame, &mut wire) else {
            self.stats.write_errors += 1;
            return;
        };
        if self.uart.write_all(&wire[..n]).is_err() || self.uart.flush().is_err() {
            self.stats.write_errors += 1;
            return;
        }
        self.stats.sent += 1;
    }

    fn receive(&mut self, _now_ms: u64, buf: &mut [u8; MAX_FRAME_LEN]) -> Option<usize> {
        loop {
            match self.uart.read_ready() {
                Ok(true) => {}
                Ok(false) => return None,
                Err(_) => {
                    self.stats.read_errors += 1;
                    return None;
                }
            }
            let mut byte = [0u8; 1];
            match self.uart.read(&mut byte) {
                Ok(1) => {}
                Ok(_) => return None,
                Err(_) => {
                    self.stats.read_errors += 1;
                    return None;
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
                    return Some(n);
                }
                Err(_) => self.stats.bad_framing += 1,
            }
        }
    }
}
