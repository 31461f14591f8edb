//! Visual text-to-speech and talking-head video, measured.
//!
//! 1. Text to FAP frames through the `fap-espeak` plugin, loaded at run
//!    time as `facekit` loads it (the benchmark does not link it: it is
//!    GPL-3.0-or-later): the time from creating a source with a text to its
//!    first FAP frame, and to its last frame with the whole audio, as a
//!    ratio to the utterance's spoken length. Goals: first frame < 20 ms,
//!    the whole >= 50x real time, on one core (the process is pinned to
//!    CPU 0, so espeak-ng's synthesis thread and the lip-sync track share
//!    it).
//! 2. MP4 of a 10 s utterance at 25 fps, 384x384 on the demo face: the
//!    software renderer's frames piped raw into ffmpeg (H.264 + AAC), as
//!    `facekit say --out x.mp4` does, timed from the first frame rendered
//!    to the file in place, against the utterance's length (goal: faster
//!    than real time). On every core here (the renderer uses rayon and
//!    ffmpeg its own threads); `--one-core` pins this too.
//!
//! Run: `cargo build --release -p fap-espeak-plugin && cargo run --release -p facekit-bench --bin speech`
//! (`-- --quick` for fewer runs). Times are medians over the runs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use fap_source::{Audio, FapSource, Pull};

/// A sentence of about 2 s (the corpus's).
const SHORT: &str = "He was not an ill disposed young man.";
/// About 10 s of speech (Jane Austen, Sense and Sensibility, chapter 1).
const TEN_SECONDS: &str = "The family of Dashwood had long been settled in Sussex. Their estate \
    was large, and their residence was at Norland Park, in the centre of their property, where, \
    for many generations, they had lived in so respectable a manner.";

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let video_one_core = args.iter().any(|a| a == "--one-core");
    let lib = plugin_library()?;
    println!("plugin: {}", lib.display());

    pin_to_cpu0()?;
    println!("\n1. text to FAP frames, through the plugin, on one core (CPU 0)");
    println!(
        "{:<10} {:>9} {:>8} {:>12} {:>12} {:>12} {:>10}",
        "utterance", "spoken s", "frames", "first frame", "whole", "real time x", "runs"
    );
    // Warm-up: the library is loaded and espeak-ng's data read once per
    // process, as in any long-running player.
    speak(&lib, SHORT)?;
    let runs = if quick { 5 } else { 25 };
    for (name, text) in [("2 s", SHORT), ("10 s", TEN_SECONDS)] {
        let mut firsts = Vec::new();
        let mut wholes = Vec::new();
        let mut spoken = 0.0;
        let mut frames = 0;
        for _ in 0..runs {
            let r = speak(&lib, text)?;
            firsts.push(r.first);
            wholes.push(r.whole);
            spoken = r.spoken_s;
            frames = r.frames;
        }
        let (first, whole) = (median(&mut firsts), median(&mut wholes));
        println!(
            "{name:<10} {spoken:>9.2} {frames:>8} {:>9.2} ms {:>9.2} ms {:>11.0}x {runs:>10}",
            first.as_secs_f64() * 1e3,
            whole.as_secs_f64() * 1e3,
            spoken / whole.as_secs_f64()
        );
    }

    if !video_one_core {
        unpin()?;
    }
    println!(
        "\n2. MP4 of the 10 s utterance, 25 fps, 384x384, demo face, H.264 + AAC through ffmpeg ({})",
        if video_one_core {
            "one core"
        } else {
            "every core"
        }
    );
    let video_runs = if quick { 1 } else { 3 };
    let mut times = Vec::new();
    let mut cpus = Vec::new();
    let mut spoken = 0.0;
    let mut frames = 0;
    for _ in 0..video_runs {
        let (t, cpu, s, n) = video(&lib, TEN_SECONDS)?;
        times.push(t);
        cpus.push(cpu);
        spoken = s;
        frames = n;
    }
    let t = median(&mut times);
    let cpu = median(&mut cpus);
    println!(
        "{frames} frames for {spoken:.2} s of speech in {:.2} s: {:.2}x real time ({:.1} frames/s), median of {video_runs}",
        t.as_secs_f64(),
        spoken / t.as_secs_f64(),
        frames as f64 / t.as_secs_f64()
    );
    // What one core would need if it had nothing else to do: on a loaded
    // machine the wall clock counts other programs' time as well.
    println!(
        "CPU time (this process and ffmpeg, user + system): {:.2} s: {:.2}x real time on one core",
        cpu.as_secs_f64(),
        spoken / cpu.as_secs_f64()
    );
    Ok(())
}

struct Spoken {
    first: Duration,
    whole: Duration,
    spoken_s: f64,
    frames: usize,
}

/// One utterance through the plugin: time to the first frame, to the last
/// frame and the audio.
fn speak(lib: &Path, text: &str) -> Result<Spoken> {
    let config = format!(r#"{{"text": "{text}"}}"#);
    let start = Instant::now();
    let mut source = fap_plugin_host::load(lib.to_str().context("a UTF-8 path")?, &config)?;
    let mut first = None;
    let mut frames = 0;
    loop {
        match source.pull()? {
            Pull::Frame(_) => {
                first.get_or_insert_with(|| start.elapsed());
                frames += 1;
            }
            // The command's player sleeps 2 ms; a benchmark hands the core
            // to the synthesis thread and asks again, so the times are the
            // source's, not a sleep's.
            Pull::Pending => std::thread::yield_now(),
            Pull::End => break,
        }
    }
    let spoken_s = match source.audio()? {
        Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        }) => samples.len() as f64 / f64::from(sample_rate) / f64::from(channels),
        other => bail!("the plugin gave no PCM audio: {other:?}"),
    };
    Ok(Spoken {
        first: first.context("no frame")?,
        whole: start.elapsed(),
        spoken_s,
        frames,
    })
}

/// The MP4 of `text` on the demo face: seconds to render and encode it
/// (wall clock, and CPU time of this process and of ffmpeg), the speech's
/// length, the frames.
fn video(lib: &Path, text: &str) -> Result<(Duration, Duration, f64, u64)> {
    use facekit_io::video::{Mp4Writer, PcmAudio, VideoAudio, VideoSpec};
    use facekit_render::{Camera, RenderOptions, Renderer, Textures};
    use player::{Engine, RecordLimits, Timeline};

    let face = facekit_demo::face();
    let engine = Engine::new(&face)?;
    let config = format!(r#"{{"text": "{text}"}}"#);
    let mut source = fap_plugin_host::load(lib.to_str().context("a UTF-8 path")?, &config)?;
    let (rate, samples) = match source.audio()? {
        Some(Audio::Pcm {
            sample_rate,
            samples,
            ..
        }) => (sample_rate, samples),
        other => bail!("no PCM audio: {other:?}"),
    };
    let spoken = samples.len() as f64 / f64::from(rate);
    let mut timeline = Timeline::new(source, 25, 1)?;
    let recording = timeline.record(&RecordLimits::default(), &mut |_| {})?;
    let frames = ((spoken * 25.0).round() as usize).max(1);
    let last = recording.len() - 1;
    let states: Vec<&player::FapState> = (0..frames)
        .map(|k| &recording.samples()[k.min(last)].state)
        .collect();
    let options = RenderOptions {
        width: 384,
        height: 384,
        margin: 0.12,
        ..Default::default()
    };
    let renderer = Renderer::new(&face, &Textures::new());
    let camera = Camera::framing(&engine.new_output(), &options);
    let out = std::env::temp_dir().join(format!("facekit-bench-speech-{}.mp4", std::process::id()));
    let spec = VideoSpec {
        width: 384,
        height: 384,
        fps_num: 25,
        fps_den: 1,
    };
    let start = Instant::now();
    let cpu_start = cpu_time();
    let audio = PcmAudio {
        sample_rate: rate,
        channels: 1,
        samples: &samples,
    };
    let mut mp4 = Mp4Writer::start(&out, &spec, Some(VideoAudio::Pcm(audio)))?;
    renderer.try_render_states(&engine, &states, &camera, &options, &mut |_, img| {
        mp4.push_rgb(&img.rgb).map_err(anyhow::Error::from)
    })?;
    let summary = mp4.finish()?;
    let t = start.elapsed();
    let cpu = cpu_time().saturating_sub(cpu_start);
    std::fs::remove_file(&out)?;
    Ok((t, cpu, spoken, summary.frames))
}

/// User and system time of this process (every thread) and of its
/// children that have ended (ffmpeg, once `finish` has waited for it).
#[allow(unsafe_code)]
fn cpu_time() -> Duration {
    let of = |who: libc::c_int| {
        // SAFETY: a zeroed rusage is a valid value; getrusage writes it.
        let mut u: libc::rusage = unsafe { std::mem::zeroed() };
        // SAFETY: `u` is a valid, writable rusage.
        if unsafe { libc::getrusage(who, &mut u) } != 0 {
            return Duration::ZERO;
        }
        let tv = |t: libc::timeval| {
            Duration::from_secs(t.tv_sec as u64) + Duration::from_micros(t.tv_usec as u64)
        };
        tv(u.ru_utime) + tv(u.ru_stime)
    };
    of(libc::RUSAGE_SELF) + of(libc::RUSAGE_CHILDREN)
}

fn median(v: &mut [Duration]) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// `libfap_espeak.so` beside this program (where `cargo build --release
/// -p fap-espeak-plugin` puts it), or on `FACEKIT_PLUGIN_PATH`.
fn plugin_library() -> Result<PathBuf> {
    fap_plugin_host::SearchPath::from_env()
        .find("fap-espeak")
        .context("build the plugin first: cargo build --release -p fap-espeak-plugin")
}

fn pin_to_cpu0() -> Result<()> {
    set_affinity(&[0])
}

fn unpin() -> Result<()> {
    // Not available_parallelism: it answers for the pinned mask.
    // SAFETY: sysconf only reads a system value.
    #[allow(unsafe_code)]
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) }.max(1) as usize;
    set_affinity(&(0..n).collect::<Vec<_>>())
}

#[allow(unsafe_code)]
fn set_affinity(cpus: &[usize]) -> Result<()> {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes inside it
    // for indices below CPU_SETSIZE; sched_setaffinity reads it (pid 0 is
    // this process's calling thread, and threads started later inherit it).
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            bail!("sched_setaffinity: {}", std::io::Error::last_os_error());
        }
    }
    Ok(())
}
