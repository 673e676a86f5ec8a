//! Atlas Scientific EZO circuits (pH, dissolved oxygen, ORP, conductivity,
//! RTD temperature) over embedded-hal 1.0 `I2c` + `DelayNs`: one
//! [`Ezo`] drives every circuit on the bus and is the boat's
//! [`WaterSensor`].
//!
//! The protocol, from the circuits' datasheets ("I2C mode"): the host
//! writes an ASCII command to the circuit's address, waits the command's
//! processing delay, then reads; the first byte read is a response code
//! ([`code`]: 1 success, 2 syntax error, 254 still processing, 255 no
//! data), then the ASCII reply, then a NUL. A reading is the command `R`;
//! `T,t` sets the temperature the circuit compensates for; `Sleep` puts
//! it into low power until the next command (it answers nothing).
//!
//! What this driver does with them: temperature first, then pH, DO and
//! EC each told that temperature (`T,t`, 300 ms) before their `R`; a code
//! 254 is read again after [`BUSY_WAIT_MS`], up to [`BUSY_RETRIES`] times;
//! after [`WaterSensor::sleep`] a first command answered "no data" or
//! "syntax error" (a circuit still waking) is sent once more. Every other
//! failure (a NAK, a bus error, an error code, a reply that is not one
//! NUL-terminated ASCII number) makes that parameter
//! [`Quality::SensorError`] and is kept as its [`Fault`]; the other
//! parameters are read as usual. Without a good temperature, pH, DO and EC
//! are compensated for the last temperature the circuit was told (25 °C
//! after power-on).

use core::fmt::Write as _;

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::{Error as _, ErrorKind, I2c};

use super::{Measurement, PARAMETERS, Parameter, Reading};
use crate::no_heap::ports::WaterSensor;

/// The response codes, the first byte of every read.
pub mod code {
    pub const SUCCESS: u8 = 1;
    pub const SYNTAX_ERROR: u8 = 2;
    pub const STILL_PROCESSING: u8 = 254;
    pub const NO_DATA: u8 = 255;
}

/// Bytes read for a reply: the code, the longest reply this driver asks
/// for (EC with all four outputs, `500000,250000,42.00,1.300`, is 25)
/// and its NUL, with room to spare.
pub const REPLY_LEN: usize = 32;

/// The `T,t` command's processing delay (the datasheets': 300 ms).
pub const TEMPERATURE_MS: u32 = 300;

/// How long to wait before reading again a circuit that said "still
/// processing".
pub const BUSY_WAIT_MS: u32 = 100;

/// How many times a "still processing" circuit is read again before its
/// parameter is a [`Fault::Busy`] sensor error.
pub const BUSY_RETRIES: u8 = 3;

/// One circuit on the bus: what it measures, its 7-bit address and the
/// processing delay of its `R` command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Circuit {
    pub parameter: Parameter,
    pub address: u8,
    pub read_ms: u32,
}

impl Circuit {
    /// The circuit of `parameter` as it ships: its default address and
    /// its `R` delay (RTD 0x66, 600 ms; pH 0x63, 900 ms; DO 0x61, 600 ms;
    /// ORP 0x62, 900 ms; EC 0x64, 600 ms).
    pub const fn new(parameter: Parameter) -> Circuit {
        let (address, read_ms) = match parameter {
            Parameter::Temperature => (0x66, 600),
            Parameter::Ph => (0x63, 900),
            Parameter::DissolvedOxygen => (0x61, 600),
            Parameter::Orp => (0x62, 900),
            Parameter::Conductivity => (0x64, 600),
        };
        Circuit {
            parameter,
            address,
            read_ms,
        }
    }

    /// The same circuit at another address (set with the circuit's
    /// `I2C,n` command).
    pub const fn at(self, address: u8) -> Circuit {
        Circuit { address, ..self }
    }
}

/// Why a circuit gave no value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The bus failed: a NAK (no circuit at the address, or one that is
    /// unpowered), arbitration lost, an overrun.
    Bus(ErrorKind),
    /// Response code 2: the circuit did not understand the command.
    Syntax,
    /// Response code 254 after every retry.
    Busy,
    /// Response code 255: the circuit had nothing to send.
    NoData,
    /// A response code the datasheets do not define.
    UnknownCode(u8),
    /// The reply is not NUL-terminated ASCII, or not a number.
    Garbled,
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Fault::Bus(kind) => write!(f, "I2C: {kind}"),
            Fault::Syntax => f.write_str("response code 2 (syntax error)"),
            Fault::Busy => f.write_str("response code 254 (still processing) after every retry"),
            Fault::NoData => f.write_str("response code 255 (no data)"),
            Fault::UnknownCode(c) => write!(f, "response code {c}, which no datasheet defines"),
            Fault::Garbled => f.write_str("a reply that is not one NUL-terminated ASCII number"),
        }
    }
}

/// The EZO circuits on one I2C bus.
pub struct Ezo<I, D> {
    i2c: I,
    delay: D,
    circuits: [Option<Circuit>; PARAMETERS],
    faults: [Option<Fault>; PARAMETERS],
    asleep: bool,
}

impl<I: I2c, D: DelayNs> Ezo<I, D> {
    /// No circuit yet: every parameter is not fitted until [`Ezo::with`].
    pub fn new(i2c: I, delay: D) -> Self {
        Ezo {
            i2c,
            delay,
            circuits: [None; PARAMETERS],
            faults: [None; PARAMETERS],
            asleep: false,
        }
    }

    /// With `circuit` fitted (in place of another of its parameter).
    pub fn with(mut self, circuit: Circuit) -> Self {
        self.circuits[circuit.parameter.index()] = Some(circuit);
        self
    }

    /// The circuit fitted for `parameter`.
    pub fn circuit(&self, parameter: Parameter) -> Option<Circuit> {
        self.circuits[parameter.index()]
    }

    /// Why `parameter` gave no value at the last reading (`None`: it did,
    /// or it is not fitted).
    pub fn fault(&self, parameter: Parameter) -> Option<Fault> {
        self.faults[parameter.index()]
    }

    /// The bus and the delay back.
    pub fn release(self) -> (I, D) {
        (self.i2c, self.delay)
    }

    /// Writes `command`, waits `wait_ms`, reads the reply into `reply`
    /// and returns the length of its ASCII part.
    fn exchange(
        &mut self,
        address: u8,
        command: &[u8],
        wait_ms: u32,
        reply: &mut [u8; REPLY_LEN],
    ) -> Result<usize, Fault> {
        self.i2c
            .write(address, command)
            .map_err(|e| Fault::Bus(e.kind()))?;
        self.delay.delay_ms(wait_ms);
        for retry in 0..=BUSY_RETRIES {
            if retry > 0 {
                self.delay.delay_ms(BUSY_WAIT_MS);
            }
            self.i2c
                .read(address, reply)
                .map_err(|e| Fault::Bus(e.kind()))?;
            match reply[0] {
                code::SUCCESS => return ascii_len(&reply[1..]),
                code::STILL_PROCESSING => continue,
                code::SYNTAX_ERROR => return Err(Fault::Syntax),
                code::NO_DATA => return Err(Fault::NoData),
                other => return Err(Fault::UnknownCode(other)),
            }
        }
        Err(Fault::Busy)
    }

    /// [`Ezo::exchange`], sent once more if the circuit was asleep and
    /// answered as one still waking.
    fn command(
        &mut self,
        address: u8,
        command: &[u8],
        wait_ms: u32,
        reply: &mut [u8; REPLY_LEN],
    ) -> Result<usize, Fault> {
        match self.exchange(address, command, wait_ms, reply) {
            Err(Fault::NoData | Fault::Syntax) if self.asleep => {
                self.exchange(address, command, wait_ms, reply)
            }
            other => other,
        }
    }

    /// Tells `circuit` the water is at `celsius`.
    fn compensate(&mut self, circuit: Circuit, celsius: f32) -> Result<(), Fault> {
        let mut command: heapless::String<16> = heapless::String::new();
        // "T,-126.00" to "T,1254.00": at most 9 bytes.
        write!(command, "T,{celsius:.2}").map_err(|_| Fault::Garbled)?;
        let mut reply = [0u8; REPLY_LEN];
        self.command(
            circuit.address,
            command.as_bytes(),
            TEMPERATURE_MS,
            &mut reply,
        )
        .map(|_| ())
    }

    /// One `R` of `circuit`: its first value (EC's when the circuit also
    /// gives TDS, salinity and gravity; mg/L when DO also gives % sat).
    fn measure(&mut self, circuit: Circuit) -> Result<f32, Fault> {
        let mut reply = [0u8; REPLY_LEN];
        let len = self.command(circuit.address, b"R", circuit.read_ms, &mut reply)?;
        let text = core::str::from_utf8(&reply[1..1 + len]).map_err(|_| Fault::Garbled)?;
        let first = text.split(',').next().unwrap_or("").trim();
        // "nan" and "inf" parse as floats; no circuit sends them.
        first
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or(Fault::Garbled)
    }

    /// `circuit`'s measurement, `celsius` told to it first where it
    /// compensates; a failure is kept as its fault.
    fn read_one(&mut self, circuit: Circuit, celsius: Option<f32>) -> Measurement {
        let p = circuit.parameter;
        let result = match celsius {
            Some(t) if p.temperature_compensated() => self
                .compensate(circuit, t)
                .and_then(|()| self.measure(circuit)),
            _ => self.measure(circuit),
        };
        match result {
            Ok(value) => {
                self.faults[p.index()] = None;
                Measurement::checked(p, value)
            }
            Err(fault) => {
                self.faults[p.index()] = Some(fault);
                Measurement::SENSOR_ERROR
            }
        }
    }
}

/// The length of the ASCII reply before its NUL; [`Fault::Garbled`] if
/// there is no NUL or a byte before it is not printable ASCII.
fn ascii_len(bytes: &[u8]) -> Result<usize, Fault> {
    let len = bytes.iter().position(|&b| b == 0).ok_or(Fault::Garbled)?;
    if bytes[..len].iter().all(|b| (0x20..0x7f).contains(b)) {
        Ok(len)
    } else {
        Err(Fault::Garbled)
    }
}

impl<I: I2c, D: DelayNs> WaterSensor for Ezo<I, D> {
    fn read(&mut self) -> Reading {
        let mut reading = Reading::NONE_FITTED;
        let mut celsius = None;
        for p in Parameter::ALL {
            self.faults[p.index()] = None;
            let Some(circuit) = self.circuits[p.index()] else {
                continue;
            };
            let m = self.read_one(circuit, celsius);
            if p == Parameter::Temperature {
                celsius = m.ok();
            }
            reading.set(p, m);
        }
        self.asleep = false;
        reading
    }

    fn sleep(&mut self) {
        for p in Parameter::ALL {
            if let Some(circuit) = self.circuits[p.index()]
                && let Err(e) = self.i2c.write(circuit.address, b"Sleep")
            {
                self.faults[p.index()] = Some(Fault::Bus(e.kind()));
            }
        }
        self.asleep = true;
    }
}
