//! The SX126x driver against `embedded-hal-mock`: every command's bytes as
//! the datasheet gives them, BUSY honoured (and bounded), transmit /
//! TxDone / receive / CRC error, the duty-cycle governor in front.

use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as PinT};
use embedded_hal_mock::eh1::spi::{Mock as Spi, Transaction as SpiT};
use onboard::no_heap::ports::{Error as _, ErrorKind, Radio};
use onboard::no_heap::radio::RadioSettings;
use onboard::no_heap::radio::sx126x::{
    BUSY_TIMEOUT_US, REINIT_EVERY_MS, Sx126x, Sx126xError, frequency_register,
};
use onboard::protocol::MAX_FRAME_LEN;
use onboard::protocol::lora::LoraParams;

fn settings() -> RadioSettings {
    RadioSettings::new(868_100_000, LoraParams::eu868(9), 14, None, 1.0).unwrap()
}

/// One command: a chip-select with these bytes.
fn cmd(bytes: &[u8]) -> Vec<SpiT<u8>> {
    vec![
        SpiT::transaction_start(),
        SpiT::write_vec(bytes.to_vec()),
        SpiT::transaction_end(),
    ]
}

fn read(sent: &[u8], got: &[u8]) -> Vec<SpiT<u8>> {
    vec![
        SpiT::transaction_start(),
        SpiT::transfer_in_place(sent.to_vec(), got.to_vec()),
        SpiT::transaction_end(),
    ]
}

/// The datasheet's configuration sequence for `settings()` (§14.2).
fn init_commands() -> Vec<Vec<u8>> {
    vec![
        vec![0x80, 0x00],                   // SetStandby(STDBY_RC)
        vec![0x96, 0x01],                   // SetRegulatorMode(DC-DC)
        vec![0x89, 0x7F],                   // Calibrate(all)
        vec![0x98, 0xD7, 0xDB],             // CalibrateImage(863–870 MHz)
        vec![0x8A, 0x01],                   // SetPacketType(LoRa)
        vec![0x86, 0x36, 0x41, 0x99, 0x99], // SetRfFrequency(868.1 MHz)
        vec![0x95, 0x04, 0x07, 0x00, 0x01], // SetPaConfig(SX1262)
        vec![0x8E, 14, 0x04],               // SetTxParams(14 dBm, 200 µs)
        vec![0x8F, 0x00, 0x00],             // SetBufferBaseAddress
        vec![0x8B, 9, 0x04, 0x01, 0x00],    // SF9, BW125, CR4/5, LDRO off
        vec![0x8C, 0x00, 0x08, 0x00, MAX_FRAME_LEN as u8, 0x01, 0x00],
        vec![0x08, 0x02, 0x63, 0x02, 0x63, 0, 0, 0, 0], // IRQs to DIO1
        vec![0x9D, 0x01],                               // DIO2 drives the RF switch
        vec![0x0D, 0x07, 0x40, 0x14, 0x24],             // private sync word
        vec![0x02, 0x03, 0xFF],                         // ClearIrqStatus(all)
        vec![0x82, 0xFF, 0xFF, 0xFF],                   // SetRx(continuous)
    ]
}

struct Expect {
    spi: Vec<SpiT<u8>>,
    busy: Vec<PinT>,
    dio1: Vec<PinT>,
    reset: Vec<PinT>,
}

impl Expect {
    fn new() -> Expect {
        Expect {
            spi: Vec::new(),
            busy: Vec::new(),
            dio1: Vec::new(),
            reset: Vec::new(),
        }
    }
    fn init(mut self) -> Expect {
        self.reset = vec![PinT::set(State::Low), PinT::set(State::High)];
        for c in init_commands() {
            self.command(&c);
        }
        self
    }
    fn command(&mut self, bytes: &[u8]) {
        self.busy.push(PinT::get(State::Low));
        self.spi.extend(cmd(bytes));
    }
    fn read(&mut self, sent: &[u8], got: &[u8]) {
        self.busy.push(PinT::get(State::Low));
        self.spi.extend(read(sent, got));
    }
    fn radio(&self) -> Sx126x<Spi<u8>, Pin, Pin, Pin, NoopDelay> {
        Sx126x::new(
            Spi::new(&self.spi),
            Pin::new(&self.busy),
            Pin::new(&self.dio1),
            Pin::new(&self.reset),
            NoopDelay::new(),
            settings(),
        )
    }
}

impl Expect {
    /// A frame put on air, then (DIO1 up, TxDone) back to receive.
    fn transmit_and_txdone(&mut self, frame: &[u8]) {
        let mut write = vec![0x0E, 0x00];
        write.extend_from_slice(frame);
        self.command(&[0x80, 0x00]);
        self.command(&write);
        self.command(&[0x8C, 0x00, 0x08, 0x00, frame.len() as u8, 0x01, 0x00]);
        self.command(&[0x02, 0x03, 0xFF]);
        self.command(&[0x83, 0x00, 0x00, 0x00]);
        self.dio1.push(PinT::get(State::High));
        self.read(&[0x12, 0, 0, 0], &[0, 0x22, 0x00, 0x01]);
        self.command(&[0x02, 0x03, 0xFF]);
        self.command(&[0x82, 0xFF, 0xFF, 0xFF]);
    }
}

fn done(radio: Sx126x<Spi<u8>, Pin, Pin, Pin, NoopDelay>) {
    let (mut spi, mut busy, mut dio1, mut reset, _) = radio.release();
    spi.done();
    busy.done();
    dio1.done();
    reset.done();
}

#[test]
fn the_frequency_register_is_the_datasheets() {
    // 868.1 MHz · 2^25 / 32 MHz = 910 268 825.6
    assert_eq!(frequency_register(868_100_000), 910_268_825);
    assert_eq!(frequency_register(915_000_000), 959_447_040);
}

#[test]
fn init_sends_the_configuration_sequence() {
    let e = Expect::new().init();
    let mut radio = e.radio();
    radio.init().unwrap();
    done(radio);
}

#[test]
fn a_frame_goes_out_and_txdone_returns_to_receive() {
    let mut e = Expect::new().init();
    let frame = [0xA1, 0xB2, 0xC3];
    // Standby, the buffer, the packet length, SetTx; later DIO1 is up,
    // the IRQ says TxDone, back to continuous receive.
    e.transmit_and_txdone(&frame);
    let mut radio = e.radio();
    radio.init().unwrap();
    radio.transmit(1_000, &frame).unwrap();
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert_eq!(radio.receive(1_300, &mut buf).unwrap(), None);
    assert_eq!(radio.stats.sent, 1);
    done(radio);
}

#[test]
fn a_received_frame_is_read_from_the_buffer_and_a_crc_error_is_dropped() {
    let mut e = Expect::new().init();
    // Nothing yet: DIO1 low, no SPI at all.
    e.dio1.push(PinT::get(State::Low));
    // RxDone: clear it, buffer status (4 bytes at 0x10), read them.
    e.dio1.push(PinT::get(State::High));
    e.read(&[0x12, 0, 0, 0], &[0, 0x52, 0x00, 0x02]);
    e.command(&[0x02, 0x00, 0x02]);
    e.read(&[0x13, 0, 0, 0], &[0, 0x52, 4, 0x10]);
    e.busy.push(PinT::get(State::Low));
    e.spi.extend([
        SpiT::transaction_start(),
        SpiT::write_vec(vec![0x1E, 0x10, 0x00]),
        SpiT::read_vec(vec![9, 8, 7, 6]),
        SpiT::transaction_end(),
    ]);
    // RxDone with a CRC error: cleared, counted, not returned.
    e.dio1.push(PinT::get(State::High));
    e.read(&[0x12, 0, 0, 0], &[0, 0x52, 0x00, 0x42]);
    e.command(&[0x02, 0x00, 0x42]);
    let mut radio = e.radio();
    radio.init().unwrap();
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert_eq!(radio.receive(0, &mut buf).unwrap(), None);
    assert_eq!(radio.receive(1, &mut buf).unwrap(), Some(4));
    assert_eq!(&buf[..4], &[9, 8, 7, 6]);
    assert_eq!(radio.receive(2, &mut buf).unwrap(), None);
    assert_eq!(radio.stats.received, 1);
    assert_eq!(radio.stats.crc_errors, 1);
    done(radio);
}

#[test]
fn a_radio_stuck_busy_is_an_error_not_a_hang() {
    let mut e = Expect::new();
    e.reset = vec![PinT::set(State::Low), PinT::set(State::High)];
    // BUSY never falls: polled every 10 µs until the bound, then given up.
    let polls = (BUSY_TIMEOUT_US / 10 + 1) as usize;
    e.busy = vec![PinT::get(State::High); polls];
    let mut radio = e.radio();
    assert!(matches!(radio.init(), Err(Sx126xError::Busy)));
    // Not initialised: sends nothing (and says so), hears nothing, counts the attempt.
    let e = radio.transmit(0, &[1, 2, 3]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::NotReady);
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert_eq!(radio.receive(0, &mut buf).unwrap(), None);
    assert_eq!(radio.stats.errors, 1);
    done(radio);
}

#[test]
fn the_duty_cycle_governor_holds_frames_back() {
    // 0.01 % of an hour is 360 ms: one 51-byte SF9 frame (~226 ms) fits,
    // the second does not.
    let tight = RadioSettings::new(868_100_000, LoraParams::eu868(9), 14, None, 0.01).unwrap();
    let mut e = Expect::new().init();
    let frame = [0u8; MAX_FRAME_LEN];
    e.transmit_and_txdone(&frame);
    let mut radio = Sx126x::new(
        Spi::new(&e.spi),
        Pin::new(&e.busy),
        Pin::new(&e.dio1),
        Pin::new(&e.reset),
        NoopDelay::new(),
        tight,
    );
    radio.init().unwrap();
    radio.transmit(0, &frame).unwrap();
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert_eq!(radio.receive(500, &mut buf).unwrap(), None);
    let refused = radio.transmit(3_000, &frame).unwrap_err();
    assert!(matches!(refused, Sx126xError::DutyCycle), "{refused:?}");
    assert_eq!(radio.stats.sent, 1);
    assert_eq!(radio.stats.refused_duty_cycle, 1);
    done(radio);
}

#[test]
fn settings_out_of_range_are_refused_by_name() {
    let lora = LoraParams::eu868(9);
    let bad = |f: u32, l: LoraParams, p: i8, t: Option<u16>| {
        RadioSettings::new(f, l, p, t, 1.0).unwrap_err()
    };
    assert!(bad(2_400_000_000, lora, 14, None).starts_with("frequency_hz"));
    assert!(bad(868_100_000, LoraParams::eu868(13), 14, None).starts_with("spreading_factor"));
    let mut wide = lora;
    wide.bandwidth_hz = 200_000;
    assert!(bad(868_100_000, wide, 14, None).starts_with("bandwidth_hz"));
    assert!(bad(868_100_000, lora, 30, None).starts_with("power_dbm"));
    assert!(bad(868_100_000, lora, 14, Some(2_000)).starts_with("tcxo_mv"));
}

#[test]
fn a_radio_that_hangs_mid_mission_is_reinitialised() {
    let stuck = (BUSY_TIMEOUT_US / 10 + 1) as usize;
    let mut e = Expect::new().init();
    // DIO1 rises, but BUSY never falls again: reading the IRQ fails, and so
    // does re-arming receive.
    e.dio1.push(PinT::get(State::High));
    e.busy.extend(vec![PinT::get(State::High); 2 * stuck]);
    // Five seconds later: the whole configuration again, then listening.
    e.reset
        .extend([PinT::set(State::Low), PinT::set(State::High)]);
    for c in init_commands() {
        e.command(&c);
    }
    e.dio1.push(PinT::get(State::Low));
    let mut radio = e.radio();
    radio.init().unwrap();
    let mut buf = [0u8; MAX_FRAME_LEN];
    // The hang is reported, as a timeout, to the caller.
    let hang = radio.receive(1_000, &mut buf).unwrap_err();
    assert!(matches!(hang, Sx126xError::Busy), "{hang:?}");
    assert_eq!(hang.kind(), ErrorKind::Timeout);
    assert_eq!(radio.stats.errors, 1);
    // Down: nothing touches the radio until the retry is due.
    assert_eq!(radio.receive(2_000, &mut buf).unwrap(), None);
    assert_eq!(
        radio.receive(1_000 + REINIT_EVERY_MS, &mut buf).unwrap(),
        None
    );
    assert_eq!(radio.stats.reinits, 1);
    done(radio);
}
