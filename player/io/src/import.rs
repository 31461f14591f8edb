//! Importers that read files: each reads its inputs (bounded by what the
//! user named: the files, the `.mtl` files they name from beside them, the
//! folder) and hands their bytes to the parser in `fat::import`.

use std::path::{Path, PathBuf};

use fat::FaceModel;

use crate::{Error, read_file};

/// A CANDIDE-3 `.wfm` file.
pub fn candide3(path: &Path) -> Result<FaceModel, Error> {
    let bytes = read_file(path)?;
    Ok(fat::import::candide3::import(
        &bytes,
        &path.display().to_string(),
    )?)
}

/// A plain VRML97 / X3D classic scene's meshes.
pub fn vrml(path: &Path) -> Result<FaceModel, Error> {
    let bytes = read_file(path)?;
    Ok(fat::import::vrml::import(
        &bytes,
        &path.display().to_string(),
    )?)
}

/// [`vrml`], read as the tools read scenes: leniently, with the files its
/// Inline and EXTERNPROTO urls name loaded from the model's folder tree and
/// the `allow` folders ([`crate::resolve::ConfinedResolver`]); the
/// warnings (what was read past or could not be loaded) come with the model.
pub fn vrml_allowing(path: &Path, allow: &[PathBuf]) -> Result<(FaceModel, Vec<String>), Error> {
    let bytes = read_file(path)?;
    let label = path.display().to_string();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let policy = allow
        .iter()
        .fold(crate::ReadPolicy::for_model(&dir), |p, d| p.allow(d));
    let mut doc = fat::import::vrml::parse(&bytes, &label)?;
    doc.resolve(&mut crate::resolve::ConfinedResolver::new(&label, policy));
    let warnings = doc.warnings().iter().map(|w| w.to_string()).collect();
    Ok((fat::import::vrml::import_document(&doc, &label)?, warnings))
}

/// The `.mtl` files an OBJ names with `mtllib`, read from beside it; those
/// that cannot be read are left out (the OBJ importer then says which
/// material it misses).
fn mtl_files(obj_path: &Path, bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let dir = match obj_path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    fat::import::obj::mtllib_names(bytes)
        .into_iter()
        .filter_map(|name| std::fs::read(dir.join(&name)).ok().map(|b| (name, b)))
        .collect()
}

/// OBJ meshes with their `.mtl` materials, and optionally an FDP: a visage
/// text `.fdp` (feature points bound to `<mesh>.<vertex>`) or an Xface XML
/// `.fdp` (told apart by a leading `<`), whose submeshes are the OBJ files by
/// file name. Without an FDP, exactly one OBJ.
pub fn obj(objs: &[PathBuf], fdp: Option<&Path>) -> Result<FaceModel, Error> {
    let mut files = Vec::new();
    let mut mtls: Vec<(String, Vec<u8>)> = Vec::new();
    for o in objs {
        let bytes = read_file(o)?;
        mtls.extend(mtl_files(o, &bytes));
        files.push((o.display().to_string(), bytes));
    }
    let mtl: Vec<(&str, &[u8])> = mtls
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let Some(fdp) = fdp else {
        let [(name, bytes)] = &files[..] else {
            return Err(Error::Usage(
                "without an FDP, import obj takes one OBJ file".into(),
            ));
        };
        return Ok(fat::import::obj::import(bytes, name, &mtl)?);
    };
    let fdp_name = fdp.display().to_string();
    let fdp_bytes = read_file(fdp)?;
    let xml = fdp_bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'<');
    if xml {
        // Xface names its submeshes by file name.
        let subs: Vec<(String, &[u8])> = files
            .iter()
            .zip(objs)
            .map(|((n, b), p)| {
                let base = p
                    .file_name()
                    .map_or(n.clone(), |f| f.to_string_lossy().into_owned());
                (base, b.as_slice())
            })
            .collect();
        let subs: Vec<(&str, &[u8])> = subs.iter().map(|(n, b)| (n.as_str(), *b)).collect();
        Ok(fat::import::xface_fdp::import_obj(
            &fdp_bytes, &fdp_name, &subs, &mtl,
        )?)
    } else {
        let objs: Vec<(&str, &[u8])> = files
            .iter()
            .map(|(n, b)| (n.as_str(), b.as_slice()))
            .collect();
        Ok(fat::import::visage_fdp::import_obj(
            &objs, &mtl, &fdp_bytes, &fdp_name,
        )?)
    }
}

/// A Wild Magic MorphFaces folder: its `.txt` files, in name order.
pub fn morphfaces(dir: &Path) -> Result<fat::import::morphfaces::MorphFaces, Error> {
    let read_err = |source| Error::Read {
        path: dir.to_owned(),
        source,
    };
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(read_err)? {
        let path = entry.map_err(read_err)?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "txt") {
            let bytes = read_file(&path)?;
            files.push((path.display().to_string(), bytes));
        }
    }
    files.sort();
    let refs: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    Ok(fat::import::morphfaces::import(&refs)?)
}
