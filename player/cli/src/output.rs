//! Outputs, written whole or not at all: files through a temporary file
//! and a rename, frame folders through a temporary folder and a rename.

use std::io::Write;
use std::path::{Path, PathBuf};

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
    match extension(&path).as_deref() {
        Some("png") => Ok(OutputKind::Sheet(path)),
        Some("glb") => Ok(OutputKind::Glb(path)),
        _ => Err(fail::usage(format!(
            "cannot tell what to write to {out}: give a folder for PNG frames (ending in /), a .png for a contact sheet or a .glb"
        ))),
    }
}

/// The lower-case extension, `wrl.gz` for a gzipped VRML file.
pub fn extension(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".wrl.gz") {
        return Some("wrl.gz".into());
    }
    name.rsplit_once('.').map(|(_, e)| e.to_string())
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    }
}

/// Writes `bytes` to `path` atomically, creating its folder if needed.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = parent_of(path);
    std::fs::create_dir_all(&dir)
        .map_err(|e| fail::runtime(format!("cannot create {}: {e}", dir.display())))?;
    fap_codec::write_atomically(path, |w| w.write_all(bytes))
        .map_err(|e| fail::runtime(format!("cannot write {}: {e}", path.display())))
}

/// A folder of frames being written: the frames go into a hidden folder
/// beside the target, which replaces the target only on [`FrameDir::commit`].
/// Dropped without a commit, it removes what it wrote.
pub struct FrameDir {
    target: PathBuf,
    tmp: PathBuf,
    pub written: usize,
    committed: bool,
}

impl FrameDir {
    pub fn create(target: &Path) -> Result<FrameDir> {
        let target = PathBuf::from(target.to_string_lossy().trim_end_matches(['/', '\\']));
        let dir = parent_of(&target);
        let name = target
            .file_name()
            .ok_or_else(|| fail::usage(format!("{} names no folder", target.display())))?
            .to_string_lossy()
            .into_owned();
        std::fs::create_dir_all(&dir)
            .map_err(|e| fail::runtime(format!("cannot create {}: {e}", dir.display())))?;
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir(&tmp)
            .map_err(|e| fail::runtime(format!("cannot create {}: {e}", tmp.display())))?;
        Ok(FrameDir {
            target,
            tmp,
            written: 0,
            committed: false,
        })
    }

    /// The file name of frame `index`.
    pub fn frame_name(index: usize) -> String {
        format!("frame-{index:05}.png")
    }

    pub fn write(&mut self, index: usize, bytes: &[u8]) -> Result<()> {
        let path = self.tmp.join(Self::frame_name(index));
        std::fs::write(&path, bytes)
            .map_err(|e| fail::runtime(format!("cannot write {}: {e}", path.display())))?;
        self.written += 1;
        Ok(())
    }

    /// Puts the frames in place of the target folder.
    pub fn commit(mut self) -> Result<PathBuf> {
        let dir = parent_of(&self.target);
        let name = self
            .target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let old = dir.join(format!(".{name}.old-{}", std::process::id()));
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old).map_err(|e| {
                fail::runtime(format!(
                    "cannot move the old {} aside: {e}",
                    self.target.display()
                ))
            })?;
        }
        if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(fail::runtime(format!(
                "cannot put the frames in {}: {e}",
                self.target.display()
            )));
        }
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for FrameDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}
