//! [`TrackingSource`]: a tracker file as a [`FapSource`], through its
//! mapping and the clean-up, in the order hold -> calibrate -> filter ->
//! map.

use std::collections::VecDeque;

use fap_plugin::{FapFrame, FapSource, Pull, SourceError, StreamInfo};

use crate::arkit::ArkitMapping;
use crate::cleanup::{
    CalibrationConfig, ChannelSummary, OneEuro, OneEuroConfig, SummaryBuilder, mean_of,
    subtract_neutral,
};
use crate::openface::ChannelMap;
use crate::read::{Channel, ReadError, Sample, TrackReader};

/// How a reader's channels become FAPs.
#[derive(Clone, Debug)]
pub enum Mapper {
    /// The 59 channels of [`crate::blendshapes::arkit_channels`] through an
    /// ARKit mapping; head and eye angles are passed when the file has them.
    Arkit(ArkitMapping),
    /// Per-channel gains (OpenFace's AUs and angles).
    Channels(ChannelMap),
}

impl Mapper {
    fn map(&self, channels: &[Channel], values: &[f32]) -> FapFrame {
        match self {
            Mapper::Arkit(m) => {
                let mut weights = [0.0f32; 52];
                weights.copy_from_slice(&values[..52]);
                let has = |r: std::ops::Range<usize>| channels[r].iter().any(|c| c.present);
                let head = has(52..55).then(|| [values[52], values[53], values[54]]);
                let eyes = has(55..59).then(|| [values[55], values[56], values[57], values[58]]);
                m.map(&weights, head, eyes)
            }
            Mapper::Channels(m) => m.map(values),
        }
    }
}

/// Opens the file again from its start (for seeking and for the first
/// pass that counts frames).
pub type Reopen = Box<dyn Fn() -> Result<Box<dyn TrackReader>, SourceError> + Send>;

/// A reader's error as the source's: malformed input keeps the typed cause.
pub fn source_error(e: ReadError) -> SourceError {
    match e {
        ReadError::Io { file, source } => SourceError::Io(std::io::Error::new(
            source.kind(),
            format!("{file}: {source}"),
        )),
        e => SourceError::malformed(e),
    }
}

/// One pass over a reader: its [`ChannelSummary`].
pub fn scan(reader: &mut dyn TrackReader) -> Result<ChannelSummary, ReadError> {
    match scan_to_error(reader) {
        (summary, None) => Ok(summary),
        (_, Some(e)) => Err(e),
    }
}

/// One pass over a reader up to its end or its first error: the summary
/// of the frames before, and the error ([`ChannelSummary::error`] says it
/// too).
pub fn scan_to_error(reader: &mut dyn TrackReader) -> (ChannelSummary, Option<ReadError>) {
    let mut summary = SummaryBuilder::new(reader.channels().len());
    let error = loop {
        match reader.next_sample() {
            Ok(Some(s)) => summary.add(&s),
            Ok(None) => break None,
            Err(e) => break Some(e),
        }
    };
    let channels = reader.channels().to_vec();
    let mut summary = summary.finish(&channels, reader.clamped());
    summary.error = error.as_ref().map(ToString::to_string);
    (summary, error)
}

/// The frame rate as [`StreamInfo`] holds it: a rate within 0.5% of a whole
/// number is that number (timecodes with sub-frame noise give 30.007).
fn stream_rate(fps: Option<f64>, fallback: f64) -> (u32, u32) {
    let fps = fps.unwrap_or(fallback);
    let snapped = if (fps - fps.round()).abs() < 0.005 * fps {
        fps.round()
    } else {
        fps
    };
    StreamInfo::fps_fraction(snapped)
        .or_else(|| StreamInfo::fps_fraction(fallback))
        .unwrap_or((30, 1))
}

/// A tracker file as FAP frames. See the [module docs](self).
pub struct TrackingSource {
    reopen: Reopen,
    reader: Box<dyn TrackReader>,
    channels: Vec<Channel>,
    mapper: Mapper,
    filter_config: OneEuroConfig,
    filter: OneEuro,
    calibration: CalibrationConfig,
    neutral: Option<Vec<f32>>,
    pending: VecDeque<Sample>,
    last_good: Option<Vec<f32>>,
    info: StreamInfo,
    summary: ChannelSummary,
}

impl TrackingSource {
    /// Opens the source: one pass for the [summary](Self::summary) (frame
    /// count, duration, rate, channels that never move), then reads the
    /// calibration frames if the configuration asks for them.
    /// `fallback_fps` is the rate of a file whose frames give none.
    pub fn new(
        reopen: Reopen,
        mapper: Mapper,
        filter: OneEuroConfig,
        calibration: CalibrationConfig,
        fallback_fps: f64,
    ) -> Result<TrackingSource, SourceError> {
        filter.validate().map_err(SourceError::InvalidConfig)?;
        let mut first = reopen()?;
        // A malformed frame is reported when the stream reaches it, as a
        // streaming reader does, after the frames before it have played;
        // a file that cannot be read fails now.
        let summary = match scan_to_error(first.as_mut()) {
            (_, Some(e @ ReadError::Io { .. })) => return Err(source_error(e)),
            (summary, _) => summary,
        };
        let reader = reopen()?;
        let channels = reader.channels().to_vec();
        calibration
            .validate(&channels)
            .map_err(SourceError::InvalidConfig)?;
        let (fps_num, fps_den) = stream_rate(summary.fps, fallback_fps);
        // The last frame lasts a frame period, as in a .fap file: 150
        // frames at 30 fps play for 5 s.
        let period = (1e6 * f64::from(fps_den) / f64::from(fps_num.max(1))).round() as i64;
        let duration = if summary.frames == 0 {
            0
        } else {
            summary.duration_us.saturating_add(period)
        };
        let info = StreamInfo {
            fps_num,
            fps_den,
            duration_us: Some(duration),
        };
        let mut source = TrackingSource {
            reopen,
            filter: OneEuro::new(filter, channels.len()),
            reader,
            channels,
            mapper,
            filter_config: filter,
            calibration,
            neutral: None,
            pending: VecDeque::new(),
            last_good: None,
            info,
            summary,
        };
        source.calibrate()?;
        Ok(source)
    }

    /// Reads the neutral (the first frames, held to be sent after), or
    /// takes the given one.
    fn calibrate(&mut self) -> Result<(), SourceError> {
        if self.calibration.neutral_frames > 0 {
            let mut first = Vec::new();
            while first.iter().filter(|s: &&Sample| s.good).count()
                < self.calibration.neutral_frames
            {
                match self.reader.next_sample().map_err(source_error)? {
                    Some(s) => first.push(s),
                    None => break,
                }
            }
            self.neutral = Some(mean_of(&first, self.channels.len()));
            self.pending = first.into();
        } else if !self.calibration.neutral.is_empty() {
            self.neutral = Some(self.calibration.given(&self.channels));
        }
        Ok(())
    }

    /// What the first pass found: frames, duration, frames not tracked,
    /// values clamped, channels that never move or are missing.
    pub fn summary(&self) -> &ChannelSummary {
        &self.summary
    }

    /// The reader's channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The neutral subtracted from every frame, if calibrated.
    pub fn neutral(&self) -> Option<&[f32]> {
        self.neutral.as_deref()
    }

    /// The next sample after hold, calibration and filter.
    fn next_clean(&mut self) -> Result<Option<Sample>, SourceError> {
        let sample = match self.pending.pop_front() {
            Some(s) => Some(s),
            None => self.reader.next_sample().map_err(source_error)?,
        };
        let Some(mut sample) = sample else {
            return Ok(None);
        };
        if sample.good {
            self.last_good = Some(sample.values.clone());
        } else {
            // Tracking lost: hold the last good pose (the neutral before
            // the first, so the face rests).
            sample.values = match (&self.last_good, &self.neutral) {
                (Some(v), _) => v.clone(),
                (None, Some(n)) => n.clone(),
                (None, None) => vec![0.0; self.channels.len()],
            };
        }
        if let Some(n) = &self.neutral {
            subtract_neutral(&self.channels, n, &mut sample);
        }
        self.filter.apply(&mut sample);
        Ok(Some(sample))
    }
}

impl FapSource for TrackingSource {
    fn info(&self) -> StreamInfo {
        self.info.clone()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        Ok(match self.next_clean()? {
            Some(s) => {
                let mut frame = self.mapper.map(&self.channels, &s.values);
                frame.time_us = s.time_us;
                Pull::Frame(frame)
            }
            None => Pull::End,
        })
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.reader = (self.reopen)()?;
        self.filter = OneEuro::new(self.filter_config, self.channels.len());
        self.pending.clear();
        self.last_good = None;
        let neutral = self.neutral.take();
        self.calibrate()?;
        if self.neutral.is_none() {
            self.neutral = neutral;
        }
        // The frames before the target run through the filter, so the
        // first frame sent is filtered as it would be when played through.
        loop {
            let next = match self.pending.pop_front() {
                Some(s) => Some(s),
                None => self.reader.next_sample().map_err(source_error)?,
            };
            match next {
                Some(s) if s.time_us < time_us => {
                    self.pending.push_front(s);
                    self.next_clean()?;
                }
                Some(s) => {
                    self.pending.push_front(s);
                    return Ok(());
                }
                None => return Ok(()),
            }
        }
    }
}
