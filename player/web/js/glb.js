// A GLB reader for the subset facekit writes (player/gltf): triangle
// meshes, a node tree with TRS, materials' base colours, morph targets named
// in mesh.extras.targetNames after the FAT target and interval (`open_jaw+0`,
// `raise_l_i_eyebrow-1`, `viseme_aa+0`, `joy+0`; or a bare standard name,
// as the Oculus visemes are), as plain or sparse accessors, float or
// normalised integers (KHR_mesh_quantization). It writes the compact face
// the core wasm reads (player/web/src/compact.rs): JSON.parse does the
// container's JSON, so the wasm carries no JSON parser.
//
// A GLB does not say where a FAT's interval borders were; each interval is
// taken to span 1024 FAPU counts of a low-level FAP (one whole FAPU) or the
// whole 0..63 range of a viseme or expression weight.

const GLB_MAGIC = 0x46546c67; // 'glTF'
const FAP_INTERVAL = 1024;
const WEIGHT_INTERVAL = 63;

class GlbError extends Error {}

function fail(name, what) {
  throw new GlbError(`${name}: ${what}`);
}

const COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT4: 16 };
const TYPED = {
  5120: [Int8Array, 127], 5121: [Uint8Array, 255], 5122: [Int16Array, 32767],
  5123: [Uint16Array, 65535], 5125: [Uint32Array, 0], 5126: [Float32Array, 0],
};

/** Reads a GLB into {json, bin}. */
function container(bytes, name) {
  if (bytes.length < 20) fail(name, `${bytes.length} bytes is too short for a GLB`);
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (dv.getUint32(0, true) !== GLB_MAGIC) fail(name, 'not a GLB (expected "glTF" at byte 0)');
  if (dv.getUint32(4, true) !== 2) fail(name, `GLB version ${dv.getUint32(4, true)}, expected 2`);
  const length = Math.min(dv.getUint32(8, true), bytes.length);
  let json = null;
  let bin = null;
  for (let at = 12; at + 8 <= length;) {
    const len = dv.getUint32(at, true);
    const type = dv.getUint32(at + 4, true);
    const start = at + 8;
    if (start + len > length) fail(name, `byte ${at}: a chunk of ${len} bytes runs past the end`);
    const chunk = bytes.subarray(start, start + len);
    if (type === 0x4e4f534a && !json) {
      try {
        json = JSON.parse(new TextDecoder().decode(chunk));
      } catch (e) {
        fail(name, `byte ${start}: the JSON chunk does not parse (${e.message})`);
      }
    } else if (type === 0x004e4942 && !bin) {
      bin = chunk;
    }
    at = start + ((len + 3) & ~3);
  }
  if (!json) fail(name, 'no JSON chunk');
  return { json, bin: bin ?? new Uint8Array(0) };
}

function makeAccessors(json, bin, name) {
  const views = json.bufferViews ?? [];
  const view = (i, offset, count, elemBytes) => {
    const v = views[i];
    if (!v) fail(name, `bufferView ${i} does not exist`);
    if ((v.buffer ?? 0) !== 0) fail(name, `bufferView ${i}: only the GLB's own buffer 0 is read`);
    const start = (v.byteOffset ?? 0) + (offset ?? 0);
    const stride = v.byteStride ?? elemBytes;
    const end = count > 0 ? start + stride * (count - 1) + elemBytes : start;
    if (end > (v.byteOffset ?? 0) + v.byteLength || end > bin.length) fail(name, `bufferView ${i}: data runs past its end`);
    return { start, stride };
  };
  // Elements as a Float32Array of count * components, normalised integers scaled.
  const read = (i) => {
    const a = (json.accessors ?? [])[i];
    if (!a) fail(name, `accessor ${i} does not exist`);
    const comps = COMPONENTS[a.type];
    const t = TYPED[a.componentType];
    if (!comps || !t) fail(name, `accessor ${i}: type ${a.type} of component ${a.componentType} is not read`);
    const [Typed, max] = t;
    const size = Typed.BYTES_PER_ELEMENT;
    const out = new Float32Array(a.count * comps);
    const dv = new DataView(bin.buffer, bin.byteOffset, bin.byteLength);
    const get = (at) => {
      switch (a.componentType) {
        case 5126: return dv.getFloat32(at, true);
        case 5120: return dv.getInt8(at);
        case 5121: return dv.getUint8(at);
        case 5122: return dv.getInt16(at, true);
        case 5123: return dv.getUint16(at, true);
        default: return dv.getUint32(at, true);
      }
    };
    const scale = a.normalized && max ? 1 / max : 1;
    const fill = (target, viewIndex, offset, count) => {
      const { start, stride } = view(viewIndex, offset, count, size * comps);
      // Tightly packed aligned floats (what facekit writes): one copy.
      if (a.componentType === 5126 && stride === 4 * comps && (bin.byteOffset + start) % 4 === 0) {
        target.set(new Float32Array(bin.buffer, bin.byteOffset + start, count * comps));
        return;
      }
      for (let k = 0; k < count; k++) {
        for (let c = 0; c < comps; c++) {
          const v = get(start + k * stride + c * size) * scale;
          target[k * comps + c] = a.normalized && max && a.componentType % 2 === 0 ? Math.max(v, -1) : v;
        }
      }
    };
    if (a.bufferView !== undefined) fill(out, a.bufferView, a.byteOffset, a.count);
    if (a.sparse) {
      const s = a.sparse;
      const idxType = TYPED[s.indices.componentType];
      if (!idxType) fail(name, `accessor ${i}: sparse index component ${s.indices.componentType}`);
      const iv = view(s.indices.bufferView, s.indices.byteOffset, s.count, idxType[0].BYTES_PER_ELEMENT);
      const idx = new idxType[0](s.count);
      const dvi = new DataView(bin.buffer, bin.byteOffset, bin.byteLength);
      for (let k = 0; k < s.count; k++) {
        const at = iv.start + k * idxType[0].BYTES_PER_ELEMENT;
        idx[k] = s.indices.componentType === 5121 ? dvi.getUint8(at)
          : s.indices.componentType === 5123 ? dvi.getUint16(at, true) : dvi.getUint32(at, true);
      }
      const vals = new Float32Array(s.count * comps);
      fill(vals, s.values.bufferView, s.values.byteOffset, s.count);
      for (let k = 0; k < s.count; k++) {
        if (idx[k] >= a.count) fail(name, `accessor ${i}: sparse index ${idx[k]} is beyond its ${a.count} elements`);
        out.set(vals.subarray(k * comps, k * comps + comps), idx[k] * comps);
      }
    }
    return out;
  };
  return read;
}

/** The compact face's byte writer. */
class Writer {
  constructor() { this.parts = []; this.n = 0; this.buf = new DataView(new ArrayBuffer(1 << 16)); this.at = 0; }
  _room(k) {
    if (this.at + k > this.buf.byteLength) {
      const next = new DataView(new ArrayBuffer(Math.max(this.buf.byteLength * 2, this.at + k)));
      new Uint8Array(next.buffer).set(new Uint8Array(this.buf.buffer, 0, this.at));
      this.buf = next;
    }
  }
  u8(v) { this._room(1); this.buf.setUint8(this.at, v); this.at += 1; }
  u32(v) { this._room(4); this.buf.setUint32(this.at, v >>> 0, true); this.at += 4; }
  i32(v) { this._room(4); this.buf.setInt32(this.at, v, true); this.at += 4; }
  f32(v) { this._room(4); this.buf.setFloat32(this.at, v, true); this.at += 4; }
  fs(a) { for (const v of a) this.f32(v); }
  str(s) { const b = new TextEncoder().encode(s); this.u32(b.length); this._room(b.length); new Uint8Array(this.buf.buffer).set(b, this.at); this.at += b.length; }
  bytes() { return new Uint8Array(this.buf.buffer, 0, this.at); }
}

function roleOf(name) {
  const n = name.toLowerCase();
  if (n === 'head') return 0;
  if (/(^|[^a-z])(l|left)[_ ]?eye/.test(n) || /eye[_ ]?(l|left)$/.test(n)) return 1;
  if (/(^|[^a-z])(r|right)[_ ]?eye/.test(n) || /eye[_ ]?(r|right)$/.test(n)) return 2;
  if (n.includes('jaw')) return 3;
  if (n.includes('teeth') && /up|top/.test(n)) return 4;
  if (n.includes('teeth') && /low|bot/.test(n)) return 5;
  if (n.includes('tongue')) return 6;
  return 7;
}

/** Axis-angle [x, y, z, radians] of a unit quaternion [x, y, z, w]. */
function axisAngle(q) {
  const [x, y, z, w] = q;
  const s = Math.hypot(x, y, z);
  if (s < 1e-12) return [0, 0, 1, 0];
  return [x / s, y / s, z / s, 2 * Math.atan2(s, w)];
}

/**
 * The compact face (Uint8Array) of a GLB that facekit writes: every node a
 * transform, every triangle primitive a mesh under its node, its named
 * morph targets Facial Animation Tables. `name` is what errors call it.
 */
export function glbToCompact(bytes, name = 'face.glb') {
  const { json, bin } = container(bytes, name);
  const read = makeAccessors(json, bin, name);
  const nodes = json.nodes ?? [];
  const scene = (json.scenes ?? [])[json.scene ?? 0];
  const children = new Set(nodes.flatMap((n) => n.children ?? []));
  const roots = scene?.nodes ?? nodes.map((_, i) => i).filter((i) => !children.has(i));
  const transforms = [];
  const meshes = [];
  const used = new Set();
  const visit = (ni, parent, depth) => {
    const node = nodes[ni];
    if (!node) fail(name, `node ${ni} does not exist`);
    if (depth > 64) fail(name, `node ${ni}: nested deeper than 64`);
    if (node.matrix) fail(name, `node ${ni}: a matrix transform (facekit writes TRS) is not read`);
    let tname = node.name || `node${ni}`;
    for (let k = 2; used.has(tname); k++) tname = `${node.name || `node${ni}`}_${k}`;
    used.add(tname);
    const ti = transforms.length;
    transforms.push({
      name: tname, role: roleOf(node.name ?? ''), parent,
      t: node.translation ?? [0, 0, 0], r: axisAngle(node.rotation ?? [0, 0, 0, 1]), s: node.scale ?? [1, 1, 1],
    });
    if (node.mesh !== undefined) {
      const gm = (json.meshes ?? [])[node.mesh];
      if (!gm) fail(name, `node ${ni}: mesh ${node.mesh} does not exist`);
      const names = gm.extras?.targetNames ?? [];
      gm.primitives.forEach((p, pi) => {
        if ((p.mode ?? 4) !== 4) return;
        if (p.attributes.POSITION === undefined) fail(name, `mesh ${node.mesh} primitive ${pi}: no POSITION`);
        const positions = read(p.attributes.POSITION);
        const nv = positions.length / 3;
        const indices = p.indices !== undefined ? read(p.indices) : Float32Array.from({ length: nv }, (_, i) => i);
        for (const i of indices) if (i >= nv) fail(name, `mesh ${node.mesh} primitive ${pi}: index ${i} beyond ${nv} vertices`);
        const mat = (json.materials ?? [])[p.material] ?? {};
        const pbr = mat.pbrMetallicRoughness ?? {};
        const base = pbr.baseColorFactor ?? [1, 1, 1, 1];
        const rough = pbr.roughnessFactor ?? 1;
        const targets = (p.targets ?? []).map((t, k) => ({
          name: String(names[k] ?? `target${k}`),
          delta: t.POSITION !== undefined ? read(t.POSITION) : null,
        }));
        meshes.push({
          name: gm.primitives.length > 1 ? `${gm.name ?? `mesh${node.mesh}`}_${pi}` : (gm.name ?? `mesh${node.mesh}`),
          positions, indices, parent: ti, targets,
          diffuse: base.slice(0, 3), emissive: mat.emissiveFactor ?? [0, 0, 0],
          shininess: Math.max(0, Math.min(1, 1 - rough)), transparency: 1 - (base[3] ?? 1),
        });
      });
    }
    for (const c of node.children ?? []) visit(c, ti, depth + 1);
  };
  for (const r of roots) visit(r, -1, 0);
  if (meshes.length === 0) fail(name, 'no triangle mesh');

  // Facial Animation Tables from the morph targets: per (target, mesh) the
  // intervals above and below 0, cumulated outward from D(0) = 0.
  const fats = new Map();
  meshes.forEach((m, mi) => {
    for (const t of m.targets) {
      if (!t.delta) continue;
      const match = /^(.*)([+-])(\d+)$/.exec(t.name);
      const base = match ? match[1] : t.name;
      const key = `${base}\u0000${mi}`;
      if (!fats.has(key)) fats.set(key, { base, mesh: mi, up: [], down: [] });
      const f = fats.get(key);
      (match && match[2] === '-' ? f.down : f.up)[match ? Number(match[3]) : 0] = t.delta;
    }
  });
  const w = new Writer();
  for (const c of 'FKF1') w.u8(c.charCodeAt(0));
  w.str(name.replace(/\.glb$/i, ''));
  w.u32(meshes.length);
  for (const m of meshes) {
    w.str(m.name);
    w.u32(m.positions.length / 3);
    w.fs(m.positions);
    w.u32(0); // normals: the engine computes them from the deformed face
    w.u32(m.indices.length / 3);
    for (const i of m.indices) w.u32(i);
    w.fs(m.diffuse); w.fs([0.2, 0.2, 0.2]); w.fs(m.emissive);
    w.fs([0.2, m.shininess * 0.5, m.transparency]);
    w.i32(m.parent);
  }
  w.u32(transforms.length);
  for (const t of transforms) {
    w.str(t.name); w.u8(t.role); w.i32(t.parent);
    w.fs(t.t); w.fs(t.r); w.fs(t.s); w.fs([0, 0, 0]);
  }
  w.u32(0); // no feature points: a GLB has no FDP
  w.u8(0); // no FAPU: the tables are in the FAP's own counts
  const tables = [...fats.values()].filter((f) => f.up.some(Boolean) || f.down.some(Boolean));
  w.u32(tables.length);
  for (const f of tables) {
    const unit = /^(viseme|joy|sadness|anger|fear|disgust|surprise)/i.test(f.base) ? WEIGHT_INTERVAL : FAP_INTERVAL;
    const nUp = f.up.length;
    const nDown = f.down.length;
    const nv = meshes[f.mesh].positions.length / 3;
    // Borders from the most negative up; D at each, cumulated outward.
    const borders = [];
    for (let k = nDown; k >= 1; k--) borders.push(-k * unit);
    borders.push(0);
    for (let k = 1; k <= nUp; k++) borders.push(k * unit);
    const d = borders.map(() => new Float32Array(nv * 3));
    const zero = nDown;
    for (let k = 0; k < nUp; k++) {
      const delta = f.up[k];
      for (let j = 0; j < nv * 3; j++) d[zero + k + 1][j] = d[zero + k][j] + (delta ? delta[j] : 0);
    }
    for (let k = 0; k < nDown; k++) {
      const delta = f.down[k];
      for (let j = 0; j < nv * 3; j++) d[zero - k - 1][j] = d[zero - k][j] + (delta ? delta[j] : 0);
    }
    const moved = [];
    for (let v = 0; v < nv; v++) {
      if (d.some((b) => b[v * 3] !== 0 || b[v * 3 + 1] !== 0 || b[v * 3 + 2] !== 0)) moved.push(v);
    }
    w.u8(3); w.str(f.base);
    w.u32(1);
    w.u32(f.mesh);
    w.u32(borders.length); w.fs(borders);
    w.u32(moved.length);
    for (const v of moved) w.u32(v);
    for (const b of d) for (const v of moved) w.fs([b[v * 3], b[v * 3 + 1], b[v * 3 + 2]]);
    w.u32(0);
  }
  return w.bytes();
}
