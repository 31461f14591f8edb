//! Example: convert CANDIDE-3 into a facekit face model file and print what
//! the model holds.
//!
//! ```text
//! candide3-convert [INPUT.wfm [OUTPUT.wrl]]
//! ```
//!
//! INPUT defaults to `$FACEKIT_CORPUS/faces/candide3/candide3-v3.1.6.wfm`,
//! OUTPUT to the input's name with `.wrl` in the current directory. The file
//! is written to `OUTPUT.tmp` and renamed, so a failed run leaves no
//! half-written OUTPUT.

#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fat::import::candide3;
use fat::{FaceModel, FatTarget, FeaturePointBinding};

fn main() -> Result<()> {
    let mut args = std::env::args_os().skip(1);
    let input = match args.next() {
        Some(p) => PathBuf::from(p),
        None => {
            let corpus = std::env::var_os("FACEKIT_CORPUS")
                .context("no input given and FACEKIT_CORPUS is not set")?;
            PathBuf::from(corpus).join("faces/candide3/candide3-v3.1.6.wfm")
        }
    };
    let output = match args.next() {
        Some(p) => PathBuf::from(p),
        None => {
            // Not `with_extension`: "candide3-v3.1.6" would lose its ".6".
            let mut name = input
                .file_stem()
                .context("the input has no file name")?
                .to_owned();
            name.push(".wrl");
            PathBuf::from(name)
        }
    };
    if args.next().is_some() {
        bail!("usage: candide3-convert [INPUT.wfm [OUTPUT.wrl]]");
    }
    let bytes = std::fs::read(&input).with_context(|| format!("reading {}", input.display()))?;
    let model = candide3::import(&bytes, &input.display().to_string())?;
    let text = fat::format::write(&model).context("writing the face model file")?;
    write_whole(&output, text.as_bytes())?;
    print!("{}", summary(&model));
    println!(
        "wrote      {} ({} bytes; the .wfm has {})",
        output.display(),
        text.len(),
        bytes.len()
    );
    Ok(())
}

/// Writes `bytes` to `path` through a temporary file in the same folder.
fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let result = std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .with_context(|| format!("writing {}", path.display()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn summary(m: &FaceModel) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let vertices: usize = m.meshes.iter().map(|x| x.positions.len()).sum();
    let triangles: usize = m.meshes.iter().map(|x| x.triangles.len()).sum();
    let _ = writeln!(s, "model      {}", m.name);
    let _ = writeln!(
        s,
        "meshes     {} ({vertices} vertices, {triangles} triangles)",
        m.meshes.len()
    );
    let mut kinds = BTreeMap::new();
    for t in &m.fats {
        let kind = match t.target {
            FatTarget::LowLevel(_) => "low-level FAP",
            FatTarget::Viseme(_) => "viseme",
            FatTarget::Expression(_) => "expression",
        };
        *kinds.entry(kind).or_insert(0) += 1;
    }
    let _ = writeln!(s, "FATs       {}", m.fats.len());
    for (k, n) in &kinds {
        let _ = writeln!(s, "  {k:<14} {n}");
    }
    if let Some(f) = m.fapu_override {
        let _ = writeln!(
            s,
            "FAPU0      IRISD0 {} ES0 {} ENS0 {} MNS0 {} MW0 {} (model units)",
            f.irisd0, f.es0, f.ens0, f.mns0, f.mw0
        );
    }
    let on_vertex = m
        .fdp
        .points
        .values()
        .filter(|b| matches!(b, FeaturePointBinding::Vertex { .. }))
        .count();
    let _ = writeln!(
        s,
        "FDP        {} feature points ({on_vertex} on vertices, {} at positions)",
        m.fdp.points.len(),
        m.fdp.points.len() - on_vertex
    );
    let mut extra = BTreeMap::new();
    for d in &m.extra_deformations {
        *extra.entry(d.kind.as_str()).or_insert(0) += 1;
    }
    for (k, n) in &extra {
        let _ = writeln!(s, "kept       {n} {k}s");
    }
    if let Some(c) = m.metadata.get("candide3.corrections") {
        let _ = writeln!(s, "corrections {}", c.lines().count());
        for line in c.lines() {
            let _ = writeln!(s, "  - {line}");
        }
    }
    if let Some(w) = m.metadata.get("candide3.winding") {
        let _ = writeln!(s, "winding    {w}");
    }
    if let Some(d) = m.metadata.get("candide3.deviations") {
        for line in d.lines() {
            let _ = writeln!(s, "deviation  {line}");
        }
    }
    s
}
