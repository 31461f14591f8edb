//! `facekit convert MODEL OUT.glb --morphs mpeg4|arkit|oculus|all`: the
//! morph-target sets engines expect, baked from the face's FATs by
//! `fat_compose::morph_sets` and written by `facekit_gltf`; and
//! `facekit convert MODEL OUT.vrm`: a VRM 1.0 avatar with those sets bound
//! to VRM expressions (`facekit_gltf::vrm`).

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

/// Whether `out` names a VRM file.
pub fn is_vrm(out: &str) -> bool {
    Path::new(out)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("vrm"))
}

/// The eyeball angles (degrees) ARKit's `eyeLook*` shapes show at weight 1,
/// from their FAP values (FAPs 23-26, in AU = 1e-5 rad).
fn look_degrees() -> facekit_gltf::vrm::LookDegrees {
    let degrees = |name: &str| {
        morph_sets::ARKIT
            .iter()
            .find(|s| s.name == name)
            .and_then(|s| s.faps.iter().find(|(f, _)| (23..=26).contains(f)))
            .map_or(0.0, |(_, v)| (v.abs() * 1e-5).to_degrees())
    };
    facekit_gltf::vrm::LookDegrees {
        inner: degrees("eyeLookInLeft"),
        outer: degrees("eyeLookOutLeft"),
        up: degrees("eyeLookUpLeft"),
        down: degrees("eyeLookDownLeft"),
    }
}

/// Writes `loaded` to `out` (a `.vrm` whose folder is ready): the Oculus
/// visemes, MPEG-4's expressions and ARKit's 52 shapes baked as morph
/// targets and bound to VRM 1.0 expressions, on a minimal humanoid.
pub fn write_vrm(loaded: &LoadedModel, out: &Path, morphs: &str) -> Result<()> {
    if morphs != "mpeg4" {
        return Err(fail::usage(format!(
            "--morphs {morphs}: a .vrm carries its own set (VRM expressions bind the Oculus \
             visemes, the MPEG-4 expressions and the ARKit shapes); leave --morphs out"
        )));
    }
    let bake_failed =
        |e: morph_sets::BakeError| fail::invalid(anyhow::anyhow!("{}: {e}", loaded.label));
    let mut options = GlbOptions {
        fat_targets: false,
        named_targets: Vec::new(),
    };
    for set in [
        morph_sets::oculus(&loaded.model),
        morph_sets::expressions(&loaded.model),
        morph_sets::arkit(&loaded.model),
    ] {
        options
            .named_targets
            .extend(named(set.map_err(bake_failed)?));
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
    let vrm_options =
        facekit_gltf::vrm::VrmOptions::for_face(&loaded.model, &engine, look_degrees());
    let vrm = facekit_gltf::vrm::to_vrm(&glb, &vrm_options)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", loaded.label)))?;
    facekit_io::write_atomically(out, &vrm.bytes).map_err(load::io_failure)?;
    let s = &vrm.summary;
    say!(
        "wrote {} (VRM 1.0: {} preset and {} custom expressions over {} morph targets, \
         {} humanoid bones; the FATs' piecewise-linear tables, the animation and separately \
         turning eyes and jaw are not in VRM: they are baked morphs)",
        out.display(),
        s.presets.len(),
        s.custom.len(),
        glb.summary.morph_targets,
        s.bones
    );
    Ok(())
}

/// Writes `loaded` to `out` (a `.glb` whose folder is ready) with the
/// morph targets `morphs` names.
pub fn write_glb(
    loaded: &LoadedModel,
    out: &Path,
    morphs: &str,
    compaction: Option<facekit_gltf::compact::Compaction>,
) -> Result<()> {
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
    let bytes = crate::compact::apply(&glb.bytes, compaction, &loaded.label)?;
    facekit_io::write_atomically(out, &bytes).map_err(load::io_failure)?;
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
