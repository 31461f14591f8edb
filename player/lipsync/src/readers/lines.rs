//! Bounded line reading with positions, and field splitting.

use std::io::BufRead;

use super::{MAX_LINE_BYTES, ReadError, ReadErrorKind};

/// Reads `reader` line by line (LF or CRLF, a leading BOM dropped), each
/// line at most [`MAX_LINE_BYTES`], counting lines from 1.
pub(crate) struct Lines<R> {
    reader: R,
    pub file: String,
    pub line: usize,
    buf: Vec<u8>,
    done: bool,
}

impl<R: BufRead> Lines<R> {
    pub fn new(reader: R, file: &str) -> Lines<R> {
        Lines {
            reader,
            file: file.to_owned(),
            line: 0,
            buf: Vec::new(),
            done: false,
        }
    }

    /// The next line (without its end), `None` at the end of the input.
    pub fn next_line(&mut self) -> Option<Result<String, ReadError>> {
        if self.done {
            return None;
        }
        self.buf.clear();
        let limit = MAX_LINE_BYTES as u64 + 2;
        let read =
            std::io::Read::take(self.reader.by_ref(), limit).read_until(b'\n', &mut self.buf);
        let n = match read {
            Ok(n) => n,
            Err(e) => {
                self.done = true;
                return Some(Err(self.error_at(1, ReadErrorKind::Io(e))));
            }
        };
        if n == 0 {
            self.done = true;
            return None;
        }
        self.line += 1;
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
            if self.buf.last() == Some(&b'\r') {
                self.buf.pop();
            }
        } else if n as u64 == limit {
            self.done = true;
            return Some(Err(
                self.error_at(1, ReadErrorKind::LineTooLong(MAX_LINE_BYTES))
            ));
        }
        if self.buf.len() > MAX_LINE_BYTES {
            self.done = true;
            return Some(Err(
                self.error_at(1, ReadErrorKind::LineTooLong(MAX_LINE_BYTES))
            ));
        }
        let bytes = std::mem::take(&mut self.buf);
        match String::from_utf8(bytes) {
            Ok(mut s) => {
                if self.line == 1 && s.starts_with('\u{feff}') {
                    s.remove(0);
                }
                Some(Ok(s))
            }
            Err(e) => {
                let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
                let column = String::from_utf8_lossy(valid).chars().count() + 1;
                self.done = true;
                Some(Err(ReadError::expected(
                    &self.file,
                    self.line,
                    column,
                    "UTF-8 text",
                    "bytes that are not UTF-8",
                )))
            }
        }
    }

    pub fn error_at(&self, column: usize, kind: ReadErrorKind) -> ReadError {
        ReadError {
            file: self.file.clone(),
            line: self.line.max(1),
            column,
            kind,
        }
    }

    /// An "expected X, found Y" error at `column` of the current line.
    pub fn expected(&self, column: usize, expected: &str, found: &str) -> ReadError {
        ReadError::expected(&self.file, self.line.max(1), column, expected, found)
    }
}

/// A reader that parses its input line by line: [`next_item`] is its
/// `Iterator::next`, the same for every line format.
/// [`line_reader!`] implements it for a struct with the fields `lines` and
/// `ended` and a `parse_line` method, and `Iterator` on top.
pub(crate) trait LineParser {
    /// What the reader yields.
    type Item;
    /// Where its lines come from.
    type Source: BufRead;
    /// Its lines.
    fn lines(&mut self) -> &mut Lines<Self::Source>;
    /// Set once the input has ended or an error was returned: nothing more
    /// is read after either.
    fn ended(&mut self) -> &mut bool;
    /// One line: an item completed by it, or nothing yet (blank lines,
    /// comments, a cue that waits for the next to know its end).
    fn parse(&mut self, line: &str) -> Result<Option<Self::Item>, ReadError>;
    /// The end of the input: an item still open, or an error for an input
    /// that ends too early.
    fn finish(&mut self) -> Result<Option<Self::Item>, ReadError> {
        Ok(None)
    }
}

/// The next item of `parser`: lines are parsed until one completes an item;
/// the first error (of reading or of parsing) is returned and ends it.
pub(crate) fn next_item<P: LineParser>(parser: &mut P) -> Option<Result<P::Item, ReadError>> {
    while !*parser.ended() {
        let parsed = match parser.lines().next_line() {
            None => {
                *parser.ended() = true;
                return parser.finish().transpose();
            }
            Some(Err(e)) => Err(e),
            Some(Ok(line)) => parser.parse(&line),
        };
        match parsed {
            Ok(Some(item)) => return Some(Ok(item)),
            Ok(None) => {}
            Err(e) => {
                *parser.ended() = true;
                return Some(Err(e));
            }
        }
    }
    None
}

/// `LineParser` (with `parse_line` as its `parse`, and `finish` if given)
/// and `Iterator` for a line reader struct `$reader<R>` that has the fields
/// `lines: Lines<R>` and `ended: bool`.
macro_rules! line_reader {
    ($reader:ident, $item:ty $(, finish = $finish:ident)?) => {
        impl<R: std::io::BufRead> super::lines::LineParser for $reader<R> {
            type Item = $item;
            type Source = R;
            fn lines(&mut self) -> &mut super::lines::Lines<R> {
                &mut self.lines
            }
            fn ended(&mut self) -> &mut bool {
                &mut self.ended
            }
            fn parse(&mut self, line: &str) -> Result<Option<$item>, ReadError> {
                self.parse_line(line)
            }
            $(fn finish(&mut self) -> Result<Option<$item>, ReadError> {
                self.$finish()
            })?
        }

        impl<R: std::io::BufRead> Iterator for $reader<R> {
            type Item = Result<$item, ReadError>;

            fn next(&mut self) -> Option<Self::Item> {
                super::lines::next_item(self)
            }
        }
    };
}
pub(crate) use line_reader;

/// The whitespace-separated fields of `line` with their 1-based columns (in
/// characters).
pub(crate) fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None;
    let mut col = 0;
    for (i, c) in line.char_indices() {
        col += 1;
        if c.is_whitespace() {
            if let Some((s, sc)) = start.take() {
                out.push((sc, &line[s..i]));
            }
        } else if start.is_none() {
            start = Some((i, col));
        }
    }
    if let Some((s, sc)) = start {
        out.push((sc, &line[s..]));
    }
    out
}

/// The tab-separated fields of `line` with their 1-based columns.
pub(crate) fn tabs(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut col = 1;
    for f in line.split('\t') {
        out.push((col, f));
        col += f.chars().count() + 1;
    }
    out
}

/// Seconds (a finite, non-negative decimal) as microseconds.
pub(crate) fn seconds_us(s: &str) -> Option<i64> {
    let v: f64 = s.parse().ok()?;
    (v.is_finite() && (0.0..=1e7).contains(&v) && !s.starts_with('+'))
        .then(|| (v * 1e6).round() as i64)
}

/// Milliseconds (a finite, non-negative decimal) as microseconds.
pub(crate) fn millis_us(s: &str) -> Option<i64> {
    seconds_us(s).map(|us| (us as f64 / 1000.0).round() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_have_character_columns() {
        assert_eq!(fields("  ɑː 12\t3 "), [(3, "ɑː"), (6, "12"), (9, "3")]);
        assert_eq!(tabs("a\tbc\t"), [(1, "a"), (3, "bc"), (6, "")]);
    }

    #[test]
    fn long_lines_and_bad_utf8_are_errors() {
        let long = "x".repeat(MAX_LINE_BYTES + 10);
        let mut l = Lines::new(long.as_bytes(), "f");
        assert!(matches!(
            l.next_line(),
            Some(Err(ReadError {
                kind: ReadErrorKind::LineTooLong(_),
                ..
            }))
        ));
        assert!(l.next_line().is_none());
        let mut l = Lines::new(&b"ok\r\nab\xffc\n"[..], "f");
        assert_eq!(l.next_line().unwrap().unwrap(), "ok");
        let e = l.next_line().unwrap().unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
    }

    #[test]
    fn numbers() {
        assert_eq!(seconds_us("0.27"), Some(270_000));
        assert_eq!(millis_us("11"), Some(11_000));
        for bad in ["-1", "nan", "inf", "1e300", "", "+1"] {
            assert_eq!(seconds_us(bad), None, "{bad}");
        }
    }
}
