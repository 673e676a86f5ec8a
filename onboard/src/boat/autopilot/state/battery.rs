//! How much charge is left: the autopilot's BATTERY_STATUS (or SYS_STATUS)
//! percentage and time left, or the pack voltage when `boat.toml` says so
//! ([`ChargeSource`]); never above the lowest read so far (a battery does
//! not charge on the water: a rise is said, once); in steps from the time
//! left, else from the percentage of a full battery's steps.

use mavlink::dialects::ardupilotmega::{BATTERY_STATUS_DATA, SYS_STATUS_DATA};

use super::AutopilotEvent;
use crate::boat::autopilot::settings::{AutopilotSettings, ChargeSource};
use crate::no_heap::ports::Charge;

/// What the autopilot last said of its battery, and the lowest charge read.
#[derive(Debug, Clone, Default)]
pub(super) struct Battery {
    /// BATTERY_STATUS: percent (-1 unknown) and seconds left (0 unknown).
    status: Option<(i8, i32)>,
    /// SYS_STATUS's percentage (used when no BATTERY_STATUS comes) and
    /// voltage (mV, `u16::MAX`: not sent).
    sys_remaining: Option<i8>,
    sys_voltage_mv: Option<u16>,
    /// The lowest charge read.
    floor: Option<u8>,
    rose: bool,
}

impl Battery {
    pub(super) fn battery_status(&mut self, b: &BATTERY_STATUS_DATA) {
        self.status = Some((b.battery_remaining, b.time_remaining));
    }

    pub(super) fn sys_status(&mut self, s: &SYS_STATUS_DATA) {
        self.sys_remaining = Some(s.battery_remaining);
        self.sys_voltage_mv = Some(s.voltage_battery);
    }

    /// The charge the boat believes (`None`: the autopilot reports none).
    pub(super) fn charge(
        &mut self,
        settings: &AutopilotSettings,
        events: &mut impl Extend<AutopilotEvent>,
    ) -> Option<Charge> {
        let (read, time_s) = self.read(settings.charge)?;
        let percent = match self.floor {
            Some(floor) if read > floor => {
                if !self.rose && read >= floor.saturating_add(5) {
                    self.rose = true;
                    events.extend([AutopilotEvent::ChargeRose {
                        reads: read,
                        kept: floor,
                    }]);
                }
                floor
            }
            _ => {
                self.rose = false;
                read
            }
        };
        self.floor = Some(percent);
        let steps = match time_s {
            Some(t) if percent == read => t * 1000 / settings.step_ms.max(1),
            _ => u64::from(percent) * u64::from(settings.full_battery_steps) / 100,
        };
        Some(Charge {
            percent,
            steps_left: u32::try_from(steps).unwrap_or(u32::MAX),
        })
    }

    /// The charge as read now, in percent, and the autopilot's time left
    /// (seconds) where it gives one.
    fn read(&self, source: ChargeSource) -> Option<(u8, Option<u64>)> {
        if let ChargeSource::Voltage {
            cells,
            empty_mv,
            full_mv,
        } = source
        {
            let total = self.sys_voltage_mv.filter(|&v| v != u16::MAX)?;
            let per_cell = u32::from(total) / u32::from(cells.max(1));
            let (empty, full) = (u32::from(empty_mv), u32::from(full_mv));
            let span = full.saturating_sub(empty).max(1);
            let percent = per_cell.saturating_sub(empty).min(span) * 100 / span;
            return Some((percent as u8, None));
        }
        let (remaining, time_s) = match (self.status, self.sys_remaining) {
            (Some(b), _) => b,
            (None, Some(r)) => (r, 0),
            (None, None) => return None,
        };
        // -1 is "unknown" in MAVLink; anything outside 0..=100 is not a
        // charge either (a buggy or hostile monitor), never clamped into one.
        let percent = u8::try_from(remaining).ok().filter(|&p| p <= 100)?;
        // 0 s is "unknown" (an analog monitor sends it), not "empty".
        let time_s = u64::try_from(time_s).ok().filter(|&t| t > 0);
        Some((percent, time_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(charge: ChargeSource) -> AutopilotSettings {
        AutopilotSettings {
            step_ms: 60_000,
            full_battery_steps: 30,
            charge,
            ..AutopilotSettings::default()
        }
    }

    fn status(percent: i8, time_s: i32) -> BATTERY_STATUS_DATA {
        BATTERY_STATUS_DATA {
            battery_remaining: percent,
            time_remaining: time_s,
            ..Default::default()
        }
    }

    #[test]
    fn time_left_gives_the_steps_else_the_share_of_a_full_battery() {
        let s = settings(ChargeSource::Autopilot);
        let mut b = Battery::default();
        let mut events = Vec::new();
        assert_eq!(b.charge(&s, &mut events), None);
        // 10 minutes left at 1-minute steps.
        b.battery_status(&status(80, 600));
        assert_eq!(
            b.charge(&s, &mut events).map(|c| (c.percent, c.steps_left)),
            Some((80, 10))
        );
        // No time left given (0 s is "unknown"): 50 % of 30 steps.
        b.battery_status(&status(50, 0));
        assert_eq!(b.charge(&s, &mut events).map(|c| c.steps_left), Some(15));
        // -1 % is no reading at all, not a charge.
        b.battery_status(&status(-1, 0));
        assert_eq!(b.charge(&s, &mut events), None);
    }

    #[test]
    fn the_charge_never_rises_and_a_rise_is_said_once() {
        let s = settings(ChargeSource::Autopilot);
        let mut b = Battery::default();
        let mut events = Vec::new();
        b.battery_status(&status(40, 0));
        b.charge(&s, &mut events);
        for _ in 0..3 {
            b.battery_status(&status(100, 0));
            assert_eq!(b.charge(&s, &mut events).map(|c| c.percent), Some(40));
        }
        assert_eq!(
            events,
            [AutopilotEvent::ChargeRose {
                reads: 100,
                kept: 40
            }]
        );
    }

    #[test]
    fn the_pack_voltage_reads_between_a_cells_empty_and_full() {
        let s = settings(ChargeSource::Voltage {
            cells: 4,
            empty_mv: 3300,
            full_mv: 4100,
        });
        let mut b = Battery::default();
        // 4 × 3.7 V: half way between 3.3 and 4.1 V.
        b.sys_status(&SYS_STATUS_DATA {
            voltage_battery: 14_800,
            battery_remaining: -1,
            ..Default::default()
        });
        assert_eq!(b.charge(&s, &mut Vec::new()).map(|c| c.percent), Some(50));
    }
}
