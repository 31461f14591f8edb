// The GPU path of facekit.js, imported only when a page draws with it (so
// the core payload carries none of it): the FAT mesh tables of a face as
// morph targets, which facekit-gpu.wasm computes once per face
// (player/web/src/morph.rs, MorphSet::to_bytes), weighted each frame here
// from the core's table inputs and applied in a vertex shader.
//
// The morph pass keeps the neutral mesh on the GPU and runs a vertex shader
// once per vertex (points, rasteriser off), whose outputs transform
// feedback writes into the buffers the draw reads: each vertex reads its
// own morph entries (aMorph: first entry, count; two RGBA32F texels each in
// uEntries: position delta and target, normal delta) and the frame's
// weight of each entry's target (uWeights, one R32F texel a target). Run in
// the draw's vertex shader instead, a vertex would be morphed again for
// every triangle the vertex cache misses it in.
const MORPH = `#version 300 es
uniform highp sampler2D uEntries;
uniform highp sampler2D uWeights;
in vec3 aPos;
in vec3 aNormal;
in uvec2 aMorph;
out vec3 oPos;
out vec3 oNormal;
void main() {
  vec3 p = aPos;
  vec3 n = aNormal;
  int w = textureSize(uEntries, 0).x;
  int ww = textureSize(uWeights, 0).x;
  for (uint i = 0u; i < aMorph.y; i++) {
    int e = int(aMorph.x + i) * 2;
    ivec2 at = ivec2(e % w, e / w);
    vec4 d = texelFetch(uEntries, at, 0);
    int t = int(d.w);
    float k = texelFetch(uWeights, ivec2(t % ww, t / ww), 0).r;
    if (k != 0.0) {
      p += d.xyz * k;
      n += texelFetch(uEntries, at + ivec2(1, 0), 0).xyz * k;
    }
  }
  oPos = p;
  oNormal = n;
  gl_Position = vec4(0.0);
}`;

// Morph entries in a texture this wide (texels; even, so an entry's two
// texels share a row): WebGL2 guarantees at least 2048.
const TEX_WIDTH = 2048;

function shader(gl, type, text) {
  const s = gl.createShader(type);
  gl.shaderSource(s, text);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}

/** Fills float texture `tex` on unit `unit`: TEX_WIDTH x `rows` texels, read with texelFetch. */
function texture(gl, unit, tex, internal, format, rows, data) {
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D, tex);
  // Float textures filter only with an extension, and a texture that asks
  // for mipmaps it lacks reads as zero: nearest, one level.
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texImage2D(gl.TEXTURE_2D, 0, internal, TEX_WIDTH, rows, 0, format, gl.FLOAT, data);
}

/**
 * The morph targets of one face on the GPU. `bytes`: what facekit-gpu.wasm
 * made of the face (MorphSet::to_bytes). `fits` is false when the entries
 * do not fit one texture (the CPU path draws then); the GPU objects are
 * made only when they do.
 */
export class GpuMorph {
  constructor(gl, bytes) {
    const buf = bytes.buffer.byteLength === bytes.length && bytes.byteOffset === 0 ? bytes.buffer : bytes.slice().buffer;
    const u = new Uint32Array(buf);
    const [fatCount, targetCount, n, entries, tableCount] = u;
    this.gl = gl;
    this.vertexCount = n;
    this.fatCount = fatCount;
    // Per table: its FAT, zero border, first target and borders.
    this.tables = [];
    let at = 5;
    for (let i = 0; i < tableCount; i++) {
      const [fat, zero, first, count] = u.subarray(at, at + 4);
      this.tables.push({ fat, zero, first, borders: new Float32Array(buf, (at + 4) * 4, count) });
      at += 4 + count;
    }
    const ranges = u.subarray(at, (at += n * 2));
    const entryData = new Float32Array(buf, at * 4, entries * 8);
    at += entries * 8;
    const neutral = new Float32Array(buf, at * 4, n * 3);
    const normals = new Float32Array(buf, (at + n * 3) * 4, n * 3);
    const rows = Math.max(1, Math.ceil((entries * 2) / TEX_WIDTH));
    const max = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    this.fits = rows <= max && targetCount <= TEX_WIDTH * max;
    if (!this.fits) return;
    const prog = gl.createProgram();
    gl.attachShader(prog, shader(gl, gl.VERTEX_SHADER, MORPH));
    gl.attachShader(prog, shader(gl, gl.FRAGMENT_SHADER, '#version 300 es\nvoid main() {}'));
    gl.bindAttribLocation(prog, 0, 'aPos');
    gl.bindAttribLocation(prog, 1, 'aNormal');
    gl.bindAttribLocation(prog, 2, 'aMorph');
    gl.transformFeedbackVaryings(prog, ['oPos', 'oNormal'], gl.SEPARATE_ATTRIBS);
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
    this.prog = prog;
    gl.useProgram(prog);
    gl.uniform1i(gl.getUniformLocation(prog, 'uEntries'), 0);
    gl.uniform1i(gl.getUniformLocation(prog, 'uWeights'), 1);
    this.vao = gl.createVertexArray();
    this.feedback = gl.createTransformFeedback();
    this.buffers = [gl.createBuffer(), gl.createBuffer(), gl.createBuffer()];
    gl.bindVertexArray(this.vao);
    for (const [i, data] of [neutral, normals].entries()) {
      gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers[i]);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      gl.enableVertexAttribArray(i);
      gl.vertexAttribPointer(i, 3, gl.FLOAT, false, 0, 0);
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers[2]);
    gl.bufferData(gl.ARRAY_BUFFER, ranges, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(2);
    gl.vertexAttribIPointer(2, 2, gl.UNSIGNED_INT, 0, 0);
    gl.bindVertexArray(null);
    const data = new Float32Array(rows * TEX_WIDTH * 4);
    data.set(entryData);
    this.entryTex = gl.createTexture();
    texture(gl, 0, this.entryTex, gl.RGBA32F, gl.RGBA, rows, data);
    this.weights = new Float32Array(Math.max(1, Math.ceil(targetCount / TEX_WIDTH)) * TEX_WIDTH);
    this.weightTex = gl.createTexture();
    texture(gl, 1, this.weightTex, gl.R32F, gl.RED, this.weights.length / TEX_WIDTH, this.weights);
  }

  /**
   * Each target's weight from the FAT inputs of one frame (`inputs`: per
   * FAT its tables' variable and factor, the core's fk_table_inputs):
   * MorphSet::set_weights's arithmetic, each step rounded to f32 as there.
   */
  setWeights(inputs) {
    const f = Math.fround;
    const w = this.weights;
    w.fill(0);
    for (const t of this.tables) {
      const x = inputs[t.fat * 2];
      const factor = inputs[t.fat * 2 + 1];
      if (x === 0 || factor === 0) continue;
      // fat::eval::Segment::locate: the largest lo with borders[lo] <= x,
      // kept inside the intervals.
      const b = t.borders;
      let lo = 0;
      while (lo < b.length && b[lo] <= x) lo++;
      lo = Math.min(Math.max(lo - 1, 0), b.length - 2);
      const s = f(f(x - b[lo]) / f(b[lo + 1] - b[lo]));
      for (const [border, k] of [[lo, f(1 - s)], [lo + 1, s]]) {
        if (border === t.zero) continue;
        const target = t.first + border - (border > t.zero ? 1 : 0);
        w[target] = f(w[target] + f(k * factor));
      }
    }
  }

  /** The morph pass with the weights of `inputs`: morphed positions and normals into `posBuf` and `norBuf`. */
  run(inputs, posBuf, norBuf) {
    const gl = this.gl;
    this.setWeights(inputs);
    const w = this.weights;
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, this.weightTex);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, TEX_WIDTH, w.length / TEX_WIDTH, gl.RED, gl.FLOAT, w);
    // One point a vertex, nothing rasterised, the morphed positions and
    // normals captured into the draw's buffers.
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.entryTex);
    gl.useProgram(this.prog);
    gl.bindVertexArray(this.vao);
    // A buffer that feedback writes may be bound to no other target (the
    // page's uploads leave one bound as the array buffer).
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    gl.enable(gl.RASTERIZER_DISCARD);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, this.feedback);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, posBuf);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 1, norBuf);
    gl.beginTransformFeedback(gl.POINTS);
    gl.drawArrays(gl.POINTS, 0, this.vertexCount);
    gl.endTransformFeedback();
    // A buffer bound for feedback cannot be read by a draw.
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, null);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 1, null);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
    gl.disable(gl.RASTERIZER_DISCARD);
    gl.bindVertexArray(null);
  }

  /** Frees the GPU objects. */
  destroy() {
    const gl = this.gl;
    if (!this.fits) return;
    for (const b of this.buffers) gl.deleteBuffer(b);
    gl.deleteTexture(this.entryTex);
    gl.deleteTexture(this.weightTex);
    gl.deleteVertexArray(this.vao);
    gl.deleteTransformFeedback(this.feedback);
    gl.deleteProgram(this.prog);
  }
}
