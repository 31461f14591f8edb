//! `facekit convert` of plain VRML and X3D scenes (classic or XML encoding;
//! not face models) to GLB through
//! the scene exporter (`vrml-gltf`), one file or a folder tree
//! (`--batch`).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::fail::{self, Kind, Result};
use crate::load;

/// `facekit convert`'s options for plain scenes.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SceneArgs {
    /// A plain scene's LOD nodes: finest (the first level) or all (every level, the lower
    /// ones as MSFT_lod alternatives, which viewers without MSFT_lod do not show).
    #[arg(long, default_value = "finest", value_parser = ["finest", "all"])]
    pub lod: String,
    /// Write a plain scene's textures as image files beside the GLB (OUT_0.png,
    /// OUT_1.jpg, ...; the GLB names them by relative uri) instead of embedding them.
    #[arg(long)]
    pub external_textures: bool,
    /// A TrueType/OpenType font to draw a plain scene's Text nodes with (every family and
    /// style), e.g. /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf; without one, Text is
    /// left out with a warning.
    #[arg(long, value_name = "FONT.ttf")]
    pub font: Option<PathBuf>,
}

impl SceneArgs {
    /// The exporter's options for the GLB at `out` (its images are named after it).
    fn options(&self, out: &Path) -> Result<vrml_gltf::ExportOptions> {
        let font = match &self.font {
            Some(path) => Some(fail::read_file(path)?.into()),
            None => None,
        };
        let external_images = self.external_textures.then(|| {
            let stem = out
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            format!("{stem}_")
        });
        Ok(vrml_gltf::ExportOptions {
            lod: if self.lod == "all" {
                vrml_gltf::LodLevels::All
            } else {
                vrml_gltf::LodLevels::Finest
            },
            external_images,
            font,
            ..vrml_gltf::ExportOptions::default()
        })
    }
}

/// VRML inputs the scene exporter reads.
fn is_vrml(path: &Path) -> bool {
    matches!(
        facekit_io::extension(path).as_deref(),
        Some("wrl" | "wrl.gz" | "wrz" | "x3dv" | "x3d" | "x3dz")
    )
}

/// `convert MODEL OUT` for a plain scene: `Some(result)` when OUT is a .glb
/// and MODEL a VRML file that is not a face model; `None` leaves the file to
/// the face-model path (face models, and every other input or output).
pub fn convert(
    model: &str,
    out: &str,
    compaction: Option<facekit_gltf::compact::Compaction>,
    scene_args: &SceneArgs,
) -> Option<Result<()>> {
    let (input, output) = (Path::new(model), Path::new(out));
    if !is_vrml(input) || facekit_io::extension(output).as_deref() != Some("glb") {
        return None;
    }
    load::note_input(input);
    let bytes = match fail::read_file(input) {
        Ok(b) => b,
        Err(e) => return Some(Err(e)),
    };
    let doc = match load_scene(bytes, input, model) {
        Ok(d) => d,
        Err(e) => return Some(Err(fail::invalid(e))),
    };
    if fat::import::vrml::is_face_model(&doc) {
        return None;
    }
    let options = match scene_args.options(output) {
        Ok(o) => o,
        Err(e) => return Some(Err(e)),
    };
    let scene = match doc.scene() {
        Ok(s) => s,
        Err(e) => return Some(Err(fail::invalid(e))),
    };
    // The document (the whole text) is not needed once the scene is built:
    // freed before the GLB is made, so the two are never held together.
    let load_warnings: Vec<String> = doc.warnings().iter().map(|w| w.to_string()).collect();
    drop(doc);
    // The scene goes to the exporter, which makes the meshes in its arrays.
    Some(export_one(scene, input, model, &options).and_then(|done| {
        let quiet = crate::check::quiet();
        for w in load_warnings.iter().filter(|_| !quiet) {
            eprintln!("warning: {w}");
        }
        for w in done.warnings.iter().filter(|_| !quiet) {
            eprintln!("warning: {model}: {w}");
        }
        // The images first, so that a GLB never names a file not written.
        for image in &done.images {
            write(&beside(output, &image.name), &image.bytes)?;
        }
        match compaction {
            // Written from the exporter's buffer, not from a copy of it.
            None => write(output, &done.bytes)?,
            Some(_) => write(
                output,
                &crate::compact::apply(&done.bytes, compaction, model)?,
            )?,
        }
        say!("{}", note(&done.summary));
        Ok(())
    }))
}

/// The read rule for a model's urls (textures, Inline, EXTERNPROTO): its
/// folder tree and the `--allow-path` folders.
fn policy_for(input: &Path) -> facekit_io::ReadPolicy {
    let dir = match input.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    crate::commands::options()
        .allow
        .iter()
        .fold(facekit_io::ReadPolicy::for_model(&dir), |p, d| p.allow(d))
}

/// Parses a scene leniently (what browsers load) and loads the files its
/// Inline and EXTERNPROTO urls name, confined to the model's folder tree;
/// what cannot be loaded is a warning in `Document::warnings` and left out.
fn load_scene(
    bytes: Vec<u8>,
    input: &Path,
    label: &str,
) -> std::result::Result<vrml_parser::Document, fat::import::ImportError> {
    // `fat::import::vrml::parse`'s reading (lenient, the MPEG-4 face nodes
    // admitted) on bytes handed over, so the file is held once, not twice.
    let limits = vrml_parser::Limits {
        mpeg4_face_nodes: true,
        // The scene is built once, right after: its large arrays come from the check's pass.
        keep_decoded_arrays: true,
        ..vrml_parser::Limits::lenient()
    };
    let mut doc = vrml_parser::parse_owned_bytes(bytes, label, &limits)
        .map_err(|e| fat::import::vrml::parse_error(&e, label))?;
    let mut resolver = facekit_io::resolve::ConfinedResolver::new(label, policy_for(input));
    doc.resolve(&mut resolver);
    Ok(doc)
}

/// The scene of a parsed file as GLB, its textures read from the file's
/// folder tree (and `--allow-path` folders) by facekit-io's confined reader.
fn export_one(
    scene: vrml_parser::Scene,
    input: &Path,
    label: &str,
    options: &vrml_gltf::ExportOptions,
) -> Result<vrml_gltf::Export> {
    let policy = policy_for(input);
    let mut loader = |url: &str| policy.read(url).map_err(|e| chain(&e));
    vrml_gltf::export_glb_owned(scene, options, &mut loader)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{label}: {e}")))
}

/// An error and its causes on one line.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text = format!("{text}: {c}");
        cause = c.source();
    }
    text
}

/// A file beside `glb` (in its folder) named `name`: the exporter's image
/// names are plain file names, so they stay in that folder.
fn beside(glb: &Path, name: &str) -> PathBuf {
    match glb.parent() {
        Some(p) => p.join(name),
        None => PathBuf::from(name),
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    let inputs = load::inputs();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    facekit_io::refuse_input_as_output(path, &inputs).map_err(load::io_failure)?;
    if crate::commands::options().parents {
        facekit_io::create_parents(path).map_err(load::io_failure)?;
    }
    facekit_io::write_atomically(path, bytes).map_err(load::io_failure)
}

fn note(s: &vrml_gltf::Summary) -> String {
    let mut n = format!(
        "{} meshes placed {} times, {} triangles drawn, {} vertices, {} materials",
        s.meshes, s.placed_meshes, s.placed_triangles, s.vertices, s.materials
    );
    for (count, what) in [
        (s.placed_lines, "line segments"),
        (s.placed_points, "points"),
        (s.images, "textures"),
        (s.cameras, "cameras"),
        (s.lights, "lights"),
        (s.animations, "animations"),
        (s.morph_targets, "morph targets"),
    ] {
        if count > 0 {
            n += &format!(", {count} {what}");
        }
    }
    n
}

/// How one file of a batch went.
enum Outcome {
    Converted { warnings: usize },
    Failed(String),
}

/// `convert --batch IN_DIR OUT_DIR`: every VRML file under IN_DIR to a GLB
/// at the same place under OUT_DIR, in parallel; a file that fails is
/// listed and the others go on.
pub fn batch(in_dir: &str, out_dir: &str, scene_args: &SceneArgs) -> Result<()> {
    let root = Path::new(in_dir);
    if !root.is_dir() {
        return Err(fail::Failure::new(
            Kind::Missing,
            anyhow::anyhow!("{in_dir}: not a folder (--batch converts a folder tree)"),
        ));
    }
    let mut files = Vec::new();
    walk(root, &mut files, 0);
    files.sort();
    let out_root = PathBuf::from(out_dir);
    let bar = ProgressBar::new(files.len() as u64);
    if std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        if let Ok(s) = ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}") {
            bar.set_style(s.progress_chars("=> "));
        }
        bar.set_message("converting");
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let warned = AtomicUsize::new(0);
    let outcomes: Vec<(PathBuf, Outcome)> = files
        .par_iter()
        .map(|file| {
            let rel = file.strip_prefix(root).unwrap_or(file);
            let out = out_root.join(glb_name(rel));
            let outcome = match one_of_batch(file, &out, scene_args) {
                Ok(w) => {
                    if w > 0 {
                        warned.fetch_add(1, Ordering::Relaxed);
                    }
                    Outcome::Converted { warnings: w }
                }
                Err(why) => Outcome::Failed(why),
            };
            bar.inc(1);
            (rel.to_owned(), outcome)
        })
        .collect();
    bar.finish_and_clear();
    let converted = outcomes
        .iter()
        .filter(|o| matches!(o.1, Outcome::Converted { .. }))
        .count();
    let failed: Vec<_> = outcomes
        .iter()
        .filter_map(|(f, o)| match o {
            Outcome::Failed(why) => Some((f, why)),
            Outcome::Converted { .. } => None,
        })
        .collect();
    let warnings: usize = outcomes
        .iter()
        .map(|o| match o.1 {
            Outcome::Converted { warnings } => warnings,
            Outcome::Failed(_) => 0,
        })
        .sum();
    say!("{:<28} {:>8}", "files", files.len());
    say!("{:<28} {:>8}", "converted", converted);
    say!(
        "{:<28} {:>8}  ({warnings} warnings)",
        "  of which with warnings",
        warned.load(Ordering::Relaxed)
    );
    say!("{:<28} {:>8}", "failed", failed.len());
    for (f, why) in &failed {
        say!("  {}: {}", f.display(), why.lines().next().unwrap_or(""));
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(fail::invalid(anyhow::anyhow!(
            "{} of {} files did not convert",
            failed.len(),
            files.len()
        )))
    }
}

/// `a/b.wrl.gz` -> `a/b.glb`.
fn glb_name(rel: &Path) -> PathBuf {
    let name = rel
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let lower = name.to_ascii_lowercase();
    let stem_len = [".wrl.gz", ".wrl", ".wrz", ".x3dv", ".x3dz", ".x3d"]
        .iter()
        .find(|e| lower.ends_with(*e))
        .map_or(name.len(), |e| name.len() - e.len());
    rel.with_file_name(format!("{}.glb", &name[..stem_len]))
}

/// The VRML files under `dir` (links not followed, bounded depth).
fn walk(dir: &Path, out: &mut Vec<PathBuf>, depth: usize) {
    if depth > 64 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let Ok(kind) = e.file_type() else { continue };
        let path = e.path();
        if kind.is_dir() {
            walk(&path, out, depth + 1);
        } else if kind.is_file() && is_vrml(&path) {
            out.push(path);
        }
    }
}

/// Converts one file of a batch; the number of warnings, or why it failed.
fn one_of_batch(
    file: &Path,
    out: &Path,
    scene_args: &SceneArgs,
) -> std::result::Result<usize, String> {
    let label = file.display().to_string();
    let bytes = facekit_io::read_file(file).map_err(|e| chain(&e))?;
    let doc = load_scene(bytes, file, &label).map_err(|e| e.to_string())?;
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    if fat::import::vrml::is_face_model(&doc) {
        let opened = facekit_io::open_model(file).map_err(|e| chain(&e))?;
        facekit_io::write_model(&opened.model, &opened.images, out).map_err(|e| chain(&e))?;
        return Ok(opened.warnings.len());
    }
    let options = scene_args.options(out).map_err(|f| f.error.to_string())?;
    let scene = doc.scene().map_err(|e| e.to_string())?;
    let done = export_one(scene, file, &label, &options).map_err(|f| f.error.to_string())?;
    for image in &done.images {
        facekit_io::write_atomically(&beside(out, &image.name), &image.bytes)
            .map_err(|e| chain(&e))?;
    }
    facekit_io::write_atomically(out, &done.bytes).map_err(|e| chain(&e))?;
    Ok(doc.warnings().len() + done.warnings.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_outputs_are_named_after_their_inputs() {
        assert_eq!(glb_name(Path::new("a/b.wrl")), Path::new("a/b.glb"));
        assert_eq!(glb_name(Path::new("a/B.WRL.GZ")), Path::new("a/B.glb"));
        assert_eq!(glb_name(Path::new("c.x3dv")), Path::new("c.glb"));
        assert_eq!(glb_name(Path::new("d.x3d")), Path::new("d.glb"));
        assert_eq!(glb_name(Path::new("e.X3DZ")), Path::new("e.glb"));
    }
}
