//! CANDIDE-3 (J. Ahlberg, "CANDIDE-3 – an updated parameterised face",
//! Linköping University, report LiTH-ISY-R-2326, 2001) from its `.wfm` file.
//!
//! [`parse_wfm`] reads the file format of the report's Appendix D into a
//! [`Wfm`] that mirrors the file; [`import`] turns it into a [`FaceModel`]:
//!
//! - **Mesh**: the 113 vertices and the triangles. CANDIDE's triangles run
//!   clockwise seen from the front, but v3.1.6 has 24 of them (71-76, 79,
//!   80, 83, 84, 88-92, 95-98, 122-125, 143, on the cheeks, the mouth
//!   corners and round the eyes) the other way round: 29 shared edges are
//!   traversed the same way by both their triangles, vertex normals cancel
//!   there and the cheeks render dark. [`mesh_fix::orient`] makes the
//!   winding agree across shared edges and then turns the mask to face +z,
//!   the model's counter-clockwise order (the Hunger720 variant has those 24
//!   triangles already wound like their neighbours, and both files import
//!   to the same triangles). What was flipped is recorded in the metadata key
//!   `candide3.winding`, and a file's wrongly wound triangles also among the
//!   corrections. Texture coordinates are given in image
//!   rows (v = 0 at the top); they are stored with v = 0 at the bottom, as
//!   VRML and the face model file have it.
//! - **FATs**: every animation unit headed `# FAP n name` becomes a
//!   [`FatTarget::LowLevel`] table. The report (§6.2) fixes the meaning of a
//!   unit's vectors: with FAP 53 at 256, vertex 31 moves 256/1024 MW0 along
//!   the unit's vector. So a FAP value `v` moves a vertex by `v × FAPU × d`
//!   (FAPU = FAPU0 / 1024, `d` the file's vector), and the table holds `d ×
//!   FAPU0` at the border 1024 (and `−d × FAPU0` at −1024 for bidirectional
//!   FAPs), exact at the borders and linear in between.
//! - **FAPU**: from the report's Table 2, computed on the neutral vertices and
//!   stored in [`FaceModel::fapu_override`], because CANDIDE calibrates its
//!   units on Table 2 (its IRISD is the height of the iris box, 73.y − 74.y,
//!   not the eyelid distance 3.1.y − 3.3.y that the FDP would give).
//! - **FDP**: the report's Appendix B, with the corrections in
//!   [`FDP_CORRECTIONS`]. The pupils 3.5 and 3.6 and the hair line 11.1 have
//!   no vertex of their own and are bound to positions (means of vertices).
//! - **Action units and shape units** are kept as
//!   [`Deformation`]s of kind [`ACTION_UNIT`] and [`SHAPE_UNIT`], at unit weight.
//!
//! Where CANDIDE's file disagrees with the standard, the importer either
//! corrects a label ([`FAPU_TAG_CORRECTIONS`], misspelt names) or keeps the
//! data and names the difference ([`KNOWN_DEVIATIONS`]). Every correction
//! applied is listed in the model's metadata key `candide3.corrections`.
//!
//! Two dialects of the file are read. The report's Appendix D form (the
//! original v3.1.6 from Linköping) gives a count before the parameter and
//! texture lists. A second form, found in the Hunger720/Candide3 repository,
//! has no header and no count there: one value per unit in the parameter
//! lists and one `u v` line per vertex for the texture, with no texture file
//! name and no global motion. It carries action and shape units but no FAP
//! units, so it imports with a mesh, an FDP, FAPU and deformations but no FATs.

use std::collections::{BTreeMap, BTreeSet};

use glam::{Vec2, Vec3};

use super::error::{ImportError, ImportErrorKind};
use super::mesh_fix::{self, Facing};
use super::text::{
    Token, decode_latin1_or_utf8, numbered_lines, parse_f32, parse_u32, show, tokens,
};
use crate::fap::{self, FapuKind};
use crate::model::{
    Deformation, FaceAnimationTable, FaceModel, Fapu, FatTarget, Fdp, FeaturePoint,
    FeaturePointBinding, Material, Mesh, MeshTable,
};

/// [`Deformation::kind`] of CANDIDE's action unit vectors (AUV0 ...).
pub const ACTION_UNIT: &str = "action unit";
/// [`Deformation::kind`] of CANDIDE's shape units.
pub const SHAPE_UNIT: &str = "shape unit";

/// The number of vertices of CANDIDE-3, whose numbering the report's tables use.
pub const VERTEX_COUNT: usize = 113;

/// The vertices of the left iris box (67, 68, 71, 72): their mean is the
/// left pupil, FP 3.5 (report Appendix B). The report's §6.2 text says
/// "68, 69, 71, and 72", but 69 belongs to the right iris.
pub const LEFT_PUPIL_VERTICES: [u32; 4] = [67, 68, 71, 72];
/// The vertices of the right iris box: their mean is FP 3.6.
pub const RIGHT_PUPIL_VERTICES: [u32; 4] = [69, 70, 73, 74];
/// The two vertices CANDIDE gives for FP 11.1, the middle of the hair line;
/// they lie either side of the midline, so 11.1 is bound to their mean.
pub const HAIRLINE_VERTICES: [u32; 2] = [1, 34];

/// The eyeball radius in units of IRISD0, used to turn the eyeball rotations
/// (FAPs 23-26, in AU) into the iris translations CANDIDE implements them
/// with: a small rotation θ moves the front of the eye by r·θ. A human
/// eyeball's radius (about 12 mm) is about its visible iris diameter (about
/// 11.7 mm), and CANDIDE's IRISD0 is the height of its iris box.
pub const EYEBALL_RADIUS_IN_IRISD0: f32 = 1.0;

/// The feature points the report's Appendix B binds to a vertex, as used
/// (after [`FDP_CORRECTIONS`]). 3.5, 3.6 and 11.1 are bound to positions (see
/// the constants above); 6.x (tongue), 7.1, 9.8-9.11 (teeth), 10.1-10.6
/// (ears), 11.5 and 11.6 have no counterpart on CANDIDE.
pub const FEATURE_POINT_VERTICES: [(FeaturePoint, u32); 64] = {
    const fn p(g: u8, i: u8, v: u32) -> (FeaturePoint, u32) {
        (FeaturePoint::new(g, i), v)
    }
    [
        p(2, 1, 10),
        p(2, 2, 87),
        p(2, 3, 40),
        p(2, 4, 88),
        p(2, 5, 89),
        p(2, 6, 81),
        p(2, 7, 82),
        p(2, 8, 83),
        p(2, 9, 84),
        p(2, 10, 9),
        p(2, 11, 32),
        p(2, 12, 65),
        p(2, 13, 30),
        p(2, 14, 63),
        p(3, 1, 21),
        p(3, 2, 54),
        p(3, 3, 22),
        p(3, 4, 55),
        p(3, 7, 20),
        p(3, 8, 56),
        p(3, 9, 24),
        p(3, 10, 57),
        p(3, 11, 23),
        p(3, 12, 53),
        p(3, 13, 19),
        p(3, 14, 52),
        p(4, 1, 17),
        p(4, 2, 50),
        p(4, 3, 16),
        p(4, 4, 49),
        p(4, 5, 15),
        p(4, 6, 48),
        p(5, 1, 90),
        p(5, 2, 91),
        p(5, 3, 27),
        p(5, 4, 60),
        p(8, 1, 7),
        p(8, 2, 8),
        p(8, 3, 31),
        p(8, 4, 64),
        p(8, 5, 79),
        p(8, 6, 80),
        p(8, 7, 85),
        p(8, 8, 86),
        p(8, 9, 66),
        p(8, 10, 33),
        p(9, 1, 26),
        p(9, 2, 59),
        p(9, 3, 5),
        p(9, 4, 112),
        p(9, 5, 111),
        p(9, 6, 78),
        p(9, 7, 77),
        p(9, 12, 94),
        p(9, 13, 92),
        p(9, 14, 93),
        p(9, 15, 6),
        // Corrected: the report has 10.7 -> 61 and 10.8 -> 28 (see FDP_CORRECTIONS).
        p(10, 7, 28),
        p(10, 8, 61),
        p(10, 9, 29),
        p(10, 10, 62),
        p(11, 2, 46),
        p(11, 3, 13),
        p(11, 4, 0),
    ]
};

/// Where the importer departs from the report's labels, and why.
pub const FDP_CORRECTIONS: [&str; 4] = [
    "10.7/10.8: the report binds 10.7 (the standard's lower contact point of the LEFT ear lobe) to vertex 61 \
     (x < 0, the face's right) and 10.8 to vertex 28 (x > 0); swapped to 10.7 -> 28 and 10.8 -> 61, as the \
     standard's figure and visage's candide3.fdp have it",
    "2.6-2.9 and 8.5-8.8: the report's descriptions name the wrong neighbour (e.g. 2.6 'between 2.2 and 2.5'), \
     but its vertex numbers put 2.6, 2.8, 8.5, 8.7 on the face's left (+x) as the standard does; the vertex \
     numbers are kept",
    "3.5: the report's §6.2 defines lpupil as the mean of vertices 68, 69, 71, 72, but 69 is a right-iris \
     vertex; Appendix B's 67/68/71/72 is used",
    "ES: the report's Table 2 writes rpupil.x - lpupil.x, which is negative in CANDIDE's own coordinates \
     (the left eye is at +x); the standard's 3.5.x - 3.6.x = lpupil.x - rpupil.x is used",
];

/// FAPU tags in the `.wfm` that disagree with the standard: the FAT uses the
/// standard's unit, because FAP values arrive in it.
pub const FAPU_TAG_CORRECTIONS: [(u8, FapuKind, FapuKind); 1] = [
    // FAP 15 shift_jaw is tagged `# MNS`; the standard (and Xface) measure it in MW.
    (15, FapuKind::MNS, FapuKind::MW),
];

/// Where CANDIDE-3's own displacement data disagree with the standard and the
/// importer keeps CANDIDE's data: (FAP, what differs).
pub const KNOWN_DEVIATIONS: [(usize, &str); 1] = [(
    18,
    "depress_chin: CANDIDE-3 moves the chin boss 2.10 (vertex 9) down for positive values; the standard's \
     positive direction is up (\"upward and compressing movement of the chin\")",
)];

/// The `.wfm` file as written: the raw layer under [`import`].
#[derive(Clone, Debug, PartialEq)]
pub struct Wfm {
    /// Which form of the file this is.
    pub dialect: WfmDialect,
    /// Comment lines before the vertex list (name, history, author), without `#`.
    pub header: Vec<String>,
    /// Vertex positions as in the file (CANDIDE's axes and units).
    pub vertices: Vec<Vec3>,
    /// Triangles as in the file.
    pub faces: Vec<[u32; 3]>,
    /// The animation units (CANDIDE's action units and FAPs), in file order.
    pub animation_units: Vec<WfmUnit>,
    /// The shape units (static deformations that fit the model to a face),
    /// in file order.
    pub shape_units: Vec<WfmUnit>,
    /// (unit index, value) pairs.
    pub animation_parameters: Vec<(u32, f32)>,
    /// (unit index, value) pairs.
    pub shape_parameters: Vec<(u32, f32)>,
    /// (vertex, u, v) with v measured from the top, as in the file.
    pub tex_coords: Vec<(u32, Vec2)>,
    /// The texture image's file name, when the file names one.
    pub texture_file: Option<String>,
    /// Rotation, scale and translation, when the file has them.
    pub global_motion: Option<[Vec3; 3]>,
}

/// The two forms of `.wfm` the parser reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WfmDialect {
    /// The report's Appendix D: counts before every list.
    AppendixD,
    /// No counts before the parameter and texture lists (one value per unit,
    /// one `u v` per vertex).
    Implicit,
}

/// One animation or shape unit.
#[derive(Clone, Debug, PartialEq)]
pub struct WfmUnit {
    /// Line of the unit's vertex count.
    pub line: usize,
    /// The comments right before the unit (its name, and for FAPs the FAPU), without `#`.
    pub comments: Vec<(usize, String)>,
    /// (vertex, displacement, line).
    pub entries: Vec<(u32, Vec3, usize)>,
}

impl WfmUnit {
    /// The unit's name: its first comment, whitespace collapsed.
    pub fn name(&self) -> Option<String> {
        self.comments
            .first()
            .map(|(_, c)| c.split_whitespace().collect::<Vec<_>>().join(" "))
    }

    /// `(FAP number, name as written, line)` when the unit is headed `# FAP n name`.
    pub fn fap(&self) -> Option<(u32, String, usize)> {
        let (line, c) = self.comments.first()?;
        let rest = c.trim().strip_prefix("FAP")?.trim_start();
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        let n = digits.parse().ok()?;
        Some((n, rest[digits.len()..].trim().to_owned(), *line))
    }

    /// The FAPU tag (`# MNS` ...) and its line, if the unit has one.
    pub fn fapu_tag(&self) -> Option<(FapuKind, usize)> {
        self.comments
            .iter()
            .skip(1)
            .find_map(|(l, c)| FapuKind::from_name(c).map(|k| (k, *l)))
    }
}

const SECTIONS: [&str; 9] = [
    "VERTEX LIST",
    "FACE LIST",
    "ANIMATION UNITS LIST",
    "SHAPE UNITS LIST",
    "ANIMATION PARAMETERS",
    "SHAPE PARAMETERS",
    "TEXTURE",
    "GLOBAL MOTION",
    "END OF FILE",
];

fn section_of(comment: &str) -> Option<&'static str> {
    let c = comment.trim();
    SECTIONS.into_iter().find(|s| {
        c.strip_prefix(s)
            .is_some_and(|rest| rest.is_empty() || rest.starts_with(':'))
    })
}

enum Item<'a> {
    Comment {
        line: usize,
        text: &'a str,
    },
    Data {
        line: usize,
        tokens: Vec<Token<'a>>,
        raw: &'a str,
    },
}

struct Cursor<'a> {
    file: &'a str,
    items: Vec<Item<'a>>,
    /// `data_after[i]`: the data lines in `items[i..]`, counted once here so
    /// that checking a declared count costs O(1), not a scan of the rest of
    /// the file (a scan per unit made 200,000 empty units quadratic).
    data_after: Vec<usize>,
    pos: usize,
    last_line: usize,
    /// Whether the file names its sections (then a missing header is an error).
    headed: bool,
}

struct DataLine<'a> {
    line: usize,
    tokens: Vec<Token<'a>>,
    raw: &'a str,
}

impl<'a> Cursor<'a> {
    fn new(file: &'a str, text: &'a str) -> Self {
        let mut items = Vec::new();
        let mut last_line = 0;
        for (line, raw) in numbered_lines(text) {
            last_line = line;
            let trimmed = raw.trim();
            if trimmed.is_empty() {
                continue;
            }
            if let Some(c) = trimmed.strip_prefix('#') {
                items.push(Item::Comment {
                    line,
                    text: c.trim(),
                });
            } else {
                items.push(Item::Data {
                    line,
                    tokens: tokens(raw),
                    raw: trimmed,
                });
            }
        }
        let mut data_after = vec![0; items.len() + 1];
        for (i, item) in items.iter().enumerate().rev() {
            data_after[i] = data_after[i + 1] + usize::from(matches!(item, Item::Data { .. }));
        }
        Cursor {
            file,
            items,
            data_after,
            pos: 0,
            last_line,
            headed: false,
        }
    }

    fn err(&self, line: usize, column: Option<usize>, kind: ImportErrorKind) -> ImportError {
        ImportError::at(self.file, line, column, kind)
    }

    fn eof(&self, expected: impl Into<String>) -> ImportError {
        self.err(
            self.last_line.max(1),
            None,
            ImportErrorKind::UnexpectedEof {
                expected: expected.into(),
            },
        )
    }

    /// Data lines left, a bound for declared counts (so a huge count cannot
    /// make us reserve memory for lines that are not there).
    fn data_left(&self) -> usize {
        self.data_after[self.pos.min(self.items.len())]
    }

    /// Consumes comments up to the next data line.
    fn comments(&mut self) -> Vec<(usize, String)> {
        let mut out = Vec::new();
        while let Some(Item::Comment { line, text }) = self.items.get(self.pos) {
            out.push((*line, (*text).to_owned()));
            self.pos += 1;
        }
        out
    }

    fn peek_is_data(&self) -> bool {
        matches!(self.items.get(self.pos), Some(Item::Data { .. }))
    }

    fn next_data(&mut self) -> Option<DataLine<'a>> {
        match self.items.get_mut(self.pos) {
            Some(Item::Data { line, tokens, raw }) => {
                let d = DataLine {
                    line: *line,
                    tokens: std::mem::take(tokens),
                    raw,
                };
                self.pos += 1;
                Some(d)
            }
            _ => None,
        }
    }

    /// Reads one data line inside a list, skipping ordinary comments; a
    /// section header there means the list's count was too large.
    fn list_line(
        &mut self,
        list: &str,
        declared: usize,
        read: usize,
        what: &str,
    ) -> Result<DataLine<'a>, ImportError> {
        for (line, c) in self.comments() {
            if let Some(s) = section_of(&c) {
                return Err(self.err(
                    line,
                    None,
                    ImportErrorKind::Structure(format!(
                        "the {list} declares {declared} {what}, but the {s} section begins after {read}"
                    )),
                ));
            }
        }
        self.next_data().ok_or_else(|| {
            self.eof(format!(
                "{} more {what} of the {list} ({declared} declared)",
                declared - read
            ))
        })
    }

    /// Starts `section`: consumes the comments before its first data line,
    /// checks that no other section's header is among them (and that the
    /// header is there, when the file names its sections), and returns the
    /// comments that are not the header. `None` at the end of the file.
    fn begin(&mut self, section: &str) -> Result<Option<Vec<(usize, String)>>, ImportError> {
        let comments = self.comments();
        let mut found = false;
        let mut rest = Vec::new();
        for (line, c) in comments {
            match section_of(&c) {
                Some(s) if s == section => found = true,
                Some(s) if s == "END OF FILE" && !self.peek_is_data() => {}
                Some(_) => {
                    return Err(self.err(
                        line,
                        None,
                        ImportErrorKind::Expected {
                            expected: format!("the {section} section"),
                            found: show(&c),
                        },
                    ));
                }
                None => rest.push((line, c)),
            }
        }
        if !self.peek_is_data() {
            return Ok(None);
        }
        if self.headed && !found {
            let line = match &self.items[self.pos] {
                Item::Data { line, .. } | Item::Comment { line, .. } => *line,
            };
            return Err(self.err(
                line,
                None,
                ImportErrorKind::Structure(format!(
                    "expected the `# {section}:` header here (the previous list may hold more entries than its \
                     count says)"
                )),
            ));
        }
        Ok(Some(rest))
    }

    fn count(&mut self, what: &str) -> Result<(usize, usize), ImportError> {
        let d = self
            .next_data()
            .ok_or_else(|| self.eof(format!("the number of {what}")))?;
        let tok = single(self.file, &d, &format!("the number of {what}"))?;
        let n = parse_u32(self.file, d.line, tok, &format!("the number of {what}"))? as usize;
        let left = self.data_left();
        if n > left {
            return Err(self.err(
                d.line,
                Some(tok.column),
                ImportErrorKind::Structure(format!(
                    "{n} {what} declared, but only {left} data lines follow"
                )),
            ));
        }
        Ok((n, d.line))
    }
}

fn single<'t>(file: &str, d: &DataLine<'t>, what: &str) -> Result<Token<'t>, ImportError> {
    exactly(file, d, 1, what).map(|t| t[0])
}

fn exactly<'t, 'd>(
    file: &str,
    d: &'d DataLine<'t>,
    n: usize,
    what: &str,
) -> Result<&'d [Token<'t>], ImportError> {
    if d.tokens.len() == n {
        return Ok(&d.tokens);
    }
    let column = d.tokens.get(n).or(d.tokens.last()).map(|t| t.column);
    Err(ImportError::at(
        file,
        d.line,
        column,
        ImportErrorKind::Expected {
            expected: format!("{what}: {n} value{}", if n == 1 { "" } else { "s" }),
            found: format!("{} on the line {}", d.tokens.len(), show(d.raw)),
        },
    ))
}

fn vec3(file: &str, line: usize, t: &[Token<'_>], what: &str) -> Result<Vec3, ImportError> {
    Ok(Vec3::new(
        parse_f32(file, line, t[0], &format!("{what} x"))?,
        parse_f32(file, line, t[1], &format!("{what} y"))?,
        parse_f32(file, line, t[2], &format!("{what} z"))?,
    ))
}

fn vertex_index(file: &str, line: usize, tok: Token<'_>, count: usize) -> Result<u32, ImportError> {
    let v = parse_u32(file, line, tok, "a vertex number")?;
    if v as usize >= count {
        return Err(ImportError::at(
            file,
            line,
            Some(tok.column),
            ImportErrorKind::IndexOutOfRange {
                what: "vertex",
                index: i64::from(v),
                count,
            },
        ));
    }
    Ok(v)
}

/// Parses a `.wfm` file (UTF-8 or ISO-8859-1) into its parts.
pub fn parse_wfm(bytes: &[u8], file: &str) -> Result<Wfm, ImportError> {
    let text = decode_latin1_or_utf8(bytes);
    let mut c = Cursor::new(file, &text);

    // Header comments, then the vertex list.
    let mut header = Vec::new();
    let mut found_vertex_header = false;
    for (line, comment) in c.comments() {
        match section_of(&comment) {
            Some("VERTEX LIST") => found_vertex_header = true,
            Some(_) => {
                return Err(c.err(
                    line,
                    None,
                    ImportErrorKind::Expected {
                        expected: "the VERTEX LIST section".into(),
                        found: show(&comment),
                    },
                ));
            }
            None if !found_vertex_header => header.push(comment),
            None => {}
        }
    }
    c.headed = found_vertex_header;
    let (nv, _) = c.count("vertices")?;
    let mut vertices = Vec::with_capacity(nv);
    for i in 0..nv {
        let d = c.list_line("VERTEX LIST", nv, i, "vertices")?;
        let t = exactly(file, &d, 3, "a vertex: x y z")?;
        vertices.push(vec3(file, d.line, t, "vertex")?);
    }

    c.begin("FACE LIST")?
        .ok_or_else(|| c.eof("the FACE LIST"))?;
    let (nf, _) = c.count("faces")?;
    let mut faces = Vec::with_capacity(nf);
    for i in 0..nf {
        let d = c.list_line("FACE LIST", nf, i, "faces")?;
        let t = exactly(file, &d, 3, "a triangle: three vertex numbers")?;
        faces.push([
            vertex_index(file, d.line, t[0], nv)?,
            vertex_index(file, d.line, t[1], nv)?,
            vertex_index(file, d.line, t[2], nv)?,
        ]);
    }

    let mut wfm = Wfm {
        dialect: WfmDialect::AppendixD,
        header,
        vertices,
        faces,
        animation_units: Vec::new(),
        shape_units: Vec::new(),
        animation_parameters: Vec::new(),
        shape_parameters: Vec::new(),
        tex_coords: Vec::new(),
        texture_file: None,
        global_motion: None,
    };

    // Files of CANDIDE-1's era end after the faces or the animation units.
    if c.begin("ANIMATION UNITS LIST")?.is_none() {
        return finish(c, wfm);
    }
    wfm.animation_units = units(&mut c, "ANIMATION UNITS LIST", "animation units", nv)?;
    if c.begin("SHAPE UNITS LIST")?.is_none() {
        return finish(c, wfm);
    }
    wfm.shape_units = units(&mut c, "SHAPE UNITS LIST", "shape units", nv)?;

    if c.begin("ANIMATION PARAMETERS")?.is_none() {
        return finish(c, wfm);
    }
    let (ap, implicit_ap) = parameters(&mut c, "ANIMATION PARAMETERS", wfm.animation_units.len())?;
    wfm.animation_parameters = ap;
    if c.begin("SHAPE PARAMETERS")?.is_none() {
        return finish(c, wfm);
    }
    let (sp, implicit_sp) = parameters(&mut c, "SHAPE PARAMETERS", wfm.shape_units.len())?;
    wfm.shape_parameters = sp;
    if implicit_ap || implicit_sp {
        wfm.dialect = WfmDialect::Implicit;
    }

    if c.begin("TEXTURE")?.is_none() {
        return finish(c, wfm);
    }
    let first = c.next_data().expect("begin() saw a data line");
    if first.tokens.len() == 2 {
        // Implicit form: one `u v` per vertex, in vertex order, no file name.
        wfm.dialect = WfmDialect::Implicit;
        let mut d = first;
        for i in 0..nv {
            if i > 0 {
                d = c.list_line("TEXTURE", nv, i, "texture coordinates (one per vertex)")?;
            }
            let t = exactly(file, &d, 2, "a texture coordinate: u v")?;
            wfm.tex_coords.push((
                i as u32,
                Vec2::new(
                    parse_f32(file, d.line, t[0], "u")?,
                    parse_f32(file, d.line, t[1], "v")?,
                ),
            ));
        }
    } else {
        let tok = single(file, &first, "the number of texture coordinates")?;
        let n = parse_u32(file, first.line, tok, "the number of texture coordinates")? as usize;
        if n > c.data_left() {
            return Err(c.err(
                first.line,
                Some(tok.column),
                ImportErrorKind::Structure(format!(
                    "{n} texture coordinates declared, but only {} data lines follow",
                    c.data_left()
                )),
            ));
        }
        for i in 0..n {
            let d = c.list_line("TEXTURE", n, i, "texture coordinates")?;
            let t = exactly(file, &d, 3, "a texture coordinate: vertex u v")?;
            let v = vertex_index(file, d.line, t[0], nv)?;
            wfm.tex_coords.push((
                v,
                Vec2::new(
                    parse_f32(file, d.line, t[1], "u")?,
                    parse_f32(file, d.line, t[2], "v")?,
                ),
            ));
        }
        if n > 0 {
            let d = c.list_line("TEXTURE", n + 1, n, "lines (the texture file name)")?;
            wfm.texture_file = Some(d.raw.to_owned());
        }
    }

    if c.begin("GLOBAL MOTION")?.is_none() {
        return finish(c, wfm);
    }
    let mut gm = [Vec3::ZERO; 3];
    for (i, what) in ["rotation", "scale", "translation"].into_iter().enumerate() {
        let d = c.list_line("GLOBAL MOTION", 3, i, "lines")?;
        let t = exactly(file, &d, 3, &format!("the global {what}: x y z"))?;
        gm[i] = vec3(file, d.line, t, what)?;
    }
    wfm.global_motion = Some(gm);
    finish(c, wfm)
}

fn finish(mut c: Cursor<'_>, wfm: Wfm) -> Result<Wfm, ImportError> {
    let _ = c.comments();
    if let Some(d) = c.next_data() {
        return Err(c.err(
            d.line,
            d.tokens.first().map(|t| t.column),
            ImportErrorKind::Expected {
                expected: "the end of the file".into(),
                found: show(d.raw),
            },
        ));
    }
    Ok(wfm)
}

fn units(
    c: &mut Cursor<'_>,
    list: &str,
    what: &str,
    nv: usize,
) -> Result<Vec<WfmUnit>, ImportError> {
    let file = c.file;
    let (n, _) = c.count(what)?;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let mut comments = Vec::new();
        for (line, text) in c.comments() {
            if let Some(s) = section_of(&text) {
                return Err(c.err(
                    line,
                    None,
                    ImportErrorKind::Structure(format!(
                        "the {list} declares {n} {what}, but the {s} section begins after {k}"
                    )),
                ));
            }
            comments.push((line, text));
        }
        // A unit's name is the comment block right before it; comments that
        // stand apart (like "FAPs not implemented:") were consumed with it, so
        // keep only the last block: comments on consecutive lines.
        let comments = last_block(comments);
        let d = c
            .next_data()
            .ok_or_else(|| c.eof(format!("{} more {what} ({n} declared)", n - k)))?;
        let tok = single(file, &d, "the number of vertices the unit moves")?;
        let m = parse_u32(file, d.line, tok, "the number of vertices the unit moves")? as usize;
        if m > c.data_left() {
            return Err(c.err(
                d.line,
                Some(tok.column),
                ImportErrorKind::Structure(format!(
                    "{m} vertices declared, but only {} data lines follow",
                    c.data_left()
                )),
            ));
        }
        let mut entries = Vec::with_capacity(m);
        for i in 0..m {
            let e = c.list_line(list, m, i, "vertices of a unit")?;
            let t = exactly(file, &e, 4, "a unit's vertex: vertex dx dy dz")?;
            let v = vertex_index(file, e.line, t[0], nv)?;
            entries.push((v, vec3(file, e.line, &t[1..], "displacement")?, e.line));
        }
        out.push(WfmUnit {
            line: d.line,
            comments,
            entries,
        });
    }
    Ok(out)
}

fn last_block(mut comments: Vec<(usize, String)>) -> Vec<(usize, String)> {
    let Some(mut start) = comments.len().checked_sub(1) else {
        return comments;
    };
    while start > 0 && comments[start - 1].0 + 1 == comments[start].0 {
        start -= 1;
    }
    comments.split_off(start)
}

/// Reads a parameter list: `n` then `n` lines of `index value` (Appendix D),
/// or one value per unit (the implicit form). Returns the pairs and whether
/// the list was implicit.
fn parameters(
    c: &mut Cursor<'_>,
    list: &str,
    units: usize,
) -> Result<(Vec<(u32, f32)>, bool), ImportError> {
    let file = c.file;
    let first = c.next_data().expect("begin() saw a data line");
    let tok = single(file, &first, &format!("the number of {list}"))?;
    let next_single =
        matches!(c.items.get(c.pos), Some(Item::Data { tokens, .. }) if tokens.len() == 1);
    let as_count = tok.text.parse::<u32>().ok();
    if next_single || as_count.is_none() {
        let mut values = vec![parse_f32(file, first.line, tok, "a parameter value")?];
        while matches!(c.items.get(c.pos), Some(Item::Data { tokens, .. }) if tokens.len() == 1) {
            let d = c.next_data().expect("peeked");
            values.push(parse_f32(file, d.line, d.tokens[0], "a parameter value")?);
        }
        if values.len() != units {
            return Err(c.err(
                first.line,
                None,
                ImportErrorKind::Inconsistent(format!(
                    "the {list} list has {} values without a count, but there are {units} units",
                    values.len()
                )),
            ));
        }
        let pairs = values
            .into_iter()
            .enumerate()
            .filter(|(_, v)| *v != 0.0)
            .map(|(i, v)| (i as u32, v))
            .collect();
        return Ok((pairs, true));
    }
    let n = as_count.unwrap_or(0) as usize;
    if n > c.data_left() {
        return Err(c.err(
            first.line,
            Some(tok.column),
            ImportErrorKind::Structure(format!(
                "{n} parameters declared, but only {} data lines follow",
                c.data_left()
            )),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let d = c.list_line(list, n, i, "parameters")?;
        let t = exactly(file, &d, 2, "a parameter: unit value")?;
        let u = parse_u32(file, d.line, t[0], "a unit number")?;
        if u as usize >= units {
            return Err(c.err(
                d.line,
                Some(t[0].column),
                ImportErrorKind::IndexOutOfRange {
                    what: "unit",
                    index: i64::from(u),
                    count: units,
                },
            ));
        }
        out.push((u, parse_f32(file, d.line, t[1], "a parameter value")?));
    }
    Ok((out, false))
}

/// Imports a CANDIDE-3 `.wfm` file (see the module documentation).
pub fn import(bytes: &[u8], file: &str) -> Result<FaceModel, ImportError> {
    let wfm = parse_wfm(bytes, file)?;
    to_face_model(&wfm, file)
}

/// The FAPU of the report's Table 2 on `positions` (with the corrections in
/// [`FDP_CORRECTIONS`]).
pub fn table2_fapu(positions: &[Vec3]) -> Option<Fapu> {
    if positions.len() < VERTEX_COUNT {
        return None;
    }
    let p = |i: usize| positions[i];
    let mean =
        |vs: &[u32]| vs.iter().map(|&v| positions[v as usize]).sum::<Vec3>() / vs.len() as f32;
    let lpupil = mean(&LEFT_PUPIL_VERTICES);
    let rpupil = mean(&RIGHT_PUPIL_VERTICES);
    let pupil_y = 0.5 * (lpupil.y + rpupil.y);
    Some(Fapu {
        irisd0: p(73).y - p(74).y,
        es0: lpupil.x - rpupil.x,
        ens0: pupil_y - p(6).y,
        mns0: p(6).y - p(87).y,
        mw0: p(31).x - p(64).x,
    })
}

fn fapu0(fapu: &Fapu, kind: FapuKind) -> f32 {
    match kind {
        FapuKind::IRISD => fapu.irisd0,
        FapuKind::ES => fapu.es0,
        FapuKind::ENS => fapu.ens0,
        FapuKind::MNS => fapu.mns0,
        FapuKind::MW => fapu.mw0,
        // 1024 AU in radians times the eyeball radius: the front of the eye's
        // travel for a FAP value of 1024.
        FapuKind::AU => 1024.0 * fap::AU_RADIANS * EYEBALL_RADIUS_IN_IRISD0 * fapu.irisd0,
    }
}

/// A unit's entries sorted by vertex. A vertex listed twice gets the sum of
/// its displacements, as `g = ḡ + A·a` applied entry by entry gives (the
/// variant's brow units list vertex 3 once per side); `merged` counts them.
fn sorted_entries(unit: &WfmUnit, merged: &mut usize) -> (Vec<u32>, Vec<Vec3>) {
    let mut e: Vec<(u32, Vec3)> = unit.entries.iter().map(|&(v, d, _)| (v, d)).collect();
    e.sort_by_key(|x| x.0);
    let mut vertices: Vec<u32> = Vec::with_capacity(e.len());
    let mut displacements: Vec<Vec3> = Vec::with_capacity(e.len());
    for (v, d) in e {
        if vertices.last() == Some(&v) {
            *displacements.last_mut().expect("same length") += d;
            *merged += 1;
        } else {
            vertices.push(v);
            displacements.push(d);
        }
    }
    (vertices, displacements)
}

/// Turns a parsed `.wfm` into a [`FaceModel`].
pub fn to_face_model(wfm: &Wfm, file: &str) -> Result<FaceModel, ImportError> {
    if wfm.vertices.len() != VERTEX_COUNT {
        return Err(ImportError::in_file(
            file,
            ImportErrorKind::Unsupported(format!(
                "the file has {} vertices; CANDIDE-3, whose feature points the report tabulates, has {VERTEX_COUNT}",
                wfm.vertices.len()
            )),
        ));
    }
    let mut corrections: Vec<String> = FDP_CORRECTIONS.iter().map(|s| (*s).to_owned()).collect();
    let mut metadata = BTreeMap::new();

    // The individual's static shape (shape parameters) is part of its neutral face.
    let mut positions = wfm.vertices.clone();
    for &(su, value) in &wfm.shape_parameters {
        let unit = &wfm.shape_units[su as usize];
        for &(v, d, _) in &unit.entries {
            positions[v as usize] += value * d;
        }
    }

    let mut tex_coords = Vec::new();
    if !wfm.tex_coords.is_empty() {
        tex_coords = vec![Vec2::ZERO; positions.len()];
        let mut given = BTreeSet::new();
        for &(v, uv) in &wfm.tex_coords {
            tex_coords[v as usize] = Vec2::new(uv.x, 1.0 - uv.y);
            given.insert(v);
        }
        if given.len() < positions.len() {
            metadata.insert(
                "candide3.tex_coords".to_owned(),
                format!(
                    "{} of {} vertices have no texture coordinate; (0, 0) used",
                    positions.len() - given.len(),
                    positions.len()
                ),
            );
        }
    }

    let fapu = table2_fapu(&positions).expect("113 vertices checked above");
    fapu.validate().map_err(|e| {
        ImportError::in_file(
            file,
            ImportErrorKind::Inconsistent(format!("{e} (measured as in the report's Table 2)")),
        )
    })?;
    let mut fats = Vec::new();
    let mut extra = Vec::new();
    let mut seen_faps = BTreeSet::new();
    let mut merged = 0;
    for unit in &wfm.animation_units {
        let Some((n, written_name, line)) = unit.fap() else {
            let name = unit
                .name()
                .unwrap_or_else(|| format!("animation unit at line {}", unit.line));
            let (vertices, displacements) = sorted_entries(unit, &mut merged);
            extra.push(Deformation {
                kind: ACTION_UNIT.to_owned(),
                name,
                mesh: 0,
                vertices,
                displacements,
            });
            continue;
        };
        let info = fap::info(n as usize)
            .filter(|i| !i.is_high_level())
            .ok_or_else(|| {
                ImportError::at(
                    file,
                    line,
                    None,
                    ImportErrorKind::Expected {
                        expected: "a low-level FAP number 3..=68".into(),
                        found: n.to_string(),
                    },
                )
            })?;
        if !seen_faps.insert(n) {
            return Err(ImportError::at(
                file,
                line,
                None,
                ImportErrorKind::Inconsistent(format!("FAP {n} is implemented twice")),
            ));
        }
        if !written_name.is_empty() && written_name != info.name {
            let means = fap::by_any_name(&written_name)
                .or_else(|| fap::by_name(&written_name.replace("strecth", "stretch")))
                .map(|i| i.number);
            if means != Some(info.number) {
                return Err(ImportError::at(
                    file,
                    line,
                    None,
                    ImportErrorKind::Inconsistent(format!(
                        "FAP {n} is named {}, but the standard's FAP {n} is {}",
                        show(&written_name),
                        info.name
                    )),
                ));
            }
            corrections.push(format!(
                "FAP {n}: name `{written_name}` read as {}",
                info.name
            ));
        }
        let unit_kind = info.unit.expect("low-level FAPs have a unit");
        match unit.fapu_tag() {
            Some((tag, _)) if tag == unit_kind => {}
            Some((tag, tag_line)) => {
                if !FAPU_TAG_CORRECTIONS
                    .iter()
                    .any(|&(f, from, to)| u32::from(f) == n && from == tag && to == unit_kind)
                {
                    return Err(ImportError::at(
                        file,
                        tag_line,
                        None,
                        ImportErrorKind::Inconsistent(format!(
                            "FAP {n} {} is tagged {}, but the standard measures it in {}",
                            info.name,
                            tag.name(),
                            unit_kind.name()
                        )),
                    ));
                }
                corrections.push(format!(
                    "FAP {n} {}: tagged {} in the file; the standard's {} is used",
                    info.name,
                    tag.name(),
                    unit_kind.name()
                ));
            }
            None => corrections.push(format!(
                "FAP {n} {}: no FAPU tag in the file; the standard's {} is used{}",
                info.name,
                unit_kind.name(),
                if unit_kind == FapuKind::AU {
                    " (with the eyeball radius EYEBALL_RADIUS_IN_IRISD0 × IRISD0)"
                } else {
                    ""
                }
            )),
        }
        let (vertices, dirs) = sorted_entries(unit, &mut merged);
        let scale = fapu0(&fapu, unit_kind);
        let at_1024: Vec<Vec3> = dirs.iter().map(|d| *d * scale).collect();
        let m = vertices.len();
        let (borders, displacements) = if info.is_bidirectional() {
            let mut d = Vec::with_capacity(3 * m);
            d.extend(at_1024.iter().map(|x| -*x));
            d.extend(std::iter::repeat_n(Vec3::ZERO, m));
            d.extend(at_1024.iter().copied());
            (vec![-1024.0, 0.0, 1024.0], d)
        } else {
            let mut d = Vec::with_capacity(2 * m);
            d.extend(std::iter::repeat_n(Vec3::ZERO, m));
            d.extend(at_1024.iter().copied());
            (vec![0.0, 1024.0], d)
        };
        fats.push(FaceAnimationTable {
            target: FatTarget::LowLevel(n as usize),
            meshes: vec![MeshTable {
                mesh: 0,
                borders,
                vertices,
                displacements,
            }],
            transforms: Vec::new(),
        });
    }
    for unit in &wfm.shape_units {
        let name = unit
            .name()
            .unwrap_or_else(|| format!("shape unit at line {}", unit.line));
        let (vertices, displacements) = sorted_entries(unit, &mut merged);
        extra.push(Deformation {
            kind: SHAPE_UNIT.to_owned(),
            name,
            mesh: 0,
            vertices,
            displacements,
        });
    }

    let mut fdp = Fdp::default();
    for (fp, v) in FEATURE_POINT_VERTICES {
        fdp.points
            .insert(fp, FeaturePointBinding::Vertex { mesh: 0, vertex: v });
    }
    let mean =
        |vs: &[u32]| vs.iter().map(|&v| positions[v as usize]).sum::<Vec3>() / vs.len() as f32;
    fdp.points.insert(
        FeaturePoint::new(3, 5),
        FeaturePointBinding::Position(mean(&LEFT_PUPIL_VERTICES)),
    );
    fdp.points.insert(
        FeaturePoint::new(3, 6),
        FeaturePointBinding::Position(mean(&RIGHT_PUPIL_VERTICES)),
    );
    fdp.points.insert(
        FeaturePoint::new(11, 1),
        FeaturePointBinding::Position(mean(&HAIRLINE_VERTICES)),
    );

    let name = wfm
        .header
        .first()
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| super::file_stem(file));
    metadata.insert("importer".to_owned(), "fat::import::candide3".to_owned());
    metadata.insert("source".to_owned(), file.to_owned());
    metadata.insert(
        "candide3.dialect".to_owned(),
        match wfm.dialect {
            WfmDialect::AppendixD => "Appendix D (counts before every list)",
            WfmDialect::Implicit => "implicit counts (one value per unit, one u v per vertex)",
        }
        .to_owned(),
    );
    if !wfm.header.is_empty() {
        metadata.insert("candide3.header".to_owned(), wfm.header.join("\n"));
    }
    metadata.insert(
        "licence".to_owned(),
        "CANDIDE-3 is publicly available (Ahlberg 2001, LiTH-ISY-R-2326); cite the report"
            .to_owned(),
    );
    if !wfm.animation_parameters.is_empty() {
        let s: Vec<String> = wfm
            .animation_parameters
            .iter()
            .map(|(u, v)| format!("{u} {v}"))
            .collect();
        metadata.insert("candide3.animation_parameters".to_owned(), s.join("\n"));
    }
    if !wfm.shape_parameters.is_empty() {
        metadata.insert(
            "candide3.shape_parameters".to_owned(),
            format!(
                "{} shape parameters applied to the neutral positions",
                wfm.shape_parameters.len()
            ),
        );
    }
    if let Some([r, s, t]) = wfm.global_motion
        && (r != Vec3::ZERO || s != Vec3::ONE || t != Vec3::ZERO)
    {
        metadata.insert(
            "candide3.global_motion".to_owned(),
            format!(
                "rotation {r} scale {s} translation {t} (not applied: the neutral face is unposed)"
            ),
        );
    }
    let deviations: Vec<String> = KNOWN_DEVIATIONS
        .iter()
        .filter(|(f, _)| seen_faps.contains(&(*f as u32)))
        .map(|(f, s)| format!("FAP {f} {s}"))
        .collect();
    if !deviations.is_empty() {
        metadata.insert("candide3.deviations".to_owned(), deviations.join("\n"));
    }
    if merged > 0 {
        metadata.insert(
            "candide3.repeated_vertices".to_owned(),
            format!("{merged} unit entries repeat a vertex of their unit; their displacements were added"),
        );
    }
    let mut mesh = Mesh {
        name: "candide3".to_owned(),
        positions,
        normals: Vec::new(),
        tex_coords,
        triangles: wfm.faces.clone(),
        tex_triangles: Vec::new(),
        material: Material {
            texture: wfm.texture_file.clone(),
            ..Material::default()
        },
        parent: None,
        // The .wfm has no notion of sides: both are drawn.
        solid: false,
    };
    // The face looks along +z; CANDIDE is one open mask (face, eyes and
    // mouth joined), so +z is its outside.
    let o = mesh_fix::orient(&mut mesh, Facing::Toward(Vec3::Z));
    if !o.unchanged() {
        let mut parts = Vec::new();
        if !o.against_neighbours.is_empty() {
            let note = format!(
                "{} of the file's {} triangles ({}, counted from 0) were wound against their neighbours: \
                 {} shared edges were traversed the same way by both triangles, so the vertex normals \
                 cancelled there; they were flipped to agree",
                o.against_neighbours.len(),
                o.triangles,
                mesh_fix::ranges(&o.against_neighbours),
                o.mismatched_edges
            );
            corrections.push(format!("winding: {note}"));
            parts.push(note);
        }
        if o.turned_components > 0 {
            parts.push(
                "the file's triangles run clockwise seen from the front: reversed to the model's \
                 counter-clockwise order"
                    .to_owned(),
            );
        }
        parts.push(format!(
            "{} of {} triangles flipped in all",
            o.flipped, o.triangles
        ));
        metadata.insert("candide3.winding".to_owned(), parts.join("; "));
    }
    if o.non_orientable_components > 0 || o.non_manifold_edges > 0 {
        metadata.insert(
            "candide3.winding_left".to_owned(),
            format!(
                "{} edges are shared by three or more triangles and {} components cannot be \
                 oriented consistently: their winding is as the file has it",
                o.non_manifold_edges, o.non_orientable_components
            ),
        );
    }
    metadata.insert("candide3.corrections".to_owned(), corrections.join("\n"));

    let model = FaceModel {
        name,
        meshes: vec![mesh],
        transforms: Vec::new(),
        fdp,
        fapu_override: Some(fapu),
        fats,
        extra_deformations: extra,
        metadata,
    };
    super::checked(model, file)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str =
        "# tiny\n# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n\n# FACE LIST:\n1\n0 1 2\n";

    #[test]
    fn a_file_may_end_after_the_faces() {
        let w = parse_wfm(SMALL.as_bytes(), "t.wfm").unwrap();
        assert_eq!(w.vertices.len(), 3);
        assert_eq!(w.faces, [[0, 1, 2]]);
        assert_eq!(w.header, ["tiny"]);
    }

    #[test]
    fn too_large_a_vertex_count_is_caught_at_the_next_header() {
        let text = SMALL.replace("\n3\n", "\n4\n");
        let e = parse_wfm(text.as_bytes(), "t.wfm").unwrap_err();
        assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");
        assert_eq!(e.line(), Some(8), "{e}");
        assert!(e.to_string().contains("FACE LIST"), "{e}");
    }

    #[test]
    fn triangle_indices_are_range_checked_with_their_column() {
        let text = SMALL.replace("0 1 2", "0 1 7");
        let e = parse_wfm(text.as_bytes(), "t.wfm").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(10), Some(5)), "{e}");
        assert!(matches!(
            e.kind,
            ImportErrorKind::IndexOutOfRange {
                index: 7,
                count: 3,
                ..
            }
        ));
    }

    #[test]
    fn only_the_comment_block_next_to_a_unit_names_it() {
        let c = vec![
            (10, "FAPs not implemented:".to_owned()),
            (12, "FAP 3 open_jaw".into()),
            (13, "MNS".into()),
        ];
        assert_eq!(
            last_block(c),
            [(12, "FAP 3 open_jaw".to_owned()), (13, "MNS".to_owned())]
        );
    }

    #[test]
    fn unit_headers_give_fap_number_name_and_fapu() {
        let u = WfmUnit {
            line: 3,
            comments: vec![(1, "FAP10 raise_b_lip_lm".into()), (2, "MNS".into())],
            entries: vec![],
        };
        assert_eq!(u.fap(), Some((10, "raise_b_lip_lm".to_owned(), 1)));
        assert_eq!(u.fapu_tag(), Some((FapuKind::MNS, 2)));
        let u = WfmUnit {
            line: 2,
            comments: vec![(1, "AUV0   Upper lip raiser (AU10)".into())],
            entries: vec![],
        };
        assert_eq!(u.fap(), None);
        assert_eq!(u.name().as_deref(), Some("AUV0 Upper lip raiser (AU10)"));
    }
}
