//! Outputs, written whole or not at all: files through a temporary file
//! beside the target and a rename, frame folders through a temporary folder
//! and a rename.

use std::io::Write;
use std::path::{Path, PathBuf};

use facekit_gltf::Images;
use fat::FaceModel;

use crate::Error;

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

/// Writes `bytes` to `path` whole or not at all, creating its folder if
/// needed: they go to a temporary file beside `path` (so the rename stays on
/// one file system), which is flushed to disk and renamed over `path` only
/// when complete. On failure the temporary file is removed and whatever was
/// at `path` stays as it was.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let err = |source| Error::Write {
        path: path.to_owned(),
        source,
    };
    if path.file_name().is_none() {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        )));
    }
    let dir = parent_of(path);
    std::fs::create_dir_all(&dir).map_err(err)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".facekit-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

/// A folder of frames being written: the frames go into a hidden folder
/// beside the target, which replaces the target only on [`FrameDir::commit`].
/// Dropped without a commit, it removes what it wrote.
pub struct FrameDir {
    target: PathBuf,
    tmp: Option<tempfile::TempDir>,
    written: usize,
}

impl FrameDir {
    /// Starts a folder of frames that will be `target`.
    pub fn create(target: &Path) -> Result<FrameDir, Error> {
        let target = PathBuf::from(target.to_string_lossy().trim_end_matches(['/', '\\']));
        let err = |source| Error::Write {
            path: target.clone(),
            source,
        };
        let name = target
            .file_name()
            .ok_or_else(|| {
                err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    "the path names no folder",
                ))
            })?
            .to_string_lossy()
            .into_owned();
        let dir = parent_of(&target);
        std::fs::create_dir_all(&dir).map_err(err)?;
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}.tmp-"))
            .tempdir_in(&dir)
            .map_err(err)?;
        Ok(FrameDir {
            target,
            tmp: Some(tmp),
            written: 0,
        })
    }

    /// The file name of frame `index`.
    pub fn frame_name(index: usize) -> String {
        format!("frame-{index:05}.png")
    }

    /// How many frames were written.
    pub fn written(&self) -> usize {
        self.written
    }

    /// Writes frame `index`.
    pub fn write(&mut self, index: usize, bytes: &[u8]) -> Result<(), Error> {
        let tmp = self.tmp.as_ref().expect("present until commit");
        let path = tmp.path().join(Self::frame_name(index));
        std::fs::write(&path, bytes).map_err(|source| Error::Write { path, source })?;
        self.written += 1;
        Ok(())
    }

    /// Puts the frames in place of the target folder (an old folder there is
    /// replaced; it is put back if the frames cannot take its place).
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let tmp = self.tmp.take().expect("present until commit").keep();
        let err = |source| Error::Write {
            path: self.target.clone(),
            source,
        };
        let dir = parent_of(&self.target);
        let name = self
            .target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let old = dir.join(format!(".{name}.old-{}", std::process::id()));
        let had_old = self.target.exists();
        if had_old && let Err(e) = std::fs::rename(&self.target, &old) {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(err(e));
        }
        if let Err(e) = std::fs::rename(&tmp, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(err(e));
        }
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
        }
        Ok(self.target.clone())
    }
}

/// Writes `model` to `path` by its extension: `.glb` (morph targets, with
/// `images` embedded), `.wrl` or `.wrl.gz` (the facekit face model file).
/// Returns a line saying what was written.
pub fn write_model(model: &FaceModel, images: &Images, path: &Path) -> Result<String, Error> {
    match extension(path).as_deref() {
        Some("glb") => {
            let engine = player::Engine::new(model).map_err(|source| Error::Engine {
                name: model.name.clone(),
                source,
            })?;
            let glb = facekit_gltf::write_glb_with_images(model, &engine, None, images)?;
            write_atomically(path, &glb.bytes)?;
            let s = &glb.summary;
            Ok(format!(
                "wrote {} ({} meshes, {} vertices, {} morph targets)",
                path.display(),
                s.meshes,
                s.vertices,
                s.morph_targets
            ))
        }
        Some(ext @ ("wrl" | "wrl.gz")) => {
            let text = fat::format::write(model).map_err(|source| Error::FaceModel {
                name: model.name.clone(),
                source,
            })?;
            let bytes = if ext == "wrl.gz" {
                let mut gz =
                    flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
                gz.write_all(text.as_bytes())
                    .and_then(|()| gz.finish())
                    .map_err(|source| Error::Write {
                        path: path.to_owned(),
                        source,
                    })?
            } else {
                text.into_bytes()
            };
            write_atomically(path, &bytes)?;
            Ok(format!(
                "wrote {} (facekit face model file, {} bytes)",
                path.display(),
                bytes.len()
            ))
        }
        _ => Err(Error::UnknownOutput {
            path: path.to_owned(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("facekit-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn write_atomically_replaces_whole_and_leaves_no_temporary_file() {
        let dir = scratch("atomic");
        let path = dir.join("out.fap");
        std::fs::write(&path, "old").unwrap();
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // A path that names a folder cannot be replaced: the folder stays,
        // and no temporary file is left beside it.
        std::fs::create_dir(dir.join("sub")).unwrap();
        assert!(write_atomically(&dir.join("sub"), b"x").is_err());
        assert!(dir.join("sub").is_dir());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_frame_folder_appears_only_on_commit_and_is_removed_when_dropped() {
        let dir = scratch("frames");
        let target = dir.join("frames");
        let mut frames = FrameDir::create(&target).unwrap();
        frames.write(0, b"png").unwrap();
        assert!(!target.exists());
        drop(frames);
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "dropped: nothing left"
        );
        let mut frames = FrameDir::create(&target).unwrap();
        frames.write(0, b"png").unwrap();
        frames.write(1, b"png").unwrap();
        assert_eq!(frames.written(), 2);
        frames.commit().unwrap();
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 2);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
