//! The EZO driver against transaction scripts written from the Atlas
//! Scientific datasheets' I2C chapters: each command's bytes and
//! processing delay, each response code (1, 2, 254, 255), a NAK, a garbled
//! reply, a value out of range, sleep and wake. The bus and the delay are
//! `embedded-hal-mock`'s: a transaction the driver does not make, or one
//! it makes that the script lacks, fails the test.

use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
use embedded_hal_mock::eh1::delay::{CheckedDelay, Transaction as D};
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as T};
use onboard::no_heap::ports::WaterSensor;
use onboard::no_heap::water::ezo::{Circuit, Ezo, Fault, REPLY_LEN};
use onboard::no_heap::water::{Parameter, Quality, Reading};

const RTD: u8 = 0x66;
const PH: u8 = 0x63;
const DO: u8 = 0x61;
const ORP: u8 = 0x62;
const EC: u8 = 0x64;

/// What a circuit sends back: the response code, the ASCII reply, its NUL,
/// and the rest of the read as NULs.
fn reply(code: u8, text: &str) -> Vec<u8> {
    let mut bytes = vec![code];
    bytes.extend_from_slice(text.as_bytes());
    bytes.resize(REPLY_LEN, 0);
    bytes
}

fn ok(text: &str) -> Vec<u8> {
    reply(1, text)
}

/// Runs one reading of the `fitted` circuits against the scripts; checks
/// that every scripted transaction happened.
fn read_with(
    fitted: &[Parameter],
    bus: &[T],
    delays: &[D],
) -> (Reading, Ezo<I2cMock, CheckedDelay>) {
    let mut ezo = Ezo::new(I2cMock::new(bus), CheckedDelay::new(delays));
    for &p in fitted {
        ezo = ezo.with(Circuit::new(p));
    }
    let reading = ezo.read();
    (reading, ezo)
}

fn done(ezo: Ezo<I2cMock, CheckedDelay>) {
    let (mut bus, mut delay) = ezo.release();
    bus.done();
    delay.done();
}

#[test]
fn a_full_reading_is_temperature_first_then_each_circuit_compensated() {
    let bus = [
        T::write(RTD, b"R".to_vec()),
        T::read(RTD, ok("25.104")),
        T::write(PH, b"T,25.10".to_vec()),
        T::read(PH, ok("")),
        T::write(PH, b"R".to_vec()),
        T::read(PH, ok("9.560")),
        T::write(DO, b"T,25.10".to_vec()),
        T::read(DO, ok("")),
        T::write(DO, b"R".to_vec()),
        T::read(DO, ok("8.42")),
        // ORP does not depend on temperature: no T command.
        T::write(ORP, b"R".to_vec()),
        T::read(ORP, ok("209.4")),
        T::write(EC, b"T,25.10".to_vec()),
        T::read(EC, ok("")),
        T::write(EC, b"R".to_vec()),
        // EC with TDS, salinity and specific gravity enabled: EC first.
        T::read(EC, ok("1413,707,0.71,1.000")),
    ];
    // The datasheets' processing delays: R 600 ms (RTD, DO, EC) or 900 ms
    // (pH, ORP); T,n 300 ms.
    let delays = [600, 300, 900, 300, 600, 900, 300, 600].map(D::delay_ms);
    let (r, ezo) = read_with(&Parameter::ALL, &bus, &delays);
    assert_eq!(r.ok(Parameter::Temperature), Some(25.104));
    assert_eq!(r.ok(Parameter::Ph), Some(9.56));
    assert_eq!(r.ok(Parameter::DissolvedOxygen), Some(8.42));
    assert_eq!(r.ok(Parameter::Orp), Some(209.4));
    assert_eq!(r.ok(Parameter::Conductivity), Some(1413.0));
    assert!(Parameter::ALL.iter().all(|&p| ezo.fault(p).is_none()));
    done(ezo);
}

#[test]
fn still_processing_is_read_again_and_gives_up_after_its_retries() {
    // 254 twice, then the value: two more reads, 100 ms apart.
    let bus = [
        T::write(ORP, b"R".to_vec()),
        T::read(ORP, reply(254, "")),
        T::read(ORP, reply(254, "")),
        T::read(ORP, ok("-12.5")),
    ];
    let (r, ezo) = read_with(&[Parameter::Orp], &bus, &[900, 100, 100].map(D::delay_ms));
    assert_eq!(r.ok(Parameter::Orp), Some(-12.5));
    done(ezo);

    // 254 on the first read and on every one of the three retries.
    let mut bus = vec![T::write(ORP, b"R".to_vec())];
    bus.extend((0..4).map(|_| T::read(ORP, reply(254, ""))));
    let (r, ezo) = read_with(
        &[Parameter::Orp],
        &bus,
        &[900, 100, 100, 100].map(D::delay_ms),
    );
    assert_eq!(r.get(Parameter::Orp).quality, Quality::SensorError);
    assert!(r.get(Parameter::Orp).value.is_nan());
    assert_eq!(ezo.fault(Parameter::Orp), Some(Fault::Busy));
    done(ezo);
}

#[test]
fn each_error_code_is_a_sensor_error_with_its_fault() {
    for (code, fault) in [
        (2, Fault::Syntax),
        (255, Fault::NoData),
        (7, Fault::UnknownCode(7)),
    ] {
        let bus = [T::write(ORP, b"R".to_vec()), T::read(ORP, reply(code, ""))];
        let (r, ezo) = read_with(&[Parameter::Orp], &bus, &[D::delay_ms(900)]);
        assert_eq!(
            r.get(Parameter::Orp).quality,
            Quality::SensorError,
            "code {code}"
        );
        assert_eq!(ezo.fault(Parameter::Orp), Some(fault));
        done(ezo);
    }
}

#[test]
fn a_circuit_that_naks_fails_alone() {
    let nak = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
    let bus = [
        T::write(RTD, b"R".to_vec()).with_error(nak),
        // No temperature: pH is read at the circuit's last compensation.
        T::write(PH, b"R".to_vec()),
        T::read(PH, ok("7.012")),
    ];
    let (r, ezo) = read_with(
        &[Parameter::Temperature, Parameter::Ph],
        &bus,
        &[D::delay_ms(900)],
    );
    assert_eq!(r.get(Parameter::Temperature).quality, Quality::SensorError);
    assert_eq!(ezo.fault(Parameter::Temperature), Some(Fault::Bus(nak)));
    assert_eq!(r.ok(Parameter::Ph), Some(7.012));
    done(ezo);
}

#[test]
fn a_garbled_reply_is_never_a_value() {
    let mut no_nul = vec![1];
    no_nul.extend(std::iter::repeat_n(b'7', REPLY_LEN - 1));
    let mut binary = ok("7.0");
    binary[2] = 0xC3;
    for bytes in [no_nul, binary, ok("7.0x"), ok(""), ok("nan"), ok("inf")] {
        let bus = [T::write(PH, b"R".to_vec()), T::read(PH, bytes.clone())];
        let (r, ezo) = read_with(&[Parameter::Ph], &bus, &[D::delay_ms(900)]);
        let m = r.get(Parameter::Ph);
        assert_eq!(m.quality, Quality::SensorError, "{bytes:?}");
        assert!(m.value.is_nan(), "{bytes:?}");
        // Every sensor error keeps why (the fuzzer found "nan" without one).
        assert_eq!(ezo.fault(Parameter::Ph), Some(Fault::Garbled), "{bytes:?}");
        done(ezo);
    }
}

#[test]
fn a_value_outside_the_datasheet_range_is_kept_and_flagged() {
    // pH reads .001 to 14.000; a conductivity probe in air reads 0.00,
    // below the circuit's 0.07 µS/cm.
    let bus = [
        T::write(PH, b"R".to_vec()),
        T::read(PH, ok("14.500")),
        T::write(EC, b"R".to_vec()),
        T::read(EC, ok("0.00")),
    ];
    let (r, ezo) = read_with(
        &[Parameter::Ph, Parameter::Conductivity],
        &bus,
        &[900, 600].map(D::delay_ms),
    );
    assert_eq!(r.get(Parameter::Ph).quality, Quality::OutOfRange);
    assert_eq!(r.get(Parameter::Ph).value, 14.5);
    assert_eq!(r.ok(Parameter::Ph), None);
    assert_eq!(r.get(Parameter::Conductivity).quality, Quality::OutOfRange);
    done(ezo);
}

#[test]
fn a_refused_temperature_fails_the_reading_it_would_have_corrected() {
    let bus = [
        T::write(RTD, b"R".to_vec()),
        T::read(RTD, ok("-3.5")),
        T::write(DO, b"T,-3.50".to_vec()),
        T::read(DO, reply(2, "")),
    ];
    let (r, ezo) = read_with(
        &[Parameter::Temperature, Parameter::DissolvedOxygen],
        &bus,
        &[600, 300].map(D::delay_ms),
    );
    assert_eq!(r.ok(Parameter::Temperature), Some(-3.5));
    assert_eq!(
        r.get(Parameter::DissolvedOxygen).quality,
        Quality::SensorError
    );
    assert_eq!(ezo.fault(Parameter::DissolvedOxygen), Some(Fault::Syntax));
    done(ezo);
}

#[test]
fn what_is_not_fitted_says_so_and_is_never_asked() {
    let (r, ezo) = read_with(&[], &[], &[]);
    for (p, m) in r.iter() {
        assert_eq!(m.quality, Quality::NotFitted, "{p:?}");
        assert!(m.value.is_nan());
    }
    done(ezo);
}

#[test]
fn sleep_then_a_circuit_still_waking_is_asked_once_more() {
    let bus = [
        T::write(RTD, b"Sleep".to_vec()),
        T::write(ORP, b"Sleep".to_vec()),
        // Woken by the first command, which it did not take.
        T::write(RTD, b"R".to_vec()),
        T::read(RTD, reply(255, "")),
        T::write(RTD, b"R".to_vec()),
        T::read(RTD, ok("18.250")),
        T::write(ORP, b"R".to_vec()),
        T::read(ORP, ok("350.0")),
    ];
    let mut ezo = Ezo::new(
        I2cMock::new(&bus),
        CheckedDelay::new(&[600, 600, 900].map(D::delay_ms)),
    )
    .with(Circuit::new(Parameter::Temperature))
    .with(Circuit::new(Parameter::Orp));
    ezo.sleep();
    let r = ezo.read();
    assert_eq!(r.ok(Parameter::Temperature), Some(18.25));
    assert_eq!(r.ok(Parameter::Orp), Some(350.0));
    done(ezo);
}

#[test]
fn awake_a_no_data_answer_is_not_sent_again() {
    // The retry is for waking only: awake, 255 is the answer.
    let bus = [T::write(ORP, b"R".to_vec()), T::read(ORP, reply(255, ""))];
    let (r, ezo) = read_with(&[Parameter::Orp], &bus, &[D::delay_ms(900)]);
    assert_eq!(r.get(Parameter::Orp).quality, Quality::SensorError);
    done(ezo);
}

#[test]
fn a_circuit_moved_to_another_address_is_asked_there() {
    let bus = [T::write(0x70, b"R".to_vec()), T::read(0x70, ok("6.5"))];
    let mut ezo = Ezo::new(I2cMock::new(&bus), CheckedDelay::new(&[D::delay_ms(900)]))
        .with(Circuit::new(Parameter::Ph).at(0x70));
    assert_eq!(ezo.read().ok(Parameter::Ph), Some(6.5));
    done(ezo);
}
