//! Opening the boat's radio links: UDP datagrams (any `std` build) and,
//! with `linux-hal` ([`linux`]), a LoRa modem on a serial port and an
//! SX126x on spidev + GPIO character devices (`linux-embedded-hal`). Each
//! error names the `boat.toml` key it came from.

#[cfg(feature = "linux-hal")]
mod linux;

#[cfg(feature = "linux-hal")]
pub use linux::{LinuxSx126x, SerialIo, open_sx126x, open_uart_modem};

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};

use protocol::MAX_FRAME_LEN;

use crate::no_heap::ports::{self, ErrorKind, ErrorType, Radio};

/// A link of `boat.toml` that could not be opened: its key, the value
/// given (a device, an address, a line), and why.
#[derive(Debug, thiserror::Error)]
#[error("{key}{}: {cause}", if value.is_empty() { String::new() } else { format!(" {value}") })]
pub struct LinkError {
    pub key: &'static str,
    pub value: String,
    pub cause: String,
}

pub(crate) fn refused(
    key: &'static str,
    value: impl std::fmt::Display,
) -> impl FnOnce(String) -> LinkError {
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

#[cfg(feature = "drive")]
mod counters {
    use crate::boat::ports::BoatRadio;

    impl BoatRadio for super::UdpRadio {
        fn counters(&self) -> String {
            format!("udp send errors {}", self.send_errors)
        }
    }

    #[cfg(feature = "linux-hal")]
    impl<U> BoatRadio for crate::no_heap::radio::UartModem<U>
    where
        U: embedded_io::Read + embedded_io::ReadReady + embedded_io::Write,
    {
        fn counters(&self) -> String {
            format!("{:?}", self.stats)
        }
    }

    #[cfg(feature = "linux-hal")]
    impl BoatRadio for super::LinuxSx126x {
        fn counters(&self) -> String {
            format!("{:?}", self.stats)
        }
    }
}
