// Morph targets as three.js GLTFLoader (with MeshoptDecoder, so meshopt-compressed and
// quantised files load as a page loads them) makes of a GLB. One JSON line out; the Rust
// tests assert on it. Two modes:
//
//   node morphs.mjs survive BEFORE.glb AFTER.glb
//     Did every morph target of BEFORE survive a tool (gltf-transform, gltfpack) into AFTER
//     with its name, moving the same vertices by the same amounts? Tools weld, reorder,
//     merge and quantise vertices, so vertices are matched by their rest position in world
//     space, and targets by name over all meshes (a tool may join or split meshes).
//
//   node morphs.mjs gzip FILE
//     The file's size and its gzip -9 size (what it costs over the wire).
//
//   node morphs.mjs frame A.glb B.glb TIME
//     The two files' animations played to TIME (an AnimationMixer, as a page plays them):
//     the largest distance between a vertex of A and the same vertex of B (meshes in
//     traversal order, vertices by index: for files with the same vertex order, e.g. a GLB
//     and its compacted twin), morphs and node transforms applied.
import fs from 'node:fs';
import zlib from 'node:zlib';
import { AnimationMixer, Box3, Texture, Vector3 } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

async function load(file) {
  const bytes = fs.readFileSync(file);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  // Node has no image decoder: a blank texture stands in for each glTF texture.
  const loader = new GLTFLoader()
    .setMeshoptDecoder(MeshoptDecoder)
    .register(() => ({ name: 'facekit_blank_textures', loadTexture: () => Promise.resolve(new Texture()) }));
  const gltf = await new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
  gltf.scene.updateMatrixWorld(true);
  return gltf;
}

function meshes(scene) {
  const out = [];
  scene.traverse((o) => {
    if (o.isMesh) out.push(o);
  });
  return out;
}

function sceneSize(scene) {
  const box = new Box3().setFromObject(scene, true);
  return box.getSize(new Vector3()).length();
}

// Per target name: [x, y, z, dx, dy, dz] of every vertex, in world space at rest.
function targets(scene) {
  const byName = new Map();
  const p = new Vector3(), d = new Vector3(), q = new Vector3();
  for (const mesh of meshes(scene)) {
    const geometry = mesh.geometry;
    const position = geometry.attributes.position;
    const morphs = geometry.morphAttributes.position || [];
    const dict = mesh.morphTargetDictionary || {};
    const names = [];
    for (const [name, index] of Object.entries(dict)) names[index] = name;
    morphs.forEach((morph, t) => {
      const name = names[t] ?? `(unnamed ${mesh.name} #${t})`;
      const rows = byName.get(name) ?? [];
      for (let i = 0; i < position.count; i++) {
        p.fromBufferAttribute(position, i);
        d.fromBufferAttribute(morph, i);
        if (!geometry.morphTargetsRelative) d.sub(p);
        q.copy(p).add(d).applyMatrix4(mesh.matrixWorld);
        p.applyMatrix4(mesh.matrixWorld);
        rows.push([p.x, p.y, p.z, q.x - p.x, q.y - p.y, q.z - p.z]);
      }
      byName.set(name, rows);
    });
  }
  return byName;
}

// Vertices by position on a grid of cell `tol`: the candidates within `tol` of a point.
function grid(rows, tol) {
  const cells = new Map();
  const key = (x, y, z) => `${Math.floor(x / tol)},${Math.floor(y / tol)},${Math.floor(z / tol)}`;
  for (const r of rows) {
    const k = key(r[0], r[1], r[2]);
    if (!cells.has(k)) cells.set(k, []);
    cells.get(k).push(r);
  }
  return (x, y, z) => {
    const [i, j, k] = [Math.floor(x / tol), Math.floor(y / tol), Math.floor(z / tol)];
    const out = [];
    for (let a = -1; a <= 1; a++)
      for (let b = -1; b <= 1; b++)
        for (let c = -1; c <= 1; c++) out.push(...(cells.get(`${i + a},${j + b},${k + c}`) ?? []));
    return out;
  };
}

const dist = (a, b, o) => Math.hypot(a[o] - b[o], a[o + 1] - b[o + 1], a[o + 2] - b[o + 2]);

// The vertices of `from` that a target moves by more than `moved` with no vertex of `to`
// within `tol` of its position whose delta is within `tol` of its delta: `absent` when `to`
// has no vertex there at all (a simplifier removed it), `wrong` when it has one that moves
// otherwise (a lost or misassigned delta).
function unmatched(from, to, tol, moved) {
  const near = grid(to, tol);
  let absent = 0, wrong = 0, movedCount = 0;
  const examples = [];
  for (const r of from) {
    if (Math.hypot(r[3], r[4], r[5]) <= moved) continue;
    movedCount += 1;
    const there = near(r[0], r[1], r[2]).filter((s) => dist(r, s, 0) <= tol);
    if (there.some((s) => dist(r, s, 3) <= tol)) continue;
    if (there.length === 0) absent += 1;
    else {
      wrong += 1;
      if (examples.length < 3) examples.push(r.map((v) => +v.toPrecision(6)));
    }
  }
  return { moved: movedCount, absent, wrong, examples };
}

const [mode, fileA, fileB, arg] = process.argv.slice(2);
if (mode === 'gzip') {
  // What a server's gzip sends: the file's bytes and its gzip -9 size.
  const bytes = fs.readFileSync(fileA);
  console.log(JSON.stringify({ bytes: bytes.length, gzip: zlib.gzipSync(bytes, { level: 9 }).length }));
  process.exit(0);
}
const a = await load(fileA), b = await load(fileB);
if (mode === 'survive') {
  const size = sceneSize(a.scene);
  // Tools quantise positions and deltas to 14-16 bits of the scene's size (gltfpack's
  // default is 14): a thousandth of it is far above their step and far below any motion
  // a face target makes.
  const tol = size * 1e-3, moved = 4 * tol;
  const ta = targets(a.scene), tb = targets(b.scene);
  const names = [...ta.keys()];
  const missing = names.filter((n) => !tb.has(n));
  const extra = [...tb.keys()].filter((n) => !ta.has(n));
  const perName = {};
  // Per direction: BEFORE's moving vertices not moving so in AFTER (`absent`: removed,
  // `wrong`: moving otherwise), and AFTER's moving vertices that BEFORE does not move so.
  let moving = 0, absentVertices = 0, wrongVertices = 0, gainedVertices = 0;
  for (const n of names.filter((n) => tb.has(n))) {
    const lost = unmatched(ta.get(n), tb.get(n), tol, moved);
    const gained = unmatched(tb.get(n), ta.get(n), tol, moved);
    if (lost.moved > 0) moving += 1;
    absentVertices += lost.absent;
    wrongVertices += lost.wrong;
    gainedVertices += gained.absent + gained.wrong;
    if (lost.wrong || gained.absent || gained.wrong) perName[n] = { lost, gained };
  }
  console.log(JSON.stringify({
    size,
    targets: names.length,
    targetsAfter: tb.size,
    moving,
    missing,
    extra,
    absentVertices,
    wrongVertices,
    gainedVertices,
    differing: Object.keys(perName).length,
    firstDiffering: Object.fromEntries(Object.entries(perName).slice(0, 3)),
    meshesBefore: meshes(a.scene).length,
    meshesAfter: meshes(b.scene).length,
  }));
} else if (mode === 'frame') {
  const time = Number(arg);
  for (const g of [a, b]) {
    const mixer = new AnimationMixer(g.scene);
    for (const clip of g.animations) mixer.clipAction(clip).play();
    mixer.setTime(time);
    g.scene.updateMatrixWorld(true);
  }
  const ma = meshes(a.scene), mb = meshes(b.scene);
  if (ma.length !== mb.length) throw new Error(`${ma.length} meshes vs ${mb.length}`);
  const size = sceneSize(a.scene);
  let worst = 0, worstOverBound = 0, vertices = 0, moved = 0;
  const p = new Vector3(), q = new Vector3(), rest = new Vector3();
  ma.forEach((m, k) => {
    const n = mb[k];
    const count = m.geometry.attributes.position.count;
    if (n.geometry.attributes.position.count !== count) throw new Error(`mesh ${k}: vertex counts differ`);
    // B's quantisation step in world units: a quantised mesh's node scales the integer grid
    // to the model, so its world scale is one step. Each stored value is off by at most half
    // a step per axis: the base position once, every delta times its weight.
    const step = n.matrixWorld.getMaxScaleOnAxis();
    const weights = (n.morphTargetInfluences || []).reduce((s, w) => s + Math.abs(w), 0);
    const bound = step * 0.5 * Math.sqrt(3) * (1 + weights) + 1e-6 * size;
    for (let i = 0; i < count; i++) {
      // getVertexPosition applies the morph targets at the mesh's current influences.
      m.getVertexPosition(i, p).applyMatrix4(m.matrixWorld);
      n.getVertexPosition(i, q).applyMatrix4(n.matrixWorld);
      rest.fromBufferAttribute(m.geometry.attributes.position, i).applyMatrix4(m.matrixWorld);
      worst = Math.max(worst, p.distanceTo(q));
      worstOverBound = Math.max(worstOverBound, p.distanceTo(q) / bound);
      if (p.distanceTo(rest) > 1e-4 * size) moved += 1;
      vertices += 1;
    }
  });
  const influences = ma.reduce((s, m) => s + (m.morphTargetInfluences || []).filter((w) => w !== 0).length, 0);
  console.log(JSON.stringify({ size, vertices, moved, influences, worst, worstOverBound }));
} else {
  throw new Error(`unknown mode ${mode}: survive or frame`);
}
