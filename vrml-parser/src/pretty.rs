//! The canonical pretty-printer: two-space indentation, one field per line, numbers in their
//! shortest round-trip form, comments dropped. Its output parses back to a document of the
//! same meaning ([`Document::same_meaning`]).

use crate::document::{
    BodyEntry, Document, Encoding, FieldItem, NodeStatement, Shape, Statement, Val,
};
use crate::types::{FieldValue, write_string, write_value};

impl Document {
    /// Writes the document in canonical form.
    pub fn to_pretty(&self) -> String {
        let mut p = Printer {
            doc: self,
            out: String::new(),
            indent: 0,
        };
        match &self.encoding {
            Encoding::Vrml97 => p.out.push_str("#VRML V2.0 utf8\n"),
            Encoding::X3d { version } => {
                p.out.push_str(&format!("#X3D V{version} utf8\n"));
                if let Some(pr) = &self.profile {
                    p.out.push_str(&format!("PROFILE {pr}\n"));
                }
                for (c, l) in &self.components {
                    p.out.push_str(&format!("COMPONENT {c}:{l}\n"));
                }
                for (c, n, f) in &self.units {
                    p.out.push_str(&format!("UNIT {c} {n} "));
                    crate::types::write_f64(&mut p.out, *f);
                    p.out.push('\n');
                }
                for (k, v) in &self.metas {
                    p.out.push_str("META ");
                    write_string(&mut p.out, k);
                    p.out.push(' ');
                    write_string(&mut p.out, v);
                    p.out.push('\n');
                }
            }
        }
        for s in &self.statements {
            p.statement(s);
        }
        p.out
    }
}

struct Printer<'d> {
    doc: &'d Document,
    out: String,
    indent: usize,
}

impl Printer<'_> {
    fn line_start(&mut self) {
        for _ in 0..self.indent {
            self.out.push_str("  ");
        }
    }

    fn statement(&mut self, s: &Statement) {
        self.line_start();
        match s {
            Statement::Node(n) => self.node_stmt(n),
            Statement::Proto(p) => self.proto(p.0 as usize),
            Statement::Route(r) => self.route(*r),
            Statement::ImportExport(sp) => {
                let t = self
                    .doc
                    .slice(*sp)
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" ");
                self.out.push_str(&t);
            }
        }
        self.out.push('\n');
    }

    fn route(&mut self, r: usize) {
        let r = &self.doc.routes[r];
        self.out.push_str(&format!(
            "ROUTE {}.{} TO {}.{}",
            r.from.0, r.from.1, r.to.0, r.to.1
        ));
    }

    fn proto(&mut self, i: usize) {
        crate::with_stack(|| self.proto_inner(i))
    }

    fn proto_inner(&mut self, i: usize) {
        let p = &self.doc.protos[i];
        self.out
            .push_str(if p.external { "EXTERNPROTO " } else { "PROTO " });
        self.out.push_str(&p.name);
        self.out.push_str(" [");
        if p.interface.is_empty() {
            self.out.push_str(" ]");
        } else {
            self.out.push('\n');
            self.indent += 1;
            for f in &p.interface {
                self.line_start();
                self.decl(f);
                self.out.push('\n');
            }
            self.indent -= 1;
            self.line_start();
            self.out.push(']');
        }
        if p.external {
            self.out.push(' ');
            let mut s = String::new();
            write_value(&mut s, &FieldValue::MFString(p.urls.clone()));
            self.out.push_str(&s);
            return;
        }
        self.out.push_str(" {\n");
        self.indent += 1;
        for s in &p.body {
            self.statement(s);
        }
        self.indent -= 1;
        self.line_start();
        self.out.push('}');
    }

    fn decl(&mut self, f: &FieldItem) {
        self.out
            .push_str(&format!("{} {} {}", f.access.keyword(), f.ty, f.name));
        match &f.val {
            Val::Is { target, .. } => self.out.push_str(&format!(" IS {target}")),
            Val::Value { shape, .. } => {
                self.out.push(' ');
                self.value(f, shape);
            }
            _ => {}
        }
    }

    fn node_stmt(&mut self, n: &NodeStatement) {
        crate::with_stack(|| self.node_stmt_inner(n))
    }

    fn node_stmt_inner(&mut self, n: &NodeStatement) {
        let d = self.doc.data(n.node);
        if n.is_use {
            self.out.push_str("USE ");
            self.out.push_str(d.def.as_deref().unwrap_or(""));
            return;
        }
        if let Some(def) = &d.def {
            self.out.push_str("DEF ");
            self.out.push_str(def);
            self.out.push(' ');
        }
        self.out.push_str(&d.type_name);
        if d.body.is_empty() {
            self.out.push_str(" { }");
            return;
        }
        self.out.push_str(" {\n");
        self.indent += 1;
        for entry in &d.body {
            self.line_start();
            match entry {
                BodyEntry::Field(i) => {
                    let f = &d.fields[*i];
                    if f.declared {
                        self.decl(f);
                    } else {
                        self.out.push_str(&f.name);
                        self.out.push(' ');
                        match &f.val {
                            Val::Is { target, .. } => self.out.push_str(&format!("IS {target}")),
                            Val::Value { shape, .. } => self.value(f, shape),
                            Val::Absent => {}
                        }
                    }
                }
                BodyEntry::Stmt(Statement::Proto(p)) => self.proto(p.0 as usize),
                BodyEntry::Stmt(Statement::Route(r)) => self.route(*r),
                BodyEntry::Stmt(Statement::ImportExport(sp)) => {
                    let t = self
                        .doc
                        .slice(*sp)
                        .split_whitespace()
                        .collect::<Vec<_>>()
                        .join(" ");
                    self.out.push_str(&t);
                }
                BodyEntry::Stmt(Statement::Node(_)) => {}
            }
            self.out.push('\n');
        }
        self.indent -= 1;
        self.line_start();
        self.out.push('}');
    }

    fn value(&mut self, f: &FieldItem, shape: &Shape) {
        match shape {
            Shape::Nodes { items, bracketed } => {
                if !f.ty.is_mf() && !bracketed {
                    match items.first() {
                        Some(n) => self.node_stmt(n),
                        // A USE of an unknown name, read past in lenient mode.
                        None => self.out.push_str("NULL"),
                    }
                    return;
                }
                if items.is_empty() {
                    self.out.push_str("[ ]");
                    return;
                }
                self.out.push_str("[\n");
                self.indent += 1;
                for n in items {
                    self.line_start();
                    self.node_stmt(n);
                    self.out.push('\n');
                }
                self.indent -= 1;
                self.line_start();
                self.out.push(']');
            }
            Shape::Null if f.ty.is_mf() => self.out.push_str("[ ]"),
            Shape::Null => self.out.push_str("NULL"),
            _ => {
                let v = self.doc.decode(f.ty, shape);
                write_value(&mut self.out, &v);
            }
        }
    }
}
