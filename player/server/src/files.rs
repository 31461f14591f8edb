//! Files from a folder, under the confined-path rule of
//! [`facekit_io::resolve::ConfinedResolver`]: relative paths only, no `..`,
//! no link out of the folder, regular files of bounded size.

use std::path::{Component, Path, PathBuf};

use facekit_io::ReadPolicy;
use facekit_io::resolve::ConfinedResolver;
use vrml_parser::Resolver;

use crate::error::{RequestError, quote};

/// Extensions of the face model files listed at `/faces`.
pub const MODEL_EXTENSIONS: &[&str] = &[
    ".wrl", ".wrl.gz", ".wrz", ".x3dv", ".glb", ".wfm", ".obj", ".fdp",
];
/// Extensions of the animation streams listed at `/streams`.
pub const STREAM_EXTENSIONS: &[&str] = &[".fap", ".fba"];
/// The most entries a listing holds.
const MAX_LISTED: usize = 1000;
/// How deep a listing looks into subfolders.
const MAX_LIST_DEPTH: usize = 3;

/// A folder files are served from.
#[derive(Clone, Debug)]
pub(crate) struct Folder {
    root: PathBuf,
    label: String,
    max_file_bytes: u64,
}

impl Folder {
    pub fn new(root: &Path, max_file_bytes: u64) -> std::io::Result<Folder> {
        let root = root.canonicalize()?;
        let label = root.join(".facekit-serve").display().to_string();
        Ok(Folder {
            root,
            label,
            max_file_bytes,
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The bytes of `rel` (a path from the folder, `/`-separated). A path
    /// that leaves the folder is `Forbidden`; one that the resolver refuses
    /// (missing, a link out, not a regular file, too large) `NotFound`,
    /// without saying which (nor where the folder is).
    pub fn read(&self, rel: &str) -> Result<Vec<u8>, RequestError> {
        check_relative(rel)?;
        let mut policy = ReadPolicy::for_model(&self.root);
        policy.max_file_bytes = self.max_file_bytes;
        let mut resolver = ConfinedResolver::new(&self.label, policy);
        resolver
            .read(&self.label, rel)
            .map(|r| r.bytes)
            .map_err(|_| RequestError::NotFound(quote(rel)))
    }

    /// Files under the folder whose names end in one of `extensions`, as
    /// `/`-separated relative paths, sorted; links are not followed.
    pub fn list(&self, extensions: &[&str]) -> Vec<(String, u64)> {
        let mut out = Vec::new();
        walk(&self.root, "", 0, extensions, &mut out);
        out.sort();
        out
    }
}

fn walk(dir: &Path, prefix: &str, depth: usize, ext: &[&str], out: &mut Vec<(String, u64)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.flatten().collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        if out.len() >= MAX_LISTED {
            return;
        }
        let Ok(name) = e.file_name().into_string() else {
            continue;
        };
        if name.starts_with('.') {
            continue;
        }
        let Ok(meta) = std::fs::symlink_metadata(e.path()) else {
            continue;
        };
        let rel = format!("{prefix}{name}");
        if meta.is_dir() && depth < MAX_LIST_DEPTH {
            walk(&e.path(), &format!("{rel}/"), depth + 1, ext, out);
        } else if meta.is_file() {
            let lower = name.to_ascii_lowercase();
            if ext.iter().any(|x| lower.ends_with(x)) {
                out.push((rel, meta.len()));
            }
        }
    }
}

/// A request path must name something inside: no empty, absolute, `.` or
/// `..` parts, no backslash (a Windows separator), no NUL.
pub(crate) fn check_relative(rel: &str) -> Result<(), RequestError> {
    let refuse = || RequestError::Forbidden(format!("{}: outside the served folder", quote(rel)));
    if rel.is_empty() || rel.contains('\\') || rel.contains('\0') {
        return Err(refuse());
    }
    for part in rel.split('/') {
        if part.is_empty() || part == "." || part == ".." {
            return Err(refuse());
        }
    }
    for c in Path::new(rel).components() {
        if !matches!(c, Component::Normal(_)) {
            return Err(refuse());
        }
    }
    Ok(())
}

/// The Content-Type of a served file, by its name.
pub(crate) fn content_type(name: &str) -> &'static str {
    let lower = name.to_ascii_lowercase();
    let ext = lower.rsplit('.').next().unwrap_or("");
    match ext {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "css" => "text/css; charset=utf-8",
        "ts" | "txt" | "md" | "fap" | "fdp" | "obj" | "wfm" => "text/plain; charset=utf-8",
        "wrl" | "x3dv" => "model/vrml",
        "gz" | "wrz" => "application/gzip",
        "glb" => "model/gltf-binary",
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "wav" => "audio/wav",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_relative_paths_pass() {
        for bad in [
            "",
            "..",
            "../x",
            "a/../b",
            "/etc/passwd",
            "a//b",
            "./a",
            "a\\..\\b",
            "a/.",
        ] {
            assert!(check_relative(bad).is_err(), "{bad:?}");
        }
        for good in ["a.wrl", "sub/a.wrl", "a..b.wrl"] {
            assert!(check_relative(good).is_ok(), "{good:?}");
        }
    }
}
