//! The Xface FDP (`.fdp`, XML; Xface 1.0, ITC-irst/FBK) with its meshes.
//!
//! The file gives the FAPU0 distances directly (`<fapu ENS0= ES0= IRISD0=
//! MNS0= MW0=/>`, in model units), the mesh files and what their submeshes
//! are (`<entity>`, `<bind item="LeftEye" submesh="alice.wrl_1" pivotX= ..>`),
//! and per feature point (`<fdp affects="alice.wrl_3" index="2395" name="2.1">`)
//! the vertex it is on, a region of influence (`<indices>`) and the FAPs that
//! move the region (`<influence fap="2" type="RaisedCosInfluenceSph"
//! weight="0.3"/>`, **fap 0-based**: 2 is FAP 3 `open_jaw`).
//!
//! **FATs from the regions of influence**, as Xface deforms (its
//! `RaisedCosInfluence` and `DeformableGeometry::update`): for an influence of
//! weight `w` around the point's vertex `p`, a region vertex `i` at distance
//! `d_i` from `p` gets the weight `W_i = (cos(π d_i / max d) + 1) · w` (2w on
//! the point, 0 at the farthest vertex of the region), where the distance is
//! 3-D for `RaisedCosInfluenceSph` and along one axis for `…WaveX/Y/Z`. A FAP
//! value `v` then moves the vertex by `D_fap · v · FAPU · W_i`, with `D_fap`
//! Xface's direction of the FAP ([`XFACE_DIRECTIONS`]). So each (FAP, mesh)
//! becomes a linear [`MeshTable`] holding `Σ D_fap · 1024 · FAPU · W_i` at
//! the border 1024 (and its negation at -1024 when the FAP is bidirectional).
//! Influences on the same vertex add up. Where this departs from Xface:
//! FAPU come from the standard's table (Xface scales FAP 19 by MNS, a bug);
//! every influence counts (Xface keeps at most a few per vertex); a region
//! whose vertices all sit on the point gets `2w` (Xface divides by zero);
//! Xface's copying of inner-lip FAPs to outer-lip ones and back
//! (`FAPFile::adjustFAPs`) belongs to its FAP reader, not to the face.
//!
//! **Meshes.** The caller passes one OBJ per submesh name used in the file
//! (`("alice.wrl_3", bytes)`): the FDP's vertex indices are that mesh's
//! vertex numbers ([`super::obj::parse_obj_mesh`]). Bound items become
//! [`Transform`]s (eyes about their pivots) and the meshes hang under them.
//! The morph-target entities (expressions, visemes, modifiers) are listed in
//! the metadata key `xface.entities`; their meshes are separate files, not
//! read here. A feature point listed more than once (2.1 on the skin and on
//! the lower teeth) is bound where it is first listed; every listing's
//! influences make tables.

use std::collections::BTreeMap;
use std::f32::consts::PI;

use glam::Vec3;
use roxmltree::{Document, Node};

use super::error::{ImportError, ImportErrorKind};
use super::obj::parse_obj_mesh;
use super::text::show;
use crate::fap;
use crate::model::{
    FaceAnimationTable, FaceModel, Fapu, FatTarget, FeaturePoint, FeaturePointBinding, MeshTable,
    Transform, TransformRole,
};

/// Xface's direction of motion for each FAP (`XFACE_DIRECTIONS[n - 1]` for
/// FAP `n`), from its `DeformableGeometry::prepareFAPLookup`. It agrees with
/// the standard's directions except where Xface adds a component: the upper
/// eyelids also move forward (0, -1, 0.5), pupil dilation is (1, 1, 1) and
/// the tongue roll (0, 1, 1).
pub const XFACE_DIRECTIONS: [[f32; 3]; 68] = [
    [0.0, 0.0, 0.0],  // 1 viseme
    [0.0, 0.0, 0.0],  // 2 expression
    [0.0, -1.0, 0.0], // 3 open_jaw
    [0.0, -1.0, 0.0], // 4 lower_t_midlip
    [0.0, 1.0, 0.0],  // 5 raise_b_midlip
    [1.0, 0.0, 0.0],  // 6 stretch_l_cornerlip
    [-1.0, 0.0, 0.0], // 7 stretch_r_cornerlip
    [0.0, -1.0, 0.0], // 8 lower_t_lip_lm
    [0.0, -1.0, 0.0], // 9 lower_t_lip_rm
    [0.0, 1.0, 0.0],  // 10 raise_b_lip_lm
    [0.0, 1.0, 0.0],  // 11 raise_b_lip_rm
    [0.0, 1.0, 0.0],  // 12 raise_l_cornerlip
    [0.0, 1.0, 0.0],  // 13 raise_r_cornerlip
    [0.0, 0.0, 1.0],  // 14 thrust_jaw
    [-1.0, 0.0, 0.0], // 15 shift_jaw
    [0.0, 0.0, 1.0],  // 16 push_b_lip
    [0.0, 0.0, 1.0],  // 17 push_t_lip
    [0.0, 1.0, 0.0],  // 18 depress_chin
    [0.0, -1.0, 0.5], // 19 close_t_l_eyelid
    [0.0, -1.0, 0.5], // 20 close_t_r_eyelid
    [0.0, 1.0, 0.0],  // 21 close_b_l_eyelid
    [0.0, 1.0, 0.0],  // 22 close_b_r_eyelid
    [1.0, 0.0, 0.0],  // 23 yaw_l_eyeball
    [1.0, 0.0, 0.0],  // 24 yaw_r_eyeball
    [0.0, -1.0, 0.0], // 25 pitch_l_eyeball
    [0.0, -1.0, 0.0], // 26 pitch_r_eyeball
    [0.0, 0.0, 1.0],  // 27 thrust_l_eyeball
    [0.0, 0.0, 1.0],  // 28 thrust_r_eyeball
    [1.0, 1.0, 1.0],  // 29 dilate_l_pupil
    [1.0, 1.0, 1.0],  // 30 dilate_r_pupil
    [0.0, 1.0, 0.0],  // 31 raise_l_i_eyebrow
    [0.0, 1.0, 0.0],  // 32 raise_r_i_eyebrow
    [0.0, 1.0, 0.0],  // 33 raise_l_m_eyebrow
    [0.0, 1.0, 0.0],  // 34 raise_r_m_eyebrow
    [0.0, 1.0, 0.0],  // 35 raise_l_o_eyebrow
    [0.0, 1.0, 0.0],  // 36 raise_r_o_eyebrow
    [-1.0, 0.0, 0.0], // 37 squeeze_l_eyebrow
    [1.0, 0.0, 0.0],  // 38 squeeze_r_eyebrow
    [1.0, 0.0, 0.0],  // 39 puff_l_cheek
    [-1.0, 0.0, 0.0], // 40 puff_r_cheek
    [0.0, 1.0, 0.0],  // 41 lift_l_cheek
    [0.0, 1.0, 0.0],  // 42 lift_r_cheek
    [-1.0, 0.0, 0.0], // 43 shift_tongue_tip
    [0.0, 1.0, 0.0],  // 44 raise_tongue_tip
    [0.0, 0.0, 1.0],  // 45 thrust_tongue_tip
    [0.0, 1.0, 0.0],  // 46 raise_tongue
    [0.0, 1.0, 1.0],  // 47 tongue_roll
    [0.0, -1.0, 0.0], // 48 head_pitch
    [1.0, 0.0, 0.0],  // 49 head_yaw
    [-1.0, 0.0, 0.0], // 50 head_roll
    [0.0, -1.0, 0.0], // 51 lower_t_midlip_o
    [0.0, 1.0, 0.0],  // 52 raise_b_midlip_o
    [1.0, 0.0, 0.0],  // 53 stretch_l_cornerlip_o
    [-1.0, 0.0, 0.0], // 54 stretch_r_cornerlip_o
    [0.0, -1.0, 0.0], // 55 lower_t_lip_lm_o
    [0.0, -1.0, 0.0], // 56 lower_t_lip_rm_o
    [0.0, 1.0, 0.0],  // 57 raise_b_lip_lm_o
    [0.0, 1.0, 0.0],  // 58 raise_b_lip_rm_o
    [0.0, 1.0, 0.0],  // 59 raise_l_cornerlip_o
    [0.0, 1.0, 0.0],  // 60 raise_r_cornerlip_o
    [1.0, 0.0, 0.0],  // 61 stretch_l_nose
    [-1.0, 0.0, 0.0], // 62 stretch_r_nose
    [0.0, 1.0, 0.0],  // 63 raise_nose
    [-1.0, 0.0, 0.0], // 64 bend_nose
    [0.0, 1.0, 0.0],  // 65 raise_l_ear
    [0.0, 1.0, 0.0],  // 66 raise_r_ear
    [1.0, 0.0, 0.0],  // 67 pull_l_ear
    [-1.0, 0.0, 0.0], // 68 pull_r_ear
];

/// How an influence measures distance from its feature point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfluenceKind {
    /// `RaisedCosInfluenceSph`: 3-D distance.
    Sphere,
    /// `RaisedCosInfluenceWaveX`: |Δx|.
    WaveX,
    /// `RaisedCosInfluenceWaveY`: |Δy|.
    WaveY,
    /// `RaisedCosInfluenceWaveZ`: |Δz|.
    WaveZ,
}

impl InfluenceKind {
    fn from_name(s: &str) -> Option<Self> {
        match s {
            "RaisedCosInfluenceSph" => Some(Self::Sphere),
            "RaisedCosInfluenceWaveX" => Some(Self::WaveX),
            "RaisedCosInfluenceWaveY" => Some(Self::WaveY),
            "RaisedCosInfluenceWaveZ" => Some(Self::WaveZ),
            _ => None,
        }
    }

    fn distance(self, a: Vec3, b: Vec3) -> f32 {
        match self {
            Self::Sphere => a.distance(b),
            Self::WaveX => (a.x - b.x).abs(),
            Self::WaveY => (a.y - b.y).abs(),
            Self::WaveZ => (a.z - b.z).abs(),
        }
    }
}

/// One `<influence>`.
#[derive(Clone, Debug, PartialEq)]
pub struct XfaceInfluence {
    /// The FAP, 1-based (the file's `fap` + 1).
    pub fap: usize,
    /// How the influence falls off over the region (the `type`).
    pub kind: InfluenceKind,
    /// The influence's `weight`: `w` in the fall-off (2w on the point).
    pub weight: f32,
    /// 1-based line of the element in the file.
    pub line: usize,
}

/// One `<fdp>` element: a feature point, its vertex, its region of influence.
#[derive(Clone, Debug, PartialEq)]
pub struct XfaceItem {
    /// The feature point (`name`, e.g. `2.1`).
    pub point: FeaturePoint,
    /// The submesh (`affects`), e.g. `alice.wrl_3`.
    pub affects: String,
    /// The vertex of the submesh the point is on (`index`).
    pub index: u32,
    /// The region's vertices, ascending and unique.
    pub indices: Vec<u32>,
    /// The FAPs that move the region, in file order.
    pub influences: Vec<XfaceInfluence>,
    /// 1-based line of the element in the file.
    pub line: usize,
    /// Line and column of each index in `<indices>` (same order as `indices`).
    index_positions: Vec<(u32, usize, usize)>,
}

/// A `<bind>` of an entity: what a submesh is.
#[derive(Clone, Debug, PartialEq)]
pub struct XfaceBind {
    /// What the submesh is (`item`: `LeftEye`, `UpperTeeth`, ...).
    pub item: String,
    /// The submesh's name (`alice.wrl_1`).
    pub submesh: String,
    /// The point it turns about (`pivotX`, `pivotY`, `pivotZ`), when given.
    pub pivot: Option<Vec3>,
}

/// An `<entity>`: a mesh file for the rest face or a morph target.
#[derive(Clone, Debug, PartialEq)]
pub struct XfaceEntity {
    /// The entity's `alias` (`Rest` for the neutral face).
    pub alias: String,
    /// Its `category`, empty when absent.
    pub category: String,
    /// The `file` of each of its `<mesh>` elements.
    pub mesh_files: Vec<String>,
    /// Its `<bind>` elements.
    pub binds: Vec<XfaceBind>,
}

/// The Xface FDP file as written.
#[derive(Clone, Debug, PartialEq)]
pub struct XfaceFdp {
    /// The `version` of the `<file>` element, when present.
    pub version: Option<String>,
    /// The FAPU0 distances of `<fapu>`, in model units.
    pub fapu: Fapu,
    /// The `<translation>` of the head, when present.
    pub translation: Option<Vec3>,
    /// Axis x, y, z and angle.
    pub rotation: Option<[f32; 4]>,
    /// The `<entity>` elements: the rest face and the morph targets.
    pub entities: Vec<XfaceEntity>,
    /// The `<fdp>` elements, in file order.
    pub items: Vec<XfaceItem>,
}

struct Ctx<'a, 'input> {
    file: &'a str,
    doc: &'a Document<'input>,
}

impl Ctx<'_, '_> {
    fn at(&self, pos: usize, kind: ImportErrorKind) -> ImportError {
        let p = self.doc.text_pos_at(pos);
        ImportError::at(self.file, p.row as usize, Some(p.col as usize), kind)
    }

    fn line(&self, node: Node<'_, '_>) -> usize {
        self.doc.text_pos_at(node.range().start).row as usize
    }

    fn attr<'n>(&self, node: Node<'n, '_>, name: &str) -> Result<(&'n str, usize), ImportError> {
        match node.attribute_node(name) {
            Some(a) => Ok((a.value(), a.range_value().start)),
            None => Err(self.at(
                node.range().start,
                ImportErrorKind::Expected {
                    expected: format!("a `{name}` attribute on <{}>", node.tag_name().name()),
                    found: "none".into(),
                },
            )),
        }
    }

    fn number(&self, node: Node<'_, '_>, name: &str) -> Result<f32, ImportError> {
        let (v, pos) = self.attr(node, name)?;
        match v.trim().parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.at(
                pos,
                ImportErrorKind::Expected {
                    expected: format!("`{name}`: a finite number"),
                    found: show(v),
                },
            )),
        }
    }

    fn opt_number(&self, node: Node<'_, '_>, name: &str) -> Result<Option<f32>, ImportError> {
        if node.attribute(name).is_none() {
            Ok(None)
        } else {
            self.number(node, name).map(Some)
        }
    }

    fn whole(&self, node: Node<'_, '_>, name: &str) -> Result<u32, ImportError> {
        let (v, pos) = self.attr(node, name)?;
        v.trim().parse::<u32>().map_err(|_| {
            self.at(
                pos,
                ImportErrorKind::Expected {
                    expected: format!("`{name}`: a whole number ≥ 0"),
                    found: show(v),
                },
            )
        })
    }
}

/// Parses an Xface `.fdp` file.
pub fn parse_xface_fdp(bytes: &[u8], file: &str) -> Result<XfaceFdp, ImportError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        ImportError::at(
            file,
            line,
            None,
            ImportErrorKind::Xml(format!("not UTF-8: {e}")),
        )
    })?;
    let doc = Document::parse(text).map_err(|e| {
        let p = e.pos();
        ImportError::at(
            file,
            p.row as usize,
            Some(p.col as usize),
            ImportErrorKind::Xml(e.to_string()),
        )
    })?;
    let c = Ctx { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "xfdp" {
        return Err(c.at(
            root.range().start,
            ImportErrorKind::Expected {
                expected: "the <xfdp> root element".into(),
                found: format!("<{}>", root.tag_name().name()),
            },
        ));
    }

    let head = elements(root, "head").next().ok_or_else(|| {
        c.at(
            root.range().start,
            ImportErrorKind::Expected {
                expected: "a <head> element".into(),
                found: "none".into(),
            },
        )
    })?;
    let version = elements(head, "file")
        .next()
        .and_then(|f| f.attribute("version"))
        .map(str::to_owned);
    let fapu_node = elements(head, "fapu").next().ok_or_else(|| {
        c.at(
            head.range().start,
            ImportErrorKind::Expected {
                expected: "a <fapu> element in <head>".into(),
                found: "none".into(),
            },
        )
    })?;
    let fapu = Fapu {
        irisd0: c.number(fapu_node, "IRISD0")?,
        es0: c.number(fapu_node, "ES0")?,
        ens0: c.number(fapu_node, "ENS0")?,
        mns0: c.number(fapu_node, "MNS0")?,
        mw0: c.number(fapu_node, "MW0")?,
    };
    fapu.validate().map_err(|e| {
        c.at(
            fapu_node.range().start,
            ImportErrorKind::Inconsistent(e.to_string()),
        )
    })?;
    let translation = match elements(head, "translation").next() {
        Some(t) => Some(Vec3::new(
            c.number(t, "x")?,
            c.number(t, "y")?,
            c.number(t, "z")?,
        )),
        None => None,
    };
    let rotation = match elements(head, "rotation").next() {
        Some(r) => Some([
            c.number(r, "axis_x")?,
            c.number(r, "axis_y")?,
            c.number(r, "axis_z")?,
            c.number(r, "axis_angle")?,
        ]),
        None => None,
    };

    let mut entities = Vec::new();
    for source in elements(root, "source") {
        for e in elements(source, "entity") {
            let mut binds = Vec::new();
            for b in elements(e, "bind") {
                let pivot = match (
                    c.opt_number(b, "pivotX")?,
                    c.opt_number(b, "pivotY")?,
                    c.opt_number(b, "pivotZ")?,
                ) {
                    (Some(x), Some(y), Some(z)) => Some(Vec3::new(x, y, z)),
                    (None, None, None) => None,
                    _ => {
                        return Err(c.at(
                            b.range().start,
                            ImportErrorKind::Expected {
                                expected: "pivotX, pivotY and pivotZ together".into(),
                                found: "some of them".into(),
                            },
                        ));
                    }
                };
                binds.push(XfaceBind {
                    item: c.attr(b, "item")?.0.to_owned(),
                    submesh: c.attr(b, "submesh")?.0.to_owned(),
                    pivot,
                });
            }
            entities.push(XfaceEntity {
                alias: c.attr(e, "alias")?.0.to_owned(),
                category: e.attribute("category").unwrap_or("").to_owned(),
                mesh_files: elements(e, "mesh")
                    .filter_map(|m| m.attribute("file").map(str::to_owned))
                    .collect(),
                binds,
            });
        }
    }

    let mut items = Vec::new();
    for f in elements(root, "fdp") {
        let (name, name_pos) = c.attr(f, "name")?;
        let point: FeaturePoint = name.parse().map_err(|_| {
            c.at(
                name_pos,
                ImportErrorKind::Expected {
                    expected: "a feature point label like 2.1".into(),
                    found: show(name),
                },
            )
        })?;
        crate::feature_points::check_known(point)
            .map_err(|e| c.at(name_pos, ImportErrorKind::UnknownFeaturePoint(e)))?;
        let affects = c.attr(f, "affects")?.0.to_owned();
        let index = c.whole(f, "index")?;
        let mut index_positions = Vec::new();
        for ind in elements(f, "indices") {
            for t in ind.children().filter(|n| n.is_text()) {
                let base = t.range().start;
                let s = t.text().unwrap_or("");
                let mut off = 0;
                for tok in s.split_ascii_whitespace() {
                    let at = off + s[off..].find(tok).expect("token of this text");
                    off = at + tok.len();
                    let v = tok.parse::<u32>().map_err(|_| {
                        c.at(
                            base + at,
                            ImportErrorKind::Expected {
                                expected: "a vertex index (a whole number ≥ 0)".into(),
                                found: show(tok),
                            },
                        )
                    })?;
                    let p = doc.text_pos_at(base + at);
                    index_positions.push((v, p.row as usize, p.col as usize));
                }
            }
        }
        index_positions.sort_by_key(|x| x.0);
        index_positions.dedup_by_key(|x| x.0);
        let mut influences = Vec::new();
        for i in elements(f, "influence") {
            let (fv, fpos) = c.attr(i, "fap")?;
            let fap0: u32 = fv.trim().parse().map_err(|_| {
                c.at(
                    fpos,
                    ImportErrorKind::Expected {
                        expected: "`fap`: a 0-based FAP index".into(),
                        found: show(fv),
                    },
                )
            })?;
            if !(2..=67).contains(&fap0) {
                return Err(c.at(
                    fpos,
                    ImportErrorKind::Expected {
                        expected: "`fap`: a 0-based low-level FAP index 2..=67 (FAP 3..=68)".into(),
                        found: show(fv),
                    },
                ));
            }
            let (tv, tpos) = c.attr(i, "type")?;
            let kind = InfluenceKind::from_name(tv).ok_or_else(|| {
                c.at(
                    tpos,
                    ImportErrorKind::Expected {
                        expected:
                            "RaisedCosInfluenceSph, RaisedCosInfluenceWaveX, …WaveY or …WaveZ"
                                .into(),
                        found: show(tv),
                    },
                )
            })?;
            influences.push(XfaceInfluence {
                fap: fap0 as usize + 1,
                kind,
                weight: c.number(i, "weight")?,
                line: c.line(i),
            });
        }
        items.push(XfaceItem {
            point,
            affects,
            index,
            indices: index_positions.iter().map(|x| x.0).collect(),
            influences,
            line: c.line(f),
            index_positions,
        });
    }
    Ok(XfaceFdp {
        version,
        fapu,
        translation,
        rotation,
        entities,
        items,
    })
}

/// The child elements of `n` named `name`.
fn elements<'a, 'input: 'a>(
    n: Node<'a, 'input>,
    name: &'static str,
) -> impl Iterator<Item = Node<'a, 'input>> {
    n.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name)
}

fn role_of(item: &str) -> TransformRole {
    match item {
        "LeftEye" => TransformRole::LeftEye,
        "RightEye" => TransformRole::RightEye,
        "UpperTeeth" => TransformRole::UpperTeeth,
        "LowerTeeth" => TransformRole::LowerTeeth,
        "Tongue" => TransformRole::Tongue,
        _ => TransformRole::Other,
    }
}

/// Imports an Xface FDP with the meshes it names: `submeshes` holds
/// `(submesh name as the file writes it, OBJ bytes)`, `mtl` the `.mtl` files
/// those OBJs name. Every submesh the FDP's feature points are on must be given.
pub fn import_obj(
    fdp: &[u8],
    fdp_file: &str,
    submeshes: &[(&str, &[u8])],
    mtl: &[(&str, &[u8])],
) -> Result<FaceModel, ImportError> {
    let x = parse_xface_fdp(fdp, fdp_file)?;
    let mut model = FaceModel {
        name: super::file_stem(fdp_file),
        fapu_override: Some(x.fapu),
        ..FaceModel::default()
    };
    let mut mesh_of = BTreeMap::new();
    for (name, bytes) in submeshes {
        let (mesh, _) = parse_obj_mesh(bytes, name, mtl, name)?;
        mesh_of.insert((*name).to_owned(), model.meshes.len());
        model.meshes.push(mesh);
    }

    // What the rest face's submeshes are: transforms for the bound items.
    let rest = x.entities.iter().find(|e| e.alias == "Rest");
    for b in rest.map(|e| e.binds.as_slice()).unwrap_or_default() {
        let Some(&m) = mesh_of.get(&b.submesh) else {
            continue;
        };
        model.meshes[m].parent = Some(model.transforms.len());
        model.transforms.push(Transform {
            name: b.item.clone(),
            role: role_of(&b.item),
            center: b.pivot.unwrap_or(Vec3::ZERO),
            ..Transform::default()
        });
    }

    // displacement at FAP value 1024, per (FAP, mesh), per vertex.
    let mut tables: BTreeMap<(usize, usize), BTreeMap<u32, Vec3>> = BTreeMap::new();
    let mut skipped = 0;
    for item in &x.items {
        let &m = mesh_of.get(&item.affects).ok_or_else(|| {
            ImportError::at(
                fdp_file,
                item.line,
                None,
                ImportErrorKind::Inconsistent(format!(
                    "{} is on submesh `{}`, but no mesh was given for it",
                    item.point, item.affects
                )),
            )
        })?;
        let positions = &model.meshes[m].positions;
        let count = positions.len();
        if item.index as usize >= count {
            return Err(ImportError::at(
                fdp_file,
                item.line,
                None,
                ImportErrorKind::IndexOutOfRange {
                    what: "vertex",
                    index: i64::from(item.index),
                    count,
                },
            ));
        }
        if let Some(&(v, line, col)) = item.index_positions.iter().find(|p| p.0 as usize >= count) {
            return Err(ImportError::at(
                fdp_file,
                line,
                Some(col),
                ImportErrorKind::IndexOutOfRange {
                    what: "vertex",
                    index: i64::from(v),
                    count,
                },
            ));
        }
        model
            .fdp
            .points
            .entry(item.point)
            .or_insert(FeaturePointBinding::Vertex {
                mesh: m,
                vertex: item.index,
            });
        let pivot = positions[item.index as usize];
        for inf in &item.influences {
            if inf.weight == 0.0 || item.indices.is_empty() {
                skipped += 1;
                continue;
            }
            let info = fap::info(inf.fap).expect("2..=67 checked");
            let unit = info.unit.expect("low-level FAPs have a unit");
            let dir = Vec3::from(XFACE_DIRECTIONS[inf.fap - 1]);
            let at_1024 = dir * (1024.0 * x.fapu.unit(unit));
            let d: Vec<f32> = item
                .indices
                .iter()
                .map(|&i| inf.kind.distance(pivot, positions[i as usize]))
                .collect();
            let max = d.iter().copied().fold(0.0f32, f32::max);
            let table = tables.entry((inf.fap, m)).or_default();
            for (&i, &di) in item.indices.iter().zip(&d) {
                let shape = if max > 0.0 {
                    (PI * di / max).cos() + 1.0
                } else {
                    2.0
                };
                *table.entry(i).or_insert(Vec3::ZERO) += at_1024 * (shape * inf.weight);
            }
        }
    }
    let mut by_fap: BTreeMap<usize, Vec<MeshTable>> = BTreeMap::new();
    for ((fap_n, mesh), moved) in tables {
        let bidirectional = fap::info(fap_n).is_some_and(|i| i.is_bidirectional());
        let vertices: Vec<u32> = moved.keys().copied().collect();
        let top: Vec<Vec3> = moved.values().copied().collect();
        let (borders, displacements) = if bidirectional {
            let mut d: Vec<Vec3> = top.iter().map(|v| -*v).collect();
            d.extend(std::iter::repeat_n(Vec3::ZERO, top.len()));
            d.extend(top.iter().copied());
            (vec![-1024.0, 0.0, 1024.0], d)
        } else {
            let mut d = vec![Vec3::ZERO; top.len()];
            d.extend(top.iter().copied());
            (vec![0.0, 1024.0], d)
        };
        by_fap.entry(fap_n).or_default().push(MeshTable {
            mesh,
            borders,
            vertices,
            displacements,
        });
    }
    model.fats = by_fap
        .into_iter()
        .map(|(n, meshes)| FaceAnimationTable {
            target: FatTarget::LowLevel(n),
            meshes,
            transforms: Vec::new(),
        })
        .collect();

    let md = &mut model.metadata;
    md.insert("importer".into(), "fat::import::xface_fdp".into());
    md.insert("source".into(), fdp_file.into());
    if let Some(v) = &x.version {
        md.insert("xface.version".into(), v.clone());
    }
    let entities: Vec<String> = x
        .entities
        .iter()
        .map(|e| format!("{} ({}): {}", e.alias, e.category, e.mesh_files.join(", ")))
        .collect();
    md.insert("xface.entities".into(), entities.join("\n"));
    if let Some(t) = x.translation {
        md.insert(
            "xface.translation".into(),
            format!("{t} (the viewer's placement; not applied)"),
        );
    }
    if let Some(r) = x.rotation {
        md.insert(
            "xface.rotation".into(),
            format!(
                "axis ({}, {}, {}) angle {} (not applied)",
                r[0], r[1], r[2], r[3]
            ),
        );
    }
    if skipped > 0 {
        md.insert(
            "xface.skipped_influences".into(),
            format!("{skipped} influences of weight 0 or over an empty region"),
        );
    }
    super::mesh_fix::orient_all(&mut model);
    super::checked(model, fdp_file)
}
