//! MP4 video (H.264, and AAC when there is sound) through Debian's `ffmpeg`
//! program, written whole or not at all.
//!
//! Frames go to ffmpeg raw (RGB, 8 bits a channel) through a pipe as they
//! are rendered: no folder of PNG files in between. The sound, if any, goes
//! through a temporary WAV file beside the output, removed when the video is
//! done or abandoned. ffmpeg writes a temporary file beside the output too,
//! which is renamed over the output only when ffmpeg has finished
//! successfully; both temporary files are listed for
//! [`crate::remove_unfinished_outputs`] (the command's Ctrl-C handler) while
//! they exist, and removed on error and when the writer is dropped
//! unfinished.
//!
//! ```no_run
//! use facekit_io::video::{Mp4Writer, PcmAudio, VideoAudio, VideoSpec};
//! let spec = VideoSpec { width: 64, height: 64, fps_num: 25, fps_den: 1 };
//! let silence = vec![0i16; 22_050];
//! let audio = PcmAudio { sample_rate: 22_050, channels: 1, samples: &silence };
//! let mut video = Mp4Writer::start("talk.mp4".as_ref(), &spec, Some(VideoAudio::Pcm(audio)))?;
//! for _ in 0..25 {
//!     video.push_rgb(&vec![128u8; 64 * 64 * 3])?;
//! }
//! let written = video.finish()?;
//! println!("{} frames", written.frames);
//! # Ok::<(), facekit_io::video::VideoError>(())
//! ```

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::output::Unfinished;

/// The program run when [`Mp4Writer::start`] is used (found on `PATH`);
/// [`Mp4Writer::start_with`] takes another.
pub const FFMPEG: &str = "ffmpeg";

/// The picture of a video.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VideoSpec {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Frames a second as `fps_num / fps_den`.
    pub fps_num: u32,
    /// See `fps_num`.
    pub fps_den: u32,
}

/// Sound for a video.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VideoAudio<'a> {
    /// Samples in memory.
    Pcm(PcmAudio<'a>),
    /// A sound file ffmpeg reads (a WAV file a source names).
    File(&'a Path),
}

/// Interleaved 16-bit PCM.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PcmAudio<'a> {
    /// Samples a second, per channel.
    pub sample_rate: u32,
    /// Channels, interleaved.
    pub channels: u16,
    /// The samples.
    pub samples: &'a [i16],
}

/// What [`Mp4Writer::finish`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Mp4Summary {
    /// The output.
    pub path: PathBuf,
    /// Frames of video.
    pub frames: u64,
    /// Seconds of video (frames over the frame rate).
    pub video_seconds: f64,
    /// Seconds of sound given as samples (`None` without sound, or for a
    /// sound file).
    pub audio_seconds: Option<f64>,
}

/// Why a video could not be written.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// The program is not installed (or not on `PATH`).
    #[error("cannot make {}: the program `{program}` was not found (install it: apt-get install ffmpeg)", path.display())]
    MissingProgram {
        /// The output.
        path: PathBuf,
        /// The program looked for.
        program: String,
    },
    /// The request cannot be met (a size or rate of zero, a frame of the
    /// wrong size, an output that is no regular file).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The output.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The output's folder does not exist.
    #[error("cannot write {}: the folder {} does not exist (--parents creates it)", path.display(), folder.display())]
    NoFolder {
        /// The output.
        path: PathBuf,
        /// Its missing folder.
        folder: PathBuf,
    },
    /// A file could not be written or moved into place.
    #[error("cannot write {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// ffmpeg failed; `stderr` is the end of what it said.
    #[error("ffmpeg failed making {} ({status}): {stderr}", path.display())]
    Ffmpeg {
        /// The output.
        path: PathBuf,
        /// How it ended.
        status: String,
        /// The last lines of its standard error.
        stderr: String,
    },
}

/// An MP4 being written: [`push_rgb`](Mp4Writer::push_rgb) each frame, then
/// [`finish`](Mp4Writer::finish). Dropped unfinished, it stops ffmpeg and
/// removes its temporary files; the output stays as it was.
pub struct Mp4Writer {
    target: PathBuf,
    spec: VideoSpec,
    child: Child,
    stdin: Option<ChildStdin>,
    stderr: Option<std::thread::JoinHandle<String>>,
    video_tmp: Option<tempfile::TempPath>,
    _video_listed: Unfinished,
    _wav: Option<(tempfile::TempPath, Unfinished)>,
    audio_seconds: Option<f64>,
    frames: u64,
    old_permissions: Option<std::fs::Permissions>,
}

impl Mp4Writer {
    /// Starts ffmpeg (from `PATH`) writing `path`.
    pub fn start(
        path: &Path,
        spec: &VideoSpec,
        audio: Option<VideoAudio<'_>>,
    ) -> Result<Mp4Writer, VideoError> {
        Self::start_with(Path::new(FFMPEG), path, spec, audio)
    }

    /// Starts the ffmpeg program `ffmpeg` writing `path`.
    pub fn start_with(
        ffmpeg: &Path,
        path: &Path,
        spec: &VideoSpec,
        audio: Option<VideoAudio<'_>>,
    ) -> Result<Mp4Writer, VideoError> {
        let invalid = |message: String| VideoError::Invalid {
            path: path.to_owned(),
            message,
        };
        if spec.width == 0 || spec.height == 0 || spec.fps_num == 0 || spec.fps_den == 0 {
            return Err(invalid(format!(
                "a video of {}x{} pixels at {}/{} frames a second cannot be made",
                spec.width, spec.height, spec.fps_num, spec.fps_den
            )));
        }
        if let Some(VideoAudio::Pcm(a)) = &audio
            && (a.sample_rate == 0 || a.channels == 0)
        {
            return Err(invalid("sound with no sample rate or no channels".into()));
        }
        // A link is followed (its target is written); an MP4 needs a
        // seekable regular file (the index is written last), so a device or
        // a pipe is refused.
        let target = match std::fs::symlink_metadata(path) {
            Ok(m) if m.file_type().is_symlink() => {
                std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned())
            }
            _ => path.to_owned(),
        };
        let existing = std::fs::metadata(&target).ok();
        if let Some(m) = &existing
            && !m.is_file()
        {
            return Err(invalid(
                "not a regular file: an MP4 is written to a file (it is finished by seeking back)"
                    .into(),
            ));
        }
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(VideoError::NoFolder {
                path: path.to_owned(),
                folder: dir,
            });
        }
        let write_err = |source| VideoError::Write {
            path: path.to_owned(),
            source,
        };
        let stem = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let video_file = tempfile::Builder::new()
            .prefix(&format!(".{stem}."))
            .suffix(".tmp.mp4")
            .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
            .tempfile_in(&dir)
            .map_err(write_err)?;
        let video_listed = Unfinished::list(video_file.path());
        // ffmpeg writes the video through its standard output, which is this
        // file, opened as `/dev/stdout` (a regular file, so seekable): it
        // never creates a file by name, so a temporary file removed by an
        // interrupted run (Ctrl-C) cannot come back when ffmpeg ends.
        let video_out = video_file.as_file().try_clone().map_err(write_err)?;
        let video_tmp = video_file.into_temp_path();
        let mut audio_seconds = None;
        let mut sound_file = None;
        let wav = match audio {
            Some(VideoAudio::File(file)) => {
                if !file.is_file() {
                    return Err(invalid(format!(
                        "the sound file {} does not exist",
                        file.display()
                    )));
                }
                sound_file = Some(file.to_owned());
                None
            }
            Some(VideoAudio::Pcm(a)) => {
                let mut file = tempfile::Builder::new()
                    .prefix(&format!(".{stem}."))
                    .suffix(".tmp.wav")
                    .tempfile_in(&dir)
                    .map_err(write_err)?;
                let listed = Unfinished::list(file.path());
                file.write_all(&wav_bytes(a.sample_rate, a.channels, a.samples))
                    .and_then(|()| file.flush())
                    .map_err(write_err)?;
                audio_seconds =
                    Some(a.samples.len() as f64 / f64::from(a.channels) / f64::from(a.sample_rate));
                Some((file.into_temp_path(), listed))
            }
            None => None,
        };
        let mut command = Command::new(ffmpeg);
        command
            .args(["-hide_banner", "-loglevel", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-video_size", &format!("{}x{}", spec.width, spec.height)])
            .args(["-framerate", &format!("{}/{}", spec.fps_num, spec.fps_den)])
            .args(["-i", "pipe:0"]);
        let sound = wav.as_ref().map(|(w, _)| w.to_path_buf()).or(sound_file);
        if let Some(sound) = &sound {
            command.arg("-i").arg(sound);
            command.args(["-map", "0:v", "-map", "1:a", "-c:a", "aac", "-b:a", "128k"]);
        }
        command
            // yuv420p (what players expect) needs an even width and height.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args(["-c:v", "libx264", "-preset", "veryfast", "-crf", "20"])
            // No `-movflags +faststart`: it reopens the output by name when
            // done, which would bring back a temporary file that an
            // interrupted run (Ctrl-C) had removed.
            .args(["-pix_fmt", "yuv420p", "-f", "mp4"])
            .arg("/dev/stdout")
            .stdin(Stdio::piped())
            .stdout(Stdio::from(video_out))
            .stderr(Stdio::piped());
        let mut child = command.spawn().map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                VideoError::MissingProgram {
                    path: path.to_owned(),
                    program: ffmpeg.display().to_string(),
                }
            } else {
                write_err(e)
            }
        })?;
        let stdin = child.stdin.take();
        let stderr = child.stderr.take().map(|mut err| {
            std::thread::spawn(move || {
                let mut text = String::new();
                let _ = err.read_to_string(&mut text);
                text
            })
        });
        Ok(Mp4Writer {
            target,
            spec: *spec,
            child,
            stdin,
            stderr,
            video_tmp: Some(video_tmp),
            _video_listed: video_listed,
            _wav: wav,
            audio_seconds,
            frames: 0,
            old_permissions: existing.map(|m| m.permissions()),
        })
    }

    /// The bytes of one frame: `width * height * 3`.
    pub fn frame_len(&self) -> usize {
        self.spec.width as usize * self.spec.height as usize * 3
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Sends the next frame: `width * height` pixels of red, green, blue,
    /// row by row from the top.
    pub fn push_rgb(&mut self, rgb: &[u8]) -> Result<(), VideoError> {
        if rgb.len() != self.frame_len() {
            return Err(VideoError::Invalid {
                path: self.target.clone(),
                message: format!(
                    "frame {} has {} bytes, not {} ({}x{} RGB)",
                    self.frames,
                    rgb.len(),
                    self.frame_len(),
                    self.spec.width,
                    self.spec.height
                ),
            });
        }
        let Some(stdin) = self.stdin.as_mut() else {
            return Err(self.failed("its input is closed".into()));
        };
        if let Err(e) = stdin.write_all(rgb) {
            // ffmpeg stopped reading: it failed, and says why on stderr.
            self.stdin = None;
            let _ = self.child.wait();
            return Err(self.failed(format!("it stopped reading frames ({e})")));
        }
        self.frames += 1;
        Ok(())
    }

    /// Ends the video: waits for ffmpeg and puts the file in place of the
    /// output (keeping an old file's permissions).
    pub fn finish(mut self) -> Result<Mp4Summary, VideoError> {
        drop(self.stdin.take());
        let status = self.child.wait().map_err(|source| VideoError::Write {
            path: self.target.clone(),
            source,
        })?;
        if !status.success() {
            return Err(self.failed(status.to_string()));
        }
        if self.frames == 0 {
            return Err(VideoError::Invalid {
                path: self.target.clone(),
                message: "a video needs at least one frame".into(),
            });
        }
        let tmp = self.video_tmp.take().expect("present until finished");
        let write_err = |source| VideoError::Write {
            path: self.target.clone(),
            source,
        };
        if let Some(p) = &self.old_permissions {
            std::fs::set_permissions(&tmp, p.clone()).map_err(write_err)?;
        }
        std::fs::File::open(&tmp)
            .and_then(|f| f.sync_all())
            .map_err(write_err)?;
        tmp.persist(&self.target).map_err(|e| write_err(e.error))?;
        Ok(Mp4Summary {
            path: self.target.clone(),
            frames: self.frames,
            video_seconds: self.frames as f64 * f64::from(self.spec.fps_den)
                / f64::from(self.spec.fps_num),
            audio_seconds: self.audio_seconds,
        })
    }

    /// ffmpeg's failure with the end of what it said.
    fn failed(&mut self, status: String) -> VideoError {
        let text = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        let tail = lines[lines.len().saturating_sub(5)..].join("; ");
        VideoError::Ffmpeg {
            path: self.target.clone(),
            status,
            stderr: if tail.is_empty() {
                "it said nothing".into()
            } else {
                tail
            },
        }
    }
}

impl Drop for Mp4Writer {
    fn drop(&mut self) {
        // Unfinished: stop ffmpeg before its temporary files go.
        if self.video_tmp.is_some() {
            drop(self.stdin.take());
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A WAV file (RIFF, 16-bit PCM) of interleaved `samples`.
pub fn wav_bytes(sample_rate: u32, channels: u16, samples: &[i16]) -> Vec<u8> {
    let data_len = (samples.len() * 2) as u32;
    let block = channels * 2;
    let mut out = Vec::with_capacity(44 + samples.len() * 2);
    out.extend_from_slice(b"RIFF");
    out.extend_from_slice(&(36 + data_len).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    out.extend_from_slice(&16u32.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes()); // PCM
    out.extend_from_slice(&channels.to_le_bytes());
    out.extend_from_slice(&sample_rate.to_le_bytes());
    out.extend_from_slice(&(sample_rate * u32::from(block)).to_le_bytes());
    out.extend_from_slice(&block.to_le_bytes());
    out.extend_from_slice(&16u16.to_le_bytes());
    out.extend_from_slice(b"data");
    out.extend_from_slice(&data_len.to_le_bytes());
    for s in samples {
        out.extend_from_slice(&s.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wav_header_says_what_follows() {
        let w = wav_bytes(22_050, 1, &[1, -2, 3]);
        assert_eq!(&w[..4], b"RIFF");
        assert_eq!(u32::from_le_bytes(w[4..8].try_into().unwrap()), 36 + 6);
        assert_eq!(u32::from_le_bytes(w[24..28].try_into().unwrap()), 22_050);
        assert_eq!(u32::from_le_bytes(w[28..32].try_into().unwrap()), 44_100);
        assert_eq!(u32::from_le_bytes(w[40..44].try_into().unwrap()), 6);
        assert_eq!(&w[44..], &[1, 0, 0xfe, 0xff, 3, 0]);
    }
}
