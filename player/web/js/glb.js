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
// EXT_meshopt_compression (facekit convert --meshopt / --compact): views encoded with
// meshoptimizer's vertex codec (version 0) or index codec (versions 0, 1), ported from its
// decoder (vendor/src/vertexcodec.cpp, indexcodec.cpp) so that reading stays synchronous and
// the page needs no extra module. Filters are not written by facekit and not read.
function decodeVertices(out, count, stride, src, name) {
  const bad = (what) => fail(name, `meshopt vertex data: ${what}`);
  if (src.length < 1 + stride || (src[0] & 0xf0) !== 0xa0) bad('no version 0 header');
  if ((src[0] & 0x0f) !== 0) bad(`version ${src[0] & 0x0f} (facekit writes 0)`);
  const last = src.slice(src.length - stride);
  const blockMax = Math.min((8192 / stride) & ~15, 256);
  const buffer = new Uint8Array(256);
  let at = 1;
  for (let first = 0; first < count; first += blockMax) {
    const n = Math.min(blockMax, count - first);
    const aligned = (n + 15) & ~15;
    for (let k = 0; k < stride; k++) {
      const header = at;
      at += ((aligned >> 4) + 3) >> 2;
      for (let g = 0; g < aligned >> 4; g++) {
        const bits = (src[header + (g >> 2)] >> ((g & 3) * 2)) & 3;
        const into = g * 16;
        if (bits === 0) buffer.fill(0, into, into + 16);
        else if (bits === 3) {
          if (at + 16 > src.length) bad('truncated');
          buffer.set(src.subarray(at, at + 16), into);
          at += 16;
        } else {
          const width = bits === 1 ? 2 : 4;
          const sentinel = (1 << width) - 1;
          let extra = at + width * 2; // the packed bits, then the values that did not fit
          for (let i = 0; i < 16; i++) {
            const byte = src[at + ((i * width) >> 3)];
            const v = (byte >> (8 - width - ((i * width) & 7))) & sentinel;
            buffer[into + i] = v === sentinel ? src[extra++] : v;
          }
          at = extra;
          if (at > src.length) bad('truncated');
        }
      }
      let p = last[k];
      for (let i = 0; i < n; i++) {
        const z = buffer[i];
        p = (p + ((z >> 1) ^ -(z & 1))) & 255;
        out[(first + i) * stride + k] = p;
      }
      last[k] = p;
    }
  }
  if (src.length - at !== Math.max(stride, 32)) bad('the data does not end where its tail begins');
}

function decodeIndices(out, count, size, src, name) {
  const bad = (what) => fail(name, `meshopt index data: ${what}`);
  if (count % 3 !== 0 || src.length < 1 + count / 3 + 16) bad('too short');
  if ((src[0] & 0xf0) !== 0xe0 || (src[0] & 0x0f) > 1) bad('no version 0 or 1 header');
  const view = size === 2 ? new Uint16Array(count) : new Uint32Array(count);
  const edges = new Array(32).fill(0xffffffff);
  const verts = new Array(16).fill(0xffffffff);
  let eo = 0, vo = 0, next = 0, last = 0;
  const fecmax = (src[0] & 0x0f) >= 1 ? 13 : 15;
  let code = 1;
  const codeEnd = 1 + count / 3;
  let data = codeEnd;
  const safeEnd = src.length - 16;
  const pushEdge = (a, b) => { edges[eo * 2] = a; edges[eo * 2 + 1] = b; eo = (eo + 1) & 15; };
  const pushVert = (v, cond = true) => { verts[vo] = v; vo = (vo + (cond ? 1 : 0)) & 15; };
  const index = () => {
    let v = 0, shift = 0;
    for (let i = 0; i < 5; i++) {
      const g = src[data++];
      v |= (g & 127) << shift;
      shift += 7;
      if (g < 128) break;
    }
    v >>>= 0;
    last = (last + ((v >>> 1) ^ -(v & 1))) >>> 0;
    return last;
  };
  let t = 0;
  const write = (a, b, c) => { view[t++] = a; view[t++] = b; view[t++] = c; };
  while (code < codeEnd) {
    const tri = src[code++];
    if (tri < 0xf0) {
      const e = (eo - 1 - (tri >> 4)) & 15;
      const a = edges[e * 2], b = edges[e * 2 + 1];
      const fec = tri & 15;
      let c;
      if (fec < fecmax) {
        c = fec === 0 ? next : verts[(vo - 1 - fec) & 15];
        if (fec === 0) next++;
        pushVert(c, fec === 0);
      } else {
        if (data > safeEnd) bad('truncated');
        c = fec !== 15 ? (last = (last + fec * 2 - 27) >>> 0) : index();
        pushVert(c);
      }
      pushEdge(c, b);
      pushEdge(a, c);
      write(a, b, c);
    } else if (tri < 0xfe) {
      const aux = src[safeEnd + (tri & 15)];
      const feb = aux >> 4, fec = aux & 15;
      const a = next++;
      const b = feb === 0 ? next : verts[(vo - feb) & 15];
      if (feb === 0) next++;
      const c = fec === 0 ? next : verts[(vo - fec) & 15];
      if (fec === 0) next++;
      write(a, b, c);
      pushVert(a); pushVert(b, feb === 0); pushVert(c, fec === 0);
      pushEdge(b, a); pushEdge(c, b); pushEdge(a, c);
    } else {
      if (data > safeEnd) bad('truncated');
      const aux = src[data++];
      const fea = tri === 0xfe ? 0 : 15, feb = aux >> 4, fec = aux & 15;
      if (aux === 0) next = 0;
      let a = fea === 0 ? next++ : 0;
      let b = feb === 0 ? next++ : verts[(vo - feb) & 15];
      let c = fec === 0 ? next++ : verts[(vo - fec) & 15];
      if (fea === 15) a = index();
      if (feb === 15) b = index();
      if (fec === 15) c = index();
      write(a, b, c);
      pushVert(a); pushVert(b, feb === 0 || feb === 15); pushVert(c, fec === 0 || fec === 15);
      pushEdge(b, a); pushEdge(c, b); pushEdge(a, c);
    }
  }
  if (data !== safeEnd) bad('the data does not end where its table begins');
  out.set(new Uint8Array(view.buffer));
}

// The GLB's meshopt views decoded into one new buffer 0 (the views re-pointed at it), so
// the accessor reader sees a plain GLB.
export function unpackMeshopt(json, bin, name) {
  const views = json.bufferViews ?? [];
  if (!views.some((v) => v.extensions?.EXT_meshopt_compression)) return bin;
  let total = bin.length;
  const placed = views.map((v) => {
    const at = (total + 3) & ~3;
    total = at + (v.byteLength ?? 0);
    return at;
  });
  if (total > 1 << 30) fail(name, `the decoded buffers would be ${total} bytes`);
  const out = new Uint8Array(total);
  out.set(bin);
  views.forEach((v, i) => {
    const m = v.extensions?.EXT_meshopt_compression;
    const len = v.byteLength ?? 0;
    if (m) {
      if ((m.buffer ?? 0) !== 0) fail(name, `bufferView ${i}: meshopt data outside the GLB's own buffer`);
      const start = m.byteOffset ?? 0;
      if (start + m.byteLength > bin.length) fail(name, `bufferView ${i}: meshopt data runs past the BIN chunk`);
      if (m.count * m.byteStride > len) fail(name, `bufferView ${i}: ${m.count} x ${m.byteStride} bytes do not fit its ${len}`);
      if (m.filter && m.filter !== 'NONE') fail(name, `bufferView ${i}: meshopt filter ${m.filter} is not read`);
      const src = bin.subarray(start, start + m.byteLength);
      const dst = out.subarray(placed[i], placed[i] + m.count * m.byteStride);
      if (m.mode === 'ATTRIBUTES') decodeVertices(dst, m.count, m.byteStride, src, name);
      else if (m.mode === 'TRIANGLES') decodeIndices(dst, m.count, m.byteStride, src, name);
      else fail(name, `bufferView ${i}: meshopt mode ${m.mode} is not read`);
    } else {
      if ((v.buffer ?? 0) !== 0) fail(name, `bufferView ${i}: only the GLB's own buffer 0 is read`);
      const start = v.byteOffset ?? 0;
      if (start + len > bin.length) fail(name, `bufferView ${i} runs past the BIN chunk`);
      out.set(bin.subarray(start, start + len), placed[i]);
    }
    v.buffer = 0;
    v.byteOffset = placed[i];
    delete v.extensions;
  });
  return out;
}

export function glbToCompact(bytes, name = 'face.glb') {
  const glb = container(bytes, name);
  const json = glb.json;
  for (const ext of json.extensionsRequired ?? []) {
    if (ext !== 'KHR_mesh_quantization' && ext !== 'EXT_meshopt_compression') {
      fail(name, `the GLB requires ${ext}, which the page does not read`);
    }
  }
  const bin = unpackMeshopt(json, glb.bin, name);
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
          // glTF culls a material's back faces unless it is doubleSided.
          solid: mat.doubleSided !== true,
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
  for (const c of 'FKF2') w.u8(c.charCodeAt(0));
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
    w.u8(m.solid ? 1 : 0);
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
