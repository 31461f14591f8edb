//! The manifest: which target each file shows, when the file names do not
//! follow the naming convention.
//!
//! A TOML file with one table, `targets`, from a file (a path relative to
//! the manifest's folder) to the target it shows: either a string in the
//! naming convention's form (`"open_jaw"`, `"open_jaw@512"`) or a table with
//! `target` and an optional `value`:
//!
//! ```toml
//! [targets]
//! "mouth_half_open.obj" = "open_jaw@512"
//! "mouth_open.obj" = { target = "open_jaw", value = 1024 }
//! "smile.wrl" = "joy"
//! "ah.obj" = { target = "viseme_aa" }   # value 63, the default
//! ```
//!
//! ```
//! let m = fat_compose::manifest::parse(
//!     "[targets]\n\"a.obj\" = \"open_jaw@512\"\n\"b.obj\" = { target = \"joy\", value = 40 }\n",
//!     "face.toml",
//! )
//! .unwrap();
//! assert_eq!(m.entries.len(), 2);
//! assert_eq!(m.entries[0].file, "a.obj");
//! assert_eq!(m.entries[1].spec.value, 40.0);
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::error::ComposeError;
use crate::names::{TargetSpec, check_value, default_value, parse_spec, parse_target};

/// A parsed manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// The entries, in file-name order.
    pub entries: Vec<ManifestEntry>,
}

/// One file of a manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct ManifestEntry {
    /// The file as the manifest writes it (relative to the manifest's folder).
    pub file: String,
    /// What it shows.
    pub spec: TargetSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    targets: BTreeMap<String, RawEntry>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawEntry {
    Name(String),
    Full(FullEntry),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FullEntry {
    target: String,
    value: Option<f32>,
}

/// Parses a manifest's text; `file` names it in errors, which for an
/// entry also name the entry's file.
pub fn parse(text: &str, file: &str) -> Result<Manifest, ComposeError> {
    let raw: Raw = toml::from_str(text).map_err(|e| ComposeError::Manifest {
        file: file.to_string(),
        message: e.to_string().trim_end().replace('\n', " "),
    })?;
    let mut entries = Vec::with_capacity(raw.targets.len());
    for (target_file, entry) in raw.targets {
        let at = format!("{file}: entry \"{target_file}\"");
        let spec = match entry {
            RawEntry::Name(name) => parse_spec(&name, &at)?,
            RawEntry::Full(FullEntry { target, value }) => {
                let target = parse_target(&target, &at)?;
                let value = value.unwrap_or_else(|| default_value(target));
                check_value(target, value, &at)?;
                TargetSpec { target, value }
            }
        };
        entries.push(ManifestEntry {
            file: target_file,
            spec,
        });
    }
    Ok(Manifest { entries })
}

impl Manifest {
    /// The entry for `file` (compared as written).
    pub fn get(&self, file: &str) -> Option<&ManifestEntry> {
        self.entries.iter().find(|e| e.file == file)
    }
}
