//! Finding scene files in corpus folders and telling classic-encoded files from the rest.

use std::path::{Path, PathBuf};

/// A scene file found by [`discover`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneFile {
    pub path: PathBuf,
    /// The corpus folder the file belongs to (the nearest ancestor holding a `SOURCES.md`),
    /// or the folder it was found in when it belongs to none.
    pub folder: String,
    /// The file's name in expectations: `<folder>/<path inside the folder>`, with `/`.
    pub key: String,
}

/// How a file is encoded, judged by its content (extensions lie: two `.x3d` files in
/// xj3d-parsetest are classic-encoded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// VRML97 or X3D classic VRML encoding (possibly gzip-compressed): parsed.
    Classic,
    /// X3D XML encoding (ISO/IEC 19776-1): not classic, skipped.
    X3dXml,
    /// X3D compressed binary encoding (ISO/IEC 19776-3): not classic, skipped.
    X3dBinary,
}

impl Encoding {
    pub fn skip_reason(self) -> Option<&'static str> {
        match self {
            Encoding::Classic => None,
            Encoding::X3dXml => Some("X3D XML encoding (not classic)"),
            Encoding::X3dBinary => Some("X3D binary encoding (not classic)"),
        }
    }
}

/// Extensions of files that may hold a scene in any X3D/VRML encoding.
const SCENE_EXTENSIONS: &[&str] = &[
    ".wrl", ".wrl.gz", ".wrz", ".x3dv", ".x3dv.gz", ".x3dvz", ".x3d", ".x3d.gz", ".x3dz", ".x3db",
];

/// Whether a file name looks like a scene file (case-insensitive: `MotionCaptureROM.WRL`).
pub fn is_scene_name(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    SCENE_EXTENSIONS.iter().any(|e| name.ends_with(e))
}

/// Classifies a file from its first bytes and its name.
pub fn classify(path: &Path, head: &[u8]) -> Encoding {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.ends_with(".x3db") {
        return Encoding::X3dBinary;
    }
    if head.starts_with(&[0x1f, 0x8b]) {
        // Compressed: the classic extensions say what is inside; `.x3d.gz`/`.x3dz` are XML.
        return if name.ends_with(".x3d.gz") || name.ends_with(".x3dz") {
            Encoding::X3dXml
        } else {
            Encoding::Classic
        };
    }
    let body = head.strip_prefix(b"\xef\xbb\xbf").unwrap_or(head);
    let first = body.iter().find(|b| !b.is_ascii_whitespace());
    match first {
        Some(b'<') => Encoding::X3dXml,
        _ => Encoding::Classic,
    }
}

/// The scene files under each path (a file or a folder, walked recursively), sorted.
pub fn discover(paths: &[PathBuf]) -> std::io::Result<Vec<SceneFile>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut files)?;
        } else {
            files.push(p.clone());
        }
    }
    files.sort();
    files.dedup();
    Ok(files.into_iter().map(|p| locate(&p)).collect())
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let path = entry.path();
        if entry.file_type()?.is_dir() {
            walk(&path, out)?;
        } else if is_scene_name(&path) {
            out.push(path);
        }
    }
    Ok(())
}

/// Names a file by its corpus folder: the nearest ancestor that holds a `SOURCES.md`.
pub fn locate(path: &Path) -> SceneFile {
    let mut dir = path.parent();
    while let Some(d) = dir {
        if d.join("SOURCES.md").is_file() {
            let folder = d
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let inner = path.strip_prefix(d).unwrap_or(path);
            return SceneFile {
                path: path.to_path_buf(),
                key: format!("{folder}/{}", slash(inner)),
                folder,
            };
        }
        dir = d.parent();
    }
    let folder = path
        .parent()
        .map(slash)
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| ".".to_string());
    SceneFile {
        path: path.to_path_buf(),
        key: slash(path),
        folder,
    }
}

fn slash(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_decides_the_encoding() {
        let p = Path::new("a.x3d");
        assert_eq!(classify(p, b"#X3D V3.0 utf8\n"), Encoding::Classic);
        assert_eq!(classify(p, b"<?xml version='1.0'?>"), Encoding::X3dXml);
        assert_eq!(classify(p, b"\xef\xbb\xbf  <X3D>"), Encoding::X3dXml);
        assert_eq!(
            classify(Path::new("b.x3db"), b"\x00\x01"),
            Encoding::X3dBinary
        );
        assert_eq!(
            classify(Path::new("k.x3dv.gz"), b"\x1f\x8b\x08"),
            Encoding::Classic
        );
        assert_eq!(
            classify(Path::new("k.x3dz"), b"\x1f\x8b\x08"),
            Encoding::X3dXml
        );
    }

    #[test]
    fn scene_names_are_case_insensitive() {
        assert!(is_scene_name(Path::new("MotionCaptureROM.WRL")));
        assert!(is_scene_name(Path::new("x/moving_box.x3dv.gz")));
        assert!(!is_scene_name(Path::new("README.txt")));
        assert!(!is_scene_name(Path::new("texture.png")));
    }
}
