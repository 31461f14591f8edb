//! A generator of valid VRML97 scenes for property tests.
//!
//! proptest draws a tape of random numbers; [`render`] turns any tape into a valid scene, so
//! shrinking the tape shrinks the scene. Scenes use every standard node type (each one has a
//! place it may appear: a children list or a typed node slot), values of every VRML97 field
//! type in several spellings, Script interface declarations of every type, PROTOs whose
//! bodies map their interface with IS, DEF/USE, and ROUTEs whose ends match in kind and type.

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One field of a node type, as the catalogue gives it.
#[derive(Debug, Clone)]
pub struct FieldDef {
    pub name: String,
    /// `field`, `exposedField`, `eventIn` or `eventOut`.
    pub access: &'static str,
    /// A VRML97 field type name (`SFVec3f`).
    pub ty: &'static str,
}

#[derive(Debug, Clone)]
pub struct NodeDef {
    pub name: String,
    pub fields: Vec<FieldDef>,
}

/// The 20 VRML97 field types.
pub const FIELD_TYPES: &[&str] = &[
    "SFBool",
    "SFColor",
    "SFFloat",
    "SFImage",
    "SFInt32",
    "SFNode",
    "SFRotation",
    "SFString",
    "SFTime",
    "SFVec2f",
    "SFVec3f",
    "MFColor",
    "MFFloat",
    "MFInt32",
    "MFNode",
    "MFRotation",
    "MFString",
    "MFTime",
    "MFVec2f",
    "MFVec3f",
];

/// Node types that may stand in a grouping node's `children` (ISO/IEC 14772-1 4.6.5).
pub const CHILDREN: &[&str] = &[
    "Anchor",
    "Background",
    "Billboard",
    "Collision",
    "ColorInterpolator",
    "CoordinateInterpolator",
    "CylinderSensor",
    "DirectionalLight",
    "Fog",
    "Group",
    "Inline",
    "LOD",
    "NavigationInfo",
    "NormalInterpolator",
    "OrientationInterpolator",
    "PlaneSensor",
    "PointLight",
    "PositionInterpolator",
    "ProximitySensor",
    "ScalarInterpolator",
    "Script",
    "Shape",
    "Sound",
    "SphereSensor",
    "SpotLight",
    "Switch",
    "TimeSensor",
    "TouchSensor",
    "Transform",
    "Viewpoint",
    "VisibilitySensor",
    "WorldInfo",
];

const GEOMETRY: &[&str] = &[
    "Box",
    "Cone",
    "Cylinder",
    "ElevationGrid",
    "Extrusion",
    "IndexedFaceSet",
    "IndexedLineSet",
    "PointSet",
    "Sphere",
    "Text",
];
const TEXTURES: &[&str] = &["ImageTexture", "MovieTexture", "PixelTexture"];

/// The node types an SFNode/MFNode field of a standard node may hold. `None`: children nodes.
fn slot(node: &str, field: &str) -> Option<&'static [&'static str]> {
    Some(match (node, field) {
        ("Shape", "appearance") => &["Appearance"],
        ("Shape", "geometry") => GEOMETRY,
        ("Appearance", "material") => &["Material"],
        ("Appearance", "texture") => TEXTURES,
        ("Appearance", "textureTransform") => &["TextureTransform"],
        (_, "coord") => &["Coordinate"],
        (_, "color") => &["Color"],
        (_, "normal") => &["Normal"],
        (_, "texCoord") => &["TextureCoordinate"],
        ("Text", "fontStyle") => &["FontStyle"],
        ("Sound", "source") => &["AudioClip", "MovieTexture"],
        _ => return None,
    })
}

/// Every node type the generator can produce, to check it covers the catalogue.
pub fn reachable_types() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = CHILDREN.to_vec();
    v.extend_from_slice(GEOMETRY);
    v.extend_from_slice(TEXTURES);
    v.extend_from_slice(&[
        "Appearance",
        "Material",
        "TextureTransform",
        "Coordinate",
        "Color",
        "Normal",
        "TextureCoordinate",
        "FontStyle",
        "AudioClip",
    ]);
    v.sort_unstable();
    v.dedup();
    v
}

/// A finite source of choices; past its end it answers 0, so every tape renders.
pub struct Tape<'a> {
    data: &'a [u32],
    pos: usize,
}

impl<'a> Tape<'a> {
    pub fn new(data: &'a [u32]) -> Self {
        Tape { data, pos: 0 }
    }
    fn next(&mut self) -> u32 {
        let v = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        v
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { self.next() as usize % n }
    }
    fn chance(&mut self, percent: u32) -> bool {
        self.next() % 100 < percent
    }
    fn pick<'b, T>(&mut self, items: &'b [T]) -> &'b T {
        &items[self.below(items.len())]
    }
}

/// A node that got a DEF name: what ROUTEs can use.
#[derive(Debug, Clone)]
struct Defined {
    name: String,
    fields: Vec<FieldDef>,
    children_ok: bool,
}

struct Gen<'c, 't> {
    catalogue: &'c BTreeMap<String, NodeDef>,
    /// Declared PROTOs and the standard type each one wraps.
    protos: Vec<(NodeDef, &'static str)>,
    tape: Tape<'t>,
    out: String,
    defs: Vec<Defined>,
    next_def: usize,
    budget: usize,
}

/// Renders the scene a tape describes.
pub fn render(catalogue: &[NodeDef], tape: &[u32]) -> String {
    render_with_focus(catalogue, tape, None)
}

/// Renders a scene that also holds a node of type `focus`, in a place where that type may
/// stand (so that a fixed set of scenes covers every node type).
pub fn render_with_focus(catalogue: &[NodeDef], tape: &[u32], focus: Option<&str>) -> String {
    let catalogue: BTreeMap<String, NodeDef> = catalogue
        .iter()
        .map(|n| (n.name.clone(), n.clone()))
        .collect();
    let mut g = Gen {
        catalogue: &catalogue,
        protos: Vec::new(),
        tape: Tape::new(tape),
        out: String::new(),
        defs: Vec::new(),
        next_def: 0,
        budget: 60,
    };
    g.out.push_str("#VRML V2.0 utf8\n");
    if g.tape.chance(50) {
        g.out.push_str("# generated by spec-tests\n");
    }
    let protos = g.tape.below(3);
    for _ in 0..protos {
        g.proto();
    }
    if let Some(ty) = focus {
        g.focus(ty);
        g.out.push('\n');
    }
    let roots = 1 + g.tape.below(4);
    for _ in 0..roots {
        g.child_node(0);
        g.out.push('\n');
    }
    let routes = g.tape.below(5);
    for _ in 0..routes {
        g.route();
    }
    g.out
}

impl Gen<'_, '_> {
    fn ws(&mut self) {
        // Spacing the pretty printer must not depend on: spaces, tabs, newlines, commas, comments.
        let s = *self
            .tape
            .pick(&[" ", " ", " ", "\n  ", "\t", " , ", "  # c\n "]);
        self.out.push_str(s);
    }

    fn def_name(&mut self) -> String {
        self.next_def += 1;
        // IdRestChars allow '-' and '+' after the first character.
        let style = self.tape.below(3);
        match style {
            0 => format!("N{}", self.next_def),
            1 => format!("node_{}-x", self.next_def),
            _ => format!("Def{}+", self.next_def),
        }
    }

    /// `ty` wrapped in the nodes that give it a place: Shape for geometry and appearance,
    /// IndexedFaceSet for its property nodes, Text for FontStyle, Sound for AudioClip.
    fn focus(&mut self, ty: &str) {
        let (open, close) = match ty {
            t if CHILDREN.contains(&t) => ("", ""),
            t if GEOMETRY.contains(&t) => ("Shape { geometry ", " }"),
            "Appearance" => ("Shape { appearance ", " }"),
            "Material" => ("Shape { appearance Appearance { material ", " } }"),
            "TextureTransform" => ("Shape { appearance Appearance { textureTransform ", " } }"),
            t if TEXTURES.contains(&t) => ("Shape { appearance Appearance { texture ", " } }"),
            "Coordinate" => ("Shape { geometry IndexedFaceSet { coord ", " } }"),
            "Color" => ("Shape { geometry IndexedFaceSet { color ", " } }"),
            "Normal" => ("Shape { geometry IndexedFaceSet { normal ", " } }"),
            "TextureCoordinate" => ("Shape { geometry IndexedFaceSet { texCoord ", " } }"),
            "FontStyle" => ("Shape { geometry Text { fontStyle ", " } }"),
            "AudioClip" => ("Sound { source ", " }"),
            other => panic!("no place for a {other} node"),
        };
        self.out.push_str(open);
        self.standard_node(ty, 1, CHILDREN.contains(&ty));
        self.out.push_str(close);
    }

    /// A node that may stand among children: a standard children node, a PROTO instance, or a
    /// USE of a children node defined before.
    fn child_node(&mut self, depth: usize) {
        let usable: Vec<usize> = (0..self.defs.len())
            .filter(|&i| self.defs[i].children_ok)
            .collect();
        if !usable.is_empty() && self.tape.chance(15) {
            let i = *self.tape.pick(&usable);
            let name = self.defs[i].name.clone();
            let _ = write!(self.out, "USE {name}");
            return;
        }
        if !self.protos.is_empty() && self.tape.chance(20) {
            let p = self.tape.below(self.protos.len());
            let (proto, base) = self.protos[p].clone();
            self.instance(&proto, base, depth, true);
            return;
        }
        let ty = *self.tape.pick(CHILDREN);
        self.standard_node(ty, depth, true);
    }

    /// Writes `DEF name ` or nothing. The caller adds the definition once the node is
    /// complete, so that no USE inside a node names the node itself (a cycle).
    fn maybe_def(&mut self, fields: &[FieldDef], children_ok: bool) -> Option<Defined> {
        if self.tape.chance(35) {
            let name = self.def_name();
            let _ = write!(self.out, "DEF {name} ");
            Some(Defined {
                name,
                fields: fields.to_vec(),
                children_ok,
            })
        } else {
            None
        }
    }

    fn standard_node(&mut self, ty: &str, depth: usize, children_ok: bool) {
        self.budget = self.budget.saturating_sub(1);
        let def = self.catalogue[ty].clone();
        if ty == "Script" {
            return self.script(depth, children_ok);
        }
        let defined = self.maybe_def(&def.fields, children_ok);
        let _ = write!(self.out, "{ty} {{");
        let valued: Vec<&FieldDef> = def
            .fields
            .iter()
            .filter(|f| f.access == "field" || f.access == "exposedField")
            .collect();
        let count = self.tape.below(valued.len().min(6) + 1);
        let mut used = Vec::new();
        for _ in 0..count {
            let f = (*self.tape.pick(&valued)).clone();
            if used.contains(&f.name) {
                continue;
            }
            used.push(f.name.clone());
            self.ws();
            let _ = write!(self.out, "{}", f.name);
            self.ws();
            self.value_for(ty, &f, depth);
        }
        self.ws();
        self.out.push('}');
        self.defs.extend(defined);
    }

    /// A Script declares fields of every type it likes, plus events.
    fn script(&mut self, depth: usize, children_ok: bool) {
        let mut fields = vec![FieldDef {
            name: "url".into(),
            access: "exposedField",
            ty: "MFString",
        }];
        let n = self.tape.below(5);
        for i in 0..n {
            let ty = *self.tape.pick(FIELD_TYPES);
            let access = *self.tape.pick(&["field", "eventIn", "eventOut"]);
            fields.push(FieldDef {
                name: format!("f{i}"),
                access,
                ty,
            });
        }
        let defined = self.maybe_def(&fields, children_ok);
        self.out.push_str("Script {");
        for f in fields.iter().skip(1) {
            self.ws();
            let _ = write!(self.out, "{} {} {}", f.access, f.ty, f.name);
            if f.access == "field" {
                self.out.push(' ');
                self.value(f.ty, None, depth);
            }
        }
        if self.tape.chance(50) {
            self.ws();
            self.out
                .push_str("url \"javascript: function initialize() { }\"");
        }
        if self.tape.chance(30) {
            self.ws();
            self.out.push_str("mustEvaluate TRUE directOutput FALSE");
        }
        self.ws();
        self.out.push('}');
        self.defs.extend(defined);
    }

    fn value_for(&mut self, node: &str, f: &FieldDef, depth: usize) {
        self.value(f.ty, Some((node, f.name.as_str())), depth)
    }

    fn value(&mut self, ty: &str, owner: Option<(&str, &str)>, depth: usize) {
        if let Some(sf) = ty.strip_prefix("MF") {
            let sf = format!("SF{sf}");
            let n = if ty == "MFNode" && (depth > 3 || self.budget == 0) {
                0
            } else {
                self.tape.below(4)
            };
            if n == 1 && self.tape.chance(40) {
                // A single MF value may go without brackets.
                return self.single_in(&sf, owner, depth, true);
            }
            self.out.push('[');
            for i in 0..n {
                if i > 0 {
                    self.ws();
                } else {
                    self.out.push(' ');
                }
                self.single_in(&sf, owner, depth, true);
            }
            self.out.push_str(" ]");
        } else {
            self.single(ty, owner, depth)
        }
    }

    fn single(&mut self, ty: &str, owner: Option<(&str, &str)>, depth: usize) {
        self.single_in(ty, owner, depth, false)
    }

    /// One value; `in_mf` when it is an item of an MF list (where NULL is not a node).
    fn single_in(&mut self, ty: &str, owner: Option<(&str, &str)>, depth: usize, in_mf: bool) {
        match ty {
            "SFBool" => {
                let b = if self.tape.chance(50) {
                    "TRUE"
                } else {
                    "FALSE"
                };
                self.out.push_str(b);
            }
            "SFInt32" => self.int(),
            "SFFloat" | "SFTime" => self.float(),
            "SFVec2f" => self.floats(2),
            "SFVec3f" | "SFColor" => self.floats(3),
            "SFRotation" => {
                let axis = *self
                    .tape
                    .pick(&["0 1 0", "1 0 0", "0 0 1", "0.6 0.8 0", "0 -0.6 0.8"]);
                let _ = write!(self.out, "{axis} ");
                self.float();
            }
            "SFString" => self.string(),
            "SFImage" => self.image(),
            "SFNode" => self.node_value(owner, depth, in_mf),
            other => unreachable!("not a VRML97 single type: {other}"),
        }
    }

    fn int(&mut self) {
        let v = self.tape.below(12) as i64 - 1;
        if v >= 0 && self.tape.chance(15) {
            let _ = write!(self.out, "0x{v:X}");
        } else {
            let _ = write!(self.out, "{v}");
        }
    }

    /// A number in (0, 1] in one of the spellings the grammar allows.
    fn float(&mut self) {
        let k = 1 + self.tape.below(1000) as u32;
        let v = k as f64 / 1000.0;
        match self.tape.below(5) {
            0 => {
                let _ = write!(self.out, "{v}");
            }
            1 => {
                let _ = write!(self.out, "{v:.3}");
            }
            2 => {
                let _ = write!(self.out, "{}e-3", k);
            }
            3 => {
                let s = format!("{v}");
                let s = s.strip_prefix('0').unwrap_or(&s).to_string();
                self.out.push_str(&s);
            }
            _ => {
                let _ = write!(self.out, "+{:E}", v);
            }
        }
    }

    fn floats(&mut self, n: usize) {
        for i in 0..n {
            if i > 0 {
                self.out.push(' ');
            }
            self.float();
        }
    }

    fn string(&mut self) {
        let s = *self.tape.pick(&[
            "",
            "hello",
            "a \\\"quoted\\\" word",
            "back\\\\slash",
            "two\nlines",
            "ünïcödé",
            "# not a comment",
        ]);
        let _ = write!(self.out, "\"{s}\"");
    }

    fn image(&mut self) {
        let w = self.tape.below(3);
        let h = self.tape.below(3);
        let c = 1 + self.tape.below(4);
        let _ = write!(self.out, "{w} {h} {c}");
        for _ in 0..w * h {
            let px = self.tape.next() & ((1u64 << (8 * c)) - 1) as u32;
            if self.tape.chance(50) {
                let _ = write!(self.out, " 0x{px:0width$X}", width = 2 * c);
            } else {
                let _ = write!(self.out, " {px}");
            }
        }
    }

    fn node_value(&mut self, owner: Option<(&str, &str)>, depth: usize, in_mf: bool) {
        if !in_mf && (depth > 3 || self.budget == 0 || self.tape.chance(10)) {
            self.out.push_str("NULL");
            return;
        }
        match owner.and_then(|(n, f)| slot(n, f)) {
            Some(types) => {
                let ty = *self.tape.pick(types);
                self.standard_node(ty, depth + 1, false);
            }
            None => match owner {
                // A children field (children, choice, level, proxy) or a Script's/PROTO's own node field.
                Some((_, "children" | "choice" | "level" | "proxy")) | None => {
                    self.child_node(depth + 1)
                }
                // Node slots this generator does not fill (none are left in VRML97).
                Some(_) if !in_mf => self.out.push_str("NULL"),
                Some(_) => self.child_node(depth + 1),
            },
        }
    }

    /// `PROTO Pk [ interface ] { T { f IS f ... } }`: an interface taken from a children node
    /// type T, so every field type T has appears in an interface and is mapped with IS.
    fn proto(&mut self) {
        let name = format!("Proto{}", self.protos.len());
        // Script's interface is its own declarations, not a fixed field list.
        let base = match *self.tape.pick(CHILDREN) {
            "Script" => "Transform",
            t => t,
        };
        let def = self.catalogue[base].clone();
        let count = 1 + self.tape.below(def.fields.len().min(5));
        let mut iface: Vec<FieldDef> = Vec::new();
        for _ in 0..count {
            let f = self.tape.pick(&def.fields).clone();
            if iface.iter().any(|g| g.name == f.name) {
                continue;
            }
            iface.push(f);
        }
        let _ = write!(self.out, "PROTO {name} [");
        for f in &iface {
            self.out.push_str("\n  ");
            let _ = write!(self.out, "{} {} {}", f.access, f.ty, f.name);
            if f.access == "field" || f.access == "exposedField" {
                self.out.push(' ');
                // Defaults are written before the body: no DEFs there may leak into the scene.
                let saved = self.defs.len();
                self.value(f.ty, Some((base, f.name.as_str())), 3);
                self.defs.truncate(saved);
            }
        }
        let _ = write!(self.out, "\n] {{\n  {base} {{");
        for f in &iface {
            let _ = write!(self.out, " {} IS {}", f.name, f.name);
        }
        self.out.push_str(" }\n}\n");
        self.protos.push((
            NodeDef {
                name,
                fields: iface,
            },
            base,
        ));
    }

    fn instance(&mut self, proto: &NodeDef, base: &str, depth: usize, children_ok: bool) {
        self.budget = self.budget.saturating_sub(1);
        let def = self.maybe_def(&proto.fields, children_ok);
        let _ = write!(self.out, "{} {{", proto.name);
        for f in proto.fields.clone() {
            if (f.access == "field" || f.access == "exposedField") && self.tape.chance(50) {
                self.ws();
                let _ = write!(self.out, "{} ", f.name);
                // The instance's field stands for the base type's field of the same name.
                self.value(f.ty, Some((base, f.name.as_str())), depth + 1);
            }
        }
        self.ws();
        self.out.push('}');
        self.defs.extend(def);
    }

    fn route(&mut self) {
        let mut pairs = Vec::new();
        for a in &self.defs {
            for out in a
                .fields
                .iter()
                .filter(|f| f.access == "eventOut" || f.access == "exposedField")
            {
                for b in &self.defs {
                    for inp in b
                        .fields
                        .iter()
                        .filter(|f| f.access == "eventIn" || f.access == "exposedField")
                    {
                        if out.ty == inp.ty {
                            pairs.push((a.name.clone(), out.clone(), b.name.clone(), inp.clone()));
                        }
                    }
                }
            }
        }
        if pairs.is_empty() {
            return;
        }
        let (a, out, b, inp) = self.tape.pick(&pairs).clone();
        let from = if out.access == "exposedField" && self.tape.chance(50) {
            format!("{}_changed", out.name)
        } else {
            out.name.clone()
        };
        let to = if inp.access == "exposedField" && self.tape.chance(50) {
            format!("set_{}", inp.name)
        } else {
            inp.name.clone()
        };
        let _ = writeln!(self.out, "ROUTE {a}.{from} TO {b}.{to}");
    }
}
