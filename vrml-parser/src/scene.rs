//! The typed scene: DEF/USE resolved to shared nodes and PROTO instances expanded into the
//! standard nodes of their bodies (with IS replaced by the instance's values).

use std::collections::HashMap;

use crate::document::{Document, NodeClass, NodeId, Shape, Statement, Val};
use crate::error::{ErrorKind, ParseError};
use crate::types::FieldValue;

/// One node of a [`Scene`]. Node-valued fields hold ids into [`Scene::nodes`].
#[derive(Clone, Debug, PartialEq)]
pub struct SceneNode {
    /// The standard (or X3D, or unexpanded EXTERNPROTO) node type.
    pub type_name: String,
    /// The DEF name (of the instance, for an expanded PROTO).
    pub def: Option<String>,
    /// The fields that were written (or bound through IS), in order, typed.
    pub fields: Vec<(String, FieldValue)>,
    /// The PROTO this node is the expansion of, if any.
    pub proto: Option<String>,
}

impl SceneNode {
    /// A written field's value.
    pub fn field(&self, name: &str) -> Option<&FieldValue> {
        self.fields.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
}

/// A ROUTE between two scene nodes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneRoute {
    /// Source node.
    pub from: NodeId,
    /// Its eventOut.
    pub from_field: String,
    /// Target node.
    pub to: NodeId,
    /// Its eventIn.
    pub to_field: String,
}

/// A scene in meaning: equal scenes describe the same world, however they were written.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Scene {
    /// Every node; USE shares the DEF's node.
    pub nodes: Vec<SceneNode>,
    /// The top-level nodes.
    pub roots: Vec<NodeId>,
    /// All ROUTEs, those of PROTO bodies once per instance.
    pub routes: Vec<SceneRoute>,
    /// For the node an expanded PROTO instance became (its body's first node), the
    /// instance's interface values in declaration order: written, or the declared
    /// default. What the body binds through IS is in the body's nodes too; what it does
    /// not bind (data a PROTO only carries, as the VRML97 H-Anim `Displacer` carries its
    /// `displacements`) is only here.
    pub interfaces: HashMap<NodeId, Vec<(String, FieldValue)>>,
}

impl Scene {
    /// A node by id.
    pub fn node(&self, id: NodeId) -> &SceneNode {
        &self.nodes[id.0 as usize]
    }

    /// The PROTO interface values of the node an instance became (see
    /// [`Scene::interfaces`]); empty for any other node.
    pub fn interface(&self, id: NodeId) -> &[(String, FieldValue)] {
        self.interfaces.get(&id).map_or(&[], Vec::as_slice)
    }
}

struct Expander<'d> {
    doc: &'d Document,
    scene: Scene,
    max_nodes: usize,
    /// What the scene may still grow by, in estimated heap bytes.
    bytes_left: usize,
    budget: usize,
    depth: usize,
}

/// Node ids already copied (`None`: left out of the scene).
type Memo = HashMap<NodeId, Option<NodeId>>;
type Bindings = HashMap<String, FieldValue>;

/// About what a value holds on the heap, for the scene's byte budget.
fn value_bytes(v: &FieldValue) -> usize {
    use FieldValue as V;
    let each = |n: usize, size: usize| n.saturating_mul(size);
    match v {
        V::MFColor(x) | V::MFVec3f(x) => each(x.len(), 12),
        V::MFFloat(x) => each(x.len(), 4),
        V::MFInt32(x) => each(x.len(), 4),
        V::MFNode(x) => each(x.len(), 4),
        V::MFRotation(x) | V::MFColorRGBA(x) | V::MFVec4f(x) => each(x.len(), 16),
        V::MFString(x) => x.iter().map(|s| s.len() + 24).sum(),
        V::SFString(x) => x.len(),
        V::MFTime(x) | V::MFDouble(x) => each(x.len(), 8),
        V::MFVec2f(x) => each(x.len(), 8),
        V::MFVec2d(x) => each(x.len(), 16),
        V::MFVec3d(x) => each(x.len(), 24),
        V::MFVec4d(x) => each(x.len(), 32),
        V::MFMatrix3f(x) => each(x.len(), 36),
        V::MFMatrix3d(x) => each(x.len(), 72),
        V::MFMatrix4f(x) => each(x.len(), 64),
        V::MFMatrix4d(x) => each(x.len(), 128),
        V::MFBool(x) => x.len(),
        V::SFImage(i) => each(i.pixels.len(), 4),
        V::MFImage(x) => x.iter().map(|i| each(i.pixels.len(), 4) + 40).sum(),
        _ => 0,
    }
}

impl Document {
    /// Builds the typed scene: DEF/USE resolved, PROTO instances expanded. EXTERNPROTO
    /// instances are expanded from the file [`Document::resolve`] loaded for them; without
    /// it they stay as nodes of their declared type, since the parser fetches nothing. An
    /// Inline that [`Document::resolve`] loaded holds its file's root nodes in a `children`
    /// field. Left out: what lenient mode read past ([`Document::warnings`]: unknown node
    /// types and fields, nodes in a wrong role, bad IS, USEs and ROUTEs of unknown names) and,
    /// after [`Document::resolve`], the Inlines and EXTERNPROTO instances whose file could not
    /// be loaded.
    ///
    /// Fails when the expansion would exceed [`crate::Limits::max_scene_nodes`] or the byte
    /// budget of [`crate::Limits::max_scene_bytes`], both checked as the scene grows, so that
    /// PROTOs instantiating PROTOs (a doubling chain) fail within their budget, not after
    /// exhausting memory.
    pub fn scene(&self) -> Result<Scene, ParseError> {
        let budget = self
            .limits
            .max_scene_bytes
            .max(self.text.len().saturating_mul(32));
        let mut ex = Expander {
            doc: self,
            scene: Scene::default(),
            max_nodes: self.limits.max_scene_nodes,
            bytes_left: budget,
            budget,
            depth: 0,
        };
        let roots = ex.document_roots(self).map_err(|e| self.xml_position(e))?;
        ex.scene.roots = roots;
        Ok(ex.scene)
    }

    /// Whether the document was read from the X3D XML encoding (ISO/IEC 19776-1): its
    /// [`Document::text`] is then the classic transcoding, while every error and warning
    /// names the XML file's lines and columns.
    pub fn is_xml(&self) -> bool {
        self.xml.is_some()
    }

    /// An error at an offset of this document's text, placed at the XML line and column it
    /// came from (for documents read from XML).
    fn xml_position(&self, mut e: ParseError) -> ParseError {
        if let Some(x) = self.xml.as_ref().filter(|_| e.file == self.file) {
            let at = x.xml_offset(e.offset);
            (e.line, e.column) = crate::line_col(&x.text, at);
            e.offset = at;
        }
        e
    }
}

impl<'d> Expander<'d> {
    fn err(&self, at: usize, what: &str) -> ParseError {
        ParseError::at(
            &self.doc.text,
            &self.doc.file,
            at,
            ErrorKind::TooDeep,
            what,
            "more",
        )
    }

    /// Charges `bytes` to the budget; an error at `at` once it is spent.
    fn charge(&mut self, bytes: usize, at: usize) -> Result<(), ParseError> {
        match self.bytes_left.checked_sub(bytes) {
            Some(left) => {
                self.bytes_left = left;
                Ok(())
            }
            None => Err(self.err(
                at,
                &format!(
                    "a scene of at most {} bytes after PROTO expansion (Limits::max_scene_bytes)",
                    self.budget
                ),
            )),
        }
    }

    /// The root nodes of a whole document (the top-level file or an inlined one), its ROUTEs
    /// added; `doc` becomes the document being copied for the duration.
    fn document_roots(&mut self, doc: &'d Document) -> Result<Vec<NodeId>, ParseError> {
        let outer = std::mem::replace(&mut self.doc, doc);
        let mut memo = Memo::new();
        let bindings = Bindings::new();
        let mut roots = Vec::new();
        let mut r = Ok(());
        for s in &doc.statements {
            if let Statement::Node(n) = s {
                if doc.omit.contains(&n.span.start) {
                    continue;
                }
                match self.copy(n.node, &mut memo, &bindings) {
                    Ok(Some(id)) => roots.push(id),
                    Ok(None) => {}
                    Err(e) => {
                        r = Err(e);
                        break;
                    }
                }
            }
        }
        if r.is_ok() {
            for (i, route) in doc.routes.iter().enumerate() {
                if route.in_proto.is_none() {
                    self.route(i, &memo);
                }
            }
        }
        self.doc = outer;
        r.map(|()| roots)
    }

    fn route(&mut self, r: usize, memo: &Memo) {
        let r = &self.doc.routes[r];
        if r.dropped {
            return;
        }
        if let (Some(f), Some(t)) = (r.from_node, r.to_node)
            && let (Some(&Some(f)), Some(&Some(t))) = (memo.get(&f), memo.get(&t))
        {
            self.scene.routes.push(SceneRoute {
                from: f,
                from_field: r.from.1.clone(),
                to: t,
                to_field: r.to.1.clone(),
            });
        }
    }

    /// A node value copied into the scene; the nodes left out are dropped from it.
    fn value(
        &mut self,
        v: FieldValue,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<FieldValue, ParseError> {
        Ok(match v {
            FieldValue::SFNode(Some(n)) => FieldValue::SFNode(self.copy(n, memo, b)?),
            FieldValue::MFNode(ns) => {
                let mut out = Vec::with_capacity(ns.len());
                for n in ns {
                    out.extend(self.copy(n, memo, b)?);
                }
                FieldValue::MFNode(out)
            }
            v => v,
        })
    }

    fn copy(
        &mut self,
        n: NodeId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<Option<NodeId>, ParseError> {
        crate::with_stack(|| self.copy_inner(n, memo, b))
    }

    fn copy_inner(
        &mut self,
        n: NodeId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<Option<NodeId>, ParseError> {
        if let Some(&done) = memo.get(&n) {
            return Ok(done);
        }
        let doc = self.doc;
        let d = doc.data(n);
        if self.scene.nodes.len() >= self.max_nodes {
            return Err(self.err(
                d.span.start,
                &format!(
                    "a scene of at most {} nodes after PROTO expansion",
                    self.max_nodes
                ),
            ));
        }
        // Every visit costs, even of a node left out, so that work is bounded too.
        self.charge(
            std::mem::size_of::<SceneNode>() + d.type_name.len() + 16,
            d.span.start,
        )?;
        self.depth += 1;
        if self.depth > 4 * doc.limits.max_depth {
            return Err(self.err(d.span.start, "PROTO expansion nested less deep"));
        }
        let r = match d.class {
            NodeClass::Unknown => {
                memo.insert(n, None);
                Ok(None)
            }
            NodeClass::Proto(p) if doc.protos[p.0 as usize].external => {
                if doc.externals.proto_missing(p) {
                    memo.insert(n, None);
                    Ok(None)
                } else if let Some((ext, ep)) = doc.externals.protos.get(&p) {
                    self.instance(n, p, Some((ext, *ep)), memo, b)
                } else {
                    self.plain(n, memo, b)
                }
            }
            NodeClass::Proto(p) => self.instance(n, p, None, memo, b),
            NodeClass::Standard(spec) if spec.name == "Inline" => {
                if doc.externals.inline_missing(n) {
                    memo.insert(n, None);
                    Ok(None)
                } else if let Some(inl) = doc.externals.inlines.get(&n) {
                    let id = self.plain(n, memo, b)?;
                    if let Some(id) = id {
                        let roots = self.document_roots(inl)?;
                        self.charge(roots.len() * 4 + 40, d.span.start)?;
                        let node = &mut self.scene.nodes[id.0 as usize];
                        node.fields.retain(|(f, _)| f != "children");
                        node.fields
                            .push(("children".to_string(), FieldValue::MFNode(roots)));
                    }
                    Ok(id)
                } else {
                    self.plain(n, memo, b)
                }
            }
            NodeClass::Standard(_) => self.plain(n, memo, b),
        };
        self.depth -= 1;
        r
    }

    /// A node copied as it is (its fields' nodes copied in turn).
    fn plain(
        &mut self,
        n: NodeId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<Option<NodeId>, ParseError> {
        let d = self.doc.data(n);
        let id = NodeId(self.scene.nodes.len() as u32);
        self.scene.nodes.push(SceneNode {
            type_name: d.type_name.clone(),
            def: d.def.clone(),
            fields: Vec::new(),
            proto: None,
        });
        memo.insert(n, Some(id));
        let fields = self.fields(n, memo, b)?;
        self.scene.nodes[id.0 as usize].fields = fields;
        Ok(Some(id))
    }

    /// The written (or IS-bound) fields of a document node, typed, nodes copied; what lenient
    /// mode read past is left out.
    fn fields(
        &mut self,
        n: NodeId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<Vec<(String, FieldValue)>, ParseError> {
        let doc = self.doc;
        let d = doc.data(n);
        let mut out = Vec::new();
        for f in &d.fields {
            if f.dropped {
                continue;
            }
            let v = match &f.val {
                Val::Is { target, .. } => match b.get(target) {
                    Some(v) => v.clone(),
                    None => continue,
                },
                Val::Absent => continue,
                Val::Value { shape, .. } => {
                    if !f.access.has_value() {
                        continue;
                    }
                    let v = match shape {
                        Shape::Nodes { items, bracketed }
                            if items.iter().any(|i| doc.omit.contains(&i.span.start)) =>
                        {
                            let kept = Shape::Nodes {
                                items: items
                                    .iter()
                                    .filter(|i| !doc.omit.contains(&i.span.start))
                                    .copied()
                                    .collect(),
                                bracketed: *bracketed,
                            };
                            doc.decode(f.ty, &kept)
                        }
                        _ => doc.take_decoded(f.ty, shape),
                    };
                    self.value(v, memo, b)?
                }
            };
            self.charge(
                value_bytes(&v) + f.name.len() + std::mem::size_of::<(String, FieldValue)>(),
                f.span.start,
            )?;
            out.push((f.name.clone(), v));
        }
        Ok(out)
    }

    /// A PROTO instance: its values bound in the instance's own document, its body copied
    /// from the PROTO's (for a resolved EXTERNPROTO, from the file that defines it).
    fn instance(
        &mut self,
        n: NodeId,
        p: crate::document::ProtoId,
        external: Option<(&'d Document, crate::document::ProtoId)>,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<Option<NodeId>, ParseError> {
        let doc = self.doc;
        let d = doc.data(n);
        let (body_doc, bp) = external.unwrap_or((doc, p));
        let proto = &body_doc.protos[bp.0 as usize];
        // The instance's values, in the instance's own context.
        let mut bindings = Bindings::new();
        let written = self.fields(n, memo, b)?;
        let declared = &doc.protos[p.0 as usize].interface;
        for f in &proto.interface {
            let same_type = |(name, v): &&(String, FieldValue)| {
                *name == f.name && v.field_type() == f.ty
                    // A resolved EXTERNPROTO's declaration must agree with its definition.
                    && declared.iter().any(|x| x.name == f.name && x.ty == f.ty)
            };
            if let Some((_, v)) = written.iter().find(same_type) {
                bindings.insert(f.name.clone(), v.clone());
            } else if let Val::Value { shape, .. } = &f.val
                && f.access.has_value()
            {
                let v = body_doc.decode(f.ty, shape);
                let mut own = Memo::new();
                self.doc = body_doc;
                let v = self.value(v, &mut own, &Bindings::new());
                self.doc = doc;
                bindings.insert(f.name.clone(), v?);
            }
        }
        let mut inner = Memo::new();
        let mut root = None;
        self.doc = body_doc;
        let mut r = Ok(());
        for s in &proto.body {
            if let Statement::Node(ns) = s {
                if body_doc.omit.contains(&ns.span.start) {
                    continue;
                }
                match self.copy(ns.node, &mut inner, &bindings) {
                    Ok(id) => {
                        if root.is_none() {
                            // The first node is the instance (or, left out, leaves it out).
                            root = Some(id);
                        }
                    }
                    Err(e) => {
                        r = Err(e);
                        break;
                    }
                }
            }
        }
        if r.is_ok() {
            for (i, route) in body_doc.routes.iter().enumerate() {
                if route.body_of == Some(bp) {
                    self.route(i, &inner);
                }
            }
        }
        self.doc = doc;
        r?;
        let root = root.flatten();
        memo.insert(n, root);
        if let Some(root) = root
            && !self.scene.interfaces.contains_key(&root)
        {
            let mut values = Vec::new();
            for f in &proto.interface {
                if let Some(v) = bindings.get(&f.name) {
                    self.charge(
                        value_bytes(v) + f.name.len() + std::mem::size_of::<(String, FieldValue)>(),
                        d.span.start,
                    )?;
                    values.push((f.name.clone(), v.clone()));
                }
            }
            self.scene.interfaces.insert(root, values);
        }
        if let Some(root) = root {
            let node = &mut self.scene.nodes[root.0 as usize];
            if node.proto.is_none() {
                node.proto = Some(proto.name.clone());
            }
            if d.def.is_some() {
                node.def = d.def.clone();
            }
        }
        Ok(root)
    }
}
