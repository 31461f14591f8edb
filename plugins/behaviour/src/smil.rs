//! A SMIL-Agent subset: the scripts Xface's XSmilAgent plays
//! (`corpus/behaviour/*.smil`), as one [`FapSource`].
//!
//! What is read (everything else is a [`Warning`] at its line:column, and
//! left out):
//! - `<par>` (children together; it lasts as long as its longest child) and
//!   `<seq>` (children one after another), with `begin` (a delay from where
//!   the element would start), `dur` and `end`; `system-language` (the
//!   language the speech of the element is spoken in, inherited).
//! - `<speech id=.. affect=..>` with text and `<mark id=../>`: the text is
//!   spoken by the caller's [`Speaker`], a segment between marks at a time,
//!   so that each mark's time is where the speech before it ended. The
//!   speech's own `affect` is not animated (Xface hands it to the voice);
//!   `file` (a recorded WAV) is not supported.
//! - `<speech-animation affect=.. content-id=.. content-begin=..
//!   content-end=.. fill=.. intensity=..>`: the affect as an MPEG-4
//!   expression (FAP 2) over the referenced speech, or between its marks;
//!   rising and falling over [`EXPRESSION_RISE_US`]; `fill="freeze"` holds
//!   it to the end of the script.
//! - `<action channel="alice-eyes"|"alice-head" action-type="turning"|"pointing"
//!   intensity=..>` with `<parameter>`s: eyes turning `LookLeft`,
//!   `LookRight`, `LookUp`, `LookDown` (FAPs 23-26, [`GAZE_TURN_DEGREES`]
//!   at intensity 1, a main-sequence saccade in and out), head turning the
//!   same (FAPs 48-50, [`HEAD_TURN_DEGREES`]) and head pointing with three
//!   parameters read as pitch, yaw and roll in degrees (our reading of
//!   Xface's `15 0 5`; Xface's player that read them is not public).
//!
//! Timing follows Xface's `VisitorTiming`: an element with `content-id`
//! takes its times from the speech (or its marks); one without, and without
//! `dur`, spans its parent.

use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::{Expression, FapFrame, FapMask};

use crate::expression::{EXPRESSION_INTENSITY, EXPRESSION_RISE_US};
use crate::life::saccade_duration_us;
use crate::rng::ease;

/// Eye rotation of a `turning` action at intensity 1, degrees.
pub const GAZE_TURN_DEGREES: f64 = 30.0;
/// Head rotation of a `turning` action at intensity 1, degrees.
pub const HEAD_TURN_DEGREES: f64 = 20.0;
/// How long the head takes to reach a pose and to leave it.
pub const HEAD_MOVE_US: i64 = 400_000;
/// The largest script read, bytes.
pub const MAX_SCRIPT_BYTES: usize = 1 << 20;
/// The most elements a script may have.
pub const MAX_ELEMENTS: usize = 10_000;
/// The longest a script may last (an hour), microseconds.
pub const MAX_SCRIPT_US: i64 = 3_600_000_000;

const DEG_AU: f64 = std::f64::consts::PI / 180.0 * 1e5;

/// Where in a script, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    /// Line.
    pub line: u32,
    /// Column (in characters).
    pub column: u32,
}

/// A malformed script: not XML, or a value that cannot be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{}:{}: {message}", at.line, at.column)]
pub struct SmilError {
    /// The script's name.
    pub file: String,
    /// Where.
    pub at: Position,
    /// What is wrong, and what was expected.
    pub message: String,
}

/// Something in a script that is left out.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// Where.
    pub at: Position,
    /// What, and why it is left out.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.at.line, self.at.column, self.message)
    }
}

/// An eye or head action's target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Both eyes to (yaw, pitch), degrees (FAPs 23-26; positive yaw to the
    /// face's left, positive pitch down).
    Eyes {
        /// Degrees.
        yaw: f64,
        /// Degrees.
        pitch: f64,
    },
    /// The head to (pitch, yaw, roll), degrees (FAPs 48-50).
    Head {
        /// Degrees.
        pitch: f64,
        /// Degrees.
        yaw: f64,
        /// Degrees.
        roll: f64,
    },
}

/// An expression or action in time.
#[derive(Clone, Debug, PartialEq)]
pub struct Timed<T> {
    /// Start, microseconds.
    pub begin_us: i64,
    /// End, microseconds (`i64::MAX` when frozen to the end).
    pub end_us: i64,
    /// What.
    pub what: T,
    /// Where in the script.
    pub at: Position,
}

/// An affect as an expression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affect {
    /// MPEG-4 expression, 1 joy ..= 6 surprise.
    pub expression: u8,
    /// 0..=1.
    pub intensity: f32,
}

/// The affect names understood and their MPEG-4 expressions. Xface's names
/// (`SmileOpen`, `Sad`, `Anger`, `sorry-for`) and the standard's.
pub const AFFECTS: &[(&str, u8)] = &[
    ("joy", 1),
    ("happy", 1),
    ("happy-for", 1),
    ("smile", 1),
    ("smileopen", 1),
    ("smileclosed", 1),
    ("sadness", 2),
    ("sad", 2),
    ("sorry-for", 2),
    ("anger", 3),
    ("angry", 3),
    ("fear", 4),
    ("fears", 4),
    ("disgust", 5),
    ("surprise", 6),
    ("surprised", 6),
];

/// The expression of an affect name, in any case.
pub fn affect_expression(name: &str) -> Option<u8> {
    let key = name.trim().to_ascii_lowercase();
    AFFECTS.iter().find(|(n, _)| *n == key).map(|&(_, e)| e)
}

/// What a speech says, as the script has it.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeechText {
    /// The speech's `id`.
    pub id: Option<String>,
    /// Segments: the marks before each piece of text, and the text
    /// (whitespace collapsed); the last segment may have marks and no text.
    pub segments: Vec<(Vec<String>, String)>,
    /// The language (`system-language`), if any.
    pub language: Option<String>,
    /// Where.
    pub at: Position,
}

/// What a [`Speaker`] said: frames from time 0 at the rate asked, and the
/// sound.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Spoken {
    /// Frames, from time 0.
    pub frames: Vec<FapFrame>,
    /// The sound, if the speaker makes any.
    pub audio: Option<Audio>,
}

impl Spoken {
    /// Every frame of `source` and its sound; `wait` is called on each
    /// `Pending` (a caller sleeps a little there). At most `max_frames`.
    pub fn collect(
        source: &mut dyn FapSource,
        max_frames: usize,
        wait: &mut dyn FnMut(),
    ) -> Result<Spoken, SourceError> {
        let mut frames = Vec::new();
        loop {
            match source.pull()? {
                Pull::Frame(f) => {
                    if frames.len() >= max_frames {
                        return Err(SourceError::failed(format!(
                            "the speech is longer than {max_frames} frames"
                        )));
                    }
                    frames.push(f)
                }
                Pull::Pending => wait(),
                Pull::End => break,
            }
        }
        Ok(Spoken {
            frames,
            audio: source.audio()?,
        })
    }

    /// How long it lasts: to its last frame plus one period, or the end of
    /// its sound if later.
    pub fn duration_us(&self, period_us: i64) -> i64 {
        let frames = self.frames.last().map_or(0, |f| f.time_us + period_us);
        let sound = match &self.audio {
            Some(Audio::Pcm {
                sample_rate,
                channels,
                samples,
            }) if *sample_rate > 0 && *channels > 0 => {
                (samples.len() as i64 / i64::from(*channels)) * 1_000_000 / i64::from(*sample_rate)
            }
            _ => 0,
        };
        frames.max(sound)
    }
}

/// The text-to-speech a script's speech goes through, supplied by the
/// caller (the command loads the fap-espeak plugin for it).
pub trait Speaker {
    /// Says `text` (plain text, one segment of a speech) in `language` (the
    /// script's `system-language`, e.g. `english`, if any) at `fps`.
    fn speak(
        &mut self,
        text: &str,
        language: Option<&str>,
        fps: f64,
    ) -> Result<Spoken, SourceError>;
}

#[derive(Clone, Debug)]
enum Kind {
    Par,
    Seq,
    Speech(SpeechText),
    Animation {
        affect: Option<Affect>,
        content: Content,
        freeze: bool,
    },
    Action {
        target: Option<Target>,
        content: Content,
    },
}

#[derive(Clone, Debug, Default)]
struct Content {
    id: Option<String>,
    begin: Option<String>,
    end: Option<String>,
}

#[derive(Clone, Debug)]
struct Node {
    kind: Kind,
    begin_us: i64,
    dur_us: Option<i64>,
    end_us: Option<i64>,
    children: Vec<Node>,
    at: Position,
}

/// A parsed script, not yet timed (timing needs the speech).
#[derive(Clone, Debug)]
pub struct Script {
    name: String,
    root: Node,
    warnings: Vec<Warning>,
}

fn position(doc: &roxmltree::Document, pos: usize) -> Position {
    let p = doc.text_pos_at(pos);
    Position {
        line: p.row,
        column: p.col,
    }
}

/// A SMIL clock value: `2s`, `1.5s`, `500ms`, `2` (seconds), `0:02.5`.
fn parse_time(text: &str) -> Option<i64> {
    let t = text.trim();
    let (number, scale) = if let Some(n) = t.strip_suffix("ms") {
        (n, 1e3)
    } else if let Some(n) = t.strip_suffix('s') {
        (n, 1e6)
    } else if t.contains(':') {
        let mut total = 0.0;
        for part in t.split(':') {
            let v: f64 = part.trim().parse().ok()?;
            if !v.is_finite() || v < 0.0 {
                return None;
            }
            total = total * 60.0 + v;
        }
        return (total * 1e6 <= MAX_SCRIPT_US as f64).then(|| (total * 1e6).round() as i64);
    } else {
        (t, 1e6)
    };
    let v: f64 = number.trim().parse().ok()?;
    let us = v * scale;
    (v.is_finite() && v >= 0.0 && us <= MAX_SCRIPT_US as f64).then(|| us.round() as i64)
}

const KNOWN_ATTRIBUTES: &[(&str, &[&str])] = &[
    (
        "par",
        &["begin", "dur", "end", "system-language", "channel", "id"],
    ),
    (
        "seq",
        &["begin", "dur", "end", "system-language", "channel", "id"],
    ),
    (
        "speech",
        &[
            "begin",
            "dur",
            "end",
            "system-language",
            "channel",
            "id",
            "affect",
            "type",
            "file",
        ],
    ),
    ("mark", &["id"]),
    (
        "speech-animation",
        &[
            "begin",
            "dur",
            "end",
            "channel",
            "id",
            "affect",
            "content-id",
            "content-begin",
            "content-end",
            "fill",
            "intensity",
        ],
    ),
    (
        "action",
        &[
            "begin",
            "dur",
            "end",
            "channel",
            "id",
            "action-type",
            "intensity",
            "content-id",
            "content-begin",
            "content-end",
            "fill",
        ],
    ),
    ("parameter", &[]),
];

struct Reader<'a, 'input> {
    name: &'a str,
    doc: &'a roxmltree::Document<'input>,
    warnings: Vec<Warning>,
    elements: usize,
}

impl Reader<'_, '_> {
    fn at(&self, node: roxmltree::Node) -> Position {
        position(self.doc, node.range().start)
    }

    fn warn(&mut self, at: Position, message: String) {
        self.warnings.push(Warning { at, message });
    }

    fn error(&self, node: roxmltree::Node, message: String) -> SmilError {
        SmilError {
            file: self.name.to_string(),
            at: self.at(node),
            message,
        }
    }

    fn attribute_position(&self, node: roxmltree::Node, name: &str) -> Position {
        node.attribute_node(name)
            .map(|a| position(self.doc, a.range().start))
            .unwrap_or_else(|| self.at(node))
    }

    fn time(&self, node: roxmltree::Node, name: &str) -> Result<Option<i64>, SmilError> {
        let Some(v) = node.attribute(name) else {
            return Ok(None);
        };
        parse_time(v).map(Some).ok_or_else(|| SmilError {
            file: self.name.to_string(),
            at: self.attribute_position(node, name),
            message: format!(
                "`{name}` is `{}`: expected a clock value such as 2s, 500ms or 1.5 (at most an hour)",
                mpeg4_fap::quote::quote(v)
            ),
        })
    }

    fn intensity(&self, node: roxmltree::Node) -> Result<f64, SmilError> {
        let Some(v) = node.attribute("intensity") else {
            return Ok(1.0);
        };
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && (0.0..=1.0).contains(x))
            .ok_or_else(|| SmilError {
                file: self.name.to_string(),
                at: self.attribute_position(node, "intensity"),
                message: format!(
                    "`intensity` is `{}`: expected a number in 0..=1",
                    mpeg4_fap::quote::quote(v)
                ),
            })
    }

    fn content(node: roxmltree::Node) -> Content {
        Content {
            id: node.attribute("content-id").map(str::to_string),
            begin: node.attribute("content-begin").map(str::to_string),
            end: node.attribute("content-end").map(str::to_string),
        }
    }

    fn check_attributes(&mut self, node: roxmltree::Node, tag: &str) {
        let known = KNOWN_ATTRIBUTES
            .iter()
            .find(|(t, _)| *t == tag)
            .map_or(&[][..], |(_, a)| *a);
        for a in node.attributes() {
            if !known.contains(&a.name()) {
                let at = position(self.doc, a.range().start);
                self.warn(
                    at,
                    format!(
                        "attribute `{}` of <{tag}> is not supported; left out",
                        mpeg4_fap::quote::quote(a.name())
                    ),
                );
            }
        }
    }

    fn element(
        &mut self,
        node: roxmltree::Node,
        language: Option<&str>,
    ) -> Result<Option<Node>, SmilError> {
        self.elements += 1;
        if self.elements > MAX_ELEMENTS {
            return Err(self.error(
                node,
                format!("more than {MAX_ELEMENTS} elements: a script has fewer"),
            ));
        }
        let tag = node.tag_name().name();
        let at = self.at(node);
        let known = KNOWN_ATTRIBUTES.iter().any(|(t, _)| *t == tag);
        if !known || tag == "mark" || tag == "parameter" {
            let what = if known {
                format!("<{tag}> outside the element it belongs in")
            } else {
                format!(
                    "unknown element <{}> (the subset: par, seq, speech, mark, speech-animation, action, parameter)",
                    mpeg4_fap::quote::quote(tag)
                )
            };
            self.warn(at, format!("{what}; left out"));
            return Ok(None);
        }
        self.check_attributes(node, tag);
        let language = node.attribute("system-language").or(language);
        let begin_us = self.time(node, "begin")?.unwrap_or(0);
        let dur_us = self.time(node, "dur")?;
        let end_us = self.time(node, "end")?;
        let kind = match tag {
            "par" | "seq" => {
                let mut children = Vec::new();
                for child in node.children() {
                    if child.is_element() {
                        if let Some(c) = self.element(child, language)? {
                            children.push(c);
                        }
                    } else if child.is_text() && !child.text().unwrap_or("").trim().is_empty() {
                        let at = self.at(child);
                        self.warn(at, format!("text in <{tag}> is not spoken; left out"));
                    }
                }
                return Ok(Some(Node {
                    kind: if tag == "par" { Kind::Par } else { Kind::Seq },
                    begin_us,
                    dur_us,
                    end_us,
                    children,
                    at,
                }));
            }
            "speech" => {
                if node.attribute("file").is_some() {
                    let p = self.attribute_position(node, "file");
                    self.warn(
                        p,
                        "speech from a recorded file (`file`) is not supported: only text is spoken"
                            .to_string(),
                    );
                }
                let mut segments: Vec<(Vec<String>, String)> = vec![(Vec::new(), String::new())];
                for child in node.children() {
                    if child.is_text() {
                        let text = child.text().unwrap_or("");
                        let last = &mut segments.last_mut().expect("one segment at least").1;
                        for word in text.split_whitespace() {
                            if !last.is_empty() {
                                last.push(' ');
                            }
                            last.push_str(word);
                        }
                    } else if child.is_element() {
                        self.elements += 1;
                        if child.tag_name().name() == "mark" {
                            self.check_attributes(child, "mark");
                            let Some(id) = child.attribute("id") else {
                                let p = self.at(child);
                                self.warn(p, "<mark> without `id`; left out".to_string());
                                continue;
                            };
                            if !segments.last().expect("one segment").1.is_empty() {
                                segments.push((Vec::new(), String::new()));
                            }
                            segments
                                .last_mut()
                                .expect("one segment")
                                .0
                                .push(id.to_string());
                        } else {
                            let p = self.at(child);
                            self.warn(
                                p,
                                format!(
                                    "<{}> in <speech> is not supported (only text and <mark>); left out",
                                    mpeg4_fap::quote::quote(child.tag_name().name())
                                ),
                            );
                        }
                    }
                }
                Kind::Speech(SpeechText {
                    id: node.attribute("id").map(str::to_string),
                    segments,
                    language: language.map(str::to_string),
                    at,
                })
            }
            "speech-animation" => {
                let intensity = self.intensity(node)?;
                let affect = match node.attribute("affect") {
                    None => None,
                    Some(name) => match affect_expression(name) {
                        Some(expression) => Some(Affect {
                            expression,
                            intensity: intensity as f32,
                        }),
                        None => {
                            let p = self.attribute_position(node, "affect");
                            self.warn(
                                p,
                                format!(
                                    "affect `{}` is not one this subset shows (joy/SmileOpen, sadness/Sad/sorry-for, anger, fear, disgust, surprise); left out",
                                    mpeg4_fap::quote::quote(name)
                                ),
                            );
                            None
                        }
                    },
                };
                Kind::Animation {
                    affect,
                    content: Self::content(node),
                    freeze: node.attribute("fill") == Some("freeze"),
                }
            }
            "action" => {
                let intensity = self.intensity(node)?;
                let params: Vec<(String, roxmltree::Node)> = node
                    .children()
                    .filter(|c| c.is_element())
                    .filter_map(|c| {
                        if c.tag_name().name() == "parameter" {
                            Some((c.text().unwrap_or("").trim().to_string(), c))
                        } else {
                            let p = self.at(c);
                            self.warn(
                                p,
                                format!(
                                    "<{}> in <action> is not supported (only <parameter>); left out",
                                    mpeg4_fap::quote::quote(c.tag_name().name())
                                ),
                            );
                            None
                        }
                    })
                    .collect();
                self.elements += params.len();
                let channel = node.attribute("channel").unwrap_or("");
                let action_type = node.attribute("action-type").unwrap_or("");
                let target = self.target(node, channel, action_type, &params, intensity)?;
                Kind::Action {
                    target,
                    content: Self::content(node),
                }
            }
            _ => unreachable!("the known tags are matched above"),
        };
        // Speech and actions have no children elements of their own to time.
        Ok(Some(Node {
            kind,
            begin_us,
            dur_us,
            end_us,
            children: Vec::new(),
            at,
        }))
    }

    fn target(
        &mut self,
        node: roxmltree::Node,
        channel: &str,
        action_type: &str,
        params: &[(String, roxmltree::Node)],
        intensity: f64,
    ) -> Result<Option<Target>, SmilError> {
        let at = self.at(node);
        let eyes = channel.ends_with("-eyes") || channel == "eyes";
        let head = channel.ends_with("-head") || channel == "head";
        if !eyes && !head {
            self.warn(
                at,
                format!(
                    "action channel `{}` is not one this subset moves (…-eyes, …-head); left out",
                    mpeg4_fap::quote::quote(channel)
                ),
            );
            return Ok(None);
        }
        match action_type {
            "turning" => {
                let Some((name, p)) = params.first() else {
                    self.warn(
                        at,
                        "a turning action without a <parameter>; left out".to_string(),
                    );
                    return Ok(None);
                };
                let (x, y) = match name.to_ascii_lowercase().as_str() {
                    "lookleft" => (1.0, 0.0),
                    "lookright" => (-1.0, 0.0),
                    "lookup" => (0.0, -1.0),
                    "lookdown" => (0.0, 1.0),
                    _ => {
                        let at = self.at(*p);
                        self.warn(
                            at,
                            format!(
                                "turning `{}` is not LookLeft, LookRight, LookUp or LookDown; left out",
                                mpeg4_fap::quote::quote(name)
                            ),
                        );
                        return Ok(None);
                    }
                };
                Ok(Some(if eyes {
                    let a = GAZE_TURN_DEGREES * intensity;
                    Target::Eyes {
                        yaw: x * a,
                        pitch: y * a,
                    }
                } else {
                    let a = HEAD_TURN_DEGREES * intensity;
                    Target::Head {
                        pitch: y * a,
                        yaw: x * a,
                        roll: 0.0,
                    }
                }))
            }
            "pointing" if head => {
                if params.len() != 3 {
                    self.warn(
                        at,
                        format!(
                            "a head pointing action takes 3 parameters (pitch, yaw, roll in degrees), not {}; left out",
                            params.len()
                        ),
                    );
                    return Ok(None);
                }
                let mut v = [0.0; 3];
                for (slot, (text, p)) in v.iter_mut().zip(params) {
                    *slot = text
                        .parse::<f64>()
                        .ok()
                        .filter(|d| d.is_finite() && d.abs() <= 90.0)
                        .ok_or_else(|| {
                            self.error(
                                *p,
                                format!(
                                    "parameter `{}` is not an angle in degrees (-90..=90)",
                                    mpeg4_fap::quote::quote(text)
                                ),
                            )
                        })?;
                }
                Ok(Some(Target::Head {
                    pitch: v[0] * intensity,
                    yaw: v[1] * intensity,
                    roll: v[2] * intensity,
                }))
            }
            other => {
                self.warn(
                    at,
                    format!(
                        "action-type `{}` on `{}` is not supported (turning; pointing on the head); left out",
                        mpeg4_fap::quote::quote(other),
                        mpeg4_fap::quote::quote(channel)
                    ),
                );
                Ok(None)
            }
        }
    }
}

impl Script {
    /// Parses `text` (named `name` in messages). Malformed XML, or a time,
    /// intensity or angle that cannot be read, is an error at its
    /// line:column; what the subset does not hold is a warning.
    pub fn parse(text: &str, name: &str) -> Result<Script, SmilError> {
        let fail = |at: Position, message: String| SmilError {
            file: name.to_string(),
            at,
            message,
        };
        if text.len() > MAX_SCRIPT_BYTES {
            return Err(fail(
                Position { line: 1, column: 1 },
                format!("the script is larger than {MAX_SCRIPT_BYTES} bytes"),
            ));
        }
        let options = roxmltree::ParsingOptions {
            allow_dtd: false,
            nodes_limit: (MAX_ELEMENTS as u32) * 4,
            ..roxmltree::ParsingOptions::default()
        };
        let doc = roxmltree::Document::parse_with_options(text, options).map_err(|e| {
            let p = e.pos();
            fail(
                Position {
                    line: p.row,
                    column: p.col,
                },
                format!("not well-formed XML: {e}"),
            )
        })?;
        let mut reader = Reader {
            name,
            doc: &doc,
            warnings: Vec::new(),
            elements: 0,
        };
        let root_el = doc.root_element();
        let root = match root_el.tag_name().name() {
            "par" | "seq" => reader.element(root_el, None)?,
            "smil" | "body" => {
                // A wrapper: its children in sequence.
                let mut children = Vec::new();
                for c in root_el.children().filter(|c| c.is_element()) {
                    if let Some(n) = reader.element(c, None)? {
                        children.push(n);
                    }
                }
                Some(Node {
                    kind: Kind::Seq,
                    begin_us: 0,
                    dur_us: None,
                    end_us: None,
                    children,
                    at: reader.at(root_el),
                })
            }
            _ => reader.element(root_el, None)?,
        };
        let root = root.unwrap_or(Node {
            kind: Kind::Seq,
            begin_us: 0,
            dur_us: None,
            end_us: None,
            children: Vec::new(),
            at: Position { line: 1, column: 1 },
        });
        Ok(Script {
            name: name.to_string(),
            root,
            warnings: reader.warnings,
        })
    }

    /// The name given to [`parse`](Script::parse).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What was left out, in document order.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// Every speech of the script, in document order.
    pub fn speeches(&self) -> Vec<&SpeechText> {
        fn walk<'a>(n: &'a Node, out: &mut Vec<&'a SpeechText>) {
            if let Kind::Speech(s) = &n.kind {
                out.push(s);
            }
            n.children.iter().for_each(|c| walk(c, out));
        }
        let mut out = Vec::new();
        walk(&self.root, &mut out);
        out
    }

    /// Times the script: speaks every speech through `speaker` at `fps`,
    /// then places marks, expressions and actions.
    pub fn schedule(&self, speaker: &mut dyn Speaker, fps: f64) -> Result<Schedule, SourceError> {
        let (fps_num, fps_den) = StreamInfo::fps_fraction(fps)
            .filter(|_| fps <= 1000.0)
            .ok_or_else(|| {
                SourceError::InvalidConfig(format!("`fps` {fps} is not in (0, 1000]"))
            })?;
        let period_us = 1_000_000 * i64::from(fps_den) / i64::from(fps_num);
        let mut s = Scheduler {
            speaker,
            fps,
            period_us,
            out: Schedule {
                fps_num,
                fps_den,
                ..Schedule::default()
            },
            pending: Vec::new(),
            warnings: self.warnings.clone(),
        };
        let end = s.layout(&self.root, 0)?;
        let Scheduler {
            mut out,
            pending,
            mut warnings,
            ..
        } = s;
        // Elements that take their times from a speech or its marks.
        for p in pending {
            let Some(id) = &p.content.id else { continue };
            let Some(speech) = out.speeches.iter().find(|s| s.id.as_deref() == Some(id)) else {
                warnings.push(Warning {
                    at: p.at,
                    message: format!(
                        "content-id `{}` names no speech of the script; left out",
                        mpeg4_fap::quote::quote(id)
                    ),
                });
                continue;
            };
            let mut mark = |name: &Option<String>, default: i64| match name {
                None => default,
                Some(m) => match speech.marks.iter().find(|(n, _)| n == m) {
                    Some(&(_, t)) => t,
                    None => {
                        warnings.push(Warning {
                            at: p.at,
                            message: format!(
                                "mark `{}` is not in speech `{}`; the speech's own time is used",
                                mpeg4_fap::quote::quote(m),
                                mpeg4_fap::quote::quote(id)
                            ),
                        });
                        default
                    }
                },
            };
            let begin = mark(&p.content.begin, speech.begin_us);
            let end = mark(&p.content.end, speech.end_us).max(begin);
            p.place(&mut out, begin, end);
        }
        let last = out
            .affects
            .iter()
            .map(|a| a.end_us)
            .chain(out.actions.iter().map(|a| a.end_us))
            .filter(|&e| e != i64::MAX)
            .fold(end, i64::max);
        out.end_us = last.min(MAX_SCRIPT_US);
        out.warnings = warnings;
        Ok(out)
    }
}

/// An element waiting for its times.
struct PendingItem {
    kind: Kind,
    content: Content,
    at: Position,
}

impl PendingItem {
    fn place(&self, out: &mut Schedule, begin_us: i64, end_us: i64) {
        match &self.kind {
            Kind::Animation {
                affect: Some(a),
                freeze,
                ..
            } => out.affects.push(Timed {
                begin_us,
                end_us: if *freeze { i64::MAX } else { end_us },
                what: *a,
                at: self.at,
            }),
            Kind::Action {
                target: Some(t), ..
            } => out.actions.push(Timed {
                begin_us,
                end_us,
                what: *t,
                at: self.at,
            }),
            _ => {}
        }
    }
}

struct Scheduler<'a> {
    speaker: &'a mut dyn Speaker,
    fps: f64,
    period_us: i64,
    out: Schedule,
    pending: Vec<PendingItem>,
    warnings: Vec<Warning>,
}

impl Scheduler<'_> {
    /// Lays `node` out from `start`; returns its end.
    fn layout(&mut self, node: &Node, start: i64) -> Result<i64, SourceError> {
        let begin = start.saturating_add(node.begin_us).min(MAX_SCRIPT_US);
        let own_end = |natural: i64| -> i64 {
            let by_dur = node.dur_us.map(|d| begin.saturating_add(d));
            let by_end = node.end_us.map(|e| start.saturating_add(e));
            match (by_dur, by_end) {
                (Some(d), Some(e)) => d.min(e),
                (Some(d), None) => d,
                (None, Some(e)) => e.max(begin),
                (None, None) => natural,
            }
            .min(MAX_SCRIPT_US)
        };
        match &node.kind {
            Kind::Par | Kind::Seq => {
                let seq = matches!(node.kind, Kind::Seq);
                let mut cursor = begin;
                let mut end = begin;
                let mut spanning = Vec::new();
                for child in &node.children {
                    let from = if seq { cursor } else { begin };
                    let spans = matches!(child.kind, Kind::Animation { .. } | Kind::Action { .. })
                        && child.dur_us.is_none()
                        && child.end_us.is_none();
                    let has_content = match &child.kind {
                        Kind::Animation { content, .. } | Kind::Action { content, .. } => {
                            content.id.is_some()
                        }
                        _ => false,
                    };
                    if spans && !has_content {
                        spanning.push((child, from.saturating_add(child.begin_us)));
                        continue;
                    }
                    let e = self.layout(child, from)?;
                    cursor = e;
                    end = end.max(e);
                }
                let end = own_end(end);
                for (child, from) in spanning {
                    if let Kind::Animation { content, .. } | Kind::Action { content, .. } =
                        &child.kind
                    {
                        PendingItem {
                            kind: child.kind.clone(),
                            content: content.clone(),
                            at: child.at,
                        }
                        .place(&mut self.out, from.min(end), end);
                    }
                }
                Ok(end)
            }
            Kind::Speech(text) => {
                let mut t = begin;
                let mut marks = Vec::new();
                let mut frames = Vec::new();
                let mut audio: Vec<(i64, Audio)> = Vec::new();
                for (names, words) in &text.segments {
                    marks.extend(names.iter().map(|n| (n.clone(), t)));
                    if words.is_empty() {
                        continue;
                    }
                    let spoken = self
                        .speaker
                        .speak(words, text.language.as_deref(), self.fps)?;
                    let d = spoken.duration_us(self.period_us);
                    for mut f in spoken.frames {
                        f.time_us = f.time_us.saturating_add(t);
                        frames.push(f);
                    }
                    if let Some(a) = spoken.audio {
                        audio.push((t, a));
                    }
                    t = t.saturating_add(d).min(MAX_SCRIPT_US);
                }
                let end = own_end(t);
                self.out.speeches.push(TimedSpeech {
                    id: text.id.clone(),
                    begin_us: begin,
                    end_us: end,
                    marks,
                    frames,
                    audio,
                    at: text.at,
                });
                Ok(end)
            }
            Kind::Animation { content, .. } | Kind::Action { content, .. } => {
                let item = PendingItem {
                    kind: node.kind.clone(),
                    content: content.clone(),
                    at: node.at,
                };
                if content.id.is_some() {
                    // Timed from its speech once every speech is placed;
                    // in a seq it takes no time of its own.
                    self.pending.push(item);
                    Ok(begin)
                } else {
                    let end = own_end(begin);
                    item.place(&mut self.out, begin, end);
                    Ok(end)
                }
            }
        }
    }
}

/// A speech placed in time.
#[derive(Clone, Debug, PartialEq)]
pub struct TimedSpeech {
    /// Its `id`.
    pub id: Option<String>,
    /// Start, microseconds.
    pub begin_us: i64,
    /// End, microseconds.
    pub end_us: i64,
    /// Each mark and its time.
    pub marks: Vec<(String, i64)>,
    /// The speaker's frames, at their times in the script.
    pub frames: Vec<FapFrame>,
    /// The sound of each segment and its start.
    pub audio: Vec<(i64, Audio)>,
    /// Where in the script.
    pub at: Position,
}

/// A timed script: speech, expressions and actions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schedule {
    /// Speeches in document order.
    pub speeches: Vec<TimedSpeech>,
    /// Expressions from `speech-animation` affects.
    pub affects: Vec<Timed<Affect>>,
    /// Eye and head actions.
    pub actions: Vec<Timed<Target>>,
    /// The end of the script, microseconds.
    pub end_us: i64,
    /// What was left out.
    pub warnings: Vec<Warning>,
    fps_num: u32,
    fps_den: u32,
}

/// Rise-hold-fall weight of `[begin, end)` at `t` over `ramp`.
fn envelope(t: i64, begin: i64, end: i64, ramp: i64) -> f64 {
    if t < begin {
        return 0.0;
    }
    let rise = ease((t - begin) as f64 / ramp.max(1) as f64);
    if end == i64::MAX || t < end {
        return rise;
    }
    // It falls from where it had risen to.
    let risen = ease((end - begin) as f64 / ramp.max(1) as f64);
    risen * (1.0 - ease((t - end) as f64 / ramp.max(1) as f64))
}

impl Schedule {
    /// The frame at `time_us`: the speech's frame in force, FAP 2 from the
    /// affects (when the script has any), FAPs 23-26 and 48-50 from the
    /// actions (when it has any).
    pub fn frame_at(&self, time_us: i64) -> FapFrame {
        let mut f = FapFrame {
            time_us,
            ..FapFrame::default()
        };
        for s in &self.speeches {
            let i = s.frames.partition_point(|x| x.time_us <= time_us);
            if time_us >= s.begin_us
                && time_us < s.end_us
                && let Some(x) = i.checked_sub(1).and_then(|i| s.frames.get(i))
            {
                f.mask = x.mask;
                f.values = x.values;
                f.viseme = x.viseme;
                f.expression = x.expression;
            }
        }
        f.time_us = time_us;
        if !self.affects.is_empty() {
            let mut levels: Vec<(u8, f32)> = Vec::new();
            for a in &self.affects {
                let w = envelope(time_us, a.begin_us, a.end_us, EXPRESSION_RISE_US) as f32;
                if w > 0.0 {
                    levels.push((a.what.expression, w * a.what.intensity));
                }
            }
            levels.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            let level = |w: f32| (w.min(1.0) * EXPRESSION_INTENSITY * 63.0).round() as u8;
            let (s1, i1) = levels.first().map_or((0, 0), |&(e, w)| (e, level(w)));
            let (s2, i2) = levels.get(1).map_or((0, 0), |&(e, w)| (e, level(w)));
            f.expression = Expression {
                select1: s1,
                intensity1: i1,
                select2: s2,
                intensity2: i2,
                ..Expression::default()
            };
            f.mask.set(2, true);
        }
        let (mut eyes, mut head) = (None::<[f64; 2]>, None::<[f64; 3]>);
        for a in &self.actions {
            match a.what {
                Target::Eyes { yaw, pitch } => {
                    let ramp = saccade_duration_us(yaw.hypot(pitch));
                    let w = envelope(time_us, a.begin_us, a.end_us, ramp);
                    let e = eyes.get_or_insert([0.0; 2]);
                    e[0] += yaw * w;
                    e[1] += pitch * w;
                }
                Target::Head { pitch, yaw, roll } => {
                    let w = envelope(time_us, a.begin_us, a.end_us, HEAD_MOVE_US);
                    let h = head.get_or_insert([0.0; 3]);
                    h[0] += pitch * w;
                    h[1] += yaw * w;
                    h[2] += roll * w;
                }
            }
        }
        // Numbers 3..=68: `set` cannot fail.
        if let Some([yaw, pitch]) = eyes {
            for (n, v) in [(23, yaw), (24, yaw), (25, pitch), (26, pitch)] {
                let _ = f.set(n, (v * DEG_AU) as f32);
            }
        }
        if let Some(h) = head {
            for (n, v) in (48..=50).zip(h) {
                let _ = f.set(n, (v * DEG_AU) as f32);
            }
        }
        f
    }

    /// The FAPs the script drives besides its speech's.
    pub fn mask(&self) -> FapMask {
        let mut m = FapMask::default();
        if !self.affects.is_empty() {
            m.set(2, true);
        }
        for a in &self.actions {
            let r = match a.what {
                Target::Eyes { .. } => 23..=26,
                Target::Head { .. } => 48..=50,
            };
            r.for_each(|n| m.set(n, true));
        }
        m
    }

    /// The speeches' sound as one track from time 0 (silence between), when
    /// every segment gave 16-bit PCM at one rate and channel count.
    pub fn audio(&self) -> Option<Audio> {
        let mut format = None;
        let mut total = 0usize;
        for (start, a) in self.speeches.iter().flat_map(|s| &s.audio) {
            let Audio::Pcm {
                sample_rate,
                channels,
                samples,
            } = a
            else {
                return None;
            };
            if *sample_rate == 0
                || *channels == 0
                || format.is_some_and(|f| f != (*sample_rate, *channels))
            {
                return None;
            }
            format = Some((*sample_rate, *channels));
            let offset = (*start as i128 * i128::from(*sample_rate) / 1_000_000) as usize
                * usize::from(*channels);
            total = total.max(offset + samples.len());
        }
        let (sample_rate, channels) = format?;
        let mut out = vec![0i16; total];
        for (start, a) in self.speeches.iter().flat_map(|s| &s.audio) {
            if let Audio::Pcm { samples, .. } = a {
                let offset = (*start as i128 * i128::from(sample_rate) / 1_000_000) as usize
                    * usize::from(channels);
                for (o, s) in out[offset..].iter_mut().zip(samples) {
                    *o = o.saturating_add(*s);
                }
            }
        }
        Some(Audio::Pcm {
            sample_rate,
            channels,
            samples: out,
        })
    }
}

/// A timed script as a [`FapSource`]: frames to the end of the script and
/// its last expression's fall; exact seeking.
pub struct SmilSource {
    schedule: Schedule,
    frame: u64,
    frames: u64,
}

impl SmilSource {
    /// Plays `schedule`.
    pub fn new(schedule: Schedule) -> SmilSource {
        let period = 1_000_000 * u128::from(schedule.fps_den);
        let mut tail = schedule.end_us;
        if !schedule.affects.is_empty() || !schedule.actions.is_empty() {
            tail = tail.saturating_add(EXPRESSION_RISE_US.max(HEAD_MOVE_US));
        }
        let frames = (tail.max(0) as u128 * u128::from(schedule.fps_num)).div_ceil(period) as u64;
        SmilSource {
            schedule,
            frame: 0,
            frames: frames.max(1),
        }
    }

    /// Parses, times and plays `text` (named `name`) with `speaker` at
    /// `fps`. A malformed script is [`SourceError::Malformed`] with its
    /// [`SmilError`].
    pub fn load(
        text: &str,
        name: &str,
        speaker: &mut dyn Speaker,
        fps: f64,
    ) -> Result<SmilSource, SourceError> {
        let script = Script::parse(text, name).map_err(SourceError::malformed)?;
        Ok(SmilSource::new(script.schedule(speaker, fps)?))
    }

    /// The timed script.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// What was left out of the script.
    pub fn warnings(&self) -> &[Warning] {
        &self.schedule.warnings
    }

    fn time_of(&self, frame: u64) -> i64 {
        (u128::from(frame) * 1_000_000 * u128::from(self.schedule.fps_den)
            / u128::from(self.schedule.fps_num)) as i64
    }
}

impl FapSource for SmilSource {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: self.schedule.fps_num,
            fps_den: self.schedule.fps_den,
            duration_us: Some(self.time_of(self.frames)),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.frame >= self.frames {
            return Ok(Pull::End);
        }
        let t = self.time_of(self.frame);
        self.frame += 1;
        Ok(Pull::Frame(self.schedule.frame_at(t)))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let per = 1_000_000 * u128::from(self.schedule.fps_den);
        self.frame =
            (time_us.max(0) as u128 * u128::from(self.schedule.fps_num)).div_ceil(per) as u64;
        Ok(())
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        Ok(self.schedule.audio())
    }
}

fn default_fps() -> f64 {
    25.0
}

/// How `facekit play --source smil --config` names a script.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmilConfig {
    /// The script (absent when the script is the `--source` itself).
    #[serde(default)]
    pub path: Option<std::path::PathBuf>,
    /// Frames a second.
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// The voice every speech is spoken in, over the script's
    /// `system-language`.
    #[serde(default)]
    pub voice: Option<String>,
    /// Words a minute, for the speaker.
    #[serde(default)]
    pub rate: Option<u32>,
}

impl SmilConfig {
    /// Parses a configuration (`{}` gives the defaults).
    pub fn parse(json: &str) -> Result<SmilConfig, SourceError> {
        let c: SmilConfig =
            serde_json::from_str(json).map_err(|e| SourceError::InvalidConfig(e.to_string()))?;
        if !(c.fps.is_finite() && c.fps > 0.0 && c.fps <= 1000.0) {
            return Err(SourceError::InvalidConfig(format!(
                "`fps` {} is not in (0, 1000]",
                c.fps
            )));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_values() {
        assert_eq!(parse_time("2s"), Some(2_000_000));
        assert_eq!(parse_time(" 1.5s"), Some(1_500_000));
        assert_eq!(parse_time("500ms"), Some(500_000));
        assert_eq!(parse_time("3"), Some(3_000_000));
        assert_eq!(parse_time("1:02.5"), Some(62_500_000));
        for bad in ["", "s", "-1s", "two", "1e9s", "NaNs"] {
            assert_eq!(parse_time(bad), None, "{bad}");
        }
    }

    #[test]
    fn configurations_are_checked() {
        let c = SmilConfig::parse(r#"{"path": "a.smil", "voice": "it"}"#).unwrap();
        assert_eq!((c.fps, c.voice.as_deref()), (25.0, Some("it")));
        for bad in [r#"{"fps": 0}"#, r#"{"fps": 5000}"#, r#"{"colour": 1}"#, "{"] {
            assert!(
                matches!(SmilConfig::parse(bad), Err(SourceError::InvalidConfig(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn affects_are_expressions() {
        assert_eq!(affect_expression("SmileOpen"), Some(1));
        assert_eq!(affect_expression("sorry-for"), Some(2));
        assert_eq!(affect_expression("Anger"), Some(3));
        assert_eq!(affect_expression("bored"), None);
    }
}
