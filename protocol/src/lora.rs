//! LoRa time on air (Semtech AN1200.13 / SX1276 datasheet §4.1.1.7), in
//! integer arithmetic so it is exact and `no_std`. The simulator's channel
//! model and the boat's duty-cycle governor both use this one function.

use core::time::Duration;

/// The modulation settings that decide how long a frame is on air.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoraParams {
    /// Spreading factor, 6..=12.
    pub spreading_factor: u8,
    /// Bandwidth in Hz (125 000, 250 000, 500 000).
    pub bandwidth_hz: u32,
    /// Coding rate 4/(4 + `coding_rate`), 1..=4.
    pub coding_rate: u8,
    /// Programmed preamble length in symbols (8 for LoRaWAN).
    pub preamble_symbols: u16,
    pub explicit_header: bool,
    pub crc: bool,
}

impl LoraParams {
    /// The LoRaWAN-like settings we use by default: 125 kHz, CR 4/5,
    /// 8-symbol preamble, explicit header, CRC on.
    pub const fn eu868(spreading_factor: u8) -> Self {
        LoraParams {
            spreading_factor,
            bandwidth_hz: 125_000,
            coding_rate: 1,
            preamble_symbols: 8,
            explicit_header: true,
            crc: true,
        }
    }

    /// Low data rate optimisation, mandated when a symbol lasts ≥ 16 ms.
    pub const fn low_data_rate_optimize(&self) -> bool {
        // Tsym = 2^SF / BW >= 16 ms  <=>  2^SF * 1000 >= 16 * BW
        (1u64 << self.spreading_factor) * 1000 >= 16 * self.bandwidth_hz as u64
    }

    /// Time on air of a `payload_len`-byte frame.
    pub fn airtime(&self, payload_len: usize) -> Duration {
        let sf = i64::from(self.spreading_factor);
        let de = i64::from(self.low_data_rate_optimize());
        let ih = i64::from(!self.explicit_header);
        let crc = i64::from(self.crc);
        let numerator = 8 * payload_len as i64 - 4 * sf + 28 + 16 * crc - 20 * ih;
        let denominator = 4 * (sf - 2 * de);
        let blocks = if numerator > 0 {
            (numerator + denominator - 1) / denominator
        } else {
            0
        };
        let payload_symbols = 8 + blocks * (i64::from(self.coding_rate) + 4);
        // In quarter symbols: the preamble adds 4.25 symbols.
        let quarter_symbols = 4 * i64::from(self.preamble_symbols) + 17 + 4 * payload_symbols;
        let nanos = quarter_symbols as u64 * (1u64 << self.spreading_factor) * 1_000_000_000
            / (4 * u64::from(self.bandwidth_hz));
        Duration::from_nanos(nanos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_bytes_at_sf9_is_164_9_ms() {
        let t = LoraParams::eu868(9).airtime(16);
        assert_eq!(t, Duration::from_micros(164_864));
    }

    /// 16 bytes at SF12 take about 1.3 s on air (40.25 symbols of
    /// 32.768 ms, low data rate optimisation on).
    #[test]
    fn sixteen_bytes_at_sf12_is_1_3_s() {
        assert!(LoraParams::eu868(12).low_data_rate_optimize());
        assert_eq!(
            LoraParams::eu868(12).airtime(16),
            Duration::from_micros(1_318_912)
        );
    }

    /// Worked by hand: SF7, 16 bytes → ceil(144/28) = 6 blocks of 5 symbols,
    /// 8 + 30 + 12.25 = 50.25 symbols of 1.024 ms.
    #[test]
    fn sixteen_bytes_at_sf7_by_hand() {
        assert!(!LoraParams::eu868(7).low_data_rate_optimize());
        assert_eq!(
            LoraParams::eu868(7).airtime(16),
            Duration::from_micros(51_456)
        );
    }

    /// Worked by hand: the 17-byte Report (version 2) fills the same
    /// symbol blocks as the 16-byte one did at every spreading factor, e.g.
    /// SF9: 8·17 − 36 + 28 + 16 = 144 bits, exactly 4 blocks of 36;
    /// SF12: 132 bits, ceil(132/40) = 4 blocks, as for 124 bits.
    #[test]
    fn the_radio_byte_costs_no_air_time() {
        for sf in 7..=12 {
            let p = LoraParams::eu868(sf);
            assert_eq!(p.airtime(17), p.airtime(16), "SF{sf}");
        }
        assert_eq!(
            LoraParams::eu868(9).airtime(17),
            Duration::from_micros(164_864)
        );
    }

    /// Worked by hand from the datasheet formula: SF7, 16 bytes, implicit
    /// header, no CRC → 8·16 − 28 + 28 + 0 − 20 = 108 bits, ceil(108/28) = 4
    /// blocks of 5 symbols, 8 + 20 + 12.25 = 40.25 symbols of 1.024 ms.
    #[test]
    fn sixteen_bytes_at_sf7_without_header_or_crc_by_hand() {
        let bare = LoraParams {
            explicit_header: false,
            crc: false,
            ..LoraParams::eu868(7)
        };
        assert_eq!(bare.airtime(16), Duration::from_micros(41_216));
    }

    #[test]
    fn low_data_rate_optimisation_starts_at_16_ms_symbols() {
        assert!(!LoraParams::eu868(10).low_data_rate_optimize());
        assert!(LoraParams::eu868(11).low_data_rate_optimize());
        let wide = LoraParams {
            bandwidth_hz: 250_000,
            ..LoraParams::eu868(12)
        };
        assert!(wide.low_data_rate_optimize());
    }

    #[test]
    fn airtime_grows_with_length_and_spreading_factor() {
        for sf in 7..=12 {
            let p = LoraParams::eu868(sf);
            assert!(p.airtime(51) > p.airtime(16));
            if sf < 12 {
                assert!(LoraParams::eu868(sf + 1).airtime(16) > p.airtime(16));
            }
        }
    }
}
