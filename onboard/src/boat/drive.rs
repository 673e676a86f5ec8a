//! The boat's one run loop: [`drive`] polls the assembled
//! [`Boat`] on a [`Clock`] with its radio and
//! its vessel until the clock stops. On a boat the clock is the
//! [`SystemClock`] (GNSS-disciplined system time, a poll every
//! [`TICK`]); a simulator plugs in a lock-step clock of its own, so a
//! mission of boat processes runs this same loop on simulated time.

use std::convert::Infallible;
use std::time::Duration;

use crate::boat::assemble::{Boat, BoatRadio, BoatVessel, wall_ms};
use crate::boat::config::BoatConfig;
use crate::boat::error::BoatError;
use crate::no_heap::ports::{Clock, ErrorType};

/// How often the real-time loop looks at the radio and the autopilot.
pub const TICK: Duration = Duration::from_millis(20);

/// Runs `boat` until `clock` stops: each turn reads the time, polls the
/// boat (its planner capped by the clock's own sense of real time) and
/// lets the clock pass time; then writes the boat's end.
pub fn drive<C: Clock>(
    boat: &mut Boat,
    clock: &mut C,
    radio: &mut impl BoatRadio,
    vessel: &mut impl BoatVessel,
) -> Result<(), C::Error> {
    let mut last_ms = 0;
    while let Some(now) = clock.now_ms()? {
        last_ms = now;
        let budget = boat.planner_wall_ms().unwrap_or(u64::MAX);
        let next = boat.poll(now, radio, vessel, &mut || clock.out_of_time(now, budget));
        clock.wait(next)?;
    }
    boat.end(last_ms, vessel);
    Ok(())
}

/// The system clock (Unix ms: GNSS-disciplined on a deployed boat), for a
/// mission that has not ended yet; it stops when the agent's mission is
/// over.
#[derive(Debug)]
pub struct SystemClock {
    stopped: bool,
}

impl SystemClock {
    /// The clock for `cfg`'s mission, refused when the mission's last step
    /// ended before now.
    pub fn for_mission(cfg: &BoatConfig) -> Result<SystemClock, BoatError> {
        let t = cfg.timing;
        let now_ms = wall_ms();
        // The config refuses a mission whose end does not fit in u64.
        let end_ms = t
            .t0_ms
            .saturating_add(u64::from(cfg.mission_steps).saturating_mul(t.step_ms));
        if now_ms >= end_ms {
            return Err(BoatError::MissionOver {
                steps: cfg.mission_steps,
                t0_ms: t.t0_ms,
                end_ms,
                now_ms,
            });
        }
        Ok(SystemClock { stopped: false })
    }
}

impl ErrorType for SystemClock {
    type Error = Infallible;
}

impl Clock for SystemClock {
    fn now_ms(&mut self) -> Result<Option<u64>, Infallible> {
        Ok((!self.stopped).then(wall_ms))
    }

    fn wait(&mut self, next_ms: Option<u64>) -> Result<(), Infallible> {
        match next_ms {
            None => self.stopped = true,
            Some(_) => std::thread::sleep(TICK),
        }
        Ok(())
    }

    fn out_of_time(&self, since_ms: u64, budget_ms: u64) -> bool {
        wall_ms() > since_ms.saturating_add(budget_ms)
    }
}
