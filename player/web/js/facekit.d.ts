// TypeScript declarations for facekit.js: facekit's player in a web page.

/** What the engine exports (the wasm's ABI, see player/web/src/abi.rs). */
export type FacekitExports = WebAssembly.Exports & { memory: WebAssembly.Memory };

/** Loads and instantiates the core facekit.wasm once (from beside facekit.js unless told). The modules loaded only when needed (facekit-demo.wasm, facekit-vrml.wasm: faces; facekit-fap.wasm: .fap text; facekit-gpu.wasm with gpu.js: the GPU path) are fetched from beside it, or beside FacePlayerOptions.wasm when that is given. */
export function init(source?: string | URL | Response): Promise<FacekitExports>;

export interface FacePlayerOptions {
  /** 'demo' (the default), or the bytes or URL of a face: a GLB facekit writes, a facekit face model file (.wrl) or a compact face. */
  face?: FaceSource;
  /** Where facekit.wasm is, when not beside facekit.js. */
  wasm?: string | URL | Response;
  /** Start again at the end of the sequence. */
  loop?: boolean;
  /** RGB 0..255 behind the face; [40, 44, 52] as facekit-render. */
  background?: [number, number, number];
  /** Vertical field of view in radians (30 degrees). */
  fovY?: number;
  /** Room around the framed neutral face, as a fraction of its size (0.08). */
  margin?: number;
  /** Direction toward the key light in camera space. */
  light?: [number, number, number];
  /** 'gpu': the FAT mesh tables applied in the vertex shader as morph targets; 'cpu': the engine deforms and the page uploads vertices each frame; 'auto' (default): 'cpu' on a software rasteriser (SwiftShader, llvmpipe), where it measured faster, else 'gpu'. */
  renderer?: Renderer;
  /** Multisampled edges: true, false, or 'auto' (default): off on a software rasteriser, where it made a frame two to three times as slow, and on screens of devicePixelRatio 2 or more, else on. */
  antialias?: boolean | 'auto';
  /** Keep the drawing buffer after it is shown, so that toDataURL or readPixels outside a frame see the face (false, WebGL's default: keeping it costs a copy a frame). */
  preserveDrawingBuffer?: boolean;
}

/** Where the face is deformed: see FacePlayerOptions.renderer. */
export type Renderer = 'auto' | 'gpu' | 'cpu';

/** A face: 'demo', or the bytes or URL of a GLB that facekit writes (morph targets named by FAP, viseme or expression), a facekit face model file (.wrl, read by the lazily loaded facekit-vrml.wasm) or a compact face ("FKF1"). */
export type FaceSource = 'demo' | Uint8Array | ArrayBuffer | string | URL;
/** What the face was loaded from. */
export type FaceKind = 'demo' | 'glb' | 'vrml' | 'compact';

/** The sequence frame drawn, the time shown, and when (performance.now()) that time was taken from the clock: the moment at which the face showed `time` (a sound's clock read then says how far face and sound are apart). */
export interface FrameDetail { index: number; time: number; at: number }
/** A named point of the sequence (setMarks) that the time passed. */
export interface MarkDetail { name: string; time: number }
export interface Mark { time: number; name: string }
export interface VisemeDetail { viseme: number; previous: number; time: number }
export interface EndDetail { time: number }
export interface ErrorDetail { message: string }

export interface FacePlayerEventMap {
  frame: CustomEvent<FrameDetail>;
  viseme: CustomEvent<VisemeDetail>;
  mark: CustomEvent<MarkDetail>;
  end: CustomEvent<EndDetail>;
  error: CustomEvent<ErrorDetail>;
}

export class FacePlayer extends EventTarget {
  /** A player drawing into `canvas` (WebGL2), with its face loaded. */
  static create(canvas: HTMLCanvasElement, options?: FacePlayerOptions): Promise<FacePlayer>;
  readonly canvas: HTMLCanvasElement;
  /** The time shown, in seconds of the sequence. */
  readonly time: number;
  readonly playing: boolean;
  /** Start again at the end. */
  loop: boolean;
  /** The sequence's length in seconds. */
  readonly duration: number;
  /** The sequence's frame rate. */
  readonly fps: number;
  /** The renderer asked for. */
  readonly renderer: Renderer;
  /** Whether the WebGL implementation is a software rasteriser (by WEBGL_debug_renderer_info). */
  readonly softwareGl: boolean;
  /** Whether the canvas multisamples (FacePlayerOptions.antialias as resolved). */
  readonly antialias: boolean;
  /** Whether the GPU path draws (it needs its module, gpu.js with facekit-gpu.wasm, loaded, and the morph entries to fit one texture). */
  readonly gpu: boolean;
  /**
   * Draws with the GPU path or the CPU one from now on: at once when the GPU
   * path's module (gpu.js, facekit-gpu.wasm, fetched the first time the GPU
   * path is chosen) is loaded, else with the CPU path until the promise
   * resolves.
   */
  setRenderer(kind: Renderer): Promise<void>;
  /** Frames drawn and the milliseconds spent evaluating (GPU path: table inputs and matrices), uploading (GPU path: weights and the morph pass) and issuing draws; pushStream's calls, bytes and frames decoded (each frame once). */
  readonly stats: {
    frames: number; evaluateMs: number; uploadMs: number; drawMs: number;
    streamPushes: number; streamBytes: number; streamFrames: number;
  };
  /** Whether a pushed stream is still arriving (the face waits at its end). */
  streaming: boolean;
  /** While set and giving a time (s), the frame time each frame (a stream's heard sound: FaceStream.heardTime); a time below 0 (the sound not heard yet) holds the face at 0. */
  clock: (() => number | null) | null;
  /** The neutral face's bounding box, which the camera frames. */
  readonly bounds: { min: [number, number, number]; max: [number, number, number] };

  /** What the face was loaded from. */
  readonly faceKind: FaceKind;
  /** The marks set, by time. */
  readonly marks: readonly Mark[];
  /** The AudioContext of the attached sound (made by the first attachAudio). */
  readonly audioContext?: AudioContext;
  /** Whether the frame time follows the attached sound's clock now (it is playing). */
  readonly audioClock: boolean;

  loadFace(source: FaceSource): Promise<void>;
  /** A face (as loadFace), or a .fap/.fba stream by URL (as loadFap). */
  load(source: FaceSource): Promise<void>;
  /** A sound played in sync through Web Audio (any format the browser decodes); its clock drives the frame time while it plays; `offset`: the sequence time it starts at. `null` detaches it. */
  attachAudio(source: Uint8Array | ArrayBuffer | string | URL | null, options?: { offset?: number }): Promise<void>;
  /** Named points of the sequence: a `mark` event as the time passes each. */
  setMarks(marks: Mark[]): void;
  addMark(time: number, name: string): void;
  /** Plays a FAP stream (.fap text, read by the lazily loaded facekit-fap.wasm, an .fba bitstream or a compact sequence "FKS1", told apart by content) from its start (paused until play()). */
  loadFap(source: Uint8Array | ArrayBuffer | string | URL): Promise<void>;
  /** The next bytes of an FBA stream as they arrive: `begin` its first (the sequence is replaced), `end` its last. Returns the number of frames they completed and decoded. */
  pushStream(bytes: Uint8Array, begin: boolean, end: boolean): number;
  /** Plays the built-in demo sequence from its start. */
  playDemo(): void;
  play(): void;
  pause(): void;
  seek(time: number): void;
  /** Low-level FAPs 3..68 in FAPU counts, over the sequence until cleared. */
  setFaps(faps: Record<number, number>): void;
  /** Viseme 0..14 at weight 0..1, over the sequence until cleared. */
  setViseme(viseme: number, weight?: number): void;
  /** Expression 0..6 at intensity 0..1, over the sequence until cleared. */
  setExpression(expression: number, intensity?: number): void;
  /** Lets go of pushed FAP `fap` (1 viseme, 2 expression, 3..68), or of all. */
  clearFaps(fap?: number): void;
  /** Low-level FAP `fap` in the frame last drawn. */
  fap(fap: number): number;
  /** Evaluates and draws now; the frame number shown. */
  renderNow(): number;
  /** The camera of facekit-render's `Camera::framing_box` over the neutral face (world units). */
  camera(): { eye: [number, number, number]; aspect: number; near: number; far: number };
  destroy(): void;

  addEventListener<K extends keyof FacePlayerEventMap>(
    type: K,
    listener: (ev: FacePlayerEventMap[K]) => void,
    options?: boolean | AddEventListenerOptions,
  ): void;
  addEventListener(type: string, listener: EventListenerOrEventListenerObject | null, options?: boolean | AddEventListenerOptions): void;
}

export { FaceStream } from './stream.js';
export type { FaceStreamOptions, StreamMeta, StreamSummary, SayOptions, ScheduledSound } from './stream.js';
