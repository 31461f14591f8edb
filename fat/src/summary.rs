//! What a face model holds, for people: [`FaceModel::summary`].

use std::fmt;

use crate::{FaceModel, Fapu, FatTarget};

/// The statistics of a [`FaceModel`]: what `facekit info` prints. Its
/// `Display` is that text, a line per fact.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSummary {
    /// The model's name.
    pub name: String,
    /// Per mesh: name, vertices, triangles, parent transform, texture, solid.
    pub meshes: Vec<MeshSummary>,
    /// Per transform: name, role, pivot.
    pub transforms: Vec<String>,
    /// Feature points bound in the FDP.
    pub feature_points: usize,
    /// The FAPU, where they can be had: `Ok((fapu, given))`, `given` when
    /// they are stated rather than measured on the FDP; `Err` says why not;
    /// `None` when the model has neither FDP nor stated FAPU.
    pub fapu: Option<Result<(Fapu, bool), String>>,
    /// The number of FATs.
    pub fats: usize,
    /// The low-level FAPs (3..=68) that have a table.
    pub low_level_faps: Vec<usize>,
    /// The visemes (1..=14) that have a table.
    pub visemes: usize,
    /// The expressions (1..=6) that have a table.
    pub expressions: usize,
    /// Intervals of all mesh tables (each is one GLB morph target).
    pub mesh_table_intervals: usize,
    /// Deformations that are no FAT (kept from the source file).
    pub extra_deformations: usize,
    /// The model's metadata, in order.
    pub metadata: Vec<(String, String)>,
}

/// One mesh in a [`ModelSummary`].
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSummary {
    /// The mesh's name.
    pub name: String,
    /// Its vertex count.
    pub vertices: usize,
    /// Its triangle count.
    pub triangles: usize,
    /// The transform it hangs under, if any.
    pub parent: Option<String>,
    /// The texture file its material names, if any.
    pub texture: Option<String>,
    /// Whether it is [`crate::Mesh::solid`] (seen only from outside).
    pub solid: bool,
}

impl FaceModel {
    /// The model's statistics (meshes, transforms, FDP, FAPU, FATs).
    pub fn summary(&self) -> ModelSummary {
        let has = |t: FatTarget| self.fats.iter().any(|f| f.target == t);
        ModelSummary {
            name: self.name.clone(),
            meshes: self
                .meshes
                .iter()
                .map(|m| MeshSummary {
                    name: m.name.clone(),
                    vertices: m.positions.len(),
                    triangles: m.triangles.len(),
                    parent: m
                        .parent
                        .and_then(|p| self.transforms.get(p))
                        .map(|t| t.name.clone()),
                    texture: m.material.texture.clone(),
                    solid: m.solid,
                })
                .collect(),
            transforms: self
                .transforms
                .iter()
                .map(|t| format!("{:<16} {:?}, pivot {}", t.name, t.role, t.center))
                .collect(),
            feature_points: self.fdp.points.len(),
            fapu: if self.fdp.points.is_empty() && self.fapu_override.is_none() {
                None
            } else {
                Some(
                    self.fapu()
                        .map(|f| (f, self.fapu_override.is_some()))
                        .map_err(|e| e.to_string()),
                )
            },
            fats: self.fats.len(),
            low_level_faps: (3..=68).filter(|&f| has(FatTarget::LowLevel(f))).collect(),
            visemes: (1..=14).filter(|&v| has(FatTarget::Viseme(v))).count(),
            expressions: (1..=6).filter(|&e| has(FatTarget::Expression(e))).count(),
            mesh_table_intervals: self
                .fats
                .iter()
                .flat_map(|f| &f.meshes)
                .map(|t| t.borders.len().saturating_sub(1))
                .sum(),
            extra_deformations: self.extra_deformations.len(),
            metadata: self
                .metadata
                .iter()
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        }
    }
}

impl fmt::Display for ModelSummary {
    fn fmt(&self, w: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verts: usize = self.meshes.iter().map(|m| m.vertices).sum();
        let tris: usize = self.meshes.iter().map(|m| m.triangles).sum();
        writeln!(
            w,
            "meshes: {} ({verts} vertices, {tris} triangles)",
            self.meshes.len()
        )?;
        for m in &self.meshes {
            let tex = m
                .texture
                .as_deref()
                .map_or(String::new(), |t| format!(", texture {t}"));
            let solid = if m.solid { ", solid" } else { "" };
            writeln!(
                w,
                "  {:<16} {:>6} vertices {:>6} triangles  under {}{tex}{solid}",
                m.name,
                m.vertices,
                m.triangles,
                m.parent.as_deref().unwrap_or("-")
            )?;
        }
        writeln!(w, "transforms: {}", self.transforms.len())?;
        for t in &self.transforms {
            writeln!(w, "  {t}")?;
        }
        writeln!(w, "feature points: {} bound", self.feature_points)?;
        match &self.fapu {
            None => writeln!(w, "FAPU: none (no FDP, no FAPU)")?,
            Some(Ok((f, given))) => writeln!(
                w,
                "FAPU (model units): IRISD0 {:.4}  ES0 {:.4}  ENS0 {:.4}  MNS0 {:.4}  MW0 {:.4}{}",
                f.irisd0,
                f.es0,
                f.ens0,
                f.mns0,
                f.mw0,
                if *given {
                    " (given)"
                } else {
                    " (from the FDP)"
                }
            )?,
            Some(Err(e)) => writeln!(w, "FAPU: not available: {e}")?,
        }
        writeln!(
            w,
            "FATs: {} tables: {} of 66 low-level FAPs, {} of 14 visemes, {} of 6 expressions",
            self.fats,
            self.low_level_faps.len(),
            self.visemes,
            self.expressions
        )?;
        let missing: Vec<String> = (3..=68usize)
            .filter(|f| !self.low_level_faps.contains(f))
            .map(|f| f.to_string())
            .collect();
        if !missing.is_empty() && missing.len() < 66 {
            writeln!(w, "  no table for FAPs {}", missing.join(" "))?;
        }
        writeln!(
            w,
            "  {} mesh-table intervals (= GLB morph targets)",
            self.mesh_table_intervals
        )?;
        if self.extra_deformations > 0 {
            writeln!(w, "other deformations: {}", self.extra_deformations)?;
        }
        for (k, v) in &self.metadata {
            writeln!(w, "{k}: {v}")?;
        }
        Ok(())
    }
}
