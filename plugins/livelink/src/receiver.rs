//! The non-blocking UDP receiver: datagrams in, checked and ordered
//! [`Received`] packets out, never waiting.

use std::collections::VecDeque;
use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};

use crate::packet::{self, FrameTime, MAX_PACKET_BYTES, Packet, PacketError};

/// How a [`Receiver`] listens and what it keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct ReceiverOptions {
    /// Where to listen. Live Link Face sends to port 11111; port 0 asks the
    /// system for a free one ([`Receiver::local_addr`] tells which).
    pub bind: SocketAddr,
    /// The most packets held between two reads; when more arrive, the
    /// oldest are dropped (the newest wins). At least 1.
    pub queue: usize,
    /// The most datagrams one [`Receiver::poll`] takes from the socket, so a
    /// flood cannot keep it from returning. At least `queue`.
    pub read_budget: usize,
    /// Only this subject's packets (others are counted and ignored).
    pub subject: Option<String>,
    /// A packet this many seconds or more older than the last one starts
    /// the stream again (the app was restarted, or its time of day passed
    /// midnight) instead of being dropped as late.
    pub restart_after_s: f64,
}

impl Default for ReceiverOptions {
    fn default() -> Self {
        ReceiverOptions {
            bind: SocketAddr::from(([127, 0, 0, 1], crate::DEFAULT_PORT)),
            queue: 8,
            read_budget: 1024,
            subject: None,
            restart_after_s: 2.0,
        }
    }
}

/// What a receiver has seen so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Datagrams read from the socket.
    pub datagrams: u64,
    /// Packets accepted into the queue.
    pub accepted: u64,
    /// Malformed datagrams (not Live Link packets), dropped.
    pub malformed: u64,
    /// Packets whose frame time is not after the last accepted one's (late
    /// or repeated), dropped.
    pub late: u64,
    /// Accepted packets dropped from a full queue before being read.
    pub overflowed: u64,
    /// Packets of another subject than the one asked for, ignored.
    pub other_subject: u64,
    /// Times the stream started again ([`ReceiverOptions::restart_after_s`],
    /// or another device).
    pub restarts: u64,
}

impl Stats {
    /// One line for a person: every counter.
    pub fn summary(&self) -> String {
        format!(
            "{} datagrams: {} accepted, {} malformed, {} late, {} overflowed (newest kept), \
             {} of another subject, {} restarts",
            self.datagrams,
            self.accepted,
            self.malformed,
            self.late,
            self.overflowed,
            self.other_subject,
            self.restarts
        )
    }
}

/// An accepted packet and its place on the stream's clock.
#[derive(Clone, Debug, PartialEq)]
pub struct Received {
    /// The packet.
    pub packet: Packet,
    /// Microseconds since the stream's first packet, by the packets' own
    /// frame times (not arrival), increasing from packet to packet: a
    /// restart continues one frame after the last time.
    pub time_us: i64,
    /// When the datagram was read.
    pub arrived: std::time::Instant,
}

/// Why the receiver failed (not a bad packet: those are counted).
#[derive(Debug, thiserror::Error)]
pub enum ReceiverError {
    /// The address could not be bound (in use, not local, no permission).
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The socket failed while reading.
    #[error("reading the Live Link socket on {addr}: {source}")]
    Read {
        /// The address listened on.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
}

/// The stream's clock: the last accepted time and how it maps to `time_us`.
#[derive(Clone, Debug)]
struct Clock {
    device_id: String,
    /// The last accepted frame time, in seconds.
    last_s: f64,
    /// Its `time_us`.
    last_us: i64,
    /// `time_us` = `base_us` + (t − `epoch_s`) · 1e6.
    epoch_s: f64,
    base_us: i64,
}

/// A Live Link Face receiver on a non-blocking UDP socket.
///
/// [`Receiver::poll`] reads what the socket holds (at most
/// [`ReceiverOptions::read_budget`] datagrams), drops what is malformed,
/// late or of another subject (counting each in [`Stats`]), keeps at most
/// [`ReceiverOptions::queue`] packets (the newest), and returns the oldest
/// kept one, or `None` at once when there is none.
#[derive(Debug)]
pub struct Receiver {
    socket: UdpSocket,
    addr: SocketAddr,
    options: ReceiverOptions,
    queue: VecDeque<Received>,
    /// Packets given back by the reader, reused so that steady streaming
    /// allocates nothing.
    spare: Vec<Packet>,
    buffer: Box<[u8]>,
    clock: Option<Clock>,
    stats: Stats,
    last_error: Option<PacketError>,
}

impl Receiver {
    /// Binds the socket (non-blocking).
    pub fn bind(options: ReceiverOptions) -> Result<Receiver, ReceiverError> {
        let bind_error = |source| ReceiverError::Bind {
            addr: options.bind,
            source,
        };
        let socket = UdpSocket::bind(options.bind).map_err(bind_error)?;
        socket.set_nonblocking(true).map_err(bind_error)?;
        let addr = socket.local_addr().map_err(bind_error)?;
        let queue = options.queue.max(1);
        let options = ReceiverOptions {
            queue,
            read_budget: options.read_budget.max(queue),
            ..options
        };
        Ok(Receiver {
            socket,
            addr,
            queue: VecDeque::with_capacity(queue),
            spare: Vec::with_capacity(queue + 1),
            // One byte more than the largest packet: a datagram that fills
            // it is too long (the rest was cut off by the system).
            buffer: vec![0; MAX_PACKET_BYTES + 1].into_boxed_slice(),
            options,
            clock: None,
            stats: Stats::default(),
            last_error: None,
        })
    }

    /// The address listened on (with the port the system chose for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Why the last malformed datagram was refused.
    pub fn last_error(&self) -> Option<&PacketError> {
        self.last_error.as_ref()
    }

    /// The next packet, or `None` when none is waiting. Never blocks.
    pub fn poll(&mut self) -> Result<Option<Received>, ReceiverError> {
        self.read_socket()?;
        Ok(self.queue.pop_front())
    }

    /// Hands a packet back for its buffers to be reused.
    pub fn recycle(&mut self, packet: Packet) {
        if self.spare.len() < self.options.queue + 1 {
            self.spare.push(packet);
        }
    }

    fn read_socket(&mut self) -> Result<(), ReceiverError> {
        for _ in 0..self.options.read_budget {
            let len = match self.socket.recv_from(&mut self.buffer) {
                Ok((len, _from)) => len,
                Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(()),
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                // On some systems an ICMP "port unreachable" for an earlier
                // send surfaces on the next receive; it says nothing about
                // what arrives.
                Err(e) if e.kind() == ErrorKind::ConnectionReset => continue,
                Err(source) => {
                    return Err(ReceiverError::Read {
                        addr: self.addr,
                        source,
                    });
                }
            };
            let arrived = std::time::Instant::now();
            self.stats.datagrams += 1;
            self.take(len, arrived);
        }
        Ok(())
    }

    fn take(&mut self, len: usize, arrived: std::time::Instant) {
        let mut packet = self.spare.pop().unwrap_or_else(empty_packet);
        let parsed = if len > MAX_PACKET_BYTES {
            Err(PacketError::TooLong { len })
        } else {
            packet::parse_into(&self.buffer[..len], &mut packet)
        };
        if let Err(e) = parsed {
            self.stats.malformed += 1;
            self.last_error = Some(e);
            self.recycle(packet);
            return;
        }
        if let Some(want) = &self.options.subject
            && *want != packet.subject
        {
            self.stats.other_subject += 1;
            self.recycle(packet);
            return;
        }
        let Some(time_us) = self.place(&packet.device_id, packet.time) else {
            self.stats.late += 1;
            self.recycle(packet);
            return;
        };
        self.stats.accepted += 1;
        if self.queue.len() == self.options.queue
            && let Some(old) = self.queue.pop_front()
        {
            self.stats.overflowed += 1;
            self.recycle(old.packet);
        }
        self.queue.push_back(Received {
            packet,
            time_us,
            arrived,
        });
    }

    /// The packet's `time_us`, or `None` when it is late.
    fn place(&mut self, device_id: &str, time: FrameTime) -> Option<i64> {
        let t = time.seconds();
        let clock = match &mut self.clock {
            None => {
                self.clock = Some(Clock {
                    device_id: device_id.to_owned(),
                    last_s: t,
                    last_us: 0,
                    epoch_s: t,
                    base_us: 0,
                });
                return Some(0);
            }
            Some(c) => c,
        };
        let same_device = clock.device_id == device_id;
        if same_device && t > clock.last_s {
            let us = clock.base_us + ((t - clock.epoch_s) * 1e6).round() as i64;
            // Rounding cannot step back past the last time, but keep the
            // order even for frame times closer than a microsecond.
            let us = us.max(clock.last_us + 1);
            clock.last_s = t;
            clock.last_us = us;
            return Some(us);
        }
        if same_device && clock.last_s - t < self.options.restart_after_s {
            return None;
        }
        // Another device, or a jump far back: a new stream, placed one frame
        // after the last time so the times keep increasing.
        self.stats.restarts += 1;
        let period_us = ((time.period_s() * 1e6).round() as i64).clamp(1, 1_000_000);
        let us = clock.last_us + period_us;
        if !same_device {
            clock.device_id.clear();
            clock.device_id.push_str(device_id);
        }
        clock.last_s = t;
        clock.last_us = us;
        clock.epoch_s = t;
        clock.base_us = us;
        Some(us)
    }
}

fn empty_packet() -> Packet {
    Packet {
        version: packet::VERSION,
        device_id: String::with_capacity(40),
        subject: String::with_capacity(32),
        time: FrameTime {
            frame: 0,
            sub_frame: 0.0,
            rate_num: 60,
            rate_den: 1,
        },
        count: 0,
        values: [0.0; packet::VALUE_COUNT],
    }
}
