//! Real radios behind the [`Radio`](crate::no_heap::ports::Radio) port: a UART LoRa modem
//! (Ebyte E22 / RN2483 class in transparent mode: frames COBS-framed over
//! `embedded-io`), an SX126x on SPI ([`sx126x`], embedded-hal 1.0), their
//! settings ([`RadioSettings`]), and the duty-cycle governor every
//! transmission goes through, using the same time-on-air function as the
//! simulator (`protocol::lora`).

mod duty_cycle;
mod settings;
pub mod sx126x;
mod uart;

pub use duty_cycle::DutyCycle;
pub use settings::{BANDWIDTHS, RadioSettings, TCXO_MV};
pub use uart::{UartError, UartModem, UartStats};
