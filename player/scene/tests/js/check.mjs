// node check.mjs LIST -> one JSON line per line of LIST ("OUT.glb<TAB>IN.wrl"):
// the Khronos glTF-Validator's counts for OUT.glb, and, when IN.wrl is
// given, what three.js VRMLLoader makes of IN.wrl (triangles of its meshes
// and their world bounding box, the Background's sky and ground spheres
// left out). Uses the npm packages of player/gltf/tests/js (installed by
// scripts/install-test-deps). Exit code 0 whatever the reports say.
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { createRequire } from 'node:module';
import { pathToFileURL, fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const packages = path.resolve(here, '../../../gltf/tests/js/package.json');
const require = createRequire(packages);
const load = (name) => import(pathToFileURL(require.resolve(name)).href);
const validator = (await load('gltf-validator')).default ?? (await load('gltf-validator'));
const threeDir = path.resolve(path.dirname(packages), 'node_modules/three');
const THREE = await import(pathToFileURL(path.join(threeDir, 'build/three.module.js')).href);
THREE.TextureLoader.prototype.load = function () { return new THREE.Texture(); };
const vrmlLoader = path.join(threeDir, 'examples/jsm/loaders/VRMLLoader.js');
const { VRMLLoader } = await import(pathToFileURL(vrmlLoader).href);
console.warn = () => {};

function three(file) {
  let buf = fs.readFileSync(file);
  if (buf[0] === 0x1f && buf[1] === 0x8b) buf = zlib.gunzipSync(buf);
  const scene = new VRMLLoader().parse(buf.toString('utf8'), path.dirname(path.resolve(file)) + '/');
  scene.updateMatrixWorld(true);
  let triangles = 0;
  const box = new THREE.Box3();
  scene.traverse((o) => {
    if (!o.isMesh || (o.material && o.material.depthTest === false)) return;
    const g = o.geometry;
    const n = (g.index ? g.index.count : g.attributes.position.count) / 3;
    if (n === 0) return;
    triangles += n;
    g.computeBoundingBox();
    box.union(g.boundingBox.clone().applyMatrix4(o.matrixWorld));
  });
  return { triangles, bounds: box.isEmpty() ? null : [box.min.toArray(), box.max.toArray()] };
}

const lines = fs.readFileSync(process.argv[2], 'utf8').split('\n').filter((l) => l.trim());
for (const line of lines) {
  const [glb, wrl] = line.split('\t');
  const out = { glb };
  try {
    const data = new Uint8Array(fs.readFileSync(glb));
    // Files the GLB names (external images) are read from its folder, so
    // the validator checks them too.
    const externalResourceFunction = (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.join(path.dirname(glb), decodeURIComponent(uri)), (err, bytes) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(bytes)));
      });
    const report = await validator.validateBytes(data, { uri: path.basename(glb), maxIssues: 20, externalResourceFunction });
    out.infos = report.issues.numInfos;
    out.codes = [...new Set(report.issues.messages.map((m) => m.code))];
    if (report.info && report.info.resources) {
      out.resources = report.info.resources.filter((r) => r.storage === 'external').map((r) => ({ uri: r.uri, mimeType: r.mimeType ?? null, image: r.image ?? null }));
    }
    out.errors = report.issues.numErrors;
    out.warnings = report.issues.numWarnings;
    out.messages = report.issues.messages.filter((m) => m.severity <= 1).slice(0, 5).map((m) => `${m.code} ${m.pointer ?? ''}: ${m.message}`);
  } catch (e) {
    out.errors = -1;
    out.messages = [String(e)];
  }
  if (wrl) {
    try {
      out.three = three(wrl);
    } catch (e) {
      out.three = { error: String(e).slice(0, 200) };
    }
  }
  console.log(JSON.stringify(out));
}
