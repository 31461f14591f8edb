//! Rhubarb Lip Sync's TSV, XML and JSON exports.

use std::io::BufRead;

use super::lines::{Lines, line_reader, seconds_us, tabs};
use super::{Located, ReadError, array_object_positions, json_error};
use crate::track::TimedPhoneme;

/// Reads Rhubarb's TSV export (`-f tsv`): `seconds TAB shape` a line, each
/// cue lasting until the next; the last line is the end of the sound (its
/// cue has no length). Shapes are [`crate::Alphabet::Rhubarb`] names; times
/// must not decrease.
pub struct RhubarbTsvReader<R> {
    lines: Lines<R>,
    pending: Option<Located<TimedPhoneme>>,
    ended: bool,
}

impl<R: BufRead> RhubarbTsvReader<R> {
    /// Reads `reader`, naming it `file` in errors.
    pub fn new(reader: R, file: &str) -> RhubarbTsvReader<R> {
        RhubarbTsvReader {
            lines: Lines::new(reader, file),
            pending: None,
            ended: false,
        }
    }

    /// One cue (its end not known yet).
    fn parse_cue(&mut self, line: &str) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        if line.is_empty() {
            return Ok(None);
        }
        let f = tabs(line);
        if f.len() != 2 {
            let (col, found) = f.get(2).copied().unwrap_or((line.chars().count() + 1, ""));
            return Err(self
                .lines
                .expected(col, "`seconds<TAB>shape` (a Rhubarb TSV cue)", found));
        }
        let t = seconds_us(f[0].1)
            .ok_or_else(|| self.lines.expected(f[0].0, "a time in seconds", f[0].1))?;
        if let Some(p) = &self.pending
            && t < p.value.start_us
        {
            return Err(self.lines.expected(
                f[0].0,
                "a time not before the previous cue's",
                f[0].1,
            ));
        }
        if f[1].1.is_empty() {
            return Err(self.lines.expected(f[1].0, "a mouth shape (A-H or X)", ""));
        }
        Ok(Some(Located {
            value: TimedPhoneme::new(t, t, f[1].1),
            line: self.lines.line,
            column: f[1].0,
        }))
    }

    /// A cue ends the one before it, which is then complete.
    fn parse_line(&mut self, line: &str) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        let Some(cue) = self.parse_cue(line)? else {
            return Ok(None);
        };
        let t = cue.value.start_us;
        Ok(self.pending.replace(cue).map(|mut p| {
            p.value.end_us = t;
            p
        }))
    }

    /// The end of the input.
    fn finish(&mut self) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        Ok(self.pending.take())
    }
}

line_reader!(RhubarbTsvReader, Located<TimedPhoneme>, finish = finish);

/// Reads Rhubarb's JSON export (`-f json`): `{"metadata": {"soundFile",
/// "duration"}, "mouthCues": [{"start", "end", "value"}, ...]}`. Cues come
/// in time order, each with `end ≥ start`. The whole document is parsed
/// at once (serde_json's positions name a malformed place).
pub fn read_rhubarb_json(json: &str, file: &str) -> Result<Vec<Located<TimedPhoneme>>, ReadError> {
    #[derive(serde::Deserialize)]
    struct Cue {
        start: f64,
        end: f64,
        value: String,
    }
    #[derive(serde::Deserialize)]
    #[serde(rename_all = "camelCase")]
    struct Doc {
        #[allow(dead_code)]
        metadata: Option<serde::de::IgnoredAny>,
        mouth_cues: Vec<Cue>,
    }
    let doc: Doc = serde_json::from_str(json).map_err(|e| json_error(file, &e))?;
    let positions = array_object_positions(json, Some("mouthCues"));
    let mut out: Vec<Located<TimedPhoneme>> = Vec::with_capacity(doc.mouth_cues.len());
    for (i, c) in doc.mouth_cues.into_iter().enumerate() {
        let (line, column) = positions.get(i).copied().unwrap_or((1, 1));
        let ok = |v: f64| v.is_finite() && (0.0..=1e7).contains(&v);
        if !(ok(c.start) && ok(c.end) && c.end >= c.start) {
            return Err(ReadError::expected(
                file,
                line,
                column,
                "a cue with 0 ≤ start ≤ end (seconds)",
                format!("start {} end {}", c.start, c.end),
            ));
        }
        let (start, end) = ((c.start * 1e6).round() as i64, (c.end * 1e6).round() as i64);
        if out.last().is_some_and(|p| start < p.value.start_us) {
            return Err(ReadError::expected(
                file,
                line,
                column,
                "a cue that starts not before the previous one",
                format!("start {}", c.start),
            ));
        }
        out.push(Located {
            value: TimedPhoneme::new(start, end, c.value),
            line,
            column,
        });
    }
    Ok(out)
}

/// Reads Rhubarb's XML export (`-f xml`): `<rhubarbResult>` holding
/// `<metadata>` and `<mouthCues>`, whose `<mouthCue start="s" end="s">X
/// </mouthCue>` elements are the cues. A small streaming scanner (no XML
/// library): elements, attributes in single or double quotes, the five
/// predefined entities, comments, the XML declaration; tags must nest.
pub struct RhubarbXmlReader<R> {
    lines: Lines<R>,
    chars: Vec<char>,
    at: usize,
    stack: Vec<String>,
    cue: Option<(i64, i64, usize, usize, String, usize)>,
    last_start: i64,
    seen_root: bool,
    failed: bool,
    done: bool,
}

enum Token {
    Open {
        name: String,
        attrs: Vec<(String, String, usize)>,
        empty: bool,
        line: usize,
        column: usize,
    },
    Close {
        name: String,
        column: usize,
    },
    Text(String, usize),
}

impl<R: BufRead> RhubarbXmlReader<R> {
    /// Reads `reader`, naming it `file` in errors.
    pub fn new(reader: R, file: &str) -> RhubarbXmlReader<R> {
        RhubarbXmlReader {
            lines: Lines::new(reader, file),
            chars: Vec::new(),
            at: 0,
            stack: Vec::new(),
            cue: None,
            last_start: 0,
            seen_root: false,
            failed: false,
            done: false,
        }
    }

    /// The next character and its column, reading lines as needed; a line
    /// end is '\n'.
    fn peek(&mut self) -> Result<Option<char>, ReadError> {
        while self.at >= self.chars.len() {
            match self.lines.next_line() {
                None => return Ok(None),
                Some(Err(e)) => return Err(e),
                Some(Ok(l)) => {
                    self.chars = l.chars().collect();
                    self.chars.push('\n');
                    self.at = 0;
                }
            }
        }
        Ok(Some(self.chars[self.at]))
    }

    fn column(&self) -> usize {
        // The line's '\n' is not a column of its own.
        self.at.min(self.chars.len().saturating_sub(1)) + 1
    }

    fn bump(&mut self) -> Result<Option<char>, ReadError> {
        let c = self.peek()?;
        self.at += 1;
        Ok(c)
    }

    fn eof(&self, what: &str) -> ReadError {
        self.lines.expected(self.column(), what, "")
    }

    fn skip_until(&mut self, end: &str) -> Result<(), ReadError> {
        let end: Vec<char> = end.chars().collect();
        let mut matched = 0;
        while matched < end.len() {
            match self.bump()? {
                None => return Err(self.eof(&format!("{:?}", end.iter().collect::<String>()))),
                Some(c) if c == end[matched] => matched += 1,
                Some(c) if c == end[0] => matched = 1,
                Some(_) => matched = 0,
            }
        }
        Ok(())
    }

    fn name(&mut self) -> Result<String, ReadError> {
        let mut s = String::new();
        while let Some(c) = self.peek()? {
            if c.is_alphanumeric() || matches!(c, '_' | '-' | ':' | '.') {
                s.push(c);
                self.at += 1;
            } else {
                break;
            }
        }
        if s.is_empty() {
            let found = self.peek()?.map(String::from).unwrap_or_default();
            return Err(self.lines.expected(self.column(), "a name", &found));
        }
        Ok(s)
    }

    fn skip_space(&mut self) -> Result<(), ReadError> {
        while let Some(c) = self.peek()? {
            if c.is_whitespace() {
                self.at += 1;
            } else {
                break;
            }
        }
        Ok(())
    }

    fn unescape(&self, s: &str, column: usize) -> Result<String, ReadError> {
        let mut out = String::new();
        let mut rest = s;
        while let Some(i) = rest.find('&') {
            out.push_str(&rest[..i]);
            let tail = &rest[i..];
            let (rep, len) = [
                ("&lt;", '<'),
                ("&gt;", '>'),
                ("&amp;", '&'),
                ("&quot;", '"'),
                ("&apos;", '\''),
            ]
            .iter()
            .find(|(e, _)| tail.starts_with(e))
            .map(|(e, c)| (*c, e.len()))
            .ok_or_else(|| {
                self.lines.expected(
                    column,
                    "one of the entities &lt; &gt; &amp; &quot; &apos;",
                    tail,
                )
            })?;
            out.push(rep);
            rest = &tail[len..];
        }
        out.push_str(rest);
        Ok(out)
    }

    fn token(&mut self) -> Result<Option<Token>, ReadError> {
        loop {
            let Some(c) = self.peek()? else {
                return Ok(None);
            };
            if c != '<' {
                let column = self.column();
                let mut text = String::new();
                while let Some(c) = self.peek()? {
                    if c == '<' {
                        break;
                    }
                    text.push(c);
                    self.at += 1;
                }
                return Ok(Some(Token::Text(text, column)));
            }
            let (line, column) = (self.lines.line, self.column());
            self.at += 1;
            match self.peek()? {
                Some('?') => {
                    self.skip_until("?>")?;
                    continue;
                }
                Some('!') => {
                    self.skip_until("-->")?;
                    continue;
                }
                Some('/') => {
                    self.at += 1;
                    let name = self.name()?;
                    self.skip_space()?;
                    if self.bump()? != Some('>') {
                        return Err(self.lines.expected(self.column() - 1, "'>'", ""));
                    }
                    return Ok(Some(Token::Close { name, column }));
                }
                _ => {
                    let name = self.name()?;
                    let mut attrs = Vec::new();
                    loop {
                        self.skip_space()?;
                        match self.peek()? {
                            Some('>') => {
                                self.at += 1;
                                return Ok(Some(Token::Open {
                                    name,
                                    attrs,
                                    empty: false,
                                    line,
                                    column,
                                }));
                            }
                            Some('/') => {
                                self.at += 1;
                                if self.bump()? != Some('>') {
                                    return Err(self.lines.expected(
                                        self.column() - 1,
                                        "'>' after '/'",
                                        "",
                                    ));
                                }
                                return Ok(Some(Token::Open {
                                    name,
                                    attrs,
                                    empty: true,
                                    line,
                                    column,
                                }));
                            }
                            None => return Err(self.eof("'>'")),
                            Some(_) => {
                                let acol = self.column();
                                let key = self.name()?;
                                self.skip_space()?;
                                if self.bump()? != Some('=') {
                                    return Err(self.lines.expected(
                                        self.column() - 1,
                                        "'=' after the attribute name",
                                        "",
                                    ));
                                }
                                self.skip_space()?;
                                let q = self.bump()?;
                                let Some(q @ ('"' | '\'')) = q else {
                                    return Err(self.lines.expected(
                                        self.column() - 1,
                                        "a quoted attribute value",
                                        &q.map(String::from).unwrap_or_default(),
                                    ));
                                };
                                let mut v = String::new();
                                loop {
                                    match self.bump()? {
                                        None => return Err(self.eof("the closing quote")),
                                        Some(c) if c == q => break,
                                        Some(c) => v.push(c),
                                    }
                                }
                                let v = self.unescape(&v, acol)?;
                                attrs.push((key, v, acol));
                            }
                        }
                    }
                }
            }
        }
    }

    fn time_attr(
        &self,
        attrs: &[(String, String, usize)],
        key: &str,
        column: usize,
    ) -> Result<i64, ReadError> {
        let Some((_, v, acol)) = attrs.iter().find(|(k, ..)| k == key) else {
            return Err(self.lines.expected(
                column,
                &format!("a mouthCue with a {key}=\"seconds\" attribute"),
                "none",
            ));
        };
        seconds_us(v).ok_or_else(|| {
            self.lines
                .expected(*acol, &format!("{key} as a time in seconds"), v)
        })
    }

    fn step(&mut self) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        loop {
            let Some(token) = self.token()? else {
                if let Some(open) = self.stack.last() {
                    return Err(self.eof(&format!("</{open}>")));
                }
                if !self.seen_root {
                    return Err(self.eof("<rhubarbResult>"));
                }
                self.done = true;
                return Ok(None);
            };
            match token {
                Token::Text(text, column) => {
                    if let Some(cue) = &mut self.cue {
                        if cue.4.is_empty() {
                            cue.5 = column;
                        }
                        cue.4.push_str(&text);
                    } else if !text.trim().is_empty()
                        && self
                            .stack
                            .last()
                            .is_none_or(|n| n != "soundFile" && n != "duration")
                    {
                        return Err(self.lines.expected(column, "an element", text.trim()));
                    }
                }
                Token::Open {
                    name,
                    attrs,
                    empty,
                    line,
                    column,
                } => {
                    let parent = self.stack.last().map(String::as_str);
                    match (parent, name.as_str()) {
                        (None, "rhubarbResult") if !self.seen_root => self.seen_root = true,
                        (None, _) => {
                            return Err(self.lines.expected(
                                column,
                                "<rhubarbResult>",
                                &format!("<{name}>"),
                            ));
                        }
                        (Some("mouthCues"), "mouthCue") => {
                            let start = self.time_attr(&attrs, "start", column)?;
                            let end = self.time_attr(&attrs, "end", column)?;
                            if end < start {
                                return Err(self.lines.expected(
                                    column,
                                    "a mouthCue whose end is not before its start",
                                    &format!("<{name}>"),
                                ));
                            }
                            if start < self.last_start {
                                return Err(self.lines.expected(
                                    column,
                                    "a mouthCue that starts not before the previous one",
                                    &format!("<{name}>"),
                                ));
                            }
                            self.last_start = start;
                            if empty {
                                return Err(self.lines.expected(
                                    column,
                                    "a mouthCue holding its shape",
                                    "an empty element",
                                ));
                            }
                            self.cue = Some((start, end, line, column, String::new(), column));
                        }
                        (Some("mouthCue"), _) => {
                            return Err(self.lines.expected(
                                column,
                                "the mouth shape as text",
                                &format!("<{name}>"),
                            ));
                        }
                        _ => {}
                    }
                    if !empty {
                        self.stack.push(name);
                    }
                }
                Token::Close { name, column } => {
                    match self.stack.pop() {
                        Some(open) if open == name => {}
                        Some(open) => {
                            return Err(self.lines.expected(
                                column,
                                &format!("</{open}>"),
                                &format!("</{name}>"),
                            ));
                        }
                        None => {
                            return Err(self.lines.expected(
                                column,
                                "the end of the document",
                                &format!("</{name}>"),
                            ));
                        }
                    }
                    if name == "mouthCue"
                        && let Some((start, end, line, column, text, text_column)) = self.cue.take()
                    {
                        let shape = self.unescape(text.trim(), text_column)?;
                        return Ok(Some(Located {
                            value: TimedPhoneme::new(start, end, shape),
                            line,
                            column,
                        }));
                    }
                }
            }
        }
    }
}

impl<R: BufRead> Iterator for RhubarbXmlReader<R> {
    type Item = Result<Located<TimedPhoneme>, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.done {
            return None;
        }
        match self.step() {
            Ok(p) => p.map(Ok),
            Err(e) => {
                self.failed = true;
                Some(Err(e))
            }
        }
    }
}
