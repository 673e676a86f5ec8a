//! Simulated Atlas Scientific EZO circuits on a simulated I2C bus: they
//! answer the real protocol (commands, processing delays, response codes,
//! sleep) from the ground truth at the boat's position and time, with the
//! datasheets' accuracy as noise, so the boat's own EZO driver
//! (`onboard::no_heap::water::ezo`) reads the simulated lake exactly as it
//! reads a real one.
//!
//! [`SimBus`] hands out two handles on one shared state: the [`I2c`] bus
//! and the [`DelayNs`] that advances the bus's virtual clock (a circuit
//! read before its processing delay has passed answers 254, as a real one
//! does). A circuit just woken from `Sleep` takes the first command as its
//! wake-up and answers it 255.

use std::cell::RefCell;
use std::rc::Rc;

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};
use onboard::no_heap::water::ezo::{Circuit, REPLY_LEN, TEMPERATURE_MS, code};
use onboard::no_heap::water::{PARAMETERS, Parameter};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;

/// The datasheets' accuracy at `value`, taken as two standard deviations
/// of the simulated noise: RTD ±(0.10 + 0.0017·|T|) °C (class A), pH
/// ±0.002, DO ±0.05 mg/L, ORP ±1 mV, EC ±2 %.
pub fn accuracy(p: Parameter, value: f64) -> f64 {
    match p {
        Parameter::Temperature => 0.10 + 0.0017 * value.abs(),
        Parameter::Ph => 0.002,
        Parameter::DissolvedOxygen => 0.05,
        Parameter::Orp => 1.0,
        Parameter::Conductivity => 0.02 * value.abs(),
    }
}

/// How far a reading moves per °C between the water's temperature and the
/// one the circuit was told (uncompensated error, per unit of the reading
/// where relative): pH 0.003 pH/°C, DO and EC 2 %/°C.
fn compensation_error(p: Parameter, value: f64, dt: f64) -> f64 {
    match p {
        Parameter::Ph => 0.003 * dt,
        Parameter::DissolvedOxygen | Parameter::Conductivity => 0.02 * dt * value,
        Parameter::Temperature | Parameter::Orp => 0.0,
    }
}

/// What a circuit does wrong, for tests and fault missions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimFault {
    /// It does not acknowledge its address (unplugged, unpowered).
    Nak,
    /// It answers every reading 255 (no data).
    NoData,
}

#[derive(Debug, Clone)]
struct SimCircuit {
    circuit: Circuit,
    /// Temperature it compensates for (25 °C at power-on).
    told_c: f64,
    asleep: bool,
    /// The reply to the last command and when it is ready (virtual ms).
    pending: Option<(u64, Vec<u8>)>,
    fault: Option<SimFault>,
}

#[derive(Debug)]
struct State {
    now_ms: u64,
    circuits: Vec<SimCircuit>,
    truth: [f64; PARAMETERS],
    rng: Pcg64Mcg,
    /// Commands written, for tests.
    commands: usize,
}

/// One simulated bus with its circuits.
#[derive(Debug, Clone)]
pub struct SimBus {
    state: Rc<RefCell<State>>,
}

/// The [`DelayNs`] of a [`SimBus`]: it advances the bus's virtual clock.
#[derive(Debug, Clone)]
pub struct SimDelay {
    state: Rc<RefCell<State>>,
}

impl SimBus {
    /// `circuits` on one bus, their noise drawn from `seed`.
    pub fn new(circuits: &[Circuit], seed: u64) -> SimBus {
        let circuits = circuits
            .iter()
            .map(|&circuit| SimCircuit {
                circuit,
                told_c: 25.0,
                asleep: false,
                pending: None,
                fault: None,
            })
            .collect();
        SimBus {
            state: Rc::new(RefCell::new(State {
                now_ms: 0,
                circuits,
                truth: [f64::NAN; PARAMETERS],
                rng: Pcg64Mcg::seed_from_u64(seed ^ 0x455a_4f53),
                commands: 0,
            })),
        }
    }

    /// The delay that goes with this bus.
    pub fn delay(&self) -> SimDelay {
        SimDelay {
            state: Rc::clone(&self.state),
        }
    }

    /// The water the probes are in now (each parameter's true value).
    pub fn set_water(&self, truth: [f64; PARAMETERS]) {
        self.state.borrow_mut().truth = truth;
    }

    /// Makes the circuit of `p` fail (or heals it with `None`).
    pub fn set_fault(&self, p: Parameter, fault: Option<SimFault>) {
        for c in &mut self.state.borrow_mut().circuits {
            if c.circuit.parameter == p {
                c.fault = fault;
            }
        }
    }

    /// Virtual ms the bus has been waited on.
    pub fn now_ms(&self) -> u64 {
        self.state.borrow().now_ms
    }

    /// Commands written so far.
    pub fn commands(&self) -> usize {
        self.state.borrow().commands
    }
}

fn reply(code: u8, text: &str) -> Vec<u8> {
    let mut out = vec![code];
    out.extend_from_slice(text.as_bytes());
    out.push(0);
    out
}

impl State {
    fn reading(&mut self, c: usize) -> Vec<u8> {
        let SimCircuit {
            circuit, told_c, ..
        } = self.circuits[c];
        let p = circuit.parameter;
        let truth = self.truth[p.index()];
        if !truth.is_finite() {
            return reply(code::NO_DATA, "");
        }
        let water_c = self.truth[Parameter::Temperature.index()];
        let bias = if water_c.is_finite() {
            compensation_error(p, truth, water_c - told_c)
        } else {
            0.0
        };
        let sd = accuracy(p, truth) / 2.0;
        let noise = Normal::new(0.0, sd.max(1e-12))
            .map(|n| n.sample(&mut self.rng))
            .unwrap_or(0.0);
        let v = truth + bias + noise;
        // The circuits' own resolution: pH 0.001, RTD 0.001, DO 0.01, ORP 0.1, EC 0.01.
        let text = match p {
            Parameter::Ph | Parameter::Temperature => format!("{v:.3}"),
            Parameter::DissolvedOxygen => format!("{:.2}", v.max(0.0)),
            Parameter::Orp => format!("{v:.1}"),
            Parameter::Conductivity => format!("{:.2}", v.max(0.0)),
        };
        reply(code::SUCCESS, &text)
    }

    fn command(&mut self, address: u8, bytes: &[u8]) -> Result<(), ErrorKind> {
        let nak = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
        let c = self
            .circuits
            .iter()
            .position(|c| c.circuit.address == address)
            .ok_or(nak)?;
        if self.circuits[c].fault == Some(SimFault::Nak) {
            return Err(nak);
        }
        self.commands += 1;
        let now = self.now_ms;
        let circuit = self.circuits[c].circuit;
        if self.circuits[c].asleep {
            // The first command only wakes it.
            self.circuits[c].asleep = false;
            self.circuits[c].pending = Some((now, reply(code::NO_DATA, "")));
            return Ok(());
        }
        let text = std::str::from_utf8(bytes).unwrap_or("");
        let pending = match text {
            "R" if self.circuits[c].fault == Some(SimFault::NoData) => {
                Some((now + u64::from(circuit.read_ms), reply(code::NO_DATA, "")))
            }
            "R" => Some((now + u64::from(circuit.read_ms), self.reading(c))),
            "Sleep" => {
                self.circuits[c].asleep = true;
                None
            }
            t => match t.strip_prefix("T,").map(str::parse::<f64>) {
                Some(Ok(celsius)) if circuit.parameter.temperature_compensated() => {
                    self.circuits[c].told_c = celsius;
                    Some((now + u64::from(TEMPERATURE_MS), reply(code::SUCCESS, "")))
                }
                _ => Some((now + 300, reply(code::SYNTAX_ERROR, ""))),
            },
        };
        self.circuits[c].pending = pending;
        Ok(())
    }

    fn read(&mut self, address: u8, buffer: &mut [u8]) -> Result<(), ErrorKind> {
        let nak = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
        let now = self.now_ms;
        let c = self
            .circuits
            .iter_mut()
            .find(|c| c.circuit.address == address)
            .ok_or(nak)?;
        if c.fault == Some(SimFault::Nak) {
            return Err(nak);
        }
        let bytes = match &c.pending {
            Some((ready, _)) if now < *ready => reply(code::STILL_PROCESSING, ""),
            Some((_, bytes)) => bytes.clone(),
            None => reply(code::NO_DATA, ""),
        };
        buffer.fill(0);
        let n = bytes.len().min(buffer.len());
        buffer[..n].copy_from_slice(&bytes[..n]);
        Ok(())
    }
}

impl ErrorType for SimBus {
    type Error = ErrorKind;
}

impl I2c for SimBus {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), ErrorKind> {
        let mut state = self.state.borrow_mut();
        for op in operations {
            match op {
                Operation::Write(bytes) => state.command(address, bytes)?,
                Operation::Read(buffer) => state.read(address, buffer)?,
            }
        }
        Ok(())
    }
}

impl DelayNs for SimDelay {
    fn delay_ns(&mut self, ns: u32) {
        let mut state = self.state.borrow_mut();
        state.now_ms += u64::from(ns).div_ceil(1_000_000);
    }

    fn delay_ms(&mut self, ms: u32) {
        self.state.borrow_mut().now_ms += u64::from(ms);
    }
}

/// A full set of the five circuits at their default addresses.
pub fn all_circuits() -> Vec<Circuit> {
    Parameter::ALL.iter().map(|&p| Circuit::new(p)).collect()
}

/// Bytes of a reply the driver reads (for tests that read the bus by hand).
pub const READ_LEN: usize = REPLY_LEN;

/// A boat's simulated probes: the boat's own EZO driver on a [`SimBus`].
#[cfg(feature = "missions")]
pub type SimProbes =
    onboard::boat::sampling::ProbesNow<onboard::no_heap::water::ezo::Ezo<SimBus, SimDelay>>;

/// Where a boat's simulated probes are: the cell its runner last saw it in.
pub type ProbesAt = Rc<std::cell::Cell<Option<protocol::Cell>>>;

#[cfg(feature = "missions")]
/// A boat's simulated probes in the simulated lake: all five circuits on
/// a [`SimBus`] (noise seeded by `seed`), read by the boat's own EZO
/// driver, put in the water of `truth` at the cell the returned handle
/// holds (the runner sets it to the boat's cell before each poll) and at
/// the mission time of the reading (`t0_ms` is the mission's start).
pub fn boat_probes(
    truth: Rc<crate::water::Truth>,
    seed: u64,
    cell_m: f64,
    t0_ms: u64,
) -> (SimProbes, ProbesAt) {
    let bus = SimBus::new(&all_circuits(), seed);
    let mut ezo = onboard::no_heap::water::ezo::Ezo::new(bus.clone(), bus.delay());
    for c in all_circuits() {
        ezo = ezo.with(c);
    }
    let here: Rc<std::cell::Cell<Option<protocol::Cell>>> = Rc::new(std::cell::Cell::new(None));
    let at = Rc::clone(&here);
    let probes =
        onboard::boat::sampling::ProbesNow::new(ezo).before_each(Box::new(move |now_ms| {
            let t_s = now_ms.saturating_sub(t0_ms) as f64 / 1000.0;
            let water = match at.get() {
                Some(c) => {
                    let (x, y) = (
                        (f64::from(c.col) + 0.5) * cell_m,
                        (f64::from(c.row) + 0.5) * cell_m,
                    );
                    Parameter::ALL.map(|p| truth.value(p, x, y, t_s))
                }
                // Out of the water (no fix: the boat is nowhere the simulator knows).
                None => [f64::NAN; PARAMETERS],
            };
            bus.set_water(water);
        }));
    (probes, here)
}

/// A vessel whose every position read also tells a boat's simulated
/// probes where they are ([`boat_probes`]'s handle): the boat's sampler
/// reads the position just before it starts a reading, so the probes are
/// in the water of the cell the boat is in.
#[cfg(feature = "missions")]
pub struct ProbeTracking<V> {
    pub vessel: V,
    pub at: ProbesAt,
}

#[cfg(feature = "missions")]
impl<V: onboard::no_heap::ports::ErrorType> onboard::no_heap::ports::ErrorType
    for ProbeTracking<V>
{
    type Error = V::Error;
}

#[cfg(feature = "missions")]
impl<V: onboard::no_heap::ports::Vessel> onboard::no_heap::ports::Vessel for ProbeTracking<V> {
    fn position(&mut self) -> Option<protocol::Cell> {
        let cell = self.vessel.position();
        self.at.set(cell);
        cell
    }
    fn charge(&mut self) -> Option<onboard::no_heap::ports::Charge> {
        self.vessel.charge()
    }
    fn command(&mut self, waypoint: protocol::Cell) -> Result<(), Self::Error> {
        self.vessel.command(waypoint)
    }
}

#[cfg(feature = "missions")]
impl<V: onboard::boat::ports::BoatVessel> onboard::boat::ports::BoatVessel for ProbeTracking<V> {
    fn service(&mut self, now_ms: u64) {
        self.vessel.service(now_ms);
    }
    fn autopilot(&mut self) -> Option<&mut onboard::boat::autopilot::MavlinkVessel> {
        self.vessel.autopilot()
    }
    fn fix(&mut self, now_ms: u64) -> Option<onboard::no_heap::water::sample::LatLonE7> {
        self.vessel.fix(now_ms)
    }
}
