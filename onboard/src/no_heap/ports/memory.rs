//! The in-memory ports: a [`MemRadio`] whose frames are queues and a
//! [`MemVessel`] whose position, charge and helm are fields. A simulator,
//! a test or a fuzz target fills them, polls the agent and reads what it
//! sent and commanded. Fixed capacities, no heap.

use core::convert::Infallible;

use protocol::{Cell, MAX_FRAME_LEN};

use super::{Charge, ErrorType, Radio, Vessel};

/// One frame as queued.
pub type Frame = heapless::Vec<u8, MAX_FRAME_LEN>;

/// A radio of two queues: `inbox` (received, oldest first) and `outbox`
/// (transmitted, oldest first), `N` frames each. It never fails: a frame
/// offered to a full queue is counted in `dropped`, never lost silently.
#[derive(Debug, Default)]
pub struct MemRadio<const N: usize> {
    pub inbox: heapless::Deque<Frame, N>,
    pub outbox: heapless::Deque<Frame, N>,
    /// Frames that found their queue full (or were longer than a frame).
    pub dropped: u32,
}

impl<const N: usize> MemRadio<N> {
    pub const fn new() -> Self {
        MemRadio {
            inbox: heapless::Deque::new(),
            outbox: heapless::Deque::new(),
            dropped: 0,
        }
    }

    /// Queues `bytes` as received (`false`: dropped and counted).
    pub fn deliver(&mut self, bytes: &[u8]) -> bool {
        let ok = Frame::from_slice(bytes)
            .ok()
            .is_some_and(|f| self.inbox.push_back(f).is_ok());
        if !ok {
            self.dropped += 1;
        }
        ok
    }

    /// The oldest frame transmitted and not yet taken.
    pub fn take_sent(&mut self) -> Option<Frame> {
        self.outbox.pop_front()
    }
}

impl<const N: usize> ErrorType for MemRadio<N> {
    type Error = Infallible;
}

impl<const N: usize> Radio for MemRadio<N> {
    fn transmit(&mut self, _now_ms: u64, frame: &[u8]) -> Result<(), Infallible> {
        let ok = Frame::from_slice(frame)
            .ok()
            .is_some_and(|f| self.outbox.push_back(f).is_ok());
        if !ok {
            self.dropped += 1;
        }
        Ok(())
    }

    fn receive(
        &mut self,
        _now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Infallible> {
        let Some(frame) = self.inbox.pop_front() else {
            return Ok(None);
        };
        buf[..frame.len()].copy_from_slice(&frame);
        Ok(Some(frame.len()))
    }
}

/// A vessel of fields: where the boat is (`None`: no fix), its charge
/// (`None`: no battery monitor) and the last waypoint commanded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MemVessel {
    pub cell: Option<Cell>,
    pub charge: Option<Charge>,
    pub commanded: Option<Cell>,
}

impl MemVessel {
    /// A boat at `cell` with no battery monitor.
    pub const fn at(cell: Cell) -> MemVessel {
        MemVessel {
            cell: Some(cell),
            charge: None,
            commanded: None,
        }
    }

    /// Sails to the commanded waypoint at once (a test's perfect boat).
    pub fn arrive(&mut self) {
        if let Some(to) = self.commanded.take() {
            self.cell = Some(to);
        }
    }
}

impl ErrorType for MemVessel {
    type Error = Infallible;
}

impl Vessel for MemVessel {
    fn position(&mut self) -> Option<Cell> {
        self.cell
    }
    fn charge(&mut self) -> Option<Charge> {
        self.charge
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), Infallible> {
        self.commanded = Some(waypoint);
        Ok(())
    }
}
