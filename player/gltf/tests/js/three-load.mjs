// node three-load.mjs FILE.glb -> one JSON line: what three.js GLTFLoader
// makes of the file (vertices, morph targets, their names, animations).
import fs from 'node:fs';
import { Texture } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
// Compact GLBs (facekit convert --compact) need it; others load as before.
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const file = process.argv[2];
const bytes = fs.readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
// Node has no image decoder: a loader plugin stands in a blank texture for
// each glTF texture (the validator checks the image data itself).
let textures = 0;
const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).register(() => ({
  name: 'facekit_blank_textures',
  loadTexture: () => {
    textures += 1;
    return Promise.resolve(new Texture());
  },
}));
const gltf = await new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
let meshes = 0, vertices = 0, morphTargets = 0, named = 0;
// Per mesh, its morph target names in target order (morphTargetDictionary).
const meshMorphNames = [];
gltf.scene.traverse((o) => {
  if (!o.isMesh) return;
  meshes += 1;
  vertices += o.geometry.attributes.position.count;
  const morphs = o.geometry.morphAttributes.position || [];
  morphTargets += morphs.length;
  named += Object.keys(o.morphTargetDictionary || {}).length;
  const dict = o.morphTargetDictionary || {};
  meshMorphNames.push(Object.keys(dict).sort((x, y) => dict[x] - dict[y]));
});
const animations = gltf.animations.map((a) => ({ name: a.name, duration: a.duration, tracks: a.tracks.length }));
console.log(JSON.stringify({ meshes, vertices, morphTargets, namedMorphTargets: named, meshMorphNames, textures, animations }));
