//! `facekit convert MODEL OUT.glb --morphs mpeg4|arkit|oculus|all`: the
//! morph-target sets engines expect, baked from the face's FATs by
//! `fat_compose::morph_sets` and written by `facekit_gltf`.

use std::path::Path;

use facekit_gltf::{GlbOptions, NamedMeshTarget, NamedTarget};
use fat_compose::morph_sets::{self, MorphSet};
use player::Engine;

use crate::fail::{self, Result};
use crate::load::{self, LoadedModel};

/// The `--morphs` values.
pub const CHOICES: [&str; 4] = ["mpeg4", "arkit", "oculus", "all"];

/// A baked set as the GLB writer's plain named targets.
fn named(set: MorphSet) -> impl Iterator<Item = NamedTarget> {
    set.targets.into_iter().map(|t| NamedTarget {
        name: t.name,
        meshes: t
            .meshes
            .into_iter()
            .map(|m| NamedMeshTarget {
                mesh: m.mesh,
                vertices: m.vertices,
                displacements: m.displacements,
            })
            .collect(),
    })
}

/// Writes `loaded` to `out` (a `.glb` whose folder is ready) with the
/// morph targets `morphs` names.
pub fn write_glb(loaded: &LoadedModel, out: &Path, morphs: &str) -> Result<()> {
    if !out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        return Err(fail::usage(format!(
            "--morphs {morphs}: morph target sets are written to a .glb, not {}",
            out.display()
        )));
    }
    let (mpeg4, arkit, oculus) = match morphs {
        "mpeg4" => (true, false, false),
        "arkit" => (false, true, false),
        "oculus" => (false, false, true),
        "all" => (true, true, true),
        other => {
            return Err(fail::usage(format!(
                "--morphs {other}: give one of {}",
                CHOICES.join(", ")
            )));
        }
    };
    let bake_failed =
        |e: morph_sets::BakeError| fail::invalid(anyhow::anyhow!("{}: {e}", loaded.label));
    let mut options = GlbOptions {
        fat_targets: mpeg4,
        named_targets: Vec::new(),
    };
    if arkit {
        let set = morph_sets::arkit(&loaded.model).map_err(bake_failed)?;
        options.named_targets.extend(named(set));
    }
    if oculus {
        let set = morph_sets::oculus(&loaded.model).map_err(bake_failed)?;
        options.named_targets.extend(named(set));
    }
    let engine = Engine::new(&loaded.model)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", loaded.label)))?;
    let glb = facekit_gltf::write_glb_with_options(
        &loaded.model,
        &engine,
        None,
        &loaded.images,
        &options,
    )
    .map_err(|e| fail::runtime(format!("{}: {e}", loaded.label)))?;
    facekit_io::write_atomically(out, &glb.bytes).map_err(load::io_failure)?;
    let s = &glb.summary;
    say!(
        "wrote {} ({} meshes, {} vertices, {} morph targets: {morphs})",
        out.display(),
        s.meshes,
        s.vertices,
        s.morph_targets
    );
    Ok(())
}
