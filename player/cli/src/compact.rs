//! `facekit convert MODEL OUT.glb --quantize | --meshopt | --compact`: GLBs
//! for the wire, through `facekit_gltf::compact` (KHR_mesh_quantization,
//! EXT_meshopt_compression).

use clap::Args;
use facekit_gltf::compact::Compaction;

use crate::fail::{self, Result};

/// The compaction flags of `convert`.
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
