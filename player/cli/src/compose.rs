//! `facekit compose NEUTRAL TARGETS... [--manifest M] --out face.wrl`: the
//! Morph Target Compositor (`fat_compose`) over files read by `facekit-io`.

use std::path::{Path, PathBuf};

use clap::Args;
use fat_compose::{ComposeError, Options, Target, names};

use crate::fail::{self, Result};
use crate::load;

/// The arguments of `facekit compose`.
#[derive(Args, Debug)]
pub struct ComposeArgs {
    /// The neutral face: a face model file (.wrl, .wrl.gz), a CANDIDE-3 .wfm, a plain
    /// VRML97 scene, an .obj (with --fdp for its feature points), or `demo`.
    pub neutral: String,
    /// Target files (.obj, .wrl, .wrl.gz) named NAME or NAME@VALUE after the target they show:
    /// open_jaw@512.obj, viseme_aa.wrl, joy.obj (docs/compose.md).
    pub targets: Vec<String>,
    /// A TOML manifest naming the target and value of files named otherwise
    /// (`[targets] "smile.obj" = "joy@40"`; files relative to the manifest's folder).
    #[arg(long)]
    pub manifest: Option<String>,
    /// The FDP of an .obj neutral face (a visage text .fdp or an Xface XML .fdp).
    #[arg(long)]
    pub fdp: Option<String>,
    /// A vertex is stored when it moves farther than this fraction of the face's size.
    #[arg(long, default_value_t = fat_compose::DEFAULT_EPSILON)]
    pub epsilon: f32,
    /// The composed face: OUT.wrl, OUT.wrl.gz or OUT.glb.
    #[arg(long)]
    pub out: String,
}

/// A compositor error: a file that is malformed or not a target of the
/// neutral face exits with 3, a wrong name or value with 2.
fn compose_failure(e: ComposeError) -> fail::Failure {
    if e.is_malformed_input() {
        fail::invalid(e)
    } else {
        fail::Failure::new(fail::Kind::Usage, e)
    }
}

/// The neutral face and its textures.
fn neutral(args: &ComposeArgs) -> Result<load::LoadedModel> {
    let is_obj = args.neutral.to_ascii_lowercase().ends_with(".obj");
    if !is_obj {
        if args.fdp.is_some() {
            return Err(fail::usage("--fdp is for an .obj neutral face"));
        }
        let mut loaded = load::model(&args.neutral)?;
        // A plain scene's Transforms were applied to its positions; the
        // eyes, jaw and tongue are wanted back as transforms.
        if loaded.model.metadata.get("importer").map(String::as_str) == Some("vrml97 scene") {
            let bytes =
                facekit_io::read_file(Path::new(&args.neutral)).map_err(load::io_failure)?;
            let n = fat_compose::restore_transforms(&mut loaded.model, &bytes, &args.neutral)
                .map_err(compose_failure)?;
            if n > 0 {
                say!("{}: {n} Transforms restored", args.neutral);
            }
        }
        return Ok(loaded);
    }
    let path = PathBuf::from(&args.neutral);
    load::note_input(&path);
    let fdp = args.fdp.as_deref().map(Path::new);
    if let Some(f) = fdp {
        load::note_input(f);
    }
    let model =
        facekit_io::import::obj(std::slice::from_ref(&path), fdp).map_err(load::io_failure)?;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let policy = crate::commands::options()
        .allow
        .iter()
        .fold(facekit_io::ReadPolicy::for_model(dir), |p, d| p.allow(d));
    let (images, warnings) = facekit_io::read_images(&model, &policy);
    for w in warnings {
        eprintln!("{w}");
    }
    Ok(load::LoadedModel {
        model,
        images,
        label: path.display().to_string(),
    })
}

/// Reads one target file through facekit-io and fat's importers.
fn read_target(path: &Path, spec: fat_compose::TargetSpec) -> Result<Target> {
    load::note_input(path);
    let bytes = facekit_io::read_file(path).map_err(load::io_failure)?;
    let shape =
        fat_compose::read_shape(&bytes, &path.display().to_string()).map_err(compose_failure)?;
    Ok(Target { spec, shape })
}

/// The file's identity for "the manifest names it too" (its canonical path).
fn identity(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned())
}

pub fn run(args: &ComposeArgs) -> Result<()> {
    if !(args.epsilon.is_finite() && args.epsilon >= 0.0) {
        return Err(fail::usage(format!(
            "--epsilon {}: give a fraction of the face's size, 0 or more",
            args.epsilon
        )));
    }
    let neutral = neutral(args)?;
    let mut targets = Vec::new();
    let mut from_manifest = Vec::new();
    if let Some(m) = &args.manifest {
        let path = Path::new(m);
        load::note_input(path);
        let bytes = facekit_io::read_file(path).map_err(load::io_failure)?;
        let text = String::from_utf8(bytes)
            .map_err(|_| fail::invalid(anyhow::anyhow!("{m}: a manifest is UTF-8 TOML text")))?;
        let manifest = fat_compose::manifest::parse(&text, m).map_err(compose_failure)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        for entry in &manifest.entries {
            let file = dir.join(&entry.file);
            from_manifest.push(identity(&file));
            targets.push(read_target(&file, entry.spec)?);
        }
    }
    for t in &args.targets {
        let path = Path::new(t);
        // A file the manifest names is taken as the manifest says.
        if from_manifest.contains(&identity(path)) {
            continue;
        }
        let spec = names::target_from_file_name(t).map_err(compose_failure)?;
        targets.push(read_target(path, spec)?);
    }
    if targets.is_empty() {
        return Err(fail::usage(
            "no targets: name target files (open_jaw@512.obj ...) or a --manifest",
        ));
    }
    let options = Options {
        epsilon: args.epsilon,
    };
    let composed =
        fat_compose::compose(&neutral.model, &targets, &options).map_err(compose_failure)?;
    for r in &composed.report {
        let borders: Vec<String> = r.borders.iter().map(f32::to_string).collect();
        let transforms = if r.transforms.is_empty() {
            String::new()
        } else {
            format!(", transforms {}", r.transforms.join(" "))
        };
        let replaced = if r.replaced > 0 {
            format!(
                " (replaces the neutral face's table{})",
                if r.replaced > 1 { "s" } else { "" }
            )
        } else {
            String::new()
        };
        say!(
            "{}: borders [{}], {} vertices{transforms}{replaced} from {}",
            names::target_name(r.target),
            borders.join(", "),
            r.moved_vertices,
            r.files.join(", ")
        );
    }
    let out = Path::new(&args.out);
    let inputs = load::inputs();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    facekit_io::refuse_input_as_output(out, &inputs).map_err(load::io_failure)?;
    if crate::commands::options().parents {
        facekit_io::create_parents(out).map_err(load::io_failure)?;
    }
    let note =
        facekit_io::write_model(&composed.model, &neutral.images, out).map_err(load::io_failure)?;
    say!(
        "composed {} with {} FATs from {} target files onto {}",
        composed.model.name,
        composed.report.len(),
        targets.len(),
        neutral.label
    );
    say!("{note}");
    Ok(())
}
