//! The X3D XML encoding (ISO/IEC 19776-1: `.x3d`, gzipped `.x3dz`), read into the same
//! [`Document`] as the classic encoding.
//!
//! ISO/IEC 19776-1 and 19776-2 encode one abstract scene graph, element for node, attribute
//! for field, and the standard defines the one from the other. So an XML file is transcoded,
//! element by element, into the classic encoding (`DEF`/`USE`, `ProtoDeclare` as `PROTO`,
//! `ExternProtoDeclare` as `EXTERNPROTO`, `ProtoInstance` with `fieldValue`s as an instance,
//! `IS`/`connect`, `ROUTE`, `IMPORT`/`EXPORT`, `Script` and shader `field` declarations, the
//! `head`'s `component`/`unit`/`meta`), children placed by their `containerField` (or the
//! node type's default, [`crate::x3d_container`]), attribute values typed from the X3D node
//! table and written in classic syntax (SFString quoted, SFBool `TRUE`/`FALSE`, MF values
//! bracketed). That text goes through the one classic parser, so both encodings get the same
//! typing, checks, warnings, PROTO expansion and [`crate::Scene`]. Every error and warning is
//! mapped back to the XML file's line and column (a segment map from the classic text to the
//! XML bytes it came from: exact inside values copied as written, else the attribute or
//! element it came from).
//!
//! The document's [`Document::text`] (and so [`Document::write_lossless`]) is that classic
//! transcoding, not the XML: spans and [`crate::Warning::offset`] are offsets into it; lines
//! and columns are the XML file's. Attribute values are checked before they are copied
//! (numbers only where numbers go, names as VRML ids), so no value can change the structure
//! of the transcoded text. Entity declarations in a DOCTYPE are refused (X3D files have none,
//! and entity expansion is the one way a small XML file grows huge).

use std::collections::HashMap;

use roxmltree::{Node, NodeType};

use crate::error::{ErrorKind, ParseError, Warning, line_col, quote};
use crate::types::FieldType;
use crate::{Document, Limits, Mode};

/// Whether decoded text is XML (an X3D XML file) rather than the classic encoding.
pub(crate) fn is_xml(text: &str) -> bool {
    text.trim_start_matches('\u{feff}')
        .trim_start()
        .starts_with('<')
}

/// Parses X3D XML text into a [`Document`] (through its classic transcoding). The document
/// keeps the text (for writing back and for positions), so it is taken, not copied.
pub(crate) fn parse(text: String, file: &str, limits: &Limits) -> Result<Document, ParseError> {
    let (mut doc, map) = parse_text(&text, file, limits)?;
    doc.xml = Some(std::sync::Arc::new(Origin { text, map }));
    Ok(doc)
}

/// [`parse`], and the map from the classic transcoding back to `text`.
fn parse_text(text: &str, file: &str, limits: &Limits) -> Result<(Document, SegMap), ParseError> {
    let body = text.trim_start_matches('\u{feff}');
    let base = text.len() - body.len();
    let err_at = |off: usize, kind: ErrorKind, expected: &str, found: String| {
        ParseError::at(text, file, off, kind, expected, found)
    };
    // The DOCTYPE may name the X3D DTD; entity declarations are not read.
    let prolog_end = body.find("<X3D").unwrap_or(body.len());
    if let Some(p) = body[..prolog_end].find("<!ENTITY") {
        return Err(err_at(
            base + p,
            ErrorKind::Syntax,
            "no entity declarations (X3D files have none)",
            "'<!ENTITY'".into(),
        ));
    }
    // Bounds first, before a tree is built: its size follows the element count.
    if let Err(over) = crate::x3d_scan::scan(body, limits.max_nodes, limits.max_depth) {
        return Err(over_error(text, file, base, over, limits));
    }
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        // A backstop only (the scan bounds the elements): every element, comment and blank
        // text between them is one node of the tree.
        nodes_limit: u32::try_from(
            crate::x3d_scan::max_elements(limits.max_nodes)
                .saturating_mul(2)
                .saturating_add(16),
        )
        .unwrap_or(u32::MAX),
        ..roxmltree::ParsingOptions::default()
    };
    let nodes_limit = opts.nodes_limit;
    let xml = roxmltree::Document::parse_with_options(body, opts).map_err(|e| {
        if matches!(e, roxmltree::Error::NodesLimitReached) {
            return err_at(
                base,
                ErrorKind::TooDeep,
                &format!(
                    "at most {nodes_limit} XML nodes (elements, texts, comments) in one file (Limits::max_nodes)"
                ),
                "more".into(),
            );
        }
        let pos = e.pos();
        let off = offset_of(body, pos.row as usize, pos.col as usize);
        err_at(
            base + off,
            ErrorKind::Syntax,
            "well-formed XML",
            quote(&e.to_string()),
        )
    })?;
    let mut tx = Tx {
        text,
        base,
        file,
        lenient: limits.mode == Mode::Lenient,
        max_depth: limits.max_depth,
        max_nodes: limits.max_nodes,
        nodes: 0,
        out: String::with_capacity(body.len() + 256),
        segs: Vec::new(),
        protos: HashMap::new(),
        warnings: Vec::new(),
        version3: true,
    };
    tx.document(xml.root_element())?;
    // The tree is not needed by the classic parse: its memory is free for it.
    drop(xml);
    let Tx {
        out,
        segs,
        warnings,
        ..
    } = tx;
    let map = SegMap { segs, base };
    match crate::syntax::build(out, file, limits) {
        Ok(mut doc) => {
            // Every position in one pass over the text: a file may have many warnings.
            let offsets: Vec<usize> = (warnings.iter().map(|w| w.0))
                .chain(doc.warnings.iter().map(|w| map.xml(w.offset)))
                .collect();
            let mut places = line_cols(text, &offsets).into_iter();
            let mut all = Vec::with_capacity(offsets.len());
            for (_, kind, message) in warnings {
                let (line, column) = places.next().unwrap_or((1, 1));
                all.push(Warning {
                    file: file.to_string(),
                    line,
                    column,
                    offset: 0,
                    kind,
                    message,
                });
            }
            for mut w in std::mem::take(&mut doc.warnings) {
                (w.line, w.column) = places.next().unwrap_or((1, 1));
                all.push(w);
            }
            doc.warnings = all;
            Ok((doc, map))
        }
        Err(mut e) => {
            let at = map.xml(e.offset);
            let (line, column) = line_col(text, at);
            e.line = line;
            e.column = column;
            e.offset = at;
            Err(e)
        }
    }
}

/// [`line_col`] of each of `offsets`, in one pass over `text` (in offset order) rather than
/// one pass per offset.
fn line_cols(text: &str, offsets: &[usize]) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut order: Vec<usize> = (0..offsets.len()).collect();
    order.sort_by_key(|&i| offsets[i]);
    let mut out = vec![(1, 1); offsets.len()];
    // Line and characters since the line's start, at byte `pos`.
    let (mut pos, mut line, mut chars) = (0, 1, 0);
    for i in order {
        let mut off = offsets[i].min(b.len());
        while !text.is_char_boundary(off) {
            off -= 1;
        }
        while pos < off {
            match b[pos] {
                // CR LF ends one line (at the LF), a lone CR one too.
                b'\n' => (line, chars) = (line + 1, 0),
                b'\r' if b.get(pos + 1) == Some(&b'\n') => chars = 0,
                b'\r' => (line, chars) = (line + 1, 0),
                c if c & 0xc0 != 0x80 => chars += 1,
                _ => {}
            }
            pos += 1;
        }
        out[i] = (line, chars + 1);
    }
    out
}

/// The error for a bound [`crate::x3d_scan::scan`] found passed.
fn over_error(
    text: &str,
    file: &str,
    base: usize,
    over: crate::x3d_scan::Over,
    limits: &Limits,
) -> ParseError {
    use crate::x3d_scan::{Over, max_element_depth, max_elements};
    let (at, expected, found) = match over {
        Over::Nodes { at, name } => (
            at,
            format!(
                "at most {} nodes in one file (Limits::max_nodes)",
                limits.max_nodes
            ),
            format!("node {} {}", limits.max_nodes + 1, quote(name)),
        ),
        Over::NodeDepth { at, name } => (
            at,
            format!(
                "nodes nested at most {} deep (Limits::max_depth)",
                limits.max_depth
            ),
            format!("{} at depth {}", quote(name), limits.max_depth + 1),
        ),
        Over::Elements { at } => (
            at,
            format!(
                "at most {} XML elements in one file (4 x Limits::max_nodes + 1024)",
                max_elements(limits.max_nodes)
            ),
            "more".to_string(),
        ),
        Over::Attributes { at } => (
            at,
            format!(
                "at most {} attributes on one element",
                crate::x3d_scan::MAX_ATTRIBUTES
            ),
            "more".to_string(),
        ),
        Over::Namespaces { at } => (
            at,
            format!(
                "at most {} namespace declarations (xmlns) in one file",
                crate::x3d_scan::MAX_NAMESPACES
            ),
            "more".to_string(),
        ),
        Over::ElementDepth { at } => (
            at,
            format!(
                "XML elements nested at most {} deep (2 x Limits::max_depth + 8)",
                max_element_depth(limits.max_depth)
            ),
            "deeper nesting".to_string(),
        ),
    };
    ParseError::at(text, file, base + at, ErrorKind::TooDeep, expected, found)
}

/// The byte offset of a 1-based row and column (in characters).
fn offset_of(text: &str, row: usize, col: usize) -> usize {
    let mut line = 1;
    let mut start = 0;
    if row > 1 {
        for (i, b) in text.bytes().enumerate() {
            if b == b'\n' {
                line += 1;
                if line == row {
                    start = i + 1;
                    break;
                }
            }
        }
    }
    text[start..]
        .char_indices()
        .nth(col.saturating_sub(1))
        .map_or(text.len(), |(i, _)| start + i)
}

/// Where a piece of the classic text came from in the XML.
#[derive(Debug)]
struct Seg {
    classic: usize,
    xml: usize,
    /// Bytes copied as written (offsets inside map one to one), or 0.
    verbatim: usize,
}

#[derive(Debug)]
struct SegMap {
    segs: Vec<Seg>,
    base: usize,
}

/// The XML text a document was read from and the map from its classic transcoding to it.
#[derive(Debug)]
pub(crate) struct Origin {
    pub(crate) text: String,
    map: SegMap,
}

impl Origin {
    /// The XML offset a classic-text offset came from.
    pub(crate) fn xml_offset(&self, classic: usize) -> usize {
        self.map.xml(classic)
    }
}

impl SegMap {
    /// The XML offset (in the whole text, BOM included) of a classic-text offset.
    fn xml(&self, classic: usize) -> usize {
        let i = self.segs.partition_point(|s| s.classic <= classic);
        match i.checked_sub(1).map(|i| &self.segs[i]) {
            Some(s) if classic - s.classic < s.verbatim => self.base + s.xml + classic - s.classic,
            Some(s) => self.base + s.xml,
            None => self.base,
        }
    }
}

/// A problem with one attribute or element: an error in strict mode, a warning (the part left
/// out) in lenient mode.
struct Problem {
    at: usize,
    kind: ErrorKind,
    expected: String,
    found: String,
}

struct Tx<'t> {
    text: &'t str,
    base: usize,
    file: &'t str,
    lenient: bool,
    max_depth: usize,
    /// [`Limits::max_nodes`], and the node elements transcoded so far.
    max_nodes: usize,
    nodes: usize,
    out: String,
    segs: Vec<Seg>,
    /// The interface of every ProtoDeclare / ExternProtoDeclare read so far: field types.
    /// (A map, not a list: an instance of a PROTO of many fields looks each one up.)
    protos: HashMap<String, HashMap<String, FieldType>>,
    warnings: Vec<(usize, ErrorKind, String)>,
    /// X3D 3.x (field names 4.0 renamed are accepted).
    version3: bool,
}

/// Attributes that are not fields.
fn is_meta_attribute(name: &str) -> bool {
    matches!(
        name,
        "DEF" | "USE" | "containerField" | "class" | "id" | "style"
    )
}

/// A VRML id (ISO/IEC 14772-1 A.2: IdFirstChar IdRestChars*).
fn is_id(s: &str) -> bool {
    let bad_rest = |c: char| {
        c <= ' '
            || c == '\u{7f}'
            || matches!(
                c,
                '"' | '#' | '\'' | ',' | '.' | '[' | '\\' | ']' | '{' | '}'
            )
    };
    let mut chars = s.chars();
    match chars.next() {
        None => false,
        Some(c) if bad_rest(c) || c.is_ascii_digit() || c == '+' || c == '-' => false,
        Some(_) => !chars.any(bad_rest),
    }
}

/// How many numbers `s` holds when it is numbers only ([`is_number`]) separated by ASCII
/// blanks and commas, what a numeric value may hold; `None` otherwise. One pass over the
/// bytes, nothing allocated: a coordinate list may be many megabytes.
fn count_numbers(s: &str) -> Option<usize> {
    let b = s.as_bytes();
    let is_sep = |c: u8| matches!(c, b' ' | b'\t' | b'\n' | b'\r' | b',');
    let (mut n, mut i) = (0, 0);
    while i < b.len() {
        if is_sep(b[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < b.len() && !is_sep(b[i]) {
            i += 1;
        }
        if !is_number_bytes(&b[start..i]) {
            return None;
        }
        n += 1;
    }
    Some(n)
}

fn tokens(s: &str) -> impl Iterator<Item = &str> {
    s.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
}

/// One number as the classic grammar spells it: decimal (int or float) or `0x` hex.
fn is_number(t: &str) -> bool {
    is_number_bytes(t.as_bytes())
}

fn is_number_bytes(t: &[u8]) -> bool {
    let t = t.strip_prefix(b"+").or(t.strip_prefix(b"-")).unwrap_or(t);
    if let Some(h) = t.strip_prefix(b"0x").or(t.strip_prefix(b"0X")) {
        return !h.is_empty() && h.iter().all(u8::is_ascii_hexdigit);
    }
    t.iter().any(u8::is_ascii_digit)
        && t.iter()
            .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'))
}

/// A classic quoted string of `s`.
fn quoted(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        if c == '"' || c == '\\' {
            q.push('\\');
        }
        q.push(c);
    }
    q.push('"');
    q
}

/// Whether `s` is a sequence of classic quoted strings (an XML MFString value).
fn is_quoted_strings(s: &str) -> bool {
    let mut chars = s.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace() || *c == ',') {
            chars.next();
        }
        match chars.next() {
            None => return true,
            Some('"') => loop {
                match chars.next() {
                    None => return false,
                    Some('\\') => {
                        chars.next();
                    }
                    Some('"') => break,
                    Some(_) => {}
                }
            },
            Some(_) => return false,
        }
    }
}

/// Element children, XML comments and text left out.
fn elements<'a, 'i>(e: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    e.children().filter(|c| c.is_element())
}

impl<'t> Tx<'t> {
    fn put(&mut self, s: &str, xml: usize) {
        self.segs.push(Seg {
            classic: self.out.len(),
            xml,
            verbatim: 0,
        });
        self.out.push_str(s);
    }

    /// Text copied as written from `xml` (so positions inside it map exactly), when `raw`
    /// (the attribute's bytes in the file) equals it.
    fn put_verbatim(&mut self, s: &str, xml: usize, raw: &str) {
        self.segs.push(Seg {
            classic: self.out.len(),
            xml,
            verbatim: if raw == s { s.len() } else { 0 },
        });
        self.out.push_str(s);
    }

    /// Strict: the problem as an error. Lenient: a warning, and `Ok(())` (the caller leaves
    /// the part out).
    fn problem(&mut self, p: Problem, left_out: &str) -> Result<(), ParseError> {
        if self.lenient {
            self.warnings.push((
                self.base + p.at,
                p.kind,
                format!(
                    "expected {}, found {}; {left_out} left out",
                    p.expected, p.found
                ),
            ));
            Ok(())
        } else {
            Err(ParseError::at(
                self.text,
                self.file,
                self.base + p.at,
                p.kind,
                p.expected,
                p.found,
            ))
        }
    }

    fn warn(&mut self, at: usize, kind: ErrorKind, message: String) {
        self.warnings.push((self.base + at, kind, message));
    }

    fn attr_problem(
        &mut self,
        e: Node,
        name: &str,
        kind: ErrorKind,
        expected: &str,
    ) -> Result<(), ParseError> {
        let a = e.attributes().find(|a| a.name() == name);
        let (at, found) = match a {
            Some(a) => (a.range_value().start, quote(a.value())),
            None => (e.range().start, "nothing".into()),
        };
        self.problem(
            Problem {
                at,
                kind,
                expected: format!("{name}: {expected}"),
                found,
            },
            "it is",
        )
    }

    /// An attribute that must be a VRML id (a DEF/USE name, a field or type name), or `None`
    /// after the problem was reported (lenient) or an error (strict).
    fn id_attr<'a>(&mut self, e: Node<'a, '_>, name: &str) -> Result<Option<&'a str>, ParseError> {
        match e.attribute(name) {
            Some(v) if is_id(v) => Ok(Some(v)),
            _ => {
                self.attr_problem(e, name, ErrorKind::Syntax, "a name")?;
                Ok(None)
            }
        }
    }

    fn raw(&self, r: std::ops::Range<usize>) -> &'t str {
        &self.text[self.base + r.start..self.base + r.end]
    }

    fn document(&mut self, root: Node) -> Result<(), ParseError> {
        if root.tag_name().name() != "X3D" {
            return Err(ParseError::at(
                self.text,
                self.file,
                self.base + root.range().start,
                ErrorKind::Header,
                "an <X3D> root element (ISO/IEC 19776-1)",
                quote(root.tag_name().name()),
            ));
        }
        let version = match root.attribute("version") {
            Some(v) if !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit() || b == b'.') => {
                v.to_string()
            }
            // The X3D DTDs give `version` a fixed default (3.0 in x3d-3.0.dtd).
            None => "3.0".into(),
            Some(_) => {
                self.attr_problem(root, "version", ErrorKind::Header, "an X3D version")?;
                "3.0".into()
            }
        };
        self.version3 = version.starts_with('3');
        let profile = match root.attribute("profile") {
            Some(p) if is_id(p) => p.to_string(),
            _ => {
                self.attr_problem(root, "profile", ErrorKind::X3d, "an X3D profile")?;
                "Full".into()
            }
        };
        let start = root.range().start;
        self.put(&format!("#X3D V{version} utf8\n"), start);
        let at = root
            .attributes()
            .find(|a| a.name() == "profile")
            .map_or(start, |a| a.range_value().start);
        self.put(&format!("PROFILE {profile}\n"), at);
        let mut scene = None;
        for c in elements(root) {
            match c.tag_name().name() {
                "head" => self.head(c)?,
                // Early (Xj3D-era) files put the head's elements straight in <X3D>.
                "component" | "meta" | "unit" => self.head_element(c)?,
                "Scene" => scene = Some(c),
                other => {
                    let found = quote(other);
                    self.problem(
                        Problem {
                            at: c.range().start,
                            kind: ErrorKind::Syntax,
                            expected: "<head> or <Scene>".into(),
                            found,
                        },
                        "the element is",
                    )?;
                }
            }
        }
        if let Some(s) = scene {
            self.statements(s, 0)?;
        }
        Ok(())
    }

    fn head(&mut self, head: Node) -> Result<(), ParseError> {
        for c in elements(head) {
            self.head_element(c)?;
        }
        Ok(())
    }

    fn head_element(&mut self, c: Node) -> Result<(), ParseError> {
        {
            let at = c.range().start;
            match c.tag_name().name() {
                "component" => {
                    let Some(name) = self.id_attr(c, "name")? else {
                        return Ok(());
                    };
                    let level = c.attribute("level").unwrap_or("");
                    let text = if level.is_empty() {
                        format!("COMPONENT {name}\n")
                    } else if level.bytes().all(|b| b.is_ascii_digit()) {
                        format!("COMPONENT {name}:{level}\n")
                    } else {
                        self.attr_problem(c, "level", ErrorKind::X3d, "a component level")?;
                        return Ok(());
                    };
                    self.put(&text, at);
                }
                "unit" => {
                    let (Some(cat), Some(name)) =
                        (self.id_attr(c, "category")?, self.id_attr(c, "name")?)
                    else {
                        return Ok(());
                    };
                    match c.attribute("conversionFactor") {
                        Some(f) if is_number(f) => {
                            let text = format!("UNIT {cat} {name} {f}\n");
                            self.put(&text, at);
                        }
                        _ => {
                            self.attr_problem(c, "conversionFactor", ErrorKind::X3d, "a number")?
                        }
                    }
                }
                "meta" => {
                    let text = format!(
                        "META {} {}\n",
                        quoted(c.attribute("name").unwrap_or("")),
                        quoted(c.attribute("content").unwrap_or(""))
                    );
                    self.put(&text, at);
                }
                // Anything else a head may carry (X3D 4's extensions) draws nothing.
                _ => {}
            }
        }
        Ok(())
    }

    /// The statements of a Scene or ProtoBody.
    fn statements(&mut self, parent: Node, depth: usize) -> Result<(), ParseError> {
        for c in elements(parent) {
            self.statement(c, depth)?;
            self.out.push('\n');
        }
        Ok(())
    }

    /// A ROUTE, PROTO, EXTERNPROTO, IMPORT or EXPORT; `false` when `e` is a node.
    fn statement(&mut self, e: Node, depth: usize) -> Result<bool, ParseError> {
        let at = e.range().start;
        match e.tag_name().name() {
            "ROUTE" => self.route(e)?,
            "ProtoDeclare" => self.proto(e, depth)?,
            "ExternProtoDeclare" => self.externproto(e)?,
            "IMPORT" => {
                let (Some(inline), Some(imported)) = (
                    self.id_attr(e, "inlineDEF")?,
                    self.id_attr(e, "importedDEF")?,
                ) else {
                    return Ok(true);
                };
                let r#as = e.attribute("AS").filter(|a| is_id(a)).unwrap_or(imported);
                self.put(
                    &format!("IMPORT {inline}.{imported} AS {as}\n", as = r#as),
                    at,
                );
            }
            "EXPORT" => {
                let Some(local) = self.id_attr(e, "localDEF")? else {
                    return Ok(true);
                };
                let r#as = e.attribute("AS").filter(|a| is_id(a)).unwrap_or(local);
                self.put(&format!("EXPORT {local} AS {as}\n", as = r#as), at);
            }
            _ => {
                self.node(e, depth)?;
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn route(&mut self, e: Node) -> Result<(), ParseError> {
        let names = ["fromNode", "fromField", "toNode", "toField"];
        let mut parts = Vec::new();
        for n in names {
            let Some(v) = self.id_attr(e, n)? else {
                return Ok(());
            };
            let at = e
                .attributes()
                .find(|a| a.name() == n)
                .map_or(e.range().start, |a| a.range_value().start);
            parts.push((v, at));
        }
        self.put("ROUTE ", e.range().start);
        for (i, (v, at)) in parts.into_iter().enumerate() {
            self.put_verbatim(v, at, v);
            self.out.push_str(match i {
                0 | 2 => ".",
                1 => " TO ",
                _ => "\n",
            });
        }
        Ok(())
    }

    /// `<field name type accessType value>` (a PROTO interface, an EXTERNPROTO's, a Script's):
    /// `accessType type name value`. Node values are the field's child elements.
    fn declaration(
        &mut self,
        f: Node,
        with_value: bool,
        depth: usize,
    ) -> Result<Option<(String, FieldType)>, ParseError> {
        let Some(name) = self.id_attr(f, "name")? else {
            return Ok(None);
        };
        let Some(ty) = f.attribute("type").and_then(FieldType::from_name) else {
            self.attr_problem(f, "type", ErrorKind::Syntax, "a field type")?;
            return Ok(None);
        };
        let access = match f.attribute("accessType") {
            Some(
                a @ ("initializeOnly" | "inputOnly" | "outputOnly" | "inputOutput" | "field"
                | "eventIn" | "eventOut" | "exposedField"),
            ) => a,
            None => "initializeOnly",
            Some(_) => {
                self.attr_problem(f, "accessType", ErrorKind::Syntax, "an access type")?;
                return Ok(None);
            }
        };
        let at = f.range().start;
        self.put(&format!("{access} {} ", ty.name()), at);
        let name_at = f
            .attributes()
            .find(|a| a.name() == "name")
            .map_or(at, |a| a.range_value().start);
        self.put_verbatim(name, name_at, name);
        self.out.push(' ');
        let has_value = with_value
            && matches!(
                access,
                "initializeOnly" | "inputOutput" | "field" | "exposedField"
            );
        if has_value {
            if matches!(ty, FieldType::SFNode | FieldType::MFNode) {
                let kids: Vec<Node> = elements(f).collect();
                self.node_value(ty, &kids, at, depth)?;
            } else if let Some(a) = f.attributes().find(|a| a.name() == "value") {
                if !self.value(Some(ty), a.value(), a.range_value(), at)? {
                    self.put(default_text(ty), at);
                }
            } else {
                // X3D XML may leave a field's initial value out: the type's default.
                self.put(default_text(ty), at);
            }
        }
        self.out.push('\n');
        Ok(Some((name.to_string(), ty)))
    }

    fn proto(&mut self, e: Node, depth: usize) -> Result<(), ParseError> {
        let Some(name) = self.id_attr(e, "name")? else {
            return Ok(());
        };
        let at = e.range().start;
        self.put("PROTO ", at);
        let name_at = e
            .attributes()
            .find(|a| a.name() == "name")
            .map_or(at, |a| a.range_value().start);
        self.put_verbatim(name, name_at, name);
        self.out.push_str(" [\n");
        let mut fields = HashMap::new();
        let interface = elements(e).find(|c| c.tag_name().name() == "ProtoInterface");
        if let Some(i) = interface {
            for f in elements(i).filter(|f| f.tag_name().name() == "field") {
                if let Some((n, t)) = self.declaration(f, true, depth + 1)? {
                    // The first declaration of a name is the one its uses are typed by.
                    fields.entry(n).or_insert(t);
                }
            }
        }
        self.protos.insert(name.to_string(), fields);
        self.put("] {\n", at);
        if let Some(body) = elements(e).find(|c| c.tag_name().name() == "ProtoBody") {
            self.statements(body, depth + 1)?;
        }
        self.put("}\n", e.range().end.saturating_sub(1));
        Ok(())
    }

    fn externproto(&mut self, e: Node) -> Result<(), ParseError> {
        let Some(name) = self.id_attr(e, "name")? else {
            return Ok(());
        };
        let at = e.range().start;
        self.put(&format!("EXTERNPROTO {name} [\n"), at);
        let mut fields = HashMap::new();
        for f in elements(e).filter(|f| f.tag_name().name() == "field") {
            if let Some((n, t)) = self.declaration(f, false, 0)? {
                fields.entry(n).or_insert(t);
            }
        }
        self.protos.insert(name.to_string(), fields);
        self.put("] ", at);
        match e.attributes().find(|a| a.name() == "url") {
            Some(a) => {
                if !self.value(Some(FieldType::MFString), a.value(), a.range_value(), at)? {
                    self.put("[ ]", at);
                }
            }
            None => self.put("[ ]", at),
        }
        self.out.push('\n');
        Ok(())
    }

    /// The type of `field` of node type (or PROTO) `node`.
    fn field_type(&self, node: &str, field: &str) -> Option<FieldType> {
        if let Some(p) = self.protos.get(node) {
            return p.get(field).copied();
        }
        let spec = crate::catalogue::x3d_node(node)?;
        spec.field(field)
            .or_else(|| {
                self.version3
                    .then(|| crate::catalogue::x3d3_field(node, field))
                    .flatten()
            })
            .map(|f| f.ty)
    }

    /// The field of `parent` (a node type or PROTO) that child element `c` goes into.
    fn container(&self, c: Node, parent: &str) -> String {
        if let Some(f) = c.attribute("containerField") {
            return f.to_string();
        }
        let t = c.tag_name().name();
        let default = if t == "ProtoInstance" {
            "children"
        } else {
            let table = crate::x3d_container::X3D_CONTAINER_FIELDS;
            table
                .binary_search_by(|(n, _)| (*n).cmp(t))
                .map_or("children", |i| table[i].1)
        };
        let has = |f: &str| self.field_type(parent, f).is_some();
        if has(default) {
            return default.into();
        }
        // Common cases the defaults do not cover: joints of a humanoid are its skeleton,
        // metadata outside a MetadataSet is the node's metadata.
        if parent == "HAnimHumanoid" && default == "children" {
            return "skeleton".into();
        }
        if default == "value" && has("metadata") {
            return "metadata".into();
        }
        if has("children") {
            return "children".into();
        }
        default.into()
    }

    fn node(&mut self, e: Node, depth: usize) -> Result<(), ParseError> {
        if depth >= self.max_depth {
            return Err(ParseError::at(
                self.text,
                self.file,
                self.base + e.range().start,
                ErrorKind::TooDeep,
                format!(
                    "nodes nested at most {} deep (Limits::max_depth)",
                    self.max_depth
                ),
                format!("{} at depth {}", quote(e.tag_name().name()), depth + 1),
            ));
        }
        // The scan counted node elements already; this count is the exact one (an element
        // the scan took for structure, such as a `field` in a ProtoInstance, is a node here).
        self.nodes += 1;
        if self.nodes > self.max_nodes {
            return Err(ParseError::at(
                self.text,
                self.file,
                self.base + e.range().start,
                ErrorKind::TooDeep,
                format!(
                    "at most {} nodes in one file (Limits::max_nodes)",
                    self.max_nodes
                ),
                format!("node {} {}", self.nodes, quote(e.tag_name().name())),
            ));
        }
        crate::with_stack(|| self.node_inner(e, depth))
    }

    fn node_inner(&mut self, e: Node, depth: usize) -> Result<(), ParseError> {
        let start = e.range().start;
        let tag = e.tag_name().name();
        let instance = tag == "ProtoInstance";
        if e.attribute("USE").is_some() {
            let Some(name) = self.id_attr(e, "USE")? else {
                return Ok(());
            };
            let at = e
                .attributes()
                .find(|a| a.name() == "USE")
                .map_or(start, |a| a.range_value().start);
            self.put("USE ", start);
            self.put_verbatim(name, at, name);
            self.out.push('\n');
            return Ok(());
        }
        let type_name: &str = if instance {
            match self.id_attr(e, "name")? {
                Some(n) => n,
                None => return Ok(()),
            }
        } else {
            tag
        };
        if !is_id(type_name) {
            let found = quote(type_name);
            return self.problem(
                Problem {
                    at: start,
                    kind: ErrorKind::UnknownNodeType,
                    expected: "a node type name".into(),
                    found,
                },
                "the element is",
            );
        }
        if e.attribute("DEF").is_some()
            && let Some(def) = self.id_attr(e, "DEF")?
        {
            let at = e
                .attributes()
                .find(|a| a.name() == "DEF")
                .map_or(start, |a| a.range_value().start);
            self.put("DEF ", start);
            self.put_verbatim(def, at, def);
            self.out.push(' ');
        }
        // The type name maps to the element's name (or the instance's name attribute).
        let type_at = if instance {
            e.attributes()
                .find(|a| a.name() == "name")
                .map_or(start, |a| a.range_value().start)
        } else {
            start + 1
        };
        self.put_verbatim(type_name, type_at, type_name);
        self.out.push_str(" {\n");
        for a in e.attributes() {
            let name = a.name();
            if a.namespace().is_some() || is_meta_attribute(name) || (instance && name == "name") {
                continue;
            }
            if !is_id(name) {
                let at = a.range_qname().start;
                self.problem(
                    Problem {
                        at,
                        kind: ErrorKind::UnknownField,
                        expected: "a field name".into(),
                        found: quote(name),
                    },
                    "the attribute is",
                )?;
                continue;
            }
            let ty = self.field_type(type_name, name);
            let name_at = a.range_qname().start;
            let raw = self.raw(a.range_qname());
            let mark = (self.out.len(), self.segs.len());
            self.put_verbatim(name, name_at, raw);
            self.out.push(' ');
            if !self.value(ty, a.value(), a.range_value(), name_at)? {
                // Left out (lenient): take the name back too.
                self.out.truncate(mark.0);
                self.segs.truncate(mark.1);
                continue;
            }
            self.out.push('\n');
        }
        // Child elements: IS connections, declarations, statements, nodes by container field.
        let mut groups: Vec<(String, Vec<Node>)> = Vec::new();
        // Where each container field's group is (a node may have many children, each with
        // its own containerField).
        let mut group_of: HashMap<String, usize> = HashMap::new();
        let mut script_text = String::new();
        for c in e.children() {
            match c.node_type() {
                NodeType::Text
                    if tag == "Script" || tag.ends_with("Shader") || tag == "ShaderProgram" =>
                {
                    script_text.push_str(c.text().unwrap_or(""));
                    continue;
                }
                NodeType::Element => {}
                _ => continue,
            }
            match c.tag_name().name() {
                "IS" => {
                    for k in elements(c).filter(|k| k.tag_name().name() == "connect") {
                        let (Some(nf), Some(pf)) = (
                            self.id_attr(k, "nodeField")?,
                            self.id_attr(k, "protoField")?,
                        ) else {
                            continue;
                        };
                        let at = |n: &str| {
                            k.attributes()
                                .find(|a| a.name() == n)
                                .map_or(k.range().start, |a| a.range_value().start)
                        };
                        let (nat, pat) = (at("nodeField"), at("protoField"));
                        self.put_verbatim(nf, nat, nf);
                        self.out.push_str(" IS ");
                        self.put_verbatim(pf, pat, pf);
                        self.out.push('\n');
                    }
                }
                "field" if !instance => {
                    self.declaration(c, true, depth + 1)?;
                }
                "fieldValue" if instance => self.field_value(c, type_name, depth)?,
                // Xj3D's pre-standard form of a field of a built-in node.
                "fieldValue" if self.lenient => {
                    self.warn(
                        c.range().start,
                        ErrorKind::Syntax,
                        "a <fieldValue> in a built-in node (Xj3D's early form, not ISO/IEC 19776-1) read as its field".into(),
                    );
                    self.field_value(c, type_name, depth)?;
                }
                "ROUTE" | "ProtoDeclare" | "ExternProtoDeclare" | "IMPORT" | "EXPORT" => {
                    self.statement(c, depth + 1)?;
                }
                _ => {
                    let f = self.container(c, type_name);
                    match group_of.get(&f) {
                        Some(&g) => groups[g].1.push(c),
                        None => {
                            group_of.insert(f.clone(), groups.len());
                            groups.push((f, vec![c]));
                        }
                    }
                }
            }
        }
        if !script_text.trim().is_empty() && e.attribute("url").is_none() {
            let text = format!("url [ {} ]\n", quoted(script_text.trim()));
            self.put(&text, start);
        }
        for (field, kids) in groups {
            if !is_id(&field) {
                let found = quote(&field);
                self.problem(
                    Problem {
                        at: kids[0].range().start,
                        kind: ErrorKind::UnknownField,
                        expected: "a containerField name".into(),
                        found,
                    },
                    "the element is",
                )?;
                continue;
            }
            let ty = self
                .field_type(type_name, &field)
                .unwrap_or(FieldType::MFNode);
            let at = kids[0].range().start;
            let cf = kids[0]
                .attributes()
                .find(|a| a.name() == "containerField")
                .map_or(at, |a| a.range_value().start);
            self.put(&field, cf);
            self.out.push(' ');
            self.node_value(ty, &kids, at, depth)?;
            self.out.push('\n');
        }
        self.put("}", e.range().end.saturating_sub(1));
        self.out.push('\n');
        Ok(())
    }

    /// `<fieldValue name value>` of a ProtoInstance.
    fn field_value(&mut self, f: Node, proto: &str, depth: usize) -> Result<(), ParseError> {
        let Some(name) = self.id_attr(f, "name")? else {
            return Ok(());
        };
        let at = f.range().start;
        let name_at = f
            .attributes()
            .find(|a| a.name() == "name")
            .map_or(at, |a| a.range_value().start);
        let ty = self.field_type(proto, name);
        let kids: Vec<Node> = elements(f).collect();
        let mark = (self.out.len(), self.segs.len());
        self.put_verbatim(name, name_at, name);
        self.out.push(' ');
        match f.attributes().find(|a| a.name() == "value") {
            Some(a) if kids.is_empty() => {
                if !self.value(ty, a.value(), a.range_value(), at)? {
                    self.out.truncate(mark.0);
                    self.segs.truncate(mark.1);
                    return Ok(());
                }
            }
            None if kids.is_empty()
                && ty.is_some_and(|t| !matches!(t, FieldType::SFNode | FieldType::MFNode)) =>
            {
                // The value as the element's text (Xj3D's early form).
                let text = f.text().unwrap_or("");
                let r = f.first_child().map_or(at..at, |t| t.range());
                if !self.value(ty, text, r, at)? {
                    self.out.truncate(mark.0);
                    self.segs.truncate(mark.1);
                    return Ok(());
                }
            }
            _ => {
                let ty = ty.unwrap_or(FieldType::MFNode);
                self.node_value(ty, &kids, at, depth)?;
            }
        }
        self.out.push('\n');
        Ok(())
    }

    /// Node elements as an SFNode or MFNode value.
    fn node_value(
        &mut self,
        ty: FieldType,
        kids: &[Node],
        at: usize,
        depth: usize,
    ) -> Result<(), ParseError> {
        match (ty, kids) {
            (FieldType::SFNode, []) => self.put("NULL", at),
            (FieldType::SFNode, [one]) => self.node(*one, depth + 1)?,
            _ => {
                self.put("[\n", at);
                for k in kids {
                    self.node(*k, depth + 1)?;
                }
                self.put("]", at);
            }
        }
        Ok(())
    }

    /// An attribute value in classic syntax, typed by `ty` (by its shape when the field is
    /// unknown: the classic parser then reports the unknown field). `false` when the value was
    /// left out (lenient) after a problem.
    fn value(
        &mut self,
        ty: Option<FieldType>,
        v: &str,
        range: std::ops::Range<usize>,
        at: usize,
    ) -> Result<bool, ParseError> {
        use FieldType::*;
        let raw = self.raw(range.clone());
        let vat = range.start;
        let bad = |expected: &str| Problem {
            at: vat,
            kind: ErrorKind::TypeMismatch,
            expected: expected.to_string(),
            found: quote(v),
        };
        let Some(ty) = ty else {
            // Unknown field: typed by shape, so the classic parser reports it where it is.
            let numbers = count_numbers(v).filter(|&n| n > 0);
            let mut toks = tokens(v);
            let one = match (toks.next(), toks.next()) {
                (Some(t), None) => Some(t),
                _ => None,
            };
            if let Some(n) = numbers {
                if n == 1 {
                    self.put_verbatim(v.trim(), vat + (v.len() - v.trim_start().len()), raw.trim());
                } else {
                    self.put("[ ", at);
                    self.put_verbatim(v, vat, raw);
                    self.put(" ]", at);
                }
            } else if let Some(t) =
                one.filter(|t| t.eq_ignore_ascii_case("true") || t.eq_ignore_ascii_case("false"))
            {
                let b = if t.eq_ignore_ascii_case("true") {
                    "TRUE"
                } else {
                    "FALSE"
                };
                self.put(b, vat);
            } else {
                self.put(&quoted(v), vat);
            }
            return Ok(true);
        };
        match ty {
            SFString => self.put(&quoted(v), vat),
            MFString => {
                let t = v.trim();
                if t.is_empty() || t.starts_with('"') {
                    if !is_quoted_strings(t) {
                        self.problem(bad("quoted strings (\"a\" \"b\")"), "the field is")?;
                        return Ok(false);
                    }
                    self.put("[ ", at);
                    self.put_verbatim(v, vat, raw);
                    self.put(" ]", at);
                } else {
                    // Browsers read an unquoted MFString as one string.
                    if !self.lenient {
                        return Err(ParseError::at(
                            self.text,
                            self.file,
                            self.base + vat,
                            ErrorKind::TypeMismatch,
                            "quoted strings (\"a\" \"b\")",
                            quote(v),
                        ));
                    }
                    self.warn(
                        vat,
                        ErrorKind::TypeMismatch,
                        format!(
                            "expected quoted strings (\"a\" \"b\"), found {}; read as one string",
                            quote(v)
                        ),
                    );
                    let q = format!("[ {} ]", quoted(t));
                    self.put(&q, vat);
                }
            }
            SFBool | MFBool => {
                let mut words = Vec::new();
                for t in tokens(v) {
                    if t.eq_ignore_ascii_case("true") {
                        words.push("TRUE");
                    } else if t.eq_ignore_ascii_case("false") {
                        words.push("FALSE");
                    } else {
                        self.problem(bad("true or false"), "the field is")?;
                        return Ok(false);
                    }
                }
                let text = if ty == SFBool {
                    words.first().copied().unwrap_or("").to_string()
                } else {
                    format!("[ {} ]", words.join(" "))
                };
                if ty == SFBool && words.len() != 1 {
                    self.problem(bad("true or false"), "the field is")?;
                    return Ok(false);
                }
                self.put(&text, vat);
            }
            SFNode | MFNode => {
                if v.trim() == "NULL" || v.trim().is_empty() {
                    self.put(if ty == SFNode { "NULL" } else { "[ ]" }, vat);
                } else {
                    self.problem(
                        bad("child elements (a node value is no attribute)"),
                        "the field is",
                    )?;
                    return Ok(false);
                }
            }
            _ => {
                if count_numbers(v).is_none() {
                    self.problem(bad(&format!("numbers ({})", ty.name())), "the field is")?;
                    return Ok(false);
                }
                if ty.is_mf() {
                    self.put("[ ", at);
                    self.put_verbatim(v, vat, raw);
                    self.put(" ]", at);
                } else {
                    self.put_verbatim(v, vat, raw);
                }
            }
        }
        Ok(true)
    }
}

/// The classic text of a type's default value (a field declared without one).
fn default_text(ty: FieldType) -> &'static str {
    use FieldType::*;
    if ty.is_mf() {
        return "[ ]";
    }
    match ty {
        SFBool => "FALSE",
        SFString => "\"\"",
        SFNode => "NULL",
        SFImage => "0 0 0",
        SFRotation => "0 0 1 0",
        SFColorRGBA | SFVec4f | SFVec4d => "0 0 0 0",
        SFColor | SFVec3f | SFVec3d => "0 0 0",
        SFVec2f | SFVec2d => "0 0",
        SFMatrix3f | SFMatrix3d => "1 0 0 0 1 0 0 0 1",
        SFMatrix4f | SFMatrix4d => "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1",
        _ => "0",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_cols_agree_with_line_col() {
        let text = "a\r\nbé\rc\n\nd\r\n\r\n x";
        let offsets: Vec<usize> = (0..=text.len() + 2).rev().collect();
        let many = line_cols(text, &offsets);
        for (&off, got) in offsets.iter().zip(many) {
            assert_eq!(got, line_col(text, off), "offset {off}");
        }
    }
}
