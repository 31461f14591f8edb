// three.js VRMLLoader parse only, one file per process, for facekit's VRML benchmark.
// usage: node parse.mjs in.wrl   -> one JSON line: {"ok":true,"parse_ms":...} or {"ok":false,"error":"..."}
// Loaded the way ../../shared/tools/three-vrml2glb.mjs loads it: no DOM, so textures become empty
// Texture objects (image decoding is not part of parsing).
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
globalThis.self ??= globalThis;
const THREE = await import('three');
THREE.TextureLoader.prototype.load = function () { return new THREE.Texture(); };
const { VRMLLoader } = await import('three/examples/jsm/loaders/VRMLLoader.js');
const inp = process.argv[2];
let buf = fs.readFileSync(inp);
if (buf[0] === 0x1f && buf[1] === 0x8b) buf = zlib.gunzipSync(buf); // VRMLLoader has no gzip support
const text = buf.toString('utf8');
// VRMLLoader reports syntax errors with console.error and then throws; keep stdout to our one line.
console.error = () => {};
const t0 = performance.now();
try {
  const scene = new VRMLLoader().parse(text, path.dirname(path.resolve(inp)) + '/');
  const t1 = performance.now();
  let nodes = 0;
  scene.traverse(() => { nodes++; });
  process.stdout.write(JSON.stringify({ ok: true, parse_ms: t1 - t0, objects: nodes }) + '\n');
} catch (e) {
  process.stdout.write(JSON.stringify({ ok: false, parse_ms: performance.now() - t0, error: String(e.message ?? e).split('\n')[0] }) + '\n');
}
