// Loaded with `node -r` before X_ITE. skia-canvas ships its native code as a
// prebuilt binary downloaded at install time, which this project does not
// allow (install-test-deps passes --ignore-scripts); X_ITE only needs a 2D
// context object to exist while parsing, so skia-canvas resolves to an inert
// stand-in. Node 20 lacks Float16Array, which X_ITE references.
const Module = require("module");
const path = require("path");
const resolve = Module._resolveFilename;
Module._resolveFilename = function (request, ...rest) {
  if (request === "skia-canvas") return path.join(__dirname, "skia-canvas-inert.js");
  return resolve.call(this, request, ...rest);
};
if (typeof globalThis.Float16Array === "undefined") globalThis.Float16Array = Float32Array;
