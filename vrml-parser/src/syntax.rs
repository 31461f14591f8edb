//! From text to [`Document`]: header check, depth pre-scan, the pest grammar, and the tree
//! builder that types every field and checks names, IS, ROUTEs and values.

use std::collections::HashMap;

use pest::Parser;
use pest::iterators::Pair;

use crate::Limits;
use crate::catalogue::{self, NodeSpec};
use crate::document::*;
use crate::error::{ErrorKind, LineIndex, ParseError, Warning, escape_bounded, quote};
use crate::types::{Access, FieldType, FieldValue, NumKind, Scalar};

#[derive(pest_derive::Parser)]
#[grammar = "vrml.pest"]
pub(crate) struct VrmlGrammar;

type R<T> = Result<T, ParseError>;

/// Parses a default value from the node table (`"0 0 1 0"`, `"[]"`, `"NULL"`).
pub(crate) fn parse_default(ty: FieldType, text: &str) -> Option<FieldValue> {
    if text.is_empty() {
        return None;
    }
    let t = text.trim();
    match ty.shape().0 {
        Scalar::Node => Some(FieldValue::from_numbers(ty, &[])),
        Scalar::Bool => {
            let v: Vec<bool> = t
                .trim_matches(|c| c == '[' || c == ']')
                .split(|c: char| c.is_whitespace() || c == ',')
                .filter(|s| !s.is_empty())
                .map(|s| s == "TRUE")
                .collect();
            Some(if ty.is_mf() {
                FieldValue::MFBool(v)
            } else {
                FieldValue::SFBool(v[0])
            })
        }
        Scalar::String => {
            let mut v = Vec::new();
            let mut rest = t;
            while let Some(s) = rest.find('"') {
                let e = rest[s + 1..].find('"')? + s + 1;
                v.push(rest[s + 1..e].to_string());
                rest = &rest[e + 1..];
            }
            Some(if ty.is_mf() {
                FieldValue::MFString(v)
            } else {
                FieldValue::SFString(v.into_iter().next().unwrap_or_default())
            })
        }
        Scalar::Float => {
            let inner = t.trim_start_matches('[').trim_end_matches(']');
            let f = crate::types::decode_f32s(inner.as_bytes(), 0, inner.len());
            Some(FieldValue::from_f32s(ty, &f))
        }
        s => {
            let inner = t.trim_start_matches('[').trim_end_matches(']');
            let b = inner.as_bytes();
            let sc = if matches!(s, Scalar::Int | Scalar::Image) {
                Scalar::Int
            } else {
                Scalar::Double
            };
            let nums = crate::types::decode_numbers(b, 0, b.len(), sc);
            Some(FieldValue::from_numbers(ty, &nums))
        }
    }
}

/// Checks the header line; returns the encoding and the header's span.
fn check_header(text: &str, file: &str) -> R<(Encoding, Span)> {
    let start = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let rest = &text[start..];
    let end = rest.find(['\n', '\r']).unwrap_or(rest.len());
    let line = &rest[..end];
    let span = Span::new(start, start + end);
    let err = |expected: &str, found: String| {
        Err(ParseError::at(
            text,
            file,
            start,
            ErrorKind::Header,
            expected,
            found,
        ))
    };
    let words: Vec<&str> = line.split([' ', '\t']).filter(|w| !w.is_empty()).collect();
    let shown = if line.is_empty() {
        "an empty first line".to_string()
    } else {
        quote(line)
    };
    match words.first().copied() {
        Some("#VRML") => match words.get(1).copied() {
            Some("V2.0") if words.get(2).copied() == Some("utf8") => Ok((Encoding::Vrml97, span)),
            Some("V2.0") => err("'#VRML V2.0 utf8' (the encoding 'utf8' is missing)", shown),
            Some(v) if v.starts_with('V') => err(
                &format!(
                    "'#VRML V2.0 utf8' (VRML {} files are not supported)",
                    escape_bounded(&v[1..], 20)
                ),
                shown,
            ),
            _ => err("'#VRML V2.0 utf8'", shown),
        },
        Some("#X3D") => match words.get(1).copied() {
            Some(v) if v.starts_with("V3.") || v.starts_with("V4.") => {
                if words.get(2).copied() == Some("utf8") {
                    Ok((
                        Encoding::X3d {
                            version: v[1..].to_string(),
                        },
                        span,
                    ))
                } else {
                    err("'#X3D V3.x utf8' (the encoding 'utf8' is missing)", shown)
                }
            }
            Some(v) => err(
                &format!(
                    "'#X3D V3.x utf8' (X3D version {} is not supported)",
                    escape_bounded(v, 20)
                ),
                shown,
            ),
            None => err("'#X3D V3.x utf8'", shown),
        },
        _ => err("a header line '#VRML V2.0 utf8' or '#X3D V3.x utf8'", shown),
    }
}

/// Number arrays at least this long are cut out of the text pest sees (see [`Holes`]).
const HOLE_MIN: usize = 4096;

/// The bodies of large number arrays, cut out of the text given to pest: pest builds a line
/// index and token queue over its whole input, which for a 77 MB coordinate array costs more
/// than the parse. The builder maps every pest offset back to the original text and checks
/// the cut bodies with the hand scanner, so spans, errors and lossless output are unchanged.
#[derive(Default)]
pub(crate) struct Holes {
    /// (offset in the cut text, original start, original end), sorted.
    list: Vec<(usize, usize, usize)>,
    /// Bytes removed up to and including each hole.
    cum: Vec<usize>,
}

impl Holes {
    /// An offset in the cut text that starts a span, as an original offset.
    fn start(&self, p: usize) -> usize {
        if self.list.is_empty() {
            return p;
        }
        let k = self.list.partition_point(|h| h.0 < p);
        if k == 0 { p } else { p + self.cum[k - 1] }
    }
    /// An offset in the cut text that ends a span, as an original offset.
    fn end(&self, p: usize) -> usize {
        if self.list.is_empty() {
            return p;
        }
        let k = self.list.partition_point(|h| h.0 <= p);
        if k == 0 { p } else { p + self.cum[k - 1] }
    }
}

/// One pass over the bytes before pest runs: refuses nesting deeper than `limits.max_depth`
/// (pest's recursion follows the nesting) and more node bodies than `limits.max_nodes` (pest's
/// tokens and the document's nodes follow their count: 3 million empty `Group {}` took 13 s
/// and 1.1 GB), and finds the large number arrays to cut out.
fn prescan(text: &str, file: &str, limits: &Limits) -> R<Holes> {
    let limit = limits.max_depth;
    static SPECIAL: [bool; 256] = {
        let mut t = [false; 256];
        t[b'{' as usize] = true;
        t[b'}' as usize] = true;
        t[b'[' as usize] = true;
        t[b']' as usize] = true;
        t[b'"' as usize] = true;
        t[b'#' as usize] = true;
        t
    };
    let b = text.as_bytes();
    let n = b.len();
    let mut holes = Holes::default();
    let mut removed = 0usize;
    // The header line is a comment to this scan.
    let mut i = 0;
    let mut depth = 0usize;
    // Every node has one body in braces (a PROTO's body is counted too: a bound, not a census).
    let mut bodies = 0usize;
    while i < n {
        let c = b[i];
        if !SPECIAL[c as usize] {
            i += 1;
            continue;
        }
        match c {
            b'{' | b'[' => {
                if c == b'{' {
                    bodies += 1;
                    if bodies > limits.max_nodes {
                        return Err(ParseError::at(
                            text,
                            file,
                            i,
                            ErrorKind::TooDeep,
                            format!(
                                "at most {} node bodies ('{{') in one file (Limits::max_nodes)",
                                limits.max_nodes
                            ),
                            format!("node body {bodies}"),
                        ));
                    }
                }
                depth += 1;
                if depth > limit {
                    return Err(ParseError::at(
                        text,
                        file,
                        i,
                        ErrorKind::TooDeep,
                        format!("at most {limit} nested brackets"),
                        format!("'{}' at depth {}", c as char, depth),
                    ));
                }
                if c == b'['
                    && let Some(end) = number_array_end(b, i + 1)
                {
                    if end - (i + 1) >= HOLE_MIN {
                        removed += end - (i + 1);
                        holes
                            .list
                            .push((i + 1 - (removed - (end - (i + 1))), i + 1, end));
                        holes.cum.push(removed);
                    }
                    // Continue at the closing bracket.
                    i = end;
                    continue;
                }
            }
            b'}' | b']' => depth = depth.saturating_sub(1),
            b'"' => {
                i += 1;
                while i < n && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
            }
            _ => {
                while i < n && b[i] != b'\n' && b[i] != b'\r' {
                    i += 1;
                }
                continue;
            }
        }
        i += 1;
    }
    Ok(holes)
}

/// If a number array body starts at `i` (as the grammar's `num_array` sees it: after blanks and
/// comments a sign, digit or dot, or at once `]`), the offset of its closing `]`.
fn number_array_end(b: &[u8], mut i: usize) -> Option<usize> {
    let n = b.len();
    loop {
        while i < n && matches!(b[i], b' ' | b'\t' | b'\r' | b'\n' | b',') {
            i += 1;
        }
        if i < n && b[i] == b'#' {
            while i < n && b[i] != b'\n' && b[i] != b'\r' {
                i += 1;
            }
            continue;
        }
        break;
    }
    if i >= n || !matches!(b[i], b'+' | b'-' | b'.' | b'0'..=b'9') {
        return None;
    }
    loop {
        let k = memchr::memchr2(b']', b'#', &b[i..])? + i;
        if b[k] == b']' {
            return Some(k);
        }
        i = k;
        while i < n && b[i] != b'\n' && b[i] != b'\r' {
            i += 1;
        }
    }
}

/// The text with the hole bodies cut out.
fn cut(text: &str, holes: &Holes) -> String {
    let mut out = String::with_capacity(text.len() - holes.cum.last().copied().unwrap_or(0));
    let mut pos = 0;
    for &(_, s, e) in &holes.list {
        out.push_str(&text[pos..s]);
        pos = e;
    }
    out.push_str(&text[pos..]);
    out
}

fn rule_text(r: &Rule) -> &'static str {
    match r {
        Rule::EOI => "end of file",
        Rule::node | Rule::def_node | Rule::use_node => "a node",
        Rule::field_item => "a field name",
        Rule::interface_decl | Rule::access => "an interface declaration",
        Rule::proto | Rule::kw_PROTO => "PROTO",
        Rule::externproto | Rule::kw_EXTERNPROTO => "EXTERNPROTO",
        Rule::route | Rule::kw_ROUTE => "ROUTE",
        Rule::id | Rule::component_name => "an identifier",
        Rule::field_value | Rule::num_array | Rule::mf_array | Rule::num_run => "a value",
        Rule::number => "a number",
        Rule::string | Rule::string_body => "a string",
        Rule::bool_value => "TRUE or FALSE",
        Rule::null_value => "NULL",
        Rule::is_ref | Rule::kw_IS => "IS",
        Rule::kw_TO => "TO",
        Rule::import_stmt | Rule::kw_IMPORT => "IMPORT",
        Rule::export_stmt | Rule::kw_EXPORT => "EXPORT",
        Rule::profile_stmt | Rule::kw_PROFILE => "PROFILE",
        Rule::component_stmt | Rule::kw_COMPONENT => "COMPONENT",
        Rule::meta_stmt | Rule::kw_META => "META",
        Rule::unit_stmt | Rule::kw_UNIT => "UNIT",
        Rule::int_lit => "an integer",
        Rule::interfaces => "'['",
        _ => "",
    }
}

/// The token at `offset`, for error messages.
pub(crate) fn found_at(text: &str, offset: usize) -> String {
    let rest = &text[offset.min(text.len())..];
    let Some(c) = rest.chars().next() else {
        return "end of file".to_string();
    };
    if "{}[].,\"".contains(c) {
        return format!("'{c}'");
    }
    let end = rest
        .char_indices()
        .find(|&(_, ch)| ch.is_whitespace() || "{}[],\"#".contains(ch))
        .map_or(rest.len(), |(i, _)| i)
        .max(c.len_utf8());
    format!("'{}'", escape_bounded(&rest[..end], 30))
}

fn pest_error(text: &str, file: &str, x3d: bool, e: pest::error::Error<Rule>) -> ParseError {
    let offset = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let positives: Vec<Rule> = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        pest::error::ErrorVariant::CustomError { .. } => Vec::new(),
    };
    let has = |r: Rule| positives.contains(&r);
    let x3d_only = [
        Rule::import_stmt,
        Rule::export_stmt,
        Rule::component_stmt,
        Rule::unit_stmt,
        Rule::meta_stmt,
        Rule::profile_stmt,
    ];
    let exp =
        if (has(Rule::interface_decl) || has(Rule::access)) && has(Rule::id) && !has(Rule::EOI) {
            // Inside a node body: a field, an event or a declaration, PROTO, ROUTE or the end.
            "a field name or '}'".to_string()
        } else {
            let mut expected: Vec<&str> = positives
                .iter()
                .filter(|r| x3d || !x3d_only.contains(r))
                .map(|r| {
                    if *r == Rule::id && has(Rule::proto) {
                        "a node"
                    } else {
                        rule_text(r)
                    }
                })
                .filter(|s| !s.is_empty())
                .collect();
            expected.sort_unstable();
            expected.dedup();
            match expected.len() {
                0 => "valid VRML".to_string(),
                1 => expected[0].to_string(),
                _ => {
                    let last = expected.pop().unwrap_or_default();
                    format!("{} or {}", expected.join(", "), last)
                }
            }
        };
    ParseError::at(
        text,
        file,
        offset,
        ErrorKind::Syntax,
        exp,
        found_at(text, offset),
    )
}

/// Parses `text` into a [`Document`].
pub(crate) fn build(text: String, file: &str, limits: &Limits) -> R<Document> {
    let lenient = limits.mode == crate::Mode::Lenient;
    let mut warnings = Vec::new();
    let (encoding, header) = match check_header(&text, file) {
        Ok(h) => h,
        Err(e) if lenient => {
            let h = lenient_header(&text).ok_or_else(|| e.clone())?;
            let read_as = match &h.0 {
                Encoding::Vrml97 => "#VRML V2.0 utf8".to_string(),
                Encoding::X3d { version } => format!("#X3D V{version} utf8"),
            };
            warnings.push(Warning::at(
                &text,
                file,
                e.offset,
                e.kind,
                format!(
                    "expected {}, found {}; read as {read_as}",
                    e.expected, e.found
                ),
            ));
            h
        }
        Err(e) => return Err(e),
    };
    // Lenient mode reads `#/* ... */#` block comments (X_ITE does): the parser sees them as
    // blanks of the same length, so every offset stays that of the original text, which the
    // document keeps for writing back.
    let mut original = None;
    let text = match blank_block_comments(&text).filter(|_| lenient) {
        Some((blanked, first)) => {
            warnings.push(Warning::at(
                &text,
                file,
                first,
                ErrorKind::Syntax,
                "a '#/* ... */#' block comment (not VRML97 or X3D 3 classic syntax); read as a comment",
            ));
            original = Some(text);
            blanked
        }
        None => text,
    };
    let holes = prescan(&text, file, limits)?;
    let cut_text;
    let pest_input: &str = if holes.list.is_empty() {
        &text
    } else {
        cut_text = cut(&text, &holes);
        &cut_text
    };
    let pairs = VrmlGrammar::parse(Rule::file, pest_input).map_err(|e| {
        let mut err = pest_error(
            pest_input,
            file,
            matches!(encoding, Encoding::X3d { .. }),
            e,
        );
        if !holes.list.is_empty() {
            let at = holes.start(err.offset);
            err = ParseError::at(&text, file, at, err.kind, err.expected, found_at(&text, at));
        }
        err
    })?;
    let mut b = Builder {
        text: &text,
        file,
        x3d: matches!(encoding, Encoding::X3d { .. }),
        x3d_v3: matches!(&encoding, Encoding::X3d { version } if version.starts_with("3.")),
        nodes: Vec::new(),
        protos: Vec::new(),
        routes: Vec::new(),
        scopes: vec![Scope::default()],
        profile: None,
        components: Vec::new(),
        metas: Vec::new(),
        units: Vec::new(),
        depth: 0,
        max_depth: limits.max_depth,
        mpeg4_face_nodes: limits.mpeg4_face_nodes,
        keep_decoded_arrays: limits.keep_decoded_arrays,
        lenient,
        warnings,
        warnings_left_out: 0,
        lines: Default::default(),
        omit: Default::default(),
        open: Vec::new(),
        holes: &holes,
        holes_used: 0,
        decoded: Default::default(),
    };
    let mut statements = Vec::new();
    let file_pair = pairs
        .into_iter()
        .next()
        .expect("pest returns the file rule");
    for p in file_pair.into_inner() {
        if p.as_rule() == Rule::body {
            b.body(p, &mut statements)?;
        }
    }
    b.close_scope()?;
    if b.holes_used != holes.list.len() {
        // A large bracketed number run where the grammar expects no value (e.g. a PROTO
        // interface list): the cut text hid it from pest, so report it here.
        let first = holes.list[0].1;
        return Err(ParseError::at(
            &text,
            file,
            first - 1,
            ErrorKind::Syntax,
            "a value here",
            found_at(&text, first - 1),
        ));
    }
    if b.warnings_left_out > 0 {
        let w = Warning {
            file: file.to_string(),
            line: 0,
            column: 0,
            offset: text.len(),
            kind: ErrorKind::Syntax,
            message: format!(
                "{} more warnings not kept (at most {MAX_WARNINGS} are)",
                b.warnings_left_out
            ),
        };
        let (line, column) = b.line_col(w.offset);
        b.warnings.push(Warning { line, column, ..w });
    }
    let Builder {
        nodes,
        protos,
        routes,
        profile,
        components,
        metas,
        units,
        warnings,
        omit,
        decoded,
        ..
    } = b;
    Ok(Document {
        file: file.to_string(),
        limits: limits.clone(),
        encoding,
        header,
        profile,
        components,
        metas,
        units,
        statements,
        nodes,
        protos,
        routes,
        warnings,
        omit,
        externals: Default::default(),
        text,
        original,
        xml: None,
        decoded,
    })
}

/// A header line lenient mode reads: any first line starting with `#` that does not name
/// another VRML version (`#VRML 2.0 utf8`, `#VRML V2.0`, `# VRML V2.0 utf8`, `#VRMLV2.0utf8`,
/// a lone `#`) is read as VRML97, one naming X3D as X3D (its version if it gives 3.x or 4.x).
fn lenient_header(text: &str) -> Option<(Encoding, Span)> {
    let start = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let rest = &text[start..];
    let end = rest.find(['\n', '\r']).unwrap_or(rest.len());
    let line = &rest[..end];
    if !line.starts_with('#') {
        return None;
    }
    let compact: String = line
        .chars()
        .filter(|c| !c.is_whitespace())
        .take(64)
        .collect::<String>()
        .to_ascii_lowercase();
    let span = Span::new(start, start + end);
    if let Some(v) = compact.strip_prefix("#x3d") {
        let v = v.trim_start_matches('v');
        let version = ["3.0", "3.1", "3.2", "3.3", "4.0", "4.1"]
            .into_iter()
            .find(|x| v.starts_with(x))
            .unwrap_or("3.3");
        return Some((
            Encoding::X3d {
                version: version.to_string(),
            },
            span,
        ));
    }
    if compact.starts_with("#inventor") || compact.contains("1.0") || compact.contains("v1") {
        return None;
    }
    Some((Encoding::Vrml97, span))
}

/// The text with each `#/* ... */#` block comment replaced by spaces (line breaks kept), and
/// where the first one starts; `None` if there is none.
fn blank_block_comments(text: &str) -> Option<(String, usize)> {
    let first = memchr::memmem::find(text.as_bytes(), b"#/*")?;
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let mut found = None;
    let mut i = 0;
    // The header line is a comment.
    while i < b.len() && b[i] != b'\n' && b[i] != b'\r' {
        i += 1;
    }
    while i < b.len() {
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            b'#' if b[i..].starts_with(b"#/*") => {
                let Some(len) = memchr::memmem::find(&b[i + 3..], b"*/#") else {
                    // Unterminated: a line comment, as in strict mode.
                    i += 1;
                    continue;
                };
                let end = i + 3 + len + 3;
                for c in &mut out[i..end] {
                    if *c != b'\n' && *c != b'\r' {
                        *c = b' ';
                    }
                }
                found.get_or_insert(i);
                i = end;
            }
            b'#' => {
                while i < b.len() && b[i] != b'\n' && b[i] != b'\r' {
                    i += 1;
                }
            }
            _ => i += 1,
        }
    }
    let _ = first;
    let at = found?;
    // Only ASCII bytes were replaced by ASCII, and whole UTF-8 sequences by spaces.
    Some((String::from_utf8(out).ok()?, at))
}

#[derive(Default)]
struct Scope {
    defs: HashMap<String, NodeId>,
    protos: HashMap<String, ProtoId>,
    /// The PROTO whose body this scope is (IS is allowed), if any.
    body_of: Option<ProtoId>,
    /// The innermost PROTO around this scope (body or field default).
    in_proto: Option<ProtoId>,
    /// ROUTEs to check when the scope closes (their nodes may be DEFined later in the scope).
    routes: Vec<usize>,
    imported: Vec<String>,
}

/// The most warnings one parse keeps; the rest are counted in a last warning.
const MAX_WARNINGS: usize = 10_000;

struct Builder<'t> {
    text: &'t str,
    file: &'t str,
    x3d: bool,
    /// An X3D 3.x file: the few fields X3D 4.0 renamed or retyped keep their 3.x form.
    x3d_v3: bool,
    nodes: Vec<NodeData>,
    protos: Vec<ProtoData>,
    routes: Vec<RouteData>,
    scopes: Vec<Scope>,
    profile: Option<String>,
    components: Vec<(String, u32)>,
    metas: Vec<(String, String)>,
    units: Vec<(String, String, f64)>,
    depth: usize,
    max_depth: usize,
    mpeg4_face_nodes: bool,
    /// [`Limits::keep_decoded_arrays`].
    keep_decoded_arrays: bool,
    /// [`crate::Mode::Lenient`]: recoverable problems become warnings.
    lenient: bool,
    warnings: Vec<Warning>,
    /// Warnings not kept beyond [`MAX_WARNINGS`]: counted, and said in one last warning.
    warnings_left_out: usize,
    /// Line starts of `text`, made at the first error or warning.
    lines: std::cell::OnceCell<LineIndex>,
    /// Start offsets of node statements left out of the scene (a node in a wrong role).
    omit: std::collections::HashSet<usize>,
    /// The nodes whose bodies are being read, outermost first, each with whether
    /// it is a Script (or another node whose fields may name its ancestors).
    open: Vec<(NodeId, bool)>,
    holes: &'t Holes,
    holes_used: usize,
    /// The large number fields decoded while checked (see [`crate::types::check_decode`]).
    decoded: crate::document::DecodedArrays,
}

/// One field of the node type being filled: what the type says about a name.
#[derive(Clone, Copy)]
struct Slot {
    access: Access,
    ty: FieldType,
}

impl<'t> Builder<'t> {
    /// Where a pair starts in the original text.
    fn ps(&self, p: &Pair<Rule>) -> usize {
        self.holes.start(p.as_span().start())
    }
    /// Where a pair ends in the original text.
    fn pe(&self, p: &Pair<Rule>) -> usize {
        self.holes.end(p.as_span().end())
    }
    fn span_of(&self, p: &Pair<Rule>) -> Span {
        Span::new(self.ps(p), self.pe(p))
    }
    fn err(
        &self,
        offset: usize,
        kind: ErrorKind,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> ParseError {
        ParseError::at_position(
            self.file,
            offset,
            self.line_col(offset),
            kind,
            expected,
            found,
        )
    }

    /// 1-based line and column of `offset`, as [`crate::error::line_col`] gives them.
    fn line_col(&self, offset: usize) -> (usize, usize) {
        self.lines
            .get_or_init(|| LineIndex::new(self.text))
            .line_col(self.text, offset)
    }

    /// Keeps a warning, up to [`MAX_WARNINGS`] of them: a hostile file can have one per field.
    fn warn(&mut self, w: Warning) {
        if self.warnings.len() < MAX_WARNINGS {
            self.warnings.push(w);
        } else {
            self.warnings_left_out += 1;
        }
    }

    fn found(&self, offset: usize) -> String {
        found_at(self.text, offset)
    }

    /// A recoverable problem: in strict mode the error, in lenient mode a warning saying what
    /// became of the part (`consequence`), and reading goes on.
    fn recover(&mut self, e: ParseError, consequence: &str) -> R<()> {
        if !self.lenient {
            return Err(e);
        }
        self.warn(Warning {
            file: e.file,
            line: e.line,
            column: e.column,
            offset: e.offset,
            kind: e.kind,
            message: format!("expected {}, found {}; {consequence}", e.expected, e.found),
        });
        Ok(())
    }

    /// A lenient-mode note about something read and kept (an X3D node type in a VRML97 file).
    fn note(&mut self, offset: usize, kind: ErrorKind, message: String) {
        let (line, column) = self.line_col(offset);
        self.warn(Warning {
            file: self.file.to_string(),
            line,
            column,
            offset,
            kind,
            message,
        });
    }

    fn scope(&mut self) -> &mut Scope {
        self.scopes.last_mut().expect("a scope is always open")
    }

    fn body(&mut self, p: Pair<'t, Rule>, out: &mut Vec<Statement>) -> R<()> {
        let mut seen_statement = false;
        for item in p.into_inner() {
            match item.as_rule() {
                Rule::profile_stmt | Rule::component_stmt | Rule::unit_stmt | Rule::meta_stmt => {
                    self.x3d_head(item)?
                }
                Rule::EOI => {}
                _ => {
                    if self.x3d && self.profile.is_none() && !seen_statement {
                        let at = self.ps(&item);
                        let e = self.err(at, ErrorKind::X3d, "a PROFILE statement", self.found(at));
                        self.recover(e, "read as the Full profile")?;
                        self.profile = Some("Full".to_string());
                    }
                    seen_statement = true;
                    if let Some(s) = self.statement(item)? {
                        // ISO/IEC 14772-1 4.4.2.1: a file's root nodes are children nodes.
                        if let (Statement::Node(ns), false) = (&s, self.x3d) {
                            self.check_roles(
                                "a root node of the file",
                                catalogue::VRML97_CHILD_NODES,
                                std::slice::from_ref(ns),
                            )?;
                        }
                        out.push(s);
                    }
                }
            }
        }
        if self.x3d && self.profile.is_none() {
            let at = self.text.len();
            let e = self.err(at, ErrorKind::X3d, "a PROFILE statement", "end of file");
            self.recover(e, "read as the Full profile")?;
            self.profile = Some("Full".to_string());
        }
        Ok(())
    }

    fn x3d_head(&mut self, p: Pair<'t, Rule>) -> R<()> {
        let at = self.ps(&p);
        if !self.x3d {
            let e = self.err(
                at,
                ErrorKind::X3d,
                "a node, PROTO or ROUTE (this is a VRML97 file)",
                self.found(at),
            );
            return self.recover(e, "the X3D statement is ignored");
        }
        let rule = p.as_rule();
        let parts: Vec<Pair<Rule>> = p.into_inner().collect();
        match rule {
            Rule::profile_stmt => {
                let name = parts[1].as_str();
                const PROFILES: &[&str] = &[
                    "Core",
                    "Interchange",
                    "Interactive",
                    "MPEG-4",
                    "MPEG4Interactive",
                    "Immersive",
                    "Full",
                    "CADInterchange",
                    "MedicalInterchange",
                ];
                if !PROFILES.contains(&name) {
                    let o = self.ps(&parts[1]);
                    let e = self.err(o, ErrorKind::X3d, "a profile name (Core, Interchange, Interactive, MPEG-4, Immersive, Full, CADInterchange, MedicalInterchange)", quote(name));
                    self.recover(e, "read as the Full profile")?;
                    self.profile = Some("Full".to_string());
                    return Ok(());
                }
                self.profile = Some(name.to_string());
            }
            Rule::component_stmt => {
                let name = parts[1].as_str();
                let level: u32 = parts
                    .get(2)
                    .map_or(Ok(1), |l| l.as_str().parse())
                    .unwrap_or(u32::MAX);
                let o = self.ps(&parts[1]);
                match catalogue::component_max_level(name) {
                    Some(max) if level >= 1 && level <= max => {}
                    Some(max) => {
                        let e = self.err(
                            o,
                            ErrorKind::X3d,
                            format!(
                                "a supported component level (1 to {max} for {})",
                                escape_bounded(name, 80)
                            ),
                            quote(&format!("{name}:{level}")),
                        );
                        return self.recover(e, "the COMPONENT statement is ignored");
                    }
                    None => {
                        let e = self.err(o, ErrorKind::X3d, "a known X3D component", quote(name));
                        return self.recover(e, "the COMPONENT statement is ignored");
                    }
                }
                self.components.push((name.to_string(), level));
            }
            Rule::unit_stmt => {
                let category = parts[1].as_str();
                if !matches!(category, "angle" | "force" | "length" | "mass") {
                    let o = self.ps(&parts[1]);
                    return Err(self.err(
                        o,
                        ErrorKind::X3d,
                        "a unit category (angle, force, length or mass)",
                        quote(category),
                    ));
                }
                let factor =
                    crate::types::number_value(parts[3].as_str(), crate::types::NumKind::Float);
                if !(factor > 0.0 && factor.is_finite()) {
                    let o = self.ps(&parts[3]);
                    return Err(self.err(
                        o,
                        ErrorKind::X3d,
                        "a conversion factor greater than 0",
                        quote(parts[3].as_str()),
                    ));
                }
                self.units
                    .push((category.to_string(), parts[2].as_str().to_string(), factor));
            }
            Rule::meta_stmt => {
                let s =
                    |q: &Pair<Rule>| crate::types::unescape(&q.as_str()[1..q.as_str().len() - 1]);
                self.metas.push((s(&parts[1]), s(&parts[2])));
            }
            _ => {}
        }
        Ok(())
    }

    fn statement(&mut self, p: Pair<'t, Rule>) -> R<Option<Statement>> {
        crate::with_stack(|| self.statement_inner(p))
    }

    fn statement_inner(&mut self, p: Pair<'t, Rule>) -> R<Option<Statement>> {
        Ok(Some(match p.as_rule() {
            Rule::proto => Statement::Proto(self.proto(p)?),
            Rule::externproto => Statement::Proto(self.externproto(p)?),
            Rule::route => Statement::Route(self.route(p)?),
            Rule::import_stmt | Rule::export_stmt => {
                Statement::ImportExport(self.import_export(p)?)
            }
            Rule::def_node | Rule::use_node | Rule::node => match self.node_stmt(p)? {
                Some(ns) => Statement::Node(ns),
                None => return Ok(None),
            },
            _ => return Ok(None),
        }))
    }

    fn import_export(&mut self, p: Pair<'t, Rule>) -> R<Span> {
        let at = self.ps(&p);
        let sp = self.span_of(&p);
        if !self.x3d {
            let e = self.err(
                at,
                ErrorKind::X3d,
                "a node, PROTO or ROUTE (IMPORT/EXPORT are X3D)",
                self.found(at),
            );
            self.recover(e, "the statement is kept in the document and ignored")?;
            return Ok(sp);
        }
        let is_import = p.as_rule() == Rule::import_stmt;
        let ids: Vec<Pair<Rule>> = p.into_inner().filter(|q| q.as_rule() == Rule::id).collect();
        if is_import {
            let local = ids
                .last()
                .map(|q| q.as_str().to_string())
                .unwrap_or_default();
            let inline = &ids[0];
            if !self.scope().defs.contains_key(inline.as_str()) {
                let o = self.ps(inline);
                let e = self.err(
                    o,
                    ErrorKind::UndefinedName,
                    "the DEF name of an Inline",
                    quote(inline.as_str()),
                );
                self.recover(e, "the IMPORT is ignored")?;
            }
            self.scope().imported.push(local);
        } else {
            if self.scopes.len() > 1 && self.scope().body_of.is_some() {
                let e = self.err(
                    at,
                    ErrorKind::X3d,
                    "EXPORT only at the top level of a scene",
                    "'EXPORT'",
                );
                self.recover(e, "the EXPORT is ignored")?;
            }
            let name = &ids[0];
            if !self.scope().defs.contains_key(name.as_str()) {
                let o = self.ps(name);
                let e = self.err(
                    o,
                    ErrorKind::UndefinedName,
                    "a DEF name defined before",
                    quote(name.as_str()),
                );
                self.recover(e, "the EXPORT is ignored")?;
            }
        }
        Ok(sp)
    }

    fn open_scope(&mut self, body_of: Option<ProtoId>, in_proto: Option<ProtoId>) {
        self.scopes.push(Scope {
            body_of,
            in_proto,
            ..Scope::default()
        });
    }

    fn close_scope(&mut self) -> R<()> {
        let routes = std::mem::take(&mut self.scope().routes);
        for r in routes {
            if let Err(e) = self.check_route(r) {
                self.recover(e, "the ROUTE is left out of the scene")?;
                self.routes[r].dropped = true;
            }
        }
        if self.scopes.len() > 1 {
            self.scopes.pop();
        }
        Ok(())
    }

    fn lookup_proto(&self, name: &str) -> Option<ProtoId> {
        self.scopes
            .iter()
            .rev()
            .find_map(|s| s.protos.get(name).copied())
    }

    /// A node statement; `None` for a USE of an unknown name read past in lenient mode.
    fn node_stmt(&mut self, p: Pair<'t, Rule>) -> R<Option<NodeStatement>> {
        crate::with_stack(|| self.node_stmt_inner(p))
    }

    fn node_stmt_inner(&mut self, p: Pair<'t, Rule>) -> R<Option<NodeStatement>> {
        let span = self.span_of(&p);
        match p.as_rule() {
            Rule::use_node => {
                let id = p.into_inner().nth(1).expect("grammar: USE id");
                let name = id.as_str();
                match self.scopes.last().and_then(|s| s.defs.get(name)) {
                    // A node used inside its own body would be its own ancestor: the
                    // scene graph is acyclic (ISO 14772 4.4.2). A Script between the
                    // two may name its ancestors (its fields are not children).
                    Some(&n)
                        if self
                            .open
                            .iter()
                            .position(|&(o, _)| o == n)
                            .is_some_and(|i| self.open[i..].iter().all(|&(_, script)| !script)) =>
                    {
                        let e = self.err(
                            self.ps(&id),
                            ErrorKind::UndefinedName,
                            "a node that is not an ancestor of this USE (a node cannot contain itself)",
                            quote(name),
                        );
                        self.recover(e, "the USE is left out of the scene")?;
                        Ok(None)
                    }
                    Some(&n) => Ok(Some(NodeStatement {
                        node: n,
                        is_use: true,
                        span,
                    })),
                    None => {
                        let e = self.err(
                            self.ps(&id),
                            ErrorKind::UndefinedName,
                            "the name of a node DEFined before in this scope",
                            quote(name),
                        );
                        self.recover(e, "the USE is left out of the scene")?;
                        Ok(None)
                    }
                }
            }
            Rule::def_node => {
                let mut it = p.into_inner();
                let _kw = it.next();
                let name = it.next().expect("grammar: DEF id").as_str().to_string();
                let node = it.next().expect("grammar: DEF id node");
                let id = self.node(node, Some(name), span.start)?;
                Ok(Some(NodeStatement {
                    node: id,
                    is_use: false,
                    span,
                }))
            }
            _ => {
                let id = self.node(p, None, span.start)?;
                Ok(Some(NodeStatement {
                    node: id,
                    is_use: false,
                    span,
                }))
            }
        }
    }

    fn node(&mut self, p: Pair<'t, Rule>, def: Option<String>, start: usize) -> R<NodeId> {
        let span = Span::new(start, self.pe(&p));
        let mut it = p.into_inner();
        let tp = it.next().expect("grammar: node type");
        let type_name = tp.as_str().to_string();
        let type_span = self.span_of(&tp);
        self.depth += 1;
        if self.depth > self.max_depth {
            return Err(self.err(
                start,
                ErrorKind::TooDeep,
                format!("nodes nested at most {} deep", self.max_depth),
                self.found(start),
            ));
        }
        let class = if let Some(pid) = self.lookup_proto(&type_name) {
            NodeClass::Proto(pid)
        } else if let Some(spec) = if self.x3d {
            catalogue::x3d_node(&type_name)
        } else {
            catalogue::vrml97_node(&type_name)
        } {
            NodeClass::Standard(spec)
        } else if let Some(spec) =
            catalogue::mpeg4_face_node(&type_name).filter(|_| self.mpeg4_face_nodes)
        {
            NodeClass::Standard(spec)
        } else if let Some(spec) = catalogue::x3d_node(&type_name).filter(|_| self.lenient) {
            self.note(
                type_span.start,
                ErrorKind::UnknownNodeType,
                format!(
                    "{} is an X3D node type, not a VRML97 one; typed from the X3D table",
                    quote(&type_name)
                ),
            );
            NodeClass::Standard(spec)
        } else {
            let e = self.err(
                type_span.start,
                ErrorKind::UnknownNodeType,
                if self.x3d {
                    "an X3D node type or a PROTO declared before"
                } else {
                    "a VRML97 node type or a PROTO declared before"
                },
                quote(&type_name),
            );
            self.recover(
                e,
                "the node is kept in the document (its fields typed by their values) and left out of the scene",
            )?;
            NodeClass::Unknown
        };
        let id = NodeId(self.nodes.len() as u32);
        let in_proto = self.scopes.last().and_then(|s| s.in_proto);
        self.nodes.push(NodeData {
            type_name,
            type_span,
            def: def.clone(),
            span,
            class,
            fields: Vec::new(),
            body: Vec::new(),
            in_proto,
        });
        // The name is bound before the body so that a Script can USE itself (OpenVRML
        // self-referential-script.wrl) and a ROUTE inside the node can name it.
        if let Some(d) = def {
            self.scope().defs.insert(d, id);
        }
        let is_script = matches!(class, NodeClass::Standard(s) if s.name == "Script")
            || matches!(class, NodeClass::Unknown)
            || (self.x3d
                && matches!(
                    self.nodes[id.0 as usize].type_name.as_str(),
                    "ComposedShader" | "PackagedShader" | "ShaderProgram"
                ));
        self.open.push((id, is_script));
        let mut fields: Vec<FieldItem> = Vec::new();
        // Every field name read so far, and the declared ones (a Script's) with their slot:
        // looked up per field, so a node with many fields stays linear.
        let mut names: std::collections::HashSet<String> = Default::default();
        let mut declared: HashMap<String, Slot> = HashMap::new();
        let mut body: Vec<BodyEntry> = Vec::new();
        let mut prev_end = self.pe(&tp);
        for item in it {
            let item_start = self.ps(&item);
            let item_end = self.pe(&item);
            match item.as_rule() {
                Rule::proto => {
                    let pid = self.proto(item)?;
                    body.push(BodyEntry::Stmt(Statement::Proto(pid)));
                }
                Rule::externproto => {
                    let pid = self.externproto(item)?;
                    body.push(BodyEntry::Stmt(Statement::Proto(pid)));
                }
                Rule::route => {
                    let r = self.route(item)?;
                    body.push(BodyEntry::Stmt(Statement::Route(r)));
                }
                Rule::import_stmt | Rule::export_stmt => {
                    let sp = self.import_export(item)?;
                    body.push(BodyEntry::Stmt(Statement::ImportExport(sp)));
                }
                Rule::interface_decl => {
                    let mut dropped = false;
                    if !is_script {
                        let e = self.err(
                            item_start,
                            ErrorKind::BadDeclaration,
                            "a field name or '}' (only Script declares fields)",
                            self.found(item_start),
                        );
                        self.recover(e, "the declaration is left out of the scene")?;
                        dropped = true;
                    }
                    let mut decl = self.interface_decl(
                        item,
                        DeclSite::Script {
                            prev_end: brace_end(self.text, prev_end),
                        },
                    )?;
                    if names.contains(&decl.name)
                        || class_slot(&class, &self.protos, &decl.name).is_some()
                    {
                        let e = self.err(
                            decl.name_span.end,
                            ErrorKind::BadDeclaration,
                            "a name not declared before in this Script",
                            quote(&decl.name),
                        );
                        self.recover(e, "the declaration is left out of the scene")?;
                        dropped = true;
                    }
                    decl.dropped |= dropped;
                    names.insert(decl.name.clone());
                    if decl.declared {
                        declared.entry(decl.name.clone()).or_insert(Slot {
                            access: decl.access,
                            ty: decl.ty,
                        });
                    }
                    body.push(BodyEntry::Field(fields.len()));
                    fields.push(decl);
                }
                Rule::field_item => {
                    let f = self.field_item(item, &class, &declared)?;
                    names.insert(f.name.clone());
                    body.push(BodyEntry::Field(fields.len()));
                    fields.push(f);
                }
                _ => {}
            }
            prev_end = item_end;
        }
        self.open.pop();
        self.depth -= 1;
        self.nodes[id.0 as usize].fields = fields;
        self.nodes[id.0 as usize].body = body;
        Ok(id)
    }

    /// What the node type (or an earlier Script declaration) says about `name`.
    fn slot(&self, class: &NodeClass, decls: &[FieldItem], name: &str) -> Option<Slot> {
        let declared = |name: &str| {
            decls
                .iter()
                .find(|d| d.declared && d.name == name)
                .map(|d| Slot {
                    access: d.access,
                    ty: d.ty,
                })
        };
        self.slot_with(class, &declared, name)
    }

    /// [`Self::slot`] with the declared fields looked up by `declared`.
    fn slot_with(
        &self,
        class: &NodeClass,
        declared: &dyn Fn(&str) -> Option<Slot>,
        name: &str,
    ) -> Option<Slot> {
        let direct = |name: &str| {
            let v3 = match class {
                NodeClass::Standard(spec) if self.x3d_v3 => catalogue::x3d3_field(spec.name, name),
                _ => None,
            };
            v3.map(|f| Slot {
                access: f.access,
                ty: f.ty,
            })
            .or_else(|| class_slot(class, &self.protos, name))
            .or_else(|| declared(name))
        };
        if let Some(s) = direct(name) {
            return Some(s);
        }
        // An exposedField `x` also answers to `set_x` (eventIn) and `x_changed` (eventOut).
        if let Some(base) = name.strip_prefix("set_")
            && let Some(s) = direct(base).filter(|s| s.access == Access::ExposedField)
        {
            return Some(Slot {
                access: Access::EventIn,
                ty: s.ty,
            });
        }
        if let Some(base) = name.strip_suffix("_changed")
            && let Some(s) = direct(base).filter(|s| s.access == Access::ExposedField)
        {
            return Some(Slot {
                access: Access::EventOut,
                ty: s.ty,
            });
        }
        None
    }

    fn field_item(
        &mut self,
        p: Pair<'t, Rule>,
        class: &NodeClass,
        declared: &HashMap<String, Slot>,
    ) -> R<FieldItem> {
        let span = self.span_of(&p);
        let mut it = p.into_inner();
        let name_p = it.next().expect("grammar: field name");
        let name = name_p.as_str().to_string();
        let name_span = self.span_of(&name_p);
        let vp = it.next().expect("grammar: field value or IS");
        let slot = match self.slot_with(class, &|n| declared.get(n).copied(), &name) {
            Some(s) => Some(s),
            None if matches!(class, NodeClass::Unknown) => None,
            None => {
                let tn = match class {
                    NodeClass::Standard(spec) => spec.name.to_string(),
                    NodeClass::Proto(p) => self.protos[p.0 as usize].name.clone(),
                    NodeClass::Unknown => String::new(),
                };
                let x3d_slot = match class {
                    NodeClass::Standard(spec) if self.lenient && !self.x3d => {
                        catalogue::x3d_node(spec.name).and_then(|x| spec_slot(x, &name))
                    }
                    _ => None,
                };
                if x3d_slot.is_some() {
                    self.note(
                        name_span.start,
                        ErrorKind::UnknownField,
                        format!(
                            "{} is an X3D field of {}, not a VRML97 one; typed from the X3D table",
                            quote(&name),
                            escape_bounded(&tn, 80)
                        ),
                    );
                } else {
                    let e = self.err(
                        name_span.start,
                        ErrorKind::UnknownField,
                        format!("a field or event of {}", escape_bounded(&tn, 80)),
                        quote(&name),
                    );
                    self.recover(
                        e,
                        "the field is kept in the document (typed by its value) and left out of the scene",
                    )?;
                }
                x3d_slot
            }
        };
        let Some(Slot { access, ty }) = slot else {
            // Lenient mode: a field the node type does not have, typed by what it holds.
            let (ty, val) = if vp.as_rule() == Rule::is_ref {
                let sp = self.span_of(&vp);
                let target = vp.into_inner().nth(1).map(|t| t.as_str().to_string());
                let target = target.unwrap_or_default();
                let ty = self
                    .proto_iface(&target)
                    .map_or(FieldType::SFNode, |(_, t)| t);
                (ty, Val::Is { target, span: sp })
            } else {
                let (vspan, shape) = self.field_value(vp)?;
                (shape_type(&shape), Val::Value { span: vspan, shape })
            };
            return Ok(FieldItem {
                name,
                name_span,
                access: Access::ExposedField,
                ty,
                val,
                declared: false,
                span,
                dropped: true,
            });
        };
        if vp.as_rule() == Rule::is_ref {
            let (val, dropped) = match self.is_ref(vp.clone(), access, ty) {
                Ok(val) => (val, false),
                Err(e) => {
                    self.recover(e, "the field is left out of the scene")?;
                    let sp = self.span_of(&vp);
                    let target = vp.into_inner().nth(1).map(|t| t.as_str().to_string());
                    let target = target.unwrap_or_default();
                    (Val::Is { target, span: sp }, true)
                }
            };
            return Ok(FieldItem {
                name,
                name_span,
                access,
                ty,
                val,
                declared: false,
                span,
                dropped,
            });
        }
        let vstart = self.ps(&vp);
        let mut dropped = false;
        if !access.has_value() {
            let e = self.err(
                vstart,
                ErrorKind::ValueForEvent,
                format!("IS (the {} {} cannot have a value)", access, quote(&name)),
                self.found(vstart),
            );
            self.recover(e, "the value is left out of the scene")?;
            dropped = true;
        }
        let (vspan, shape, decoded) = self.field_value_as(vp, Some(ty))?;
        let mut ty = ty;
        if let Err(e) = self.check_value(ty, &shape, vspan) {
            self.recover(e, "the field is left out of the scene")?;
            dropped = true;
        }
        if let (Some(v), false, Shape::Numbers { body, .. }) = (decoded, dropped, &shape) {
            self.decoded.insert(body.start, v);
        }
        if dropped {
            // Typed by its shape, so that decoding it never reads what is not there.
            if self.check_value(ty, &shape, vspan).is_err() {
                ty = shape_type(&shape);
            }
        } else if let (NodeClass::Standard(spec), Shape::Nodes { items, .. }, false) =
            (class, &shape, self.x3d)
            && let Some(allowed) = catalogue::vrml97_role(spec.name, &name)
        {
            self.check_roles(&format!("{}.{name}", spec.name), allowed, items)?;
        }
        Ok(FieldItem {
            name,
            name_span,
            access,
            ty,
            val: Val::Value { span: vspan, shape },
            declared: false,
            span,
            dropped,
        })
    }

    /// The standard node type a node stands for: its own, or for a PROTO instance the type of
    /// the first node of the PROTO's body; `None` for EXTERNPROTO instances (unknown).
    fn effective_type(&self, n: NodeId) -> Option<&'static str> {
        let mut n = n;
        // PROTO bodies cannot contain their own PROTO, so this ends; the bound is for safety.
        for _ in 0..self.protos.len() + 1 {
            match self.nodes[n.0 as usize].class {
                NodeClass::Standard(spec) => return Some(spec.name),
                NodeClass::Unknown => return None,
                NodeClass::Proto(p) => {
                    let pd = &self.protos[p.0 as usize];
                    n = pd.body.iter().find_map(|s| match s {
                        Statement::Node(ns) => Some(ns.node),
                        _ => None,
                    })?;
                }
            }
        }
        None
    }

    /// Checks that the nodes given to a VRML97 node field are of a type it may hold.
    /// In lenient mode a node in the wrong role is a warning and left out of the scene, and
    /// X3D node types (which VRML97's roles do not name) pass.
    fn check_roles(&mut self, place: &str, allowed: &[&str], items: &[NodeStatement]) -> R<()> {
        for it in items {
            let Some(t) = self.effective_type(it.node) else {
                continue;
            };
            // BIFS face nodes are MPEG-4's own children nodes; VRML97 roles do not name them.
            let bifs = self.mpeg4_face_nodes && catalogue::mpeg4_face_node(t).is_some();
            let x3d_type = self.lenient && catalogue::vrml97_node(t).is_none();
            if !allowed.contains(&t) && !bifs && !x3d_type {
                let d = &self.nodes[it.node.0 as usize];
                let at = if it.is_use {
                    it.span.start
                } else {
                    d.type_span.start
                };
                let what = if allowed.len() > 4 {
                    if allowed.contains(&"Shape") {
                        "a children node".to_string()
                    } else {
                        "a geometry node".to_string()
                    }
                } else {
                    allowed.join(" or ")
                };
                let shown = if d.type_name == t {
                    quote(t)
                } else {
                    format!("{} (a {t})", quote(&d.type_name))
                };
                let e = self.err(
                    at,
                    ErrorKind::TypeMismatch,
                    format!("{what} for {place}"),
                    shown,
                );
                self.recover(e, "the node is left out of the scene")?;
                self.omit.insert(it.span.start);
            }
        }
        Ok(())
    }

    /// The PROTO whose body we are in, and the access/type of its interface field `name`.
    fn proto_iface(&self, name: &str) -> Option<(Access, FieldType)> {
        let pid = self.scopes.last()?.body_of?;
        self.protos[pid.0 as usize]
            .interface
            .iter()
            .find(|f| f.name == name)
            .map(|f| (f.access, f.ty))
    }

    fn is_ref(&mut self, p: Pair<'t, Rule>, access: Access, ty: FieldType) -> R<Val> {
        let span = self.span_of(&p);
        let target_p = p.into_inner().nth(1).expect("grammar: IS id");
        let target = target_p.as_str().to_string();
        if self.scopes.last().and_then(|s| s.body_of).is_none() {
            return Err(self.err(
                span.start,
                ErrorKind::BadIs,
                "a node or '[' (IS is only allowed in a PROTO body)",
                "'IS'",
            ));
        }
        let end = self.pe(&target_p);
        let Some((pa, pty)) = self.proto_iface(&target) else {
            return Err(self.err(
                self.ps(&target_p),
                ErrorKind::BadIs,
                "a field or event of the enclosing PROTO's interface",
                quote(&target),
            ));
        };
        // ISO/IEC 14772-1 4.8.3, table 4.4: which node access can be IS'ed to which interface access.
        let ok = match access {
            Access::ExposedField => true,
            a => a == pa,
        };
        if pty != ty || !ok {
            return Err(self.err(
                end,
                ErrorKind::BadIs,
                format!("a PROTO interface compatible with {access} {ty}"),
                format!("{} ({pa} {pty})", quote(&target)),
            ));
        }
        Ok(Val::Is { target, span })
    }

    fn interface_decl(&mut self, p: Pair<'t, Rule>, site: DeclSite) -> R<FieldItem> {
        let span = self.span_of(&p);
        let mut it = p.into_inner();
        let acc_p = it.next().expect("grammar: access");
        let access_word = acc_p.as_str();
        let access = Access::from_keyword(access_word).expect("grammar: access keyword");
        if !self.x3d
            && !matches!(
                access_word,
                "field" | "exposedField" | "eventIn" | "eventOut"
            )
        {
            let o = self.ps(&acc_p);
            let e = self.err(
                o,
                ErrorKind::BadDeclaration,
                "field, exposedField, eventIn or eventOut (X3D keywords are not VRML97)",
                quote(access_word),
            );
            self.recover(e, "read as the X3D keyword")?;
        }
        if let DeclSite::Script { prev_end } = site
            && access == Access::ExposedField
            && !self.x3d
        {
            // Reported where the last good element ended, as OpenVRML does.
            let e = self.err(prev_end, ErrorKind::BadDeclaration, "an interface declaration, a field declaration, PROTO, EXTERNPROTO, ROUTE, or '}' (a VRML97 Script cannot declare an exposedField)", quote(access_word));
            self.recover(e, "read as an X3D inputOutput")?;
        }
        let ty_p = it.next().expect("grammar: type");
        let ty = match FieldType::from_name(ty_p.as_str()) {
            Some(t) if t.is_vrml97() || self.x3d => t,
            Some(t) if self.lenient => {
                self.note(
                    self.ps(&ty_p),
                    ErrorKind::BadDeclaration,
                    format!("{} is an X3D field type, not a VRML97 one", quote(t.name())),
                );
                t
            }
            _ => {
                return Err(self.err(
                    self.ps(&ty_p),
                    ErrorKind::BadDeclaration,
                    if self.x3d {
                        "a field type"
                    } else {
                        "a VRML97 field type"
                    },
                    quote(ty_p.as_str()),
                ));
            }
        };
        let name_p = it.next().expect("grammar: name");
        let name = name_p.as_str().to_string();
        let name_span = self.span_of(&name_p);
        let val_p = it.next();
        let val = match val_p {
            None => {
                if access.has_value() && !matches!(site, DeclSite::Extern) {
                    let o = name_span.end;
                    return Err(self.err(
                        o,
                        ErrorKind::Syntax,
                        format!("a value for {access} {ty} {}", escape_bounded(&name, 80)),
                        self.found(skip_ws(self.text, o)),
                    ));
                }
                Val::Absent
            }
            Some(v) if v.as_rule() == Rule::is_ref => {
                if !matches!(site, DeclSite::Script { .. }) {
                    let o = self.ps(&v);
                    return Err(self.err(
                        o,
                        ErrorKind::BadIs,
                        "an interface declaration or ']'",
                        "'IS'",
                    ));
                }
                self.is_ref(v, access, ty)?
            }
            Some(v) => {
                let o = self.ps(&v);
                if matches!(site, DeclSite::Extern) {
                    return Err(self.err(
                        o,
                        ErrorKind::Syntax,
                        "an interface declaration or ']' (EXTERNPROTO fields have no values)",
                        self.found(o),
                    ));
                }
                if !access.has_value() {
                    return Err(self.err(
                        o,
                        ErrorKind::ValueForEvent,
                        format!("an interface declaration (an {access} has no value)"),
                        self.found(o),
                    ));
                }
                // A PROTO field default is its own DEF/USE scope (OpenVRML
                // use-def-in-different-proto-default-value.wrl).
                let own_scope = matches!(site, DeclSite::Proto(_));
                if own_scope {
                    let inp = match site {
                        DeclSite::Proto(pid) => Some(pid),
                        _ => None,
                    };
                    self.open_scope(None, inp);
                }
                let r = self.field_value(v);
                if own_scope {
                    self.close_scope()?;
                }
                let (vspan, shape) = r?;
                self.check_value(ty, &shape, vspan)?;
                Val::Value { span: vspan, shape }
            }
        };
        Ok(FieldItem {
            name,
            name_span,
            access,
            ty,
            val,
            declared: true,
            span,
            dropped: false,
        })
    }

    fn interfaces(&mut self, p: Pair<'t, Rule>, site: DeclSite) -> R<Vec<FieldItem>> {
        let mut out: Vec<FieldItem> = Vec::new();
        for d in p.into_inner() {
            let decl = self.interface_decl(d, site)?;
            let clash = out.iter().any(|f| {
                if f.name == decl.name {
                    return true;
                }
                let implied = |e: &FieldItem, other: &str| {
                    e.access == Access::ExposedField
                        && (other == format!("set_{}", e.name)
                            || other == format!("{}_changed", e.name))
                };
                implied(f, &decl.name) || implied(&decl, &f.name)
            });
            if clash {
                let e = self.err(
                    decl.name_span.end,
                    ErrorKind::BadDeclaration,
                    "a name that does not conflict with an earlier declaration",
                    quote(&decl.name),
                );
                // The earlier declaration is the one instances and IS find.
                self.recover(e, "the earlier declaration wins")?;
            }
            out.push(decl);
        }
        Ok(out)
    }

    fn proto(&mut self, p: Pair<'t, Rule>) -> R<ProtoId> {
        let span = self.span_of(&p);
        let mut it = p.into_inner();
        let _kw = it.next();
        let name_p = it.next().expect("grammar: PROTO name");
        let name = name_p.as_str().to_string();
        let pid = ProtoId(self.protos.len() as u32);
        self.protos.push(ProtoData {
            name: name.clone(),
            span,
            external: false,
            interface: Vec::new(),
            body: Vec::new(),
            urls: Vec::new(),
        });
        let iface = it.next().expect("grammar: interfaces");
        let interface = self.interfaces(iface, DeclSite::Proto(pid))?;
        self.protos[pid.0 as usize].interface = interface;
        // Declared before the body: a PROTO may not instantiate itself, but nested PROTOs and
        // later statements see it.
        self.open_scope(Some(pid), Some(pid));
        let mut body = Vec::new();
        let mut first = true;
        for s in it {
            if first && let Rule::use_node = s.as_rule() {
                let o = self.ps(&s);
                return Err(self.err(
                    o,
                    ErrorKind::Syntax,
                    "a node or DEF (the first node of a PROTO body cannot be USE)",
                    "'USE'",
                ));
            }
            if matches!(s.as_rule(), Rule::node | Rule::def_node) {
                first = false;
            }
            if let Some(st) = self.statement(s)? {
                body.push(st);
            }
        }
        self.close_scope()?;
        if !body.iter().any(|s| matches!(s, Statement::Node(_))) {
            let o = span.end - 1;
            return Err(self.err(o, ErrorKind::Syntax, "a node in the PROTO body", "'}'"));
        }
        self.protos[pid.0 as usize].body = body;
        self.scope().protos.insert(name, pid);
        Ok(pid)
    }

    fn externproto(&mut self, p: Pair<'t, Rule>) -> R<ProtoId> {
        let span = self.span_of(&p);
        let mut it = p.into_inner();
        let _kw = it.next();
        let name = it.next().expect("grammar: name").as_str().to_string();
        let iface = it.next().expect("grammar: interfaces");
        let interface = self.interfaces(iface, DeclSite::Extern)?;
        let urls_p = it.next().expect("grammar: url list");
        let (uspan, shape) = self.field_value(urls_p)?;
        self.check_value(FieldType::MFString, &shape, uspan)?;
        let pid = ProtoId(self.protos.len() as u32);
        let mut doc_urls = Vec::new();
        if let Shape::Strings { items, .. } = &shape {
            for s in items {
                doc_urls.push(crate::types::unescape(&self.text[s.start + 1..s.end - 1]));
            }
        }
        self.protos.push(ProtoData {
            name: name.clone(),
            span,
            external: true,
            interface,
            body: Vec::new(),
            urls: doc_urls,
        });
        self.scope().protos.insert(name, pid);
        Ok(pid)
    }

    fn route(&mut self, p: Pair<'t, Rule>) -> R<usize> {
        let span = self.span_of(&p);
        let ids: Vec<Pair<Rule>> = p.into_inner().filter(|q| q.as_rule() == Rule::id).collect();
        let s = |i: usize| ids[i].as_str().to_string();
        let idx = self.routes.len();
        let (body_of, in_proto) = self
            .scopes
            .last()
            .map_or((None, None), |s| (s.body_of, s.in_proto));
        self.routes.push(RouteData {
            from: (s(0), s(1)),
            to: (s(2), s(3)),
            from_node: None,
            to_node: None,
            span,
            body_of,
            in_proto,
            dropped: false,
        });
        self.scope().routes.push(idx);
        Ok(idx)
    }

    /// Checks a ROUTE at the end of its scope (OpenVRML route-*.wrl give the positions).
    fn check_route(&mut self, idx: usize) -> R<()> {
        let r = self.routes[idx].clone();
        let text = self.text;
        // Offsets of the four names inside the statement, in order.
        let mut offs = Vec::new();
        {
            let mut pos = r.span.start + "ROUTE".len();
            for name in [&r.from.0, &r.from.1, &r.to.0, &r.to.1] {
                let at = text[pos..r.span.end]
                    .find(name.as_str())
                    .map_or(pos, |i| i + pos);
                offs.push(at);
                pos = at + name.len();
            }
        }
        let scope = self.scopes.last().expect("scope");
        let lookup = |name: &str| scope.defs.get(name).copied();
        let imported = |name: &str| scope.imported.iter().any(|i| i == name);
        let from = lookup(&r.from.0);
        let to = lookup(&r.to.0);
        if from.is_none() && !imported(&r.from.0) {
            return Err(self.err(
                offs[0],
                ErrorKind::UndefinedName,
                "the DEF name of a node in this scope",
                quote(&r.from.0),
            ));
        }
        if to.is_none() && !imported(&r.to.0) {
            return Err(self.err(
                offs[2],
                ErrorKind::UndefinedName,
                "the DEF name of a node in this scope",
                quote(&r.to.0),
            ));
        }
        self.routes[idx].from_node = from;
        self.routes[idx].to_node = to;
        let unknown = |n: Option<NodeId>| {
            n.is_some_and(|n| matches!(self.nodes[n.0 as usize].class, NodeClass::Unknown))
        };
        if unknown(from) || unknown(to) {
            // The unknown node's own warning says it is left out; so is what it routes.
            self.routes[idx].dropped = true;
            return Ok(());
        }
        let out_ty = match from {
            Some(n) => self.event_slot(n, &r.from.1, true),
            None => Ok(None),
        };
        let out_ty = match out_ty {
            Ok(t) => t,
            Err(()) => {
                let e = offs[1] + r.from.1.len();
                return Err(self.err(
                    e,
                    ErrorKind::BadRoute,
                    "an eventOut identifier",
                    quote(&r.from.1),
                ));
            }
        };
        let in_ty = match to {
            Some(n) => self.event_slot(n, &r.to.1, false),
            None => Ok(None),
        };
        let in_ty = match in_ty {
            Ok(t) => t,
            Err(()) => {
                let e = offs[3] + r.to.1.len();
                return Err(self.err(
                    e,
                    ErrorKind::BadRoute,
                    "an eventIn identifier",
                    quote(&r.to.1),
                ));
            }
        };
        if let (Some(a), Some(b)) = (out_ty, in_ty)
            && a != b
        {
            let e = offs[3] + r.to.1.len();
            return Err(self.err(
                e,
                ErrorKind::BadRoute,
                format!(
                    "an eventIn of type {a} (eventIn value type does not match eventOut value type)"
                ),
                format!("{} of type {b}", quote(&r.to.1)),
            ));
        }
        Ok(())
    }

    /// The type of event `name` of node `n` (`Ok(None)` when unknown, i.e. an X3D shape-typed
    /// node); `Err` when the node has no such event in that direction.
    fn event_slot(&self, n: NodeId, name: &str, out: bool) -> Result<Option<FieldType>, ()> {
        let d = &self.nodes[n.0 as usize];
        let find = |nm: &str| -> Option<Slot> {
            self.slot(&d.class, &d.fields, nm)
                .or_else(|| match d.class {
                    // Lenient mode: VRML97 nodes also have their X3D events (PlaneSensor.isOver).
                    NodeClass::Standard(spec) if self.lenient && !self.x3d => {
                        catalogue::x3d_node(spec.name).and_then(|x| spec_slot(x, nm))
                    }
                    _ => None,
                })
        };
        let fits = |s: &Slot| {
            if out {
                s.access.sends_events()
            } else {
                s.access.accepts_events()
            }
        };
        if let Some(s) = find(name) {
            return if fits(&s) { Ok(Some(s.ty)) } else { Err(()) };
        }
        // Like OpenVRML, `x` also names an eventOut `x_changed` or an eventIn `set_x`.
        let other = if out {
            format!("{name}_changed")
        } else {
            format!("set_{name}")
        };
        if let Some(s) = find(&other) {
            return if fits(&s) { Ok(Some(s.ty)) } else { Err(()) };
        }
        Err(())
    }

    /// Reads a `field_value` pair into its shape.
    fn field_value(&mut self, p: Pair<'t, Rule>) -> R<(Span, Shape)> {
        self.field_value_as(p, None)
            .map(|(span, shape, _)| (span, shape))
    }

    /// [`Self::field_value`] for a field of type `ty`: a large number array of a type
    /// [`crate::types::check_decode`] decodes comes back decoded too, from the one pass that
    /// checks it.
    fn field_value_as(
        &mut self,
        p: Pair<'t, Rule>,
        ty: Option<FieldType>,
    ) -> R<(Span, Shape, Option<crate::types::Decoded>)> {
        let mut decoded = None;
        let inner = p.into_inner().next().expect("grammar: value");
        let span = self.span_of(&inner);
        let shape = match inner.as_rule() {
            Rule::null_value => Shape::Null,
            Rule::def_node | Rule::use_node | Rule::node => Shape::Nodes {
                // Empty only for a USE of an unknown name read past in lenient mode.
                items: self.node_stmt(inner)?.into_iter().collect(),
                bracketed: false,
            },
            Rule::num_array => {
                let body = inner
                    .into_inner()
                    .next()
                    .map_or(Span::new(span.start + 1, span.start + 1), |b| {
                        self.span_of(&b)
                    });
                if body.end - body.start >= HOLE_MIN
                    && self
                        .holes
                        .list
                        .binary_search_by(|h| h.1.cmp(&body.start))
                        .is_ok()
                {
                    self.holes_used += 1;
                }
                let want =
                    ty.filter(|_| self.keep_decoded_arrays && body.end - body.start >= HOLE_MIN);
                let (shape, d) = self.numbers(body, true, want)?;
                decoded = d;
                shape
            }
            Rule::num_run => self.numbers(span, false, None)?.0,
            Rule::string => Shape::Strings {
                items: vec![span],
                bracketed: false,
            },
            Rule::bool_value => Shape::Bools {
                items: vec![inner.as_str() == "TRUE"],
                bracketed: false,
            },
            Rule::mf_array => {
                let mut nodes = Vec::new();
                let mut strings = Vec::new();
                let mut bools = Vec::new();
                let mut first: Option<Rule> = None;
                for item in inner.into_inner() {
                    let r = match item.as_rule() {
                        Rule::def_node | Rule::use_node | Rule::node => Rule::node,
                        r => r,
                    };
                    let at = self.ps(&item);
                    match first {
                        None => first = Some(r),
                        Some(f) if f != r => {
                            let what = match f {
                                Rule::node => "a node or ']'",
                                Rule::string => "a string or ']'",
                                _ => "TRUE, FALSE or ']'",
                            };
                            return Err(self.err(
                                at,
                                ErrorKind::TypeMismatch,
                                what,
                                self.found(at),
                            ));
                        }
                        _ => {}
                    }
                    match r {
                        Rule::node => nodes.extend(self.node_stmt(item)?),
                        Rule::string => strings.push(self.span_of(&item)),
                        Rule::bool_value => bools.push(item.as_str() == "TRUE"),
                        _ => {
                            return Err(self.err(
                                at,
                                ErrorKind::TypeMismatch,
                                "a node, a string or TRUE/FALSE",
                                self.found(at),
                            ));
                        }
                    }
                }
                match first {
                    Some(Rule::string) => Shape::Strings {
                        items: strings,
                        bracketed: true,
                    },
                    Some(Rule::bool_value) => Shape::Bools {
                        items: bools,
                        bracketed: true,
                    },
                    _ => Shape::Nodes {
                        items: nodes,
                        bracketed: true,
                    },
                }
            }
            _ => Shape::Null,
        };
        Ok((span, shape, decoded))
    }

    /// The shape of number text; with `want`, also its values as that type where
    /// [`crate::types::check_decode`] decodes it.
    fn numbers(
        &self,
        body: Span,
        bracketed: bool,
        want: Option<FieldType>,
    ) -> R<(Shape, Option<crate::types::Decoded>)> {
        let (b, s, e) = (self.text.as_bytes(), body.start, body.end);
        let stats = match want {
            Some(ty) => crate::types::check_decode(b, s, e, ty),
            None => crate::types::validate_numbers(b, s, e).map(|st| (st, None)),
        };
        match stats {
            Ok((st, decoded)) if !(st.floats && st.hex) => Ok((
                Shape::Numbers {
                    count: st.count,
                    bracketed,
                    ints: !st.floats,
                    hex: st.hex,
                    body,
                },
                decoded,
            )),
            Ok(_) => {
                let o = body.start;
                Err(self.err(
                    o,
                    ErrorKind::TypeMismatch,
                    "numbers of one kind (hex integers cannot mix with floats)",
                    self.found(o),
                ))
            }
            Err(off) => {
                let expected = if bracketed {
                    "a number or ']'"
                } else {
                    "a number"
                };
                Err(self.err(off, ErrorKind::TypeMismatch, expected, self.found(off)))
            }
        }
    }

    /// Checks that a value's shape fits the field type.
    fn check_value(&self, ty: FieldType, shape: &Shape, span: Span) -> R<()> {
        let (scalar, arity) = ty.shape();
        let mf = ty.is_mf();
        let at = span.start;
        let bad = |what: String| Err(self.err(at, ErrorKind::TypeMismatch, what, self.found(at)));
        let describe = || format!("an {ty} value");
        match shape {
            Shape::Numbers {
                count,
                bracketed,
                ints,
                hex,
                ..
            } => {
                if *count == 0 && *bracketed && mf {
                    return Ok(());
                }
                match scalar {
                    Scalar::Float | Scalar::Double | Scalar::Int => {
                        if scalar == Scalar::Int && !ints {
                            return self.first_non_int(span, ty);
                        }
                        if scalar != Scalar::Int && *hex {
                            return bad(format!("{} (hex is only for integers)", describe()));
                        }
                        if !mf && *bracketed {
                            return bad(format!(
                                "{} ({arity} number{}, without brackets)",
                                describe(),
                                if arity == 1 { "" } else { "s" }
                            ));
                        }
                        let ok = if mf && *bracketed {
                            count % arity == 0
                        } else {
                            *count == arity
                        };
                        if !ok {
                            return bad(format!(
                                "{} ({} numbers, found {count})",
                                describe(),
                                if mf && *bracketed {
                                    format!("a multiple of {arity}")
                                } else {
                                    arity.to_string()
                                }
                            ));
                        }
                        Ok(())
                    }
                    Scalar::Image => {
                        if !ints {
                            return self.first_non_int(span, ty);
                        }
                        if !mf && *bracketed {
                            return bad(format!(
                                "{} (width height components pixels..., without brackets)",
                                describe()
                            ));
                        }
                        let nums = crate::types::decode_numbers(
                            self.text.as_bytes(),
                            if *bracketed {
                                span.start + 1
                            } else {
                                span.start
                            },
                            if *bracketed { span.end - 1 } else { span.end },
                            Scalar::Int,
                        );
                        let mut i = 0;
                        let mut images = 0;
                        while i < nums.len() {
                            if i + 3 > nums.len() {
                                return bad(format!(
                                    "{} (width, height and components)",
                                    describe()
                                ));
                            }
                            let (w, h, c) = (nums[i], nums[i + 1], nums[i + 2]);
                            if w < 0.0 || h < 0.0 || !(0.0..=4.0).contains(&c) {
                                return bad(format!(
                                    "{} (width, height >= 0 and 0 to 4 components)",
                                    describe()
                                ));
                            }
                            let n = w * h;
                            i += 3;
                            if (nums.len() - i) < n as usize && n > 0.0
                                || n > (nums.len() - i) as f64
                            {
                                return bad(format!(
                                    "{} ({} pixels, found {})",
                                    describe(),
                                    n,
                                    nums.len() - i
                                ));
                            }
                            i += n as usize;
                            images += 1;
                            if !mf && i < nums.len() {
                                return bad(format!("{} ({} pixels, found more)", describe(), n));
                            }
                        }
                        if images == 0 && !mf {
                            return bad(format!(
                                "{} (width height components pixels...)",
                                describe()
                            ));
                        }
                        Ok(())
                    }
                    _ => bad(format!("{} ({})", describe(), scalar_words(scalar))),
                }
            }
            Shape::Strings { items, bracketed } => {
                if scalar != Scalar::String {
                    return bad(format!("{} ({})", describe(), scalar_words(scalar)));
                }
                if !mf && (*bracketed || items.len() != 1) {
                    return bad(format!("{} (one string, without brackets)", describe()));
                }
                Ok(())
            }
            Shape::Bools { items, bracketed } => {
                if scalar != Scalar::Bool {
                    return bad(format!("{} ({})", describe(), scalar_words(scalar)));
                }
                if !mf && (*bracketed || items.len() != 1) {
                    return bad(format!("{} (TRUE or FALSE)", describe()));
                }
                Ok(())
            }
            Shape::Nodes { items, bracketed } => {
                if scalar != Scalar::Node {
                    return bad(format!("{} ({})", describe(), scalar_words(scalar)));
                }
                // No item and no brackets: a USE read past in lenient mode, as NULL.
                let dropped_use = items.is_empty() && !bracketed;
                if !mf && !dropped_use && (*bracketed || items.len() != 1) {
                    return bad(format!(
                        "{} (one node or NULL, without brackets)",
                        describe()
                    ));
                }
                Ok(())
            }
            Shape::Null => {
                if ty != FieldType::SFNode {
                    return bad(format!("{} ({})", describe(), scalar_words(scalar)));
                }
                Ok(())
            }
        }
    }

    fn first_non_int(&self, span: Span, ty: FieldType) -> R<()> {
        let b = self.text.as_bytes();
        let mut off = span.start;
        let mut i = span.start;
        while i < span.end {
            match b[i] {
                b' ' | b'\t' | b'\r' | b'\n' | b',' | b'[' | b']' => i += 1,
                b'#' => {
                    while i < span.end && b[i] != b'\n' && b[i] != b'\r' {
                        i += 1;
                    }
                }
                _ => match crate::types::lex_number(&b[..span.end], i) {
                    Some((_, NumKind::Float)) => {
                        off = i;
                        break;
                    }
                    Some((j, _)) => i = j,
                    None => {
                        off = i;
                        break;
                    }
                },
            }
        }
        Err(self.err(
            off,
            ErrorKind::TypeMismatch,
            format!("an integer ({ty})"),
            self.found(off),
        ))
    }
}

/// The type a value's shape suggests, for a field no table types (lenient mode): one number an
/// SFInt32 or SFFloat, two to four an SFVec2f, SFVec3f or SFRotation, a bracketed run an MFInt32
/// or MFFloat, strings, booleans and nodes SF or MF by their brackets.
fn shape_type(shape: &Shape) -> FieldType {
    use FieldType as T;
    match shape {
        Shape::Numbers {
            count, hex: true, ..
        } => {
            if *count == 1 {
                T::SFInt32
            } else {
                T::MFInt32
            }
        }
        Shape::Numbers {
            count,
            bracketed: false,
            ints,
            ..
        } => match (count, ints) {
            (1, true) => T::SFInt32,
            (1, false) => T::SFFloat,
            (2, _) => T::SFVec2f,
            (3, _) => T::SFVec3f,
            (4, _) => T::SFRotation,
            (_, true) => T::MFInt32,
            (_, false) => T::MFFloat,
        },
        Shape::Numbers { ints: true, .. } => T::MFInt32,
        Shape::Numbers { .. } => T::MFFloat,
        Shape::Strings { bracketed, .. } => {
            if *bracketed {
                T::MFString
            } else {
                T::SFString
            }
        }
        Shape::Bools { bracketed, .. } => {
            if *bracketed {
                T::MFBool
            } else {
                T::SFBool
            }
        }
        Shape::Nodes { bracketed, .. } => {
            if *bracketed {
                T::MFNode
            } else {
                T::SFNode
            }
        }
        Shape::Null => T::SFNode,
    }
}

fn scalar_words(s: Scalar) -> &'static str {
    match s {
        Scalar::Bool => "TRUE or FALSE",
        Scalar::Float | Scalar::Double => "numbers",
        Scalar::Int => "integers",
        Scalar::String => "strings",
        Scalar::Node => "a node, USE or NULL",
        Scalar::Image => "width height components pixels...",
    }
}

fn class_slot(class: &NodeClass, protos: &[ProtoData], name: &str) -> Option<Slot> {
    match class {
        NodeClass::Standard(spec) => spec_slot(spec, name),
        NodeClass::Proto(p) => protos[p.0 as usize]
            .interface
            .iter()
            .find(|f| f.name == name)
            .map(|f| Slot {
                access: f.access,
                ty: f.ty,
            }),
        NodeClass::Unknown => None,
    }
}

fn spec_slot(spec: &NodeSpec, name: &str) -> Option<Slot> {
    spec.field(name).map(|f| Slot {
        access: f.access,
        ty: f.ty,
    })
}

#[derive(Clone, Copy)]
enum DeclSite {
    Proto(ProtoId),
    Extern,
    Script { prev_end: usize },
}

/// The offset just after the `{` that opens a node body, or `end` itself.
fn brace_end(text: &str, end: usize) -> usize {
    let rest = &text[end..];
    match rest.find('{') {
        Some(i) if rest[..i].trim().is_empty() => end + i + 1,
        _ => end,
    }
}

fn skip_ws(text: &str, mut i: usize) -> usize {
    let b = text.as_bytes();
    while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\r' | b'\n' | b',') {
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::{Rule, VrmlGrammar};
    use pest::Parser;

    /// Annex A.3: IdRestChars are every character but 0x00-0x20 `" # ' , . [ \ ] { }` 0x7f;
    /// IdFirstChars also exclude digits, `+` and `-`.
    fn annex_rest(c: char) -> bool {
        !(c <= ' ' || c == '\u{7f}' || "\"#',.[\\]{}".contains(c))
    }
    fn annex_first(c: char) -> bool {
        annex_rest(c) && !c.is_ascii_digit() && c != '+' && c != '-'
    }

    /// The range-based identifier rules accept exactly the characters of the standard's classes.
    #[test]
    fn identifier_characters_are_annex_a() {
        let chars = (0u32..0x300)
            .chain([0x7ff, 0x800, 0xfffd, 0x1_0000, 0x10_ffff])
            .filter_map(char::from_u32);
        for c in chars {
            let first = VrmlGrammar::parse(Rule::id, &c.to_string())
                .is_ok_and(|mut p| p.next().unwrap().as_str().len() == c.len_utf8());
            assert_eq!(first, annex_first(c), "first {c:?} U+{:04X}", c as u32);
            let text = format!("a{c}");
            let rest = VrmlGrammar::parse(Rule::id, &text)
                .is_ok_and(|mut p| p.next().unwrap().as_str() == text);
            assert_eq!(rest, annex_rest(c), "rest {c:?} U+{:04X}", c as u32);
        }
    }
}
