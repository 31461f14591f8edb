//! Files of ARKit blendshape weights: Live Link Face CSV takes, generic
//! ARKit CSV and JSON, MediaPipe Face Landmarker blendshapes (CSV, JSON).
//!
//! Every reader yields the same 59 channels ([`arkit_channels`]): the 52
//! blendshapes in [`ARKIT_BLENDSHAPES`] order, then the angles of
//! [`ROTATION_KEYS`] (head yaw, pitch, roll; left eye yaw, pitch; right eye
//! yaw, pitch). Names are matched without regard to case (and, for the
//! angles, to underscores), so Live Link Face's `EyeBlinkLeft` and
//! `HeadYaw`, ARKit's and MediaPipe's `eyeBlinkLeft` all read. MediaPipe's
//! `_neutral` category is not a blendshape and is skipped; a blendshape the
//! file never names (MediaPipe has no `tongueOut`) is a channel that is not
//! [present](Channel::present). Weights outside [0, 1] are clamped and
//! counted ([`TrackReader::clamped`]): ARKit overshoots slightly (1.003).
//! MediaPipe's head pose, a 4x4 `facialTransformationMatrixes` entry per
//! face, becomes the head angles ([`pose`]) in Live Link Face's sign
//! convention, so one mapping turns both into FAPs 48-50.
//!
//! ```
//! use fap_tracking::blendshapes::{CsvFlavour, BlendshapeCsvReader};
//! use fap_tracking::read::TrackReader;
//!
//! let take = "Timecode,BlendShapeCount,JawOpen,EyeBlinkLeft,HeadYaw\n\
//!             13:13:04:31.652,61,0.5,1.003,0\n\
//!             13:13:04:33.651,61,0.6,0.2,0\n";
//! let mut reader = BlendshapeCsvReader::new(take.as_bytes(), "take.csv", CsvFlavour::LiveLinkFace, 30.0)?;
//! let a = reader.next_sample()?.unwrap();
//! let b = reader.next_sample()?.unwrap();
//! assert_eq!((a.time_us, b.time_us), (0, 33_317)); // frames 31.652 and 33.651 at 60 fps
//! assert_eq!(a.values[0], 1.0); // eyeBlinkLeft clamped
//! assert_eq!(reader.clamped(), 1);
//! assert!(!reader.channels()[51].present); // no TongueOut column
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::BufRead;

pub mod pose;

use crate::arkit::{ARKIT_BLENDSHAPES, ROTATION_KEYS, index_of};
use crate::read::{Channel, ChannelKind, CsvLines, ReadError, Sample, TrackReader, number, quote};

/// The 52 blendshapes then the 7 angles, all marked present.
pub fn arkit_channels() -> Vec<Channel> {
    ARKIT_BLENDSHAPES
        .iter()
        .map(|n| (n, ChannelKind::Weight))
        .chain(ROTATION_KEYS.iter().map(|n| (n, ChannelKind::Angle)))
        .map(|(n, kind)| Channel {
            name: n.to_string(),
            kind,
            present: true,
        })
        .collect()
}

/// The channel index of a column or key name: a blendshape, or an angle
/// (`HeadYaw`, `head_yaw`, `leftEyePitch`).
pub fn channel_of(name: &str) -> Option<usize> {
    if let Some(i) = index_of(name) {
        return Some(i);
    }
    let squeezed: String = name.chars().filter(|&c| c != '_').collect();
    ROTATION_KEYS
        .iter()
        .position(|k| k.replace('_', "").eq_ignore_ascii_case(&squeezed))
        .map(|i| 52 + i)
}

/// Columns that are neither a blendshape nor a mapped angle: Live Link
/// Face's count and its eyes' roll (an eyeball does not roll in MPEG-4),
/// MediaPipe's `_neutral`, a frame number (the time comes from the time
/// column or the frame's index).
const IGNORED: [&str; 6] = [
    "blendshapecount",
    "lefteyeroll",
    "righteyeroll",
    "_neutral",
    "frame",
    "frame_index",
];

/// The kinds of blendshape CSV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsvFlavour {
    /// Epic's Live Link Face: a `Timecode` column is required.
    LiveLinkFace,
    /// Any other CSV with a header of blendshape names (ARKit, MediaPipe):
    /// the time from a `time`/`timestamp` column (seconds),
    /// `timestamp_ms`/`timestampMs` (milliseconds), `Timecode`, or the
    /// frame's index at the given frame rate. The head pose comes from
    /// angle columns (`head_yaw` ...) or from a transformation matrix's
    /// cells `m00` ... `m22` (`m{row}{column}`; MediaPipe's
    /// `facialTransformationMatrixes` written out, [`pose`]; `m03` ...
    /// `m33`, the translation and bottom row, are read past).
    Generic,
}

#[derive(Clone, Copy, Debug)]
enum TimeColumn {
    Timecode(usize),
    Seconds(usize),
    Millis(usize),
    Index,
}

/// A Live Link Face timecode `HH:MM:SS:FF.fff`, FF a frame at 60 fps and
/// `.fff` a fraction of it, in seconds: `((H*60+M)*60+S) + (FF+.fff)/60`.
pub fn timecode_seconds(text: &str) -> Option<f64> {
    let mut parts = text.split(':');
    let mut whole = [0u32; 3];
    for w in &mut whole {
        let p = parts.next()?;
        if p.is_empty() || p.len() > 2 || !p.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        *w = p.parse().ok()?;
    }
    let frames = parts.next()?;
    if parts.next().is_some() {
        return None;
    }
    let (ff, frac) = frames.split_once('.').unwrap_or((frames, ""));
    if ff.is_empty() || ff.len() > 2 || !ff.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    if !frac.bytes().all(|b| b.is_ascii_digit()) || frac.len() > 9 {
        return None;
    }
    let ff: u32 = ff.parse().ok()?;
    let [h, m, s] = whole;
    if m > 59 || s > 59 || ff > 59 {
        return None;
    }
    let frac = if frac.is_empty() {
        0.0
    } else {
        format!("0.{frac}").parse::<f64>().ok()?
    };
    Some(f64::from((h * 60 + m) * 60 + s) + (f64::from(ff) + frac) / 60.0)
}

/// A blendshape CSV read frame by frame. See the [module docs](self).
pub struct BlendshapeCsvReader<R> {
    lines: CsvLines<R>,
    channels: Vec<Channel>,
    /// Per channel, its column (None: absent).
    columns: Vec<Option<usize>>,
    width: usize,
    time: TimeColumn,
    fps: f64,
    first: Option<f64>,
    last_time_us: i64,
    index: u64,
    clamped: usize,
    /// The columns `m00` ... `m22` of a head pose matrix, when the header
    /// has them (`cells[row][column]`).
    matrix: Option<[[usize; 3]; 3]>,
}

/// `m{row}{column}` (rows and columns 0..=3): a cell of a head pose matrix.
fn matrix_cell(lower: &str) -> Option<(usize, usize)> {
    let rest = lower.strip_prefix('m')?.as_bytes();
    match rest {
        [r @ b'0'..=b'3', c @ b'0'..=b'3'] => Some((usize::from(r - b'0'), usize::from(c - b'0'))),
        _ => None,
    }
}

impl<R: BufRead> BlendshapeCsvReader<R> {
    /// Reads the header; `fps` times the frames of a file without a time
    /// column.
    pub fn new(input: R, file: &str, flavour: CsvFlavour, fps: f64) -> Result<Self, ReadError> {
        let mut lines = CsvLines::new(input, file);
        if !lines.next_line()? {
            return Err(lines.error(1, "an empty file: expected a header of blendshape names"));
        }
        let mut channels = arkit_channels();
        let mut columns = vec![None; channels.len()];
        let mut time = None;
        let mut cells = [[None; 3]; 3];
        let mut any_cell = None;
        let width;
        {
            let fields = lines.fields();
            width = fields.len();
            for (i, f) in fields.iter().enumerate() {
                let lower = f.text.to_ascii_lowercase();
                let t = match lower.as_str() {
                    "timecode" => Some(TimeColumn::Timecode(i)),
                    "time" | "timestamp" | "time_s" => Some(TimeColumn::Seconds(i)),
                    "timestamp_ms" | "timestampms" | "time_ms" => Some(TimeColumn::Millis(i)),
                    _ => None,
                };
                if let Some(t) = t {
                    if time.is_some() {
                        return Err(lines
                            .error(f.column, format!("a second time column {}", quote(f.text))));
                    }
                    time = Some(t);
                    continue;
                }
                if IGNORED.contains(&lower.as_str()) {
                    continue;
                }
                if let Some((r, c)) = matrix_cell(&lower) {
                    any_cell.get_or_insert(f.column);
                    // The translation column and the bottom row move no
                    // FAP: read past.
                    if r < 3 && c < 3 {
                        if cells[r][c].is_some() {
                            return Err(
                                lines.error(f.column, format!("a second {} column", quote(f.text)))
                            );
                        }
                        cells[r][c] = Some(i);
                    }
                    continue;
                }
                match channel_of(f.text) {
                    Some(c) if columns[c].is_some() => {
                        return Err(
                            lines.error(f.column, format!("a second {} column", quote(f.text)))
                        );
                    }
                    Some(c) => columns[c] = Some(i),
                    None => {
                        return Err(lines.error(
                            f.column,
                            format!(
                                "{}: expected an ARKit blendshape name (eyeBlinkLeft ... tongueOut), a head or eye angle (HeadYaw, LeftEyePitch ...) or a time column",
                                quote(f.text)
                            ),
                        ));
                    }
                }
            }
        }
        if flavour == CsvFlavour::LiveLinkFace && !matches!(time, Some(TimeColumn::Timecode(_))) {
            return Err(lines.error(1, "no Timecode column: expected Live Link Face's header (Timecode,BlendShapeCount,EyeBlinkLeft,...)"));
        }
        if columns[..52].iter().all(Option::is_none) {
            return Err(lines.error(
                1,
                "no blendshape column (eyeBlinkLeft ... tongueOut) in the header",
            ));
        }
        let matrix = match any_cell {
            None => None,
            Some(column) => {
                if let Some(head) = columns[52..55].iter().flatten().next() {
                    let name = lines.fields()[*head].text.to_string();
                    let at = lines.fields()[*head].column;
                    return Err(lines.error(
                        at,
                        format!(
                            "{} beside a head pose matrix (m00 ... m22): give the head pose once",
                            quote(&name)
                        ),
                    ));
                }
                let mut m = [[0; 3]; 3];
                for (r, row) in cells.iter().enumerate() {
                    for (c, cell) in row.iter().enumerate() {
                        m[r][c] = cell.ok_or_else(|| {
                            lines.error(
                                column,
                                format!(
                                    "a head pose matrix without its m{r}{c} column: expected m00 ... m22 (m{{row}}{{column}})"
                                ),
                            )
                        })?;
                    }
                }
                Some(m)
            }
        };
        for ((k, c), col) in channels.iter_mut().enumerate().zip(&columns) {
            // The head angles are there when the matrix is.
            c.present = col.is_some() || (matrix.is_some() && (52..55).contains(&k));
        }
        Ok(BlendshapeCsvReader {
            lines,
            channels,
            columns,
            width,
            time: time.unwrap_or(TimeColumn::Index),
            fps,
            first: None,
            last_time_us: i64::MIN,
            index: 0,
            clamped: 0,
            matrix,
        })
    }
}

impl<R: BufRead + Send> TrackReader for BlendshapeCsvReader<R> {
    fn channels(&self) -> &[Channel] {
        &self.channels
    }

    fn clamped(&self) -> usize {
        self.clamped
    }

    fn next_sample(&mut self) -> Result<Option<Sample>, ReadError> {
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
        let (seconds, column) = match self.time {
            TimeColumn::Timecode(i) => (
                timecode_seconds(fields[i].text).ok_or_else(|| {
                    lines.error(
                        fields[i].column,
                        format!(
                            "{}: expected a timecode HH:MM:SS:FF.fff (FF at 60 fps)",
                            quote(fields[i].text)
                        ),
                    )
                })?,
                fields[i].column,
            ),
            TimeColumn::Seconds(i) => (number(lines, &fields[i], "time")?, fields[i].column),
            TimeColumn::Millis(i) => (
                number(lines, &fields[i], "timestamp_ms")? / 1000.0,
                fields[i].column,
            ),
            TimeColumn::Index => (self.index as f64 / self.fps, 1),
        };
        let first = *self.first.get_or_insert(seconds);
        let time_us = ((seconds - first) * 1e6).round();
        if !time_us.is_finite() || time_us.abs() >= 1e15 {
            return Err(lines.error(column, "a time out of range"));
        }
        let time_us = time_us as i64;
        if time_us < self.last_time_us {
            return Err(lines.error(
                column,
                format!(
                    "the time goes back ({} s after {} s)",
                    time_us as f64 / 1e6,
                    self.last_time_us as f64 / 1e6
                ),
            ));
        }
        let mut values = Vec::with_capacity(self.channels.len());
        let mut clamped = 0;
        for (c, col) in self.channels.iter().zip(&self.columns) {
            let Some(i) = *col else {
                values.push(0.0);
                continue;
            };
            let v = number(lines, &fields[i], &c.name)? as f32;
            values.push(if c.kind == ChannelKind::Weight {
                let w = v.clamp(0.0, 1.0);
                clamped += usize::from(w != v);
                w
            } else {
                v
            });
        }
        if let Some(cells) = &self.matrix {
            let mut m = [[0.0; 4]; 4];
            for (r, row) in cells.iter().enumerate() {
                for (c, &i) in row.iter().enumerate() {
                    m[r][c] = number(lines, &fields[i], "a matrix cell")?;
                }
            }
            let angles = pose::head_angles(&m).map_err(|e| {
                lines.error(
                    fields[cells[0][0]].column,
                    format!("the head pose matrix: {e}"),
                )
            })?;
            values[52..55].copy_from_slice(&angles);
        }
        self.clamped += clamped;
        self.last_time_us = time_us;
        self.index += 1;
        Ok(Some(Sample {
            time_us,
            values,
            good: true,
        }))
    }
}

/// A JSON file of blendshape frames, read whole (JSON has no frame
/// boundaries to stream at; the plugin bounds the file's size) and handed
/// out frame by frame.
///
/// The top level is an array of frames, or an object whose `frames` array
/// holds them. A frame is an object with:
/// - the time: `time` or `timestamp` (seconds) or `timestampMs` /
///   `timestamp_ms` (milliseconds); without one, the frame's index at the
///   given frame rate;
/// - the weights: `blendshapes`, `faceBlendshapes` (MediaPipe's JavaScript
///   result) or `face_blendshapes` (its Python one), each either an object
///   of `name: weight` or a list of categories `{"categoryName" |
///   "category_name" | "name": ..., "score" | "value" | "weight": ...}`, or
///   a list of faces (lists of categories, or objects with `categories`)
///   of which the first is read; or, without any of these keys, the
///   frame's own keys that are blendshape names. A frame with an empty list
///   of faces (the tracker lost the face) is not [good](Sample::good);
/// - optionally `head`: `{"yaw", "pitch", "roll"}` or `[yaw, pitch, roll]`
///   and `eyes`: `{"leftYaw", "leftPitch", "rightYaw", "rightPitch"}`,
///   radians;
/// - or, instead of `head`, MediaPipe's `facialTransformationMatrixes`
///   (JavaScript) or `facial_transformation_matrixes` (Python), a list of
///   4x4 matrices, one per face, of which the first is read: a `Matrix`
///   object `{"rows": 4, "columns": 4, "data": [16 numbers]}` (column-major,
///   as MediaPipe packs it, unless `"layout": "ROW_MAJOR"`), 4 rows of 4
///   numbers (`ndarray.tolist()`), or the 16 numbers alone (column-major).
///   It becomes the head angles ([`pose`]); an empty list (no face found)
///   makes the frame not good.
pub struct BlendshapeJsonReader {
    channels: Vec<Channel>,
    samples: std::vec::IntoIter<Sample>,
    clamped: usize,
}

fn json_error(file: &str, text: &str, key: &str, message: String) -> ReadError {
    // serde_json's values keep no positions: the error points at the first
    // place the offending key is written.
    let needle = format!("\"{key}\"");
    let (line, column) = crate::mapping::line_col(text, text.find(&needle).unwrap_or(0));
    ReadError::Malformed {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

impl BlendshapeJsonReader {
    /// Parses the text; `fps` times frames without a time.
    pub fn new(text: &str, file: &str, fps: f64) -> Result<Self, ReadError> {
        use serde_json::Value;
        let root: Value = serde_json::from_str(text).map_err(|e| ReadError::Malformed {
            file: file.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let frames = match &root {
            Value::Array(a) => a,
            Value::Object(o) => match o.get("frames") {
                Some(Value::Array(a)) => a,
                _ => {
                    return Err(json_error(
                        file,
                        text,
                        "frames",
                        "expected an array of frames, or an object with a \"frames\" array".into(),
                    ));
                }
            },
            _ => {
                return Err(ReadError::Malformed {
                    file: file.to_string(),
                    line: 1,
                    column: 1,
                    message: "expected an array of frames, or an object with a \"frames\" array"
                        .into(),
                });
            }
        };
        let mut channels = arkit_channels();
        for c in &mut channels {
            c.present = false;
        }
        let mut samples = Vec::with_capacity(frames.len());
        let mut clamped = 0;
        let mut first = None;
        let mut last = i64::MIN;
        for (k, frame) in frames.iter().enumerate() {
            let Value::Object(obj) = frame else {
                return Err(ReadError::Malformed {
                    file: file.to_string(),
                    line: 1,
                    column: 1,
                    message: format!("frame {k}: expected an object"),
                });
            };
            let num = |key: &str, v: &Value| -> Result<f64, ReadError> {
                v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    json_error(
                        file,
                        text,
                        key,
                        format!("frame {k}: {key}: expected a finite number"),
                    )
                })
            };
            let seconds = if let Some(v) = obj.get("time").or_else(|| obj.get("timestamp")) {
                num("time", v)?
            } else if let Some(v) = obj.get("timestampMs").or_else(|| obj.get("timestamp_ms")) {
                num("timestampMs", v)? / 1000.0
            } else {
                k as f64 / fps
            };
            let t0 = *first.get_or_insert(seconds);
            let time_us = ((seconds - t0) * 1e6).round();
            if (!time_us.is_finite() || time_us.abs() >= 1e15) || (time_us as i64) < last {
                return Err(json_error(
                    file,
                    text,
                    "time",
                    format!("frame {k}: the time goes back or is out of range"),
                ));
            }
            let time_us = time_us as i64;
            last = time_us;
            let mut values = vec![0.0f32; channels.len()];
            let mut good = true;
            let mut put = |name: &str,
                           v: &Value,
                           values: &mut Vec<f32>,
                           channels: &mut Vec<Channel>|
             -> Result<(), ReadError> {
                if IGNORED.contains(&name.to_ascii_lowercase().as_str()) {
                    return Ok(());
                }
                let Some(c) = channel_of(name) else {
                    return Err(json_error(
                        file,
                        text,
                        name,
                        format!(
                            "frame {k}: {}: not an ARKit blendshape or angle name",
                            quote(name)
                        ),
                    ));
                };
                let x = num(name, v)? as f32;
                channels[c].present = true;
                values[c] = if channels[c].kind == ChannelKind::Weight {
                    let w = x.clamp(0.0, 1.0);
                    clamped += usize::from(w != x);
                    w
                } else {
                    x
                };
                Ok(())
            };
            let shapes = obj
                .get("blendshapes")
                .or_else(|| obj.get("faceBlendshapes"))
                .or_else(|| obj.get("face_blendshapes"));
            match shapes {
                None => {
                    for (key, v) in obj {
                        if index_of(key).is_some() {
                            put(key, v, &mut values, &mut channels)?;
                        }
                    }
                }
                Some(Value::Object(map)) => {
                    for (key, v) in map {
                        put(key, v, &mut values, &mut channels)?;
                    }
                }
                Some(Value::Array(list)) => {
                    // A list of categories, or of faces.
                    let face: Option<&Vec<Value>> = match list.first() {
                        None => None,
                        Some(Value::Array(face)) => Some(face),
                        Some(Value::Object(o)) if o.contains_key("categories") => {
                            match o.get("categories") {
                                Some(Value::Array(face)) => Some(face),
                                _ => {
                                    return Err(json_error(
                                        file,
                                        text,
                                        "categories",
                                        format!("frame {k}: categories: expected a list"),
                                    ));
                                }
                            }
                        }
                        Some(_) => Some(list),
                    };
                    match face {
                        None => good = false,
                        Some(face) => {
                            for cat in face {
                                let name = ["categoryName", "category_name", "name"]
                                    .iter()
                                    .find_map(|n| cat.get(n).and_then(Value::as_str));
                                let score =
                                    ["score", "value", "weight"].iter().find_map(|n| cat.get(n));
                                match (name, score) {
                                    (Some(name), Some(score)) => {
                                        put(name, score, &mut values, &mut channels)?
                                    }
                                    _ => {
                                        return Err(json_error(
                                            file,
                                            text,
                                            "categories",
                                            format!(
                                                "frame {k}: a category without a name (categoryName) and a score"
                                            ),
                                        ));
                                    }
                                }
                            }
                        }
                    }
                }
                Some(_) => {
                    return Err(json_error(
                        file,
                        text,
                        "blendshapes",
                        format!(
                            "frame {k}: blendshapes: expected an object of weights or a list of categories"
                        ),
                    ));
                }
            }
            if let Some(head) = obj.get("head") {
                match head {
                    Value::Array(a) if a.len() == 3 => {
                        for (key, v) in ["head_yaw", "head_pitch", "head_roll"].iter().zip(a) {
                            put(key, v, &mut values, &mut channels)?;
                        }
                    }
                    Value::Object(o) => {
                        for (key, v) in o {
                            put(&format!("head_{key}"), v, &mut values, &mut channels)?;
                        }
                    }
                    _ => {
                        return Err(json_error(
                            file,
                            text,
                            "head",
                            format!(
                                "frame {k}: head: expected [yaw, pitch, roll] or an object of them"
                            ),
                        ));
                    }
                }
            }
            let matrices = [
                "facialTransformationMatrixes",
                "facial_transformation_matrixes",
            ]
            .iter()
            .find_map(|key| obj.get(*key).map(|v| (*key, v)));
            if let Some((key, v)) = matrices {
                if obj.contains_key("head") {
                    return Err(json_error(
                        file,
                        text,
                        key,
                        format!("frame {k}: both \"head\" and {key}: give the head pose once"),
                    ));
                }
                match first_face_matrix(v) {
                    Ok(Some(m)) => {
                        let angles = pose::head_angles(&m).map_err(|e| {
                            json_error(file, text, key, format!("frame {k}: {key}: {e}"))
                        })?;
                        for (name, a) in ["head_yaw", "head_pitch", "head_roll"].iter().zip(angles)
                        {
                            put(name, &Value::from(f64::from(a)), &mut values, &mut channels)?;
                        }
                    }
                    // MediaPipe found no face in this frame.
                    Ok(None) => good = false,
                    Err(message) => {
                        return Err(json_error(
                            file,
                            text,
                            key,
                            format!("frame {k}: {key}: {message}"),
                        ));
                    }
                }
            }
            if let Some(eyes) = obj.get("eyes") {
                let Value::Object(o) = eyes else {
                    return Err(json_error(
                        file,
                        text,
                        "eyes",
                        format!(
                            "frame {k}: eyes: expected {{\"leftYaw\", \"leftPitch\", \"rightYaw\", \"rightPitch\"}}"
                        ),
                    ));
                };
                for (key, v) in o {
                    let side = if key.to_ascii_lowercase().starts_with("left") {
                        "left_eye_"
                    } else {
                        "right_eye_"
                    };
                    let angle = key.trim_start_matches(|c: char| {
                        c.is_ascii_alphabetic() && !c.is_ascii_uppercase()
                    });
                    put(&format!("{side}{angle}"), v, &mut values, &mut channels)?;
                }
            }
            samples.push(Sample {
                time_us,
                values,
                good,
            });
        }
        Ok(BlendshapeJsonReader {
            channels,
            samples: samples.into_iter(),
            clamped,
        })
    }
}

/// The first face's matrix of a frame's `facialTransformationMatrixes`
/// (`None`: an empty list, no face found). A face is MediaPipe's
/// JavaScript `Matrix` (`{"rows": 4, "columns": 4, "data": [16 numbers]}`,
/// the data column-major as `MatrixData` packs it unless a `"layout":
/// "ROW_MAJOR"` says otherwise), 4 rows of 4 numbers (Python's
/// `ndarray.tolist()`), or 16 numbers column-major (the data alone).
fn first_face_matrix(v: &serde_json::Value) -> Result<Option<pose::Matrix4>, String> {
    use serde_json::Value;
    let Value::Array(faces) = v else {
        return Err("expected a list of matrices, one per face".into());
    };
    let Some(face) = faces.first() else {
        return Ok(None);
    };
    let numbers = |list: &[Value]| -> Result<Vec<f64>, String> {
        list.iter()
            .map(|x| x.as_f64().ok_or_else(|| "expected numbers".to_string()))
            .collect()
    };
    let m = match face {
        Value::Object(o) => {
            for key in ["rows", "columns"] {
                if let Some(n) = o.get(key)
                    && n.as_u64() != Some(4)
                {
                    return Err(format!("{key}: {n}; expected 4 (a 4x4 matrix)"));
                }
            }
            let layout = match o.get("layout").map(|l| l.as_str()) {
                None | Some(Some("COLUMN_MAJOR")) => pose::Layout::ColumnMajor,
                Some(Some("ROW_MAJOR")) => pose::Layout::RowMajor,
                Some(_) => return Err("layout: expected \"COLUMN_MAJOR\" or \"ROW_MAJOR\"".into()),
            };
            let Some(Value::Array(data)) = o.get("data").or_else(|| o.get("packedData")) else {
                return Err("expected a \"data\" list of 16 numbers".into());
            };
            pose::matrix_from_flat(&numbers(data)?, layout)
        }
        Value::Array(rows) if rows.first().is_some_and(Value::is_array) => {
            let mut flat = Vec::with_capacity(16);
            for row in rows {
                let Value::Array(row) = row else {
                    return Err("expected 4 rows of 4 numbers".into());
                };
                if row.len() != 4 || rows.len() != 4 {
                    return Err(format!(
                        "expected 4 rows of 4 numbers, found {} rows (one of {})",
                        rows.len(),
                        row.len()
                    ));
                }
                flat.extend(numbers(row)?);
            }
            pose::matrix_from_flat(&flat, pose::Layout::RowMajor)
        }
        Value::Array(data) => pose::matrix_from_flat(&numbers(data)?, pose::Layout::ColumnMajor),
        _ => return Err("expected a matrix per face".into()),
    };
    m.map(Some).map_err(|e| e.to_string())
}

impl TrackReader for BlendshapeJsonReader {
    fn channels(&self) -> &[Channel] {
        &self.channels
    }

    fn clamped(&self) -> usize {
        self.clamped
    }

    fn next_sample(&mut self) -> Result<Option<Sample>, ReadError> {
        Ok(self.samples.next())
    }
}
