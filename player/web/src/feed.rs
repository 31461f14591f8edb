//! An FBA stream played as its bytes arrive: [`FbaFeed`].
//!
//! A stream from `facekit serve` comes in records of a few frames each; the
//! page hands each record's bytes to the feed, which decodes only the frames
//! they complete (keeping the decoder's prediction state and clock, and the
//! timeline's running state, between records) and appends them to the
//! player's sequence. Nothing is decoded twice, so a long live stream costs
//! the same per frame at its end as at its start (loading the whole stream
//! again at every record cost its length each time).
//!
//! A frame is complete once the next group of frames has begun: each group
//! opens with a byte-aligned plane start code (`00 00 01 BB`), and the
//! frames before it decode as in the whole stream (the arithmetic decoder's
//! look-ahead meets that start code, as there). The frames of the last
//! group wait for the next one, or for the stream's end.

use fap_codec::fba::Decoder;
use fap_source::StreamInfo;
use player::{Step, Timeline};

use crate::{Frames, MAX_SEQUENCE_FRAMES, Player, WebError};

/// An FBA stream decoded as it arrives into a [`Player`]'s sequence.
#[derive(Default)]
pub struct FbaFeed {
    /// The first bytes, until the object start code (4 bytes) is whole.
    head: Vec<u8>,
    decoder: Option<Decoder<Vec<u8>>>,
    /// Bytes given so far, the last 3 of them (a start code may straddle
    /// two pushes), and where the last plane start code begins (the frames
    /// before it are complete).
    len: usize,
    tail: Vec<u8>,
    last_group: usize,
    /// Frames decoded so far.
    decoded: usize,
    /// Its source holds the frames not taken yet (the same source type as
    /// a file's: one copy of the timeline's code in the page's wasm).
    timeline: Option<Timeline<Frames>>,
}

impl FbaFeed {
    /// Decodes the frames that `bytes` (the stream's next bytes, any cut)
    /// complete, and appends them to `player`'s sequence, which this feed
    /// began: the first push replaces the player's sequence. `end`: these
    /// are the stream's last bytes (a stream cut short is an error then).
    /// Returns how many of the stream's frames these bytes completed.
    pub fn push(
        &mut self,
        player: &mut Player,
        bytes: &[u8],
        end: bool,
    ) -> Result<usize, WebError> {
        if self.len == 0 {
            player.times.clear();
            player.states.clear();
            player.duration_s = 0.0;
        }
        // The last plane start code among the new bytes and the 3 before.
        let from = self.len - self.tail.len();
        self.tail.extend_from_slice(bytes);
        if let Some(i) = self.tail.windows(4).rposition(|w| w == [0, 0, 1, 0xBB]) {
            self.last_group = from + i;
        }
        self.tail.drain(..self.tail.len().saturating_sub(3));
        self.len += bytes.len();
        match self.decoder.as_mut() {
            Some(d) => d.append(bytes)?,
            None => {
                self.head.extend_from_slice(bytes);
                if self.head.len() < 4 && !end {
                    return Ok(0);
                }
                self.decoder = Some(Decoder::new(std::mem::take(&mut self.head))?);
            }
        }
        let d = self.decoder.as_mut().expect("opened above");
        let mut frames = Vec::new();
        if end {
            while let Some(f) = d.next_frame()? {
                frames.push(f);
            }
        } else {
            while (d.bit_position().div_ceil(8) as usize) < self.last_group {
                match d.next_frame()? {
                    Some(f) => frames.push(f),
                    None => break,
                }
            }
        }
        let before = self.decoded;
        self.decoded += frames.len();
        if self.timeline.is_none() {
            if frames.is_empty() && !end {
                return Ok(0);
            }
            let (fps_num, fps_den) = d
                .params()
                .map_or((25, 1), |p| (p.fps_num.max(1), p.fps_den.max(1)));
            let info = StreamInfo {
                fps_num,
                fps_den,
                duration_us: None,
            };
            player.fps = info.fps();
            self.timeline = Some(Timeline::at_source_rate(Frames {
                info,
                frames: Vec::new().into_iter(),
                more: true,
            })?);
        }
        let t = self.timeline.as_mut().expect("made above");
        // The timeline took every frame before (it stopped at Pending).
        let q = t.source_mut();
        q.frames = frames.into_iter();
        q.more = !end;
        while let Step::Frame(f) = t.step()? {
            if player.states.len() >= MAX_SEQUENCE_FRAMES {
                return Err(WebError::TooLong);
            }
            player.times.push(f.time_us);
            player.states.push(f.state);
        }
        // As a whole stream loaded at once: to the last frame's end.
        let info = t.info();
        let period_us = 1_000_000 * i64::from(info.fps_den) / i64::from(info.fps_num);
        player.duration_s = player
            .times
            .last()
            .map_or(0.0, |&t| (t + period_us) as f64 * 1e-6);
        Ok(self.decoded - before)
    }
}
