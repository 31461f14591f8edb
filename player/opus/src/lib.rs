//! Opus voice coding for facekit's streams.
//!
//! The paper's player sent its speech as GSM 6.10 at 13 kbit/s beside FAP
//! streams of 0.3-6 kbit/s; uncompressed PCM is 25 times that. Opus
//! (RFC 6716) codes speech at that rate with a better sound, and browsers
//! decode it natively (WebCodecs' `AudioDecoder`), so the page needs no
//! decoder of its own.
//!
//! - [`VoiceEncoder`]: a sound (any rate, any channels) mixed to mono,
//!   converted to the coding rate ([`resample`]) and coded packet by packet
//!   (20 ms each), so that a stream codes only as far as it sends.
//! - [`Decoder`]: packets back to samples (tests, tools).
//! - [`parse_wav`]: 16-bit PCM WAV files into samples.
//!
//! libopus is loaded at run time ([`available`]): a machine without it
//! builds and runs facekit, and `facekit serve` sends WAV there.
//!
//! ```no_run
//! use facekit_opus::{Pcm, VoiceConfig, VoiceEncoder};
//! let pcm = Pcm { sample_rate: 22_050, channels: 1, samples: vec![0; 22_050] };
//! let mut enc = VoiceEncoder::new(&pcm, &VoiceConfig::default())?;
//! while let Some(packet) = enc.next_packet()? {
//!     println!("{} bytes", packet.len());
//! }
//! # Ok::<(), facekit_opus::OpusError>(())
//! ```

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

mod libopus;
mod resample;
mod wav;

use std::ffi::{c_int, c_void};
use std::ptr::NonNull;

pub use resample::resample;
pub use wav::{Pcm, parse_wav};

/// Opus's reference clock: timestamps and the pre-skip of an Ogg Opus
/// header (RFC 7845) are counted at 48 kHz whatever the coding rate.
pub const OPUS_CLOCK_HZ: u32 = 48_000;

/// The most bytes a packet may take here: a length fits one byte in the
/// stream records. At 12-16 kbit/s a 20 ms packet is about 30-40 bytes;
/// 255 bytes is 102 kbit/s, which libopus never needs at these settings and
/// is told never to exceed.
pub const MAX_PACKET_BYTES: usize = 255;

/// Why coding failed.
#[derive(Debug, thiserror::Error)]
pub enum OpusError {
    /// libopus could not be loaded.
    #[error("Opus is not available here: {reason}")]
    Unavailable {
        /// What loading tried and why it failed.
        reason: String,
    },
    /// A libopus call returned an error.
    #[error("libopus {call} failed: {message}")]
    Codec {
        /// The call (`opus_encode`, ...).
        call: &'static str,
        /// libopus's words for the error.
        message: String,
    },
    /// A setting libopus cannot use.
    #[error("Opus setting: {0}")]
    Config(String),
    /// A WAV file that is not 16-bit PCM, or is broken.
    #[error("WAV file, byte {offset}: expected {expected}")]
    Wav {
        /// Where in the file.
        offset: usize,
        /// What was expected there.
        expected: String,
    },
}

/// Whether libopus can be loaded here, and if not, why.
pub fn available() -> Result<(), OpusError> {
    libopus::api().map(|_| ())
}

/// libopus's version string (`libopus 1.3.1`).
pub fn version() -> Result<String, OpusError> {
    Ok(libopus::api()?.version())
}

/// The sample rates libopus codes at.
pub const CODING_RATES: [u32; 5] = [8_000, 12_000, 16_000, 24_000, 48_000];

/// How a voice is coded.
#[derive(Clone, Debug, PartialEq)]
pub struct VoiceConfig {
    /// The coding rate, one of [`CODING_RATES`]. 16 kHz (wideband): speech
    /// keeps its fricatives up to 8 kHz.
    pub sample_rate: u32,
    /// Target bits a second (variable bit rate). 12,000: the paper's GSM
    /// 6.10 was 13 kbit/s, and Opus's wideband speech is clear there.
    pub bitrate: u32,
    /// Milliseconds of sound a packet holds: 10, 20, 40 or 60.
    pub frame_ms: u32,
    /// libopus's complexity, 0-10.
    pub complexity: u8,
}

impl Default for VoiceConfig {
    fn default() -> Self {
        VoiceConfig {
            sample_rate: 16_000,
            bitrate: 12_000,
            frame_ms: 20,
            complexity: 10,
        }
    }
}

/// A libopus encoder for one mono voice.
pub struct Encoder {
    api: &'static libopus::Api,
    state: NonNull<c_void>,
    frame_samples: usize,
    lookahead: usize,
}

// SAFETY: an OpusEncoder is plain memory owned by this value alone; libopus
// keeps no thread-local or global state for it, so it may move between
// threads (it is never shared: every use takes `&mut self`).
unsafe impl Send for Encoder {}

impl Encoder {
    /// An encoder set up for speech (`OPUS_APPLICATION_VOIP`, voice signal,
    /// variable bit rate, wideband at most).
    pub fn new(config: &VoiceConfig) -> Result<Encoder, OpusError> {
        let api = libopus::api()?;
        if !CODING_RATES.contains(&config.sample_rate) {
            return Err(OpusError::Config(format!(
                "sample rate {} Hz: Opus codes at 8, 12, 16, 24 or 48 kHz",
                config.sample_rate
            )));
        }
        if ![10, 20, 40, 60].contains(&config.frame_ms) {
            return Err(OpusError::Config(format!(
                "{} ms packets: give 10, 20, 40 or 60",
                config.frame_ms
            )));
        }
        if !(6_000..=64_000).contains(&config.bitrate) || config.complexity > 10 {
            return Err(OpusError::Config(format!(
                "bitrate {} (6,000-64,000 for a voice) or complexity {} (0-10)",
                config.bitrate, config.complexity
            )));
        }
        let mut err: c_int = 0;
        // SAFETY: the rate is one libopus accepts (checked above), one
        // channel, and `err` is a valid place for the error code.
        let raw = unsafe {
            (api.encoder_create)(
                config.sample_rate as i32,
                1,
                libopus::OPUS_APPLICATION_VOIP,
                &mut err,
            )
        };
        let state = match NonNull::new(raw) {
            Some(s) if err == libopus::OPUS_OK => s,
            _ => {
                return Err(OpusError::Codec {
                    call: "opus_encoder_create",
                    message: api.message(err),
                });
            }
        };
        let mut enc = Encoder {
            api,
            state,
            frame_samples: (config.sample_rate * config.frame_ms / 1000) as usize,
            lookahead: 0,
        };
        enc.set(libopus::OPUS_SET_BITRATE_REQUEST, config.bitrate as c_int)?;
        enc.set(libopus::OPUS_SET_VBR_REQUEST, 1)?;
        enc.set(
            libopus::OPUS_SET_COMPLEXITY_REQUEST,
            c_int::from(config.complexity),
        )?;
        enc.set(libopus::OPUS_SET_SIGNAL_REQUEST, libopus::OPUS_SIGNAL_VOICE)?;
        enc.set(
            libopus::OPUS_SET_MAX_BANDWIDTH_REQUEST,
            libopus::OPUS_BANDWIDTH_WIDEBAND,
        )?;
        let mut lookahead: i32 = 0;
        // SAFETY: OPUS_GET_LOOKAHEAD takes one `opus_int32 *` argument,
        // given a valid place; the state is live.
        let r = unsafe {
            (api.encoder_ctl)(
                state.as_ptr(),
                libopus::OPUS_GET_LOOKAHEAD_REQUEST,
                &mut lookahead as *mut i32,
            )
        };
        if r != libopus::OPUS_OK {
            return Err(OpusError::Codec {
                call: "opus_encoder_ctl(OPUS_GET_LOOKAHEAD)",
                message: api.message(r),
            });
        }
        enc.lookahead = lookahead.max(0) as usize;
        Ok(enc)
    }

    fn set(&mut self, request: c_int, value: c_int) -> Result<(), OpusError> {
        // SAFETY: every SET request used here takes one `opus_int32`
        // argument (c_int is 32 bits on libopus's platforms); the state is
        // live and owned by `self`.
        let r = unsafe { (self.api.encoder_ctl)(self.state.as_ptr(), request, value) };
        if r == libopus::OPUS_OK {
            Ok(())
        } else {
            Err(OpusError::Codec {
                call: "opus_encoder_ctl",
                message: self.api.message(r),
            })
        }
    }

    /// Samples a packet codes.
    pub fn frame_samples(&self) -> usize {
        self.frame_samples
    }

    /// The encoder's delay in samples at the coding rate: the decoder's
    /// first this many samples come before the input's first.
    pub fn lookahead(&self) -> usize {
        self.lookahead
    }

    /// Codes one packet: `frame` holds exactly [`Encoder::frame_samples`]
    /// samples.
    pub fn encode(&mut self, frame: &[i16]) -> Result<Vec<u8>, OpusError> {
        if frame.len() != self.frame_samples {
            return Err(OpusError::Config(format!(
                "a packet codes {} samples, not {}",
                self.frame_samples,
                frame.len()
            )));
        }
        let mut out = vec![0u8; MAX_PACKET_BYTES];
        // SAFETY: `frame` holds frame_samples samples of the one channel,
        // `out` has MAX_PACKET_BYTES of room, which is what libopus is told;
        // the state is live and owned by `self`.
        let n = unsafe {
            (self.api.encode)(
                self.state.as_ptr(),
                frame.as_ptr(),
                self.frame_samples as c_int,
                out.as_mut_ptr(),
                MAX_PACKET_BYTES as i32,
            )
        };
        if n < 0 {
            return Err(OpusError::Codec {
                call: "opus_encode",
                message: self.api.message(n),
            });
        }
        out.truncate(n as usize);
        Ok(out)
    }
}

impl Drop for Encoder {
    fn drop(&mut self) {
        // SAFETY: the state came from opus_encoder_create and is destroyed
        // once, here.
        unsafe { (self.api.encoder_destroy)(self.state.as_ptr()) }
    }
}

/// A libopus decoder of one mono voice.
pub struct Decoder {
    api: &'static libopus::Api,
    state: NonNull<c_void>,
    sample_rate: u32,
}

// SAFETY: as for Encoder: plain memory owned by this value, used through
// `&mut self` only.
unsafe impl Send for Decoder {}

impl Decoder {
    /// A decoder giving `sample_rate` samples (one of [`CODING_RATES`];
    /// any rate decodes any packet).
    pub fn new(sample_rate: u32) -> Result<Decoder, OpusError> {
        let api = libopus::api()?;
        if !CODING_RATES.contains(&sample_rate) {
            return Err(OpusError::Config(format!(
                "sample rate {sample_rate} Hz: Opus decodes at 8, 12, 16, 24 or 48 kHz"
            )));
        }
        let mut err: c_int = 0;
        // SAFETY: a rate libopus accepts, one channel, a valid error place.
        let raw = unsafe { (api.decoder_create)(sample_rate as i32, 1, &mut err) };
        match NonNull::new(raw) {
            Some(state) if err == libopus::OPUS_OK => Ok(Decoder {
                api,
                state,
                sample_rate,
            }),
            _ => Err(OpusError::Codec {
                call: "opus_decoder_create",
                message: api.message(err),
            }),
        }
    }

    /// The samples of one packet (at most 120 ms of them).
    pub fn decode(&mut self, packet: &[u8]) -> Result<Vec<i16>, OpusError> {
        let room = (self.sample_rate as usize) * 120 / 1000;
        let mut out = vec![0i16; room];
        // SAFETY: `packet` is valid for its length, `out` has room for
        // `room` samples of one channel (what libopus is told); the state
        // is live and owned by `self`.
        let n = unsafe {
            (self.api.decode)(
                self.state.as_ptr(),
                packet.as_ptr(),
                packet.len() as i32,
                out.as_mut_ptr(),
                room as c_int,
                0,
            )
        };
        if n < 0 {
            return Err(OpusError::Codec {
                call: "opus_decode",
                message: self.api.message(n),
            });
        }
        out.truncate(n as usize);
        Ok(out)
    }
}

impl Drop for Decoder {
    fn drop(&mut self) {
        // SAFETY: the state came from opus_decoder_create and is destroyed
        // once, here.
        unsafe { (self.api.decoder_destroy)(self.state.as_ptr()) }
    }
}

/// A whole sound coded packet by packet, as far as asked.
pub struct VoiceEncoder {
    encoder: Encoder,
    /// The voice at the coding rate.
    pcm: Vec<i16>,
    sample_rate: u32,
    next: usize,
    packets: usize,
}

impl VoiceEncoder {
    /// `pcm` mixed to mono and converted to `config.sample_rate`, ready to
    /// code.
    pub fn new(pcm: &Pcm, config: &VoiceConfig) -> Result<VoiceEncoder, OpusError> {
        let encoder = Encoder::new(config)?;
        let mono = resample(&pcm.mono(), pcm.sample_rate, config.sample_rate);
        let frame = encoder.frame_samples();
        // Enough packets that the decoded sound, less the encoder's delay,
        // holds every input sample.
        let packets = (mono.len() + encoder.lookahead()).div_ceil(frame);
        Ok(VoiceEncoder {
            encoder,
            pcm: mono,
            sample_rate: config.sample_rate,
            next: 0,
            packets,
        })
    }

    /// Packets the whole sound takes.
    pub fn packets(&self) -> usize {
        self.packets
    }

    /// The next packet's number (0 first).
    pub fn position(&self) -> usize {
        self.next
    }

    /// Microseconds of sound a packet holds.
    pub fn packet_us(&self) -> u64 {
        self.encoder.frame_samples() as u64 * 1_000_000 / u64::from(self.sample_rate)
    }

    /// The coding rate.
    pub fn sample_rate(&self) -> u32 {
        self.sample_rate
    }

    /// Samples (at the coding rate) of the voice.
    pub fn samples(&self) -> usize {
        self.pcm.len()
    }

    /// The encoder's delay at 48 kHz: the decoder's first this many samples
    /// precede the sound (an Ogg Opus header's pre-skip).
    pub fn pre_skip(&self) -> u32 {
        (self.encoder.lookahead() as u64 * u64::from(OPUS_CLOCK_HZ) / u64::from(self.sample_rate))
            as u32
    }

    /// The next packet, `None` after the last.
    pub fn next_packet(&mut self) -> Result<Option<Vec<u8>>, OpusError> {
        if self.next >= self.packets {
            return Ok(None);
        }
        let frame = self.encoder.frame_samples();
        let from = (self.next * frame).min(self.pcm.len());
        let to = ((self.next + 1) * frame).min(self.pcm.len());
        let packet = if to - from == frame {
            self.encoder.encode(&self.pcm[from..to])?
        } else {
            // The last packets: the sound's end, then silence.
            let mut padded = vec![0i16; frame];
            padded[..to - from].copy_from_slice(&self.pcm[from..to]);
            self.encoder.encode(&padded)?
        };
        self.next += 1;
        Ok(Some(packet))
    }
}
