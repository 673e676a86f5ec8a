//! The simulated I/O of a mission: each boat's vessel (the ground truth's
//! position and charge, the helm it commands) and its radio (its end of
//! the shared channel model).

use std::convert::Infallible;

use onboard::no_heap::ports::{Charge, ErrorType, Radio, Vessel};
use onboard::protocol::{Cell, MAX_FRAME_LEN};

use crate::channel::Channel;
use crate::env::Env;

/// A boat as the simulator presents it to its agent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SimVessel {
    pub(crate) cell: Cell,
    pub(crate) charge: Option<Charge>,
    pub(crate) commanded: Option<Cell>,
}

impl ErrorType for SimVessel {
    type Error = Infallible;
}

impl Vessel for SimVessel {
    fn position(&mut self) -> Option<Cell> {
        Some(self.cell)
    }
    fn charge(&mut self) -> Option<Charge> {
        self.charge
    }
    fn command(&mut self, waypoint: Cell) -> Result<(), Infallible> {
        self.commanded = Some(waypoint);
        Ok(())
    }
}

/// One boat's radio: its end of the shared channel.
pub(crate) struct SimRadio<'a> {
    pub(crate) channel: &'a mut Channel,
    pub(crate) me: usize,
}

impl ErrorType for SimRadio<'_> {
    type Error = Infallible;
}

impl Radio for SimRadio<'_> {
    fn transmit(&mut self, now_ms: u64, frame: &[u8]) -> Result<(), Infallible> {
        self.channel.transmit(self.me, now_ms, frame);
        Ok(())
    }
    fn receive(
        &mut self,
        now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, Infallible> {
        let Some(bytes) = self.channel.receive(self.me, now_ms) else {
            return Ok(None);
        };
        let n = bytes.len().min(MAX_FRAME_LEN);
        buf[..n].copy_from_slice(&bytes[..n]);
        Ok(Some(n))
    }
}

pub(crate) fn charge_of(env: &Env, boat: usize) -> Option<Charge> {
    let b = env.boats()[boat];
    let full = env.config().full_battery_moves.max(1);
    b.battery.map(|left| Charge {
        percent: (left * 100 / full).min(100) as u8,
        steps_left: if b.dead { 0 } else { left },
    })
}
