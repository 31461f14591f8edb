// An inert stand-in for skia-canvas (see preload.js): every 2D context call
// does nothing.
class Canvas {
  getContext() {
    return new Proxy({}, { get: (t, k) => (k in t ? t[k] : () => undefined), set: (t, k, v) => ((t[k] = v), true) });
  }
  toURLSync() {
    return "data:,";
  }
}
module.exports = { Canvas };
