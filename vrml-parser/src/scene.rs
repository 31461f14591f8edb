//! The typed scene: DEF/USE resolved to shared nodes and PROTO instances expanded into the
//! standard nodes of their bodies (with IS replaced by the instance's values).

use std::collections::HashMap;

use crate::document::{Document, NodeClass, NodeId, Statement, Val};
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
}

impl Scene {
    /// A node by id.
    pub fn node(&self, id: NodeId) -> &SceneNode {
        &self.nodes[id.0 as usize]
    }
}

struct Expander<'d> {
    doc: &'d Document,
    scene: Scene,
    max_nodes: usize,
    depth: usize,
}

type Memo = HashMap<NodeId, NodeId>;
type Bindings = HashMap<String, FieldValue>;

impl Document {
    /// Builds the typed scene: DEF/USE resolved, PROTO instances expanded (EXTERNPROTO
    /// instances stay as nodes of their declared type, since nothing is fetched). Fails only
    /// when the expansion would exceed [`crate::Limits::max_scene_nodes`].
    pub fn scene(&self) -> Result<Scene, ParseError> {
        let mut ex = Expander {
            doc: self,
            scene: Scene::default(),
            max_nodes: self.limits.max_scene_nodes,
            depth: 0,
        };
        let mut memo = Memo::new();
        let bindings = Bindings::new();
        for s in &self.statements {
            if let Statement::Node(n) = s {
                let id = ex.copy(n.node, &mut memo, &bindings)?;
                ex.scene.roots.push(id);
            }
        }
        for (i, r) in self.routes.iter().enumerate() {
            if r.in_proto.is_none() {
                ex.route(i, &memo);
            }
        }
        Ok(ex.scene)
    }
}

impl Expander<'_> {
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

    fn route(&mut self, r: usize, memo: &Memo) {
        let r = &self.doc.routes[r];
        if let (Some(f), Some(t)) = (r.from_node, r.to_node)
            && let (Some(&f), Some(&t)) = (memo.get(&f), memo.get(&t))
        {
            self.scene.routes.push(SceneRoute {
                from: f,
                from_field: r.from.1.clone(),
                to: t,
                to_field: r.to.1.clone(),
            });
        }
    }

    fn value(
        &mut self,
        v: FieldValue,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<FieldValue, ParseError> {
        Ok(match v {
            FieldValue::SFNode(Some(n)) => FieldValue::SFNode(Some(self.copy(n, memo, b)?)),
            FieldValue::MFNode(ns) => {
                let mut out = Vec::with_capacity(ns.len());
                for n in ns {
                    out.push(self.copy(n, memo, b)?);
                }
                FieldValue::MFNode(out)
            }
            v => v,
        })
    }

    fn copy(&mut self, n: NodeId, memo: &mut Memo, b: &Bindings) -> Result<NodeId, ParseError> {
        crate::with_stack(|| self.copy_inner(n, memo, b))
    }

    fn copy_inner(
        &mut self,
        n: NodeId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<NodeId, ParseError> {
        if let Some(&done) = memo.get(&n) {
            return Ok(done);
        }
        let d = self.doc.data(n);
        if self.scene.nodes.len() >= self.max_nodes {
            return Err(self.err(
                d.span.start,
                &format!(
                    "a scene of at most {} nodes after PROTO expansion",
                    self.max_nodes
                ),
            ));
        }
        self.depth += 1;
        if self.depth > 4 * self.doc.limits.max_depth {
            return Err(self.err(d.span.start, "PROTO expansion nested less deep"));
        }
        let r = match d.class {
            NodeClass::Proto(p) if !self.doc.protos[p.0 as usize].external => {
                self.instance(n, p, memo, b)
            }
            _ => {
                let id = NodeId(self.scene.nodes.len() as u32);
                self.scene.nodes.push(SceneNode {
                    type_name: d.type_name.clone(),
                    def: d.def.clone(),
                    fields: Vec::new(),
                    proto: None,
                });
                memo.insert(n, id);
                let fields = self.fields(n, memo, b)?;
                self.scene.nodes[id.0 as usize].fields = fields;
                Ok(id)
            }
        };
        self.depth -= 1;
        r
    }

    /// The written (or IS-bound) fields of a document node, typed, nodes copied.
    fn fields(
        &mut self,
        n: NodeId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<Vec<(String, FieldValue)>, ParseError> {
        let d = self.doc.data(n);
        let mut out = Vec::new();
        for f in &d.fields {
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
                    let v = self.doc.decode(f.ty, shape);
                    self.value(v, memo, b)?
                }
            };
            out.push((f.name.clone(), v));
        }
        Ok(out)
    }

    fn instance(
        &mut self,
        n: NodeId,
        p: crate::document::ProtoId,
        memo: &mut Memo,
        b: &Bindings,
    ) -> Result<NodeId, ParseError> {
        let doc = self.doc;
        let d = doc.data(n);
        let proto = &doc.protos[p.0 as usize];
        // The instance's values, in the instance's own context.
        let mut bindings = Bindings::new();
        let written = self.fields(n, memo, b)?;
        for f in &proto.interface {
            if let Some((_, v)) = written.iter().find(|(name, _)| *name == f.name) {
                bindings.insert(f.name.clone(), v.clone());
            } else if let Val::Value { shape, .. } = &f.val
                && f.access.has_value()
            {
                let v = doc.decode(f.ty, shape);
                let mut own = Memo::new();
                let v = self.value(v, &mut own, &Bindings::new())?;
                bindings.insert(f.name.clone(), v);
            }
        }
        let mut inner = Memo::new();
        let mut root = None;
        for s in &proto.body {
            if let Statement::Node(ns) = s {
                let id = self.copy(ns.node, &mut inner, &bindings)?;
                if root.is_none() {
                    root = Some(id);
                }
            }
        }
        for (i, r) in doc.routes.iter().enumerate() {
            if r.body_of == Some(p) {
                self.route(i, &inner);
            }
        }
        let root = root.expect("a PROTO body has a node (checked by the parser)");
        memo.insert(n, root);
        let node = &mut self.scene.nodes[root.0 as usize];
        if node.proto.is_none() {
            node.proto = Some(proto.name.clone());
        }
        if d.def.is_some() {
            node.def = d.def.clone();
        }
        Ok(root)
    }
}
