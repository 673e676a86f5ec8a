//! What a real radio is set to (`[radio]` of `boat.toml`), checked
//! against the SX1262's ranges.

use protocol::lora::LoraParams;

/// What a real radio is set to (`[radio]` of `boat.toml`), validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadioSettings {
    pub frequency_hz: u32,
    pub lora: LoraParams,
    pub power_dbm: i8,
    /// TCXO supply on DIO3, millivolts (one of the SX126x's steps).
    pub tcxo_mv: Option<u16>,
    /// Time on air allowed per hour (the regional duty cycle).
    pub duty_budget_us_per_hour: u64,
}

/// The SX126x's DIO3 TCXO voltages, millivolts, by register code.
pub const TCXO_MV: [u16; 8] = [1600, 1700, 1800, 2200, 2400, 2700, 3000, 3300];

/// The SX126x's LoRa bandwidths, Hz, with their register codes.
pub const BANDWIDTHS: [(u32, u8); 10] = [
    (7_810, 0x00),
    (10_420, 0x08),
    (15_630, 0x01),
    (20_830, 0x09),
    (31_250, 0x02),
    (41_670, 0x0A),
    (62_500, 0x03),
    (125_000, 0x04),
    (250_000, 0x05),
    (500_000, 0x06),
];

impl RadioSettings {
    /// Checks each setting against what an SX1262 (and the regulations'
    /// sub-GHz bands) allow; the error is `key: why`.
    pub fn new(
        frequency_hz: u32,
        lora: LoraParams,
        power_dbm: i8,
        tcxo_mv: Option<u16>,
        duty_cycle_percent: f64,
    ) -> Result<RadioSettings, &'static str> {
        if !(150_000_000..=960_000_000).contains(&frequency_hz) {
            return Err("frequency_hz: not in the SX126x's 150–960 MHz");
        }
        if !(5..=12).contains(&lora.spreading_factor) {
            return Err("spreading_factor: not in 5..=12");
        }
        if !BANDWIDTHS.iter().any(|&(bw, _)| bw == lora.bandwidth_hz) {
            return Err("bandwidth_hz: not a LoRa bandwidth (7810 … 125000, 250000, 500000)");
        }
        if !(1..=4).contains(&lora.coding_rate) {
            return Err("coding_rate: not in 1..=4 (4/5 … 4/8)");
        }
        if !(-9..=22).contains(&power_dbm) {
            return Err("power_dbm: not in the SX1262's -9..=22 dBm");
        }
        if tcxo_mv.is_some_and(|mv| !TCXO_MV.contains(&mv)) {
            return Err("tcxo_mv: not one of 1600, 1700, 1800, 2200, 2400, 2700, 3000, 3300");
        }
        if !(duty_cycle_percent > 0.0 && duty_cycle_percent <= 100.0) {
            return Err("duty_cycle_percent: not in (0, 100]");
        }
        Ok(RadioSettings {
            frequency_hz,
            lora,
            power_dbm,
            tcxo_mv,
            duty_budget_us_per_hour: (3_600_000_000.0 * duty_cycle_percent / 100.0) as u64,
        })
    }
}
