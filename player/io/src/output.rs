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

/// Writes `bytes` to `path` whole or not at all. The rules, in order:
/// - a symbolic link is followed: its target is written, the link stays;
/// - a character device or a FIFO (`/dev/null`, `/dev/stdout`, a pipe) is
///   written in place: it is no file that could be left half-written, and
///   replacing it would destroy it;
/// - a folder, a block device or a socket is refused;
/// - otherwise the bytes go to a temporary file beside the target (so the
///   rename stays on one file system), flushed to disk, given the old
///   file's permissions (a new file gets `0666` less the umask, like any
///   program's output), and renamed over the target only when complete. On
///   failure the temporary file is removed and the target stays as it was.
///
/// The target's folder must exist ([`create_parents`] makes it when the user
/// asked for that). While the temporary file exists it is listed for
/// [`remove_unfinished_outputs`], which a signal handler calls.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_atomically_with(path, |out| out.write_all(bytes))?.map_err(|source| Error::Write {
        path: path.to_owned(),
        source,
    })
}

/// [`write_atomically`] for an output made as it is written: `write` gets
/// the output (buffered) and writes into it as it goes, so a stream of any
/// length is never held whole. Its result comes back as the inner `Ok` /
/// `Err`; on an inner error (or an outer one) nothing is left at `path` but
/// what was there before (a device or FIFO keeps what was written to it).
/// The same rules as [`write_atomically`], checked before `write` runs.
pub fn write_atomically_with<T, E>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<Result<T, E>, Error> {
    let err = |source| Error::Write {
        path: path.to_owned(),
        source,
    };
    let invalid = |what: &str| err(std::io::Error::new(std::io::ErrorKind::InvalidInput, what));
    if path.file_name().is_none() {
        return Err(invalid("the path names no file"));
    }
    // Follow a link to what it names (a dangling link names a new file).
    let target = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(real) => real,
            Err(_) => resolve_dangling(path),
        },
        _ => path.to_owned(),
    };
    let existing = std::fs::metadata(&target).ok();
    if let Some(meta) = &existing {
        use std::os::unix::fs::FileTypeExt;
        let kind = meta.file_type();
        if kind.is_char_device() || kind.is_fifo() {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(err)?;
            let mut out = std::io::BufWriter::new(f);
            let result = write(&mut out);
            if result.is_ok() {
                out.flush().map_err(err)?;
            }
            return Ok(result);
        }
        if !kind.is_file() {
            return Err(invalid(
                "not a regular file (a folder, a block device or a socket)",
            ));
        }
    }
    let dir = parent_of(&target);
    if !dir.is_dir() {
        return Err(Error::NoFolder {
            path: path.to_owned(),
            folder: dir,
        });
    }
    let mut tmp = tempfile::Builder::new()
        .prefix(".facekit-")
        .suffix(".tmp")
        .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
        .tempfile_in(&dir)
        .map_err(err)?;
    let _listed = Unfinished::list(tmp.path());
    if let Some(meta) = &existing {
        tmp.as_file()
            .set_permissions(meta.permissions())
            .map_err(err)?;
    }
    let mut out = std::io::BufWriter::with_capacity(1 << 16, &mut tmp);
    let result = write(&mut out);
    if result.is_err() {
        // Dropping `tmp` removes the unfinished file.
        return Ok(result);
    }
    out.flush().map_err(err)?;
    drop(out);
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(&target).map_err(|e| err(e.error))?;
    Ok(result)
}

/// Where a dangling link points, as an absolute path.
fn resolve_dangling(link: &Path) -> PathBuf {
    match std::fs::read_link(link) {
        Ok(to) if to.is_absolute() => to,
        Ok(to) => parent_of(link).join(to),
        Err(_) => link.to_owned(),
    }
}

/// Makes the folders `path` needs (for `--parents`).
pub fn create_parents(path: &Path) -> Result<(), Error> {
    let dir = parent_of(path);
    std::fs::create_dir_all(&dir).map_err(|source| Error::Write {
        path: dir.clone(),
        source,
    })
}

/// Refuses an output that is one of the inputs: compared by file identity
/// (device and inode, links followed), not by how the paths are spelled.
pub fn refuse_input_as_output(output: &Path, inputs: &[&Path]) -> Result<(), Error> {
    use std::os::unix::fs::MetadataExt;
    let Ok(out) = std::fs::metadata(output) else {
        return Ok(()); // a new file is no input
    };
    if !out.is_file() {
        return Ok(()); // devices and pipes are written in place, never replaced
    }
    for input in inputs {
        if let Ok(inp) = std::fs::metadata(input)
            && (inp.dev(), inp.ino()) == (out.dev(), out.ino())
        {
            return Err(Error::OutputIsInput {
                output: output.to_owned(),
                input: input.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// Temporary outputs in flight, for a signal handler to remove.
static UNFINISHED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Lists a temporary path while it exists.
pub(crate) struct Unfinished(PathBuf);

impl Unfinished {
    pub(crate) fn list(path: &Path) -> Unfinished {
        let mut list = UNFINISHED.lock().unwrap_or_else(|p| p.into_inner());
        list.push(path.to_owned());
        Unfinished(path.to_owned())
    }
}

impl Drop for Unfinished {
    fn drop(&mut self) {
        let mut list = UNFINISHED.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(i) = list.iter().position(|p| p == &self.0) {
            list.swap_remove(i);
        }
    }
}

/// Removes every temporary file and folder of an output still being
/// written (what an interrupted run would leave behind). A program's
/// SIGINT/SIGTERM handler calls this before it exits; the outputs
/// themselves are untouched, since they are only ever replaced whole.
pub fn remove_unfinished_outputs() {
    let list = UNFINISHED.lock().unwrap_or_else(|p| p.into_inner());
    for path in list.iter() {
        if path.is_dir() {
            let _ = std::fs::remove_dir_all(path);
        } else {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// A private temporary folder for files a program makes on the way to an
/// output (what a plugin writes, which the program then writes where the
/// user asked by [`write_atomically`]'s rules): listed for
/// [`remove_unfinished_outputs`] while it exists, so an interrupted run
/// leaves nothing behind, and removed with everything in it when dropped.
pub struct ScratchDir {
    dir: tempfile::TempDir,
    _listed: Unfinished,
}

impl ScratchDir {
    /// A new, empty folder under the system's temporary folder.
    pub fn new() -> Result<ScratchDir, Error> {
        let dir = tempfile::Builder::new()
            .prefix(".facekit-scratch-")
            .tempdir()
            .map_err(|source| Error::Write {
                path: std::env::temp_dir(),
                source,
            })?;
        let listed = Unfinished::list(dir.path());
        Ok(ScratchDir {
            dir,
            _listed: listed,
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }
}

/// A folder of frames being written: the frames go into a hidden folder
/// beside the target, which replaces the target only on [`FrameDir::commit`].
/// Dropped without a commit, it removes what it wrote.
pub struct FrameDir {
    target: PathBuf,
    tmp: Option<tempfile::TempDir>,
    written: usize,
    _listed: Unfinished,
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
        if !dir.is_dir() {
            return Err(Error::NoFolder {
                path: target.clone(),
                folder: dir,
            });
        }
        if target.exists() && !target.is_dir() {
            return Err(err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "exists and is not a folder",
            )));
        }
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}.tmp-"))
            .tempdir_in(&dir)
            .map_err(err)?;
        let listed = Unfinished::list(tmp.path());
        Ok(FrameDir {
            target,
            tmp: Some(tmp),
            written: 0,
            _listed: listed,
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
                source: Box::new(source),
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
                source: Box::new(source),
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

    /// `remove_unfinished_outputs` removes every temporary output of the
    /// process: the tests that write take turns so one cannot remove
    /// another's file mid-write.
    static WRITING: std::sync::Mutex<()> = std::sync::Mutex::new(());

    fn turn() -> std::sync::MutexGuard<'static, ()> {
        WRITING.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("facekit-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_scratch_folder_is_listed_while_it_lives_and_removed_after() {
        let scratch = ScratchDir::new().unwrap();
        let path = scratch.path().to_owned();
        std::fs::write(path.join("cues.tsv"), "0\t1\tA\n").unwrap();
        assert!(
            UNFINISHED.lock().unwrap().contains(&path),
            "a signal handler would not remove {}",
            path.display()
        );
        drop(scratch);
        assert!(!path.exists(), "{} is left", path.display());
        assert!(!UNFINISHED.lock().unwrap().contains(&path));
    }

    #[test]
    fn write_atomically_replaces_whole_and_leaves_no_temporary_file() {
        let _turn = turn();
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
        let _turn = turn();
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

    #[test]
    fn devices_are_written_in_place_links_followed_and_permissions_kept() {
        let _turn = turn();
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("rules");
        // /dev/null stays a device.
        write_atomically(Path::new("/dev/null"), b"nothing").unwrap();
        use std::os::unix::fs::FileTypeExt;
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        // A link: its target is replaced, the link stays a link.
        let real = dir.join("real.fap");
        std::fs::write(&real, "old").unwrap();
        std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).unwrap();
        let link = dir.join("link.fap");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomically(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        // The old file's permissions, not the temporary file's 0600.
        let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        // A new file is readable by others as the umask allows (not 0600).
        write_atomically(&dir.join("new.fap"), b"x").unwrap();
        let mode = std::fs::metadata(dir.join("new.fap"))
            .unwrap()
            .permissions()
            .mode()
            & 0o777;
        assert_ne!(mode, 0o600, "{mode:o}");
        // A missing folder is an error unless asked for.
        let deep = dir.join("a/b/out.fap");
        assert!(write_atomically(&deep, b"x").is_err());
        assert!(!dir.join("a").exists());
        create_parents(&deep).unwrap();
        write_atomically(&deep, b"x").unwrap();
        assert!(FrameDir::create(&dir.join("c/frames")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_however_spelled() {
        let _turn = turn();
        let dir = scratch("identity");
        let input = dir.join("a.wrl");
        std::fs::write(&input, "x").unwrap();
        let spelled = dir.join(".").join("a.wrl");
        assert!(matches!(
            refuse_input_as_output(&spelled, &[&input]),
            Err(Error::OutputIsInput { .. })
        ));
        std::fs::hard_link(&input, dir.join("hard.wrl")).unwrap();
        assert!(refuse_input_as_output(&dir.join("hard.wrl"), &[&input]).is_err());
        std::os::unix::fs::symlink(&input, dir.join("soft.wrl")).unwrap();
        assert!(refuse_input_as_output(&dir.join("soft.wrl"), &[&input]).is_err());
        assert!(refuse_input_as_output(&dir.join("other.wrl"), &[&input]).is_ok());
        std::fs::write(dir.join("other.wrl"), "y").unwrap();
        assert!(refuse_input_as_output(&dir.join("other.wrl"), &[&input]).is_ok());
        assert!(refuse_input_as_output(Path::new("/dev/null"), &[Path::new("/dev/null")]).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unfinished_outputs_are_listed_until_done_and_removed_on_request() {
        let _turn = turn();
        let dir = scratch("unfinished");
        let frames = FrameDir::create(&dir.join("frames")).unwrap();
        let listed: Vec<PathBuf> = UNFINISHED.lock().unwrap().clone();
        let tmp = frames.tmp.as_ref().unwrap().path().to_owned();
        assert!(listed.contains(&tmp));
        remove_unfinished_outputs();
        assert!(!tmp.exists(), "the temporary folder is gone");
        drop(frames);
        assert!(
            !UNFINISHED.lock().unwrap().contains(&tmp),
            "unlisted when dropped"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
