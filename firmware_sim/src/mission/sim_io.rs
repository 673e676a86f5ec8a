//! The simulated I/O of a mission: each boat's radio (its end of the
//! shared channel model) and the charge the ground truth gives its vessel
//! (an in-memory [`MemVessel`](onboard::no_heap::ports::memory::MemVessel)).

use std::convert::Infallible;

use onboard::boat::assemble::BoatRadio;
use onboard::no_heap::ports::{Charge, ErrorType, Radio};
use onboard::protocol::MAX_FRAME_LEN;

use crate::channel::Channel;
use crate::env::Env;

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

impl BoatRadio for SimRadio<'_> {}

pub(crate) fn charge_of(env: &Env, boat: usize) -> Option<Charge> {
    let b = env.boats()[boat];
    let full = env.config().full_battery_moves.max(1);
    b.battery.map(|left| Charge {
        percent: (left * 100 / full).min(100) as u8,
        steps_left: if b.dead { 0 } else { left },
    })
}
