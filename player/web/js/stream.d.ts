// Types of stream.js: the page's client for `facekit serve`.
import type { FacePlayer } from './facekit.js';

/** The `E` record: what a stream sent. */
export interface StreamSummary {
  frames: number;
  fba_bytes: number;
  audio_bytes: number;
  duration_s: number;
}

/** The `M` record: what a stream holds. */
export interface StreamMeta {
  fps: number;
  audio: 'wav' | null;
  sample_rate?: number;
  channels?: number;
  intra_period: number;
}

export interface SayOptions {
  voice?: string;
  ssml?: boolean;
  rate?: number;
  pitch?: number;
  seed?: number;
  coarticulation?: boolean;
  blinks?: boolean;
  head_motion?: boolean;
}

export interface FaceStreamOptions {
  /** The server's URL; default the page's origin. */
  base?: string;
  /** false: no sound. */
  audio?: boolean;
  audioContext?: AudioContext;
}

/** A stream from `facekit serve` played by a FacePlayer as it arrives. */
export class FaceStream extends EventTarget {
  constructor(player: FacePlayer, options?: FaceStreamOptions);
  readonly meta: StreamMeta | null;
  readonly summary: StreamSummary | null;
  /** A stream of the served folder, e.g. `/streams/talk.fba`. */
  play(path: string): Promise<StreamSummary | null>;
  /** Text said through the server's espeak plugin (POST /say). */
  say(text: string, options?: SayOptions): Promise<StreamSummary | null>;
  /** A live source over the /live WebSocket, configured by `config`. */
  live(source: string, config?: Record<string, unknown>): Promise<StreamSummary | null>;
  stop(): void;
  /** The sound so far as a WAV file. */
  wavBlob(): Blob;
}

/** The FBA bytes that decode now (complete groups and the end code), or null. */
export function decodablePrefix(fba: Uint8Array, from?: number): Uint8Array | null;
/** Whole records off the front of `bytes`, and the bytes left over. */
export function splitRecords(bytes: Uint8Array): [{ tag: number; payload: Uint8Array }[], Uint8Array];
