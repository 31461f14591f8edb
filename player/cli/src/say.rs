//! `facekit say`: a text spoken by a face, through the `fap-espeak` plugin;
//! and the outputs that carry sound: MP4 video, and the WAV beside a GLB.
//!
//! The plugin is loaded at run time (`fap-plugin-host`), never linked: it
//! links libespeak-ng, which is GPL-3.0-or-later, and this command is not.
//! `say` is `play` with `--source fap-espeak` and a configuration made from
//! its arguments, so both take one path.

use std::path::{Path, PathBuf};

use facekit_io::video::{Mp4Writer, PcmAudio, VideoAudio, VideoError, VideoSpec};
use facekit_render::{Camera, RenderOptions, Renderer, Texture, Textures};
use fap_source::Audio;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use player::{Engine, Recording};

use crate::fail::{self, Kind, Result};
use crate::load::LoadedModel;

/// The plugin `say` speaks through (`libfap_espeak.so` on the plugin path).
pub const ESPEAK_PLUGIN: &str = "fap-espeak";

/// `facekit say`.
#[derive(clap::Args, Debug)]
pub struct SayArgs {
    /// What to say (SSML with --ssml).
    pub text: String,
    /// An installed espeak-ng voice (`espeak-ng --voices` lists them), e.g. en-us, it.
    #[arg(long, default_value = "en-us")]
    pub voice: String,
    /// The text is SSML: `<prosody>`, `<break>`, and `<mark name="joy"/>` (any MPEG-4
    /// expression: joy, sadness, anger, fear, disgust, surprise; neutral ends one).
    #[arg(long)]
    pub ssml: bool,
    /// Words a minute, 80..=450 (espeak-ng's default 175).
    #[arg(long)]
    pub rate: Option<u32>,
    /// Base pitch, 0..=100 (default 50).
    #[arg(long)]
    pub pitch: Option<u32>,
    /// Seed of the blinks and head motion.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Plain keyframe blending instead of Cohen-Massaro coarticulation.
    #[arg(long)]
    pub no_coarticulation: bool,
    /// No blinks and no head motion: the mouth alone.
    #[arg(long)]
    pub still: bool,
    /// The face (a face model file or `demo`).
    #[arg(long)]
    pub model: String,
    /// Frames a second.
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// Where to write: talk.mp4, talk.glb (and talk.wav beside it), frames/ or sheet.png.
    #[arg(long)]
    pub out: String,
    /// Frame width and height in pixels (WIDTH or WIDTHxHEIGHT).
    #[arg(long, default_value = "384")]
    pub size: String,
    /// Samples per pixel along each axis (1 = no anti-aliasing).
    #[arg(long, default_value_t = 2)]
    pub supersampling: u32,
    // --quantize, --meshopt, --compact for --out talk.glb, as `play` takes them.
    #[command(flatten)]
    pub compact: crate::compact::CompactArgs,
}

/// Runs `say` as the `play` it is.
pub fn run(args: &SayArgs) -> Result<()> {
    let mut config = format!(
        "{{\"{}\": {}, \"voice\": {}, \"seed\": {}, \"fps\": {}, \"coarticulation\": {}, \"blinks\": {}, \"head_motion\": {}",
        if args.ssml { "ssml" } else { "text" },
        json_string(&args.text),
        json_string(&args.voice),
        args.seed,
        args.fps,
        !args.no_coarticulation,
        !args.still,
        !args.still,
    );
    if let Some(rate) = args.rate {
        config += &format!(", \"rate\": {rate}");
    }
    if let Some(pitch) = args.pitch {
        config += &format!(", \"pitch\": {pitch}");
    }
    config.push('}');
    crate::play_through::play_through(&crate::play_through::PlayLine {
        command: "say",
        model: &args.model,
        source: ESPEAK_PLUGIN,
        config: &config,
        fps: args.fps,
        out: &args.out,
        size: &args.size,
        supersampling: args.supersampling,
        compact: &args.compact,
    })
}

fn has_extension(out: &str, ext: &str) -> bool {
    facekit_io::extension(Path::new(out)).as_deref() == Some(ext)
}

/// Whether `play --out OUT` is a video, which [`play_with_sound`] writes.
pub fn is_video(out: &str) -> bool {
    has_extension(out, "mp4")
}

/// Checks an output before anything is written (as `play` does): it is
/// none of the inputs, and its folder exists or `--parents` makes it.
fn prepare_output(path: &Path) -> Result<()> {
    let inputs = crate::load::inputs();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    facekit_io::refuse_input_as_output(path, &inputs).map_err(crate::load::io_failure)?;
    if crate::commands::options().parents {
        facekit_io::create_parents(path).map_err(crate::load::io_failure)?;
    }
    Ok(())
}

/// `--size` and `--supersampling` as render options (as `play` reads them).
fn render_options(look: &crate::Look) -> Result<RenderOptions> {
    let bad = || {
        fail::usage(format!(
            "--size {}: give WIDTH or WIDTHxHEIGHT, each 16..=8192 pixels",
            look.size
        ))
    };
    let (w, h) = look
        .size
        .split_once(['x', 'X'])
        .unwrap_or((&look.size, &look.size));
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (16..=8192).contains(n))
    };
    let (width, height) = (parse(w).ok_or_else(bad)?, parse(h).ok_or_else(bad)?);
    if !(1..=4).contains(&look.supersampling) {
        return Err(fail::usage("--supersampling must be 1..=4"));
    }
    Ok(RenderOptions {
        width,
        height,
        supersampling: look.supersampling,
        margin: 0.12,
        ..Default::default()
    })
}

/// `play` into an output that carries the source's sound: an MP4 (any
/// source, with sound or none), or a GLB with its WAV beside it.
pub fn play_with_sound(args: &crate::PlayArgs) -> Result<()> {
    let out = PathBuf::from(&args.out);
    let video = is_video(&args.out);
    let options = if video {
        Some(render_options(&args.look)?)
    } else {
        None
    };
    let loaded = crate::load::model(&args.model)?;
    let engine = Engine::new(&loaded.model)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", loaded.label)))?;
    let mut opened = crate::load::source(&args.source, args.config.as_deref())?;
    let label = opened.label.clone();
    let audio = audio_of(opened.source.as_mut(), &label)?;
    if args.max_frames == 0 {
        return Err(fail::usage("--max-frames must be at least 1"));
    }
    let (recording, rate) = record(
        opened.source,
        &label,
        args.fps,
        args.duration,
        audio.is_some(),
        args.max_frames,
    )?;
    prepare_output(&out)?;
    if let Some(options) = options {
        let note = write_mp4(
            &loaded,
            &engine,
            &options,
            &recording,
            rate,
            audio.as_ref(),
            &out,
        )?;
        say!(
            "wrote {} ({} frames, {:.2} s at {} fps, {}x{}, H.264{})",
            out.display(),
            note.frames,
            note.seconds,
            f64::from(rate.0) / f64::from(rate.1),
            options.width,
            options.height,
            if note.with_sound {
                " + AAC"
            } else {
                ", no sound"
            }
        );
        return Ok(());
    }
    let anim = facekit_gltf::Animation {
        name: label.clone(),
        recording,
        sound: audio.as_ref().and_then(|_| wav_name_beside(&out)),
    };
    let glb =
        facekit_gltf::write_glb_with_images(&loaded.model, &engine, Some(&anim), &loaded.images)
            .map_err(fail::runtime)?;
    facekit_io::write_atomically(&out, &glb.bytes).map_err(crate::load::io_failure)?;
    let s = &glb.summary;
    say!(
        "wrote {} ({} meshes, {} morph targets, animation of {} samples)",
        out.display(),
        s.meshes,
        s.morph_targets,
        s.animation_samples
    );
    if let Some(audio) = &audio {
        let wav = write_wav_beside(&out, audio)?;
        say!("wrote {} (the sound of {label})", wav.display());
    }
    Ok(())
}

/// Plays `source` through a timeline into a recording, at `fps` or its own
/// rate; returns the rate used.
fn record(
    source: Box<dyn fap_source::FapSource>,
    label: &str,
    fps: Option<f64>,
    duration: Option<f64>,
    has_sound: bool,
    max_frames: u64,
) -> Result<(Recording, (u32, u32))> {
    let info = source.info();
    let rate = match fps {
        Some(f) => fap_source::StreamInfo::fps_fraction(f)
            .filter(|_| f <= 1000.0)
            .ok_or_else(|| fail::usage(format!("--fps {f:?}: give a rate in (0, 1000]")))?,
        None => (info.fps_num, info.fps_den),
    };
    let mut timeline = player::Timeline::new(source, rate.0, rate.1)
        .map_err(|e| fail::runtime(format!("{label}: {e}")))?;
    let limit_s = match (duration, info.duration_us) {
        (Some(d), _) if d > 0.0 && d.is_finite() => Some(d),
        (Some(d), _) => {
            return Err(fail::usage(format!(
                "--duration {d}: give a positive number of seconds"
            )));
        }
        (None, Some(_)) => None,
        // A source with sound ends with it.
        (None, None) if has_sound => None,
        (None, None) => {
            eprintln!(
                "note: {label} does not say how long it is; stopping after 600 s (set --duration)"
            );
            Some(600.0)
        }
    };
    // The video is rendered from a recording of the whole play, so its
    // length is bounded like a GLB's: one frame past the bound says so.
    let limits = player::RecordLimits {
        duration_s: limit_s,
        max_frames: Some(max_frames.saturating_add(1)),
        ..player::RecordLimits::default()
    };
    let bar = progress(timeline.frame_count().unwrap_or(0), "playing");
    let recording = timeline
        .record(&limits, &mut |_| bar.inc(1))
        .map_err(|e| match e {
            player::TimelineError::Source(e) => crate::load::source_error(label, e),
            e => fail::runtime(format!("{label}: {e}")),
        })?;
    bar.finish_and_clear();
    if recording.len() as u64 > max_frames {
        return Err(fail::usage(format!(
            "{label}: the video would hold more than --max-frames {max_frames} frames; \
             give --duration, lower --fps, or raise --max-frames"
        )));
    }
    if recording.is_empty() {
        return Err(fail::Failure::new(
            Kind::Invalid,
            anyhow::anyhow!("{label} gave no frames"),
        ));
    }
    Ok((recording, rate))
}

/// `s` as a JSON string literal.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The sound of a source, for outputs that carry it (MP4, the WAV beside a
/// GLB). Asked before the frames are played: a speech source has it whole
/// once its synthesis is over, which is well before its frames are.
pub fn audio_of(source: &mut dyn fap_source::FapSource, label: &str) -> Result<Option<Audio>> {
    match source.audio() {
        Ok(audio) => Ok(audio),
        Err(fap_source::SourceError::Unsupported(_)) => Ok(None),
        Err(e) => Err(crate::load::source_error(label, e)),
    }
}

/// Writes `audio` as a WAV file beside the GLB `glb` (same stem), whole or
/// not at all; returns its path. A sound file the source names is copied.
/// The file name of the WAV that [`write_wav_beside`] writes beside `glb`,
/// as the GLB names it (relative to itself).
pub fn wav_name_beside(glb: &Path) -> Option<String> {
    glb.with_extension("wav")
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
}

pub fn write_wav_beside(glb: &Path, audio: &Audio) -> Result<PathBuf> {
    let wav = glb.with_extension("wav");
    let bytes = match audio {
        Audio::Pcm {
            sample_rate,
            channels,
            samples,
        } => facekit_io::video::wav_bytes(*sample_rate, *channels, samples),
        Audio::WavPath(path) => fail::read_file(path)?,
    };
    facekit_io::write_atomically(&wav, &bytes).map_err(crate::load::io_failure)?;
    Ok(wav)
}

/// A video error, sorted into an exit code: a missing ffmpeg is a missing
/// program (4), a bad request a usage error (2), the rest runtime (1).
fn video_failure(e: VideoError) -> fail::Failure {
    let kind = match &e {
        VideoError::MissingProgram { .. } => Kind::Missing,
        VideoError::NoFolder { .. } => Kind::Usage,
        _ => Kind::Runtime,
    };
    fail::Failure::new(kind, e)
}

/// What [`write_mp4`] wrote.
pub struct Mp4Note {
    pub frames: u64,
    pub seconds: f64,
    pub with_sound: bool,
}

/// Renders `recording` with the software renderer and pipes the frames
/// into ffmpeg as an H.264 MP4 at `fps_num / fps_den`, with `audio` as AAC.
/// With sound given as samples, the video has the sound's length (the
/// last frame held, or the silent tail after the speech left out), so
/// picture and sound end together.
#[allow(clippy::too_many_arguments)]
pub fn write_mp4(
    loaded: &LoadedModel,
    engine: &Engine,
    options: &RenderOptions,
    recording: &Recording,
    (fps_num, fps_den): (u32, u32),
    audio: Option<&Audio>,
    path: &Path,
) -> Result<Mp4Note> {
    let mut textures = Textures::new();
    for (name, bytes) in &loaded.images {
        match Texture::decode(name, bytes) {
            Ok(t) => {
                textures.insert(name.clone(), t);
            }
            Err(e) => eprintln!("warning: {e}; it renders untextured"),
        }
    }
    let renderer = Renderer::new(&loaded.model, &textures);
    // Framed on the neutral face, so the camera stays put.
    let camera = Camera::framing(&engine.new_output(), options);
    let samples = recording.samples();
    let fps = f64::from(fps_num) / f64::from(fps_den);
    let (sound, frames) = match audio {
        Some(Audio::Pcm {
            sample_rate,
            channels,
            samples: pcm,
        }) if *sample_rate > 0 && *channels > 0 => {
            let seconds = pcm.len() as f64 / f64::from(*channels) / f64::from(*sample_rate);
            let frames = ((seconds * fps).round() as usize).max(1);
            let sound = VideoAudio::Pcm(PcmAudio {
                sample_rate: *sample_rate,
                channels: *channels,
                samples: pcm,
            });
            (Some(sound), frames)
        }
        Some(Audio::WavPath(p)) => (Some(VideoAudio::File(p.as_path())), samples.len()),
        _ => (None, samples.len()),
    };
    let spec = VideoSpec {
        width: options.width,
        height: options.height,
        fps_num,
        fps_den,
    };
    let with_sound = sound.is_some();
    let mut video = Mp4Writer::start(path, &spec, sound).map_err(video_failure)?;
    let bar = progress(frames as u64, "video");
    // Frame k of the video: the recording's, or its last one held.
    let last = samples.len().saturating_sub(1);
    let states: Vec<&player::FapState> = (0..frames).map(|k| &samples[k.min(last)].state).collect();
    renderer.try_render_states(engine, &states, &camera, options, &mut |_, img| {
        bar.inc(1);
        video.push_rgb(&img.rgb).map_err(video_failure)
    })?;
    bar.finish_and_clear();
    let summary = video.finish().map_err(video_failure)?;
    Ok(Mp4Note {
        frames: summary.frames,
        seconds: summary.video_seconds,
        with_sound,
    })
}

/// A progress bar on stderr when it is a terminal, hidden otherwise.
fn progress(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        if let Ok(s) =
            ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}/{duration}")
        {
            bar.set_style(s.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_strings_are_escaped() {
        assert_eq!(
            super::json_string("a\"b\\c\nd\u{1}é"),
            r#""a\"b\\c\nd\u0001é""#
        );
    }
}
