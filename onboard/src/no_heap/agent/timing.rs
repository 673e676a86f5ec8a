//! When things happen within a step: the shared clock, the transmit slots
//! and the decision deadline (the `[timing]` table of `boat.toml`).

/// When things happen within a step, in milliseconds (the `[timing]`
/// table of `boat.toml` with `std`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "std",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Timing {
    /// Start of step 0 (on the shared clock).
    #[cfg_attr(feature = "std", serde(default))]
    pub t0_ms: u64,
    /// Length of a step.
    pub step_ms: u64,
    /// Length of one transmit slot (longer than a frame's time on air).
    pub slot_ms: u64,
    /// How many times each boat sends its Report per step (in distinct
    /// slots: boat `i` uses slots `i`, `i + n`, `i + 2n`, …).
    pub repeats: u32,
    /// The decision deadline, after the start of the step.
    pub deadline_ms: u64,
    /// One more round of slots in which each boat sends a VisitDigest
    /// chunk (its cells' last visits and counts, cycling over the map).
    #[cfg_attr(feature = "std", serde(default = "digests_default"))]
    pub digests: bool,
}

#[cfg(feature = "std")]
fn digests_default() -> bool {
    true
}

impl Timing {
    /// 15-minute steps (a diagonal between 1100 m cells is 1556 m, 778 s at
    /// 2 m/s), 3-second slots (a Hello and a Report back to back are 2.9 s
    /// on air at SF12), each Report sent 3 times and one digest round, the
    /// decision 100 s into the step (after the 4 rounds of 8 boats: 96 s;
    /// 800 s are left to travel).
    pub const fn lora_default() -> Timing {
        Timing {
            t0_ms: 0,
            step_ms: 900_000,
            slot_ms: 3_000,
            repeats: 3,
            deadline_ms: 100_000,
            digests: true,
        }
    }

    /// Whether the slots of `n` boats end before the deadline, and the
    /// deadline before the step's end.
    pub fn fits(&self, n: usize) -> bool {
        // Checked: every value comes from a config file.
        let slots = (n as u64)
            .checked_mul(u64::from(self.rounds()))
            .and_then(|s| s.checked_mul(self.slot_ms));
        self.repeats >= 1
            && slots.is_some_and(|s| s <= self.deadline_ms)
            && self.deadline_ms < self.step_ms
    }

    /// Slot rounds per step: the Report copies, and the digest round.
    pub const fn rounds(&self) -> u32 {
        self.repeats.saturating_add(self.digests as u32)
    }

    /// When step `k` starts (saturating: a step past the end of time
    /// never comes).
    pub(crate) fn step_start(&self, k: u32) -> u64 {
        self.t0_ms
            .saturating_add(u64::from(k).saturating_mul(self.step_ms))
    }
}
