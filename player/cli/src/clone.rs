//! `facekit clone` (Facial Motion Cloning: one face's FATs onto another,
//! or the cloning grid of many faces) and `facekit fdp suggest`.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use facekit_render::{Camera, Image, RenderOptions, Renderer, Texture, Textures, contact_sheet};
use fat::{FaceModel, FatTarget};
use player::{Engine, FapState, Threads};

use crate::fail::{self, Kind, Result};
use crate::load;

/// `facekit clone`.
#[derive(Args, Debug)]
pub struct CloneArgs {
    /// SOURCE TARGET (or, with --grid, every face of the grid). A face is a
    /// model file, a MorphFaces folder, or `demo`.
    #[arg(required = true)]
    pub faces: Vec<String>,
    /// The target's feature points, a visage text .fdp (`<g>.<i> x y z <mesh>.<vertex>`
    /// lines, as `facekit fdp suggest` writes), replacing the FDP it has.
    #[arg(long)]
    pub target_fdp: Option<String>,
    /// The source's feature points, likewise.
    #[arg(long)]
    pub source_fdp: Option<String>,
    /// Make the cloning grid (every source x target pair of FACES for three
    /// expressions and three visemes) as a PNG contact sheet instead.
    #[arg(long)]
    pub grid: bool,
    /// OUT.wrl / OUT.wrl.gz / OUT.glb for one clone; OUT.png for --grid.
    #[arg(long)]
    pub out: String,
    /// Grid cell width and height in pixels (also the cells of --compare).
    #[arg(long, default_value_t = 200)]
    pub cell: u32,
    /// Also render the source and the cloned target side by side, as a PNG
    /// contact sheet: the source's neutral face and poses in the first
    /// row, the cloned target's below (the grid's columns).
    #[arg(long, value_name = "PNG")]
    pub compare: Option<String>,
}

/// `facekit fdp ...`.
#[derive(Subcommand, Debug)]
pub enum FdpCommand {
    /// Propose feature points from a face's geometry, for a person to check:
    /// a picture with the points drawn (OUT.png) and the points as a visage
    /// text FDP (OUT.fdp beside it, and on stdout).
    Suggest {
        /// The face (a model file, a MorphFaces folder, or `demo`).
        target: String,
        /// The PNG to write; the FDP goes to the same name with .fdp.
        #[arg(long)]
        out: String,
        /// Picture width and height in pixels.
        #[arg(long, default_value_t = 768)]
        size: u32,
    },
}

/// A face read from the command line.
struct Face {
    model: FaceModel,
    images: facekit_gltf::Images,
    label: String,
}

fn open_face(arg: &str) -> Result<Face> {
    let path = Path::new(arg);
    if arg != "demo" && path.is_dir() {
        load::note_input(path);
        let set = facekit_io::import::morphfaces(path).map_err(load::io_failure)?;
        return Ok(Face {
            model: set.model,
            images: Default::default(),
            label: arg.to_string(),
        });
    }
    let loaded = load::model(arg)?;
    Ok(Face {
        model: loaded.model,
        images: loaded.images,
        label: loaded.label,
    })
}

fn apply_fdp(face: &mut Face, fdp: &str) -> Result<()> {
    let path = Path::new(fdp);
    load::note_input(path);
    let bytes = fail::read_file(path)?;
    let parsed = fat::import::visage_fdp::parse_visage_fdp(&bytes, fdp).map_err(fail::invalid)?;
    fat_cloning::apply_visage_fdp(&mut face.model, &parsed, fdp).map_err(fail::invalid)
}

fn clone_error(e: fat_cloning::CloneError) -> fail::Failure {
    match e {
        fat_cloning::CloneError::MissingFeaturePoints { .. } => fail::Failure::new(
            Kind::Usage,
            anyhow::Error::new(e).context(
                "give the face's feature points with --target-fdp / --source-fdp (`facekit fdp suggest` proposes them)",
            ),
        ),
        other => fail::Failure::new(Kind::Invalid, other),
    }
}

fn prepare_output(path: &Path) -> Result<()> {
    let inputs = load::inputs();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    facekit_io::refuse_input_as_output(path, &inputs).map_err(load::io_failure)?;
    if crate::commands::options().parents {
        facekit_io::create_parents(path).map_err(load::io_failure)?;
    }
    Ok(())
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    prepare_output(path)?;
    facekit_io::write_atomically(path, bytes).map_err(load::io_failure)
}

/// `facekit clone`.
pub fn run(args: &CloneArgs) -> Result<()> {
    if args.grid {
        return grid(args);
    }
    let [source, target] = args.faces.as_slice() else {
        return Err(fail::usage(
            "clone takes SOURCE and TARGET (or --grid FACES...)",
        ));
    };
    let out = PathBuf::from(&args.out);
    if !matches!(
        facekit_io::extension(&out).as_deref(),
        Some("wrl" | "gz" | "glb")
    ) {
        return Err(fail::usage(format!(
            "--out {}: clone writes a face model (.wrl, .wrl.gz or .glb)",
            args.out
        )));
    }
    let compare = args.compare.as_ref().map(PathBuf::from);
    if let Some(c) = &compare
        && facekit_io::extension(c).as_deref() != Some("png")
    {
        return Err(fail::usage(format!(
            "--compare {}: the side-by-side picture is a .png",
            c.display()
        )));
    }
    if compare.is_some() && !(32..=1024).contains(&args.cell) {
        return Err(fail::usage("--cell must be 32..=1024"));
    }
    let mut s = open_face(source)?;
    let mut t = open_face(target)?;
    if let Some(f) = &args.source_fdp {
        apply_fdp(&mut s, f)?;
    }
    if let Some(f) = &args.target_fdp {
        apply_fdp(&mut t, f)?;
    }
    let cloned = fat_cloning::clone_face(&s.model, &t.model).map_err(clone_error)?;
    for n in &cloned.report.notes {
        eprintln!("note: {n}");
    }
    // The picture first: a face that cannot be rendered fails before any
    // output is written.
    let picture = match &compare {
        Some(c) => {
            let options = RenderOptions {
                width: args.cell,
                height: args.cell,
                margin: 0.06,
                ..Default::default()
            };
            let mut frames = pose_images(&s.model, &s.images, &options)?;
            frames.extend(pose_images(&cloned.model, &t.images, &options)?);
            let sheet = contact_sheet(&frames, 1 + POSES.len() as u32, 4, [20, 22, 26])?;
            prepare_output(c)?;
            Some((c, sheet.to_png().map_err(fail::runtime)?))
        }
        None => None,
    };
    prepare_output(&out)?;
    let what = facekit_io::write_model(&cloned.model, &t.images, &out).map_err(load::io_failure)?;
    if let Some((c, png)) = picture {
        write_file(c, &png)?;
        say!(
            "wrote {}: {} (row 1) and the clone onto {} (row 2); columns neutral, joy, surprise, anger, aa, O, FF",
            c.display(),
            s.label,
            t.label
        );
    }
    say!(
        "cloned {} FATs of {} onto {} ({} mesh tables, {} transform tables, {} vertices moved): wrote {} ({what})",
        cloned.report.fats,
        s.label,
        t.label,
        cloned.report.mesh_tables,
        cloned.report.transform_tables,
        cloned.report.moved_vertices,
        out.display()
    );
    Ok(())
}

/// The poses of the grid: three expressions and three visemes.
const POSES: [FatTarget; 6] = [
    FatTarget::Expression(1),
    FatTarget::Expression(6),
    FatTarget::Expression(3),
    FatTarget::Viseme(10),
    FatTarget::Viseme(13),
    FatTarget::Viseme(2),
];

/// The state showing `pose` on `model`: its table when it has one,
/// otherwise the pose's low-level FAPs (the demo's recipe), so that a face
/// with low-level tables only (CANDIDE-3) shows it too.
fn pose_state(model: &FaceModel, pose: FatTarget) -> FapState {
    let mut state = FapState::default();
    let has = model.fats.iter().any(|f| f.target == pose);
    match pose {
        FatTarget::Expression(n) if has => state.expressions[usize::from(n)] = 1.0,
        FatTarget::Viseme(n) if has => state.visemes[usize::from(n)] = 1.0,
        FatTarget::Expression(n) => {
            for &(fap, v) in facekit_demo::EXPRESSION_FAPS[usize::from(n) - 1] {
                let _ = state.set_fap(fap, v);
            }
        }
        FatTarget::Viseme(n) => {
            for &(fap, v) in facekit_demo::VISEME_FAPS[usize::from(n) - 1] {
                let _ = state.set_fap(fap, v);
            }
        }
        FatTarget::LowLevel(_) => {}
    }
    state
}

fn textures(images: &facekit_gltf::Images) -> Textures {
    let mut textures = Textures::new();
    for (name, bytes) in images {
        if let Ok(t) = Texture::decode(name, bytes) {
            textures.insert(name.clone(), t);
        }
    }
    textures
}

/// The neutral face and each pose of `model`, framed on the neutral face.
fn pose_images(
    model: &FaceModel,
    images: &facekit_gltf::Images,
    options: &RenderOptions,
) -> Result<Vec<Image>> {
    let engine =
        Engine::new(model).map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", model.name)))?;
    let renderer = Renderer::new(model, &textures(images));
    let mut out = engine.new_output();
    let camera = Camera::framing(&out, options);
    let mut frames = Vec::new();
    for state in
        std::iter::once(FapState::default()).chain(POSES.iter().map(|p| pose_state(model, *p)))
    {
        engine.evaluate_with(&state, &mut out, Threads::Single);
        frames.push(renderer.try_render(&out, &camera, options)?);
    }
    Ok(frames)
}

/// `facekit clone --grid`: one row per source x target pair (source-major;
/// a face paired with itself shows its own tables), columns: the neutral
/// target, joy, surprise, anger, viseme aa, viseme O, viseme FF.
fn grid(args: &CloneArgs) -> Result<()> {
    let out = PathBuf::from(&args.out);
    if facekit_io::extension(&out).as_deref() != Some("png") {
        return Err(fail::usage(format!(
            "--out {}: the cloning grid is a .png",
            args.out
        )));
    }
    if args.target_fdp.is_some() || args.source_fdp.is_some() {
        return Err(fail::usage(
            "--grid takes the faces' own FDPs (or suggested ones), not --target-fdp/--source-fdp",
        ));
    }
    if args.faces.len() < 2 {
        return Err(fail::usage("--grid needs at least two faces"));
    }
    if !(32..=1024).contains(&args.cell) {
        return Err(fail::usage("--cell must be 32..=1024"));
    }
    let mut faces = Vec::new();
    for f in &args.faces {
        let mut face = open_face(f)?;
        if fat_cloning::clone_face(&face.model, &face.model)
            .is_err_and(|e| matches!(e, fat_cloning::CloneError::MissingFeaturePoints { .. }))
        {
            let s = fat_cloning::suggest_fdp(&face.model)
                .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", face.label)))?;
            eprintln!(
                "note: {} has no usable FDP; using the {} suggested feature points (check them with `facekit fdp suggest`)",
                face.label,
                s.fdp.points.len()
            );
            face.model.fdp = s.fdp;
        }
        faces.push(face);
    }
    let options = RenderOptions {
        width: args.cell,
        height: args.cell,
        margin: 0.06,
        ..Default::default()
    };
    let mut frames = Vec::new();
    for s in &faces {
        for t in &faces {
            let model = if std::ptr::eq(s, t) {
                s.model.clone()
            } else {
                fat_cloning::clone_face(&s.model, &t.model)
                    .map_err(|e| {
                        fail::Failure::new(
                            Kind::Invalid,
                            anyhow::Error::new(e)
                                .context(format!("cloning {} onto {}", s.label, t.label)),
                        )
                    })?
                    .model
            };
            frames.extend(pose_images(&model, &t.images, &options)?);
            eprintln!("{} -> {}", s.label, t.label);
        }
    }
    let sheet = contact_sheet(&frames, 1 + POSES.len() as u32, 4, [20, 22, 26])?;
    write_file(&out, &sheet.to_png().map_err(fail::runtime)?)?;
    say!(
        "wrote {} ({} x {}): {} rows (source x target), columns neutral, joy, surprise, anger, aa, O, FF",
        out.display(),
        sheet.width,
        sheet.height,
        faces.len() * faces.len()
    );
    Ok(())
}

/// `facekit fdp suggest`.
pub fn fdp(command: &FdpCommand) -> Result<()> {
    let FdpCommand::Suggest { target, out, size } = command;
    let png = PathBuf::from(out);
    if facekit_io::extension(&png).as_deref() != Some("png") {
        return Err(fail::usage(format!(
            "--out {out}: fdp suggest draws a .png"
        )));
    }
    if !(64..=4096).contains(size) {
        return Err(fail::usage("--size must be 64..=4096"));
    }
    let fdp_path = png.with_extension("fdp");
    let face = open_face(target)?;
    let suggestion = fat_cloning::suggest_fdp(&face.model)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", face.label)))?;
    let mut model = face.model.clone();
    model.fdp = suggestion.fdp.clone();
    let options = RenderOptions {
        width: *size,
        height: *size,
        margin: 0.06,
        ..Default::default()
    };
    let engine =
        Engine::new(&model).map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", face.label)))?;
    let renderer = Renderer::new(&model, &textures(&face.images));
    let neutral = engine.new_output();
    let camera = Camera::framing(&neutral, &options);
    let mut image = renderer.try_render(&neutral, &camera, &options)?;
    // Each point as a marker: a dark ring around a bright centre.
    let worlds: Vec<_> = neutral.mesh_world.clone();
    let tan = (camera.fov_y * 0.5).tan();
    let r = (*size / 160).max(2) as i32;
    for (fp, binding) in &model.fdp.points {
        let p = match *binding {
            fat::FeaturePointBinding::Vertex { mesh, vertex } => {
                match (model.meshes.get(mesh), worlds.get(mesh)) {
                    (Some(m), Some(w)) => match m.positions.get(vertex as usize) {
                        Some(p) => w.transform_point3(*p),
                        None => continue,
                    },
                    _ => continue,
                }
            }
            fat::FeaturePointBinding::Position(p) => p,
        };
        let v = camera.view.transform_point3(p);
        if v.z >= -1e-6 {
            continue;
        }
        let sx = ((v.x / -v.z) / (tan * camera.aspect) + 1.0) * 0.5 * *size as f32;
        let sy = (1.0 - (v.y / -v.z) / tan) * 0.5 * *size as f32;
        let colour = match fp.group {
            2 | 8 => [255, 80, 200],
            3 => [60, 220, 255],
            9 => [255, 230, 40],
            _ => [120, 255, 120],
        };
        for dy in -r - 1..=r + 1 {
            for dx in -r - 1..=r + 1 {
                let (x, y) = (sx as i32 + dx, sy as i32 + dy);
                if x < 0 || y < 0 || x >= image.width as i32 || y >= image.height as i32 {
                    continue;
                }
                let d2 = dx * dx + dy * dy;
                let c = if d2 <= r * r {
                    colour
                } else if d2 <= (r + 1) * (r + 1) {
                    [0, 0, 0]
                } else {
                    continue;
                };
                let i = ((y as u32 * image.width + x as u32) * 3) as usize;
                image.rgb[i..i + 3].copy_from_slice(&c);
            }
        }
    }
    let text = fat_cloning::fdp_text(&model, &face.model.name);
    write_file(&png, &image.to_png().map_err(fail::runtime)?)?;
    write_file(&fdp_path, text.as_bytes())?;
    for line in text.lines() {
        say!("{line}");
    }
    for (fp, how) in &suggestion.how {
        eprintln!("{fp}: {how}");
    }
    eprintln!(
        "wrote {} and {}: check the points on the picture, then pass the .fdp as --target-fdp",
        png.display(),
        fdp_path.display()
    );
    Ok(())
}
