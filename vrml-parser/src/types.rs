//! Field types, access kinds, typed values, and the hand-written number scanner.

use std::fmt;

use crate::document::NodeId;

/// How a field can be used (ISO/IEC 14772-1 4.7; X3D names in parentheses).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    /// `field` (`initializeOnly`): set in the file, no events.
    Field,
    /// `exposedField` (`inputOutput`): a field with `set_<name>` and `<name>_changed` events.
    ExposedField,
    /// `eventIn` (`inputOnly`): receives events, never has a value in the file.
    EventIn,
    /// `eventOut` (`outputOnly`): sends events, never has a value in the file.
    EventOut,
}

impl Access {
    /// Reads a VRML97 or X3D access keyword.
    pub fn from_keyword(word: &str) -> Option<Access> {
        Some(match word {
            "field" | "initializeOnly" => Access::Field,
            "exposedField" | "inputOutput" => Access::ExposedField,
            "eventIn" | "inputOnly" => Access::EventIn,
            "eventOut" | "outputOnly" => Access::EventOut,
            _ => return None,
        })
    }
    /// The VRML97 keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            Access::Field => "field",
            Access::ExposedField => "exposedField",
            Access::EventIn => "eventIn",
            Access::EventOut => "eventOut",
        }
    }
    /// Whether the field can hold a value in the file.
    pub fn has_value(self) -> bool {
        matches!(self, Access::Field | Access::ExposedField)
    }
    /// Whether the field can be the target of a ROUTE.
    pub fn accepts_events(self) -> bool {
        matches!(self, Access::EventIn | Access::ExposedField)
    }
    /// Whether the field can be the source of a ROUTE.
    pub fn sends_events(self) -> bool {
        matches!(self, Access::EventOut | Access::ExposedField)
    }
}

macro_rules! field_types {
    ($($name:ident),* $(,)?) => {
        /// Every field type of VRML97 (the first 20) and of the X3D classic encoding.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[allow(clippy::upper_case_acronyms)]
        pub enum FieldType { $(#[doc = stringify!($name)] $name),* }
        impl FieldType {
            /// All field types.
            pub const ALL: &'static [FieldType] = &[$(FieldType::$name),*];
            /// The type's name as written in a file (`SFVec3f`).
            pub fn name(self) -> &'static str {
                match self { $(FieldType::$name => stringify!($name)),* }
            }
            /// Reads a type name.
            pub fn from_name(name: &str) -> Option<FieldType> {
                match name { $(stringify!($name) => Some(FieldType::$name),)* _ => None }
            }
        }
    };
}

field_types!(
    SFBool,
    SFColor,
    SFFloat,
    SFImage,
    SFInt32,
    SFNode,
    SFRotation,
    SFString,
    SFTime,
    SFVec2f,
    SFVec3f,
    MFColor,
    MFFloat,
    MFInt32,
    MFNode,
    MFRotation,
    MFString,
    MFTime,
    MFVec2f,
    MFVec3f,
    // X3D additions
    SFColorRGBA,
    SFDouble,
    SFVec2d,
    SFVec3d,
    SFVec4f,
    SFVec4d,
    SFMatrix3f,
    SFMatrix3d,
    SFMatrix4f,
    SFMatrix4d,
    MFBool,
    MFColorRGBA,
    MFDouble,
    MFImage,
    MFVec2d,
    MFVec3d,
    MFVec4f,
    MFVec4d,
    MFMatrix3f,
    MFMatrix3d,
    MFMatrix4f,
    MFMatrix4d,
);

/// The scalar a field type is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// `TRUE` / `FALSE`.
    Bool,
    /// A 32-bit float.
    Float,
    /// A 64-bit float (SFTime, SFDouble, the `d` vectors).
    Double,
    /// A 32-bit integer (decimal or hex).
    Int,
    /// A quoted string.
    String,
    /// A node statement or `NULL`.
    Node,
    /// An SFImage: width, height, components, then width*height pixels.
    Image,
}

impl FieldType {
    /// Whether this is a multiple-valued (MF) type.
    pub fn is_mf(self) -> bool {
        self.name().starts_with("MF")
    }
    /// Whether the type exists in VRML97 (the others are X3D only).
    pub fn is_vrml97(self) -> bool {
        (self as usize) < 20
    }
    /// The single-valued type of an MF type (itself for SF types).
    pub fn single(self) -> FieldType {
        if self.is_mf() {
            FieldType::from_name(&format!("SF{}", &self.name()[2..])).unwrap_or(self)
        } else {
            self
        }
    }
    /// The scalar kind and how many scalars one value has.
    pub fn shape(self) -> (Scalar, usize) {
        use FieldType::*;
        match self.single() {
            SFBool => (Scalar::Bool, 1),
            SFFloat => (Scalar::Float, 1),
            SFVec2f => (Scalar::Float, 2),
            SFColor | SFVec3f => (Scalar::Float, 3),
            SFRotation | SFColorRGBA | SFVec4f => (Scalar::Float, 4),
            SFMatrix3f => (Scalar::Float, 9),
            SFMatrix4f => (Scalar::Float, 16),
            SFTime | SFDouble => (Scalar::Double, 1),
            SFVec2d => (Scalar::Double, 2),
            SFVec3d => (Scalar::Double, 3),
            SFVec4d => (Scalar::Double, 4),
            SFMatrix3d => (Scalar::Double, 9),
            SFMatrix4d => (Scalar::Double, 16),
            SFInt32 => (Scalar::Int, 1),
            SFString => (Scalar::String, 1),
            SFNode => (Scalar::Node, 1),
            SFImage => (Scalar::Image, 1),
            _ => (Scalar::Float, 1),
        }
    }
}

impl fmt::Display for FieldType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Access {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// An SFImage value: `width height components` and one packed integer per pixel.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Image {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// 0 to 4 (intensity, intensity+alpha, RGB, RGBA).
    pub components: u32,
    /// `width * height` packed pixels, bottom row first (ISO/IEC 14772-1 5.5).
    pub pixels: Vec<u32>,
}

/// A typed field value. Node references are [`NodeId`]s into the owning [`crate::Document`]
/// (or [`crate::Scene`]); a `USE` yields the id of the node its `DEF` named.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)]
pub enum FieldValue {
    SFBool(bool),
    SFColor([f32; 3]),
    SFFloat(f32),
    SFImage(Image),
    SFInt32(i32),
    SFNode(Option<NodeId>),
    SFRotation([f32; 4]),
    SFString(String),
    SFTime(f64),
    SFVec2f([f32; 2]),
    SFVec3f([f32; 3]),
    MFColor(Vec<[f32; 3]>),
    MFFloat(Vec<f32>),
    MFInt32(Vec<i32>),
    MFNode(Vec<NodeId>),
    MFRotation(Vec<[f32; 4]>),
    MFString(Vec<String>),
    MFTime(Vec<f64>),
    MFVec2f(Vec<[f32; 2]>),
    MFVec3f(Vec<[f32; 3]>),
    SFColorRGBA([f32; 4]),
    SFDouble(f64),
    SFVec2d([f64; 2]),
    SFVec3d([f64; 3]),
    SFVec4f([f32; 4]),
    SFVec4d([f64; 4]),
    SFMatrix3f([f32; 9]),
    SFMatrix3d([f64; 9]),
    SFMatrix4f([f32; 16]),
    SFMatrix4d([f64; 16]),
    MFBool(Vec<bool>),
    MFColorRGBA(Vec<[f32; 4]>),
    MFDouble(Vec<f64>),
    MFImage(Vec<Image>),
    MFVec2d(Vec<[f64; 2]>),
    MFVec3d(Vec<[f64; 3]>),
    MFVec4f(Vec<[f32; 4]>),
    MFVec4d(Vec<[f64; 4]>),
    MFMatrix3f(Vec<[f32; 9]>),
    MFMatrix3d(Vec<[f64; 9]>),
    MFMatrix4f(Vec<[f32; 16]>),
    MFMatrix4d(Vec<[f64; 16]>),
}

fn arr<T: Copy + Default, const N: usize>(v: &[T]) -> [T; N] {
    let mut a = [T::default(); N];
    a.copy_from_slice(&v[..N]);
    a
}

fn chunks<T: Copy + Default, const N: usize>(v: &[T]) -> Vec<[T; N]> {
    v.chunks_exact(N).map(arr::<T, N>).collect()
}

impl FieldValue {
    /// The value's field type.
    pub fn field_type(&self) -> FieldType {
        use FieldType as T;
        use FieldValue as V;
        match self {
            V::SFBool(_) => T::SFBool,
            V::SFColor(_) => T::SFColor,
            V::SFFloat(_) => T::SFFloat,
            V::SFImage(_) => T::SFImage,
            V::SFInt32(_) => T::SFInt32,
            V::SFNode(_) => T::SFNode,
            V::SFRotation(_) => T::SFRotation,
            V::SFString(_) => T::SFString,
            V::SFTime(_) => T::SFTime,
            V::SFVec2f(_) => T::SFVec2f,
            V::SFVec3f(_) => T::SFVec3f,
            V::MFColor(_) => T::MFColor,
            V::MFFloat(_) => T::MFFloat,
            V::MFInt32(_) => T::MFInt32,
            V::MFNode(_) => T::MFNode,
            V::MFRotation(_) => T::MFRotation,
            V::MFString(_) => T::MFString,
            V::MFTime(_) => T::MFTime,
            V::MFVec2f(_) => T::MFVec2f,
            V::MFVec3f(_) => T::MFVec3f,
            V::SFColorRGBA(_) => T::SFColorRGBA,
            V::SFDouble(_) => T::SFDouble,
            V::SFVec2d(_) => T::SFVec2d,
            V::SFVec3d(_) => T::SFVec3d,
            V::SFVec4f(_) => T::SFVec4f,
            V::SFVec4d(_) => T::SFVec4d,
            V::SFMatrix3f(_) => T::SFMatrix3f,
            V::SFMatrix3d(_) => T::SFMatrix3d,
            V::SFMatrix4f(_) => T::SFMatrix4f,
            V::SFMatrix4d(_) => T::SFMatrix4d,
            V::MFBool(_) => T::MFBool,
            V::MFColorRGBA(_) => T::MFColorRGBA,
            V::MFDouble(_) => T::MFDouble,
            V::MFImage(_) => T::MFImage,
            V::MFVec2d(_) => T::MFVec2d,
            V::MFVec3d(_) => T::MFVec3d,
            V::MFVec4f(_) => T::MFVec4f,
            V::MFVec4d(_) => T::MFVec4d,
            V::MFMatrix3f(_) => T::MFMatrix3f,
            V::MFMatrix3d(_) => T::MFMatrix3d,
            V::MFMatrix4f(_) => T::MFMatrix4f,
            V::MFMatrix4d(_) => T::MFMatrix4d,
        }
    }

    /// Builds a numeric value of type `ty` from its scalars (already checked for count and kind).
    /// For f32-typed fields use [`FieldValue::from_f32s`] with values parsed straight to f32:
    /// a decimal rounded to f64 and then to f32 can land one ulp away from the nearest f32.
    pub(crate) fn from_numbers(ty: FieldType, nums: &[f64]) -> FieldValue {
        Self::build(ty, nums, &[])
    }

    /// Builds an f32-typed value (`ty.shape().0 == Scalar::Float`) from its scalars, each
    /// already the f32 nearest to its text.
    pub(crate) fn from_f32s(ty: FieldType, f: &[f32]) -> FieldValue {
        debug_assert_eq!(ty.shape().0, Scalar::Float);
        Self::build(ty, &[], f)
    }

    fn build(ty: FieldType, nums: &[f64], f: &[f32]) -> FieldValue {
        use FieldType as T;
        use FieldValue as V;
        let f: Vec<f32> = match ty.shape().0 {
            Scalar::Float if f.is_empty() => nums.iter().map(|&x| x as f32).collect(),
            _ => f.to_vec(),
        };
        let i: Vec<i32> = match ty.shape().0 {
            Scalar::Int => nums.iter().map(|&x| x as i64 as i32).collect(),
            _ => Vec::new(),
        };
        match ty {
            T::SFColor => V::SFColor(arr(&f)),
            T::SFFloat => V::SFFloat(f[0]),
            T::SFInt32 => V::SFInt32(i[0]),
            T::SFRotation => V::SFRotation(arr(&f)),
            T::SFTime => V::SFTime(nums[0]),
            T::SFVec2f => V::SFVec2f(arr(&f)),
            T::SFVec3f => V::SFVec3f(arr(&f)),
            T::MFColor => V::MFColor(chunks(&f)),
            T::MFFloat => V::MFFloat(f),
            T::MFInt32 => V::MFInt32(i),
            T::MFRotation => V::MFRotation(chunks(&f)),
            T::MFTime => V::MFTime(nums.to_vec()),
            T::MFVec2f => V::MFVec2f(chunks(&f)),
            T::MFVec3f => V::MFVec3f(chunks(&f)),
            T::SFColorRGBA => V::SFColorRGBA(arr(&f)),
            T::SFDouble => V::SFDouble(nums[0]),
            T::SFVec2d => V::SFVec2d(arr(nums)),
            T::SFVec3d => V::SFVec3d(arr(nums)),
            T::SFVec4f => V::SFVec4f(arr(&f)),
            T::SFVec4d => V::SFVec4d(arr(nums)),
            T::SFMatrix3f => V::SFMatrix3f(arr(&f)),
            T::SFMatrix3d => V::SFMatrix3d(arr(nums)),
            T::SFMatrix4f => V::SFMatrix4f(arr(&f)),
            T::SFMatrix4d => V::SFMatrix4d(arr(nums)),
            T::MFColorRGBA => V::MFColorRGBA(chunks(&f)),
            T::MFDouble => V::MFDouble(nums.to_vec()),
            T::MFVec2d => V::MFVec2d(chunks(nums)),
            T::MFVec3d => V::MFVec3d(chunks(nums)),
            T::MFVec4f => V::MFVec4f(chunks(&f)),
            T::MFVec4d => V::MFVec4d(chunks(nums)),
            T::MFMatrix3f => V::MFMatrix3f(chunks(&f)),
            T::MFMatrix3d => V::MFMatrix3d(chunks(nums)),
            T::MFMatrix4f => V::MFMatrix4f(chunks(&f)),
            T::MFMatrix4d => V::MFMatrix4d(chunks(nums)),
            T::SFImage => V::SFImage(images(nums).into_iter().next().unwrap_or_default()),
            T::MFImage => V::MFImage(images(nums)),
            T::SFBool => V::SFBool(false),
            T::MFBool => V::MFBool(Vec::new()),
            T::SFString => V::SFString(String::new()),
            T::MFString => V::MFString(Vec::new()),
            T::SFNode => V::SFNode(None),
            T::MFNode => V::MFNode(Vec::new()),
        }
    }

    /// Writes the value in VRML syntax (`1 0 0 1.57`, `[ "a" "b" ]`). Node values need the
    /// document that owns them, so `SFNode`/`MFNode` write `NULL`/`[]` only when empty and
    /// return `None` otherwise.
    pub fn to_vrml(&self) -> Option<String> {
        let mut s = String::new();
        write_value(&mut s, self)?;
        Some(s)
    }
}

fn images(nums: &[f64]) -> Vec<Image> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 3 <= nums.len() {
        let (w, h, c) = (nums[i] as u32, nums[i + 1] as u32, nums[i + 2] as u32);
        i += 3;
        let n = (w as usize).saturating_mul(h as usize).min(nums.len() - i);
        let pixels = nums[i..i + n].iter().map(|&p| p as i64 as u32).collect();
        i += n;
        out.push(Image {
            width: w,
            height: h,
            components: c,
            pixels,
        });
    }
    out
}

/// Writes a float so that it reads back as the same value (Rust's shortest round-trip form).
pub(crate) fn write_f32(s: &mut String, x: f32) {
    use std::fmt::Write;
    if !x.is_finite() {
        // Only a decimal too large for the type reads as infinity; write one back.
        s.push_str(if x < 0.0 { "-1e999" } else { "1e999" });
    } else if x != 0.0 && x.abs() < 1e-5 {
        let _ = write!(s, "{x:e}");
    } else if x == x.trunc() && x.abs() < 1e15 {
        let _ = write!(s, "{}", x as i64);
        if x == 0.0 && x.is_sign_negative() {
            s.insert(s.len() - 1, '-');
        }
    } else {
        let _ = write!(s, "{x}");
    }
}

pub(crate) fn write_f64(s: &mut String, x: f64) {
    use std::fmt::Write;
    if !x.is_finite() {
        s.push_str(if x < 0.0 { "-1e999" } else { "1e999" });
    } else if x != 0.0 && x.abs() < 1e-5 {
        let _ = write!(s, "{x:e}");
    } else if x == x.trunc() && x.abs() < 1e15 {
        let _ = write!(s, "{}", x as i64);
        if x == 0.0 && x.is_sign_negative() {
            s.insert(s.len() - 1, '-');
        }
    } else {
        let _ = write!(s, "{x}");
    }
}

/// Writes a string literal with `"` and `\` escaped.
pub(crate) fn write_string(s: &mut String, v: &str) {
    s.push('"');
    for c in v.chars() {
        if c == '"' || c == '\\' {
            s.push('\\');
        }
        s.push(c);
    }
    s.push('"');
}

fn join<T>(s: &mut String, items: &[T], sep: &str, mut f: impl FnMut(&mut String, &T)) {
    for (k, it) in items.iter().enumerate() {
        if k > 0 {
            s.push_str(sep);
        }
        f(s, it);
    }
}

fn write_fs(s: &mut String, v: &[f32]) {
    join(s, v, " ", |s, &x| write_f32(s, x));
}
fn write_ds(s: &mut String, v: &[f64]) {
    join(s, v, " ", |s, &x| write_f64(s, x));
}
fn write_image(s: &mut String, im: &Image) {
    use std::fmt::Write;
    let _ = write!(s, "{} {} {}", im.width, im.height, im.components);
    for p in &im.pixels {
        let _ = write!(s, " 0x{p:X}");
    }
}

fn mf<T>(s: &mut String, items: &[T], f: impl FnMut(&mut String, &T)) {
    s.push('[');
    if !items.is_empty() {
        s.push(' ');
        join(s, items, ", ", f);
        s.push(' ');
    }
    s.push(']');
}

pub(crate) fn write_value(s: &mut String, v: &FieldValue) -> Option<()> {
    use FieldValue as V;
    match v {
        V::SFBool(b) => s.push_str(if *b { "TRUE" } else { "FALSE" }),
        V::SFFloat(x) => write_f32(s, *x),
        V::SFInt32(x) => s.push_str(&x.to_string()),
        V::SFTime(x) | V::SFDouble(x) => write_f64(s, *x),
        V::SFString(x) => write_string(s, x),
        V::SFImage(im) => write_image(s, im),
        V::SFNode(None) => s.push_str("NULL"),
        V::SFNode(Some(_)) => return None,
        V::MFNode(n) if n.is_empty() => s.push_str("[]"),
        V::MFNode(_) => return None,
        V::SFColor(a) | V::SFVec3f(a) => write_fs(s, a),
        V::SFVec2f(a) => write_fs(s, a),
        V::SFRotation(a) | V::SFColorRGBA(a) | V::SFVec4f(a) => write_fs(s, a),
        V::SFMatrix3f(a) => write_fs(s, a),
        V::SFMatrix4f(a) => write_fs(s, a),
        V::SFVec2d(a) => write_ds(s, a),
        V::SFVec3d(a) => write_ds(s, a),
        V::SFVec4d(a) => write_ds(s, a),
        V::SFMatrix3d(a) => write_ds(s, a),
        V::SFMatrix4d(a) => write_ds(s, a),
        V::MFBool(v) => mf(s, v, |s, b| s.push_str(if *b { "TRUE" } else { "FALSE" })),
        V::MFFloat(v) => mf(s, v, |s, x| write_f32(s, *x)),
        V::MFInt32(v) => mf(s, v, |s, x| s.push_str(&x.to_string())),
        V::MFTime(v) | V::MFDouble(v) => mf(s, v, |s, x| write_f64(s, *x)),
        V::MFString(v) => mf(s, v, |s, x| write_string(s, x)),
        V::MFImage(v) => mf(s, v, write_image),
        V::MFColor(v) | V::MFVec3f(v) => mf(s, v, |s, a| write_fs(s, a)),
        V::MFVec2f(v) => mf(s, v, |s, a| write_fs(s, a)),
        V::MFRotation(v) | V::MFColorRGBA(v) | V::MFVec4f(v) => mf(s, v, |s, a| write_fs(s, a)),
        V::MFMatrix3f(v) => mf(s, v, |s, a| write_fs(s, a)),
        V::MFMatrix4f(v) => mf(s, v, |s, a| write_fs(s, a)),
        V::MFVec2d(v) => mf(s, v, |s, a| write_ds(s, a)),
        V::MFVec3d(v) => mf(s, v, |s, a| write_ds(s, a)),
        V::MFVec4d(v) => mf(s, v, |s, a| write_ds(s, a)),
        V::MFMatrix3d(v) => mf(s, v, |s, a| write_ds(s, a)),
        V::MFMatrix4d(v) => mf(s, v, |s, a| write_ds(s, a)),
    }
    Some(())
}

// ---------------------------------------------------------------------------------------------
// The number scanner: the fast path for large arrays (rust-notes.md §1.1).

/// What one number token looked like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum NumKind {
    /// Decimal digits only (with an optional sign).
    Int,
    /// `0x...` (with an optional sign).
    Hex,
    /// Has a `.` or an exponent.
    Float,
}

/// Lexes one number starting at `i` (Annex A `float` / `int32`); returns its end and kind.
#[inline]
pub(crate) fn lex_number(b: &[u8], mut i: usize) -> Option<(usize, NumKind)> {
    let n = b.len();
    if i < n && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    if i + 1 < n && b[i] == b'0' && (b[i + 1] == b'x' || b[i + 1] == b'X') {
        let s = i + 2;
        let mut j = s;
        while j < n && b[j].is_ascii_hexdigit() {
            j += 1;
        }
        if j > s {
            return Some((j, NumKind::Hex));
        }
        // "0x" without digits: the "0" alone is the number.
        return Some((i + 1, NumKind::Int));
    }
    let ds = i;
    while i < n && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut kind = NumKind::Int;
    let mut digits = i > ds;
    if i < n && b[i] == b'.' {
        let fs = i + 1;
        let mut j = fs;
        while j < n && b[j].is_ascii_digit() {
            j += 1;
        }
        if digits || j > fs {
            digits = true;
            kind = NumKind::Float;
            i = j;
        }
    }
    if !digits {
        return None;
    }
    if i < n && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < n && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let es = j;
        while j < n && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > es {
            i = j;
            kind = NumKind::Float;
        }
    }
    Some((i, kind))
}

/// Converts a checked number token to f64.
#[inline]
pub(crate) fn number_value(tok: &str, kind: NumKind) -> f64 {
    match kind {
        NumKind::Hex => {
            let (neg, digits) = match tok.as_bytes()[0] {
                b'-' => (true, &tok[3..]),
                b'+' => (false, &tok[3..]),
                _ => (false, &tok[2..]),
            };
            let v = u64::from_str_radix(digits, 16).unwrap_or(u64::MAX) as f64;
            if neg { -v } else { v }
        }
        _ => tok.parse::<f64>().unwrap_or(f64::NAN),
    }
}

/// Walks the numbers in `b[start..end]` (whitespace, commas and comments between them), calling
/// `f` for each token; `scalar` decides which spellings are allowed.
#[inline]
pub(crate) fn scan_numbers(
    b: &[u8],
    start: usize,
    end: usize,
    scalar: Scalar,
    mut f: impl FnMut(&[u8], NumKind),
) -> Result<usize, usize> {
    let mut i = start;
    let mut count = 0usize;
    let body = &b[..end];
    while i < end {
        let c = body[i];
        match c {
            b' ' | b'\t' | b'\r' | b'\n' | b',' => i += 1,
            b'#' => {
                while i < end && body[i] != b'\n' && body[i] != b'\r' {
                    i += 1;
                }
            }
            _ => {
                let Some((j, kind)) = lex_number(body, i) else {
                    return Err(i);
                };
                if j < end && !matches!(body[j], b' ' | b'\t' | b'\r' | b'\n' | b',' | b'#') {
                    return Err(i);
                }
                let ok = match scalar {
                    Scalar::Int | Scalar::Image => kind != NumKind::Float,
                    _ => kind != NumKind::Hex,
                };
                if !ok {
                    return Err(i);
                }
                f(&body[i..j], kind);
                count += 1;
                i = j;
            }
        }
    }
    Ok(count)
}

/// What [`validate_numbers`] saw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct NumStats {
    pub count: usize,
    /// A token with `.` or an exponent.
    pub floats: bool,
    /// A `0x` token.
    pub hex: bool,
}

impl Digits {
    #[inline(always)]
    fn digit(&mut self, c: u8) {
        // As in fast_f32: leading zeros are not significant.
        if self.m != 0 || c != b'0' {
            self.sig += 1;
            self.m = self.m.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
        }
    }
    /// The f32 [`f32_token`] gives for this token, without reading it again where
    /// [`fast_f32`] would take its fast path (the same digits, the same arithmetic).
    #[inline(always)]
    fn f32(self, tok: &[u8], kind: NumKind) -> f32 {
        if kind != NumKind::Hex
            && !self.e
            && self.sig <= 7
            && let Some(v) = f32_from_digits(self.neg, self.m as u32, self.exp)
        {
            return v;
        }
        f32_token(tok)
    }
    /// The i32 [`i32_token`] gives for this token (a decimal integer).
    #[inline(always)]
    fn i32(self, tok: &[u8], kind: NumKind) -> i32 {
        // fast_int's bound: at most 12 digits, so the i64 is exact.
        if kind == NumKind::Int && self.int_digits <= 12 {
            let v = self.m as i64;
            return (if self.neg { -v } else { v }) as i32;
        }
        i32_token(tok)
    }
}

#[inline(always)]
fn is_blank(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | b'\n' | b',')
}

/// The fast path of number checking: one pass over `b[start..end]`, no allocation; on a bad
/// token, its offset. Accepts exactly what [`lex_number`] accepts, between blanks and comments.
pub(crate) fn validate_numbers(b: &[u8], start: usize, end: usize) -> Result<NumStats, usize> {
    check_numbers(b, start, end, |_, _, _| {})
}

/// What [`check_numbers`] worked out of a decimal token while lexing it, so that decoding it
/// need not read it again: the digits as [`fast_f32`] and [`fast_int`] would gather them.
#[derive(Clone, Copy)]
struct Digits {
    neg: bool,
    /// The significant digits (leading zeros skipped) as one integer; wraps past 19 of them.
    m: u64,
    /// How many significant digits.
    sig: u32,
    /// How many digit characters before any `.` (leading zeros too).
    int_digits: usize,
    /// Minus the number of digits after the `.`.
    exp: i32,
    /// An exponent was written (`e`/`E`).
    e: bool,
}

/// [`validate_numbers`] handing each token it accepted, and its kind, to `f`: the one pass a
/// large array is both checked and decoded in. The tokens are exactly those
/// [`for_each_token`] splits checked text into.
#[inline(always)]
fn check_numbers(
    b: &[u8],
    start: usize,
    end: usize,
    mut f: impl FnMut(&[u8], NumKind, Digits),
) -> Result<NumStats, usize> {
    let b = &b[..end];
    let n = end;
    let mut i = start;
    let mut st = NumStats {
        count: 0,
        floats: false,
        hex: false,
    };
    while i < n {
        let c = b[i];
        if is_blank(c) {
            i += 1;
            continue;
        }
        if c == b'#' {
            i = memchr::memchr2(b'\n', b'\r', &b[i..]).map_or(n, |k| i + k);
            continue;
        }
        let s = i;
        let mut kind = NumKind::Int;
        let mut d = Digits {
            neg: c == b'-',
            m: 0,
            sig: 0,
            int_digits: 0,
            exp: 0,
            e: false,
        };
        if c == b'+' || c == b'-' {
            i += 1;
        }
        if i + 1 < n && b[i] == b'0' && (b[i + 1] | 0x20) == b'x' {
            i += 2;
            let hs = i;
            while i < n && b[i].is_ascii_hexdigit() {
                i += 1;
            }
            if i == hs {
                return Err(s);
            }
            st.hex = true;
            kind = NumKind::Hex;
        } else {
            let ds = i;
            while i < n && b[i].is_ascii_digit() {
                d.digit(b[i]);
                i += 1;
            }
            d.int_digits = i - ds;
            let mut digits = i > ds;
            if i < n && b[i] == b'.' {
                let fs = i + 1;
                let mut j = fs;
                while j < n && b[j].is_ascii_digit() {
                    d.digit(b[j]);
                    d.exp -= 1;
                    j += 1;
                }
                if digits || j > fs {
                    digits = true;
                    st.floats = true;
                    kind = NumKind::Float;
                    i = j;
                }
            }
            if !digits {
                return Err(s);
            }
            if i < n && (b[i] | 0x20) == b'e' {
                let mut j = i + 1;
                if j < n && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                let es = j;
                while j < n && b[j].is_ascii_digit() {
                    j += 1;
                }
                if j > es {
                    i = j;
                    st.floats = true;
                    kind = NumKind::Float;
                    d.e = true;
                }
            }
        }
        if i < n && !is_blank(b[i]) && b[i] != b'#' {
            return Err(s);
        }
        f(&b[s..i], kind, d);
        st.count += 1;
    }
    Ok(st)
}

/// Decodes the numbers of `b[start..end]` (already checked) into f64s.
pub(crate) fn decode_numbers(b: &[u8], start: usize, end: usize, scalar: Scalar) -> Vec<f64> {
    let mut out = Vec::new();
    let _ = scan_numbers(b, start, end, scalar, |tok, kind| {
        // SAFETY-free: the token is ASCII (checked by lex_number), so from_utf8 cannot fail.
        let s = std::str::from_utf8(tok).unwrap_or("0");
        out.push(number_value(s, kind));
    });
    out
}

/// Decodes an f32 array directly (the common large case), avoiding the f64 detour's memory.
pub(crate) fn decode_f32s(b: &[u8], start: usize, end: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity((end - start) / 8);
    for_each_token(b, start, end, |tok| {
        out.push(fast_f32(tok).unwrap_or_else(|| {
            let s = std::str::from_utf8(tok).unwrap_or("0");
            s.parse::<f32>().unwrap_or(f32::NAN)
        }));
    });
    out
}

/// Decodes an MFVec3f / MFColor straight into triples (the count was checked
/// to be a multiple of three), without a flat `Vec<f32>` copied into them.
pub(crate) fn decode_f32x3s(b: &[u8], start: usize, end: usize) -> Vec<[f32; 3]> {
    let mut out = Vec::with_capacity((end - start) / 24);
    let mut triple = [0f32; 3];
    let mut k = 0;
    for_each_token(b, start, end, |tok| {
        triple[k] = f32_token(tok);
        k += 1;
        if k == 3 {
            out.push(triple);
            k = 0;
        }
    });
    out
}

#[inline]
fn f32_token(tok: &[u8]) -> f32 {
    fast_f32(tok).unwrap_or_else(|| {
        let s = std::str::from_utf8(tok).unwrap_or("0");
        s.parse::<f32>().unwrap_or(f32::NAN)
    })
}

/// A large array decoded in the pass that checked it (see [`check_decode`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Decoded {
    I32(Vec<i32>),
    F32x3(Vec<[f32; 3]>),
}

/// [`validate_numbers`] that also decodes the body as `ty` (MFInt32, MFVec3f or MFColor; any
/// other type only checks). The values are those [`decode_i32s`] / [`decode_f32x3s`] give;
/// they mean something only if the stats then pass the field's type check (a float token in
/// an MFInt32 array, a hex one in an MFVec3f array, or a count not a multiple of three make
/// that check fail, and the values are dropped).
pub(crate) fn check_decode(
    b: &[u8],
    start: usize,
    end: usize,
    ty: FieldType,
) -> Result<(NumStats, Option<Decoded>), usize> {
    match ty {
        FieldType::MFInt32 => {
            let mut out = Vec::with_capacity((end - start) / 4);
            let st = check_numbers(b, start, end, |tok, kind, d| {
                out.push(match kind {
                    NumKind::Float => 0,
                    _ => d.i32(tok, kind),
                })
            })?;
            Ok((st, Some(Decoded::I32(out))))
        }
        FieldType::MFVec3f | FieldType::MFColor => {
            let mut out = Vec::with_capacity((end - start) / 24);
            let mut triple = [0f32; 3];
            let mut k = 0;
            let st = check_numbers(b, start, end, |tok, kind, d| {
                triple[k] = d.f32(tok, kind);
                k += 1;
                if k == 3 {
                    out.push(triple);
                    k = 0;
                }
            })?;
            Ok((st, Some(Decoded::F32x3(out))))
        }
        _ => Ok((validate_numbers(b, start, end)?, None)),
    }
}

/// Splits already validated number text into its tokens (blanks, commas and comments between).
#[inline]
fn for_each_token(b: &[u8], start: usize, end: usize, mut f: impl FnMut(&[u8])) {
    let b = &b[..end];
    let mut i = start;
    while i < end {
        let c = b[i];
        if is_blank(c) {
            i += 1;
        } else if c == b'#' {
            i = memchr::memchr2(b'\n', b'\r', &b[i..]).map_or(end, |k| i + k);
        } else {
            let s = i;
            while i < end && !is_blank(b[i]) && b[i] != b'#' {
                i += 1;
            }
            f(&b[s..i]);
        }
    }
}

const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Clinger's fast path in f32: a decimal with at most 7 significant digits (mantissa below
/// 2^24) and a power of ten up to 10 is one exactly rounded IEEE multiply or divide of two
/// exact values, so it equals the correctly rounded parse. `None` sends the token to `str::parse`.
#[inline]
fn fast_f32(tok: &[u8]) -> Option<f32> {
    let mut i = 0;
    let neg = match tok.first()? {
        b'-' => {
            i = 1;
            true
        }
        b'+' => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut m: u32 = 0;
    let mut digits = 0;
    let mut exp: i32 = 0;
    let mut seen_dot = false;
    while i < tok.len() {
        let c = tok[i];
        if c.is_ascii_digit() {
            if m == 0 && c == b'0' {
                // Leading zeros are not significant.
            } else {
                digits += 1;
                if digits > 7 {
                    return None;
                }
                m = m * 10 + u32::from(c - b'0');
            }
            if seen_dot {
                exp -= 1;
            }
        } else if c == b'.' && !seen_dot {
            seen_dot = true;
        } else {
            // An exponent or anything else: leave it to the full parser.
            return None;
        }
        i += 1;
    }
    f32_from_digits(neg, m, exp)
}

/// The end of [`fast_f32`]: at most 7 significant digits `m` times ten to `exp`.
#[inline(always)]
fn f32_from_digits(neg: bool, m: u32, exp: i32) -> Option<f32> {
    let v = m as f32;
    let v = if exp >= 0 {
        v * *POW10_F32.get(exp as usize)?
    } else {
        v / *POW10_F32.get((-exp) as usize)?
    };
    Some(if neg { -v } else { v })
}

/// Decimal integers without the f64 detour; `None` for hex or out-of-range tokens.
#[inline]
fn fast_int(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        b'+' => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 12 {
        return None;
    }
    let mut v: i64 = 0;
    for &c in digits {
        if !c.is_ascii_digit() {
            return None;
        }
        v = v * 10 + i64::from(c - b'0');
    }
    Some(if neg { -v } else { v })
}

/// Decodes an i32 array directly.
pub(crate) fn decode_i32s(b: &[u8], start: usize, end: usize) -> Vec<i32> {
    let mut out = Vec::with_capacity((end - start) / 4);
    for_each_token(b, start, end, |tok| out.push(i32_token(tok)));
    out
}

#[inline]
fn i32_token(tok: &[u8]) -> i32 {
    let v = fast_int(tok).unwrap_or_else(|| {
        let s = std::str::from_utf8(tok).unwrap_or("0");
        let kind = if s.contains(['x', 'X']) {
            NumKind::Hex
        } else {
            NumKind::Int
        };
        number_value(s, kind) as i64
    });
    v as i32
}

/// Reads the inside of a string literal (between the quotes), undoing `\"` and `\\`.
pub(crate) fn unescape(body: &str) -> String {
    if !body.contains('\\') {
        return body.to_string();
    }
    let mut out = String::with_capacity(body.len());
    let mut it = body.chars();
    while let Some(c) = it.next() {
        if c == '\\' {
            if let Some(n) = it.next() {
                out.push(n);
            }
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lexes_every_float_spelling() {
        for (s, k) in [
            ("1", NumKind::Int),
            ("-1", NumKind::Int),
            ("+1.", NumKind::Float),
            (".5", NumKind::Float),
            ("-.5e-3", NumKind::Float),
            ("1E5", NumKind::Float),
            ("0xFF", NumKind::Hex),
            ("-0X1a", NumKind::Hex),
        ] {
            assert_eq!(lex_number(s.as_bytes(), 0), Some((s.len(), k)), "{s}");
        }
        assert_eq!(lex_number(b".", 0), None);
        assert_eq!(lex_number(b"-", 0), None);
        assert_eq!(number_value("0xFF", NumKind::Hex), 255.0);
        assert_eq!(number_value("-0x10", NumKind::Hex), -16.0);
    }

    #[test]
    fn validator_agrees_with_the_lexer() {
        let t = b"1 -2.5e3,0x1F # c 1.5\n .5 +7.";
        let st = validate_numbers(t, 0, t.len()).unwrap();
        assert_eq!(
            st,
            NumStats {
                count: 5,
                floats: true,
                hex: true
            }
        );
        assert_eq!(
            scan_numbers(t, 0, t.len(), Scalar::Double, |_, _| {}),
            Err(9)
        );
        for bad in [&b"1 2 x"[..], b"1e", b"0x", b"1.2.3", b"-", b"1a", b"\x01"] {
            assert!(
                validate_numbers(bad, 0, bad.len()).is_err(),
                "{:?}",
                std::str::from_utf8(bad)
            );
        }
        assert_eq!(validate_numbers(b"1 2 x3", 0, 6), Err(4));
    }

    #[test]
    fn checking_while_decoding_gives_what_the_two_passes_give() {
        let texts: [&[u8]; 6] = [
            b"1 -2 0x1F # c 1.5\n +7, 2147483648 -0X10 12345678901234",
            b"1 -2.5e3,.5 # 0x1\n +7. 1e-40 3.4028236e38 0.1234567891",
            b"1 2 3, 4 5",
            b"1 2 x3",
            b"1e 2",
            b"",
        ];
        // Every spelling: signs, integer parts, fractions, exponents, each value's bits compared.
        let mut all = Vec::new();
        for sign in ["", "-", "+"] {
            for int in [
                "",
                "0",
                "7",
                "000123",
                "1234567",
                "12345678",
                "999999999999",
                "1234567890123",
                "99999999999999999999999",
                "00000000",
                "123456789",
                "0000000012",
                "00000000000000000000000000001",
            ] {
                for frac in [
                    "",
                    ".",
                    ".5",
                    ".0001",
                    ".1234567",
                    ".00000000001",
                    ".10000000",
                    ".12345678",
                    ".000000001234",
                ] {
                    for exp in ["", "e3", "E-2"] {
                        let tok = format!("{sign}{int}{frac}{exp}");
                        if validate_numbers(tok.as_bytes(), 0, tok.len()).is_ok() {
                            all.push(tok);
                        }
                    }
                }
            }
        }
        let ints: Vec<&String> = all
            .iter()
            .filter(|t| !t.contains(['.', 'e', 'E']))
            .collect();
        assert!(
            ints.len() > 20 && all.len() > 300,
            "{} {}",
            ints.len(),
            all.len()
        );
        let ints = ints
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(" ");
        while all.len() % 3 != 0 {
            all.push("1".to_string());
        }
        let floats = all.join(",\n");
        let (ib, fb) = (ints.as_bytes(), floats.as_bytes());
        let Ok((_, Some(Decoded::I32(v)))) = check_decode(ib, 0, ib.len(), FieldType::MFInt32)
        else {
            panic!()
        };
        assert_eq!(v, decode_i32s(ib, 0, ib.len()));
        let Ok((_, Some(Decoded::F32x3(v)))) = check_decode(fb, 0, fb.len(), FieldType::MFVec3f)
        else {
            panic!()
        };
        let bits = |v: Vec<[f32; 3]>| {
            v.into_iter()
                .flatten()
                .map(f32::to_bits)
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(v), bits(decode_f32x3s(fb, 0, fb.len())));
        for t in texts {
            let n = t.len();
            let seen = std::str::from_utf8(t).unwrap();
            for ty in [FieldType::MFInt32, FieldType::MFVec3f, FieldType::MFFloat] {
                let got = check_decode(t, 0, n, ty);
                assert_eq!(
                    got.as_ref().map(|g| g.0).map_err(|e| *e),
                    validate_numbers(t, 0, n),
                    "{seen} as {ty}"
                );
                let Ok((st, d)) = got else { continue };
                match (ty, d) {
                    (FieldType::MFInt32, Some(Decoded::I32(v))) if !st.floats => {
                        assert_eq!(v, decode_i32s(t, 0, n), "{seen}")
                    }
                    (FieldType::MFVec3f, Some(Decoded::F32x3(v))) if !st.hex => {
                        let bits = |v: Vec<[f32; 3]>| {
                            v.into_iter()
                                .flatten()
                                .map(f32::to_bits)
                                .collect::<Vec<_>>()
                        };
                        assert_eq!(bits(v), bits(decode_f32x3s(t, 0, n)), "{seen}")
                    }
                    (FieldType::MFFloat, d) => assert_eq!(d, None),
                    _ => {}
                }
            }
        }
    }

    #[test]
    fn fast_paths_agree_with_std_parse() {
        for t in [
            "0",
            "-0",
            "1",
            "-0.997998",
            "0.0349269",
            "1.",
            ".5",
            "+2.5",
            "9999999",
            "0.000001",
            "123.4567",
            "-1000000",
        ] {
            let want: f32 = t.parse().unwrap();
            assert_eq!(
                fast_f32(t.as_bytes()).map(f32::to_bits),
                Some(want.to_bits()),
                "{t}"
            );
        }
        for t in ["12345678", "1e5", "0.00000000001", "1.2.3"] {
            assert_eq!(fast_f32(t.as_bytes()), None, "{t}");
        }
        assert_eq!(fast_int(b"-42"), Some(-42));
        assert_eq!(fast_int(b"0x10"), None);
        assert_eq!(decode_i32s(b"1 -1 0x10 +7", 0, 12), vec![1, -1, 16, 7]);
    }

    proptest::proptest! {
        #[test]
        fn fast_f32_is_correctly_rounded(m in 0u32..100_000_000, e in 0usize..12, neg: bool) {
            let s = format!("{}{}", if neg { "-" } else { "" }, m);
            let t = if e == 0 || e >= s.len() { s.clone() } else { format!("{}.{}", &s[..s.len() - e], &s[s.len() - e..]) };
            let want: f32 = t.parse().unwrap();
            if let Some(got) = fast_f32(t.as_bytes()) {
                proptest::prop_assert_eq!(got.to_bits(), want.to_bits(), "{}", t);
            }
        }
    }

    #[test]
    fn scanner_counts_and_rejects() {
        let t = b"1 2,3 # c ] x\n 4.5e1";
        assert_eq!(
            scan_numbers(t, 0, t.len(), Scalar::Float, |_, _| {}).unwrap(),
            4
        );
        assert_eq!(
            scan_numbers(b"1 2 x 3", 0, 7, Scalar::Float, |_, _| {}),
            Err(4)
        );
        assert_eq!(scan_numbers(b"1 2.5", 0, 5, Scalar::Int, |_, _| {}), Err(2));
        assert_eq!(
            decode_numbers(b"0x10 -2", 0, 7, Scalar::Int),
            vec![16.0, -2.0]
        );
    }

    #[test]
    fn writes_values_that_read_back() {
        let v = FieldValue::MFVec3f(vec![[0.1, -2.0, 3.5e-7]]);
        assert_eq!(v.to_vrml().unwrap(), "[ 0.1 -2 3.5e-7 ]");
        assert_eq!(
            FieldValue::SFFloat(f32::INFINITY).to_vrml().unwrap(),
            "1e999"
        );
        assert_eq!(
            FieldValue::SFString("a\"b".into()).to_vrml().unwrap(),
            "\"a\\\"b\""
        );
        assert_eq!(FieldType::MFVec3f.single(), FieldType::SFVec3f);
        assert!(FieldType::MFVec3f.is_vrml97() && !FieldType::SFDouble.is_vrml97());
    }
}
