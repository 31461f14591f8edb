//! The subcommands.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fat::{FaceModel, FatTarget};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use player::render::{Camera, Image, RenderOptions, Renderer, contact_sheet};
use player::{Engine, FapState, Step, Threads, Timeline};

use crate::fail::{self, Kind, Result};
use crate::load::{self, LoadedModel};
use crate::output::{self, FrameDir, OutputKind};
use crate::{Command, ImportKind, Look, PlayArgs, PluginsCommand, RenderArgs};

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Info { model } => info(&model),
        Command::Play(args) => play(&args),
        Command::Render(args) => render(&args),
        Command::Convert { model, out } => convert(&model, &out),
        Command::Import(args) => import(args.kind),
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
            "--size {s}: give WIDTH or WIDTHxHEIGHT, each 16..=8192 pixels"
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
        let images = load::image_files(&loaded.model, loaded.dir.as_deref(), &mut |w| {
            eprintln!("{w}")
        });
        let textures = load::textures(&images, &mut |w| eprintln!("{w}"));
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

    fn image(&self, state: &FapState, out: &mut player::DeformedFace) -> Image {
        self.engine.evaluate_with(state, out, Threads::Single);
        self.renderer.render(out, &self.camera, &self.options)
    }

    /// Renders `states` on every core; `done` gets each image in order.
    fn images(
        &self,
        states: &[FapState],
        bar: &ProgressBar,
        done: &mut dyn FnMut(usize, Image) -> Result<()>,
    ) -> Result<()> {
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, 16);
        let batch = threads * 2;
        for (b, chunk) in states.chunks(batch).enumerate() {
            let per = chunk.len().div_ceil(threads);
            let images: Vec<Image> = std::thread::scope(|s| {
                let handles: Vec<_> = chunk
                    .chunks(per)
                    .map(|part| {
                        s.spawn(move || {
                            let mut out = self.engine.new_output();
                            part.iter()
                                .map(|st| self.image(st, &mut out))
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .flat_map(|h| h.join().expect("render thread"))
                    .collect()
            });
            for (i, img) in images.into_iter().enumerate() {
                done(b * batch + i, img)?;
                bar.inc(1);
            }
        }
        Ok(())
    }
}

fn png_of(image: &Image) -> Result<Vec<u8>> {
    image.to_png().map_err(fail::runtime)
}

/// Samples of a stream: times (s) and states at the output rate.
struct Samples {
    times: Vec<f32>,
    states: Vec<FapState>,
}

/// A frame rate as a fraction.
fn ratio(fps: f64) -> Result<(u32, u32)> {
    if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
        return Err(fail::usage(format!(
            "--fps {fps}: give a rate in (0, 1000]"
        )));
    }
    if (fps - fps.round()).abs() < 1e-9 {
        return Ok((fps.round() as u32, 1));
    }
    let den = 1000u32;
    Ok(((fps * f64::from(den)).round() as u32, den))
}

/// Plays the source through a timeline and keeps every output state.
fn sample(opened: load::OpenedSource, fps: Option<f64>, duration: Option<f64>) -> Result<Samples> {
    let label = opened.label.clone();
    let is_file = opened.is_file;
    let info = opened.source.info();
    let mut timeline = match fps {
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
    let bar = progress(expected, "playing");
    let mut samples = Samples {
        times: Vec::new(),
        states: Vec::new(),
    };
    let mut waited = Instant::now();
    loop {
        match timeline.step() {
            Ok(Step::Frame(f)) => {
                let t = f.time_us as f64 * 1e-6;
                if limit_s.is_some_and(|l| t >= l) {
                    break;
                }
                samples.times.push(t as f32);
                samples.states.push(f.state);
                bar.inc(1);
                waited = Instant::now();
            }
            Ok(Step::Pending) => {
                if waited.elapsed() > Duration::from_secs(30) {
                    return Err(fail::runtime(format!("{label} sent no frame for 30 s")));
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(Step::End) => break,
            Err(player::TimelineError::Source(e)) => {
                return Err(load::source_error(&label, e, is_file));
            }
            Err(e) => {
                let kind = if is_file {
                    Kind::Invalid
                } else {
                    Kind::Runtime
                };
                return Err(fail::Failure::new(kind, anyhow::anyhow!("{label}: {e}")));
            }
        }
    }
    bar.finish_and_clear();
    if samples.states.is_empty() {
        let kind = if is_file {
            Kind::Invalid
        } else {
            Kind::Runtime
        };
        return Err(fail::Failure::new(
            kind,
            anyhow::anyhow!("{label} gave no frames"),
        ));
    }
    Ok(samples)
}

/// Writes the frames of `states` as PNGs into the folder `dir`.
fn write_frames(stage: &Stage<'_>, states: &[FapState], dir: &Path) -> Result<PathBuf> {
    let mut frames = FrameDir::create(dir)?;
    let bar = progress(Some(states.len() as u64), "frames");
    stage.images(states, &bar, &mut |i, img| frames.write(i, &png_of(&img)?))?;
    bar.finish_and_clear();
    frames.commit()
}

/// Picks up to `n` sample indices spread evenly over `len` samples.
fn sheet_indices(len: usize, n: usize) -> Vec<usize> {
    let n = n.clamp(1, len.max(1));
    if n == 1 {
        return vec![0];
    }
    (0..n).map(|k| k * (len - 1) / (n - 1)).collect()
}

fn write_sheet(stage: &Stage<'_>, states: &[FapState], n: usize, path: &Path) -> Result<()> {
    let picks: Vec<FapState> = sheet_indices(states.len(), n)
        .into_iter()
        .map(|i| states[i].clone())
        .collect();
    let bar = progress(Some(picks.len() as u64), "sheet");
    let mut images = Vec::with_capacity(picks.len());
    stage.images(&picks, &bar, &mut |_, img| {
        images.push(img);
        Ok(())
    })?;
    bar.finish_and_clear();
    let columns = (picks.len() as f64).sqrt().ceil() as u32;
    let sheet = contact_sheet(&images, columns.max(1), 6, stage.options.background)
        .map_err(fail::runtime)?;
    output::write_file(path, &png_of(&sheet)?)
}

fn glb_bytes(
    model: &FaceModel,
    dir: Option<&Path>,
    engine: &Engine,
    samples: Option<(&Samples, &str)>,
) -> Result<player::gltf::Glb> {
    let images = load::image_files(model, dir, &mut |w| eprintln!("{w}"));
    let anim = samples.map(|(s, name)| player::gltf::Animation {
        name: name.to_string(),
        times: s.times.clone(),
        states: s.states.clone(),
    });
    player::gltf::write_glb_with_images(model, engine, anim.as_ref(), &images)
        .map_err(fail::runtime)
}

fn glb_note(glb: &player::gltf::Glb) -> String {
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
    let mut o = String::new();
    let w = &mut o;
    use std::fmt::Write as _;
    let _ = writeln!(w, "{}: {}", loaded.label, m.name);
    let verts: usize = m.meshes.iter().map(|x| x.positions.len()).sum();
    let tris: usize = m.meshes.iter().map(|x| x.triangles.len()).sum();
    let _ = writeln!(
        w,
        "meshes: {} ({verts} vertices, {tris} triangles)",
        m.meshes.len()
    );
    for mesh in &m.meshes {
        let parent = mesh
            .parent
            .and_then(|p| m.transforms.get(p))
            .map_or("-".to_string(), |t| t.name.clone());
        let tex = mesh
            .material
            .texture
            .as_deref()
            .map_or(String::new(), |t| format!(", texture {t}"));
        let _ = writeln!(
            w,
            "  {:<16} {:>6} vertices {:>6} triangles  under {parent}{tex}",
            mesh.name,
            mesh.positions.len(),
            mesh.triangles.len()
        );
    }
    let _ = writeln!(w, "transforms: {}", m.transforms.len());
    for t in &m.transforms {
        let _ = writeln!(w, "  {:<16} {:?}, pivot {}", t.name, t.role, t.center);
    }
    let _ = writeln!(w, "feature points: {} bound", m.fdp.points.len());
    match m.fapu() {
        _ if m.fdp.points.is_empty() && m.fapu_override.is_none() => {
            let _ = writeln!(w, "FAPU: none (no FDP, no FAPU)");
        }
        Ok(f) => {
            let _ = writeln!(
                w,
                "FAPU (model units): IRISD0 {:.4}  ES0 {:.4}  ENS0 {:.4}  MNS0 {:.4}  MW0 {:.4}{}",
                f.irisd0,
                f.es0,
                f.ens0,
                f.mns0,
                f.mw0,
                if m.fapu_override.is_some() {
                    " (given)"
                } else {
                    " (from the FDP)"
                }
            );
        }
        Err(e) => {
            let _ = writeln!(w, "FAPU: not available: {e}");
        }
    }
    let low: Vec<u8> = (3..=68)
        .filter(|&f| m.fats.iter().any(|t| t.target == FatTarget::LowLevel(f)))
        .collect();
    let vis = (1..=14)
        .filter(|&v| m.fats.iter().any(|t| t.target == FatTarget::Viseme(v)))
        .count();
    let exp = (1..=6)
        .filter(|&e| m.fats.iter().any(|t| t.target == FatTarget::Expression(e)))
        .count();
    let _ = writeln!(
        w,
        "FATs: {} tables: {} of 66 low-level FAPs, {vis} of 14 visemes, {exp} of 6 expressions",
        m.fats.len(),
        low.len()
    );
    let missing: Vec<String> = (3..=68u8)
        .filter(|f| !low.contains(f))
        .map(|f| f.to_string())
        .collect();
    if !missing.is_empty() && missing.len() < 66 {
        let _ = writeln!(w, "  no table for FAPs {}", missing.join(" "));
    }
    let intervals: usize = m
        .fats
        .iter()
        .flat_map(|f| &f.meshes)
        .map(|t| t.borders.len().saturating_sub(1))
        .sum();
    let _ = writeln!(
        w,
        "  {intervals} mesh-table intervals (= GLB morph targets)"
    );
    if !m.extra_deformations.is_empty() {
        let _ = writeln!(w, "other deformations: {}", m.extra_deformations.len());
    }
    for (k, v) in &m.metadata {
        let _ = writeln!(w, "{k}: {v}");
    }
    print!("{o}");
    Ok(())
}

// ---------------------------------------------------------------------------
// play, render, convert

fn play(args: &PlayArgs) -> Result<()> {
    let kind = output::output_kind(&args.out)?;
    let loaded = load::model(&args.model)?;
    let engine = engine_of(&loaded)?;
    let opened = load::source(&args.source, args.config.as_deref())?;
    let label = opened.label.clone();
    let samples = sample(opened, args.fps, args.duration)?;
    let seconds = samples.times.last().copied().unwrap_or(0.0);
    match kind {
        OutputKind::Glb(path) => {
            let glb = glb_bytes(
                &loaded.model,
                loaded.dir.as_deref(),
                &engine,
                Some((&samples, &label)),
            )?;
            output::write_file(&path, &glb.bytes)?;
            println!("wrote {} ({})", path.display(), glb_note(&glb));
        }
        OutputKind::Frames(dir) => {
            let stage = Stage::new(&loaded, &engine, render_options(&args.look)?);
            let dir = write_frames(&stage, &samples.states, &dir)?;
            println!(
                "wrote {} PNG frames ({seconds:.2} s) to {}",
                samples.states.len(),
                dir.display()
            );
        }
        OutputKind::Sheet(path) => {
            let stage = Stage::new(&loaded, &engine, render_options(&args.look)?);
            write_sheet(&stage, &samples.states, args.sheet_frames, &path)?;
            println!(
                "wrote {} (contact sheet of {} of {} frames)",
                path.display(),
                args.sheet_frames.min(samples.states.len()),
                samples.states.len()
            );
        }
    }
    Ok(())
}

/// `N=V` or `name=V` to (FAP number, value).
fn parse_fap(s: &str) -> Result<(usize, f32)> {
    let bad = || {
        fail::usage(format!(
            "--fap {s}: give FAP=VALUE, the FAP as 3..=68 or its name (e.g. open_jaw=400)"
        ))
    };
    let (f, v) = s.split_once('=').ok_or_else(bad)?;
    let fap = match f.trim().parse::<usize>() {
        Ok(n) => n,
        Err(_) => fat::fap::by_any_name(f.trim())
            .map(|i| usize::from(i.number))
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
    if output::extension(&path).as_deref() != Some("png") {
        return Err(fail::usage(format!(
            "--out {}: render writes a .png",
            args.out
        )));
    }
    let loaded = load::model(&args.model)?;
    let engine = engine_of(&loaded)?;
    let mut state = FapState::default();
    for f in &args.faps {
        let (fap, value) = parse_fap(f)?;
        state.set_fap(fap, value);
    }
    if let Some(v) = &args.viseme {
        let n = v
            .parse::<usize>()
            .ok()
            .or_else(|| fat::viseme::by_name(v).map(|i| usize::from(i.number)))
            .filter(|n| (1..=14).contains(n))
            .ok_or_else(|| {
                fail::usage(format!(
                    "--viseme {v}: give 1..=14 or a viseme name (viseme_aa ...)"
                ))
            })?;
        state.visemes[n] = 1.0;
    }
    if let Some(e) = &args.expression {
        let n = e
            .parse::<usize>()
            .ok()
            .or_else(|| fat::expression::by_name(e).map(|i| usize::from(i.number)))
            .filter(|n| (1..=6).contains(n))
            .ok_or_else(|| {
                fail::usage(format!(
                    "--expression {e}: give 1..=6 or an expression name (joy ...)"
                ))
            })?;
        state.expressions[n] = 1.0;
    }
    let stage = Stage::new(&loaded, &engine, render_options(&args.look)?);
    let mut out = engine.new_output();
    let image = stage.image(&state, &mut out);
    output::write_file(&path, &png_of(&image)?)?;
    println!(
        "wrote {} ({} x {})",
        path.display(),
        image.width,
        image.height
    );
    Ok(())
}

/// Writes `model` to `out` by its extension: .glb, .wrl or .wrl.gz.
fn write_model(model: &FaceModel, dir: Option<&Path>, out: &str) -> Result<String> {
    let path = PathBuf::from(out);
    match output::extension(&path).as_deref() {
        Some("glb") => {
            let engine = Engine::new(model)
                .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", model.name)))?;
            let glb = glb_bytes(model, dir, &engine, None)?;
            output::write_file(&path, &glb.bytes)?;
            Ok(format!("wrote {} ({})", path.display(), glb_note(&glb)))
        }
        Some(ext @ ("wrl" | "wrl.gz")) => {
            let text = fat::format::write(model)
                .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", model.name)))?;
            let bytes = if ext == "wrl.gz" {
                let mut gz =
                    flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
                gz.write_all(text.as_bytes()).map_err(fail::runtime)?;
                gz.finish().map_err(fail::runtime)?
            } else {
                text.into_bytes()
            };
            output::write_file(&path, &bytes)?;
            Ok(format!(
                "wrote {} (facekit face model file, {} bytes)",
                path.display(),
                bytes.len()
            ))
        }
        _ => Err(fail::usage(format!(
            "{out}: write a .glb, a .wrl or a .wrl.gz"
        ))),
    }
}

fn convert(model: &str, out: &str) -> Result<()> {
    let loaded = load::model(model)?;
    println!(
        "{}",
        write_model(&loaded.model, loaded.dir.as_deref(), out)?
    );
    Ok(())
}

// ---------------------------------------------------------------------------
// import

/// The `.mtl` files an OBJ names with `mtllib`, read from beside it.
fn mtl_files(obj_path: &Path, bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let dir = obj_path.parent().unwrap_or(Path::new("."));
    let text = String::from_utf8_lossy(bytes);
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("mtllib"))
        .flat_map(|rest| {
            rest.split_whitespace()
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .filter_map(|name| std::fs::read(dir.join(&name)).ok().map(|b| (name, b)))
        .collect()
}

fn import(kind: ImportKind) -> Result<()> {
    let (model, out, dir) = match kind {
        ImportKind::Candide3 { wfm, out } => {
            let bytes = fail::read_file(Path::new(&wfm))?;
            let model = fat::import::candide3::import(&bytes, &wfm).map_err(fail::invalid)?;
            (model, out, Path::new(&wfm).parent().map(Path::to_owned))
        }
        ImportKind::Obj { objs, fdp, out } => {
            let mut files = Vec::new();
            let mut mtls: Vec<(String, Vec<u8>)> = Vec::new();
            for o in &objs {
                let bytes = fail::read_file(Path::new(o))?;
                mtls.extend(mtl_files(Path::new(o), &bytes));
                files.push((o.clone(), bytes));
            }
            let mtl: Vec<(&str, &[u8])> = mtls
                .iter()
                .map(|(n, b)| (n.as_str(), b.as_slice()))
                .collect();
            let model = match fdp {
                None => {
                    if files.len() != 1 {
                        return Err(fail::usage("without --fdp, import obj takes one OBJ file"));
                    }
                    fat::import::obj::import(&files[0].1, &files[0].0, &mtl)
                        .map_err(fail::invalid)?
                }
                Some(fdp) => {
                    let fdp_bytes = fail::read_file(Path::new(&fdp))?;
                    let xml = fdp_bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'<');
                    if xml {
                        // Xface names its submeshes by file name.
                        let subs: Vec<(String, &[u8])> = files
                            .iter()
                            .map(|(n, b)| {
                                let base = Path::new(n)
                                    .file_name()
                                    .map_or(n.clone(), |f| f.to_string_lossy().into_owned());
                                (base, b.as_slice())
                            })
                            .collect();
                        let subs: Vec<(&str, &[u8])> =
                            subs.iter().map(|(n, b)| (n.as_str(), *b)).collect();
                        fat::import::xface_fdp::import_obj(&fdp_bytes, &fdp, &subs, &mtl)
                            .map_err(fail::invalid)?
                    } else {
                        let objs: Vec<(&str, &[u8])> = files
                            .iter()
                            .map(|(n, b)| (n.as_str(), b.as_slice()))
                            .collect();
                        fat::import::visage_fdp::import_obj(&objs, &mtl, &fdp_bytes, &fdp)
                            .map_err(fail::invalid)?
                    }
                }
            };
            let dir = objs
                .first()
                .and_then(|o| Path::new(o).parent().map(Path::to_owned));
            (model, out, dir)
        }
        ImportKind::Vrml { wrl, out } => {
            let bytes = fail::read_file(Path::new(&wrl))?;
            let model = fat::import::vrml::import(&bytes, &wrl).map_err(fail::invalid)?;
            (model, out, Path::new(&wrl).parent().map(Path::to_owned))
        }
        ImportKind::Morphfaces { dir, out } => {
            let entries =
                std::fs::read_dir(&dir).map_err(|e| fail::read_error(Path::new(&dir), e))?;
            let mut files = Vec::new();
            for entry in entries {
                let entry = entry.map_err(|e| fail::read_error(Path::new(&dir), e))?;
                let path = entry.path();
                if path.is_file() && path.extension().is_some_and(|e| e == "txt") {
                    let bytes = fail::read_file(&path)?;
                    files.push((path.display().to_string(), bytes));
                }
            }
            files.sort();
            let refs: Vec<(&str, &[u8])> = files
                .iter()
                .map(|(n, b)| (n.as_str(), b.as_slice()))
                .collect();
            let model = fat::import::morphfaces::import(&refs)
                .map_err(fail::invalid)?
                .model;
            (model, out, Some(PathBuf::from(&dir)))
        }
    };
    println!(
        "imported {} ({} meshes, {} FATs)",
        model.name,
        model.meshes.len(),
        model.fats.len()
    );
    println!("{}", write_model(&model, dir.as_deref(), &out)?);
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
    println!(
        "search path: {}",
        if dirs.is_empty() {
            "(empty)".into()
        } else {
            dirs.join(":")
        }
    );
    if found.plugins.is_empty() {
        println!("no plugins found");
    }
    for p in &found.plugins {
        println!(
            "{}  {} {}  (ABI {}.{})  {}",
            p.id,
            p.name,
            p.version,
            p.abi_major,
            p.abi_minor,
            p.path.display()
        );
        if let Some(d) = &p.description {
            println!("    {d}");
        }
    }
    for problem in &found.problems {
        eprintln!("warning: {problem}");
    }
    Ok(())
}

fn encode(input: &str, output: &str, quant: u8, intra_period: u32) -> Result<()> {
    use fap_codec::fba::{CodecSummary, Encoder, EncoderConfig};
    if quant > 31 {
        return Err(fail::usage(format!("--quant {quant}: fap_quant is 0..=31")));
    }
    let path = Path::new(input);
    if !path.exists() {
        return Err(fail::Failure::new(
            Kind::Missing,
            anyhow::anyhow!("{input}: no such file"),
        ));
    }
    let (header, frames) = fap_codec::text::read_fap_file(path).map_err(fail::invalid)?;
    if frames.is_empty() {
        return Err(fail::invalid(anyhow::anyhow!(
            "{input}: the file has no frames"
        )));
    }
    let config = EncoderConfig {
        fap_quant: quant,
        fps: header.fps,
        intra_period,
        ..EncoderConfig::default()
    };
    let encoder = Encoder::new(config).map_err(|e| fail::usage(format!("{input}: {e}")))?;
    let encoded = encoder
        .encode_full(&frames)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{input}: {e}")))?;
    output::write_file(Path::new(output), &encoded.bytes)?;
    let s = CodecSummary::compare(
        &frames,
        &encoded.reconstruction,
        encoded.bytes.len(),
        encoder.coded_fps(),
    );
    println!(
        "wrote {output}: {} frames ({} intra, {} predicted), {:.2} s at {} fps, {} bytes, {:.3} kbit/s",
        s.frames,
        encoded.intra_frames,
        encoded.predicted_frames,
        s.duration_s,
        encoder.coded_fps(),
        s.bytes,
        s.bitrate_kbps
    );
    println!(
        "error against {input} (fap_quant {quant}): RMS {:.3} FAPU, max {:.3} FAPU over {} values",
        s.rms_error, s.max_error, s.values
    );
    Ok(())
}

fn decode(input: &str, output: &str) -> Result<()> {
    use fap_codec::fba::Decoder;
    let bytes = fail::read_file(Path::new(input))?;
    let size = bytes.len();
    let mut decoder =
        Decoder::new(bytes).map_err(|e| fail::invalid(anyhow::anyhow!("{input}: {e}")))?;
    let mut frames = Vec::new();
    while let Some(f) = decoder
        .next_frame()
        .map_err(|e| fail::invalid(anyhow::anyhow!("{input}: {e}")))?
    {
        frames.push(f);
    }
    let params = decoder.params();
    let fps = params.map_or(fap_codec::fba::DEFAULT_FPS, |p| p.fps);
    let name = Path::new(output)
        .file_stem()
        .map_or("facekit".into(), |s| s.to_string_lossy().into_owned());
    let header = fap_codec::text::FapHeader::new(name, fps, frames.len() as u64);
    let text =
        fap_codec::text::write_fap_file(Vec::new(), &header, &frames).map_err(fail::runtime)?;
    output::write_file(Path::new(output), &text)?;
    let s = fap_codec::fba::CodecSummary::compare(&frames, &frames, size, fps);
    println!(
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
    std::fs::create_dir_all(&dir)
        .map_err(|e| fail::runtime(format!("cannot create {}: {e}", dir.display())))?;
    let loaded = load::model("demo")?;
    let engine = engine_of(&loaded)?;
    let opened = load::source("demo", None)?;
    let samples = sample(opened, None, None)?;

    let glb_path = dir.join("demo.glb");
    let glb = glb_bytes(&loaded.model, None, &engine, Some((&samples, "demo")))?;
    output::write_file(&glb_path, &glb.bytes)?;

    let options = RenderOptions {
        width: size,
        height: size,
        margin: 0.12,
        ..Default::default()
    };
    let stage = Stage::new(&loaded, &engine, options);
    let frames = write_frames(&stage, &samples.states, &dir.join("frames"))?;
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
    write_sheet(&sheet_stage, &samples.states, 16, &sheet_path)?;

    println!(
        "facekit demo: the built-in face played by the built-in sequence ({:.1} s at 25 fps)",
        samples.times.last().copied().unwrap_or(0.0) + 0.04
    );
    println!("  {}  ({})", glb_path.display(), glb_note(&glb));
    println!(
        "  {}/  ({} PNG frames, {size} x {size})",
        frames.display(),
        samples.states.len()
    );
    println!("  {}  (16 frames)", sheet_path.display());
    println!("done in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
