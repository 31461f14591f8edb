//! `facekit convert MODEL OUT.glb --quantize | --meshopt | --compact` (and
//! `play`, `say` with `--out OUT.glb`): GLBs for the wire, through
//! `facekit_gltf::compact` (KHR_mesh_quantization, EXT_meshopt_compression).

use clap::Args;
use facekit_gltf::compact::Compaction;

use crate::fail::{self, Result};

/// The compaction flags of `convert`, `play` and `say`.
#[derive(Args, Debug, Clone, Default)]
pub struct CompactArgs {
    /// Quantise the GLB's vertex data (KHR_mesh_quantization): 16-bit positions and morph
    /// deltas on a grid over each mesh (a node transform dequantises), 8-bit normals and normal
    /// deltas, 16-bit texture coordinates and indices.
    #[arg(long)]
    pub quantize: bool,
    /// Compress the GLB's buffer views with meshopt (EXT_meshopt_compression, required: a
    /// loader needs a meshopt decoder, e.g. three.js's MeshoptDecoder).
    #[arg(long)]
    pub meshopt: bool,
    /// --quantize and --meshopt: the smallest GLB, for a page to fetch.
    #[arg(long)]
    pub compact: bool,
}

impl CompactArgs {
    /// The compaction asked for, `None` for a plain GLB.
    pub fn compaction(&self) -> Option<Compaction> {
        let c = Compaction {
            quantize: self.quantize || self.compact,
            meshopt: self.meshopt || self.compact,
        };
        (c.quantize || c.meshopt).then_some(c)
    }

    /// The compaction asked for by a command writing `out`: a usage error
    /// when one is asked for and `out` is not a `.glb` (asked before
    /// anything is read or written).
    pub fn for_output(&self, out: &str) -> Result<Option<Compaction>> {
        let how = self.compaction();
        if how.is_some()
            && facekit_io::extension(std::path::Path::new(out)).as_deref() != Some("glb")
        {
            return Err(fail::usage(format!(
                "--quantize, --meshopt and --compact write a .glb, not {out}"
            )));
        }
        Ok(how)
    }

    /// The flags as a command line gives them (what `say` passes on to
    /// the `play` it runs).
    pub fn args(&self) -> Vec<&'static str> {
        [
            (self.quantize, "--quantize"),
            (self.meshopt, "--meshopt"),
            (self.compact, "--compact"),
        ]
        .into_iter()
        .filter_map(|(on, flag)| on.then_some(flag))
        .collect()
    }
}

/// `bytes` (a GLB) compacted as `how` says, with a note of the sizes.
pub fn apply(bytes: &[u8], how: Option<Compaction>, label: &str) -> Result<Vec<u8>> {
    let Some(how) = how else {
        return Ok(bytes.to_vec());
    };
    let done = facekit_gltf::compact::compact(bytes, how)
        .map_err(|e| fail::runtime(format!("{label}: compacting the GLB: {e}")))?;
    let s = &done.summary;
    say!(
        "compacted {} to {} bytes ({} meshes quantised, {} accessors as integers, {} views meshopt-compressed)",
        s.bytes_before,
        done.bytes.len(),
        s.quantized_meshes,
        s.quantized_accessors,
        s.meshopt_views
    );
    Ok(done.bytes)
}
