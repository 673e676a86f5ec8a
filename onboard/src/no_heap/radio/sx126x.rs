//! An SX1262-class LoRa radio on SPI, behind the [`Radio`] port,
//! through embedded-hal 1.0 (`SpiDevice`, BUSY and DIO1 as `InputPin`s,
//! NRESET as an `OutputPin`, a `DelayNs`).
//!
//! The command set is the datasheet's (Semtech SX1261/2 rev 2.1, §13).
//! Every wait on BUSY is bounded ([`BUSY_TIMEOUT_US`]): a radio that hangs
//! or is not wired is an error, never a stuck boat. Transmission does not
//! block: [`Radio::transmit`] starts it, a later [`Radio::receive`] sees
//! TxDone on DIO1 and returns to continuous receive (the radio is half
//! duplex, as in the simulator's channel model). Every frame goes through
//! the duty-cycle governor first. A radio that stops answering mid-mission
//! is re-initialised every [`REINIT_EVERY_MS`].
//!
//! `sx126x` 0.3 (the kept driver crate) was not used: its waits on BUSY
//! and DIO1 are unbounded loops and it needs a `critical-section`
//! implementation; this is the ~15 commands we need, each tested against
//! the datasheet's bytes with `embedded-hal-mock`.

use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::spi::{Operation, SpiDevice};
use protocol::MAX_FRAME_LEN;

use super::{BANDWIDTHS, DutyCycle, RadioSettings, TCXO_MV};
use crate::no_heap::ports::{self, ErrorKind, ErrorType, Radio};

/// The longest wait for BUSY to fall (the slowest command, a full
/// calibration, takes 3.5 ms).
pub const BUSY_TIMEOUT_US: u32 = 20_000;
/// BUSY is polled this often.
const BUSY_POLL_US: u32 = 10;

/// Opcodes (datasheet §13).
pub mod op {
    pub const SET_STANDBY: u8 = 0x80;
    pub const SET_PACKET_TYPE: u8 = 0x8A;
    pub const SET_RF_FREQUENCY: u8 = 0x86;
    pub const SET_DIO3_AS_TCXO_CTRL: u8 = 0x97;
    pub const CALIBRATE: u8 = 0x89;
    pub const CALIBRATE_IMAGE: u8 = 0x98;
    pub const SET_REGULATOR_MODE: u8 = 0x96;
    pub const SET_PA_CONFIG: u8 = 0x95;
    pub const SET_TX_PARAMS: u8 = 0x8E;
    pub const SET_BUFFER_BASE_ADDRESS: u8 = 0x8F;
    pub const SET_MODULATION_PARAMS: u8 = 0x8B;
    pub const SET_PACKET_PARAMS: u8 = 0x8C;
    pub const SET_DIO_IRQ_PARAMS: u8 = 0x08;
    pub const SET_DIO2_AS_RF_SWITCH: u8 = 0x9D;
    pub const WRITE_REGISTER: u8 = 0x0D;
    pub const WRITE_BUFFER: u8 = 0x0E;
    pub const READ_BUFFER: u8 = 0x1E;
    pub const SET_TX: u8 = 0x83;
    pub const SET_RX: u8 = 0x82;
    pub const GET_IRQ_STATUS: u8 = 0x12;
    pub const CLEAR_IRQ_STATUS: u8 = 0x02;
    pub const GET_RX_BUFFER_STATUS: u8 = 0x13;
}

/// IRQ bits (datasheet table 13-29).
pub mod irq {
    pub const TX_DONE: u16 = 0x0001;
    pub const RX_DONE: u16 = 0x0002;
    pub const HEADER_ERR: u16 = 0x0020;
    pub const CRC_ERR: u16 = 0x0040;
    pub const TIMEOUT: u16 = 0x0200;
    /// The ones routed to DIO1.
    pub const USED: u16 = TX_DONE | RX_DONE | HEADER_ERR | CRC_ERR | TIMEOUT;
    pub const ALL: u16 = 0x03FF;
}

/// The LoRa sync word register and our private-network word.
pub const REG_SYNC_WORD: u16 = 0x0740;
pub const SYNC_WORD_PRIVATE: u16 = 0x1424;

/// What went wrong with the radio: the HAL's own error for a failed SPI
/// transfer or pin access (`S`, `P`), or the driver's reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sx126xError<S, P> {
    Spi(S),
    Pin(P),
    /// BUSY did not fall within [`BUSY_TIMEOUT_US`].
    Busy,
    /// Not initialised (or a previous init failed).
    NotReady,
    /// The previous frame is still on air (dropped, not queued).
    TxInProgress,
    /// The duty-cycle governor holds the frame back.
    DutyCycle,
    /// Longer than a frame.
    TooLong,
}

impl<S: core::fmt::Debug, P: core::fmt::Debug> core::fmt::Display for Sx126xError<S, P> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Sx126xError::Spi(e) => write!(f, "SPI transfer failed ({e:?})"),
            Sx126xError::Pin(e) => write!(f, "GPIO access failed ({e:?})"),
            Sx126xError::Busy => {
                f.write_str("the radio stayed BUSY (not wired, not powered, or hung)")
            }
            Sx126xError::NotReady => f.write_str("the radio is not initialised"),
            Sx126xError::TxInProgress => f.write_str("the previous frame is still on air"),
            Sx126xError::DutyCycle => f.write_str("the duty-cycle budget is spent"),
            Sx126xError::TooLong => f.write_str("the frame is longer than a frame may be"),
        }
    }
}

impl<S: core::fmt::Debug, P: core::fmt::Debug> ports::Error for Sx126xError<S, P> {
    fn kind(&self) -> ErrorKind {
        match self {
            Sx126xError::Spi(_) | Sx126xError::Pin(_) => ErrorKind::Link,
            Sx126xError::Busy => ErrorKind::Timeout,
            Sx126xError::NotReady => ErrorKind::NotReady,
            Sx126xError::TxInProgress => ErrorKind::Busy,
            Sx126xError::DutyCycle => ErrorKind::DutyCycle,
            Sx126xError::TooLong => ErrorKind::TooLong,
        }
    }
}

/// The driver's error for its parts.
pub type ErrorOf<SPI, BUSY> = Sx126xError<
    <SPI as embedded_hal::spi::ErrorType>::Error,
    <BUSY as embedded_hal::digital::ErrorType>::Error,
>;

/// What the radio did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sx126xStats {
    pub sent: u32,
    pub refused_duty_cycle: u32,
    /// Frames dropped because the previous one was still on air.
    pub refused_busy_tx: u32,
    pub tx_timeouts: u32,
    pub received: u32,
    pub crc_errors: u32,
    /// SPI, GPIO or BUSY failures (each leaves the radio re-armed for
    /// receive when it can be).
    pub errors: u32,
    /// Full re-initialisations after the radio went down mid-mission.
    pub reinits: u32,
}

/// A radio that went down after working is initialised again this often.
pub const REINIT_EVERY_MS: u64 = 5_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Down,
    Rx,
    /// On air since `since_ms`; given up at `until_ms`.
    Tx {
        until_ms: u64,
    },
}

/// The radio.
pub struct Sx126x<SPI, BUSY, DIO1, RST, D> {
    spi: SPI,
    busy: BUSY,
    dio1: DIO1,
    reset: RST,
    delay: D,
    settings: RadioSettings,
    governor: DutyCycle,
    mode: Mode,
    /// It worked once (a radio that never did is a wiring problem, said
    /// at start; one that stops is re-initialised).
    worked: bool,
    retry_at_ms: u64,
    pub stats: Sx126xStats,
}

/// The frequency register: `f · 2^25 / 32 MHz` (datasheet §13.4.1).
pub fn frequency_register(frequency_hz: u32) -> u32 {
    ((u64::from(frequency_hz) << 25) / 32_000_000) as u32
}

/// The image calibration band for a frequency (datasheet table 9-2).
pub fn image_calibration(frequency_hz: u32) -> [u8; 2] {
    match frequency_hz {
        f if f > 900_000_000 => [0xE1, 0xE9],
        f if f > 850_000_000 => [0xD7, 0xDB],
        f if f > 770_000_000 => [0xC1, 0xC5],
        f if f > 460_000_000 => [0x75, 0x81],
        _ => [0x6B, 0x6F],
    }
}

impl<SPI, BUSY, DIO1, RST, D> Sx126x<SPI, BUSY, DIO1, RST, D>
where
    SPI: SpiDevice,
    BUSY: InputPin,
    DIO1: InputPin<Error = BUSY::Error>,
    RST: OutputPin<Error = BUSY::Error>,
    D: DelayNs,
{
    pub fn new(
        spi: SPI,
        busy: BUSY,
        dio1: DIO1,
        reset: RST,
        delay: D,
        settings: RadioSettings,
    ) -> Self {
        Sx126x {
            spi,
            busy,
            dio1,
            reset,
            delay,
            governor: DutyCycle::for_settings(&settings),
            settings,
            mode: Mode::Down,
            worked: false,
            retry_at_ms: 0,
            stats: Sx126xStats::default(),
        }
    }

    /// Gives the parts back (the tests check their mocks with it).
    pub fn release(self) -> (SPI, BUSY, DIO1, RST, D) {
        (self.spi, self.busy, self.dio1, self.reset, self.delay)
    }

    pub fn governor(&mut self) -> &mut DutyCycle {
        &mut self.governor
    }

    fn wait_busy(&mut self) -> Result<(), ErrorOf<SPI, BUSY>> {
        let mut waited = 0;
        while self.busy.is_high().map_err(Sx126xError::Pin)? {
            if waited >= BUSY_TIMEOUT_US {
                return Err(Sx126xError::Busy);
            }
            self.delay.delay_us(BUSY_POLL_US);
            waited += BUSY_POLL_US;
        }
        Ok(())
    }

    /// One command: wait for BUSY, then `bytes` (opcode first) in one
    /// chip-select.
    fn command(&mut self, bytes: &[u8]) -> Result<(), ErrorOf<SPI, BUSY>> {
        self.wait_busy()?;
        self.spi.write(bytes).map_err(Sx126xError::Spi)
    }

    /// Resets and configures the radio for `settings`, then listens.
    pub fn init(&mut self) -> Result<(), ErrorOf<SPI, BUSY>> {
        self.mode = Mode::Down;
        self.reset.set_low().map_err(Sx126xError::Pin)?;
        self.delay.delay_us(200);
        self.reset.set_high().map_err(Sx126xError::Pin)?;
        self.delay.delay_ms(5);
        let s = self.settings;
        self.command(&[op::SET_STANDBY, 0x00])?;
        if let Some(mv) = s.tcxo_mv {
            let code = TCXO_MV.iter().position(|&v| v == mv).unwrap_or(2) as u8;
            // 5 ms start-up, in 15.625 µs steps.
            self.command(&[op::SET_DIO3_AS_TCXO_CTRL, code, 0x00, 0x01, 0x40])?;
        }
        self.command(&[op::SET_REGULATOR_MODE, 0x01])?;
        self.command(&[op::CALIBRATE, 0x7F])?;
        let [a, b] = image_calibration(s.frequency_hz);
        self.command(&[op::CALIBRATE_IMAGE, a, b])?;
        self.command(&[op::SET_PACKET_TYPE, 0x01])?;
        let f = frequency_register(s.frequency_hz).to_be_bytes();
        self.command(&[op::SET_RF_FREQUENCY, f[0], f[1], f[2], f[3]])?;
        // SX1262 high-power PA (datasheet table 13-21, +22 dBm line).
        self.command(&[op::SET_PA_CONFIG, 0x04, 0x07, 0x00, 0x01])?;
        // 200 µs ramp.
        self.command(&[op::SET_TX_PARAMS, s.power_dbm as u8, 0x04])?;
        self.command(&[op::SET_BUFFER_BASE_ADDRESS, 0x00, 0x00])?;
        let bw = BANDWIDTHS
            .iter()
            .find(|&&(hz, _)| hz == s.lora.bandwidth_hz)
            .map_or(0x04, |&(_, code)| code);
        self.command(&[
            op::SET_MODULATION_PARAMS,
            s.lora.spreading_factor,
            bw,
            s.lora.coding_rate,
            u8::from(s.lora.low_data_rate_optimize()),
        ])?;
        self.packet_params(MAX_FRAME_LEN as u8)?;
        let m = irq::USED.to_be_bytes();
        self.command(&[op::SET_DIO_IRQ_PARAMS, m[0], m[1], m[0], m[1], 0, 0, 0, 0])?;
        self.command(&[op::SET_DIO2_AS_RF_SWITCH, 0x01])?;
        let r = REG_SYNC_WORD.to_be_bytes();
        let w = SYNC_WORD_PRIVATE.to_be_bytes();
        self.command(&[op::WRITE_REGISTER, r[0], r[1], w[0], w[1]])?;
        self.listen()?;
        self.worked = true;
        Ok(())
    }

    fn packet_params(&mut self, payload_len: u8) -> Result<(), ErrorOf<SPI, BUSY>> {
        let p = self.settings.lora.preamble_symbols.to_be_bytes();
        let header = u8::from(!self.settings.lora.explicit_header);
        let crc = u8::from(self.settings.lora.crc);
        self.command(&[
            op::SET_PACKET_PARAMS,
            p[0],
            p[1],
            header,
            payload_len,
            crc,
            0x00,
        ])
    }

    /// Continuous receive.
    fn listen(&mut self) -> Result<(), ErrorOf<SPI, BUSY>> {
        let all = irq::ALL.to_be_bytes();
        self.command(&[op::CLEAR_IRQ_STATUS, all[0], all[1]])?;
        self.command(&[op::SET_RX, 0xFF, 0xFF, 0xFF])?;
        self.mode = Mode::Rx;
        Ok(())
    }

    fn irq_status(&mut self) -> Result<u16, ErrorOf<SPI, BUSY>> {
        self.wait_busy()?;
        let mut b = [op::GET_IRQ_STATUS, 0, 0, 0];
        self.spi
            .transfer_in_place(&mut b)
            .map_err(Sx126xError::Spi)?;
        Ok(u16::from_be_bytes([b[2], b[3]]))
    }

    fn start_tx(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), ErrorOf<SPI, BUSY>> {
        self.command(&[op::SET_STANDBY, 0x00])?;
        let mut b = [0u8; 2 + MAX_FRAME_LEN];
        b[0] = op::WRITE_BUFFER;
        b[2..2 + frame.len()].copy_from_slice(frame);
        self.command(&b[..2 + frame.len()])?;
        self.packet_params(frame.len() as u8)?;
        let all = irq::ALL.to_be_bytes();
        self.command(&[op::CLEAR_IRQ_STATUS, all[0], all[1]])?;
        // No radio timeout: ours below.
        self.command(&[op::SET_TX, 0x00, 0x00, 0x00])?;
        let air_ms = self.settings.lora.airtime(frame.len()).as_millis() as u64;
        self.mode = Mode::Tx {
            until_ms: now_ms + 2 * air_ms + 100,
        };
        Ok(())
    }

    /// Reads the received frame into `buf`.
    fn read_frame(&mut self, buf: &mut [u8; MAX_FRAME_LEN]) -> Result<usize, ErrorOf<SPI, BUSY>> {
        self.wait_busy()?;
        let mut s = [op::GET_RX_BUFFER_STATUS, 0, 0, 0];
        self.spi
            .transfer_in_place(&mut s)
            .map_err(Sx126xError::Spi)?;
        let (len, start) = (usize::from(s[2]).min(MAX_FRAME_LEN), s[3]);
        self.wait_busy()?;
        self.spi
            .transaction(&mut [
                Operation::Write(&[op::READ_BUFFER, start, 0x00]),
                Operation::Read(&mut buf[..len]),
            ])
            .map_err(Sx126xError::Spi)?;
        Ok(len)
    }

    /// Handles what DIO1 signals; `Some(len)`: a frame is in `buf`.
    fn service(
        &mut self,
        now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, ErrorOf<SPI, BUSY>> {
        let raised = self.dio1.is_high().map_err(Sx126xError::Pin)?;
        match self.mode {
            Mode::Down => Err(Sx126xError::NotReady),
            Mode::Tx { until_ms } => {
                if raised && self.irq_status()? & irq::TX_DONE != 0 {
                    self.stats.sent += 1;
                    self.listen()?;
                } else if now_ms >= until_ms {
                    self.stats.tx_timeouts += 1;
                    self.command(&[op::SET_STANDBY, 0x00])?;
                    self.listen()?;
                }
                Ok(None)
            }
            Mode::Rx => {
                if !raised {
                    return Ok(None);
                }
                let status = self.irq_status()?;
                let c = status.to_be_bytes();
                self.command(&[op::CLEAR_IRQ_STATUS, c[0], c[1]])?;
                if status & (irq::CRC_ERR | irq::HEADER_ERR) != 0 {
                    self.stats.crc_errors += 1;
                    return Ok(None);
                }
                if status & irq::RX_DONE == 0 {
                    return Ok(None);
                }
                let n = self.read_frame(buf)?;
                self.stats.received += 1;
                Ok(Some(n))
            }
        }
    }

    /// After an error: count it and try to get back to receiving; if even
    /// that fails the radio is down until its next re-initialisation.
    fn recover(&mut self, now_ms: u64) {
        self.stats.errors += 1;
        if self.mode != Mode::Down && self.listen().is_err() {
            self.mode = Mode::Down;
            self.retry_at_ms = now_ms + REINIT_EVERY_MS;
        }
    }
}

impl<SPI, BUSY, DIO1, RST, D> ErrorType for Sx126x<SPI, BUSY, DIO1, RST, D>
where
    SPI: SpiDevice,
    BUSY: InputPin,
{
    type Error = ErrorOf<SPI, BUSY>;
}

impl<SPI, BUSY, DIO1, RST, D> Radio for Sx126x<SPI, BUSY, DIO1, RST, D>
where
    SPI: SpiDevice,
    BUSY: InputPin,
    DIO1: InputPin<Error = BUSY::Error>,
    RST: OutputPin<Error = BUSY::Error>,
    D: DelayNs,
{
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), Self::Error> {
        let mut scratch = [0u8; MAX_FRAME_LEN];
        // A finished transmission is noticed first (a frame heard just
        // now is dropped: the radio is half duplex anyway).
        if matches!(self.mode, Mode::Tx { .. })
            && let Err(e) = self.service(now_ms, &mut scratch)
        {
            self.recover(now_ms);
            return Err(e);
        }
        match self.mode {
            Mode::Down => {
                self.stats.errors += 1;
                return Err(Sx126xError::NotReady);
            }
            Mode::Tx { .. } => {
                self.stats.refused_busy_tx += 1;
                return Err(Sx126xError::TxInProgress);
            }
            Mode::Rx => {}
        }
        if frame.len() > MAX_FRAME_LEN {
            self.stats.errors += 1;
            return Err(Sx126xError::TooLong);
        }
        if !self.governor.allow(now_ms, frame.len()) {
            self.stats.refused_duty_cycle += 1;
            return Err(Sx126xError::DutyCycle);
        }
        self.start_tx(now_ms, frame)
            .inspect_err(|_| self.recover(now_ms))
    }

    fn receive(
        &mut self,
        now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Self::Error> {
        if self.mode == Mode::Down {
            if !self.worked || now_ms < self.retry_at_ms {
                return Ok(None);
            }
            self.retry_at_ms = now_ms + REINIT_EVERY_MS;
            self.stats.reinits += 1;
            if let Err(e) = self.init() {
                self.stats.errors += 1;
                return Err(e);
            }
        }
        self.service(now_ms, buf)
            .inspect_err(|_| self.recover(now_ms))
    }
}
