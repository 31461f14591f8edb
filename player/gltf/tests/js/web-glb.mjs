// node web-glb.mjs COMPACT.glb QUANTISED.glb -> one JSON line: the web player's GLB reader
// (player/web/js/glb.js) on a meshopt-compressed GLB. Its meshopt decoders must give, view
// for view, the bytes of meshoptimizer's own decoder (three.js's MeshoptDecoder), and the
// face it hands the engine must be the size of the one it makes from the same GLB without
// meshopt (only the triangle order differs, the codec's vertex-cache reordering).
import fs from 'node:fs';
import { glbToCompact, unpackMeshopt } from '../../../web/js/glb.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

await MeshoptDecoder.ready;
const [compactFile, quantisedFile] = process.argv.slice(2);
const bytes = new Uint8Array(fs.readFileSync(compactFile));
const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
const jsonLength = dv.getUint32(12, true);
const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
const bin = bytes.subarray(20 + jsonLength + 8);
const before = JSON.parse(JSON.stringify(json));
const unpacked = unpackMeshopt(json, bin, compactFile);
let views = 0, triangles = 0, mismatched = 0;
before.bufferViews.forEach((v, i) => {
  const m = v.extensions?.EXT_meshopt_compression;
  if (!m) return;
  const want = new Uint8Array(m.count * m.byteStride);
  const source = bin.subarray(m.byteOffset ?? 0, (m.byteOffset ?? 0) + m.byteLength);
  MeshoptDecoder.decodeGltfBuffer(want, m.count, m.byteStride, source, m.mode, m.filter ?? 'NONE');
  const at = json.bufferViews[i].byteOffset;
  const got = unpacked.subarray(at, at + want.length);
  views += 1;
  if (m.mode === 'TRIANGLES') triangles += 1;
  if (got.length !== want.length || !want.every((b, k) => b === got[k])) mismatched += 1;
});
const face = glbToCompact(bytes, 'compact.glb');
const plain = glbToCompact(new Uint8Array(fs.readFileSync(quantisedFile)), 'compact.glb');
console.log(JSON.stringify({ views, triangles, mismatched, faceBytes: face.length, quantisedFaceBytes: plain.length }));
