//! The live source: a [`Receiver`] whose packets become FAP frames through
//! fap-tracking's ARKit mapping.

use fap_plugin::{FapFrame, FapSource, Pull, SourceError, StreamInfo};
use fap_tracking::arkit::ArkitMapping;

use crate::packet::{BLENDSHAPE_COUNT, Packet};
use crate::receiver::{Receiver, ReceiverError, Stats};

/// Which of a packet's angles drive FAPs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Angles {
    /// `HeadYaw, HeadPitch, HeadRoll` -> FAPs 48-50 (the app sends 0 when
    /// head rotation is not streamed, which holds the head still).
    pub head: bool,
    /// Each eye's yaw and pitch -> FAPs 23-26 (the eyeLook* shapes then
    /// move only the eyelids).
    pub eyes: bool,
}

impl Default for Angles {
    fn default() -> Self {
        Angles {
            head: true,
            eyes: true,
        }
    }
}

/// Live Link Face packets as a [`FapSource`]: [`Pull::Pending`] until a
/// packet is there, a frame per accepted packet (stamped with the
/// packet's own frame time from the stream's first packet), never
/// [`Pull::End`] (a live stream ends when its player stops it: `facekit
/// play --duration`).
#[derive(Debug)]
pub struct LiveLinkSource {
    receiver: Receiver,
    mapping: ArkitMapping,
    angles: Angles,
    fps: (u32, u32),
    clamped: u64,
    frames: u64,
}

impl LiveLinkSource {
    /// A source over `receiver` at a nominal `fps` (the rate [`StreamInfo`]
    /// reports; the frames carry their own times).
    pub fn new(receiver: Receiver, mapping: ArkitMapping, angles: Angles, fps: (u32, u32)) -> Self {
        LiveLinkSource {
            receiver,
            mapping,
            angles,
            fps,
            clamped: 0,
            frames: 0,
        }
    }

    /// The receiver (its address, counters, last refused packet).
    pub fn receiver(&self) -> &Receiver {
        &self.receiver
    }

    /// The receiver's counters.
    pub fn stats(&self) -> Stats {
        self.receiver.stats()
    }

    /// Blendshape weights outside [0, 1] clamped so far (ARKit overshoots a
    /// little: 1.003 is seen).
    pub fn clamped(&self) -> u64 {
        self.clamped
    }

    /// Frames given so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// One line for a person: the receiver's counters and the clamping.
    pub fn summary(&self) -> String {
        format!(
            "{} frames from {}; {} blendshape weights clamped to [0, 1]",
            self.frames,
            self.receiver.stats().summary(),
            self.clamped
        )
    }

    /// The FAP frame of one packet (time 0; the caller stamps it).
    pub fn frame_of(&mut self, packet: &Packet) -> FapFrame {
        let mut weights = [0.0f32; BLENDSHAPE_COUNT];
        for (w, &v) in weights.iter_mut().zip(&packet.values) {
            let c = v.clamp(0.0, 1.0);
            if c != v {
                self.clamped += 1;
            }
            *w = c;
        }
        // The angles are there only when the packet carried them.
        let has = |n: usize| usize::from(packet.count) >= n;
        let v = &packet.values;
        let head = (self.angles.head && has(55)).then(|| [v[52], v[53], v[54]]);
        let eyes = (self.angles.eyes && has(60)).then(|| [v[55], v[56], v[58], v[59]]);
        self.mapping.map(&weights, head, eyes)
    }
}

fn receiver_error(e: ReceiverError) -> SourceError {
    let kind = match &e {
        ReceiverError::Bind { source, .. } | ReceiverError::Read { source, .. } => source.kind(),
    };
    SourceError::Io(std::io::Error::new(kind, e.to_string()))
}

impl FapSource for LiveLinkSource {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: self.fps.0,
            fps_den: self.fps.1,
            duration_us: None,
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        let malformed = self.receiver.stats().malformed;
        let received = self.receiver.poll().map_err(receiver_error)?;
        if malformed == 0
            && self.receiver.stats().malformed > 0
            && let Some(e) = self.receiver.last_error()
        {
            // The first one says what is arriving; the rest are counted.
            fap_plugin::log::warn(&format!(
                "dropping a datagram that is not a Live Link Face packet: {e} (further ones are counted)"
            ));
        }
        let Some(received) = received else {
            return Ok(Pull::Pending);
        };
        let mut frame = self.frame_of(&received.packet);
        frame.time_us = received.time_us;
        self.receiver.recycle(received.packet);
        self.frames += 1;
        Ok(Pull::Frame(frame))
    }
}
