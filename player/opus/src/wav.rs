//! 16-bit PCM WAV files read into samples (what espeak-ng, facekit and
//! most recorders write), with errors naming the byte where the file went
//! wrong.

use crate::OpusError;

/// Interleaved 16-bit samples with their rate and channel count.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcm {
    /// Sample frames a second.
    pub sample_rate: u32,
    /// Channels, interleaved in `samples`.
    pub channels: u16,
    /// The samples, `channels` per sample frame.
    pub samples: Vec<i16>,
}

impl Pcm {
    /// The sound mixed down to one channel (the mean of the channels).
    pub fn mono(&self) -> Vec<i16> {
        let c = usize::from(self.channels.max(1));
        if c == 1 {
            return self.samples.clone();
        }
        self.samples
            .chunks_exact(c)
            .map(|f| (f.iter().map(|&v| i32::from(v)).sum::<i32>() / c as i32) as i16)
            .collect()
    }

    /// Sample frames (samples per channel).
    pub fn frames(&self) -> usize {
        self.samples.len() / usize::from(self.channels.max(1))
    }

    /// The sound's length in seconds.
    pub fn duration_s(&self) -> f64 {
        self.frames() as f64 / f64::from(self.sample_rate.max(1))
    }
}

fn bad(offset: usize, expected: impl Into<String>) -> OpusError {
    OpusError::Wav {
        offset,
        expected: expected.into(),
    }
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Reads a RIFF/WAVE file of 16-bit integer PCM (format 1, or
/// WAVE_FORMAT_EXTENSIBLE holding it). A `data` chunk cut short (a file
/// still being written, or a streaming writer's 0xFFFFFFFF size) is read
/// to the file's end, whole sample frames only.
pub fn parse_wav(bytes: &[u8]) -> Result<Pcm, OpusError> {
    if bytes.len() < 12 || &bytes[0..4] != b"RIFF" || &bytes[8..12] != b"WAVE" {
        return Err(bad(0, "a RIFF/WAVE header"));
    }
    let mut at = 12;
    let mut format: Option<(u32, u16)> = None;
    while at + 8 <= bytes.len() {
        let id = &bytes[at..at + 4];
        let size = u32_at(bytes, at + 4) as usize;
        let body = at + 8;
        if id == b"fmt " {
            if size < 16 || body + 16 > bytes.len() {
                return Err(bad(at, "a fmt chunk of at least 16 bytes"));
            }
            let tag = u16_at(bytes, body);
            let channels = u16_at(bytes, body + 2);
            let rate = u32_at(bytes, body + 4);
            let bits = u16_at(bytes, body + 14);
            // WAVE_FORMAT_EXTENSIBLE: the sub-format's first two bytes are the tag.
            let tag = if tag == 0xFFFE && size >= 26 && body + 26 <= bytes.len() {
                u16_at(bytes, body + 24)
            } else {
                tag
            };
            if tag != 1 || bits != 16 {
                return Err(bad(
                    body,
                    format!(
                        "16-bit integer PCM (format 1, 16 bits), not format {tag} at {bits} bits"
                    ),
                ));
            }
            if channels == 0 || rate == 0 {
                return Err(bad(body + 2, "a channel count and a sample rate above 0"));
            }
            format = Some((rate, channels));
        } else if id == b"data" {
            let (rate, channels) = format.ok_or_else(|| bad(at, "a fmt chunk before the data"))?;
            let end = body.saturating_add(size).min(bytes.len());
            let frame = 2 * usize::from(channels);
            let whole = (end - body) / frame * frame;
            let samples = bytes[body..body + whole]
                .chunks_exact(2)
                .map(|s| i16::from_le_bytes([s[0], s[1]]))
                .collect();
            return Ok(Pcm {
                sample_rate: rate,
                channels,
                samples,
            });
        }
        // Chunks are padded to an even size.
        at = body.saturating_add(size).saturating_add(size & 1);
    }
    Err(bad(bytes.len(), "a data chunk"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wav(rate: u32, channels: u16, samples: &[i16]) -> Vec<u8> {
        let data = samples.len() as u32 * 2;
        let mut w = b"RIFF".to_vec();
        w.extend((36 + data).to_le_bytes());
        w.extend(b"WAVEfmt ");
        w.extend(16u32.to_le_bytes());
        w.extend(1u16.to_le_bytes());
        w.extend(channels.to_le_bytes());
        w.extend(rate.to_le_bytes());
        w.extend((rate * u32::from(channels) * 2).to_le_bytes());
        w.extend((channels * 2).to_le_bytes());
        w.extend(16u16.to_le_bytes());
        w.extend(b"data");
        w.extend(data.to_le_bytes());
        for s in samples {
            w.extend(s.to_le_bytes());
        }
        w
    }

    #[test]
    fn reads_what_it_was_given() {
        let pcm = parse_wav(&wav(22_050, 2, &[1, 3, -5, -7])).unwrap();
        assert_eq!(
            (pcm.sample_rate, pcm.channels, pcm.frames()),
            (22_050, 2, 2)
        );
        assert_eq!(pcm.mono(), vec![2, -6]);
    }

    #[test]
    fn a_cut_data_chunk_is_read_to_the_last_whole_frame() {
        let mut w = wav(8_000, 1, &[1, 2, 3]);
        w.truncate(w.len() - 1);
        assert_eq!(parse_wav(&w).unwrap().samples, vec![1, 2]);
    }

    #[test]
    fn bad_files_say_where() {
        assert!(matches!(
            parse_wav(b"RIFX"),
            Err(OpusError::Wav { offset: 0, .. })
        ));
        let mut w = wav(8_000, 1, &[1]);
        w[34] = 8; // 8 bits a sample
        let e = parse_wav(&w).unwrap_err().to_string();
        assert!(e.contains("byte 20") && e.contains("8 bits"), "{e}");
        let no_data = wav(8_000, 1, &[1]);
        assert!(matches!(
            parse_wav(&no_data[..36]),
            Err(OpusError::Wav { offset: 36, .. })
        ));
    }
}
