// Types of stream.js: the page's client for `facekit serve`.
import type { FacePlayer } from './facekit.js';

/** The `E` record: what a stream sent. */
export interface StreamSummary {
  /** Frames of the stream. */
  frames: number;
  /** Frames in its FBA bitstream: those a linearly interpolating player shows exactly are left out. */
  frames_sent: number;
  fba_bytes: number;
  audio_bytes: number;
  duration_s: number;
}

/** A sound scheduled on the AudioContext: its media time and context time (s). */
export interface ScheduledSound {
  media: number;
  at: number;
  duration: number;
}

/** The `M` record: what a stream holds. */
export interface StreamMeta {
  fps: number;
  audio: 'wav' | 'opus' | null;
  sample_rate?: number;
  channels?: number;
  intra_period: number;
  /** Opus: microseconds a packet holds (20,000). */
  packet_us?: number;
  /** Opus: the encoder's delay, samples at 48 kHz. */
  pre_skip?: number;
  /** Opus: packets and samples (at sample_rate) of the whole sound. */
  packets?: number;
  samples?: number;
  bitrate?: number;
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
  /** Ask for this coding of the sound; default Opus where the browser decodes it. */
  audioCoding?: 'opus' | 'wav';
  audioContext?: AudioContext;
  /** Where the sound goes; default the AudioContext's destination. */
  audioOutput?: AudioNode;
}

/** The `chunk` event: the stream so far. */
export interface ChunkDetail {
  /** The time the stream covers, in frames (the last frame held may be one the player interpolates once the next group comes). */
  frames: number;
  /** Frames decoded from it (fewer than `frames` where the server left frames out). */
  decoded: number;
  /** FBA bytes handed to the player. */
  bytes: number;
}

/** A stream from `facekit serve` played by a FacePlayer as it arrives. */
export class FaceStream extends EventTarget {
  constructor(player: FacePlayer, options?: FaceStreamOptions);
  readonly meta: StreamMeta | null;
  readonly summary: StreamSummary | null;
  /** FBA bytes and records handed to the player (it decodes each frame once). */
  readonly fbaBytes: number;
  readonly fbaRecords: number;
  /** Frames decoded from this stream so far (the server leaves out frames the player interpolates: see StreamSummary.frames_sent). */
  readonly framesDecoded: number;
  /** Opus packets received, their record bytes, and packets decoded. */
  readonly opusPackets: number;
  readonly opusBytes: number;
  readonly audioDecoded: number;
  /** The Opus sounds scheduled so far. */
  readonly audioScheduled: ScheduledSound[];
  /** The sound's media time now, once Opus sound plays; else null. */
  audioTime(): number | null;
  /** The media time of the sound heard now (the clock less the output latency); the face's clock while Opus sound plays. */
  heardTime(): number | null;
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

/** Whether this browser decodes Opus (WebCodecs AudioDecoder). */
export function opusSupported(): Promise<boolean>;
/** Whole records off the front of `bytes`, and the bytes left over. */
export function splitRecords(bytes: Uint8Array): [{ tag: number; payload: Uint8Array }[], Uint8Array];
