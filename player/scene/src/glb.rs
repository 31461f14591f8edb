//! The glTF document as it grows: JSON arrays, one binary buffer, and the
//! GLB container (glTF 2.0 §4.4).

use glam::{Vec2, Vec3};
use serde_json::{Value, json};

use crate::ExportError;

/// glTF's `bufferView.target` values.
pub(crate) const ARRAY_BUFFER: u32 = 34962;
pub(crate) const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// The arrays of a glTF document and its binary chunk.
#[derive(Default)]
pub(crate) struct Doc {
    pub bin: Vec<u8>,
    pub max_bytes: usize,
    pub buffer_views: Vec<Value>,
    pub accessors: Vec<Value>,
    pub meshes: Vec<Value>,
    pub materials: Vec<Value>,
    pub textures: Vec<Value>,
    pub images: Vec<Value>,
    pub samplers: Vec<Value>,
    pub nodes: Vec<Value>,
    pub cameras: Vec<Value>,
    pub lights: Vec<Value>,
    pub animations: Vec<Value>,
    pub skins: Vec<Value>,
    pub extensions_used: std::collections::BTreeSet<&'static str>,
}

impl Doc {
    /// Appends bytes as a buffer view (4-byte aligned).
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>) -> Result<usize, ExportError> {
        self.view_with(bytes.len(), target, |bin| bin.extend_from_slice(bytes))
    }

    /// Appends a buffer view of `len` bytes that `fill` writes straight into
    /// the binary chunk (no copy of the data in between: for a 1M-vertex
    /// mesh that copy was 12 MB per attribute).
    fn view_with(
        &mut self,
        len: usize,
        target: Option<u32>,
        fill: impl FnOnce(&mut Vec<u8>),
    ) -> Result<usize, ExportError> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        if self.bin.len() + len > self.max_bytes {
            return Err(ExportError::Budget {
                what: "bytes of binary data",
                limit: self.max_bytes,
                at: "the GLB's buffer".into(),
            });
        }
        let offset = self.bin.len();
        self.bin.reserve(len);
        fill(&mut self.bin);
        debug_assert_eq!(self.bin.len(), offset + len);
        let mut v = json!({"buffer": 0, "byteOffset": offset, "byteLength": len});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.buffer_views.push(v);
        Ok(self.buffer_views.len() - 1)
    }

    /// Little-endian f32s as a buffer view.
    fn f32_view(
        &mut self,
        values: impl ExactSizeIterator<Item = f32>,
        target: Option<u32>,
    ) -> Result<usize, ExportError> {
        self.view_with(values.len() * 4, target, |bin| {
            for v in values {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        })
    }

    fn accessor(&mut self, mut a: Value) -> usize {
        a["byteOffset"] = json!(0);
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// A float VEC3 accessor; `bounds` adds min/max (POSITION needs them).
    pub fn vec3(
        &mut self,
        values: &[Vec3],
        target: Option<u32>,
        bounds: bool,
    ) -> Result<usize, ExportError> {
        let floats = values.iter().flat_map(|v| v.to_array());
        let view = self.f32_view(ExactLen(floats, values.len() * 3), target)?;
        let mut a = json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "VEC3"});
        if bounds {
            let (lo, hi) = bounds3(values);
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        Ok(self.accessor(a))
    }

    pub fn vec2(&mut self, values: &[Vec2], target: Option<u32>) -> Result<usize, ExportError> {
        let floats = values.iter().flat_map(|v| v.to_array());
        let view = self.f32_view(ExactLen(floats, values.len() * 2), target)?;
        Ok(self.accessor(
            json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "VEC2"}),
        ))
    }

    /// Floats of `kind` ("SCALAR", "VEC3", "VEC4") for animation samplers;
    /// `bounds` adds min/max (an input accessor needs them).
    pub fn floats(
        &mut self,
        values: &[f32],
        kind: &str,
        width: usize,
        bounds: bool,
    ) -> Result<usize, ExportError> {
        let view = self.f32_view(values.iter().copied(), None)?;
        let mut a = json!({"bufferView": view, "componentType": 5126, "count": values.len() / width, "type": kind});
        if bounds {
            let mut lo = vec![f32::INFINITY; width];
            let mut hi = vec![f32::NEG_INFINITY; width];
            for c in values.chunks(width) {
                for k in 0..width {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        Ok(self.accessor(a))
    }

    pub fn indices(&mut self, values: &[u32]) -> Result<usize, ExportError> {
        let view = self.view_with(values.len() * 4, Some(ELEMENT_ARRAY_BUFFER), |bin| {
            for v in values {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        })?;
        Ok(self.accessor(
            json!({"bufferView": view, "componentType": 5125, "count": values.len(), "type": "SCALAR"}),
        ))
    }

    /// The GLB file: the JSON chunk (padded with spaces) and the binary
    /// chunk (padded with zeros). Made in the binary chunk's own buffer (the
    /// header and JSON moved in front of it) rather than copied into a new
    /// one: the output of a 2M-triangle grid is 48 MB, and the copy doubled
    /// the conversion's peak memory at its end.
    pub fn into_glb(mut self, root: Value) -> Result<Vec<u8>, ExportError> {
        let mut json = serde_json::to_vec(&root).map_err(ExportError::Json)?;
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let bin_chunk = if self.bin.is_empty() {
            0
        } else {
            8 + self.bin.len()
        };
        let total = 12 + 8 + json.len() + bin_chunk;
        let total32 = u32::try_from(total).map_err(|_| ExportError::TooLarge(total as u64))?;
        let mut head = Vec::with_capacity(12 + 8 + json.len() + 8);
        head.extend_from_slice(b"glTF");
        head.extend_from_slice(&2u32.to_le_bytes());
        head.extend_from_slice(&total32.to_le_bytes());
        head.extend_from_slice(&(json.len() as u32).to_le_bytes());
        head.extend_from_slice(b"JSON");
        head.extend_from_slice(&json);
        drop(json);
        if self.bin.is_empty() {
            return Ok(head);
        }
        head.extend_from_slice(&(self.bin.len() as u32).to_le_bytes());
        head.extend_from_slice(b"BIN\0");
        let mut out = self.bin;
        // A large buffer grows in place (mremap), and the move is one memmove.
        out.reserve_exact(head.len());
        out.splice(0..0, head);
        Ok(out)
    }
}

/// An iterator whose length is known (`flat_map` does not say it).
struct ExactLen<I>(I, usize);

impl<I: Iterator> Iterator for ExactLen<I> {
    type Item = I::Item;
    fn next(&mut self) -> Option<I::Item> {
        let v = self.0.next()?;
        self.1 -= 1;
        Some(v)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.1, Some(self.1))
    }
}

impl<I: Iterator> ExactSizeIterator for ExactLen<I> {}

pub(crate) fn bounds3(values: &[Vec3]) -> ([f32; 3], [f32; 3]) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for v in values {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    (lo.to_array(), hi.to_array())
}
