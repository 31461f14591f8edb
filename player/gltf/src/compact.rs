//! GLBs for the wire: quantised vertex data (`KHR_mesh_quantization`) and
//! meshopt-compressed buffer views (`EXT_meshopt_compression`), applied to a
//! GLB this crate (or `vrml-gltf`) wrote.
//!
//! A face GLB is mostly morph-target deltas in 32-bit floats. Quantised,
//! each mesh's positions are 16-bit integers on a uniform grid over the
//! mesh's bounding box (step = the longest side / 65535), and its position
//! deltas 16-bit integers on the same grid, so one node transform (the
//! grid's origin as translation, its step as a uniform scale) dequantises
//! the base mesh and every delta at once, as the extension prescribes; a
//! uniform scale leaves normals' directions alone. The transform goes on a
//! new child node that takes over the mesh (and its morph-weight channel),
//! so the mesh node's own transform and its animation stay as they were.
//! Normals and normal deltas become 8-bit normalised integers (a normal
//! delta's component past ±1, a fold, is clamped), texture coordinates
//! 16-bit normalised, indices 16-bit where they fit. Sparse entries that
//! quantise to zero are left out. A position delta too long for the grid
//! (more than half the mesh's size) keeps floats (in grid units), which
//! the extension allows.
//!
//! Meshopt-compressed, every buffer view but images is encoded with the
//! meshoptimizer codecs (vertex codec version 0, the one
//! `EXT_meshopt_compression` specifies; the index codec for triangle
//! indices, after a vertex-cache reordering of the triangles that leaves
//! every vertex where it was). The uncompressed views live in a fallback
//! buffer with no data, so the extension is required: a loader needs a
//! meshopt decoder (three.js: `GLTFLoader.setMeshoptDecoder`).
//!
//! ```
//! use facekit_gltf::compact::{Compaction, compact};
//! let face = facekit_demo::face();
//! let engine = player::Engine::new(&face)?;
//! let glb = facekit_gltf::write_glb(&face, &engine, None)?;
//! let small = compact(&glb.bytes, Compaction::ALL)?;
//! assert!(small.bytes.len() * 4 < glb.bytes.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;

use serde_json::{Map, Value, json};

/// Which compactions [`compact`] applies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Compaction {
    /// Quantise vertex data (`KHR_mesh_quantization`).
    pub quantize: bool,
    /// Compress buffer views (`EXT_meshopt_compression`).
    pub meshopt: bool,
}

impl Compaction {
    /// Both: the smallest file.
    pub const ALL: Compaction = Compaction {
        quantize: true,
        meshopt: true,
    };
}

/// Why a GLB could not be compacted.
#[derive(Debug, thiserror::Error)]
pub enum CompactError {
    /// The bytes are not a GLB with a JSON and a BIN chunk.
    #[error("not a GLB: {0}")]
    NotGlb(String),
    /// The glTF uses something this pass does not rewrite (it was written
    /// for facekit's own GLBs: float and unsigned integer accessors in the
    /// BIN chunk, no compression yet).
    #[error("cannot compact this glTF: {0}")]
    Unsupported(String),
    /// The meshopt encoder refused a view.
    #[error("meshopt could not encode buffer view {view}: {message}")]
    Meshopt {
        /// The new buffer view's index.
        view: usize,
        /// The encoder's message.
        message: String,
    },
    /// GLB sizes are 32-bit.
    #[error("the GLB would be {0} bytes, more than the format's 4 GiB limit")]
    TooLarge(u64),
    /// The JSON chunk is not glTF JSON, or could not be written.
    #[error("glTF JSON")]
    Json(#[from] serde_json::Error),
}

/// What [`compact`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CompactSummary {
    /// The GLB's size before, in bytes.
    pub bytes_before: usize,
    /// Meshes whose positions and position deltas were quantised.
    pub quantized_meshes: usize,
    /// Accessors stored as integers.
    pub quantized_accessors: usize,
    /// Position-delta accessors kept as floats (deltas too long for the
    /// mesh's 16-bit grid).
    pub float_deltas: usize,
    /// Buffer views meshopt-compressed.
    pub meshopt_views: usize,
}

/// A compacted GLB.
#[derive(Clone, Debug)]
pub struct Compacted {
    /// The whole GLB file.
    pub bytes: Vec<u8>,
    /// What was done.
    pub summary: CompactSummary,
}

const FLOAT: u64 = 5126;
const BYTE: u64 = 5120;
const UNSIGNED_BYTE: u64 = 5121;
const SHORT: u64 = 5122;
const UNSIGNED_SHORT: u64 = 5123;
const UNSIGNED_INT: u64 = 5125;
const ARRAY_BUFFER: u64 = 34962;
const ELEMENT_ARRAY_BUFFER: u64 = 34963;
const TRIANGLES: u64 = 4;

/// An accessor's values, decoded: `dense` when it has a buffer view, the
/// sparse entries when it has them.
#[derive(Clone, Debug)]
struct Data {
    width: usize,
    count: usize,
    dense: Option<Vec<f64>>,
    sparse: Option<(Vec<u32>, Vec<f64>)>,
}

impl Data {
    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.dense
            .iter()
            .flatten()
            .chain(self.sparse.iter().flat_map(|s| s.1.iter()))
            .copied()
    }

    fn map(&self, f: impl Fn(usize, f64) -> f64) -> Data {
        let w = self.width;
        Data {
            width: w,
            count: self.count,
            dense: self
                .dense
                .as_ref()
                .map(|d| d.iter().enumerate().map(|(i, &v)| f(i % w, v)).collect()),
            sparse: self.sparse.as_ref().map(|(i, v)| {
                (
                    i.clone(),
                    v.iter().enumerate().map(|(k, &x)| f(k % w, x)).collect(),
                )
            }),
        }
    }
}

/// What a mesh attribute accessor is for, which decides its encoding.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    Position(usize),
    Normal,
    TexCoord,
    Indices { triangles: bool },
    TargetPosition(usize),
    TargetNormal,
}

/// How an accessor is stored after the pass.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Encoding {
    /// As it came (float or unsigned integer).
    Keep,
    /// Floats, values divided by a grid step (position deltas too long for
    /// 16 bits).
    ScaledFloat(f64),
    /// Unsigned 16-bit on a grid: (value - origin) / step.
    GridU16 { origin: [f64; 3], step: f64 },
    /// Signed 16-bit on a grid: value / step.
    GridI16(f64),
    /// Normalised signed integers of `bytes` bytes (1 or 2).
    NormSigned(usize),
    /// Normalised unsigned 16-bit.
    NormU16,
    /// 16-bit indices.
    IndexU16,
}

/// A new buffer view's bytes and what it holds.
struct View {
    bytes: Vec<u8>,
    /// Vertex attribute views: their stride (a multiple of 4) and target.
    stride: Option<usize>,
    target: Option<u64>,
    /// Element size, for choosing the meshopt stride of other views.
    element: usize,
    /// Triangle indices: their component size (meshopt's index codec).
    triangles: Option<usize>,
    /// Image bytes are never meshopt-encoded.
    image: bool,
}

fn unsupported(s: impl Into<String>) -> CompactError {
    CompactError::Unsupported(s.into())
}

fn get_usize(v: &Value, key: &str) -> Option<usize> {
    v.get(key).and_then(Value::as_u64).map(|n| n as usize)
}

fn width_of(ty: &str) -> Result<usize, CompactError> {
    Ok(match ty {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        other => return Err(unsupported(format!("accessor type {other}"))),
    })
}

fn component_size(c: u64) -> usize {
    match c {
        BYTE | UNSIGNED_BYTE => 1,
        SHORT | UNSIGNED_SHORT => 2,
        _ => 4,
    }
}

/// Reads `n` elements of `width` components of type `component` from
/// buffer view `view` at `offset`.
fn read_view(
    json: &Value,
    bin: &[u8],
    view: usize,
    offset: usize,
    component: u64,
    width: usize,
    n: usize,
) -> Result<Vec<f64>, CompactError> {
    let v = json["bufferViews"]
        .get(view)
        .ok_or_else(|| unsupported(format!("buffer view {view} is missing")))?;
    if v.get("extensions").is_some() {
        return Err(unsupported(format!(
            "buffer view {view} has extensions (already compressed?)"
        )));
    }
    if get_usize(v, "buffer").unwrap_or(0) != 0 {
        return Err(unsupported(format!(
            "buffer view {view} is not in the GLB's BIN chunk"
        )));
    }
    let size = component_size(component);
    let stride = get_usize(v, "byteStride").unwrap_or(size * width);
    let length = get_usize(v, "byteLength").unwrap_or(0);
    // Checked: the numbers come from the file, and nothing is allocated
    // until they are known to fit in the BIN chunk.
    let short = || unsupported(format!("buffer view {view} is shorter than its accessor"));
    let start = get_usize(v, "byteOffset")
        .unwrap_or(0)
        .checked_add(offset)
        .ok_or_else(short)?;
    let need = match n.checked_sub(1) {
        None => 0,
        Some(last) => last
            .checked_mul(stride)
            .and_then(|x| x.checked_add(size * width))
            .ok_or_else(short)?,
    };
    if offset.checked_add(need).is_none_or(|end| end > length)
        || start.checked_add(need).is_none_or(|end| end > bin.len())
    {
        return Err(short());
    }
    let mut out = Vec::with_capacity(n * width);
    for i in 0..n {
        for c in 0..width {
            let at = start + i * stride + c * size;
            let b = &bin[at..at + size];
            out.push(match component {
                FLOAT => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                UNSIGNED_INT => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                UNSIGNED_SHORT => f64::from(u16::from_le_bytes([b[0], b[1]])),
                UNSIGNED_BYTE => f64::from(b[0]),
                other => {
                    return Err(unsupported(format!(
                        "component type {other} (already quantised?)"
                    )));
                }
            });
        }
    }
    Ok(out)
}

fn read_accessor(json: &Value, bin: &[u8], index: usize) -> Result<Data, CompactError> {
    let a = &json["accessors"][index];
    let component = a["componentType"].as_u64().unwrap_or(0);
    if a.get("normalized").and_then(Value::as_bool) == Some(true) {
        return Err(unsupported(format!(
            "accessor {index} is normalised (already quantised?)"
        )));
    }
    let width = width_of(a["type"].as_str().unwrap_or(""))?;
    let count =
        get_usize(a, "count").ok_or_else(|| unsupported(format!("accessor {index}: no count")))?;
    let dense = match get_usize(a, "bufferView") {
        Some(v) => Some(read_view(
            json,
            bin,
            v,
            get_usize(a, "byteOffset").unwrap_or(0),
            component,
            width,
            count,
        )?),
        None => None,
    };
    let sparse = match a.get("sparse") {
        Some(s) => {
            let n = get_usize(s, "count").unwrap_or(0);
            let iv = get_usize(&s["indices"], "bufferView")
                .ok_or_else(|| unsupported(format!("accessor {index}: sparse indices")))?;
            let ic = s["indices"]["componentType"].as_u64().unwrap_or(0);
            let io = get_usize(&s["indices"], "byteOffset").unwrap_or(0);
            let indices: Vec<u32> = read_view(json, bin, iv, io, ic, 1, n)?
                .into_iter()
                .map(|i| i as u32)
                .collect();
            if indices.iter().any(|&i| i as usize >= count) {
                return Err(unsupported(format!(
                    "accessor {index}: a sparse index past its count"
                )));
            }
            let vv = get_usize(&s["values"], "bufferView")
                .ok_or_else(|| unsupported(format!("accessor {index}: sparse values")))?;
            let vo = get_usize(&s["values"], "byteOffset").unwrap_or(0);
            Some((indices, read_view(json, bin, vv, vo, component, width, n)?))
        }
        None => None,
    };
    Ok(Data {
        width,
        count,
        dense,
        sparse,
    })
}

/// Every accessor's role in a mesh, or an error when one accessor has two.
fn roles(json: &Value) -> Result<BTreeMap<usize, Role>, CompactError> {
    let mut out: BTreeMap<usize, Role> = BTreeMap::new();
    let mut set = |acc: Option<usize>, role: Role| -> Result<(), CompactError> {
        let Some(acc) = acc else { return Ok(()) };
        match out.insert(acc, role) {
            Some(old) if old != role => Err(unsupported(format!(
                "accessor {acc} is used as {old:?} and as {role:?}"
            ))),
            _ => Ok(()),
        }
    };
    let empty = Vec::new();
    for (m, mesh) in json["meshes"]
        .as_array()
        .unwrap_or(&empty)
        .iter()
        .enumerate()
    {
        for prim in mesh["primitives"].as_array().unwrap_or(&empty) {
            let attrs = &prim["attributes"];
            set(get_usize(attrs, "POSITION"), Role::Position(m))?;
            set(get_usize(attrs, "NORMAL"), Role::Normal)?;
            for k in 0..8 {
                set(get_usize(attrs, &format!("TEXCOORD_{k}")), Role::TexCoord)?;
            }
            let triangles = prim
                .get("mode")
                .and_then(Value::as_u64)
                .unwrap_or(TRIANGLES)
                == TRIANGLES;
            set(get_usize(prim, "indices"), Role::Indices { triangles })?;
            for t in prim["targets"].as_array().unwrap_or(&empty) {
                set(get_usize(t, "POSITION"), Role::TargetPosition(m))?;
                set(get_usize(t, "NORMAL"), Role::TargetNormal)?;
            }
        }
    }
    Ok(out)
}

/// The 16-bit grid of each mesh whose positions can be quantised: every
/// primitive's positions inside it, placed by at least one node, and no
/// node skinning it (a skinned mesh ignores its node's transform).
fn grids(
    json: &Value,
    data: &BTreeMap<usize, Data>,
    roles: &BTreeMap<usize, Role>,
) -> BTreeMap<usize, ([f64; 3], f64)> {
    let empty = Vec::new();
    let nodes = json["nodes"].as_array().unwrap_or(&empty);
    let mut out = BTreeMap::new();
    for m in 0..json["meshes"].as_array().map_or(0, Vec::len) {
        let users: Vec<&Value> = nodes
            .iter()
            .filter(|n| get_usize(n, "mesh") == Some(m))
            .collect();
        if users.is_empty() || users.iter().any(|n| n.get("skin").is_some()) {
            continue;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut any = false;
        for (acc, role) in roles {
            if *role != Role::Position(m) {
                continue;
            }
            let Some(d) = data.get(acc) else { continue };
            if d.width != 3 || d.sparse.is_some() {
                // A sparse base position is legal glTF but not what this
                // pass writes; leave the mesh as floats.
                any = false;
                break;
            }
            for (i, v) in d.values().enumerate() {
                lo[i % 3] = lo[i % 3].min(v);
                hi[i % 3] = hi[i % 3].max(v);
                any = true;
            }
        }
        if !any || lo.iter().chain(&hi).any(|v| !v.is_finite()) {
            continue;
        }
        let extent = (0..3).map(|c| hi[c] - lo[c]).fold(0.0f64, f64::max);
        // Round the step to f32, the precision the node's scale carries.
        let step = f64::from((if extent > 0.0 { extent / 65535.0 } else { 1.0 }) as f32);
        out.insert(m, (lo.map(|v| f64::from(v as f32)), step));
    }
    out
}

fn encoding_for(
    role: Option<Role>,
    d: &Data,
    grids: &BTreeMap<usize, ([f64; 3], f64)>,
) -> Encoding {
    let Some(role) = role else {
        return Encoding::Keep;
    };
    let within = |lo: f64, hi: f64| d.values().all(|v| (lo..=hi).contains(&v));
    match role {
        Role::Position(m) => match grids.get(&m) {
            Some(&(origin, step)) if d.width == 3 => Encoding::GridU16 { origin, step },
            _ => Encoding::Keep,
        },
        Role::TargetPosition(m) => match grids.get(&m) {
            Some(&(_, step)) if d.width == 3 => {
                if within(-32767.0 * step, 32767.0 * step) {
                    Encoding::GridI16(step)
                } else {
                    Encoding::ScaledFloat(step)
                }
            }
            _ => Encoding::Keep,
        },
        Role::Normal if d.width == 3 && within(-1.0, 1.0) => Encoding::NormSigned(1),
        // A normal's change beyond ±1 in a component is a fold turning it
        // past 90 degrees within one interval; it is clamped (see `encode`)
        // rather than costing the whole target 32-bit floats.
        Role::TargetNormal if d.width == 3 => Encoding::NormSigned(1),
        Role::TexCoord if d.width == 2 && within(0.0, 1.0) => Encoding::NormU16,
        Role::Indices { .. } if within(0.0, 65534.0) => Encoding::IndexU16,
        _ => Encoding::Keep,
    }
}

/// The encoded values of `d` as stored: component type, whether
/// normalised, and the stored numbers (integers for integer types).
fn encode(d: &Data, enc: Encoding, component: u64) -> (u64, bool, Data) {
    match enc {
        Encoding::Keep => (component, false, d.clone()),
        Encoding::ScaledFloat(step) => (FLOAT, false, d.map(|_, v| v / step)),
        Encoding::GridU16 { origin, step } => (
            UNSIGNED_SHORT,
            false,
            d.map(|c, v| ((v - origin[c]) / step).round().clamp(0.0, 65535.0)),
        ),
        Encoding::GridI16(step) => (
            SHORT,
            false,
            d.map(|_, v| (v / step).round().clamp(-32767.0, 32767.0)),
        ),
        Encoding::NormSigned(1) => (
            BYTE,
            true,
            d.map(|_, v| (v.clamp(-1.0, 1.0) * 127.0).round()),
        ),
        Encoding::NormSigned(_) => (
            SHORT,
            true,
            d.map(|_, v| (v.clamp(-1.0, 1.0) * 32767.0).round()),
        ),
        Encoding::NormU16 => (UNSIGNED_SHORT, true, d.map(|_, v| (v * 65535.0).round())),
        Encoding::IndexU16 => (UNSIGNED_SHORT, false, d.clone()),
    }
}

/// Leaves out the sparse entries that quantised to zero: the accessor's
/// default, so the file means the same with fewer entries (the writer's
/// tiny normal changes round to nothing at 8 bits). One stays, since a
/// sparse accessor needs one.
fn drop_zero_entries(d: &mut Data) {
    let w = d.width;
    if let Some((indices, values)) = &mut d.sparse {
        let keep: Vec<usize> = (0..indices.len())
            .filter(|&k| values[k * w..(k + 1) * w].iter().any(|&v| v != 0.0))
            .collect();
        let keep = if keep.is_empty() && !indices.is_empty() {
            vec![0]
        } else {
            keep
        };
        *values = keep
            .iter()
            .flat_map(|&k| values[k * w..(k + 1) * w].to_vec())
            .collect();
        *indices = keep.iter().map(|&k| indices[k]).collect();
    }
}

fn push_component(out: &mut Vec<u8>, component: u64, v: f64) {
    match component {
        FLOAT => out.extend_from_slice(&(v as f32).to_le_bytes()),
        UNSIGNED_INT => out.extend_from_slice(&(v as u32).to_le_bytes()),
        SHORT => out.extend_from_slice(&(v as i16).to_le_bytes()),
        UNSIGNED_SHORT => out.extend_from_slice(&(v as u16).to_le_bytes()),
        BYTE => out.push(v as i8 as u8),
        _ => out.push(v as u8),
    }
}

/// `values` as bytes, `width` components an element, each element padded
/// to `stride` bytes when given.
fn pack(values: &[f64], component: u64, width: usize, stride: Option<usize>) -> Vec<u8> {
    let size = component_size(component) * width;
    let stride = stride.unwrap_or(size);
    let mut out = Vec::with_capacity(values.len() / width.max(1) * stride);
    for e in values.chunks(width) {
        for &v in e {
            push_component(&mut out, component, v);
        }
        out.resize(out.len() + stride - size, 0);
    }
    out
}

fn min_max(d: &Data, width: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (vec![f64::INFINITY; width], vec![f64::NEG_INFINITY; width]);
    for (i, v) in d.values().enumerate() {
        lo[i % width] = lo[i % width].min(v);
        hi[i % width] = hi[i % width].max(v);
    }
    // Elements a sparse accessor without a base leaves at zero.
    let covered = d.sparse.as_ref().map_or(0, |s| s.0.len());
    if d.dense.is_none() && covered < d.count {
        for c in 0..width {
            lo[c] = lo[c].min(0.0);
            hi[c] = hi[c].max(0.0);
        }
    }
    (lo, hi)
}

fn number(v: f64, component: u64) -> Value {
    if component == FLOAT {
        json!(v as f32)
    } else {
        json!(v as i64)
    }
}

/// Compacts `glb` as `how` says (see the module documentation). With
/// neither option the GLB is rewritten unchanged in meaning (views packed
/// anew).
pub fn compact(glb: &[u8], how: Compaction) -> Result<Compacted, CompactError> {
    let parsed =
        gltf::binary::Glb::from_slice(glb).map_err(|e| CompactError::NotGlb(e.to_string()))?;
    let mut json: Value = serde_json::from_slice(&parsed.json)?;
    let bin: &[u8] = parsed.bin.as_deref().unwrap_or(&[]);
    for ext in [
        "EXT_meshopt_compression",
        "KHR_meshopt_compression",
        "KHR_draco_mesh_compression",
        "KHR_mesh_quantization",
    ] {
        if json["extensionsUsed"]
            .as_array()
            .is_some_and(|u| u.iter().any(|e| e == ext))
        {
            return Err(unsupported(format!("it already uses {ext}")));
        }
    }
    if json["buffers"].as_array().is_some_and(|b| b.len() > 1)
        || json["buffers"]
            .as_array()
            .is_some_and(|b| b.iter().any(|b| b.get("uri").is_some()))
    {
        return Err(unsupported("buffers other than the GLB's BIN chunk"));
    }
    let mut summary = CompactSummary {
        bytes_before: glb.len(),
        ..Default::default()
    };
    // Roles also when only compressing: they give the views their targets
    // and strides.
    let roles = roles(&json)?;
    let accessor_count = json["accessors"].as_array().map_or(0, Vec::len);
    let mut data = BTreeMap::new();
    for a in 0..accessor_count {
        data.insert(a, read_accessor(&json, bin, a)?);
    }
    let grids = if how.quantize {
        grids(&json, &data, &roles)
    } else {
        BTreeMap::new()
    };

    // The new views: each accessor's, then the images'.
    let mut views: Vec<View> = Vec::new();
    for a in 0..accessor_count {
        let d = &data[&a];
        let role = roles.get(&a).copied();
        let acc = &mut json["accessors"][a];
        let component = acc["componentType"].as_u64().unwrap_or(FLOAT);
        let enc = if how.quantize {
            encoding_for(role, d, &grids)
        } else {
            Encoding::Keep
        };
        let (component, normalized, mut stored) = encode(d, enc, component);
        if component != FLOAT {
            drop_zero_entries(&mut stored);
        }
        match enc {
            Encoding::Keep => {}
            Encoding::ScaledFloat(_) => summary.float_deltas += 1,
            _ => summary.quantized_accessors += 1,
        }
        let size = component_size(component) * d.width;
        let vertex = matches!(
            role,
            Some(
                Role::Position(_)
                    | Role::Normal
                    | Role::TexCoord
                    | Role::TargetPosition(_)
                    | Role::TargetNormal
            )
        );
        let obj = acc
            .as_object_mut()
            .ok_or_else(|| unsupported("an accessor is not an object"))?;
        if let Some(dense) = &stored.dense {
            let stride = (vertex && !size.is_multiple_of(4)).then(|| size.div_ceil(4) * 4);
            let target = match role {
                Some(Role::Indices { .. }) => Some(ELEMENT_ARRAY_BUFFER),
                _ if vertex => Some(ARRAY_BUFFER),
                _ => None,
            };
            let triangles = match role {
                Some(Role::Indices { triangles: true }) if d.count.is_multiple_of(3) => {
                    Some(component_size(component))
                }
                _ => None,
            };
            views.push(View {
                bytes: pack(dense, component, d.width, stride),
                stride: if vertex {
                    Some(stride.unwrap_or(size))
                } else {
                    None
                },
                target,
                element: size,
                triangles,
                image: false,
            });
            obj.insert("bufferView".into(), json!(views.len() - 1));
            obj.insert("byteOffset".into(), json!(0));
        }
        if let Some((indices, values)) = &stored.sparse {
            let ic = if d.count <= 256 {
                UNSIGNED_BYTE
            } else if d.count <= 65536 {
                UNSIGNED_SHORT
            } else {
                UNSIGNED_INT
            };
            let ivals: Vec<f64> = indices.iter().map(|&i| f64::from(i)).collect();
            views.push(View {
                bytes: pack(&ivals, ic, 1, None),
                stride: None,
                target: None,
                element: component_size(ic),
                triangles: None,
                image: false,
            });
            let iv = views.len() - 1;
            views.push(View {
                bytes: pack(values, component, d.width, None),
                stride: None,
                target: None,
                element: size,
                triangles: None,
                image: false,
            });
            let vv = views.len() - 1;
            obj.insert(
                "sparse".into(),
                json!({
                    "count": indices.len(),
                    "indices": { "bufferView": iv, "byteOffset": 0, "componentType": ic },
                    "values": { "bufferView": vv, "byteOffset": 0 },
                }),
            );
        }
        obj.insert("componentType".into(), json!(component));
        if normalized {
            obj.insert("normalized".into(), json!(true));
        } else {
            obj.remove("normalized");
        }
        if enc != Encoding::Keep {
            // Positions need min/max in the stored numbers; the validator
            // checks them against the data, so recompute rather than keep.
            obj.remove("min");
            obj.remove("max");
            if matches!(role, Some(Role::Position(_) | Role::TargetPosition(_))) {
                let (lo, hi) = min_max(&stored, d.width);
                obj.insert(
                    "min".into(),
                    Value::Array(lo.iter().map(|&v| number(v, component)).collect()),
                );
                obj.insert(
                    "max".into(),
                    Value::Array(hi.iter().map(|&v| number(v, component)).collect()),
                );
            }
        }
    }
    let image_count = json["images"].as_array().map_or(0, Vec::len);
    for i in 0..image_count {
        let Some(v) = get_usize(&json["images"][i], "bufferView") else {
            continue;
        };
        let view = &json["bufferViews"][v];
        let start = get_usize(view, "byteOffset").unwrap_or(0);
        let len = get_usize(view, "byteLength").unwrap_or(0);
        let bytes = bin
            .get(start..start + len)
            .ok_or_else(|| unsupported(format!("image {i}'s buffer view is out of the BIN chunk")))?
            .to_vec();
        views.push(View {
            bytes,
            stride: None,
            target: None,
            element: 1,
            triangles: None,
            image: true,
        });
        json["images"][i]["bufferView"] = json!(views.len() - 1);
    }

    // Dequantisation: a child node per quantised mesh node, carrying the
    // grid's transform, the mesh and its morph weights.
    if !grids.is_empty() {
        summary.quantized_meshes = grids.len();
        let node_count = json["nodes"].as_array().map_or(0, Vec::len);
        let mut moved: BTreeMap<usize, usize> = BTreeMap::new();
        for n in 0..node_count {
            let Some(m) = get_usize(&json["nodes"][n], "mesh") else {
                continue;
            };
            let Some(&(origin, step)) = grids.get(&m) else {
                continue;
            };
            let node = json["nodes"][n]
                .as_object_mut()
                .ok_or_else(|| unsupported("a node is not an object"))?;
            node.remove("mesh");
            let weights = node.remove("weights");
            let new = json["nodes"].as_array().map_or(0, Vec::len);
            let mut children = vec![json!(new)];
            if let Some(c) = json["nodes"][n].get("children").and_then(Value::as_array) {
                children.extend(c.iter().cloned());
            }
            json["nodes"][n]["children"] = Value::Array(children);
            let mut child = Map::new();
            child.insert("mesh".into(), json!(m));
            child.insert("translation".into(), json!(origin.map(|v| v as f32)));
            child.insert("scale".into(), json!(vec![step as f32; 3]));
            if let Some(w) = weights {
                child.insert("weights".into(), w);
            }
            json["nodes"]
                .as_array_mut()
                .ok_or_else(|| unsupported("no nodes"))?
                .push(Value::Object(child));
            moved.insert(n, new);
        }
        // `get_mut`, not indexing: serde_json's IndexMut would add
        // `"animations": null` to a file without any.
        let animations = json.get_mut("animations").and_then(Value::as_array_mut);
        for anim in animations.into_iter().flatten() {
            for ch in anim["channels"].as_array_mut().into_iter().flatten() {
                let target = &mut ch["target"];
                if target["path"] == "weights"
                    && let Some(&new) = get_usize(target, "node").and_then(|n| moved.get(&n))
                {
                    target["node"] = json!(new);
                }
            }
        }
        add_extension(&mut json, "KHR_mesh_quantization");
    }

    // Optimise triangle order for the vertex cache before the index codec:
    // the codec compresses cache-friendly orders far better.
    let mut out_bin: Vec<u8> = Vec::new();
    let mut view_json: Vec<Value> = Vec::with_capacity(views.len());
    let mut fallback_len = 0usize;
    let align = |v: &mut Vec<u8>| v.resize(v.len().div_ceil(4) * 4, 0);
    for (i, view) in views.iter_mut().enumerate() {
        let mut obj = Map::new();
        if how.meshopt && !view.image {
            let (encoded, mode, stride, count) = meshopt_encode(i, view)?;
            summary.meshopt_views += 1;
            align(&mut out_bin);
            let at = out_bin.len();
            out_bin.extend_from_slice(&encoded);
            fallback_len = fallback_len.div_ceil(4) * 4;
            obj.insert("buffer".into(), json!(1));
            obj.insert("byteOffset".into(), json!(fallback_len));
            obj.insert("byteLength".into(), json!(count * stride));
            fallback_len += count * stride;
            obj.insert(
                "extensions".into(),
                json!({ "EXT_meshopt_compression": {
                    "buffer": 0,
                    "byteOffset": at,
                    "byteLength": encoded.len(),
                    "byteStride": stride,
                    "count": count,
                    "mode": mode,
                }}),
            );
        } else {
            align(&mut out_bin);
            obj.insert("buffer".into(), json!(0));
            obj.insert("byteOffset".into(), json!(out_bin.len()));
            obj.insert("byteLength".into(), json!(view.bytes.len()));
            out_bin.extend_from_slice(&view.bytes);
        }
        if let Some(s) = view.stride {
            obj.insert("byteStride".into(), json!(s));
        }
        if let Some(t) = view.target {
            obj.insert("target".into(), json!(t));
        }
        view_json.push(Value::Object(obj));
    }
    align(&mut out_bin);
    let root = json
        .as_object_mut()
        .ok_or_else(|| unsupported("the glTF JSON is not an object"))?;
    if view_json.is_empty() {
        root.remove("bufferViews");
    } else {
        root.insert("bufferViews".into(), Value::Array(view_json));
    }
    let mut buffers = Vec::new();
    if !out_bin.is_empty() || summary.meshopt_views > 0 {
        buffers.push(json!({ "byteLength": out_bin.len() }));
    }
    if summary.meshopt_views > 0 {
        buffers.push(json!({
            "byteLength": fallback_len,
            "extensions": { "EXT_meshopt_compression": { "fallback": true } },
        }));
    }
    if buffers.is_empty() {
        root.remove("buffers");
    } else {
        root.insert("buffers".into(), Value::Array(buffers));
    }
    if summary.meshopt_views > 0 {
        add_extension(&mut json, "EXT_meshopt_compression");
    }

    let mut json_bytes = serde_json::to_vec(&json)?;
    json_bytes.resize(json_bytes.len().div_ceil(4) * 4, b' ');
    let total = 12
        + 8
        + json_bytes.len() as u64
        + if out_bin.is_empty() {
            0
        } else {
            8 + out_bin.len() as u64
        };
    if total > u64::from(u32::MAX) {
        return Err(CompactError::TooLarge(total));
    }
    let mut bytes = Vec::with_capacity(total as usize);
    bytes.extend_from_slice(b"glTF");
    bytes.extend_from_slice(&2u32.to_le_bytes());
    bytes.extend_from_slice(&(total as u32).to_le_bytes());
    bytes.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    bytes.extend_from_slice(b"JSON");
    bytes.extend_from_slice(&json_bytes);
    if !out_bin.is_empty() {
        bytes.extend_from_slice(&(out_bin.len() as u32).to_le_bytes());
        bytes.extend_from_slice(b"BIN\0");
        bytes.extend_from_slice(&out_bin);
    }
    Ok(Compacted { bytes, summary })
}

/// Adds `name` to `extensionsUsed` and `extensionsRequired` (both
/// extensions this pass writes need a loader that knows them).
fn add_extension(json: &mut Value, name: &str) {
    for key in ["extensionsUsed", "extensionsRequired"] {
        let list = json
            .as_object_mut()
            .map(|o| o.entry(key).or_insert_with(|| json!([])));
        if let Some(Value::Array(l)) = list
            && !l.iter().any(|e| e == name)
        {
            l.push(json!(name));
        }
    }
}

/// One view meshopt-encoded: the bytes, the mode, the stride and count the
/// extension records. Views that are no vertex attributes (sparse indices
/// and values, animation samples) are encoded as attribute streams of a
/// stride that is a multiple of 4 and of their element size, padded.
fn meshopt_encode(
    index: usize,
    view: &mut View,
) -> Result<(Vec<u8>, &'static str, usize, usize), CompactError> {
    let failed = |e: meshopt::Error| CompactError::Meshopt {
        view: index,
        message: e.to_string(),
    };
    if let Some(size) = view.triangles {
        let indices: Vec<u32> = if size == 2 {
            view.bytes
                .chunks_exact(2)
                .map(|c| u32::from(u16::from_le_bytes([c[0], c[1]])))
                .collect()
        } else {
            view.bytes
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let vertices = indices.iter().max().map_or(0, |&m| m as usize + 1);
        let ordered = meshopt::optimize_vertex_cache(&indices, vertices);
        view.bytes = ordered
            .iter()
            .flat_map(|&i| {
                if size == 2 {
                    (i as u16).to_le_bytes().to_vec()
                } else {
                    i.to_le_bytes().to_vec()
                }
            })
            .collect();
        let encoded = meshopt::encode_index_buffer(&ordered, vertices).map_err(failed)?;
        return Ok((encoded, "TRIANGLES", size, ordered.len()));
    }
    let stride = match view.stride {
        Some(s) => s,
        None => {
            let e = view.element.max(1);
            // lcm(e, 4)
            let g = gcd(e, 4);
            e / g * 4
        }
    };
    if stride > 256 {
        return Err(CompactError::Meshopt {
            view: index,
            message: format!("stride {stride} is past meshopt's 256"),
        });
    }
    view.bytes
        .resize(view.bytes.len().div_ceil(stride) * stride, 0);
    let count = view.bytes.len() / stride;
    let encoded = encode_attributes(&view.bytes, stride).map_err(failed)?;
    Ok((encoded, "ATTRIBUTES", stride, count))
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The vertex codec over `bytes` as elements of `stride` bytes. The crate's
/// encoder takes a slice of a type of that size, so strides map to byte
/// arrays.
fn encode_attributes(bytes: &[u8], stride: usize) -> meshopt::Result<Vec<u8>> {
    fn with<const N: usize>(bytes: &[u8]) -> meshopt::Result<Vec<u8>> {
        let elements: Vec<[u8; N]> = bytes
            .chunks_exact(N)
            .map(|c| c.try_into().expect("chunks of N"))
            .collect();
        // Version 0: the bitstream EXT_meshopt_compression specifies (the
        // crate's default, version 1, needs a newer decoder).
        meshopt::encoding::encode_vertex_buffer_level(&elements, 2, Some(0))
    }
    macro_rules! strides {
        ($($n:literal)*) => {
            match stride {
                $($n => with::<$n>(bytes),)*
                _ => Err(meshopt::Error::Memory(format!("stride {stride}").into())),
            }
        };
    }
    strides!(4 8 12 16 20 24 28 32 36 40 44 48 52 56 60 64 68 72 76 80 84 88 92 96 100 104 108 112
        116 120 124 128 132 136 140 144 148 152 156 160 164 168 172 176 180 184 188 192 196 200
        204 208 212 216 220 224 228 232 236 240 244 248 252 256)
}
