// node vrm-load.mjs FILE.vrm -> one JSON line: what @pixiv/three-vrm makes
// of the file (meta, humanoid bones, expressions), and whether setting an
// expression moves the morph targets it binds.
import fs from 'node:fs';
import { Texture } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';

const file = process.argv[2];
const bytes = fs.readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const loader = new GLTFLoader();
// Node has no image decoder (see three-load.mjs).
loader.register(() => ({ name: 'facekit_blank_textures', loadTexture: () => Promise.resolve(new Texture()) }));
loader.register((parser) => new VRMLoaderPlugin(parser));
const gltf = await new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
const vrm = gltf.userData.vrm;
if (!vrm) {
  console.log(JSON.stringify({ vrm: false }));
  process.exit(0);
}
const influences = () => {
  let sum = 0;
  vrm.scene.traverse((o) => {
    if (o.isMesh && o.morphTargetInfluences) sum += o.morphTargetInfluences.reduce((a, b) => a + b, 0);
  });
  return sum;
};
const em = vrm.expressionManager;
const moved = {};
for (const name of ['aa', 'ih', 'ou', 'ee', 'oh', 'happy', 'blink', 'lookLeft', 'jawOpen']) {
  em.resetValues();
  vrm.update(0);
  const before = influences();
  em.setValue(name, 1.0);
  vrm.update(0);
  moved[name] = influences() - before;
}
em.resetValues();
vrm.update(0);
const human = vrm.humanoid;
const bones = ['hips', 'spine', 'chest', 'neck', 'head', 'leftHand', 'rightFoot'].filter((b) => human.getRawBoneNode(b));
// The face hangs from the head bone: find a mesh under it.
const head = human.getRawBoneNode('head');
let meshesUnderHead = 0;
head?.traverse((o) => { if (o.isMesh) meshesUnderHead += 1; });
console.log(JSON.stringify({
  vrm: true,
  metaVersion: vrm.meta.metaVersion,
  name: vrm.meta.name,
  expressions: em.expressions.map((e) => e.expressionName),
  moved,
  bones,
  meshesUnderHead,
  lookAt: vrm.lookAt ? vrm.lookAt.applier?.constructor?.name ?? 'yes' : null,
}));
