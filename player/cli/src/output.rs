//! What an `--out` argument asks for. The writing itself, whole or not at
//! all, is `facekit_io`'s.

use std::path::PathBuf;

use crate::fail::{self, Result};

/// What an `--out` argument asks for, by its form.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// A folder of PNG frames (`OUT/`, or an existing folder).
    Frames(PathBuf),
    /// A contact sheet (`OUT.png`).
    Sheet(PathBuf),
    /// A GLB with the animation baked in (`OUT.glb`).
    Glb(PathBuf),
}

pub fn output_kind(out: &str) -> Result<OutputKind> {
    let path = PathBuf::from(out);
    if out.ends_with('/') || out.ends_with(std::path::MAIN_SEPARATOR) || path.is_dir() {
        return Ok(OutputKind::Frames(path));
    }
    match facekit_io::extension(&path).as_deref() {
        Some("png") => Ok(OutputKind::Sheet(path)),
        Some("glb") => Ok(OutputKind::Glb(path)),
        _ => Err(fail::usage(format!(
            "cannot tell what to write to {out}: give a folder for PNG frames (ending in /), a .png for a contact sheet, a .glb or a .mp4"
        ))),
    }
}
