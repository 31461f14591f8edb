//! Building VRML text programmatically: [`NodeText`] and [`SceneText`] write canonical text
//! that [`crate::parse`] reads back (the result can then be edited losslessly).

use crate::types::{FieldValue, write_value};

/// A value of a [`NodeText`] field.
#[derive(Clone, Debug, PartialEq)]
enum Item {
    Value(String, FieldValue),
    Node(String, Box<NodeText>),
    Nodes(String, Vec<NodeText>),
    Use(String, String),
    Is(String, String),
    Raw(String),
}

/// A node to be written: type, optional DEF name, fields in order.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeText {
    type_name: String,
    def: Option<String>,
    items: Vec<Item>,
}

/// A value that [`NodeText::field`] cannot write: node-valued [`FieldValue`]s hold ids of
/// another document; give nodes with [`NodeText::node`], [`NodeText::nodes`] or
/// [`NodeText::use_def`] instead.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "field '{field}' of {node}: node values must be given as NodeText (node, nodes, use_def), not as node ids"
)]
pub struct WriteError {
    /// The node type.
    pub node: String,
    /// The field.
    pub field: String,
}

impl NodeText {
    /// A node of type `type_name` (a standard type or a PROTO name).
    pub fn new(type_name: &str) -> NodeText {
        NodeText {
            type_name: type_name.to_string(),
            def: None,
            items: Vec::new(),
        }
    }
    /// Gives the node a DEF name.
    pub fn def(mut self, name: &str) -> NodeText {
        self.def = Some(name.to_string());
        self
    }
    /// A field with a typed value (`NULL` and `[]` are fine for node fields).
    pub fn field(mut self, name: &str, value: FieldValue) -> NodeText {
        self.items.push(Item::Value(name.to_string(), value));
        self
    }
    /// An SFNode field holding `node`.
    pub fn node(mut self, name: &str, node: NodeText) -> NodeText {
        self.items
            .push(Item::Node(name.to_string(), Box::new(node)));
        self
    }
    /// An MFNode field holding `nodes`.
    pub fn nodes(mut self, name: &str, nodes: Vec<NodeText>) -> NodeText {
        self.items.push(Item::Nodes(name.to_string(), nodes));
        self
    }
    /// A node field holding `USE def`.
    pub fn use_def(mut self, name: &str, def: &str) -> NodeText {
        self.items
            .push(Item::Use(name.to_string(), def.to_string()));
        self
    }
    /// `name IS proto_field`, inside a PROTO body.
    pub fn is(mut self, name: &str, proto_field: &str) -> NodeText {
        self.items
            .push(Item::Is(name.to_string(), proto_field.to_string()));
        self
    }
    /// A body element written as given (a Script declaration such as `field SFInt32 n 3`).
    pub fn raw(mut self, text: &str) -> NodeText {
        self.items.push(Item::Raw(text.to_string()));
        self
    }

    /// The node as VRML text.
    pub fn to_text(&self) -> Result<String, WriteError> {
        let mut out = String::new();
        self.write(&mut out, 0)?;
        Ok(out)
    }

    fn write(&self, out: &mut String, indent: usize) -> Result<(), WriteError> {
        let pad = |out: &mut String, n: usize| out.push_str(&"  ".repeat(n));
        if let Some(d) = &self.def {
            out.push_str("DEF ");
            out.push_str(d);
            out.push(' ');
        }
        out.push_str(&self.type_name);
        if self.items.is_empty() {
            out.push_str(" { }");
            return Ok(());
        }
        out.push_str(" {\n");
        for item in &self.items {
            pad(out, indent + 1);
            match item {
                Item::Value(name, v) => {
                    out.push_str(name);
                    out.push(' ');
                    if write_value(out, v).is_none() {
                        return Err(WriteError {
                            node: self.type_name.clone(),
                            field: name.clone(),
                        });
                    }
                }
                Item::Node(name, n) => {
                    out.push_str(name);
                    out.push(' ');
                    n.write(out, indent + 1)?;
                }
                Item::Nodes(name, ns) => {
                    out.push_str(name);
                    out.push_str(" [");
                    if ns.is_empty() {
                        out.push_str(" ]");
                    } else {
                        out.push('\n');
                        for n in ns {
                            pad(out, indent + 2);
                            n.write(out, indent + 2)?;
                            out.push('\n');
                        }
                        pad(out, indent + 1);
                        out.push(']');
                    }
                }
                Item::Use(name, d) => {
                    out.push_str(name);
                    out.push_str(" USE ");
                    out.push_str(d);
                }
                Item::Is(name, p) => {
                    out.push_str(name);
                    out.push_str(" IS ");
                    out.push_str(p);
                }
                Item::Raw(t) => out.push_str(t),
            }
            out.push('\n');
        }
        pad(out, indent);
        out.push('}');
        Ok(())
    }
}

/// A whole VRML97 file to be written: PROTO declarations (as text), nodes, ROUTEs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneText {
    comment: Option<String>,
    protos: Vec<String>,
    nodes: Vec<NodeText>,
    routes: Vec<[String; 4]>,
}

impl SceneText {
    /// An empty scene.
    pub fn new() -> SceneText {
        SceneText::default()
    }
    /// A comment line after the header (newlines are turned into further comment lines).
    pub fn comment(mut self, text: &str) -> SceneText {
        self.comment = Some(text.to_string());
        self
    }
    /// A PROTO or EXTERNPROTO declaration, written as given.
    pub fn proto(mut self, text: &str) -> SceneText {
        self.protos.push(text.to_string());
        self
    }
    /// A top-level node.
    pub fn node(mut self, node: NodeText) -> SceneText {
        self.nodes.push(node);
        self
    }
    /// `ROUTE from.event_out TO to.event_in`.
    pub fn route(mut self, from: &str, event_out: &str, to: &str, event_in: &str) -> SceneText {
        self.routes
            .push([from.into(), event_out.into(), to.into(), event_in.into()]);
        self
    }
    /// The file's text, starting with `#VRML V2.0 utf8`.
    pub fn to_text(&self) -> Result<String, WriteError> {
        let mut out = String::from("#VRML V2.0 utf8\n");
        if let Some(c) = &self.comment {
            for line in c.lines() {
                out.push_str("# ");
                out.push_str(line);
                out.push('\n');
            }
        }
        for p in &self.protos {
            out.push_str(p);
            out.push('\n');
        }
        for n in &self.nodes {
            n.write(&mut out, 0)?;
            out.push('\n');
        }
        for [a, b, c, d] in &self.routes {
            out.push_str(&format!("ROUTE {a}.{b} TO {c}.{d}\n"));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::NodeId;

    #[test]
    fn built_text_parses_back() {
        let text = SceneText::new()
            .comment("built\nby a test")
            .node(
                NodeText::new("Transform")
                    .def("T")
                    .field("translation", FieldValue::SFVec3f([1.0, 2.0, 3.5]))
                    .nodes(
                        "children",
                        vec![
                            NodeText::new("Shape").node(
                                "geometry",
                                NodeText::new("IndexedFaceSet")
                                    .node(
                                        "coord",
                                        NodeText::new("Coordinate").def("C").field(
                                            "point",
                                            FieldValue::MFVec3f(vec![[0.0; 3], [1.0, 0.0, 0.0]]),
                                        ),
                                    )
                                    .field("coordIndex", FieldValue::MFInt32(vec![0, 1, 0, -1])),
                            ),
                        ],
                    ),
            )
            .node(
                NodeText::new("CoordinateInterpolator")
                    .def("CI")
                    .field("key", FieldValue::MFFloat(vec![0.0, 1.0])),
            )
            .node(NodeText::new("Script").def("S").raw("field SFNode c USE C"))
            .node(NodeText::new("Shape").use_def("geometry", "G").def("X"))
            .route("CI", "value_changed", "C", "set_point")
            .to_text()
            .unwrap();
        // G is not defined: the text is written, the parser refuses it.
        assert!(crate::parse(&text, "built.wrl").is_err());
        let text = text.replace("USE G", "DEF G Box { }");
        let doc = crate::parse(&text, "built.wrl").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(
            doc.find_def("T").unwrap().field("translation"),
            Some(FieldValue::SFVec3f([1.0, 2.0, 3.5]))
        );
        assert_eq!(doc.routes().count(), 1);
        let err = NodeText::new("Group")
            .field("children", FieldValue::MFNode(vec![NodeId(0)]))
            .to_text()
            .unwrap_err();
        assert_eq!(err.field, "children");
        assert_eq!(
            NodeText::new("Group")
                .field("children", FieldValue::MFNode(vec![]))
                .to_text()
                .unwrap(),
            "Group {\n  children []\n}"
        );
    }
}
