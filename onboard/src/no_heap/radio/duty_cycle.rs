//! The duty-cycle governor every transmission goes through: a sliding
//! window over the same time-on-air function as the simulator
//! (`protocol::lora`).

use protocol::lora::LoraParams;

use super::RadioSettings;

/// How many past transmissions the governor remembers (one hour of a
/// boat's frames at the default timing is under 20).
const HISTORY: usize = 64;

/// A sliding-window duty-cycle limit: at most `budget_us` of time on air
/// in any `window_ms`.
#[derive(Debug, Clone)]
pub struct DutyCycle {
    pub lora: LoraParams,
    pub window_ms: u64,
    pub budget_us: u64,
    sent: heapless::Deque<(u64, u64), HISTORY>,
}

impl DutyCycle {
    /// EU868 868.0–868.6 MHz: 1 % (36 s of transmission per hour).
    pub fn eu868(lora: LoraParams) -> DutyCycle {
        DutyCycle::hourly(lora, 36_000_000)
    }

    /// At most `budget_us` on air in any hour.
    pub fn hourly(lora: LoraParams, budget_us: u64) -> DutyCycle {
        DutyCycle {
            lora,
            window_ms: 3_600_000,
            budget_us,
            sent: heapless::Deque::new(),
        }
    }

    /// The governor for a radio's settings.
    pub fn for_settings(s: &RadioSettings) -> DutyCycle {
        DutyCycle::hourly(s.lora, s.duty_budget_us_per_hour)
    }

    /// Time on air used in the window ending at `now_ms`.
    pub fn used_us(&mut self, now_ms: u64) -> u64 {
        while let Some(&(at, _)) = self.sent.front() {
            if at + self.window_ms <= now_ms {
                self.sent.pop_front();
            } else {
                break;
            }
        }
        self.sent.iter().map(|&(_, us)| us).sum()
    }

    /// Whether a `len`-byte frame may go out at `now_ms`; if so it is
    /// counted. A full history refuses (conservative).
    pub fn allow(&mut self, now_ms: u64, len: usize) -> bool {
        let air = self.lora.airtime(len).as_micros() as u64;
        if self.used_us(now_ms) + air > self.budget_us || self.sent.is_full() {
            return false;
        }
        // Not full: checked above.
        let _ = self.sent.push_back((now_ms, air));
        true
    }
}
