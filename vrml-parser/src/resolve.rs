//! EXTERNPROTO and Inline: the files their urls name, loaded through a [`Resolver`] that the
//! caller gives (the parser itself does no file I/O), parsed in the document's own mode, and
//! expanded by [`Document::scene`].

use std::collections::HashMap;
use std::sync::Arc;

use crate::document::{Document, NodeClass, NodeId, ProtoId, Val};
use crate::error::{ErrorKind, Warning, escape_bounded, quote};
use crate::types::FieldValue;

/// A file a [`Resolver`] read for a url.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resolved {
    /// The file's name as messages call it, and as later urls in it are resolved from; two
    /// urls that name the same file must give the same name (cycles are found by it).
    pub name: String,
    /// The file's bytes (gzip, UTF-8 or UTF-16 with a BOM, as [`crate::parse_bytes`] reads).
    pub bytes: Vec<u8>,
}

/// Reads the files EXTERNPROTO and Inline urls name, for [`Document::resolve`]. The parser
/// never touches the file system or a network itself: the resolver decides what a url may
/// reach (facekit's is `facekit_io::resolve`, confined to the model's folder tree).
pub trait Resolver {
    /// Reads `url` (as written, without its `#fragment`) named in the file called `from` (the
    /// top-level document's [`Document::file`], or a [`Resolved::name`] this resolver gave).
    /// `Err` says why not (missing, outside the folder, a network url, too large); the node
    /// is then left out of the scene with a warning.
    fn read(&mut self, from: &str, url: &str) -> Result<Resolved, String>;
}

/// What resolving a document found: per EXTERNPROTO the PROTO of the file that defines it, per
/// Inline the file it names, and what could not be loaded (left out of the scene).
#[derive(Clone, Debug, Default)]
pub(crate) struct Externals {
    /// Whether [`Document::resolve`] ran: then a url that could not be loaded leaves its node
    /// out of the scene.
    pub resolved: bool,
    pub protos: HashMap<ProtoId, (Arc<Document>, ProtoId)>,
    pub inlines: HashMap<NodeId, Arc<Document>>,
}

impl Externals {
    /// Whether the scene leaves an Inline node out (its file could not be loaded).
    pub(crate) fn inline_missing(&self, n: NodeId) -> bool {
        self.resolved && !self.inlines.contains_key(&n)
    }
    /// Whether the scene leaves an EXTERNPROTO's instances out.
    pub(crate) fn proto_missing(&self, p: ProtoId) -> bool {
        self.resolved && !self.protos.contains_key(&p)
    }
}

/// What one [`Document::resolve`] call has loaded so far.
struct State {
    /// The files being resolved, outermost first: a url back into one of them is a cycle.
    chain: Vec<String>,
    /// Bytes of every file loaded.
    bytes: usize,
    /// Files loaded (and resolved in turn) by name, so a file named twice is read once.
    cache: HashMap<String, Arc<Document>>,
    /// Warnings of the files loaded (their own lenient-mode warnings, and what they could
    /// not load), for the top-level document.
    warnings: Vec<Warning>,
}

impl Document {
    /// Loads the files that this document's EXTERNPROTO and Inline urls name, through
    /// `resolver` (the parser does no file I/O of its own), parses them with this document's
    /// [`crate::Limits`] (so in its [`crate::Mode`]), resolves their urls in turn, and keeps
    /// them for [`Document::scene`], which then expands EXTERNPROTO instances from the PROTO
    /// they name (`file.wrl#Name`, or the file's first PROTO) and puts an Inline's root nodes
    /// in its `children`.
    ///
    /// A url that cannot be loaded (the resolver refuses or cannot read it, the file does
    /// not parse, it names a file already being resolved (a cycle), the chain of files is
    /// deeper than [`crate::Limits::max_resolve_depth`], or all files together would exceed
    /// [`crate::Limits::max_resolve_bytes`]) is tried no further; when none of a node's urls
    /// loads, the node (an Inline, or every instance of the EXTERNPROTO) is left out of the
    /// scene and a [`Warning`] says why. Returns how many warnings were added to
    /// [`Document::warnings`] (the loaded files' own warnings included). An edit
    /// ([`Document::set_field_text`]) forgets what was loaded: resolve again after editing.
    pub fn resolve(&mut self, resolver: &mut dyn Resolver) -> usize {
        let mut st = State {
            chain: vec![self.file.clone()],
            bytes: 0,
            cache: HashMap::new(),
            warnings: Vec::new(),
        };
        resolve_doc(self, resolver, &mut st);
        let n = st.warnings.len();
        self.warnings.extend(st.warnings);
        n
    }
}

/// The urls of a document to load: each EXTERNPROTO's and each written Inline url.
enum Want {
    Proto(ProtoId, Vec<String>),
    Inline(NodeId, Vec<String>),
}

fn resolve_doc(doc: &mut Document, resolver: &mut dyn Resolver, st: &mut State) {
    let mut wants = Vec::new();
    for (i, p) in doc.protos.iter().enumerate() {
        if p.external {
            wants.push((p.span.start, Want::Proto(ProtoId(i as u32), p.urls.clone())));
        }
    }
    for (i, n) in doc.nodes.iter().enumerate() {
        if matches!(n.class, NodeClass::Standard(spec) if spec.name == "Inline") {
            let urls = n
                .fields
                .iter()
                .find(|f| f.name == "url" && !f.dropped)
                .and_then(|f| match &f.val {
                    Val::Value { shape, .. } => match doc.decode(f.ty, shape) {
                        FieldValue::MFString(v) => Some(v),
                        FieldValue::SFString(s) => Some(vec![s]),
                        _ => None,
                    },
                    _ => None,
                });
            // An Inline whose url is bound by IS (in a PROTO body) is left as it is.
            if let Some(urls) = urls {
                wants.push((n.type_span.start, Want::Inline(NodeId(i as u32), urls)));
            }
        }
    }
    let mut notes: Vec<Warning> = Vec::new();
    for (at, want) in wants {
        let (urls, what) = match &want {
            Want::Proto(p, urls) => (
                urls,
                format!("EXTERNPROTO {}", quote(&doc.protos[p.0 as usize].name)),
            ),
            Want::Inline(_, urls) => (urls, "Inline".to_string()),
        };
        let mut why = Vec::new();
        let mut found = None;
        for url in urls {
            let (path, fragment) = match url.split_once('#') {
                Some((p, f)) => (p, Some(f)),
                None => (url.as_str(), None),
            };
            if path.is_empty() {
                why.push(format!("{}: names no file", quote(url)));
                continue;
            }
            if path.starts_with("urn:") {
                why.push(format!("{}: a URN, which names no file", quote(url)));
                continue;
            }
            let loaded = match load(&doc.file, path, &doc.limits, resolver, st) {
                Ok(d) => d,
                Err(e) => {
                    why.push(e);
                    continue;
                }
            };
            match &want {
                Want::Proto(..) => {
                    let proto = loaded.statements.iter().find_map(|s| match s {
                        crate::Statement::Proto(q)
                            if !loaded.protos[q.0 as usize].external
                                && fragment
                                    .is_none_or(|f| loaded.protos[q.0 as usize].name == f) =>
                        {
                            Some(*q)
                        }
                        _ => None,
                    });
                    match proto {
                        Some(q) => {
                            found = Some((loaded, Some(q)));
                            break;
                        }
                        None => why.push(format!(
                            "{}: has no PROTO {}",
                            quote(path),
                            fragment.map_or("at its top level".to_string(), quote)
                        )),
                    }
                }
                Want::Inline(..) => {
                    found = Some((loaded, None));
                    break;
                }
            }
        }
        match (found, want) {
            (Some((d, Some(q))), Want::Proto(p, _)) => {
                doc.externals.protos.insert(p, (d, q));
            }
            (Some((d, _)), Want::Inline(n, _)) => {
                doc.externals.inlines.insert(n, d);
            }
            _ => {
                let reasons = if why.is_empty() {
                    "it has no url".to_string()
                } else {
                    why.join("; ")
                };
                notes.push(Warning::at(
                    &doc.text,
                    &doc.file,
                    at,
                    ErrorKind::UndefinedName,
                    format!("{what} not loaded ({reasons}); left out of the scene"),
                ));
            }
        }
    }
    doc.externals.resolved = true;
    st.warnings.extend(notes);
}

/// Reads, parses and resolves the file `url` names from `from`, or says why not.
fn load(
    from: &str,
    url: &str,
    limits: &crate::Limits,
    resolver: &mut dyn Resolver,
    st: &mut State,
) -> Result<Arc<Document>, String> {
    let shown = || quote(url);
    if st.chain.len() > limits.max_resolve_depth {
        return Err(format!(
            "{}: files nested more than {} deep (Limits::max_resolve_depth)",
            shown(),
            limits.max_resolve_depth
        ));
    }
    let got = resolver
        .read(from, url)
        .map_err(|e| format!("{}: {}", shown(), escape_bounded(&e, 400)))?;
    if st.chain.contains(&got.name) {
        return Err(format!(
            "{}: a cycle ({} is already being loaded)",
            shown(),
            quote(&got.name)
        ));
    }
    if let Some(d) = st.cache.get(&got.name) {
        return Ok(Arc::clone(d));
    }
    st.bytes = st.bytes.saturating_add(got.bytes.len());
    if st.bytes > limits.max_resolve_bytes {
        return Err(format!(
            "{}: the files loaded would exceed {} bytes together (Limits::max_resolve_bytes)",
            shown(),
            limits.max_resolve_bytes
        ));
    }
    let mut doc = crate::parse_bytes(&got.bytes, &got.name, limits)
        .map_err(|e| format!("{}: {}", shown(), e))?;
    st.warnings.append(&mut doc.warnings);
    st.chain.push(got.name.clone());
    resolve_doc(&mut doc, resolver, st);
    st.chain.pop();
    let doc = Arc::new(doc);
    st.cache.insert(got.name, Arc::clone(&doc));
    Ok(doc)
}
