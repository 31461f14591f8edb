//! The subcommands.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use facekit_io::FrameDir;
use facekit_render::{Camera, Image, RenderOptions, Renderer, Texture, Textures, contact_sheet};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use player::{Engine, FapState, RecordLimits, Recording, Threads, Timeline};

use crate::fail::{self, Kind, Result};
use crate::load::{self, LoadedModel};
use crate::output::{self, OutputKind};
use crate::{Command, ImportKind, Look, PlayArgs, PluginsCommand, RenderArgs};

/// The options every subcommand shares.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `--parents`: create an output's missing folders.
    pub parents: bool,
    /// `--allow-path`: folders a model's urls may also name.
    pub allow: Vec<PathBuf>,
}

static OPTIONS: std::sync::OnceLock<Options> = std::sync::OnceLock::new();

/// Sets the shared options (once, from `main`).
pub fn set_options(options: Options) {
    let _ = OPTIONS.set(options);
}

/// The shared options.
pub fn options() -> &'static Options {
    OPTIONS.get_or_init(Options::default)
}

/// Checks an output before anything is written: it is none of the inputs
/// (by file identity), and its folder exists or `--parents` makes it.
fn prepare_output(path: &Path) -> Result<()> {
    let inputs = load::inputs();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    facekit_io::refuse_input_as_output(path, &inputs).map_err(load::io_failure)?;
    if options().parents {
        facekit_io::create_parents(path).map_err(load::io_failure)?;
    }
    Ok(())
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Info { model } => info(&model),
        Command::Play(args) => play(&args),
        Command::Say(args) => crate::say::run(&args),
        Command::Sync(args) => crate::sync::run(&args),
        Command::Serve(args) => crate::serve::run(&args),
        Command::Render(args) => render(&args),
        Command::Convert {
            model,
            out,
            batch: true,
            compact,
            scene,
            ..
        } => match compact.compaction() {
            Some(_) => Err(crate::fail::usage(
                "--quantize, --meshopt and --compact are for one GLB, not --batch",
            )),
            None => crate::scene::batch(&model, &out, &scene),
        },
        Command::Convert {
            model,
            out,
            morphs,
            compact,
            scene,
            ..
        } => convert(&model, &out, &morphs, compact.for_output(&out)?, &scene),
        Command::Import(args) => import(args.kind),
        Command::ConvertStream(args) => crate::convert_stream::run(&args),
        Command::Clone(args) => crate::clone::run(&args),
        Command::Fdp { command } => crate::clone::fdp(&command),
        Command::Compose(args) => crate::compose::run(&args),
        Command::Check(args) => crate::check::run(&args),
        Command::Plugins {
            command: PluginsCommand::List,
        } => plugins_list(),
        Command::Encode {
            input,
            output,
            quant,
            intra_period,
        } => encode(&input, &output, quant, intra_period),
        Command::Decode { input, output } => decode(&input, &output),
        Command::Demo { out, size } => demo(&out, size),
    }
}

// ---------------------------------------------------------------------------
// Helpers

/// A progress bar on stderr when it is a terminal, hidden otherwise.
fn progress(len: Option<u64>, what: &str) -> ProgressBar {
    let bar = match len {
        Some(n) => ProgressBar::new(n),
        None => ProgressBar::new_spinner(),
    };
    if std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        let style = if len.is_some() {
            ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}/{duration}")
        } else {
            ProgressStyle::with_template("{msg:>12} {spinner} {pos} frames {elapsed}")
        };
        if let Ok(s) = style {
            bar.set_style(s.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar
}

fn engine_of(loaded: &LoadedModel) -> Result<Engine> {
    Engine::new(&loaded.model).map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", loaded.label)))
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = match s.split_once(['x', 'X']) {
        Some((w, h)) => (w, h),
        None => (s, s),
    };
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (16..=8192).contains(&n))
    };
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(fail::usage(format!(
            "--size {}: give WIDTH or WIDTHxHEIGHT, each 16..=8192 pixels",
            fap_codec::quote(s)
        ))),
    }
}

fn render_options(look: &Look) -> Result<RenderOptions> {
    let (width, height) = parse_size(&look.size)?;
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

/// Everything needed to render frames of one model.
struct Stage<'a> {
    engine: &'a Engine,
    renderer: Renderer,
    camera: Camera,
    options: RenderOptions,
}

impl<'a> Stage<'a> {
    fn new(loaded: &LoadedModel, engine: &'a Engine, options: RenderOptions) -> Stage<'a> {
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
        // Frame the neutral face so the camera stays put over an animation.
        let camera = Camera::framing(&engine.new_output(), &options);
        Stage {
            engine,
            renderer,
            camera,
            options,
        }
    }

    /// One frame; a model too costly to draw whole within the render budget
    /// (even at one sample a pixel) is an error, never a partial picture.
    fn image(&self, state: &FapState, out: &mut player::DeformedFace) -> Result<Image> {
        self.engine.evaluate_with(state, out, Threads::Single);
        self.renderer
            .try_render(out, &self.camera, &self.options)
            .map_err(fail::runtime)
    }

    /// Renders `states` on every core; `done` gets each image in order.
    fn images<S: std::borrow::Borrow<FapState> + Sync>(
        &self,
        states: &[S],
        bar: &ProgressBar,
        done: &mut dyn FnMut(usize, Image) -> Result<()>,
    ) -> Result<()> {
        self.renderer.try_render_states(
            self.engine,
            states,
            &self.camera,
            &self.options,
            &mut |i, img| {
                bar.inc(1);
                done(i, img)
            },
        )
    }
}

fn png_of(image: &Image) -> Result<Vec<u8>> {
    image.to_png().map_err(fail::runtime)
}

/// `--fps` as a fraction.
fn ratio(fps: f64) -> Result<(u32, u32)> {
    fap_source::StreamInfo::fps_fraction(fps)
        .filter(|_| fps <= 1000.0)
        .ok_or_else(|| fail::usage(format!("--fps {fps:?}: give a rate in (0, 1000]")))
}

/// A source behind a timeline at the output rate, with how long to play it.
struct Playing {
    timeline: Timeline<Box<dyn fap_source::FapSource>>,
    limits: RecordLimits,
    label: String,
    /// The number of output frames, when the source says how long it is.
    expected: Option<u64>,
}

/// Puts the source behind a timeline at `--fps` (or its own rate) and
/// works out how long to play it (`--duration`, its own length, or 600 s).
fn open_timeline(
    opened: load::OpenedSource,
    fps: Option<f64>,
    duration: Option<f64>,
) -> Result<Playing> {
    let label = opened.label.clone();
    let info = opened.source.info();
    let timeline = match fps {
        Some(f) => {
            let (n, d) = ratio(f)?;
            Timeline::new(opened.source, n, d)
        }
        None => Timeline::at_source_rate(opened.source),
    }
    .map_err(|e| fail::runtime(format!("{label}: {e}")))?;
    let limit_s = match (duration, info.duration_us) {
        (Some(d), _) if d > 0.0 && d.is_finite() => Some(d),
        (Some(d), _) => {
            return Err(fail::usage(format!(
                "--duration {d}: give a positive number of seconds"
            )));
        }
        (None, Some(_)) => None,
        (None, None) => {
            eprintln!(
                "note: {label} does not say how long it is; stopping after 600 s (set --duration)"
            );
            Some(600.0)
        }
    };
    let expected = timeline.frame_count().map(|n| match limit_s {
        Some(s) => n.min((s * timeline.info().fps()).ceil() as u64),
        None => n,
    });
    Ok(Playing {
        timeline,
        limits: RecordLimits {
            duration_s: limit_s,
            ..RecordLimits::default()
        },
        label,
        expected,
    })
}

/// A timeline's error, sorted into an exit code.
fn timeline_failure(label: &str, e: player::TimelineError) -> fail::Failure {
    match e {
        player::TimelineError::Source(e) => load::source_error(label, e),
        e @ player::TimelineError::OutOfOrder { .. } => {
            fail::Failure::new(Kind::Invalid, anyhow::anyhow!("{label}: {e}"))
        }
        e => fail::runtime(format!("{label}: {e}")),
    }
}

/// An error while playing: the timeline's, or one of the output's.
enum PlayError {
    Timeline(player::TimelineError),
    Output(fail::Failure),
}

impl From<player::TimelineError> for PlayError {
    fn from(e: player::TimelineError) -> Self {
        PlayError::Timeline(e)
    }
}

impl PlayError {
    fn failure(self, label: &str) -> fail::Failure {
        match self {
            PlayError::Timeline(e) => timeline_failure(label, e),
            PlayError::Output(f) => f,
        }
    }
}

fn no_frames(label: &str) -> fail::Failure {
    fail::Failure::new(Kind::Invalid, anyhow::anyhow!("{label} gave no frames"))
}

/// Plays the source through a timeline and records every output state
/// (for outputs that hold every sample: a GLB animation, the demo).
fn sample(
    opened: load::OpenedSource,
    fps: Option<f64>,
    duration: Option<f64>,
) -> Result<Recording> {
    record(open_timeline(opened, fps, duration)?)
}

fn record(mut playing: Playing) -> Result<Recording> {
    let bar = progress(playing.expected, "playing");
    let recording = playing
        .timeline
        .record(&playing.limits, &mut |_| bar.inc(1))
        .map_err(|e| timeline_failure(&playing.label, e))?;
    bar.finish_and_clear();
    if recording.is_empty() {
        return Err(no_frames(&playing.label));
    }
    Ok(recording)
}

/// Output frames rendered together (on every core) while streaming: what a
/// play holds at once, whatever its length.
const STREAM_BATCH: usize = 64;

/// Plays the source into a folder of PNG frames, rendering a batch at a
/// time as the frames come: memory does not grow with the stream.
fn stream_frames(
    stage: &Stage<'_>,
    mut playing: Playing,
    dir: &Path,
) -> Result<(PathBuf, u64, f64)> {
    prepare_output(dir)?;
    let mut frames = FrameDir::create(dir).map_err(load::io_failure)?;
    let bar = progress(playing.expected, "frames");
    let mut batch: Vec<FapState> = Vec::with_capacity(STREAM_BATCH);
    let mut written = 0usize;
    let mut last_s = 0.0;
    let mut flush = |batch: &mut Vec<FapState>, written: &mut usize| -> Result<()> {
        let base = *written;
        stage.images(batch, &bar, &mut |i, img| {
            frames
                .write(base + i, &png_of(&img)?)
                .map_err(load::io_failure)
        })?;
        *written += batch.len();
        batch.clear();
        Ok(())
    };
    let given = playing
        .timeline
        .play(&playing.limits, &mut |f| {
            last_s = f.time_us as f64 * 1e-6;
            batch.push(f.state);
            if batch.len() == STREAM_BATCH {
                flush(&mut batch, &mut written).map_err(PlayError::Output)?;
            }
            Ok(())
        })
        .map_err(|e: PlayError| e.failure(&playing.label))?;
    flush(&mut batch, &mut written)?;
    bar.finish_and_clear();
    if given == 0 {
        return Err(no_frames(&playing.label));
    }
    let dir = frames.commit().map_err(load::io_failure)?;
    Ok((dir, given, last_s))
}

/// Keeps a bounded, evenly spread choice of a stream's frames for a
/// contact sheet: every `stride`-th frame, the stride doubling whenever more
/// than `4 n` are kept, and the last frame.
struct SheetSampler {
    n: usize,
    stride: u64,
    kept: Vec<(u64, FapState)>,
    last: Option<(u64, FapState)>,
    seen: u64,
}

impl SheetSampler {
    fn new(n: usize) -> SheetSampler {
        SheetSampler {
            n: n.max(1),
            stride: 1,
            kept: Vec::new(),
            last: None,
            seen: 0,
        }
    }

    fn offer(&mut self, state: FapState) {
        let i = self.seen;
        self.seen += 1;
        if i.is_multiple_of(self.stride) {
            self.kept.push((i, state.clone()));
            if self.kept.len() > 4 * self.n {
                self.stride *= 2;
                let stride = self.stride;
                self.kept.retain(|(k, _)| k.is_multiple_of(stride));
            }
        }
        self.last = Some((i, state));
    }

    /// The frames for the sheet: for each of `sheet_indices(seen, n)`, the
    /// kept frame nearest to it (the very one while the stream is short).
    fn picks(mut self) -> Vec<FapState> {
        if let Some(last) = self.last.take()
            && self.kept.last().is_none_or(|k| k.0 != last.0)
        {
            self.kept.push(last);
        }
        if self.kept.is_empty() {
            return Vec::new();
        }
        sheet_indices(self.seen as usize, self.n)
            .into_iter()
            .map(|target| {
                let target = target as u64;
                let at = self.kept.partition_point(|(k, _)| *k < target);
                let best = [at.saturating_sub(1), at.min(self.kept.len() - 1)]
                    .into_iter()
                    .min_by_key(|&j| self.kept[j].0.abs_diff(target))
                    .unwrap_or(0);
                self.kept[best].1.clone()
            })
            .collect()
    }
}

/// Plays the source into a contact sheet of `n` frames spread over it,
/// keeping a bounded number of frames whatever the stream's length.
fn stream_sheet(stage: &Stage<'_>, mut playing: Playing, n: usize, path: &Path) -> Result<u64> {
    let bar = progress(playing.expected, "playing");
    let mut sampler = SheetSampler::new(n);
    let given = playing
        .timeline
        .play(&playing.limits, &mut |f| {
            bar.inc(1);
            sampler.offer(f.state);
            Ok::<(), player::TimelineError>(())
        })
        .map_err(|e| timeline_failure(&playing.label, e))?;
    bar.finish_and_clear();
    if given == 0 {
        return Err(no_frames(&playing.label));
    }
    write_sheet_of(stage, &sampler.picks(), path)?;
    Ok(given)
}

/// Writes the frames of `states` as PNGs into the folder `dir`.
fn write_frames(stage: &Stage<'_>, recording: &Recording, dir: &Path) -> Result<PathBuf> {
    prepare_output(dir)?;
    let mut frames = FrameDir::create(dir).map_err(load::io_failure)?;
    let bar = progress(Some(recording.len() as u64), "frames");
    stage.images(recording.samples(), &bar, &mut |i, img| {
        frames.write(i, &png_of(&img)?).map_err(load::io_failure)
    })?;
    bar.finish_and_clear();
    frames.commit().map_err(load::io_failure)
}

/// Picks up to `n` sample indices spread evenly over `len` samples.
fn sheet_indices(len: usize, n: usize) -> Vec<usize> {
    let n = n.clamp(1, len.max(1));
    if n == 1 {
        return vec![0];
    }
    (0..n).map(|k| k * (len - 1) / (n - 1)).collect()
}

fn write_sheet(stage: &Stage<'_>, recording: &Recording, n: usize, path: &Path) -> Result<()> {
    let samples = recording.samples();
    let picks: Vec<FapState> = sheet_indices(samples.len(), n)
        .into_iter()
        .map(|i| samples[i].state.clone())
        .collect();
    write_sheet_of(stage, &picks, path)
}

fn write_sheet_of(stage: &Stage<'_>, picks: &[FapState], path: &Path) -> Result<()> {
    let bar = progress(Some(picks.len() as u64), "sheet");
    let mut images = Vec::with_capacity(picks.len());
    stage.images(picks, &bar, &mut |_, img| {
        images.push(img);
        Ok(())
    })?;
    bar.finish_and_clear();
    let columns = (picks.len() as f64).sqrt().ceil() as u32;
    let sheet = contact_sheet(&images, columns.max(1), 6, stage.options.background)
        .map_err(fail::runtime)?;
    write_file(path, &png_of(&sheet)?)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    prepare_output(path)?;
    facekit_io::write_atomically(path, bytes).map_err(load::io_failure)
}

fn glb_bytes(
    loaded: &LoadedModel,
    engine: &Engine,
    recording: Option<(&Recording, &str)>,
    sound: Option<String>,
) -> Result<facekit_gltf::Glb> {
    let anim = recording.map(|(r, name)| facekit_gltf::Animation {
        name: name.to_string(),
        recording: r.clone(),
        sound,
    });
    facekit_gltf::write_glb_with_images(&loaded.model, engine, anim.as_ref(), &loaded.images)
        .map_err(fail::runtime)
}

fn glb_note(glb: &facekit_gltf::Glb) -> String {
    let s = &glb.summary;
    let mut note = format!(
        "{} meshes, {} vertices, {} morph targets",
        s.meshes, s.vertices, s.morph_targets
    );
    if s.animation_samples > 0 {
        note += &format!(", animation of {} samples", s.animation_samples);
    }
    note
}

// ---------------------------------------------------------------------------
// info

fn info(model: &str) -> Result<()> {
    let loaded = load::model(model)?;
    let m = &loaded.model;
    say!(
        "{}: {}\n{}",
        loaded.label,
        m.name,
        m.summary().to_string().trim_end()
    );
    Ok(())
}

// ---------------------------------------------------------------------------
// play, render, convert

fn play(args: &PlayArgs) -> Result<()> {
    let compaction = args.compact.for_output(&args.out)?;
    if crate::say::is_video(&args.out) {
        return crate::say::play_with_sound(args);
    }
    let kind = output::output_kind(&args.out)?;
    if args.max_frames == 0 {
        return Err(fail::usage("--max-frames must be at least 1"));
    }
    let loaded = load::model(&args.model)?;
    let engine = engine_of(&loaded)?;
    let mut opened = load::source(&args.source, args.config.as_deref())?;
    let label = opened.label.clone();
    // A GLB gets the source's sound beside it, as a WAV file of its stem.
    let sound = match &kind {
        OutputKind::Glb(_) => crate::say::audio_of(opened.source.as_mut(), &label)?,
        _ => None,
    };
    let mut playing = open_timeline(opened, args.fps, args.duration)?;
    match kind {
        OutputKind::Glb(path) => {
            // A GLB animation holds every sample: bounded by --max-frames,
            // checked before playing when the source says how long it is,
            // and as it plays otherwise.
            let too_long = |frames: String| {
                fail::usage(format!(
                    "{label}: the GLB animation would hold {frames} frames, more than --max-frames {} \
                     (a GLB keeps every sample); lower --fps, give --duration, or raise --max-frames",
                    args.max_frames
                ))
            };
            if let Some(n) = playing.expected
                && n > args.max_frames
            {
                return Err(too_long(n.to_string()));
            }
            playing.limits.max_frames = Some(args.max_frames + 1);
            let recording = record(playing)?;
            if recording.len() as u64 > args.max_frames {
                return Err(too_long(format!("over {}", args.max_frames)));
            }
            let sound_name = sound
                .as_ref()
                .and_then(|_| crate::say::wav_name_beside(&path));
            let glb = glb_bytes(&loaded, &engine, Some((&recording, &label)), sound_name)?;
            let bytes = crate::compact::apply(&glb.bytes, compaction, &label)?;
            write_file(&path, &bytes)?;
            say!("wrote {} ({})", path.display(), glb_note(&glb));
            if let Some(sound) = &sound {
                let wav = crate::say::write_wav_beside(&path, sound)?;
                say!("wrote {} (the sound of {label})", wav.display());
            }
        }
        OutputKind::Frames(dir) => {
            let stage = Stage::new(&loaded, &engine, render_options(&args.look)?);
            let (dir, frames, seconds) = stream_frames(&stage, playing, &dir)?;
            say!(
                "wrote {frames} PNG frames ({seconds:.2} s) to {}",
                dir.display()
            );
        }
        OutputKind::Sheet(path) => {
            let stage = Stage::new(&loaded, &engine, render_options(&args.look)?);
            prepare_output(&path)?;
            let frames = stream_sheet(&stage, playing, args.sheet_frames, &path)?;
            say!(
                "wrote {} (contact sheet of {} of {frames} frames)",
                path.display(),
                (args.sheet_frames as u64).min(frames),
            );
        }
    }
    Ok(())
}

/// `N=V` or `name=V` to (FAP number, value).
fn parse_fap(s: &str) -> Result<(usize, f32)> {
    let bad = || {
        fail::usage(format!(
            "--fap {}: give FAP=VALUE, the FAP as 3..=68 or its name (e.g. open_jaw=400)",
            fap_codec::quote(s)
        ))
    };
    let (f, v) = s.split_once('=').ok_or_else(bad)?;
    let fap = match f.trim().parse::<usize>() {
        Ok(n) => n,
        Err(_) => fat::fap::by_any_name(f.trim())
            .map(|i| i.number)
            .ok_or_else(bad)?,
    };
    let value: f32 = v.trim().parse().map_err(|_| bad())?;
    if !(3..=68).contains(&fap) || !value.is_finite() {
        return Err(bad());
    }
    Ok((fap, value))
}

fn render(args: &RenderArgs) -> Result<()> {
    let path = PathBuf::from(&args.out);
    if facekit_io::extension(&path).as_deref() != Some("png") {
        return Err(fail::usage(format!(
            "--out {}: render writes a .png",
            args.out
        )));
    }
    let loaded = load::model(&args.model)?;
    let engine = engine_of(&loaded)?;
    let mut state = FapState::default();
    let has_table = |t: fat::FatTarget| loaded.model.fats.iter().any(|f| f.target == t);
    for f in &args.faps {
        let (fap, value) = parse_fap(f)?;
        // The same check as for a frame in a file: finite, within what the
        // FBA bitstream can carry.
        let mut frame = fat::FapFrame::default();
        frame
            .set(fap, value)
            .map_err(|e| fail::usage(format!("--fap {f}: {e}")))?;
        frame
            .validate()
            .map_err(|e| fail::usage(format!("--fap {f}: {e}")))?;
        state
            .set_fap(fap, value)
            .map_err(|e| fail::usage(format!("--fap {f}: {e}")))?;
        // Eyeballs and head move by the standard's motion without a table.
        let standard_motion = matches!(fap, 23..=28 | 48..=50);
        if !standard_motion && !has_table(fat::FatTarget::LowLevel(fap)) {
            eprintln!(
                "warning: --fap {f}: {} has no table for FAP {fap}; it changes nothing",
                loaded.label
            );
        }
    }
    if let Some(v) = &args.viseme {
        let n = v
            .parse::<usize>()
            .ok()
            .or_else(|| fat::viseme::by_name(v).map(|i| usize::from(i.number)))
            .filter(|n| (1..=14).contains(n))
            .ok_or_else(|| {
                fail::usage(format!(
                    "--viseme {}: give 1..=14 or a viseme name (viseme_aa ...)",
                    fap_codec::quote(v)
                ))
            })?;
        state.visemes[n] = 1.0;
        if !has_table(fat::FatTarget::Viseme(n as u8)) {
            eprintln!(
                "warning: --viseme {v}: {} has no table for this viseme; the face stays neutral",
                loaded.label
            );
        }
    }
    if let Some(e) = &args.expression {
        let n = e
            .parse::<usize>()
            .ok()
            .or_else(|| fat::expression::by_name(e).map(|i| usize::from(i.number)))
            .filter(|n| (1..=6).contains(n))
            .ok_or_else(|| {
                fail::usage(format!(
                    "--expression {}: give 1..=6 or an expression name (joy ...)",
                    fap_codec::quote(e)
                ))
            })?;
        state.expressions[n] = 1.0;
        if !has_table(fat::FatTarget::Expression(n as u8)) {
            eprintln!(
                "warning: --expression {e}: {} has no table for this expression; the face stays neutral",
                loaded.label
            );
        }
    }
    let stage = Stage::new(&loaded, &engine, render_options(&args.look)?);
    let mut out = engine.new_output();
    let image = stage.image(&state, &mut out)?;
    write_file(&path, &png_of(&image)?)?;
    say!(
        "wrote {} ({} x {})",
        path.display(),
        image.width,
        image.height
    );
    Ok(())
}

fn convert(
    model: &str,
    out: &str,
    morphs: &str,
    compaction: Option<facekit_gltf::compact::Compaction>,
    scene: &crate::scene::SceneArgs,
) -> Result<()> {
    // A plain scene to GLB goes through the scene exporter; face models stay here.
    if let Some(done) = crate::scene::convert(model, out, compaction, scene) {
        return done;
    }
    let loaded = load::model(model)?;
    prepare_output(Path::new(out))?;
    if crate::morphs::is_vrm(out) {
        return crate::morphs::write_vrm(&loaded, Path::new(out), morphs);
    }
    if morphs != "mpeg4" || compaction.is_some() {
        return crate::morphs::write_glb(&loaded, Path::new(out), morphs, compaction);
    }
    let note = facekit_io::write_model(&loaded.model, &loaded.images, Path::new(out))
        .map_err(load::io_failure)?;
    say!("{note}");
    Ok(())
}

// ---------------------------------------------------------------------------
// import

fn import(kind: ImportKind) -> Result<()> {
    use facekit_io::import;
    let (model, out, dir) = match kind {
        ImportKind::Candide3 { wfm, out } => {
            let path = PathBuf::from(&wfm);
            load::note_input(&path);
            (
                import::candide3(&path),
                out,
                path.parent().map(Path::to_owned),
            )
        }
        ImportKind::Obj { objs, fdp, out } => {
            let paths: Vec<PathBuf> = objs.iter().map(PathBuf::from).collect();
            paths.iter().for_each(|p| load::note_input(p));
            if let Some(f) = &fdp {
                load::note_input(Path::new(f));
            }
            let dir = paths.first().and_then(|p| p.parent().map(Path::to_owned));
            (import::obj(&paths, fdp.as_deref().map(Path::new)), out, dir)
        }
        ImportKind::Vrml { wrl, out } => {
            let path = PathBuf::from(&wrl);
            load::note_input(&path);
            let model = import::vrml_allowing(&path, &options().allow).map(|(m, warnings)| {
                for w in warnings.iter().filter(|_| !crate::check::quiet()) {
                    eprintln!("warning: {w}");
                }
                m
            });
            (model, out, path.parent().map(Path::to_owned))
        }
        ImportKind::Morphfaces { dir, out } => {
            let path = PathBuf::from(&dir);
            (import::morphfaces(&path).map(|m| m.model), out, Some(path))
        }
    };
    let model = model.map_err(load::io_failure)?;
    say!(
        "imported {} ({} meshes, {} FATs)",
        model.name,
        model.meshes.len(),
        model.fats.len()
    );
    let dir = dir
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or_else(|| ".".into());
    let policy = options()
        .allow
        .iter()
        .fold(facekit_io::ReadPolicy::for_model(&dir), |p, d| p.allow(d));
    let (images, warnings) = facekit_io::read_images(&model, &policy);
    for w in warnings {
        eprintln!("{w}");
    }
    prepare_output(Path::new(&out))?;
    let note =
        facekit_io::write_model(&model, &images, Path::new(&out)).map_err(load::io_failure)?;
    say!("{note}");
    Ok(())
}

// ---------------------------------------------------------------------------
// plugins, encode, decode

fn plugins_list() -> Result<()> {
    let search = fap_plugin_host::SearchPath::from_env();
    let found = search.discover();
    let dirs: Vec<String> = search
        .dirs()
        .iter()
        .map(|d| d.display().to_string())
        .collect();
    say!(
        "search path: {}",
        if dirs.is_empty() {
            "(empty)".into()
        } else {
            dirs.join(":")
        }
    );
    if found.plugins.is_empty() {
        say!("no plugins found");
    }
    for p in &found.plugins {
        say!(
            "{}  {} {}  (ABI {}.{})  {}",
            p.id,
            p.name,
            p.version,
            p.abi_major,
            p.abi_minor,
            p.path.display()
        );
        if let Some(d) = &p.description {
            say!("    {d}");
        }
    }
    for problem in &found.problems {
        eprintln!("warning: {problem}");
    }
    Ok(())
}

fn encode(input: &str, output: &str, quant: u8, intra_period: u32) -> Result<()> {
    use fap_codec::fba::{EncodeStreamError, Encoder, EncoderConfig};
    if quant > 31 {
        return Err(fail::usage(format!("--quant {quant}: fap_quant is 0..=31")));
    }
    let path = Path::new(input);
    load::note_input(path);
    if !path.exists() {
        return Err(fail::Failure::new(
            Kind::Missing,
            anyhow::anyhow!("{input}: no such file"),
        ));
    }
    // Streamed: frames are read, coded and written a group at a time, so
    // memory does not grow with the file (a 1.5 GB .fap takes a few MB).
    // A file that cannot be opened or read (a folder, a device, a FIFO) is
    // exit 4, like every other input; a malformed one is 3.
    let mut reader = fap_codec::text::FapFileReader::open(path).map_err(|e| match e.kind {
        fap_codec::text::TextErrorKind::Io(_) => fail::Failure::new(Kind::Missing, e),
        _ => fail::invalid(e),
    })?;
    let config = EncoderConfig {
        fap_quant: quant,
        fps: reader.header().fps,
        intra_period,
        ..EncoderConfig::default()
    };
    let encoder = Encoder::new(config).map_err(|e| fail::usage(format!("{input}: {e}")))?;
    let out = Path::new(output);
    prepare_output(out)?;
    let coded = |e: EncodeStreamError| match e {
        EncodeStreamError::Encode(e) => fail::invalid(anyhow::anyhow!("{input}: {e}")),
        EncodeStreamError::Io(e) => fail::runtime(format!("cannot write {output}: {e}")),
    };
    let bar = progress(
        Some(reader.header().frame_count).filter(|&n| n > 0),
        "encoding",
    );
    let done = facekit_io::write_atomically_with(out, |w| {
        let mut stream = encoder.stream(w);
        for frame in reader.by_ref() {
            stream.push(frame.map_err(fail::invalid)?).map_err(coded)?;
            bar.inc(1);
        }
        if stream.frames() == 0 {
            return Err(fail::invalid(anyhow::anyhow!(
                "{input}: the file has no frames"
            )));
        }
        let done = stream.finish().map_err(coded)?;
        Ok((done.intra_frames, done.predicted_frames, done.summary))
    })
    .map_err(load::io_failure)?;
    bar.finish_and_clear();
    let (intra, predicted, s) = done?;
    say!(
        "wrote {output}: {} frames ({intra} intra, {predicted} predicted), {:.2} s at {} fps, {} bytes, {:.3} kbit/s",
        s.frames,
        s.duration_s,
        encoder.coded_fps(),
        s.bytes,
        s.bitrate_kbps
    );
    say!(
        "error against {input} (fap_quant {quant}): RMS {:.3} FAPU, max {:.3} FAPU over {} values",
        s.rms_error,
        s.max_error,
        s.values
    );
    Ok(())
}

fn decode(input: &str, output: &str) -> Result<()> {
    use fap_codec::fba::{Decoder, SummaryTally};
    load::note_input(Path::new(input));
    let bytes = fail::read_file(Path::new(input))?;
    let size = bytes.len();
    let malformed = |e: fap_codec::fba::FbaError| fail::invalid(anyhow::anyhow!("{input}: {e}"));
    // A first pass checks the whole stream and counts its frames (the .fap
    // header states the count) before anything is written; the second
    // writes them as they decode. Neither keeps the frames.
    let mut probe = Decoder::new(&bytes[..]).map_err(malformed)?;
    let mut tally = SummaryTally::default();
    let mut count = 0u64;
    while let Some(f) = probe.next_frame().map_err(malformed)? {
        tally.add(&f, &f);
        count += 1;
    }
    let params = probe.params();
    let fps = params.map_or(fap_codec::fba::DEFAULT_FPS, |p| p.fps);
    let name = Path::new(output)
        .file_stem()
        .map_or("facekit".into(), |s| s.to_string_lossy().into_owned());
    let header = fap_codec::text::FapHeader::new(name, fps, count);
    let out = Path::new(output);
    prepare_output(out)?;
    facekit_io::write_atomically_with(out, |w| {
        let mut writer = fap_codec::text::FapFileWriter::new(w, &header).map_err(fail::runtime)?;
        let mut decoder = Decoder::new(&bytes[..]).map_err(malformed)?;
        while let Some(f) = decoder.next_frame().map_err(malformed)? {
            writer.write_frame(&f).map_err(fail::runtime)?;
        }
        writer.finish().map_err(fail::runtime)?;
        Ok::<(), fail::Failure>(())
    })
    .map_err(load::io_failure)??;
    let s = tally.summary(size, fps);
    say!(
        "wrote {output}: {} frames, {:.2} s at {fps} fps; the stream is {size} bytes, {:.3} kbit/s{}",
        s.frames,
        s.duration_s,
        s.bitrate_kbps,
        params.map_or(String::new(), |p| format!(", fap_quant {}", p.fap_quant))
    );
    Ok(())
}

// ---------------------------------------------------------------------------
// demo

fn demo(out: &str, size: u32) -> Result<()> {
    if !(16..=4096).contains(&size) {
        return Err(fail::usage("--size must be 16..=4096 pixels"));
    }
    let start = Instant::now();
    let dir = PathBuf::from(out);
    // The folder the user named is made; its parents only with --parents.
    if options().parents {
        std::fs::create_dir_all(&dir)
    } else {
        std::fs::create_dir(&dir).or_else(|e| if dir.is_dir() { Ok(()) } else { Err(e) })
    }
    .map_err(|e| fail::runtime(format!("cannot create {}: {e}", dir.display())))?;
    let loaded = load::model("demo")?;
    let engine = engine_of(&loaded)?;
    let opened = load::source("demo", None)?;
    let recording = sample(opened, None, None)?;

    let glb_path = dir.join("demo.glb");
    let glb = glb_bytes(&loaded, &engine, Some((&recording, "demo")), None)?;
    write_file(&glb_path, &glb.bytes)?;

    let options = RenderOptions {
        width: size,
        height: size,
        margin: 0.12,
        ..Default::default()
    };
    let stage = Stage::new(&loaded, &engine, options);
    let frames = write_frames(&stage, &recording, &dir.join("frames"))?;
    let sheet_path = dir.join("contact-sheet.png");
    let sheet_stage = Stage::new(
        &loaded,
        &engine,
        RenderOptions {
            width: 256,
            height: 256,
            margin: 0.12,
            ..Default::default()
        },
    );
    write_sheet(&sheet_stage, &recording, 16, &sheet_path)?;

    say!(
        "facekit demo: the built-in face played by the built-in sequence ({:.1} s at 25 fps)",
        recording.samples().last().map_or(0.0, |s| s.time_s) + 0.04
    );
    say!("  {}  ({})", glb_path.display(), glb_note(&glb));
    say!(
        "  {}/  ({} PNG frames, {size} x {size})",
        frames.display(),
        recording.len()
    );
    say!("  {}  (16 frames)", sheet_path.display());
    say!("done in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
