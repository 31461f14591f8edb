//! The files a model's EXTERNPROTO and Inline urls name, read under the same rule as its
//! textures ([`ReadPolicy`]): from the model's folder tree (and `--allow-path` folders) only,
//! relative to the file that names them, no network, no absolute path or `..` or link out of
//! the folders, regular files of bounded size. `vrml-parser` does no I/O itself: it asks this
//! resolver ([`vrml_parser::Document::resolve`]), and bounds the depth, the total size and
//! cycles itself; a url refused here is a warning and its node is left out of the scene.
//!
//! ```no_run
//! use facekit_io::{ReadPolicy, resolve::ConfinedResolver};
//! let bytes = std::fs::read("world/main.wrl")?;
//! let mut doc = vrml_parser::parse_bytes(&bytes, "world/main.wrl", &vrml_parser::Limits::lenient())?;
//! let mut resolver = ConfinedResolver::new("world/main.wrl", ReadPolicy::for_model("world".as_ref()));
//! doc.resolve(&mut resolver);
//! for w in doc.warnings() {
//!     eprintln!("{w}");
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};

use vrml_parser::{Resolved, Resolver};

use crate::ReadPolicy;

/// A [`vrml_parser::Resolver`] confined by a [`ReadPolicy`].
#[derive(Clone, Debug)]
pub struct ConfinedResolver {
    /// The name the top-level document was parsed with (its urls are relative to the
    /// policy's first folder, the model's).
    top: String,
    policy: ReadPolicy,
}

impl ConfinedResolver {
    /// Urls of the document parsed as `top` (its [`vrml_parser::Document::file`]) read under
    /// `policy` (usually [`ReadPolicy::for_model`] of its folder, widened by `--allow-path`).
    pub fn new(top: &str, policy: ReadPolicy) -> ConfinedResolver {
        ConfinedResolver {
            top: top.to_string(),
            policy,
        }
    }

    /// The policy for urls written in `from`: relative to its folder, confined to the same
    /// folders as the model's own urls.
    fn policy_for(&self, from: &str) -> ReadPolicy {
        if from == self.top {
            return self.policy.clone();
        }
        // `from` is a name this resolver gave: a canonical path inside an allowed folder.
        let dir = Path::new(from).parent().unwrap_or(Path::new("/"));
        let mut p = self
            .policy
            .roots()
            .iter()
            .fold(ReadPolicy::for_model(dir), |p, r| p.allow(r));
        p.max_file_bytes = self.policy.max_file_bytes;
        p
    }
}

impl Resolver for ConfinedResolver {
    fn read(&mut self, from: &str, url: &str) -> Result<Resolved, String> {
        let policy = self.policy_for(from);
        // Outside the model's first folder only when `from` itself was (an allowed folder).
        let inside = |path: &PathBuf| policy.roots().iter().any(|r| path.starts_with(r));
        let path = policy.resolve(url).map_err(|e| e.to_string())?;
        if !inside(&path) {
            return Err(format!("{url}: outside the allowed folders"));
        }
        let bytes =
            crate::read_regular_file(&path, policy.max_file_bytes).map_err(|e| e.to_string())?;
        Ok(Resolved {
            name: path.display().to_string(),
            bytes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }

    #[test]
    fn inlines_and_externprotos_stay_inside_the_model_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let world = tmp.path().join("world");
        write(
            tmp.path(),
            "secret.wrl",
            "#VRML V2.0 utf8\nShape { geometry Sphere { } }\n",
        );
        write(
            &world,
            "parts/box.wrl",
            "#VRML V2.0 utf8\nShape { geometry Box { } } Inline { url \"../../secret.wrl\" }\n",
        );
        write(
            &world,
            "protos.wrl",
            "#VRML V2.0 utf8\nPROTO Cone2 [ ] { Shape { geometry Cone { } } }\n",
        );
        #[cfg(unix)]
        std::os::unix::fs::symlink(tmp.path().join("secret.wrl"), world.join("link.wrl")).unwrap();
        let main = "#VRML V2.0 utf8\n\
            EXTERNPROTO Cone2 [ ] \"protos.wrl\"\n\
            Inline { url \"parts/box.wrl\" }\n\
            Inline { url \"../secret.wrl\" }\n\
            Inline { url \"/etc/passwd\" }\n\
            Inline { url \"http://example.com/x.wrl\" }\n\
            Inline { url \"link.wrl\" }\n\
            Inline { url \"missing.wrl\" }\n\
            Cone2 { }\n";
        write(&world, "main.wrl", main);
        let label = world.join("main.wrl").display().to_string();
        let mut doc =
            vrml_parser::parse_string(main.to_string(), &label, &vrml_parser::Limits::lenient())
                .unwrap();
        let mut r = ConfinedResolver::new(&label, ReadPolicy::for_model(&world));
        doc.resolve(&mut r);
        let w: Vec<String> = doc.warnings().iter().map(|w| w.to_string()).collect();
        // ../../secret.wrl from parts/, ../secret.wrl, /etc/passwd, http, the link, missing.
        assert_eq!(w.len(), 6, "{w:#?}");
        assert!(w.iter().any(|m| m.contains("a network url")), "{w:#?}");
        assert_eq!(
            w.iter()
                .filter(|m| m.contains("outside the model's folder"))
                .count(),
            if cfg!(unix) { 4 } else { 3 },
            "{w:#?}"
        );
        let scene = doc.scene().unwrap();
        let types: Vec<&str> = scene.nodes.iter().map(|n| n.type_name.as_str()).collect();
        assert!(
            types.contains(&"Box") && types.contains(&"Cone"),
            "{types:?}"
        );
        assert!(!types.contains(&"Sphere"), "{types:?}");
        // Only the one Inline that loaded stays.
        assert_eq!(types.iter().filter(|t| **t == "Inline").count(), 1);
    }
}
