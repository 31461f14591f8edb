//! The lossless syntax tree ([`Document`]) and its typed accessors.

use crate::Limits;
use crate::catalogue::NodeSpec;
use crate::error::ParseError;
use crate::types::{Access, FieldType, FieldValue, Scalar};

/// A byte range into [`Document::text`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    pub(crate) fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
}

/// A node in a [`Document`] (or a [`crate::Scene`]): an index into its node arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// A PROTO or EXTERNPROTO declaration in a [`Document`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ProtoId(pub u32);

/// Which encoding the header line announced.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// `#VRML V2.0 utf8` (ISO/IEC 14772-1).
    Vrml97,
    /// `#X3D V3.x utf8` (ISO/IEC 19776-2), with the version found (`"3.0"`).
    X3d {
        /// The version after `V`.
        version: String,
    },
}

/// What a node type is.
#[derive(Clone, Copy, Debug)]
pub(crate) enum NodeClass {
    Standard(&'static NodeSpec),
    Proto(ProtoId),
    /// A node type neither table nor a PROTO knows, read in lenient mode: its fields are typed
    /// by the shape of their values; the node is left out of the scene.
    Unknown,
}

/// A node statement as written: the node itself (possibly with DEF), or a `USE`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeStatement {
    /// The node (for a USE, the node its DEF named).
    pub node: NodeId,
    /// Whether this was `USE name`.
    pub is_use: bool,
    /// The statement's bytes.
    pub span: Span,
}

#[derive(Clone, Debug)]
pub(crate) enum Shape {
    Numbers {
        count: usize,
        bracketed: bool,
        ints: bool,
        hex: bool,
        body: Span,
    },
    Strings {
        items: Vec<Span>,
        bracketed: bool,
    },
    Bools {
        items: Vec<bool>,
        bracketed: bool,
    },
    Nodes {
        items: Vec<NodeStatement>,
        bracketed: bool,
    },
    Null,
}

#[derive(Clone, Debug)]
pub(crate) enum Val {
    /// A declaration without a value (events, EXTERNPROTO fields).
    Absent,
    Is {
        target: String,
        span: Span,
    },
    Value {
        span: Span,
        shape: Shape,
    },
}

#[derive(Clone, Debug)]
pub(crate) struct FieldItem {
    pub name: String,
    pub name_span: Span,
    pub access: Access,
    pub ty: FieldType,
    pub val: Val,
    /// Set for Script / PROTO interface declarations (`field SFInt32 x 1`).
    pub declared: bool,
    pub span: Span,
    /// Read past in lenient mode (an unknown field, a bad IS, a value of the wrong type):
    /// kept in the document, typed by its value's shape, left out of the scene.
    pub dropped: bool,
}

#[derive(Clone, Debug)]
pub(crate) struct NodeData {
    pub type_name: String,
    pub type_span: Span,
    pub def: Option<String>,
    pub span: Span,
    pub class: NodeClass,
    pub fields: Vec<FieldItem>,
    /// The body in file order: fields (indices into `fields`) and nested statements.
    pub body: Vec<BodyEntry>,
    /// The innermost PROTO whose body or field default holds this node.
    pub in_proto: Option<ProtoId>,
}

/// One element of a node body, in file order.
#[derive(Clone, Debug)]
pub(crate) enum BodyEntry {
    Field(usize),
    Stmt(Statement),
}

#[derive(Clone, Debug)]
pub(crate) struct ProtoData {
    pub name: String,
    pub span: Span,
    pub external: bool,
    pub interface: Vec<FieldItem>,
    pub body: Vec<Statement>,
    pub urls: Vec<String>,
}

#[derive(Clone, Debug)]
pub(crate) struct RouteData {
    pub from: (String, String),
    pub to: (String, String),
    pub from_node: Option<NodeId>,
    pub to_node: Option<NodeId>,
    pub span: Span,
    /// The PROTO whose body holds the ROUTE.
    pub body_of: Option<ProtoId>,
    /// The innermost PROTO around the ROUTE (body or field default).
    pub in_proto: Option<ProtoId>,
    /// Read past in lenient mode (an end that does not exist or does not fit): left out of
    /// the scene.
    pub dropped: bool,
}

/// A top-level (or PROTO body) statement.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Statement {
    /// A node, DEF or USE.
    Node(NodeStatement),
    /// A PROTO or EXTERNPROTO.
    Proto(ProtoId),
    /// A ROUTE (index into [`Document::routes`]).
    Route(usize),
    /// An X3D IMPORT or EXPORT, kept as text.
    ImportExport(Span),
}

/// A parsed VRML97 / X3D classic file: the source text and a tree of spans into it.
///
/// The tree keeps every byte: [`Document::write_lossless`] gives the text back unchanged, and
/// [`Document::set_field`] rewrites only the bytes of the edited value.
#[derive(Clone, Debug)]
pub struct Document {
    pub(crate) file: String,
    pub(crate) text: String,
    pub(crate) limits: Limits,
    pub(crate) encoding: Encoding,
    pub(crate) header: Span,
    pub(crate) profile: Option<String>,
    pub(crate) components: Vec<(String, u32)>,
    pub(crate) metas: Vec<(String, String)>,
    pub(crate) units: Vec<(String, String, f64)>,
    pub(crate) statements: Vec<Statement>,
    pub(crate) nodes: Vec<NodeData>,
    pub(crate) protos: Vec<ProtoData>,
    pub(crate) routes: Vec<RouteData>,
    /// What lenient mode read past.
    pub(crate) warnings: Vec<crate::Warning>,
    /// Start offsets of node statements left out of the scene (lenient mode: a node in a
    /// role it cannot have).
    pub(crate) omit: std::collections::HashSet<usize>,
    /// What [`Document::resolve`] loaded for EXTERNPROTOs and Inlines.
    pub(crate) externals: crate::resolve::Externals,
    /// The text as given when lenient mode parsed `text` with its block comments blanked
    /// (same length, same offsets): what [`Document::text`] and the lossless writer give.
    pub(crate) original: Option<String>,
    /// For a document read from the X3D XML encoding: where each part of its classic
    /// transcoding came from, so positions found later (the scene's budget) are the XML's.
    pub(crate) xml: Option<std::sync::Arc<crate::x3d::Origin>>,
    /// Large number fields decoded while the parser checked their text, until the scene takes
    /// them; the text stays what the writer and every other reader use.
    pub(crate) decoded: DecodedArrays,
}

/// Decoded large MFInt32 / MFVec3f / MFColor values by the start of their body text. Behind a
/// lock so that [`Document::scene`] (which borrows the document) can move each out once
/// instead of decoding the text a second time; a value already taken is decoded from the text.
#[derive(Debug, Default)]
pub(crate) struct DecodedArrays(
    std::sync::Mutex<std::collections::HashMap<usize, crate::types::Decoded>>,
);

impl DecodedArrays {
    fn map(
        &self,
    ) -> std::sync::MutexGuard<'_, std::collections::HashMap<usize, crate::types::Decoded>> {
        // A panic elsewhere cannot leave a map half-changed: insert and remove are whole.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
    pub(crate) fn insert(&mut self, at: usize, v: crate::types::Decoded) {
        self.0
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .insert(at, v);
    }
}

impl Clone for DecodedArrays {
    fn clone(&self) -> Self {
        DecodedArrays(std::sync::Mutex::new(self.map().clone()))
    }
}

/// A read-only view of one node of a [`Document`].
#[derive(Clone, Copy)]
pub struct NodeView<'a> {
    doc: &'a Document,
    id: NodeId,
}

/// A read-only view of one field as written in a node (or declared in a Script / PROTO).
#[derive(Clone, Copy)]
pub struct FieldView<'a> {
    doc: &'a Document,
    item: &'a FieldItem,
}

/// A read-only view of a PROTO or EXTERNPROTO declaration.
#[derive(Clone, Copy)]
pub struct ProtoView<'a> {
    doc: &'a Document,
    id: ProtoId,
}

/// A ROUTE as written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Route<'a> {
    /// The DEF name of the source node.
    pub from_node: &'a str,
    /// The eventOut (or exposedField) of the source.
    pub from_field: &'a str,
    /// The DEF name of the target node.
    pub to_node: &'a str,
    /// The eventIn (or exposedField) of the target.
    pub to_field: &'a str,
    /// The resolved source node (`None` for IMPORTed names).
    pub from: Option<NodeId>,
    /// The resolved target node.
    pub to: Option<NodeId>,
    /// The statement's bytes.
    pub span: Span,
}

impl Document {
    /// The file name given when parsing.
    pub fn file(&self) -> &str {
        &self.file
    }
    /// The whole source text (after gzip/BOM/UTF-16 decoding; a UTF-8 BOM is kept).
    pub fn text(&self) -> &str {
        self.original.as_deref().unwrap_or(&self.text)
    }
    /// The encoding the header announced.
    pub fn encoding(&self) -> &Encoding {
        &self.encoding
    }
    /// The header line as written (`#VRML V2.0 utf8`).
    pub fn header(&self) -> &str {
        &self.text[self.header.start..self.header.end]
    }
    /// The X3D PROFILE, if any.
    pub fn profile(&self) -> Option<&str> {
        self.profile.as_deref()
    }
    /// The X3D COMPONENT statements (name, level).
    pub fn components(&self) -> &[(String, u32)] {
        &self.components
    }
    /// The X3D META statements (name, content).
    pub fn metas(&self) -> &[(String, String)] {
        &self.metas
    }
    /// The X3D UNIT statements (category, name, conversion factor).
    pub fn units(&self) -> &[(String, String, f64)] {
        &self.units
    }
    /// The top-level statements in file order.
    pub fn statements(&self) -> &[Statement] {
        &self.statements
    }
    /// The nodes of the top-level node statements (a top-level `USE` yields its DEF's node).
    pub fn roots(&self) -> impl Iterator<Item = NodeView<'_>> + '_ {
        self.statements.iter().filter_map(move |s| match s {
            Statement::Node(n) => Some(self.node(n.node)),
            _ => None,
        })
    }
    /// Every node written in the file (inside PROTO bodies and field defaults too), in order.
    pub fn nodes(&self) -> impl Iterator<Item = NodeView<'_>> + '_ {
        (0..self.nodes.len()).map(move |i| self.node(NodeId(i as u32)))
    }
    /// How many nodes were written in the file.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
    /// A node by id. Panics if the id is not from this document.
    pub fn node(&self, id: NodeId) -> NodeView<'_> {
        assert!(
            (id.0 as usize) < self.nodes.len(),
            "NodeId from another document"
        );
        NodeView { doc: self, id }
    }
    /// The top-level node that `DEF name` named (the last one, if the name was reused).
    pub fn find_def(&self, name: &str) -> Option<NodeView<'_>> {
        self.nodes()
            .filter(|n| n.data().in_proto.is_none() && n.def_name() == Some(name))
            .last()
    }
    /// Every PROTO and EXTERNPROTO declaration, in file order (nested ones too).
    pub fn protos(&self) -> impl Iterator<Item = ProtoView<'_>> + '_ {
        (0..self.protos.len()).map(move |i| ProtoView {
            doc: self,
            id: ProtoId(i as u32),
        })
    }
    /// A PROTO by id.
    pub fn proto(&self, id: ProtoId) -> ProtoView<'_> {
        ProtoView { doc: self, id }
    }
    /// Every ROUTE in file order (including those in PROTO bodies).
    pub fn routes(&self) -> impl Iterator<Item = Route<'_>> + '_ {
        self.routes.iter().map(|r| Route {
            from_node: &r.from.0,
            from_field: &r.from.1,
            to_node: &r.to.0,
            to_field: &r.to.1,
            from: r.from_node,
            to: r.to_node,
            span: r.span,
        })
    }
    /// The text exactly as parsed, with any edits applied. An unedited document gives back
    /// its input byte for byte.
    pub fn write_lossless(&self) -> String {
        self.text().to_string()
    }
    /// The limits this document was parsed with.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }
    /// What lenient mode ([`crate::Mode::Lenient`]) read past, in file order, and what
    /// [`Document::resolve`] could not load; always empty in strict mode.
    pub fn warnings(&self) -> &[crate::Warning] {
        &self.warnings
    }

    pub(crate) fn data(&self, id: NodeId) -> &NodeData {
        &self.nodes[id.0 as usize]
    }

    pub(crate) fn slice(&self, s: Span) -> &str {
        &self.text[s.start..s.end]
    }

    /// [`Document::decode`], moving the value out if the parser already decoded it.
    pub(crate) fn take_decoded(&self, ty: FieldType, shape: &Shape) -> FieldValue {
        use crate::types::Decoded;
        if let Shape::Numbers { body, .. } = shape {
            let taken = self.decoded.map().remove(&body.start);
            match (ty, taken) {
                (FieldType::MFInt32, Some(Decoded::I32(v))) => return FieldValue::MFInt32(v),
                (FieldType::MFVec3f, Some(Decoded::F32x3(v))) => return FieldValue::MFVec3f(v),
                (FieldType::MFColor, Some(Decoded::F32x3(v))) => return FieldValue::MFColor(v),
                _ => {}
            }
        }
        self.decode(ty, shape)
    }

    /// Decodes a value shape into a typed value.
    pub(crate) fn decode(&self, ty: FieldType, shape: &Shape) -> FieldValue {
        let b = self.text.as_bytes();
        match shape {
            Shape::Numbers { body, .. } => {
                let (scalar, _) = ty.shape();
                match ty {
                    FieldType::MFFloat => {
                        FieldValue::MFFloat(crate::types::decode_f32s(b, body.start, body.end))
                    }
                    FieldType::MFVec3f | FieldType::MFColor => {
                        let a = crate::types::decode_f32x3s(b, body.start, body.end);
                        if ty == FieldType::MFColor {
                            FieldValue::MFColor(a)
                        } else {
                            FieldValue::MFVec3f(a)
                        }
                    }
                    FieldType::MFInt32 => {
                        FieldValue::MFInt32(crate::types::decode_i32s(b, body.start, body.end))
                    }
                    _ if scalar == Scalar::Float => FieldValue::from_f32s(
                        ty,
                        &crate::types::decode_f32s(b, body.start, body.end),
                    ),
                    _ => {
                        let s = if matches!(scalar, Scalar::Int | Scalar::Image) {
                            Scalar::Int
                        } else {
                            Scalar::Double
                        };
                        let nums = crate::types::decode_numbers(b, body.start, body.end, s);
                        FieldValue::from_numbers(ty, &nums)
                    }
                }
            }
            Shape::Strings { items, .. } => {
                let v: Vec<String> = items
                    .iter()
                    .map(|s| crate::types::unescape(&self.text[s.start + 1..s.end - 1]))
                    .collect();
                if ty.is_mf() {
                    FieldValue::MFString(v)
                } else {
                    FieldValue::SFString(v.into_iter().next().unwrap_or_default())
                }
            }
            Shape::Bools { items, .. } => {
                if ty.is_mf() {
                    FieldValue::MFBool(items.clone())
                } else {
                    FieldValue::SFBool(items.first().copied().unwrap_or(false))
                }
            }
            Shape::Nodes { items, .. } => {
                if ty.is_mf() {
                    FieldValue::MFNode(items.iter().map(|n| n.node).collect())
                } else {
                    FieldValue::SFNode(items.first().map(|n| n.node))
                }
            }
            Shape::Null => {
                if ty.is_mf() {
                    FieldValue::MFNode(Vec::new())
                } else {
                    FieldValue::SFNode(None)
                }
            }
        }
    }

    /// Replaces the value of `field` on `node` (or adds the field before the node's `}` if it
    /// was not written), touching no other byte. Node-valued fields can only be set to `NULL`
    /// / `[]` this way; use [`Document::set_field_text`] for those.
    pub fn set_field(
        &mut self,
        node: NodeId,
        field: &str,
        value: &FieldValue,
    ) -> Result<(), ParseError> {
        let text = value.to_vrml().ok_or_else(|| {
            self.edit_error(node, "a value without nodes (use set_field_text)", field)
        })?;
        let ty = self.field_type_of(node, field);
        if let Some(ty) = ty
            && ty != value.field_type()
        {
            return Err(self.edit_error(node, ty.name(), value.field_type().name()));
        }
        self.set_field_text(node, field, &text)
    }

    /// Replaces the value of `field` on `node` with VRML text (`"1 2 3"`, `"Box { }"`), checks
    /// the result by parsing it again, and keeps the document unchanged if that fails.
    pub fn set_field_text(
        &mut self,
        node: NodeId,
        field: &str,
        value_text: &str,
    ) -> Result<(), ParseError> {
        let data = self.data(node);
        let existing = data.fields.iter().find(|f| f.name == field);
        let (range, insert) = match existing {
            Some(FieldItem {
                val: Val::Absent, ..
            }) => {
                return Err(self.edit_error(node, "a field that can hold a value", field));
            }
            Some(FieldItem {
                val: Val::Value { span, .. },
                ..
            }) => (*span, value_text.to_string()),
            Some(FieldItem {
                val: Val::Is { span, .. },
                ..
            }) => (*span, value_text.to_string()),
            None => {
                if self.field_type_of(node, field).is_none() {
                    return Err(self.edit_error(node, "a field of this node type", field));
                }
                let close = data.span.end - 1;
                (Span::new(close, close), format!("{field} {value_text} "))
            }
        };
        let base = self.text();
        let mut new_text = String::with_capacity(base.len() + insert.len());
        new_text.push_str(&base[..range.start]);
        new_text.push_str(&insert);
        new_text.push_str(&base[range.end..]);
        let limits = self.limits.clone();
        let doc = crate::syntax::build(new_text, &self.file, &limits)?;
        *self = doc;
        Ok(())
    }

    fn edit_error(&self, node: NodeId, expected: &str, found: &str) -> ParseError {
        let d = self.data(node);
        ParseError::at(
            &self.text,
            &self.file,
            d.type_span.start,
            crate::error::ErrorKind::TypeMismatch,
            expected,
            format!("'{found}'"),
        )
    }

    /// The type and access of `field` on `node` as the node's type defines it.
    pub(crate) fn field_type_of(&self, node: NodeId, field: &str) -> Option<FieldType> {
        let d = self.data(node);
        match d.class {
            NodeClass::Standard(spec) => spec.field(field).map(|f| f.ty).or_else(|| {
                d.fields
                    .iter()
                    .find(|f| f.declared && f.name == field)
                    .map(|f| f.ty)
            }),
            NodeClass::Proto(p) => self.protos[p.0 as usize]
                .interface
                .iter()
                .find(|f| f.name == field)
                .map(|f| f.ty),
            NodeClass::Unknown => d.fields.iter().find(|f| f.name == field).map(|f| f.ty),
        }
    }

    /// Whether two documents describe the same scene: same nodes, fields and values (numbers
    /// compared as parsed values), same PROTOs and ROUTEs; comments, spacing and number
    /// spelling do not matter. PROTO instances are compared after expansion.
    pub fn same_meaning(&self, other: &Document) -> bool {
        match (self.scene(), other.scene()) {
            (Ok(a), Ok(b)) => {
                a == b
                    && self.encoding == other.encoding
                    && self.profile == other.profile
                    && self.components == other.components
                    && self.units == other.units
                    && self.metas == other.metas
            }
            _ => false,
        }
    }
}

impl<'a> NodeView<'a> {
    fn data(&self) -> &'a NodeData {
        self.doc.data(self.id)
    }
    /// The node's id.
    pub fn id(&self) -> NodeId {
        self.id
    }
    /// The node type name as written (`Transform`, or a PROTO name).
    pub fn type_name(&self) -> &'a str {
        &self.data().type_name
    }
    /// The `DEF` name, if any.
    pub fn def_name(&self) -> Option<&'a str> {
        self.data().def.as_deref()
    }
    /// The node's bytes (from `DEF` or the type name to the closing `}`).
    pub fn span(&self) -> Span {
        self.data().span
    }
    /// The PROTO or EXTERNPROTO this node instantiates.
    pub fn proto(&self) -> Option<ProtoView<'a>> {
        match self.data().class {
            NodeClass::Proto(p) => Some(ProtoView {
                doc: self.doc,
                id: p,
            }),
            _ => None,
        }
    }
    /// Whether this is one of the 54 VRML97 node types.
    pub fn is_standard(&self) -> bool {
        matches!(self.data().class, NodeClass::Standard(_))
    }
    /// Whether the node's type is unknown (lenient mode): kept in the document with its
    /// fields typed by their values' shapes, left out of the [`crate::Scene`].
    pub fn is_unknown(&self) -> bool {
        matches!(self.data().class, NodeClass::Unknown)
    }
    /// The PROTO whose body (or field default) holds this node, if any.
    pub fn in_proto(&self) -> Option<ProtoView<'a>> {
        self.data().in_proto.map(|p| ProtoView {
            doc: self.doc,
            id: p,
        })
    }
    /// The fields written in the node, in order (for a Script also its declarations).
    pub fn fields(&self) -> impl Iterator<Item = FieldView<'a>> + 'a {
        let doc = self.doc;
        self.data()
            .fields
            .iter()
            .map(move |item| FieldView { doc, item })
    }
    /// The value written for `name`, typed; `None` if the field was not written (or is an IS).
    pub fn field(&self, name: &str) -> Option<FieldValue> {
        self.fields()
            .find(|f| f.name() == name)
            .and_then(|f| f.value())
    }
    /// The value written for `name`, or else the default of the node type (standard types
    /// and PROTO/EXTERNPROTO interfaces with a default).
    pub fn field_or_default(&self, name: &str) -> Option<FieldValue> {
        if let Some(v) = self.field(name) {
            return Some(v);
        }
        match self.data().class {
            NodeClass::Standard(spec) => {
                let f = spec.field(name)?;
                crate::syntax::parse_default(f.ty, f.default)
            }
            NodeClass::Proto(p) => self.doc.proto(p).default(name),
            NodeClass::Unknown => None,
        }
    }
    /// The node's children: the nodes of its SFNode and MFNode fields, in order.
    pub fn child_nodes(&self) -> Vec<NodeView<'a>> {
        let mut out = Vec::new();
        for f in self.fields() {
            if let Val::Value {
                shape: Shape::Nodes { items, .. },
                ..
            } = &f.item.val
            {
                out.extend(items.iter().map(|n| self.doc.node(n.node)));
            }
        }
        out
    }
}

impl std::fmt::Debug for NodeView<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {} (#{})",
            self.def_name().unwrap_or(""),
            self.type_name(),
            self.id.0
        )
    }
}

impl<'a> FieldView<'a> {
    /// The field (or event) name.
    pub fn name(&self) -> &'a str {
        &self.item.name
    }
    /// The field's type.
    pub fn field_type(&self) -> FieldType {
        self.item.ty
    }
    /// The field's access kind.
    pub fn access(&self) -> Access {
        self.item.access
    }
    /// The typed value (`None` for `IS` or for a declaration without a value).
    pub fn value(&self) -> Option<FieldValue> {
        match &self.item.val {
            Val::Value { shape, .. } => Some(self.doc.decode(self.item.ty, shape)),
            Val::Is { .. } | Val::Absent => None,
        }
    }
    /// For `name IS protoField`, the PROTO field name.
    pub fn is_target(&self) -> Option<&'a str> {
        match &self.item.val {
            Val::Is { target, .. } => Some(target),
            _ => None,
        }
    }
    /// Whether lenient mode read past this field (unknown to its node type, a bad IS, a value
    /// of the wrong type or for an event): it is typed by its value's shape and left out of the
    /// [`crate::Scene`].
    pub fn is_dropped(&self) -> bool {
        self.item.dropped
    }
    /// Whether this is a Script or PROTO interface declaration (`field SFInt32 x 1`).
    pub fn is_declaration(&self) -> bool {
        self.item.declared
    }
    /// The bytes of the value (or of the `IS x`), as written.
    pub fn value_span(&self) -> Span {
        match &self.item.val {
            Val::Value { span, .. } | Val::Is { span, .. } => *span,
            Val::Absent => Span::new(self.item.name_span.end, self.item.name_span.end),
        }
    }
    /// The value's text as written (number spellings, comments and all).
    pub fn value_text(&self) -> &'a str {
        self.doc.slice(self.value_span())
    }
    /// The whole field's bytes (name and value, or the whole declaration).
    pub fn span(&self) -> Span {
        self.item.span
    }
    /// The field name's bytes.
    pub fn name_span(&self) -> Span {
        self.item.name_span
    }
}

impl std::fmt::Debug for FieldView<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}: {}",
            self.item.ty,
            self.item.name,
            self.value_text()
        )
    }
}

impl<'a> ProtoView<'a> {
    fn data(&self) -> &'a ProtoData {
        &self.doc.protos[self.id.0 as usize]
    }
    /// The id.
    pub fn id(&self) -> ProtoId {
        self.id
    }
    /// The node type name the PROTO declares.
    pub fn name(&self) -> &'a str {
        &self.data().name
    }
    /// Whether it is an EXTERNPROTO.
    pub fn is_extern(&self) -> bool {
        self.data().external
    }
    /// The EXTERNPROTO's URLs.
    pub fn urls(&self) -> &'a [String] {
        &self.data().urls
    }
    /// The interface declarations, in order.
    pub fn interface(&self) -> impl Iterator<Item = FieldView<'a>> + 'a {
        let doc = self.doc;
        self.data()
            .interface
            .iter()
            .map(move |item| FieldView { doc, item })
    }
    /// The default value of an interface field.
    pub fn default(&self, name: &str) -> Option<FieldValue> {
        self.interface()
            .find(|f| f.name() == name)
            .and_then(|f| f.value())
    }
    /// The statements of the body (empty for an EXTERNPROTO).
    pub fn body(&self) -> &'a [Statement] {
        &self.data().body
    }
    /// The declaration's bytes.
    pub fn span(&self) -> Span {
        self.data().span
    }
}

impl std::fmt::Debug for ProtoView<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PROTO {}", self.name())
    }
}
