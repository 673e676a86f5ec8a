//! Real radios behind the agent's [`Radio`] trait: a UART LoRa modem
//! (Ebyte E22 / RN2483 class in transparent mode: frames COBS-framed over
//! `embedded-io`), an SX126x on SPI ([`sx126x`], embedded-hal 1.0), their
//! settings ([`RadioSettings`]), and the duty-cycle governor every
//! transmission goes through, using the same time-on-air function as the
//! simulator (`protocol::lora`).

pub mod sx126x;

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
        DutyCycle::hourly(lora, 36_000_000)
    }

    /// At most `budget_us` on air in any hour.
    pub fn hourly(lora: LoraParams, budget_us: u64) -> DutyCycle {
        DutyCycle {
            lora,
            window_ms: 3_600_000,
            budget_us,
            sent: heapless::Deque::new(),
        }
    }

    /// The governor for a radio's settings.
    pub fn for_settings(s: &RadioSettings) -> DutyCycle {
        DutyCycle::hourly(s.lora, s.duty_budget_us_per_hour)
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

/// What a real radio is set to (`[radio]` of `boat.toml`), validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadioSettings {
    pub frequency_hz: u32,
    pub lora: LoraParams,
    pub power_dbm: i8,
    /// TCXO supply on DIO3, millivolts (one of the SX126x's steps).
    pub tcxo_mv: Option<u16>,
    /// Time on air allowed per hour (the regional duty cycle).
    pub duty_budget_us_per_hour: u64,
}

/// The SX126x's DIO3 TCXO voltages, millivolts, by register code.
pub const TCXO_MV: [u16; 8] = [1600, 1700, 1800, 2200, 2400, 2700, 3000, 3300];

/// The SX126x's LoRa bandwidths, Hz, with their register codes.
pub const BANDWIDTHS: [(u32, u8); 10] = [
    (7_810, 0x00),
    (10_420, 0x08),
    (15_630, 0x01),
    (20_830, 0x09),
    (31_250, 0x02),
    (41_670, 0x0A),
    (62_500, 0x03),
    (125_000, 0x04),
    (250_000, 0x05),
    (500_000, 0x06),
];

impl RadioSettings {
    /// Checks each setting against what an SX1262 (and the regulations'
    /// sub-GHz bands) allow; the error is `key: why`.
    pub fn new(
        frequency_hz: u32,
        lora: LoraParams,
        power_dbm: i8,
        tcxo_mv: Option<u16>,
        duty_cycle_percent: f64,
    ) -> Result<RadioSettings, &'static str> {
        if !(150_000_000..=960_000_000).contains(&frequency_hz) {
            return Err("frequency_hz: not in the SX126x's 150–960 MHz");
        }
        if !(5..=12).contains(&lora.spreading_factor) {
            return Err("spreading_factor: not in 5..=12");
        }
        if !BANDWIDTHS.iter().any(|&(bw, _)| bw == lora.bandwidth_hz) {
            return Err("bandwidth_hz: not a LoRa bandwidth (7810 … 125000, 250000, 500000)");
        }
        if !(1..=4).contains(&lora.coding_rate) {
            return Err("coding_rate: not in 1..=4 (4/5 … 4/8)");
        }
        if !(-9..=22).contains(&power_dbm) {
            return Err("power_dbm: not in the SX1262's -9..=22 dBm");
        }
        if tcxo_mv.is_some_and(|mv| !TCXO_MV.contains(&mv)) {
            return Err("tcxo_mv: not one of 1600, 1700, 1800, 2200, 2400, 2700, 3000, 3300");
        }
        if !(duty_cycle_percent > 0.0 && duty_cycle_percent <= 100.0) {
            return Err("duty_cycle_percent: not in (0, 100]");
        }
        Ok(RadioSettings {
            frequency_hz,
            lora,
            power_dbm,
            tcxo_mv,
            duty_budget_us_per_hour: (3_600_000_000.0 * duty_cycle_percent / 100.0) as u64,
        })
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
