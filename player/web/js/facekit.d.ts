// TypeScript declarations for facekit.js: facekit's player in a web page.

/** What the engine exports (the wasm's ABI, see player/web/src/abi.rs). */
export type FacekitExports = WebAssembly.Exports & { memory: WebAssembly.Memory };

/** Loads and instantiates facekit.wasm once (from beside facekit.js unless told). */
export function init(source?: string | URL | Response): Promise<FacekitExports>;

export interface FacePlayerOptions {
  /** 'demo' (the default), or the bytes or URL of a facekit face model file (.wrl). */
  face?: 'demo' | Uint8Array | ArrayBuffer | string | URL;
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
}

export interface FrameDetail { index: number; time: number }
export interface VisemeDetail { viseme: number; previous: number; time: number }
export interface EndDetail { time: number }
export interface ErrorDetail { message: string }

export interface FacePlayerEventMap {
  frame: CustomEvent<FrameDetail>;
  viseme: CustomEvent<VisemeDetail>;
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
  /** Frames drawn and the milliseconds spent evaluating, uploading and issuing draws. */
  readonly stats: { frames: number; evaluateMs: number; uploadMs: number; drawMs: number };
  /** The neutral face's bounding box, which the camera frames. */
  readonly bounds: { min: [number, number, number]; max: [number, number, number] };

  loadFace(source: 'demo' | Uint8Array | ArrayBuffer | string | URL): Promise<void>;
  /** Plays a FAP stream (.fap text or .fba bitstream, told apart by content) from its start (paused until play()). */
  loadFap(source: Uint8Array | ArrayBuffer | string | URL): Promise<void>;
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
  destroy(): void;

  addEventListener<K extends keyof FacePlayerEventMap>(
    type: K,
    listener: (ev: FacePlayerEventMap[K]) => void,
    options?: boolean | AddEventListenerOptions,
  ): void;
  addEventListener(type: string, listener: EventListenerOrEventListenerObject | null, options?: boolean | AddEventListenerOptions): void;
}
