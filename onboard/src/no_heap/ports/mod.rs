//! The ports between the agent and the boat's hardware: the [`Radio`] that
//! carries frames, the [`Vessel`] that knows where the boat is and takes
//! its helm, the [`Clock`] the boat's loop runs on and the
//! [`WaterSensor`] that measures the water, in the shape of
//! embedded-hal 1.0 (an [`ErrorType`] per driver, an error that says its
//! [`ErrorKind`]). [`memory`] holds the one in-memory radio and vessel.
//!
//! The agent and every driver depend on this module and on nothing of each
//! other: a driver (`no_heap::radio`, the boat's UDP, MAVLink and Linux
//! links, the system clock, the simulator's lock-step hub) implements a
//! port; the agent and the boat's loop are generic over it. A driver keeps its own error type, wrapping the error of the bus or
//! socket beneath it, so nothing is discarded on the way up; the agent reads
//! only the kind, to count and log it.

pub mod memory;

use protocol::{Cell, MAX_FRAME_LEN};

/// What kind of failure a port reported, whatever the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum ErrorKind {
    /// The regional duty-cycle budget is spent: the frame was not sent.
    DutyCycle,
    /// The device is still busy with the previous frame.
    Busy,
    /// The device did not answer in time.
    Timeout,
    /// The bus, line, socket or port beneath the driver failed.
    Link,
    /// The frame does not fit what the link carries.
    TooLong,
    /// The device is not initialised, or went down and is not back yet.
    NotReady,
    /// Anything else.
    Other,
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ErrorKind::DutyCycle => "duty-cycle budget spent",
            ErrorKind::Busy => "device busy",
            ErrorKind::Timeout => "device timed out",
            ErrorKind::Link => "link failed",
            ErrorKind::TooLong => "frame too long for the link",
            ErrorKind::NotReady => "device not ready",
            ErrorKind::Other => "other failure",
        })
    }
}

/// A port's error: whatever the driver keeps, it can say its kind.
pub trait Error: core::fmt::Debug {
    fn kind(&self) -> ErrorKind;
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

/// A port that cannot fail (the simulator's, the tests').
impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

/// The error type of a driver.
pub trait ErrorType {
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}

/// The radio, as the agent sees it.
pub trait Radio: ErrorType {
    /// Puts one frame on air now.
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), Self::Error>;
    /// The next frame received by `now_ms`, copied into `buf`: its length,
    /// or `None` when nothing (more) has arrived.
    fn receive(
        &mut self,
        now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Self::Error>;
}

impl<T: Radio + ?Sized> Radio for &mut T {
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), Self::Error> {
        T::transmit(self, now_ms, frame)
    }
    fn receive(
        &mut self,
        now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Self::Error> {
        T::receive(self, now_ms, buf)
    }
}

/// The boat's own charge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Charge {
    /// Percent of a full battery.
    pub percent: u8,
    /// Steps the battery still lasts (0: it is empty now).
    pub steps_left: u32,
}

/// The boat: where it is, its charge, and its helm. No fix and no battery
/// monitor are answers (`None`), not errors.
pub trait Vessel: ErrorType {
    /// The cell the boat is in now (`None`: no fix).
    fn position(&mut self) -> Option<Cell>;
    /// The charge now (`None`: no battery monitoring; never runs out).
    fn charge(&mut self) -> Option<Charge>;
    /// Steer to the centre of `waypoint` (the current cell: hold there).
    fn command(&mut self, waypoint: Cell) -> Result<(), Self::Error>;
}

impl<T: Vessel + ?Sized> Vessel for &mut T {
    fn position(&mut self) -> Option<Cell> {
        T::position(self)
    }
    fn charge(&mut self) -> Option<Charge> {
        T::charge(self)
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), Self::Error> {
        T::command(self, waypoint)
    }
}

/// The clock the boat's loop runs on: the fleet's shared time (the system
/// clock, GNSS-disciplined, at sea; the simulator's time in a lock-step
/// mission) and the wait between two polls of the agent.
pub trait Clock: ErrorType {
    /// Milliseconds on the shared clock now; `Ok(None)`: the clock has
    /// stopped (the mission is over for this boat, or its simulator ended
    /// it), and the loop ends.
    fn now_ms(&mut self) -> Result<Option<u64>, Self::Error>;
    /// Lets time pass after a poll that asked to be called again at
    /// `next_ms` (`None`: the agent's mission is over). A real clock sleeps
    /// until then, at most a short tick (the radio and the autopilot are
    /// looked at between decisions); a simulated one hands the turn back
    /// to its simulator.
    fn wait(&mut self, next_ms: Option<u64>) -> Result<(), Self::Error>;
    /// Whether `budget_ms` of real time has passed since `since_ms`: the
    /// planner's wall-clock cap. A simulated clock never runs out.
    fn out_of_time(&self, since_ms: u64, budget_ms: u64) -> bool;
}

/// The water-quality probes, as the boat sees them: one call, one reading
/// of every parameter. It cannot fail as a whole: a probe that is not
/// fitted, broken or out of range says so in its own
/// [`Quality`](crate::no_heap::water::Quality) flag, and the others are
/// read as usual. A read may block for the probes' processing delays
/// (about a second for the EZO circuits): the boat reads on a thread of
/// its own, the simulator on its lock-step clock.
pub trait WaterSensor {
    fn read(&mut self) -> crate::no_heap::water::Reading;

    /// Puts the probes into low power until the next [`read`](Self::read);
    /// nothing where they have no such mode.
    fn sleep(&mut self) {}
}

impl<T: WaterSensor + ?Sized> WaterSensor for &mut T {
    fn read(&mut self) -> crate::no_heap::water::Reading {
        T::read(self)
    }

    fn sleep(&mut self) {
        T::sleep(self)
    }
}
