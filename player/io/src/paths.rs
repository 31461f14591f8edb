//! What a model file may make facekit read: the files its urls name, inside
//! the model's own folder tree (and folders the user allowed), regular files
//! only, of a bounded size. A url never makes facekit fetch from a network,
//! read a device, or follow a link out of the allowed folders.

use std::fs::File;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// The largest file a url may name (a texture), unless a [`ReadPolicy`]
/// says otherwise: far above any real texture, far below what would hurt.
pub const DEFAULT_MAX_URL_BYTES: u64 = 256 << 20;

/// The folders a model's urls may reach, and how large a file they may name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReadPolicy {
    roots: Vec<PathBuf>,
    /// The largest file a url may name, in bytes.
    pub max_file_bytes: u64,
}

/// Why a url was not read. Each is said as a warning; the model loads
/// without what the url named.
#[derive(Debug, thiserror::Error)]
pub enum UrlRefusal {
    /// A network url (`http://`, `https://`, ...): facekit never fetches.
    #[error("{url}: a network url; facekit reads local files only, it never fetches")]
    Remote {
        /// The url as written.
        url: String,
    },
    /// The url leads outside the model's folder (and the allowed ones): an
    /// absolute path, a `..` that climbs out, or a link that points out.
    #[error(
        "{url}: outside the model's folder {} (use --allow-path DIR to allow a folder)",
        root.display()
    )]
    Outside {
        /// The url as written.
        url: String,
        /// The model's folder.
        root: PathBuf,
    },
    /// The url names no file that can be opened.
    #[error("{}: cannot be read", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The url names a folder, a device, a pipe or a socket.
    #[error("{}: not a regular file", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// The file is larger than the policy allows.
    #[error("{}: {size} bytes, more than the {limit} a url may name", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
}

impl ReadPolicy {
    /// Urls confined to `model_dir` (the model file's folder) and below.
    pub fn for_model(model_dir: &Path) -> ReadPolicy {
        ReadPolicy {
            roots: vec![canonical_or_absolute(model_dir)],
            max_file_bytes: DEFAULT_MAX_URL_BYTES,
        }
    }

    /// Also allows urls into `dir` and below.
    pub fn allow(mut self, dir: &Path) -> ReadPolicy {
        self.roots.push(canonical_or_absolute(dir));
        self
    }

    /// The folders allowed, the model's first.
    pub fn roots(&self) -> &[PathBuf] {
        &self.roots
    }

    /// Where `url` points, if the policy lets it be read: relative urls are
    /// taken from the model's folder; `file:` urls are paths; the path, with
    /// every link followed, must lie inside an allowed folder.
    pub fn resolve(&self, url: &str) -> Result<PathBuf, UrlRefusal> {
        let lower = url.to_ascii_lowercase();
        if let Some((scheme, _)) = lower.split_once("://")
            && scheme != "file"
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        {
            return Err(UrlRefusal::Remote {
                url: url.to_string(),
            });
        }
        let path_text = url
            .strip_prefix("file://")
            .or_else(|| url.strip_prefix("file:"))
            .unwrap_or(url);
        let root = &self.roots[0];
        let joined = root.join(path_text);
        let outside = || UrlRefusal::Outside {
            url: url.to_string(),
            root: root.clone(),
        };
        let real = match std::fs::canonicalize(&joined) {
            Ok(real) => real,
            // A url that climbs out of the folder is refused as such even
            // when it names nothing (the message then says why).
            Err(_) if Path::new(path_text).is_absolute() || climbs_out(Path::new(path_text)) => {
                return Err(outside());
            }
            Err(source) => {
                return Err(UrlRefusal::Unreadable {
                    path: joined.clone(),
                    source,
                });
            }
        };
        if !self.roots.iter().any(|r| real.starts_with(r)) {
            return Err(outside());
        }
        Ok(real)
    }

    /// Reads the file `url` names under the policy: a regular file, at most
    /// `max_file_bytes` (checked on the opened file before reading, and
    /// while reading, so a file that grows cannot exceed it either).
    pub fn read(&self, url: &str) -> Result<Vec<u8>, UrlRefusal> {
        let path = self.resolve(url)?;
        read_regular_file(&path, self.max_file_bytes)
    }
}

/// Reads `path` if it is a regular file of at most `limit` bytes.
pub fn read_regular_file(path: &Path, limit: u64) -> Result<Vec<u8>, UrlRefusal> {
    let unreadable = |source| UrlRefusal::Unreadable {
        path: path.to_owned(),
        source,
    };
    // Looked at before opening: opening a FIFO blocks until something writes
    // to it (forever, for a pipe nobody feeds), so a url or an input naming
    // one would hang the run instead of being refused.
    if !std::fs::metadata(path).map_err(unreadable)?.is_file() {
        return Err(UrlRefusal::NotAFile {
            path: path.to_owned(),
        });
    }
    let file = File::open(path).map_err(unreadable)?;
    let meta = file.metadata().map_err(unreadable)?;
    if !meta.is_file() {
        return Err(UrlRefusal::NotAFile {
            path: path.to_owned(),
        });
    }
    if meta.len() > limit {
        return Err(UrlRefusal::TooLarge {
            path: path.to_owned(),
            size: meta.len(),
            limit,
        });
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(unreadable)?;
    if bytes.len() as u64 > limit {
        return Err(UrlRefusal::TooLarge {
            path: path.to_owned(),
            size: bytes.len() as u64,
            limit,
        });
    }
    Ok(bytes)
}

/// Whether a relative path's `..`s climb above its starting folder.
fn climbs_out(path: &Path) -> bool {
    let mut depth = 0i64;
    for c in path.components() {
        match c {
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return true;
                }
            }
            Component::Normal(_) => depth += 1,
            _ => {}
        }
    }
    false
}

fn canonical_or_absolute(dir: &Path) -> PathBuf {
    std::fs::canonicalize(dir).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|c| c.join(dir))
            .unwrap_or_else(|_| dir.to_owned())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("facekit-io-paths-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("model/tex")).unwrap();
        dir
    }

    #[test]
    fn urls_stay_inside_the_model_folder() {
        let dir = scratch("inside");
        std::fs::write(dir.join("model/tex/skin.png"), b"png").unwrap();
        std::fs::write(dir.join("secret.txt"), b"secret").unwrap();
        let policy = ReadPolicy::for_model(&dir.join("model"));
        assert_eq!(policy.read("tex/skin.png").unwrap(), b"png");
        assert_eq!(policy.read("tex/../tex/skin.png").unwrap(), b"png");
        for bad in [
            "../secret.txt",
            "tex/../../secret.txt",
            "/etc/passwd",
            "file:///etc/passwd",
        ] {
            assert!(
                matches!(policy.read(bad), Err(UrlRefusal::Outside { .. })),
                "{bad}: {:?}",
                policy.read(bad)
            );
        }
        let abs = dir.join("secret.txt");
        assert!(matches!(
            policy.read(abs.to_str().unwrap()),
            Err(UrlRefusal::Outside { .. })
        ));
        // --allow-path widens it.
        let wider = ReadPolicy::for_model(&dir.join("model")).allow(&dir);
        assert_eq!(wider.read("../secret.txt").unwrap(), b"secret");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn network_urls_devices_links_out_and_large_files_are_refused() {
        let dir = scratch("refused");
        let policy = ReadPolicy::for_model(&dir.join("model"));
        for url in [
            "http://example.invalid/a.png",
            "HTTPS://x/y.jpg",
            "ftp://x/y",
        ] {
            assert!(
                matches!(policy.read(url), Err(UrlRefusal::Remote { .. })),
                "{url}"
            );
        }
        // A link inside the folder that points out of it.
        std::fs::write(dir.join("outside.png"), b"out").unwrap();
        std::os::unix::fs::symlink(dir.join("outside.png"), dir.join("model/link.png")).unwrap();
        assert!(matches!(
            policy.read("link.png"),
            Err(UrlRefusal::Outside { .. })
        ));
        // A link to a device, allowed folder or not.
        std::os::unix::fs::symlink("/dev/zero", dir.join("model/zero.png")).unwrap();
        let everything = ReadPolicy::for_model(&dir.join("model")).allow(Path::new("/"));
        assert!(matches!(
            everything.read("zero.png"),
            Err(UrlRefusal::NotAFile { .. })
        ));
        assert!(matches!(
            everything.read("tex"),
            Err(UrlRefusal::NotAFile { .. })
        ));
        // A FIFO nobody writes to is refused at once, not opened (which
        // would block for ever): the rule "only regular files".
        let fifo = dir.join("model/pipe.png");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo (coreutils) runs");
        assert!(made.success());
        let (tx, rx) = std::sync::mpsc::channel();
        let reader = everything.clone();
        std::thread::spawn(move || {
            let _ = tx.send(reader.read("pipe.png").map(|_| ()));
        });
        // A generous bound against the hang, never a timing assertion.
        let read = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .expect("reading a url naming a FIFO returns instead of blocking");
        assert!(matches!(read, Err(UrlRefusal::NotAFile { .. })), "{read:?}");
        assert!(matches!(
            crate::read_file(&fifo),
            Err(crate::Error::Read { .. })
        ));
        // Size.
        std::fs::write(dir.join("model/big.png"), vec![0u8; 1000]).unwrap();
        let small = ReadPolicy {
            max_file_bytes: 999,
            ..ReadPolicy::for_model(&dir.join("model"))
        };
        assert!(matches!(
            small.read("big.png"),
            Err(UrlRefusal::TooLarge { size: 1000, .. })
        ));
        assert!(matches!(
            policy.read("missing.png"),
            Err(UrlRefusal::Unreadable { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
