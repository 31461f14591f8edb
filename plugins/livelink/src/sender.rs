//! A Live Link Face sender written from the packet layout: what the tests
//! and the benchmark stream to a receiver with, and a stand-in for the app
//! when there is no phone.

use std::net::{SocketAddr, UdpSocket};

use crate::packet::{self, EncodeError, FrameTime, Packet, VALUE_COUNT};

/// Why a send failed.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    /// The packet cannot be encoded.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// The socket failed.
    #[error("sending to {to}: {source}")]
    Io {
        /// The receiver's address.
        to: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
}

/// Sends packets of one device and subject to one address, numbering the
/// frames at a fixed rate.
#[derive(Debug)]
pub struct Sender {
    socket: UdpSocket,
    to: SocketAddr,
    device_id: String,
    subject: String,
    rate_num: i32,
    rate_den: i32,
    buffer: Vec<u8>,
}

impl Sender {
    /// A sender from an unspecified local port (on the loopback interface
    /// when `to` is loopback) to `to`, at `rate_num / rate_den` frames a
    /// second.
    pub fn new(
        to: SocketAddr,
        device_id: &str,
        subject: &str,
        rate_num: i32,
        rate_den: i32,
    ) -> std::io::Result<Sender> {
        let local: SocketAddr = match to {
            SocketAddr::V4(a) if a.ip().is_loopback() => ([127, 0, 0, 1], 0).into(),
            SocketAddr::V4(_) => ([0, 0, 0, 0], 0).into(),
            SocketAddr::V6(a) if a.ip().is_loopback() => (std::net::Ipv6Addr::LOCALHOST, 0).into(),
            SocketAddr::V6(_) => (std::net::Ipv6Addr::UNSPECIFIED, 0).into(),
        };
        Ok(Sender {
            socket: UdpSocket::bind(local)?,
            to,
            device_id: device_id.to_owned(),
            subject: subject.to_owned(),
            rate_num,
            rate_den,
            buffer: Vec::with_capacity(packet::MAX_PACKET_BYTES),
        })
    }

    /// The packet of frame `frame` with `values` ([`packet::NAMES`] order).
    pub fn packet(&self, frame: i32, values: [f32; VALUE_COUNT]) -> Packet {
        Packet::new(
            &self.device_id,
            &self.subject,
            FrameTime {
                frame,
                sub_frame: 0.0,
                rate_num: self.rate_num,
                rate_den: self.rate_den,
            },
            values,
        )
    }

    /// Sends frame `frame` with `values`.
    pub fn send_frame(&mut self, frame: i32, values: [f32; VALUE_COUNT]) -> Result<(), SendError> {
        let p = self.packet(frame, values);
        self.send(&p)
    }

    /// Sends `packet` as it is.
    pub fn send(&mut self, packet: &Packet) -> Result<(), SendError> {
        self.buffer.clear();
        packet::encode(packet, &mut self.buffer)?;
        let bytes = std::mem::take(&mut self.buffer);
        let r = self.send_bytes(&bytes);
        self.buffer = bytes;
        r
    }

    /// Sends any bytes (a test's malformed datagram).
    pub fn send_bytes(&self, bytes: &[u8]) -> Result<(), SendError> {
        self.socket
            .send_to(bytes, self.to)
            .map(|_| ())
            .map_err(|source| SendError::Io {
                to: self.to,
                source,
            })
    }
}
