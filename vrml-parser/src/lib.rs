//! VRML97 (ISO/IEC 14772-1) and X3D classic-encoding (ISO/IEC 19776-2) parser with a lossless
//! syntax tree, typed fields, scene semantics and two writers. X3D XML files (ISO/IEC
//! 19776-1, `.x3d` and gzipped `.x3dz`) are read too, by every entry point: text starting with
//! `<` is transcoded into the classic encoding and parsed by the same parser, errors and
//! warnings at the XML's line and column ([`Document::is_xml`]).
//!
//! This crate knows nothing of faces; `fat` builds face models on top of it.
//!
//! # Principal types and functions
//! - [`parse`]`(text, file) -> Result<`[`Document`]`, `[`ParseError`]`>`: parses text. The
//!   document is fully checked: the header, the grammar (a pest grammar, `src/vrml.pest`), node
//!   types (the 54 VRML97 types, PROTO/EXTERNPROTO in scope, X3D types in X3D files), field
//!   names and value types, node roles in VRML97 (`Shape.geometry` holds a geometry node, ...),
//!   DEF/USE (a USE before its DEF is an error), IS, and ROUTEs (both ends exist,
//!   eventOut -> eventIn, same type).
//! - [`parse_bytes`]`(bytes, file, &`[`Limits`]`) -> Result<Document, `[`Error`]`>`: the same from
//!   bytes: gzip (detected by its magic bytes 1f 8b, decompressed up to
//!   [`Limits::max_decompressed`]), a UTF-8 BOM (kept), UTF-16 with a BOM (decoded).
//! - [`load`]`(path)`: reads a file with the default limits.
//! - [`Document`]: the lossless tree. [`Document::write_lossless`] returns the input byte for
//!   byte; [`Document::set_field`] / [`Document::set_field_text`] rewrite one value and no other
//!   byte; [`Document::to_pretty`] writes the canonical form; [`Document::same_meaning`] compares
//!   two documents in meaning (numbers as parsed values).
//! - Accessors: [`Document::roots`], [`Document::nodes`], [`Document::find_def`] give
//!   [`NodeView`]s (`type_name`, `def_name`, `fields`, `field(name) -> Option<FieldValue>`,
//!   `field_or_default`, `child_nodes`, `proto`); [`Document::protos`] gives [`ProtoView`]s;
//!   [`Document::routes`] gives [`Route`]s. Values are [`FieldValue`]s such as
//!   `MFVec3f(Vec<[f32; 3]>)`, `MFInt32(Vec<i32>)`, `SFRotation([f32; 4])`,
//!   `SFNode(Option<NodeId>)`.
//! - [`Document::scene`] -> [`Scene`]: DEF/USE shared, PROTO instances expanded into standard
//!   nodes with IS substituted. `Scene: PartialEq` is equality in meaning.
//! - Building files: [`NodeText`] / [`SceneText`] write canonical text from typed values
//!   (`NodeText::new("Coordinate").def("C").field("point", FieldValue::MFVec3f(..))`), and
//!   [`FieldValue::to_vrml`] writes one value; [`parse`] the text to get a [`Document`].
//! - Errors: [`ParseError`] has `file`, `line`, `column` (1-based, in characters), `offset`,
//!   `kind`, `found`, `expected`, and displays as `file.wrl:12:5: expected a field name or '}',
//!   found '['`.
//!
//! # Example
//! ```
//! use vrml_parser::{parse, FieldValue};
//!
//! let text = "#VRML V2.0 utf8\n# a comment\nDEF T Transform { translation 1 2 3 children [ Shape { geometry Box { } } ] }\n";
//! let mut doc = parse(text, "example.wrl").unwrap();
//! assert_eq!(doc.write_lossless(), text);
//!
//! let t = doc.find_def("T").unwrap();
//! assert_eq!(t.type_name(), "Transform");
//! assert_eq!(t.field("translation"), Some(FieldValue::SFVec3f([1.0, 2.0, 3.0])));
//! assert_eq!(t.field_or_default("scale"), Some(FieldValue::SFVec3f([1.0, 1.0, 1.0])));
//!
//! let id = t.id();
//! doc.set_field(id, "translation", &FieldValue::SFVec3f([0.0, 0.5, 0.0])).unwrap();
//! assert_eq!(doc.write_lossless(), text.replace("1 2 3", "0 0.5 0"));
//!
//! let pretty = parse(&doc.to_pretty(), "pretty.wrl").unwrap();
//! assert!(pretty.same_meaning(&doc));
//!
//! let err = parse("#VRML V2.0 utf8\nTransform { [ }", "bad.wrl").unwrap_err();
//! assert_eq!((err.line, err.column), (2, 13));
//! ```
//!
//! # Decisions worth knowing
//! - **Speed**: a bracketed array that starts with a number is one pest token; its numbers are
//!   checked and counted by a hand-written scanner and decoded only when a value is asked for.
//!   So a document costs little more than its text.
//! - **X3D node types**: `#X3D` files are typed with the X3D node table
//!   ([`catalogue::x3d_nodes`]: the 241 node types of ISO/IEC 19775-1 3.0 to 4.0 with their
//!   fields, generated from X_ITE 16.5's node definitions as shipped in the `vrml97` crate,
//!   both MIT); VRML97 files with the 54 VRML97 types (`nodes.json`). A node type in neither
//!   table and not declared by a PROTO is an error in both, as is a field the type does not
//!   have. X3D 3.x files also accept the field names that X3D 4.0 renamed
//!   ([`catalogue::x3d3_field`]: `LoadSensor.watchList`, `ParticleSystem.colorRamp`, the VRML97
//!   names `Switch.choice`, `LOD.level`, `Collision.collide`, ...). In VRML97 files X3D field
//!   types, access keywords and statements (PROFILE, COMPONENT, META, IMPORT, EXPORT) are errors.
//! - **Bounds**: [`Limits`] caps the input size, the decompressed size, the bracket nesting
//!   depth (default 256, checked before the grammar runs so no recursion goes deeper) and the
//!   size of an expanded scene. No input makes the parser panic, hang or overflow its stack.
//! - **Error positions** follow OpenVRML's test suite where it names one: unknown names point
//!   at the name, IS/ROUTE/declaration conflicts just past the offending name.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod catalogue;
#[allow(clippy::all)]
mod catalogue_data;
mod catalogue_mpeg4;
mod document;
mod error;
mod pretty;
mod resolve;
mod scene;
mod syntax;
mod types;
pub mod write;
mod x3d;
mod x3d_container;
#[allow(clippy::all)]
mod x3d_data;
mod x3d_scan;

pub use document::{
    Document, Encoding, FieldView, NodeId, NodeStatement, NodeView, ProtoId, ProtoView, Route,
    Span, Statement,
};
pub use error::{Error, ErrorKind, MAX_QUOTED_CHARS, ParseError, Warning, line_col, quote};
pub use resolve::{Resolved, Resolver};
pub use scene::{Scene, SceneNode, SceneRoute};
pub use types::{Access, FieldType, FieldValue, Image, Scalar};
pub use write::{NodeText, SceneText, WriteError};

/// Runs `f` with at least 64 KiB of stack left, growing the stack on the heap if needed: the
/// tree builder, the scene expander and the printers recurse once per nesting level, and debug
/// builds use large frames.
#[inline]
pub(crate) fn with_stack<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(not(target_arch = "wasm32"))]
    {
        stacker::maybe_grow(64 * 1024, 1024 * 1024, f)
    }
    #[cfg(target_arch = "wasm32")]
    {
        f()
    }
}

/// How strictly a file is read: the one choice between refusing what ISO/IEC 14772-1 and
/// 19776-2 forbid and reading what browsers read.
///
/// The library's default is [`Mode::Strict`] ([`Limits::default`]): a library call says what it
/// wants, and conformance checks need no option. Tools that load files for people (the
/// `facekit` command's `info`, `convert` and `import`, `fat::open`) ask for
/// [`Mode::Lenient`] ([`Limits::lenient`]) and show the [`Document::warnings`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Mode {
    /// Every problem is an error (the parser of ISO/IEC 14772-1 and 19776-2; OpenVRML's test
    /// suite holds at its line:column).
    #[default]
    Strict,
    /// What browsers read: unknown node types and fields are kept in the [`Document`] (typed by
    /// the shape of their value, written back byte for byte) and left out of the [`Scene`];
    /// X3D node types, fields, field types and access keywords are accepted in VRML97 files
    /// (typed from the X3D table); recoverable semantic errors (an IS to a missing or
    /// incompatible interface field, a USE or ROUTE of an unknown name, a node in the wrong
    /// role, a value of the wrong type or for an event) leave their part out of the
    /// [`Scene`]. Each is a [`Warning`] with file:line:column. Syntax errors stay errors.
    Lenient,
}

/// Bounds on what one parse may use, and how strictly it reads ([`Limits::mode`]): the parse
/// options of [`parse_string`], [`parse_bytes`] and [`load_with`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest input accepted, in bytes (compressed size for gzip input). Default 1 GiB.
    pub max_input: usize,
    /// Largest decompressed size of gzip input, in bytes. Default 1 GiB.
    pub max_decompressed: usize,
    /// Deepest nesting of `{` and `[` (together). Default 256.
    pub max_depth: usize,
    /// Most nodes one file may hold, counted before the file is parsed, so a file of millions
    /// of empty nodes is refused at the first one past the bound: in the classic encoding the
    /// node bodies (each `{`, a PROTO's body included), in X3D XML the node elements (and 4x as
    /// many elements of any kind, plus 1,024: ROUTEs, fields, comments). Default 2^18.
    pub max_nodes: usize,
    /// Most nodes [`Document::scene`] may create when expanding PROTOs. Default 10 million.
    pub max_scene_nodes: usize,
    /// Most bytes (an estimate of the heap a [`Scene`] holds: nodes, names, values)
    /// [`Document::scene`] may build, checked as it grows, so that PROTOs instantiating
    /// PROTOs fail fast instead of exhausting memory. The budget is this or 32 times the
    /// input's size, whichever is larger. Default 128 MiB (a 30-deep PROTO doubling chain
    /// then fails in under a second at about 210 MB resident).
    pub max_scene_bytes: usize,
    /// Also accept the MPEG-4 BIFS face node types (`Face`, `FDP`, `FaceDefTables`,
    /// `FaceDefMesh`, `FaceDefTransform`, `FAP`, `Viseme`, `Expression`, `FIT`;
    /// [`catalogue::mpeg4_face_nodes`]) without a PROTO, typed by their BIFS fields. A PROTO
    /// of the same name still wins. They may stand wherever a node may (BIFS places them as
    /// children). Default false: a VRML97 file that uses them is in error.
    pub mpeg4_face_nodes: bool,
    /// Strict (the default) or lenient reading.
    pub mode: Mode,
    /// Deepest chain of files that EXTERNPROTO and Inline urls may load through
    /// [`Document::resolve`] (a file inlining a file inlining ...). Default 16.
    pub max_resolve_depth: usize,
    /// Most bytes all the files [`Document::resolve`] loads may have together. Default 256 MiB.
    pub max_resolve_bytes: usize,
    /// Keep the values of large MFInt32 / MFVec3f / MFColor fields (4 KiB of text or more)
    /// decoded by the pass that checks their text, for [`Document::scene`] to move out instead
    /// of decoding the text again: for a reader that builds the scene once (`facekit convert`:
    /// a tenth of its time on a large mesh). Default false: a reader that only checks, prints
    /// or writes the document back would hold the values (up to twice the text) for nothing.
    pub keep_decoded_arrays: bool,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_input: 1 << 30,
            max_decompressed: 1 << 30,
            max_depth: 256,
            max_nodes: 1 << 18,
            max_scene_nodes: 10_000_000,
            max_scene_bytes: 128 << 20,
            mpeg4_face_nodes: false,
            mode: Mode::Strict,
            max_resolve_depth: 16,
            max_resolve_bytes: 256 << 20,
            keep_decoded_arrays: false,
        }
    }
}

impl Limits {
    /// The default limits in [`Mode::Lenient`].
    pub fn lenient() -> Limits {
        Limits {
            mode: Mode::Lenient,
            ..Limits::default()
        }
    }
}

/// Parses VRML97 or X3D classic text with the default [`Limits`]. `file` is used in errors.
pub fn parse(text: &str, file: &str) -> Result<Document, ParseError> {
    if x3d::is_xml(text) {
        return x3d::parse(text.to_string(), file, &Limits::default());
    }
    syntax::build(text.to_string(), file, &Limits::default())
}

/// Parses owned text with the given limits (avoids a copy for large inputs).
pub fn parse_string(text: String, file: &str, limits: &Limits) -> Result<Document, Error> {
    if text.len() > limits.max_input {
        return Err(Error::TooLarge {
            file: file.to_string(),
            what: "input",
            limit: limits.max_input,
        });
    }
    // The X3D XML encoding (ISO/IEC 19776-1) starts with `<`; it is read through its
    // classic transcoding (module `x3d`).
    if x3d::is_xml(&text) {
        return Ok(x3d::parse(text, file, limits)?);
    }
    Ok(syntax::build(text, file, limits)?)
}

/// Parses bytes: gzip is detected by its magic bytes and decompressed (bounded by
/// [`Limits::max_decompressed`]); UTF-8 (with or without BOM) and UTF-16 with a BOM are read.
pub fn parse_bytes(bytes: &[u8], file: &str, limits: &Limits) -> Result<Document, Error> {
    if bytes.len() > limits.max_input {
        return Err(Error::TooLarge {
            file: file.to_string(),
            what: "input",
            limit: limits.max_input,
        });
    }
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let raw = gunzip(bytes, file, limits.max_decompressed)?;
        return parse_decoded(raw, file, limits);
    }
    parse_decoded(bytes.to_vec(), file, limits)
}

/// [`parse_bytes`] for bytes the caller gives away: plain text is parsed in the
/// same buffer, so a large file is held once rather than twice (the copy
/// [`parse_bytes`] makes was 77 MB for a 1M-vertex grid).
pub fn parse_owned_bytes(bytes: Vec<u8>, file: &str, limits: &Limits) -> Result<Document, Error> {
    if bytes.len() > limits.max_input || bytes.starts_with(&[0x1f, 0x8b]) {
        return parse_bytes(&bytes, file, limits);
    }
    parse_decoded(bytes, file, limits)
}

/// Reads and parses a file with the default [`Limits`].
pub fn load(path: impl AsRef<std::path::Path>) -> Result<Document, Error> {
    load_with(path, &Limits::default())
}

/// Reads and parses a file with the given limits.
pub fn load_with(path: impl AsRef<std::path::Path>, limits: &Limits) -> Result<Document, Error> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let io = |source| Error::Io {
        file: file.clone(),
        source,
    };
    // A regular file only, looked at before it is opened: a device's length
    // is 0 (`/dev/zero` would be read until memory ran out) and opening a
    // FIFO blocks until something writes to it.
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        )));
    }
    let too_large = || Error::TooLarge {
        file: file.clone(),
        what: "input",
        limit: limits.max_input,
    };
    if meta.len() > limits.max_input as u64 {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    {
        use std::io::Read;
        std::fs::File::open(path)
            .map_err(io)?
            .take(limits.max_input as u64 + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
    }
    if bytes.len() > limits.max_input {
        return Err(too_large());
    }
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return parse_bytes(&bytes, &file, limits);
    }
    parse_decoded(bytes, &file, limits)
}

fn gunzip(bytes: &[u8], file: &str, limit: usize) -> Result<Vec<u8>, Error> {
    use std::io::Read;
    let gzip_error = |message: String| Error::Gzip {
        file: file.to_string(),
        message,
    };
    let mut out = Vec::new();
    let mut dec = flate2::read::MultiGzDecoder::new(bytes).take(limit as u64 + 1);
    // Inflate the start first and look at it, so a file that is no VRML (or
    // is compressed twice) fails at once, not after a gigabyte of zeros.
    let mut head = [0u8; 64];
    let mut got = 0;
    while got < head.len() {
        match dec.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) => return Err(gzip_error(e.to_string())),
        }
    }
    let head = &head[..got];
    if head.starts_with(&[0x1f, 0x8b]) {
        return Err(gzip_error(
            "gzip inside gzip: the file is compressed twice (gunzip it once first)".into(),
        ));
    }
    if !looks_like_a_header(head) {
        return Err(gzip_error(format!(
            "the decompressed data does not start with a #VRML or #X3D header or X3D XML (it starts {})",
            escape_bytes(&head[..head.len().min(16)])
        )));
    }
    out.extend_from_slice(head);
    dec.read_to_end(&mut out)
        .map_err(|e| gzip_error(e.to_string()))?;
    if out.len() > limit {
        return Err(Error::TooLarge {
            file: file.to_string(),
            what: "decompressed input",
            limit,
        });
    }
    Ok(out)
}

/// Whether text starts with `#` (a VRML or X3D header line) or `<` (X3D XML,
/// `.x3dz`), in UTF-8 (with or without a BOM) or UTF-16 with a BOM.
fn looks_like_a_header(head: &[u8]) -> bool {
    let utf8 = head.strip_prefix(&[0xef, 0xbb, 0xbf]).unwrap_or(head);
    let utf8 = &utf8[utf8.iter().take_while(|b| b.is_ascii_whitespace()).count()..];
    matches!(utf8.first(), Some(b'#' | b'<'))
        || head.starts_with(&[0xff, 0xfe, b'#', 0])
        || head.starts_with(&[0xfe, 0xff, 0, b'#'])
        || head.starts_with(&[0xff, 0xfe, b'<', 0])
        || head.starts_with(&[0xfe, 0xff, 0, b'<'])
        || head.len() < 2
}

/// Bytes as printable ASCII, others escaped (`\0`, `\x1f`), for messages.
fn escape_bytes(bytes: &[u8]) -> String {
    let mut s = String::from("\"");
    for &b in bytes {
        match b {
            0 => s.push_str("\\0"),
            b'"' => s.push_str("\\\""),
            b'\\' => s.push_str("\\\\"),
            0x20..=0x7e => s.push(char::from(b)),
            _ => s.push_str(&format!("\\x{b:02x}")),
        }
    }
    s.push('"');
    s
}

/// Decodes and parses. In lenient mode text that is not UTF-8 (Latin-1 or Shift_JIS strings in
/// a `utf8` file) is read with U+FFFD for each bad sequence and a warning at the first: such a
/// document does not write back byte for byte.
fn parse_decoded(bytes: Vec<u8>, file: &str, limits: &Limits) -> Result<Document, Error> {
    if limits.mode == Mode::Strict || std::str::from_utf8(&bytes).is_ok() {
        return parse_string(decode_text(bytes, file)?, file, limits);
    }
    match decode_text(bytes.clone(), file) {
        Err(Error::Encoding {
            line, column, byte, ..
        }) => {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let mut doc = parse_string(text, file, limits)?;
            let (offset, _) = doc
                .text()
                .char_indices()
                .find(|(_, c)| *c == '\u{fffd}')
                .unwrap_or((0, ' '));
            doc.warnings.insert(
                0,
                Warning {
                    file: file.to_string(),
                    line,
                    column,
                    offset,
                    kind: ErrorKind::Syntax,
                    message: format!(
                        "expected UTF-8 text, found invalid byte 0x{byte:02X}; bad bytes read as U+FFFD (the document does not write back byte for byte)"
                    ),
                },
            );
            Ok(doc)
        }
        other => parse_string(other?, file, limits),
    }
}

fn decode_text(bytes: Vec<u8>, file: &str) -> Result<String, Error> {
    let utf16 = |le: bool, b: &[u8]| -> Result<String, Error> {
        let units = b[2..].chunks(2).map(|c| {
            let pair = [c[0], *c.get(1).unwrap_or(&0)];
            if le {
                u16::from_le_bytes(pair)
            } else {
                u16::from_be_bytes(pair)
            }
        });
        char::decode_utf16(units)
            .collect::<Result<String, _>>()
            .map_err(|_| Error::Encoding {
                file: file.to_string(),
                line: 1,
                column: 1,
                byte: b[0],
            })
    };
    if bytes.starts_with(&[0xff, 0xfe]) {
        return utf16(true, &bytes);
    }
    if bytes.starts_with(&[0xfe, 0xff]) {
        return utf16(false, &bytes);
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let b = e.as_bytes();
        let valid = std::str::from_utf8(&b[..at]).unwrap_or("");
        let (line, column) = line_col(valid, at);
        Error::Encoding {
            file: file.to_string(),
            line,
            column,
            byte: b[at],
        }
    })
}

#[cfg(test)]
mod gzip_tests {
    use super::*;
    use std::io::Write;

    fn gz(data: &[u8]) -> Vec<u8> {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(data).unwrap();
        e.finish().unwrap()
    }

    #[test]
    fn gzip_that_is_no_vrml_fails_on_its_first_bytes() {
        // 64 MiB of zeros: refused by the header check, not after inflating it all.
        let zeros = gz(&vec![0u8; 64 << 20]);
        let err = parse_bytes(&zeros, "zeros.wrl.gz", &Limits::default()).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("does not start with a #VRML"), "{text}");
        assert!(text.contains("\\0\\0"), "NUL bytes are escaped: {text}");
        let twice = gz(&gz(b"#VRML V2.0 utf8\nGroup {}\n"));
        let err = parse_bytes(&twice, "twice.wrl.gz", &Limits::default()).unwrap_err();
        assert!(err.to_string().contains("gzip inside gzip"), "{err}");
        let ok = gz(b"#VRML V2.0 utf8\nGroup {}\n");
        assert!(parse_bytes(&ok, "ok.wrl.gz", &Limits::default()).is_ok());
        let bom = gz(b"\xef\xbb\xbf#VRML V2.0 utf8\nGroup {}\n");
        assert!(parse_bytes(&bom, "bom.wrl.gz", &Limits::default()).is_ok());
    }
}
