//! The Linux radio links (feature `linux-hal`): a LoRa modem on a serial
//! port (`serialport`) and an SX126x on spidev + GPIO character devices
//! (`linux-embedded-hal`).

use std::path::Path;

use linux_embedded_hal::gpio_cdev::{Chip, LineRequestFlags};
use linux_embedded_hal::spidev::{SpiModeFlags, SpidevOptions};
use linux_embedded_hal::{CdevPin, Delay, SpidevDevice};
use serialport::SerialPort;

use super::{LinkError, refused};
use crate::no_heap::radio::sx126x::Sx126x;
use crate::no_heap::radio::{DutyCycle, RadioSettings, UartModem};

/// A serial port as `embedded-io` (what [`UartModem`] speaks).
pub struct SerialIo(pub serialport::TTYPort);

impl embedded_io::ErrorType for SerialIo {
    type Error = std::io::Error;
}

impl embedded_io::Read for SerialIo {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, std::io::Error> {
        std::io::Read::read(&mut self.0, buf)
    }
}

impl embedded_io::ReadReady for SerialIo {
    fn read_ready(&mut self) -> Result<bool, std::io::Error> {
        self.0
            .bytes_to_read()
            .map(|n| n > 0)
            .map_err(std::io::Error::other)
    }
}

impl embedded_io::Write for SerialIo {
    fn write(&mut self, buf: &[u8]) -> Result<usize, std::io::Error> {
        std::io::Write::write(&mut self.0, buf)
    }
    fn flush(&mut self) -> Result<(), std::io::Error> {
        std::io::Write::flush(&mut self.0)
    }
}

/// The LoRa modem on `device` at `baud`.
pub fn open_uart_modem(
    device: &Path,
    baud: u32,
    settings: &RadioSettings,
) -> Result<UartModem<SerialIo>, LinkError> {
    let port = serialport::new(device.to_string_lossy(), baud)
        .timeout(std::time::Duration::from_millis(50))
        .open_native()
        .map_err(|e| refused("link.device", device.display())(e.to_string()))?;
    Ok(UartModem::new(
        SerialIo(port),
        DutyCycle::for_settings(settings),
    ))
}

/// The SX126x on Linux devices.
pub type LinuxSx126x = Sx126x<SpidevDevice, CdevPin, CdevPin, CdevPin, Delay>;

/// Opens and initialises an SX126x: `spi` (`/dev/spidevB.C`, mode 0,
/// 8 MHz) and the BUSY, DIO1 and NRESET lines of `gpio_chip`.
pub fn open_sx126x(
    spi: &Path,
    gpio_chip: &Path,
    lines: [u32; 3],
    settings: RadioSettings,
) -> Result<LinuxSx126x, LinkError> {
    let mut dev =
        SpidevDevice::open(spi).map_err(|e| refused("link.spi", spi.display())(e.to_string()))?;
    let options = SpidevOptions::new()
        .bits_per_word(8)
        .max_speed_hz(8_000_000)
        .mode(SpiModeFlags::SPI_MODE_0)
        .build();
    dev.configure(&options)
        .map_err(|e| refused("link.spi", spi.display())(e.to_string()))?;
    let mut chip = Chip::new(gpio_chip)
        .map_err(|e| refused("link.gpio_chip", gpio_chip.display())(e.to_string()))?;
    let mut pin = |key: &'static str, line: u32, flags: LineRequestFlags, value: u8| {
        chip.get_line(line)
            .and_then(|l| l.request(flags, value, "lakepatrol"))
            .and_then(CdevPin::new)
            .map_err(|e| refused(key, line)(e.to_string()))
    };
    let [busy, dio1, reset] = lines;
    let busy = pin("link.busy_line", busy, LineRequestFlags::INPUT, 0)?;
    let dio1 = pin("link.dio1_line", dio1, LineRequestFlags::INPUT, 0)?;
    let reset = pin("link.reset_line", reset, LineRequestFlags::OUTPUT, 1)?;
    let mut radio = Sx126x::new(dev, busy, dio1, reset, Delay, settings);
    radio
        .init()
        .map_err(|e| refused("link", format!("(sx126x on {})", spi.display()))(e.to_string()))?;
    Ok(radio)
}
