//! Opening the boat's real links on Linux: UDP datagrams, a LoRa modem on a
//! serial port, an SX126x on spidev + GPIO character devices
//! (`linux-embedded-hal`). Each error names the `boat.toml` key it came from.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::Path;

use linux_embedded_hal::gpio_cdev::{Chip, LineRequestFlags};
use linux_embedded_hal::spidev::{SpiModeFlags, SpidevOptions};
use linux_embedded_hal::{CdevPin, Delay, SpidevDevice};
use protocol::MAX_FRAME_LEN;
use serialport::SerialPort;

use crate::no_heap::ports::{self, ErrorKind, ErrorType, Radio};
use crate::no_heap::radio::sx126x::Sx126x;
use crate::no_heap::radio::{DutyCycle, RadioSettings, UartModem};

/// A link of `boat.toml` that could not be opened: its key, the value
/// given (a device, an address, a line), and why.
#[derive(Debug, thiserror::Error)]
#[error("{key}{}: {cause}", if value.is_empty() { String::new() } else { format!(" {value}") })]
pub struct LinkError {
    pub key: &'static str,
    pub value: String,
    pub cause: String,
}

fn refused(key: &'static str, value: impl std::fmt::Display) -> impl FnOnce(String) -> LinkError {
    let value = value.to_string();
    move |cause| LinkError { key, value, cause }
}

/// Frames as UDP datagrams to a fixed set of peers.
pub struct UdpRadio {
    socket: UdpSocket,
    peers: Vec<SocketAddr>,
    pub send_errors: u32,
}

impl UdpRadio {
    pub fn open(bind: &str, peers: &[String]) -> Result<UdpRadio, LinkError> {
        let value = format!("{bind:?}");
        let socket =
            UdpSocket::bind(bind).map_err(|e| refused("link.bind", &value)(e.to_string()))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| refused("link.bind", &value)(e.to_string()))?;
        socket
            .set_broadcast(true)
            .map_err(|e| refused("link.bind", &value)(e.to_string()))?;
        let mut addrs = Vec::new();
        for p in peers {
            let a = p
                .to_socket_addrs()
                .ok()
                .and_then(|mut a| a.next())
                .ok_or_else(|| refused("link.peers", format!("{p:?}"))("not an address".into()))?;
            addrs.push(a);
        }
        Ok(UdpRadio {
            socket,
            peers: addrs,
            send_errors: 0,
        })
    }

    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.socket.local_addr().ok()
    }
}

/// A datagram that did not go out, with the socket's error.
#[derive(Debug)]
pub struct UdpError(pub std::io::Error);

impl ports::Error for UdpError {
    fn kind(&self) -> ErrorKind {
        match self.0.kind() {
            std::io::ErrorKind::InvalidInput => ErrorKind::TooLong,
            _ => ErrorKind::Link,
        }
    }
}

impl ErrorType for UdpRadio {
    type Error = UdpError;
}

impl Radio for UdpRadio {
    /// Sends to every peer; the first failure is returned (after trying
    /// the rest), each is counted.
    fn transmit(&mut self, _now_ms: u64, frame: &[u8]) -> Result<(), UdpError> {
        let mut first = None;
        for p in &self.peers {
            if let Err(e) = self.socket.send_to(frame, p) {
                self.send_errors += 1;
                first.get_or_insert(UdpError(e));
            }
        }
        first.map_or(Ok(()), Err)
    }

    fn receive(
        &mut self,
        _now_ms: u64,
        buf: &mut [u8; MAX_FRAME_LEN],
    ) -> Result<Option<usize>, UdpError> {
        let mut datagram = [0u8; 2048];
        loop {
            let n = match self.socket.recv_from(&mut datagram) {
                Ok((n, _)) => n,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(None),
                Err(e) => return Err(UdpError(e)),
            };
            // A datagram longer than a frame is not one of ours.
            if n <= MAX_FRAME_LEN {
                buf[..n].copy_from_slice(&datagram[..n]);
                return Ok(Some(n));
            }
        }
    }
}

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

#[cfg(feature = "drive")]
mod counters {
    use crate::boat::assemble::BoatRadio;

    impl BoatRadio for super::UdpRadio {
        fn counters(&self) -> String {
            format!("udp send errors {}", self.send_errors)
        }
    }

    impl<U> BoatRadio for crate::no_heap::radio::UartModem<U>
    where
        U: embedded_io::Read + embedded_io::ReadReady + embedded_io::Write,
    {
        fn counters(&self) -> String {
            format!("{:?}", self.stats)
        }
    }

    impl BoatRadio for super::LinuxSx126x {
        fn counters(&self) -> String {
            format!("{:?}", self.stats)
        }
    }
}
