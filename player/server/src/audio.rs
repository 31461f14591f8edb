//! The sound sent alongside a stream's frames: the WAV file in pieces, or
//! its voice coded as Opus packets (through `facekit-opus`), each sent by
//! the time it sounds at.
//!
//! # Opus records (`O`)
//! A record holds the packets that became due together: `u32` little-endian
//! the number of the first packet, then for each packet one byte of length
//! (at most [`facekit_opus::MAX_PACKET_BYTES`]) and its bytes. Packet `n`
//! decodes to the sound from `n * packet_us - pre_skip` on (the metadata
//! gives `packet_us`, 20,000, and `pre_skip` in 48 kHz samples, the
//! encoder's delay, as in an Ogg Opus header): a player decodes each as it
//! arrives and schedules it at that time, so the lips keep their sound.
//! Grouping the packets (rather than one record each) keeps the records'
//! framing at about 0.1 kbit/s instead of 3.6.

use facekit_opus::{VoiceConfig, VoiceEncoder};

use crate::stream::{TAG_AUDIO, TAG_OPUS};

/// How the sound of a stream is coded in the records format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AudioCoding {
    /// The WAV file as it is (16-bit PCM): what every client plays.
    #[default]
    Wav,
    /// Opus packets of 20 ms (a 16 kHz mono voice at 12 kbit/s), for pages
    /// with WebCodecs' `AudioDecoder`.
    Opus,
}

impl AudioCoding {
    /// `opus` or `wav` (the `audio` query parameter).
    pub fn parse(name: &str) -> Option<AudioCoding> {
        match name {
            "opus" => Some(AudioCoding::Opus),
            "wav" => Some(AudioCoding::Wav),
            _ => None,
        }
    }

    /// The name in the stream's metadata.
    pub fn name(self) -> &'static str {
        match self {
            AudioCoding::Wav => "wav",
            AudioCoding::Opus => "opus",
        }
    }
}

/// The largest WAV record: the audio goes out in pieces alongside the frames.
const WAV_RECORD_BYTES: usize = 32 * 1024;

/// Audio to send alongside, sent up to a time.
pub(crate) enum AudioOut {
    Wav(WavOut),
    Opus(OpusOut),
}

impl AudioOut {
    /// The sound `wav` coded as asked. Opus falls back to the WAV when
    /// libopus is missing or the file is not 16-bit PCM (the metadata says
    /// which went out; the page plays either).
    pub(crate) fn new(wav: Vec<u8>, coding: AudioCoding) -> AudioOut {
        if coding == AudioCoding::Opus {
            let voice = facekit_opus::parse_wav(&wav)
                .and_then(|pcm| VoiceEncoder::new(&pcm, &VoiceConfig::default()));
            if let Ok(encoder) = voice {
                return AudioOut::Opus(OpusOut { encoder });
            }
        }
        AudioOut::Wav(WavOut::new(wav))
    }

    /// The metadata's audio fields.
    pub(crate) fn meta(&self, meta: &mut serde_json::Map<String, serde_json::Value>) {
        match self {
            AudioOut::Wav(w) => {
                meta.insert("audio".into(), "wav".into());
                meta.insert("sample_rate".into(), w.rate.into());
                meta.insert("channels".into(), w.channels.into());
            }
            AudioOut::Opus(o) => {
                let e = &o.encoder;
                meta.insert("audio".into(), "opus".into());
                meta.insert("sample_rate".into(), e.sample_rate().into());
                meta.insert("channels".into(), 1.into());
                meta.insert("packet_us".into(), e.packet_us().into());
                meta.insert("pre_skip".into(), e.pre_skip().into());
                meta.insert("packets".into(), e.packets().into());
                meta.insert("samples".into(), e.samples().into());
                meta.insert("bitrate".into(), VoiceConfig::default().bitrate.into());
            }
        }
    }

    /// Sends the sound up to time `t_us` (all of it for `None`); the
    /// payload bytes sent.
    pub(crate) fn send_until(
        &mut self,
        t_us: Option<i64>,
        send: &mut dyn FnMut(u8, &[u8]) -> std::io::Result<()>,
    ) -> Result<u64, AudioError> {
        match self {
            AudioOut::Wav(w) => Ok(w.send_until(t_us, send)?),
            AudioOut::Opus(o) => o.send_until(t_us, send),
        }
    }
}

/// Why the sound stopped.
#[derive(Debug, thiserror::Error)]
pub(crate) enum AudioError {
    #[error("{0}")]
    Send(#[from] std::io::Error),
    #[error("{0}")]
    Opus(#[from] facekit_opus::OpusError),
}

/// A whole WAV file, sent in pieces by time.
pub(crate) struct WavOut {
    wav: Vec<u8>,
    rate: u32,
    channels: u16,
    /// Bytes of sound a second (all channels).
    bytes_per_s: u64,
    block: u64,
    sent: usize,
}

impl WavOut {
    pub(crate) fn new(wav: Vec<u8>) -> WavOut {
        let (rate, channels) = wav_format(&wav).unwrap_or((22_050, 1));
        WavOut {
            wav,
            rate,
            channels,
            bytes_per_s: u64::from(rate) * u64::from(channels) * 2,
            block: u64::from(channels) * 2,
            sent: 0,
        }
    }

    /// The byte offset in the file of time `t_us` (whole sample frames).
    fn offset_of(&self, t_us: i64) -> usize {
        let t = t_us.max(0) as u64;
        let data = t.saturating_mul(self.bytes_per_s) / 1_000_000;
        let data = data - data % self.block.max(1);
        (44 + data as usize).min(self.wav.len())
    }

    pub(crate) fn send_until(
        &mut self,
        t_us: Option<i64>,
        send: &mut dyn FnMut(u8, &[u8]) -> std::io::Result<()>,
    ) -> std::io::Result<u64> {
        let end = match t_us {
            Some(t) => self.offset_of(t),
            None => self.wav.len(),
        };
        let mut n = 0;
        while self.sent < end {
            let to = end.min(self.sent + WAV_RECORD_BYTES);
            send(TAG_AUDIO, &self.wav[self.sent..to])?;
            n += (to - self.sent) as u64;
            self.sent = to;
        }
        Ok(n)
    }
}

/// Sample rate and channels of a canonical 44-byte-header PCM WAV (what
/// `facekit_io::video::wav_bytes` writes).
pub(crate) fn wav_format(wav: &[u8]) -> Option<(u32, u16)> {
    if wav.len() < 44 || &wav[0..4] != b"RIFF" || &wav[8..12] != b"WAVE" {
        return None;
    }
    let channels = u16::from_le_bytes([wav[22], wav[23]]);
    let rate = u32::from_le_bytes(wav[24..28].try_into().ok()?);
    (channels > 0 && rate > 0).then_some((rate, channels))
}

/// A voice coded as Opus packets as far as it is sent.
pub(crate) struct OpusOut {
    encoder: VoiceEncoder,
}

/// Packets in one record at most (2.56 s: a record stays under 700 bytes
/// at 12 kbit/s).
const PACKETS_PER_RECORD: usize = 128;

impl OpusOut {
    fn send_until(
        &mut self,
        t_us: Option<i64>,
        send: &mut dyn FnMut(u8, &[u8]) -> std::io::Result<()>,
    ) -> Result<u64, AudioError> {
        let e = &mut self.encoder;
        // Packet n starts sounding at n * packet_us (less the pre-skip,
        // which only makes it earlier): due when that is before t.
        let due = match t_us {
            None => e.packets(),
            Some(t) => {
                let t = t.max(0) as u64;
                (t.div_ceil(e.packet_us()) as usize).min(e.packets())
            }
        };
        let mut sent = 0;
        while e.position() < due {
            let first = e.position() as u32;
            let mut payload = first.to_le_bytes().to_vec();
            while e.position() < due && e.position() - (first as usize) < PACKETS_PER_RECORD {
                let Some(p) = e.next_packet()? else { break };
                // MAX_PACKET_BYTES is 255: libopus is told never to exceed it.
                payload.push(p.len() as u8);
                payload.extend_from_slice(&p);
            }
            send(TAG_OPUS, &payload)?;
            sent += payload.len() as u64;
        }
        Ok(sent)
    }
}

/// The packets of an `O` record's payload: the first packet's number and
/// the packets, or `None` when the payload is malformed.
pub fn opus_packets(payload: &[u8]) -> Option<(u32, Vec<&[u8]>)> {
    let first = u32::from_le_bytes(payload.get(0..4)?.try_into().ok()?);
    let mut at = 4;
    let mut packets = Vec::new();
    while at < payload.len() {
        let len = usize::from(payload[at]);
        let p = payload.get(at + 1..at + 1 + len)?;
        if p.is_empty() {
            return None;
        }
        packets.push(p);
        at += 1 + len;
    }
    Some((first, packets))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wav_goes_out_by_time() {
        let wav = facekit_io::video::wav_bytes(1000, 1, &[0i16; 1000]);
        let mut a = WavOut::new(wav);
        let mut got = Vec::new();
        a.send_until(Some(500_000), &mut |_, b| {
            got.extend_from_slice(b);
            Ok(())
        })
        .unwrap();
        assert_eq!(got.len(), 44 + 1000);
        a.send_until(None, &mut |_, b| {
            got.extend_from_slice(b);
            Ok(())
        })
        .unwrap();
        assert_eq!(got.len(), 44 + 2000);
    }

    #[test]
    fn opus_records_split_back_into_packets() {
        let mut payload = 7u32.to_le_bytes().to_vec();
        payload.extend([2, 0xaa, 0xbb, 1, 0xcc]);
        let (first, packets) = opus_packets(&payload).unwrap();
        assert_eq!(first, 7);
        assert_eq!(packets, vec![&[0xaa, 0xbb][..], &[0xcc][..]]);
        assert!(opus_packets(&payload[..6]).is_none());
        assert!(opus_packets(&[0, 0]).is_none());
    }
}
