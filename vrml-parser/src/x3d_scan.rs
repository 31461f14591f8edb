//! One pass over X3D XML text before it becomes a tree: counts the node elements, all
//! elements, and their nesting, so that a file over [`crate::Limits::max_nodes`] or
//! [`crate::Limits::max_depth`] is refused at the element that passes the bound, in time
//! proportional to the bytes up to it and with no memory beyond a stack of at most
//! `2 * max_depth + 8` entries.
//!
//! Why before roxmltree: its tree costs about 100 bytes an element (an element and the blank
//! text after it), and the classic transcoding's parse about 500 more, so 3 million empty
//! `<Group/>` (27 MB) took 1.7 GB and 21 s to load before any bound was met. The transcoder
//! counts nodes again exactly (`x3d::Tx::node`); this pass only has to be cheap and never
//! count fewer nodes than a well-formed file holds where it can tell.

/// Which bound an X3D XML file passes, and at which byte of the text given to [`scan`].
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Over<'t> {
    /// More node elements than `max_nodes`: the first one past it, with its name.
    Nodes { at: usize, name: &'t str },
    /// A node element nested deeper than `max_depth` nodes.
    NodeDepth { at: usize, name: &'t str },
    /// More elements, comments and processing instructions of any kind than
    /// [`max_elements`] allows.
    Elements { at: usize },
    /// Elements of any kind nested deeper than [`max_element_depth`].
    ElementDepth { at: usize },
    /// An element of more than [`MAX_ATTRIBUTES`] attributes (roxmltree checks each
    /// attribute against all before it, so many attributes cost their square).
    Attributes { at: usize },
    /// More than [`MAX_NAMESPACES`] `xmlns` declarations in the file (each element that
    /// declares one copies those of all its ancestors).
    Namespaces { at: usize },
}

/// Most attributes on one element: X3D's node types have at most about 40 fields.
pub(crate) const MAX_ATTRIBUTES: usize = 256;

/// Most namespace declarations (`xmlns`, `xmlns:p` attributes) in one file: X3D files use one
/// or two.
pub(crate) const MAX_NAMESPACES: usize = 64;

/// Most XML elements (any kind: nodes, ROUTEs, fields, comments) a file may hold: room for
/// the ROUTEs, `fieldValue`s and `connect`s of a file of `max_nodes` nodes.
pub(crate) fn max_elements(max_nodes: usize) -> usize {
    max_nodes.saturating_mul(4).saturating_add(1024)
}

/// Deepest nesting of XML elements of any kind: a node level costs at most two (a node and
/// a `fieldValue`, `field` or `ProtoBody` around it), plus the root, `Scene`, `IS`.
pub(crate) fn max_element_depth(max_depth: usize) -> usize {
    max_depth.saturating_mul(2).saturating_add(8)
}

/// What an open element is, for what its children are.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Open {
    /// A node: its element children are nodes, or fields and statements.
    Node,
    /// The root, `Scene`, a `ProtoDeclare`, a field: the same for its children.
    Structure,
    /// `head`, `IS`: nothing inside is a node.
    Opaque,
}

/// Elements that the transcoder reads as statements, declarations or structure, not nodes.
fn is_structure(local: &str) -> bool {
    matches!(
        local,
        "X3D"
            | "Scene"
            | "ROUTE"
            | "field"
            | "fieldValue"
            | "ProtoDeclare"
            | "ExternProtoDeclare"
            | "ProtoInterface"
            | "ProtoBody"
            | "IMPORT"
            | "EXPORT"
            | "connect"
    )
}

/// Where the first `pat` at or after `from` ends (the index just past it), or the end.
fn past(b: &[u8], from: usize, pat: &[u8]) -> usize {
    let from = from.min(b.len());
    memchr::memmem::find(&b[from..], pat).map_or(b.len(), |p| from + p + pat.len())
}

/// The end of a tag whose name ends at `from`.
struct Tag {
    /// The index just past its `>`.
    end: usize,
    /// Whether it closes itself (`/>`).
    closed: bool,
    attributes: usize,
    /// Its `xmlns` and `xmlns:p` attributes.
    namespaces: usize,
}

/// Reads to the `>` that closes a tag whose name ends at `from`, skipping quoted attribute
/// values (where `>` may stand) and counting the attributes (each value is one).
fn tag_end(b: &[u8], mut from: usize) -> Tag {
    let mut tag = Tag {
        end: b.len(),
        closed: false,
        attributes: 0,
        namespaces: 0,
    };
    let mut name_start = from;
    while let Some(p) = memchr::memchr3(b'>', b'"', b'\'', &b[from..]) {
        let at = from + p;
        if b[at] == b'>' {
            tag.end = at + 1;
            tag.closed = at > 0 && b[at - 1] == b'/';
            return tag;
        }
        // A quoted value: its attribute's name is what stands before the `=`.
        tag.attributes += 1;
        let before = &b[name_start..at];
        let name = before
            .iter()
            .rposition(|&c| c == b'=')
            .map_or(before, |e| &before[..e]);
        let name = name.trim_ascii();
        let name = &name[name
            .iter()
            .rposition(|c| c.is_ascii_whitespace())
            .map_or(0, |s| s + 1)..];
        if name == b"xmlns" || name.starts_with(b"xmlns:") {
            tag.namespaces += 1;
        }
        from = match memchr::memchr(b[at], &b[at + 1..]) {
            Some(q) => at + 1 + q + 1,
            None => return tag,
        };
        name_start = from;
    }
    tag
}

/// Counts what `text` (X3D XML, no BOM) holds, refusing it at the first element past a
/// bound. Text that is not well-formed is counted as far as it can be; roxmltree then says
/// what is wrong with it.
pub(crate) fn scan(text: &str, max_nodes: usize, max_depth: usize) -> Result<(), Over<'_>> {
    let b = text.as_bytes();
    let (elements_cap, depth_cap) = (max_elements(max_nodes), max_element_depth(max_depth));
    let mut open: Vec<Open> = Vec::new();
    let (mut nodes, mut elements, mut node_depth) = (0usize, 0usize, 0usize);
    let mut namespaces = 0usize;
    let mut i = 0;
    while let Some(p) = memchr::memchr(b'<', &b[i..]) {
        let at = i + p;
        let rest = &b[at + 1..];
        if rest.starts_with(b"!--") {
            i = past(b, at + 4, b"-->");
        } else if rest.starts_with(b"![CDATA[") {
            // Script and shader code: text, however many `<` it holds (one node of the tree).
            i = past(b, at + 9, b"]]>");
        } else if rest.starts_with(b"?") {
            i = past(b, at + 2, b"?>");
        } else if rest.starts_with(b"!") {
            // A DOCTYPE, perhaps with an internal subset in brackets.
            let end = tag_end(b, at + 2).end;
            let bracket = memchr::memchr(b'[', &b[at..end]);
            i = match bracket {
                Some(_) => past(b, past(b, at, b"]"), b">"),
                None => end,
            };
            continue;
        } else if rest.starts_with(b"/") {
            if open.pop() == Some(Open::Node) {
                node_depth -= 1;
            }
            i = past(b, at + 2, b">");
            continue;
        } else {
            let name_len = rest
                .iter()
                .position(|&c| c.is_ascii_whitespace() || c == b'/' || c == b'>')
                .unwrap_or(rest.len());
            // Delimiters are ASCII, so the name ends on a character boundary.
            let name = &text[at + 1..at + 1 + name_len];
            let local = name.rsplit(':').next().unwrap_or(name);
            let tag = tag_end(b, at + 1 + name_len);
            let closed = tag.closed;
            i = tag.end;
            if tag.attributes > MAX_ATTRIBUTES {
                return Err(Over::Attributes { at });
            }
            namespaces += tag.namespaces;
            if namespaces > MAX_NAMESPACES {
                return Err(Over::Namespaces { at });
            }
            let parent = open.last().copied();
            let what = if parent == Some(Open::Opaque) || local == "head" || local == "IS" {
                Open::Opaque
            } else if is_structure(local) {
                Open::Structure
            } else {
                Open::Node
            };
            if what == Open::Node {
                nodes += 1;
                if nodes > max_nodes {
                    return Err(Over::Nodes { at, name: local });
                }
                if node_depth >= max_depth {
                    return Err(Over::NodeDepth { at, name: local });
                }
            }
            if !closed {
                if open.len() >= depth_cap {
                    return Err(Over::ElementDepth { at });
                }
                open.push(what);
                if what == Open::Node {
                    node_depth += 1;
                }
            }
        }
        // An element, a comment, a CDATA section or a processing instruction: each one node
        // of the tree.
        elements += 1;
        if elements > elements_cap {
            return Err(Over::Elements { at });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_nodes_not_structure_and_skips_what_is_text() {
        let text = "<?xml version='1.0'?>\n<!DOCTYPE X3D [ <!ELEMENT x ANY> ]>\n\
            <X3D><head><meta name='a>b'/><Group/></head><Scene>\
            <!-- <Group/> --><Script><![CDATA[ if (a <Group) {} ]]></Script>\
            <ProtoDeclare name='P'><ProtoBody><Group><IS><connect/></IS></Group></ProtoBody>\
            </ProtoDeclare><Transform title='x/>'><Shape/></Transform></Scene></X3D>";
        // Script, Group (in the body), Transform, Shape.
        assert_eq!(scan(text, 4, 256), Ok(()));
        assert_eq!(
            scan(text, 3, 256),
            Err(Over::Nodes {
                at: text.find("<Shape").unwrap(),
                name: "Shape"
            })
        );
    }

    #[test]
    fn nesting_is_counted_in_nodes_and_in_elements() {
        let deep = format!(
            "<X3D><Scene>{}{}",
            "<Group>".repeat(5),
            "</Group>".repeat(5)
        );
        assert_eq!(scan(&deep, 100, 5), Ok(()));
        assert_eq!(
            scan(&deep, 100, 4),
            Err(Over::NodeDepth {
                at: 12 + 4 * 7,
                name: "Group"
            })
        );
        let wrapped = format!("<X3D>{}", "<fieldValue>".repeat(30));
        assert!(matches!(
            scan(&wrapped, 100, 10),
            Err(Over::ElementDepth { .. })
        ));
        let many = "<ROUTE/>".repeat(max_elements(1) + 1);
        assert!(matches!(scan(&many, 1, 10), Err(Over::Elements { .. })));
    }

    #[test]
    fn attributes_and_namespace_declarations_are_bounded() {
        let attrs = |n: usize| {
            let a: String = (0..n).map(|i| format!(" a{i} = 'v>{i}'")).collect();
            format!("<X3D><Scene><Group{a}/></Scene></X3D>")
        };
        assert_eq!(scan(&attrs(MAX_ATTRIBUTES), 10, 10), Ok(()));
        assert_eq!(
            scan(&attrs(MAX_ATTRIBUTES + 1), 10, 10),
            Err(Over::Attributes { at: 12 })
        );
        let ns = |n: usize| {
            let g = "<Group xmlns:p='u' xmlns='v'/>".repeat(n / 2);
            format!("<X3D xmlns:xsd='w' xsd:x='xmlns:q'><Scene>{g}</Scene></X3D>")
        };
        assert_eq!(scan(&ns(MAX_NAMESPACES - 1), 100, 10), Ok(()));
        assert!(matches!(
            scan(&ns(MAX_NAMESPACES + 1), 100, 10),
            Err(Over::Namespaces { .. })
        ));
    }
}
