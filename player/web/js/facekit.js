// facekit in a web page: loads facekit.wasm (the player engine), draws the
// face with WebGL2, and plays FAP sequences. The wasm's ABI is described in
// player/web/src/abi.rs; the API below is declared in facekit.d.ts.

const WASM_URL = new URL('facekit.wasm', import.meta.url);
let wasmPromise = null;

async function instantiate(source) {
  const res = source instanceof Response ? source : fetch(source);
  try {
    return (await WebAssembly.instantiateStreaming(res, {})).instance.exports;
  } catch (e) {
    // A server that sends another MIME type than application/wasm.
    const r = await (source instanceof Response ? source : fetch(source));
    if (!r.ok) throw new Error(`${r.url}: HTTP ${r.status}`);
    return (await WebAssembly.instantiate(await r.arrayBuffer(), {})).instance.exports;
  }
}

/** Loads and instantiates the core engine once; later calls share it. */
export function init(source = WASM_URL) {
  if (!wasmPromise) wasmPromise = instantiate(source);
  return wasmPromise;
}

// The modules loaded only when a page needs them: the demo face's builder
// and the VRML parser of facekit face model files, each turning a face into
// the compact face the core reads (player/web/src/compact.rs); the .fap
// text reader (a .fap file into a compact sequence, src/sequence.rs); the
// GPU path's morph targets of a compact face (src/morph.rs).
const faceModules = {};
function faceModule(kind, base) {
  const url = new URL(`facekit-${kind}.wasm`, base ?? import.meta.url);
  faceModules[kind] ??= instantiate(url).catch((e) => { delete faceModules[kind]; throw e; });
  return faceModules[kind];
}

/** What module `kind` makes of `bytes` (named `name`): a compact face ('demo', 'vrml'), a compact sequence ('fap'), morph targets ('gpu'). */
async function compactBy(kind, bytes, name, base) {
  const m = await faceModule(kind, base);
  const nameBytes = new TextEncoder().encode(name);
  const ptr = m.fkm_input(nameBytes.length + bytes.length);
  const moduleError = () => new Error(new TextDecoder().decode(new Uint8Array(m.memory.buffer, m.fkm_error_ptr(), m.fkm_error_len())));
  if (ptr === 0) throw moduleError();
  const input = new Uint8Array(m.memory.buffer, ptr, nameBytes.length + bytes.length);
  input.set(nameBytes);
  input.set(bytes, nameBytes.length);
  const n = m.fkm_convert(nameBytes.length);
  if (n < 0) throw moduleError();
  return new Uint8Array(m.memory.buffer, m.fkm_output(), n).slice();
}

/** What a face's bytes are, by their first bytes. */
function faceKind(bytes) {
  const head = String.fromCharCode(...bytes.subarray(0, 4));
  if (head === 'glTF') return 'glb';
  if (head === 'FKF2' || head === 'FKF1') return 'compact';
  return 'vrml'; // VRML97 text, UTF-16 or gzip: the VRML module tells
}

function errorOf(x) {
  const ptr = x.fk_error_ptr();
  const len = x.fk_error_len();
  return new Error(new TextDecoder().decode(new Uint8Array(x.memory.buffer, ptr, len)));
}

function nameOf(source, fallback) {
  if (typeof source === 'string' || source instanceof URL) {
    const path = String(source).split(/[?#]/)[0];
    return decodeURIComponent(path.slice(path.lastIndexOf('/') + 1)) || fallback;
  }
  return fallback;
}

async function bytesOf(source) {
  if (source instanceof Uint8Array) return source;
  if (source instanceof ArrayBuffer) return new Uint8Array(source);
  if (typeof source === 'string' || source instanceof URL) {
    const res = await fetch(source);
    if (!res.ok) throw new Error(`${source}: HTTP ${res.status}`);
    return new Uint8Array(await res.arrayBuffer());
  }
  throw new TypeError('expected a Uint8Array, an ArrayBuffer or a URL');
}

function putInput(x, bytes) {
  const ptr = x.fk_input(bytes.length);
  if (ptr === 0 && bytes.length > 0) throw errorOf(x);
  new Uint8Array(x.memory.buffer, ptr, bytes.length).set(bytes);
}

// The GPU path (FAT mesh tables as morph targets in a vertex shader) is in
// gpu.js, imported with its facekit-gpu.wasm only when a page draws with it.
async function gpuMorph(gl, compact, base) {
  const [{ GpuMorph }, bytes] = await Promise.all([import('./gpu.js'), compactBy('gpu', compact, '', base)]);
  return new GpuMorph(gl, bytes);
}

// The draw: positions and normals in a mesh's own coordinates (the GPU
// path's, morphed above) or in world space (the CPU path's, uploaded each
// frame, with identity matrices).
const VERTEX = `#version 300 es
uniform vec3 uEye;
uniform vec4 uProj; // x scale, y scale, depth a, depth b
uniform mat4 uModel;
uniform mat3 uNormalMatrix;
in vec3 aPos;
in vec3 aNormal;
out vec3 vPos;
out vec3 vNormal;
void main() {
  // The camera looks down -z from uEye with +y up (facekit-render's framing):
  // the view is a translation, so normals are the same in camera space.
  vec3 v = (uModel * vec4(aPos, 1.0)).xyz - uEye;
  vPos = v;
  vec3 m = uNormalMatrix * aNormal;
  vNormal = dot(m, m) > 0.0 ? normalize(m) : m;
  gl_Position = vec4(v.x * uProj.x, v.y * uProj.y, uProj.z * v.z + uProj.w, -v.z);
}`;

// The CPU path's matrices: its positions and normals are in world space.
const IDENTITY = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1]);

// facekit-render's shading (player/render: fn shade), in linear colour.
const FRAGMENT = `#version 300 es
precision highp float;
uniform vec3 uKey;
uniform vec3 uDiffuse;
uniform vec3 uSpecular;
uniform vec3 uEmissive;
uniform float uAmbient;
uniform float uShininess;
in vec3 vPos;
in vec3 vNormal;
out vec4 colour;
void main() {
  vec3 n = length(vNormal) > 0.0 ? normalize(vNormal) : vec3(0.0, 0.0, 1.0);
  vec3 toEye = length(vPos) > 0.0 ? normalize(-vPos) : vec3(0.0, 0.0, 1.0);
  if (dot(n, toEye) < 0.0) n = -n;
  float lambert = 0.8 * max(dot(n, uKey), 0.0) + 0.35 * max(dot(n, toEye), 0.0);
  vec3 h = normalize(uKey + toEye);
  float power = max(uShininess * 128.0, 1.0);
  vec3 spec = uSpecular * pow(max(dot(n, h), 0.0), power);
  colour = vec4(clamp(uDiffuse * (uAmbient * 0.5 + lambert) + spec + uEmissive, 0.0, 1.0), 1.0);
}`;

/** Whether `gl` is a software rasteriser (SwiftShader, llvmpipe), by WEBGL_debug_renderer_info. */
function isSoftwareGl(gl) {
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  return /swiftshader|llvmpipe|software/i.test(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : '');
}

// Whether this page's WebGL2 is a software rasteriser, asked once of a
// throwaway 1-pixel context (a canvas's context attributes are fixed when it
// is made, so the player's own context cannot be asked first).
let softwareProbe;
function probeSoftwareGl() {
  if (softwareProbe === undefined) {
    const c = typeof OffscreenCanvas === 'function' ? new OffscreenCanvas(1, 1) : document.createElement('canvas');
    const gl = c.getContext('webgl2');
    softwareProbe = gl ? isSoftwareGl(gl) : false;
    gl?.getExtension('WEBGL_lose_context')?.loseContext();
  }
  return softwareProbe;
}

/**
 * Whether to multisample: `true` and `false` as given; 'auto' leaves it
 * off where it costs most and shows least: on a software rasteriser, where
 * 4x MSAA made a frame of the demo face two to three times as slow
 * (README), and on screens of two or more device pixels a CSS pixel (phones),
 * whose pixels are small enough that edges barely step.
 */
function antialiasFor(choice) {
  if (choice !== 'auto') return !!choice;
  if ((globalThis.devicePixelRatio ?? 1) >= 2) return false;
  return !probeSoftwareGl();
}

function compile(gl, type, text) {
  const s = gl.createShader(type);
  gl.shaderSource(s, text);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}

/**
 * A face in a canvas: plays a FAP sequence, takes FAPs, visemes and
 * expressions from the page, plays a sound in sync (Web Audio: the sound's
 * clock is the frame time), and tells the page what it shows through
 * events: `frame`, `viseme`, `mark`, `end`, `error`.
 */
export class FacePlayer extends EventTarget {
  /** A player drawing into `canvas`; `options.face` is 'demo' (default), or the bytes or URL of a face (.glb, .wrl, compact). */
  static async create(canvas, options = {}) {
    const x = await init(options.wasm);
    FacePlayer.moduleBase = options.wasm ? new URL(String(options.wasm), location.href) : undefined;
    const p = new FacePlayer(canvas, x, options);
    await p.loadFace(options.face ?? 'demo');
    return p;
  }

  constructor(canvas, exports, options = {}) {
    super();
    this.canvas = canvas;
    this.x = exports;
    this.handle = -1;
    this.time = 0;
    this.playing = false;
    this.loop = options.loop ?? false;
    this.background = options.background ?? [40, 44, 52];
    this.fovY = options.fovY ?? (30 * Math.PI) / 180;
    this.margin = options.margin ?? 0.08;
    this.light = options.light ?? [-0.4, 0.5, 1.0];
    // streamFrames: frames decoded from pushStream's bytes (each once).
    this.stats = { frames: 0, evaluateMs: 0, uploadMs: 0, drawMs: 0, streamPushes: 0, streamBytes: 0, streamFrames: 0 };
    this.lastFrame = -1;
    this.lastViseme = -1;
    this.dirty = true;
    this.ended = false;
    this.marks = [];
    this.audio = null;
    // Multisampling as options.antialias says ('auto' by default: see
    // antialiasFor). The drawing buffer is not kept after it is shown
    // unless asked (WebGL's default): keeping it costs a copy a frame.
    this.antialias = antialiasFor(options.antialias ?? 'auto');
    const gl = canvas.getContext('webgl2', { antialias: this.antialias, preserveDrawingBuffer: !!options.preserveDrawingBuffer });
    if (!gl) throw new Error('WebGL2 is not available');
    this.gl = gl;
    const link = (vs, fs) => {
      const prog = gl.createProgram();
      gl.attachShader(prog, compile(gl, gl.VERTEX_SHADER, vs));
      gl.attachShader(prog, compile(gl, gl.FRAGMENT_SHADER, fs));
      gl.bindAttribLocation(prog, 0, 'aPos');
      gl.bindAttribLocation(prog, 1, 'aNormal');
      gl.linkProgram(prog);
      if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
      return prog;
    };
    const prog = link(VERTEX, FRAGMENT);
    this.prog = prog;
    this.u = {};
    for (const n of ['uEye', 'uProj', 'uKey', 'uDiffuse', 'uSpecular', 'uEmissive', 'uAmbient', 'uShininess', 'uModel', 'uNormalMatrix']) {
      this.u[n] = gl.getUniformLocation(prog, n);
    }
    this.vao = gl.createVertexArray();
    this.posBuf = gl.createBuffer();
    this.norBuf = gl.createBuffer();
    this.idxBuf = gl.createBuffer();
    // The GPU path's morph targets (gpu.js) of the face `this.compact`.
    this.morph = null;
    // 'gpu': FAT mesh tables applied in the vertex shader; 'cpu': the
    // engine deforms, positions and normals uploaded each frame; 'auto'
    // (default): the CPU path on a software rasteriser (SwiftShader,
    // llvmpipe), where the vertex shader runs on the same CPU and measured
    // slower than the wasm's sparse deformation (README), else the GPU path.
    this.renderer = options.renderer ?? 'auto';
    this.softwareGl = isSoftwareGl(gl);
    this._tick = this._tick.bind(this);
    this._raf = requestAnimationFrame(this._tick);
  }

  _check(status) {
    if (status < 0) throw errorOf(this.x);
    return status;
  }

  _fail(e) {
    this.dispatchEvent(new CustomEvent('error', { detail: { message: String(e.message ?? e) } }));
    throw e;
  }

  /**
   * Loads a face: 'demo', or the bytes or URL of a GLB that facekit writes
   * (morph targets named by FAP, viseme or expression), a facekit face model
   * file (.wrl: the VRML module is fetched then) or a compact face.
   */
  async loadFace(source) {
    const x = this.x;
    const base = FacePlayer.moduleBase;
    let h;
    let compact;
    try {
      if (source === 'demo') {
        compact = await compactBy('demo', new Uint8Array(0), 'demo', base);
      } else {
        const bytes = await bytesOf(source);
        const kind = faceKind(bytes);
        if (kind === 'glb') {
          const { glbToCompact } = await import('./glb.js');
          compact = glbToCompact(bytes, nameOf(source, 'face.glb'));
        } else if (kind === 'compact') {
          compact = bytes;
        } else {
          compact = await compactBy('vrml', bytes, nameOf(source, 'face.wrl'), base);
        }
        this.faceKind = kind;
      }
      if (source === 'demo') this.faceKind = 'demo';
      putInput(x, compact);
      h = this._check(x.fk_new_model());
    } catch (e) {
      this._fail(e);
    }
    const morph = await this._morphOf(compact);
    if (this.handle >= 0) x.fk_drop(this.handle);
    this.handle = h;
    this.compact = compact;
    // The last face's morph targets go with it.
    if (this.morph && this.morph.face !== compact) this._useMorph(null, true);
    this._useMorph(morph);
    this._setupMesh();
    this.seek(0);
  }

  /** Whether this.renderer asks for the GPU path here. */
  _wantsGpu() {
    return this.renderer === 'gpu' || (this.renderer !== 'cpu' && !this.softwareGl);
  }

  /**
   * The GPU path's morph targets of `compact` when the GPU path is wanted
   * (gpu.js and facekit-gpu.wasm fetched the first time), else null; a
   * failure is an `error` event and the CPU path draws.
   */
  async _morphOf(compact) {
    if (!compact || !this._wantsGpu()) return null;
    if (this.morph && this.morph.face === compact) return this.morph;
    try {
      const m = await gpuMorph(this.gl, compact, FacePlayer.moduleBase);
      m.face = compact;
      return m;
    } catch (e) {
      this.dispatchEvent(new CustomEvent('error', { detail: { message: `GPU path: ${e.message ?? e}` } }));
      return null;
    }
  }

  /** Keeps morph targets `m` (a null keeps those there unless `drop`). */
  _useMorph(m, drop = false) {
    if ((m === null && !drop) || m === this.morph) return;
    if (this.morph) this.morph.destroy();
    this.morph = m;
  }

  /** Loads a face (as loadFace) or, for a .fap/.fba stream, the stream (as loadFap). */
  async load(source) {
    const name = nameOf(source, '');
    if (/\.(fap|fba)$/i.test(name)) return this.loadFap(source);
    return this.loadFace(source);
  }

  /** Plays a FAP stream, a .fap text file or an FBA bitstream (bytes or URL), from its start. */
  async loadFap(source) {
    try {
      let bytes = await bytesOf(source);
      // .fap text is read by facekit-fap.wasm (loaded the first time) into
      // a compact sequence: the core reads that and FBA only.
      const head = String.fromCharCode(...bytes.subarray(0, 4));
      if (!head.startsWith('\0\0\x01') && head !== 'FKS1') {
        bytes = await compactBy('fap', bytes, nameOf(source, 'stream.fap'), FacePlayer.moduleBase);
      }
      putInput(this.x, bytes);
      this._check(this.x.fk_load_fap(this.handle));
    } catch (e) {
      this._fail(e);
    }
    this.seek(0);
  }

  /**
   * Appends the next bytes of an FBA stream as they arrive (stream.js):
   * only the frames they complete are decoded, the decoder's state kept.
   * `begin`: its first bytes (they replace the sequence); `end`: its last.
   * While it streams, the face waits at the end of what has come.
   * Returns the number of frames these bytes completed and decoded.
   */
  pushStream(bytes, begin, end) {
    const s = this.stats;
    let decoded = 0;
    try {
      putInput(this.x, bytes);
      decoded = this._check(this.x.fk_stream_push(this.handle, begin | (end << 1)));
      s.streamFrames += decoded;
    } catch (e) {
      this.streaming = false;
      this._fail(e);
    }
    s.streamPushes += 1;
    s.streamBytes += bytes.length;
    this.streaming = !end;
    this.dirty = true;
    return decoded;
  }

  /** Plays the built-in demo sequence from its start. */
  playDemo() {
    this._check(this.x.fk_load_demo_sequence(this.handle));
    this.seek(0);
    this.play();
  }

  get duration() { return this.x.fk_duration(this.handle); }
  get fps() { return this.x.fk_fps(this.handle); }

  play() {
    if (this.ended || this.time >= this.duration) this.seek(0);
    this.playing = true;
    this._last = undefined;
    this._startAudio();
  }

  pause() {
    this.playing = false;
    this._stopAudio();
  }

  /** Shows the sequence at `time` seconds. */
  seek(time) {
    this.time = Math.max(0, Math.min(time, this.duration));
    this._timeAt = performance.now();
    this.ended = false;
    this.dirty = true;
    this._markFrom = this.time;
    if (this.playing) this._startAudio();
  }

  /**
   * Plays a sound with the sequence (Web Audio): a URL, an ArrayBuffer or
   * bytes of any format the browser decodes (WAV, Opus, MP3). While it
   * plays, its AudioContext clock is the frame time, so lips and sound stay
   * together whatever the frame rate. `options.offset`: the sequence time
   * at which the sound starts (0). `null` detaches it.
   */
  async attachAudio(source, options = {}) {
    this._stopAudio();
    if (source === null) { this.audio = null; return; }
    try {
      const bytes = await bytesOf(source);
      this.audioContext ??= new AudioContext();
      // decodeAudioData detaches its buffer: give it a copy.
      const buffer = await this.audioContext.decodeAudioData(bytes.slice().buffer);
      this.audio = { buffer, offset: options.offset ?? 0, node: null, t0: 0, s0: 0 };
    } catch (e) {
      this._fail(e);
    }
    if (this.playing) this._startAudio();
  }

  /** Whether the frame time is following the attached sound's clock now. */
  get audioClock() { return !!(this.audio && this.audio.node); }

  _startAudio() {
    const a = this.audio;
    if (!a) return;
    this._stopAudio();
    const ctx = this.audioContext;
    if (ctx.state === 'suspended') ctx.resume();
    const into = this.time - a.offset;
    if (into >= a.buffer.duration) return;
    const node = ctx.createBufferSource();
    node.buffer = a.buffer;
    node.connect(ctx.destination);
    // A sound that starts later in the sequence is scheduled for then.
    const start = ctx.currentTime + Math.max(0, -into);
    node.start(start, Math.max(0, into));
    node.onended = () => { if (a.node === node) a.node = null; };
    a.node = node;
    a.t0 = ctx.currentTime;
    a.s0 = this.time;
  }

  _stopAudio() {
    const a = this.audio;
    if (a && a.node) {
      const node = a.node;
      a.node = null;
      try { node.stop(); } catch { /* not started */ }
    }
  }

  /** Named points in the sequence (`{time, name}`, seconds): a `mark` event when the time passes one. */
  setMarks(marks) {
    this.marks = [...marks].map((m) => ({ time: Number(m.time), name: String(m.name) })).sort((a, b) => a.time - b.time);
    this._markFrom = this.time;
  }

  /** Adds one mark (see setMarks). */
  addMark(time, name) { this.setMarks([...this.marks, { time, name }]); }

  /** Pushes low-level FAPs over the sequence: `{3: 400, 48: -20000}` (FAPU counts). */
  setFaps(faps) {
    for (const [n, v] of Object.entries(faps)) this._check(this.x.fk_set_fap(this.handle, Number(n), v));
    this.dirty = true;
  }

  /** Pushes viseme `viseme` (0..14) at `weight` (0..1). */
  setViseme(viseme, weight = 1) {
    this._check(this.x.fk_set_viseme(this.handle, viseme, weight));
    this.dirty = true;
  }

  /** Pushes expression `expression` (0..6) at `intensity` (0..1). */
  setExpression(expression, intensity = 1) {
    this._check(this.x.fk_set_expression(this.handle, expression, intensity));
    this.dirty = true;
  }

  /** Lets go of pushed FAP `fap` (1 viseme, 2 expression), or of all without an argument. */
  clearFaps(fap = 0) {
    this.x.fk_clear_faps(this.handle, fap);
    this.dirty = true;
  }

  /** Low-level FAP `fap` in the frame last drawn. */
  fap(fap) { return this.x.fk_fap(this.handle, fap); }

  /** Evaluates and draws the face at the current time now. */
  renderNow() {
    const x = this.x;
    const gl = this.gl;
    const h = this.handle;
    const t0 = performance.now();
    let frame;
    let t1;
    if (this.gpu) {
      frame = this._check(x.fk_evaluate_inputs(h, this.time));
      t1 = performance.now();
      this.morph.run(new Float32Array(x.memory.buffer, x.fk_table_inputs(h), this.morph.fatCount * 2), this.posBuf, this.norBuf);
      this.matrices = new Float32Array(x.memory.buffer, x.fk_mesh_matrices(h), this.draws.length * 25).slice();
    } else {
      frame = this._check(x.fk_evaluate(h, this.time));
      t1 = performance.now();
      const n = this.vertexCount * 3;
      gl.bindBuffer(gl.ARRAY_BUFFER, this.posBuf);
      gl.bufferSubData(gl.ARRAY_BUFFER, 0, new Float32Array(x.memory.buffer, x.fk_positions(h), n));
      gl.bindBuffer(gl.ARRAY_BUFFER, this.norBuf);
      gl.bufferSubData(gl.ARRAY_BUFFER, 0, new Float32Array(x.memory.buffer, x.fk_normals(h), n));
    }
    const t2 = performance.now();
    this._draw();
    const t3 = performance.now();
    const s = this.stats;
    s.frames += 1;
    s.evaluateMs += t1 - t0;
    s.uploadMs += t2 - t1;
    s.drawMs += t3 - t2;
    this.dirty = false;
    if (frame !== this.lastFrame) {
      this.lastFrame = frame;
      this.dispatchEvent(new CustomEvent('frame', { detail: { index: frame, time: this.time, at: this._timeAt } }));
    }
    const v = x.fk_viseme(this.handle);
    if (v !== this.lastViseme) {
      const previous = this.lastViseme;
      this.lastViseme = v;
      this.dispatchEvent(new CustomEvent('viseme', { detail: { viseme: v, previous, time: this.time } }));
    }
    return frame;
  }

  _setupMesh() {
    const x = this.x;
    const gl = this.gl;
    const h = this.handle;
    const n = (this.vertexCount = x.fk_vertex_count(h));
    // The GPU path as this.renderer says, once its morph targets for this
    // face are here, if they fit one texture.
    const m = this.morph;
    this.gpu = this._wantsGpu() && !!m && m.face === this.compact && m.fits && m.vertexCount === n;
    const attrib = (i, buf, data, usage) => {
      gl.bindBuffer(gl.ARRAY_BUFFER, buf);
      gl.bufferData(gl.ARRAY_BUFFER, data, usage);
      gl.enableVertexAttribArray(i);
      gl.vertexAttribPointer(i, 3, gl.FLOAT, false, 0, 0);
    };
    // What the draw reads: the CPU path uploads into these each frame, the
    // GPU path's transform feedback writes them.
    gl.bindVertexArray(this.vao);
    attrib(0, this.posBuf, n * 12, this.gpu ? gl.DYNAMIC_COPY : gl.DYNAMIC_DRAW);
    attrib(1, this.norBuf, n * 12, this.gpu ? gl.DYNAMIC_COPY : gl.DYNAMIC_DRAW);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.idxBuf);
    const ni = x.fk_index_count(h);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, new Uint32Array(x.memory.buffer, x.fk_indices(h), ni).slice(), gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    this.draws = [];
    let bounds = null;
    for (let i = 0; i < x.fk_draw_count(h); i++) {
      const d = new Float32Array(x.memory.buffer, x.fk_draw(h, i), 20).slice();
      this.draws.push({
        first: d[0], count: d[1],
        diffuse: d.subarray(2, 5), specular: d.subarray(5, 8), emissive: d.subarray(8, 11),
        ambient: d[11], shininess: d[12], solid: d[13] === 1,
      });
      bounds = d.subarray(14, 20);
    }
    if (!bounds) bounds = new Float32Array(x.memory.buffer, x.fk_draw(h, 0), 20).slice(14, 20);
    this.anySolid = this.draws.some((d) => d.solid);
    this.bounds = { min: [bounds[0], bounds[1], bounds[2]], max: [bounds[3], bounds[4], bounds[5]] };
  }

  /**
   * Draws with the GPU path ('gpu'), the CPU one ('cpu') or as 'auto'
   * chooses from now on: at once when the GPU path's module is loaded,
   * else with the CPU path until it is (the promise resolves then).
   */
  setRenderer(kind) {
    this.renderer = kind;
    const switched = () => {
      if (this.handle >= 0) this._setupMesh();
      this.dirty = true;
    };
    switched();
    const face = this.compact;
    return this._morphOf(face).then((m) => {
      if (face !== this.compact || this.renderer !== kind) return;
      this._useMorph(m);
      switched();
    });
  }

  /** The camera of facekit-render's `Camera::framing_box` over the neutral face. */
  camera() {
    const { min, max } = this.bounds;
    const w = this.canvas.width;
    const h = this.canvas.height;
    const aspect = w / h;
    const size = [0, 1, 2].map((i) => Math.max(max[i] - min[i], 1e-6));
    const centre = [0, 1, 2].map((i) => (min[i] + max[i]) * 0.5);
    const halfH = Math.max(size[1] * 0.5, (size[0] * 0.5) / aspect) * (1 + this.margin);
    const distance = halfH / Math.tan(this.fovY * 0.5);
    const eye = [centre[0], centre[1], max[2] + distance];
    return { eye, aspect, near: distance * 0.05, far: distance + size[2] * 4 + size[1] };
  }

  _draw() {
    const gl = this.gl;
    const c = this.camera();
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    const [r, g, b] = this.background;
    gl.clearColor(r / 255, g / 255, b / 255, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.cullFace(gl.BACK);
    // A solid mesh's triangles seen from behind are left out (VRML's solid,
    // glTF's single-sided materials); a mirroring transform turns its
    // triangles' winding on screen, so its front is then the clockwise side.
    const mirrored = this.anySolid ? new Uint8Array(this.x.memory.buffer, this.x.fk_mesh_mirrored(this.handle), this.draws.length) : null;
    gl.useProgram(this.prog);
    const f = 1 / Math.tan(this.fovY * 0.5);
    const { near, far } = c;
    gl.uniform3fv(this.u.uEye, c.eye);
    gl.uniform4f(this.u.uProj, f / c.aspect, f, (far + near) / (near - far), (2 * far * near) / (near - far));
    const k = this.light;
    const kl = Math.hypot(k[0], k[1], k[2]) || 1;
    gl.uniform3f(this.u.uKey, k[0] / kl, k[1] / kl, k[2] / kl);
    gl.bindVertexArray(this.vao);
    for (const [i, d] of this.draws.entries()) {
      if (d.count === 0) continue;
      if (d.solid) {
        gl.enable(gl.CULL_FACE);
        gl.frontFace(mirrored[i] ? gl.CW : gl.CCW);
      } else {
        gl.disable(gl.CULL_FACE);
      }
      const m = this.gpu ? this.matrices.subarray(i * 25, i * 25 + 25) : IDENTITY;
      gl.uniformMatrix4fv(this.u.uModel, false, m.subarray(0, 16));
      gl.uniformMatrix3fv(this.u.uNormalMatrix, false, m.subarray(16, 25));
      gl.uniform3fv(this.u.uDiffuse, d.diffuse);
      gl.uniform3fv(this.u.uSpecular, d.specular);
      gl.uniform3fv(this.u.uEmissive, d.emissive);
      gl.uniform1f(this.u.uAmbient, d.ambient);
      gl.uniform1f(this.u.uShininess, d.shininess);
      gl.drawElements(gl.TRIANGLES, d.count, gl.UNSIGNED_INT, d.first * 4);
    }
    gl.bindVertexArray(null);
  }

  _tick(now) {
    this._raf = requestAnimationFrame(this._tick);
    try {
      if (this.playing) {
        const dt = this._last === undefined ? 0 : (now - this._last) / 1000;
        this._last = now;
        let t = this.time + dt;
        const a = this.audio;
        // The sound's clock drives the frames while it plays.
        if (a && a.node) t = a.s0 + (this.audioContext.currentTime - a.t0);
        // Or a stream's sound (stream.js): the time of what is heard now.
        // When the time was taken goes with the frame event (detail.at).
        this._timeAt = performance.now();
        // Below 0 the sound is scheduled but not heard yet (it is still in
        // the output latency): the face waits at the start for it rather
        // than running on by the wall clock and jumping back once it is heard.
        const c = this.clock?.();
        if (c !== null && c !== undefined) t = Math.max(c, 0);
        const from = this._markFrom ?? this.time;
        const d = this.duration;
        if (t >= d) {
          if (this.streaming) {
            t = d; // more frames are on their way
          } else if (this.loop && d > 0) {
            t %= d;
          } else {
            t = d;
            this.playing = false;
            this.ended = true;
          }
        }
        this.time = t;
        this.dirty = true;
        const wrapped = t < from; // looped back to the start
        for (const m of this.marks) {
          if (wrapped ? m.time > from || m.time <= t : m.time > from && m.time <= t) {
            this.dispatchEvent(new CustomEvent('mark', { detail: { name: m.name, time: m.time } }));
          }
        }
        this._markFrom = t;
        if (this.ended) this._stopAudio();
        else if (wrapped) this._startAudio();
      }
      if (this.dirty) this.renderNow();
      if (this.ended && !this._endSent) {
        this._endSent = true;
        this.dispatchEvent(new CustomEvent('end', { detail: { time: this.time } }));
      }
      if (!this.ended) this._endSent = false;
    } catch (e) {
      this.playing = false;
      this.dispatchEvent(new CustomEvent('error', { detail: { message: String(e.message ?? e) } }));
    }
  }

  /** Stops drawing and frees the face. */
  destroy() {
    cancelAnimationFrame(this._raf);
    this._stopAudio();
    if (this.audioContext) this.audioContext.close();
    if (this.handle >= 0) this.x.fk_drop(this.handle);
    this.handle = -1;
    this._useMorph(null, true);
  }
}

// The client for `facekit serve` (stream.js, types in stream.d.ts).
export { FaceStream } from './stream.js';
