//! Reading a recording: WAV of any rate and channel count (`hound`), mixed
//! to mono and resampled to [`SAMPLE_RATE`] by a real resampler (`rubato`'s
//! FFT resampler).

use std::path::{Path, PathBuf};

use fap_plugin::Audio;
use rubato::{FftFixedIn, Resampler};

/// The rate every mode analyses at.
pub const SAMPLE_RATE: u32 = 16_000;
/// The largest WAV file read: about 45 minutes of 48 kHz stereo 16-bit.
pub const MAX_WAV_BYTES: u64 = 512 << 20;

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum WavError {
    /// Not a regular file, or too large.
    #[error("{path}: {what}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong and what was expected.
        what: String,
    },
    /// The bytes are not a WAV file hound reads.
    #[error(
        "{path}: {source}: a RIFF WAVE file of PCM (8/16/24/32-bit integer or 32-bit float) was expected"
    )]
    Format {
        /// The file.
        path: PathBuf,
        /// hound's error.
        #[source]
        source: hound::Error,
    },
    /// The header is readable but describes something this crate does not
    /// use (no channels, a zero or absurd rate).
    #[error("{path}: {what}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What was found and what was expected.
        what: String,
    },
    /// Resampling failed.
    #[error("{path}: resampling {from} Hz to {SAMPLE_RATE} Hz: {message}")]
    Resample {
        /// The file.
        path: PathBuf,
        /// Its rate.
        from: u32,
        /// rubato's message.
        message: String,
    },
}

/// A recording, as every mode sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Speech {
    /// Mono samples at [`SAMPLE_RATE`], full scale ±1.
    pub samples: Vec<f32>,
    /// The recording as it was (interleaved 16-bit PCM at its own rate):
    /// the sound that goes with the animation.
    pub original: Audio,
}

impl Speech {
    /// Reads `path`: a regular file of at most [`MAX_WAV_BYTES`].
    pub fn read(path: &Path) -> Result<Speech, WavError> {
        let file_error = |what: String| WavError::File {
            path: path.into(),
            what,
        };
        let file = fap_plugin::open_config_file(path, MAX_WAV_BYTES, "a WAV file")
            .map_err(|e| file_error(e.to_string()))?;
        Speech::from_reader(std::io::BufReader::new(file), path)
    }

    /// Reads a WAV stream; `name` names it in errors.
    pub fn from_reader(reader: impl std::io::Read, name: &Path) -> Result<Speech, WavError> {
        let format = |source| WavError::Format {
            path: name.into(),
            source,
        };
        let reader = hound::WavReader::new(reader).map_err(format)?;
        let spec = reader.spec();
        if spec.channels == 0 {
            return Err(WavError::Unsupported {
                path: name.into(),
                what: "0 channels: at least one was expected".into(),
            });
        }
        if !(1000..=384_000).contains(&spec.sample_rate) {
            return Err(WavError::Unsupported {
                path: name.into(),
                what: format!(
                    "{} Hz: a rate of 1,000 to 384,000 Hz was expected",
                    spec.sample_rate
                ),
            });
        }
        // hound checks the data chunk against the file's length only while
        // reading, so the samples are collected with a bound: the file's
        // size already bounds them.
        let interleaved: Vec<i16> = match (spec.sample_format, spec.bits_per_sample) {
            (hound::SampleFormat::Float, 32) => reader
                .into_samples::<f32>()
                .map(|s| s.map(|v| (v.clamp(-1.0, 1.0) * 32767.0) as i16))
                .collect::<Result<_, _>>()
                .map_err(format)?,
            (hound::SampleFormat::Int, bits @ 1..=16) => reader
                .into_samples::<i16>()
                .map(|s| s.map(|v| v << (16 - bits)))
                .collect::<Result<_, _>>()
                .map_err(format)?,
            (hound::SampleFormat::Int, bits @ 17..=32) => reader
                .into_samples::<i32>()
                .map(|s| s.map(|v| (v >> (bits - 16)) as i16))
                .collect::<Result<_, _>>()
                .map_err(format)?,
            (f, bits) => {
                return Err(WavError::Unsupported {
                    path: name.into(),
                    what: format!(
                        "{bits}-bit {f:?} samples: integer PCM of 1-32 bits or 32-bit float was expected"
                    ),
                });
            }
        };
        Speech::from_pcm(spec.sample_rate, spec.channels, interleaved, name)
    }

    /// A recording of interleaved 16-bit PCM; `name` names it in errors.
    pub fn from_pcm(
        sample_rate: u32,
        channels: u16,
        interleaved: Vec<i16>,
        name: &Path,
    ) -> Result<Speech, WavError> {
        let n = usize::from(channels.max(1));
        let mono: Vec<f32> = interleaved
            .chunks(n)
            .map(|c| c.iter().map(|&s| f32::from(s)).sum::<f32>() / (n as f32 * 32768.0))
            .collect();
        let samples = resample(&mono, sample_rate).map_err(|message| WavError::Resample {
            path: name.into(),
            from: sample_rate,
            message,
        })?;
        Ok(Speech {
            samples,
            original: Audio::Pcm {
                sample_rate,
                channels,
                samples: interleaved,
            },
        })
    }

    /// Mono samples already at [`SAMPLE_RATE`] (±1); the sound kept is the
    /// same samples.
    pub fn from_mono_16k(samples: Vec<f32>) -> Speech {
        let pcm = samples
            .iter()
            .map(|&s| (s.clamp(-1.0, 1.0) * 32767.0) as i16)
            .collect();
        Speech {
            samples,
            original: Audio::Pcm {
                sample_rate: SAMPLE_RATE,
                channels: 1,
                samples: pcm,
            },
        }
    }

    /// The length in microseconds.
    pub fn duration_us(&self) -> i64 {
        self.samples.len() as i64 * 1_000_000 / i64::from(SAMPLE_RATE)
    }

    /// The sound that goes with the animation (the recording as it was).
    pub fn audio(&self) -> Audio {
        self.original.clone()
    }
}

/// `mono` at `rate` resampled to [`SAMPLE_RATE`], delay compensated and of
/// the length the ratio gives.
pub fn resample(mono: &[f32], rate: u32) -> Result<Vec<f32>, String> {
    if rate == SAMPLE_RATE {
        return Ok(mono.to_vec());
    }
    let chunk = 1024;
    let mut resampler = FftFixedIn::<f32>::new(rate as usize, SAMPLE_RATE as usize, chunk, 2, 1)
        .map_err(|e| e.to_string())?;
    let wanted = (mono.len() as u64 * u64::from(SAMPLE_RATE) / u64::from(rate)) as usize;
    let delay = resampler.output_delay();
    let mut out = Vec::with_capacity(wanted + delay + chunk);
    let mut pos = 0;
    while pos + resampler.input_frames_next() <= mono.len() {
        let n = resampler.input_frames_next();
        let block = resampler
            .process(&[&mono[pos..pos + n]], None)
            .map_err(|e| e.to_string())?;
        out.extend_from_slice(&block[0]);
        pos += n;
    }
    // The rest, then silence until the delayed tail is out.
    let rest = &mono[pos..];
    let block = resampler
        .process_partial(Some(&[rest]), None)
        .map_err(|e| e.to_string())?;
    out.extend_from_slice(&block[0]);
    while out.len() < wanted + delay {
        let block = resampler
            .process_partial::<&[f32]>(None, None)
            .map_err(|e| e.to_string())?;
        if block[0].is_empty() {
            break;
        }
        out.extend_from_slice(&block[0]);
    }
    let mut out = out.split_off(delay.min(out.len()));
    out.resize(wanted, 0.0);
    Ok(out)
}
