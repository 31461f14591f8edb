//! OpenFace 2.x `FeatureExtraction` CSV: action-unit intensities, head
//! pose and gaze, through an AU -> FAP mapping (Greta's table).
//!
//! Columns are found by name (OpenFace writes `", "` separators, some
//! files `","`), so the full 714-column layout, the older 1.x layout
//! without `face_id`, `gaze_angle_*` and the eye landmarks, and reduced
//! files (FACSvatar's "clean" subset) all read. What is read:
//! - `timestamp` (seconds) for the time, else the frame's index at the
//!   configured frame rate ([`DEFAULT_FPS`] if none);
//! - `success` and `confidence`: a frame that did not succeed or whose
//!   confidence is below the threshold is marked not [good](Sample::good)
//!   and holds the last good pose;
//! - `face_id`: only the first face's rows;
//! - `AUnn_r`: intensities 0..=5, channels `AUnn`;
//! - `pose_Rx, pose_Ry, pose_Rz`, `gaze_angle_x, gaze_angle_y` (radians).
//!
//! ```
//! use fap_tracking::openface::{AuMapping, OpenFaceReader};
//! use fap_tracking::read::TrackReader;
//!
//! let csv = "frame, face_id, timestamp, confidence, success, pose_Ry, AU12_r, AU26_r\n\
//!            1, 0, 0.000, 0.98, 1, 0.1, 5.00, 0.00\n\
//!            2, 0, 0.040, 0.98, 1, 0.0, 2.50, 5.00\n";
//! let mut reader = OpenFaceReader::new(csv.as_bytes(), "clip.csv", 0.75, None)?;
//! let mapping = AuMapping::default().compile(reader.channels());
//! let first = reader.next_sample()?.unwrap();
//! let frame = mapping.map(&first.values);
//! assert_eq!(frame.get(59), Some(300.0)); // raise_l_cornerlip: Greta's AU12 at 5/5
//! assert_eq!(frame.get(49), Some(-10_000.0)); // head_yaw: pose_Ry flipped, in AU
//! let second = reader.next_sample()?.unwrap();
//! assert_eq!(second.time_us, 40_000);
//! assert_eq!(mapping.map(&second.values).get(3), Some(220.0)); // open_jaw: AU26
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::Path;

use fap_plugin::{FAP_COUNT, FapFrame, FapMask};
use serde::Deserialize;
use toml::Spanned;

use crate::mapping::{MappingError, check_fap, invalid, line_col, read_mapping, toml_syntax};
use crate::read::{Channel, ChannelKind, CsvLines, ReadError, Sample, TrackReader, number, quote};

/// The shipped mapping, `mappings/openface-au.toml`.
pub const DEFAULT_OPENFACE_TOML: &str = include_str!("../mappings/openface-au.toml");

/// The angle columns read, in channel order after the AUs.
pub const ANGLE_COLUMNS: [&str; 5] = [
    "pose_Rx",
    "pose_Ry",
    "pose_Rz",
    "gaze_angle_x",
    "gaze_angle_y",
];

/// Action units and angles as FAPs: a mapping file read into tables.
#[derive(Clone, Debug, PartialEq)]
pub struct AuMapping {
    /// The intensity at which an AU row is reached (OpenFace: 5).
    pub au_r_full: f32,
    /// Per AU number, its FAP values at full intensity.
    pub aus: BTreeMap<u32, Vec<(usize, f32)>>,
    /// Per angle column, its FAPs and gains (FAPU per radian).
    pub angles: BTreeMap<String, Vec<(usize, f32)>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAu {
    au_r_full: Option<Spanned<f32>>,
    #[serde(default)]
    angles: BTreeMap<Spanned<String>, BTreeMap<Spanned<String>, Spanned<f64>>>,
    #[serde(default)]
    aus: BTreeMap<Spanned<String>, BTreeMap<Spanned<String>, Spanned<f64>>>,
}

impl Default for AuMapping {
    /// The shipped `mappings/openface-au.toml`.
    fn default() -> Self {
        AuMapping::from_toml_named(DEFAULT_OPENFACE_TOML, "<default openface-au.toml>")
            .expect("the shipped openface-au.toml is valid")
    }
}

/// `AU1`, `AU01`, `au12` -> 1, 1, 12.
fn au_number(name: &str) -> Option<u32> {
    let digits = name
        .strip_prefix("AU")
        .or_else(|| name.strip_prefix("au"))?;
    if digits.is_empty() || digits.len() > 3 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

type SpannedRow = BTreeMap<Spanned<String>, Spanned<f64>>;

fn row(file: &str, text: &str, faps: &SpannedRow) -> Result<Vec<(usize, f32)>, MappingError> {
    let mut out = Vec::with_capacity(faps.len());
    for (fap, value) in faps {
        let n = fap
            .get_ref()
            .parse::<usize>()
            .map_err(|_| format!("{:?} is not a FAP number", fap.get_ref()))
            .and_then(check_fap)
            .map_err(|m| invalid(file, text, fap.span().start, m))?;
        let v = *value.get_ref();
        if !v.is_finite() || v.abs() > 1e7 {
            return Err(invalid(
                file,
                text,
                value.span().start,
                "expected a finite FAP value (at most 1e7 units)".into(),
            ));
        }
        out.push((n, v as f32));
    }
    out.sort_by_key(|&(n, _)| n);
    Ok(out)
}

impl AuMapping {
    /// Reads a mapping from TOML text; `file` names it in errors.
    pub fn from_toml_named(text: &str, file: &str) -> Result<AuMapping, MappingError> {
        let raw: RawAu = toml::from_str(text).map_err(|e| toml_syntax(file, text, &e))?;
        let au_r_full = match raw.au_r_full {
            None => 5.0,
            Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => *s.get_ref(),
            Some(s) => {
                return Err(invalid(
                    file,
                    text,
                    s.span().start,
                    "au_r_full: expected a positive number".into(),
                ));
            }
        };
        let mut aus = BTreeMap::new();
        for (name, faps) in &raw.aus {
            let Some(n) = au_number(name.get_ref()) else {
                return Err(invalid(
                    file,
                    text,
                    name.span().start,
                    format!("{:?}: expected an action unit such as AU12", name.get_ref()),
                ));
            };
            aus.insert(n, row(file, text, faps)?);
        }
        let mut angles = BTreeMap::new();
        for (name, faps) in &raw.angles {
            if !ANGLE_COLUMNS.contains(&name.get_ref().as_str()) {
                return Err(invalid(
                    file,
                    text,
                    name.span().start,
                    format!(
                        "{:?}: expected one of the angle columns {}",
                        name.get_ref(),
                        ANGLE_COLUMNS.join(", ")
                    ),
                ));
            }
            angles.insert(name.get_ref().clone(), row(file, text, faps)?);
        }
        Ok(AuMapping {
            au_r_full,
            aus,
            angles,
        })
    }

    /// Reads Greta's `aulibrary.xml` (`<actiondeclaration name="AUn">` rows
    /// of `<fap num="n" value="v"/>`, full intensity): its rows become the
    /// AUs; AU43 (eyes closed) stands in for OpenFace's AU45 (blink), as
    /// Greta's own OpenFace reader does; the angles are the shipped
    /// mapping's. `file` names it in errors.
    pub fn from_greta_xml(text: &str, file: &str) -> Result<AuMapping, MappingError> {
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            let p = e.pos();
            MappingError::Syntax {
                file: file.to_string(),
                line: p.row as usize,
                column: p.col as usize,
                message: e.to_string(),
            }
        })?;
        let at = |node: roxmltree::Node<'_, '_>, message: String| {
            invalid(file, text, node.range().start, message)
        };
        let mut aus = BTreeMap::new();
        for decl in doc
            .root_element()
            .children()
            .filter(|n| n.has_tag_name("actiondeclaration"))
        {
            let name = decl.attribute("name").unwrap_or("");
            let Some(au) = au_number(name) else {
                // Greta's library also declares non-AU actions; they are
                // not OpenFace's.
                continue;
            };
            let mut faps = Vec::new();
            for fap in decl.children().filter(|n| n.has_tag_name("fap")) {
                let num = fap
                    .attribute("num")
                    .and_then(|v| v.trim().parse::<usize>().ok())
                    .ok_or_else(|| {
                        at(
                            fap,
                            "fap: expected a num attribute with a FAP number".into(),
                        )
                    })?;
                let num = check_fap(num).map_err(|m| at(fap, m))?;
                let value = fap
                    .attribute("value")
                    .and_then(|v| v.trim().parse::<f32>().ok())
                    .filter(|v| v.is_finite() && v.abs() <= 1e7)
                    .ok_or_else(|| {
                        at(
                            fap,
                            "fap: expected a value attribute with a finite number".into(),
                        )
                    })?;
                faps.push((num, value));
            }
            faps.sort_by_key(|&(n, _)| n);
            aus.insert(au, faps);
        }
        if aus.is_empty() {
            let (line, column) = line_col(text, 0);
            return Err(MappingError::Invalid {
                file: file.to_string(),
                line,
                column,
                message: "no <actiondeclaration name=\"AUn\"> rows: not a Greta aulibrary.xml"
                    .into(),
            });
        }
        if !aus.contains_key(&45)
            && let Some(blink) = aus.get(&43).cloned()
        {
            aus.insert(45, blink);
        }
        Ok(AuMapping {
            aus,
            ..AuMapping::default()
        })
    }

    /// Reads a mapping file: Greta XML if it ends in `.xml` (or starts with
    /// `<`), else TOML.
    pub fn from_file(path: &Path) -> Result<AuMapping, MappingError> {
        let text = read_mapping(path)?;
        let name = path.display().to_string();
        let xml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
            || text.trim_start().starts_with('<');
        if xml {
            AuMapping::from_greta_xml(&text, &name)
        } else {
            AuMapping::from_toml_named(&text, &name)
        }
    }

    /// The mapping for a reader's channels (`AUnn` and the angle columns).
    pub fn compile(&self, channels: &[Channel]) -> ChannelMap {
        let gains = channels
            .iter()
            .map(|c| {
                if !c.present {
                    return Vec::new();
                }
                if let Some(row) = au_number(&c.name).and_then(|n| self.aus.get(&n)) {
                    row.iter().map(|&(n, v)| (n, v / self.au_r_full)).collect()
                } else {
                    self.angles.get(&c.name).cloned().unwrap_or_default()
                }
            })
            .collect();
        ChannelMap::new(gains)
    }
}

/// Channels to FAPs: per channel, `(FAP, gain)` pairs; a frame's FAPs are
/// the sums of `value * gain`. Every FAP some channel drives is sent (0 at
/// rest).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMap {
    gains: Vec<Vec<(usize, f32)>>,
    mask: FapMask,
}

impl ChannelMap {
    /// From per-channel gains (FAP numbers already checked to be 3..=68).
    pub fn new(gains: Vec<Vec<(usize, f32)>>) -> ChannelMap {
        let mut mask = FapMask::default();
        for &(n, _) in gains.iter().flatten() {
            mask.set(n, true);
        }
        ChannelMap { gains, mask }
    }

    /// The FAPs a frame carries.
    pub fn mask(&self) -> FapMask {
        self.mask
    }

    /// The FAP frame of one sample's values (`time_us` 0).
    pub fn map(&self, values: &[f32]) -> FapFrame {
        let mut out = [0.0f32; FAP_COUNT];
        for (gains, &v) in self.gains.iter().zip(values) {
            if v == 0.0 || !v.is_finite() {
                continue;
            }
            for &(n, g) in gains {
                out[n - 1] += v * g;
            }
        }
        FapFrame {
            mask: self.mask,
            values: out,
            ..FapFrame::default()
        }
    }
}

/// The frame rate of a file without a `timestamp` column (single images
/// give `face, confidence` only) when the configuration gives none.
pub const DEFAULT_FPS: f64 = 30.0;

/// An OpenFace CSV read frame by frame. See the [module docs](self).
pub struct OpenFaceReader<R> {
    lines: CsvLines<R>,
    channels: Vec<Channel>,
    /// Per channel, its column index (None: absent).
    columns: Vec<Option<usize>>,
    width: usize,
    timestamp: Option<usize>,
    success: Option<usize>,
    confidence: Option<usize>,
    face_id: Option<usize>,
    first_face: Option<f64>,
    min_confidence: f32,
    fps: Option<f64>,
    first_time: Option<f64>,
    last_time_us: i64,
    index: u64,
}

impl<R: BufRead> OpenFaceReader<R> {
    /// Reads the header. `min_confidence`: frames below it are not good;
    /// `fps`: if given, frame `k` (counted from 0) is at `k / fps` seconds
    /// whatever the timestamps say (some files' timestamps are not the
    /// video's), else the `timestamp` column gives the time.
    pub fn new(
        input: R,
        file: &str,
        min_confidence: f32,
        fps: Option<f64>,
    ) -> Result<Self, ReadError> {
        let mut lines = CsvLines::new(input, file);
        if !lines.next_line()? {
            return Err(lines.error(1, "an empty file: expected OpenFace's header line"));
        }
        let (names, width) = {
            let fields = lines.fields();
            let names: Vec<(String, usize)> = fields
                .iter()
                .map(|f| (f.text.to_string(), f.column))
                .collect();
            (names, fields.len())
        };
        let find = |want: &str| names.iter().position(|(n, _)| n == want);
        let mut channels = Vec::new();
        let mut columns = Vec::new();
        for (i, (name, column)) in names.iter().enumerate() {
            if let Some(au) = name.strip_suffix("_r").filter(|a| au_number(a).is_some()) {
                if channels.iter().any(|c: &Channel| c.name == au) {
                    return Err(lines.error(*column, format!("a second {name} column")));
                }
                channels.push(Channel {
                    name: au.to_string(),
                    kind: ChannelKind::Weight,
                    present: true,
                });
                columns.push(Some(i));
            }
        }
        for angle in ANGLE_COLUMNS {
            let at = find(angle);
            channels.push(Channel {
                name: angle.to_string(),
                kind: ChannelKind::Angle,
                present: at.is_some(),
            });
            columns.push(at);
        }
        let timestamp = find("timestamp");
        let fps = fps.or(timestamp.is_none().then_some(DEFAULT_FPS));
        if columns.iter().all(Option::is_none) {
            return Err(lines.error(
                1,
                "no AUnn_r, pose_R* or gaze_angle_* column: nothing to animate (run FeatureExtraction with -aus, -pose or -gaze)",
            ));
        }
        Ok(OpenFaceReader {
            channels,
            columns,
            width,
            timestamp: if fps.is_some() { None } else { timestamp },
            success: find("success"),
            confidence: find("confidence"),
            face_id: find("face_id"),
            first_face: None,
            min_confidence,
            fps,
            first_time: None,
            last_time_us: i64::MIN,
            index: 0,
            lines,
        })
    }
}

impl<R: BufRead + Send> TrackReader for OpenFaceReader<R> {
    fn channels(&self) -> &[Channel] {
        &self.channels
    }

    fn next_sample(&mut self) -> Result<Option<Sample>, ReadError> {
        loop {
            if !self.lines.next_line()? {
                return Ok(None);
            }
            let lines = &self.lines;
            let fields = lines.fields();
            if fields.len() != self.width {
                let column = fields
                    .get(self.width)
                    .map_or(lines.end_column(), |f| f.column);
                return Err(lines.error(
                    column,
                    format!("{} fields: the header has {}", fields.len(), self.width),
                ));
            }
            if let Some(i) = self.face_id {
                let id = number(lines, &fields[i], "face_id")?;
                match self.first_face {
                    None => self.first_face = Some(id),
                    Some(first) if first != id => continue,
                    Some(_) => {}
                }
            }
            let seconds = match (self.timestamp, self.fps) {
                (Some(i), _) => number(lines, &fields[i], "timestamp")?,
                (None, Some(fps)) => self.index as f64 / fps,
                // new() gives a frame rate where there is no timestamp.
                (None, None) => self.index as f64 / DEFAULT_FPS,
            };
            let first = *self.first_time.get_or_insert(seconds);
            let time_us = ((seconds - first) * 1e6).round();
            if !time_us.is_finite() || time_us.abs() >= 1e15 {
                return Err(lines.error(
                    fields[self.timestamp.unwrap_or(0)].column,
                    "a time out of range",
                ));
            }
            let time_us = time_us as i64;
            if time_us < self.last_time_us {
                let column = self.timestamp.map_or(1, |i| fields[i].column);
                return Err(lines.error(
                    column,
                    format!(
                        "the time goes back ({} s after {} s)",
                        seconds - first,
                        self.last_time_us as f64 / 1e6
                    ),
                ));
            }
            let mut good = true;
            if let Some(i) = self.success {
                good &= number(lines, &fields[i], "success")? != 0.0;
            }
            if let Some(i) = self.confidence {
                good &= number(lines, &fields[i], "confidence")? >= f64::from(self.min_confidence);
            }
            let mut values = Vec::with_capacity(self.channels.len());
            for (c, col) in self.channels.iter().zip(&self.columns) {
                let v = match col {
                    Some(i) => number(lines, &fields[*i], &format!("{} column", c.name))? as f32,
                    None => 0.0,
                };
                if c.kind == ChannelKind::Weight && !(0.0..=5.5).contains(&v) {
                    return Err(lines.error(
                        fields[col.unwrap_or(0)].column,
                        format!(
                            "{}_r {}: expected an intensity from 0 to 5",
                            c.name,
                            quote(&v.to_string())
                        ),
                    ));
                }
                values.push(v);
            }
            self.last_time_us = time_us;
            self.index += 1;
            return Ok(Some(Sample {
                time_us,
                values,
                good,
            }));
        }
    }
}
