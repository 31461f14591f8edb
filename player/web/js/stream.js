// The page's client for `facekit serve`: plays the server's streams in a
// FacePlayer as they arrive (fetch streaming of chunked answers, or the
// /live WebSocket), says text through POST /say, and plays the sound that
// comes alongside through Web Audio: Opus packets decoded as they arrive by
// the browser's own decoder (WebCodecs' AudioDecoder), or a WAV file where
// there is none. Types in stream.d.ts; the record format is described in
// player/server/src/stream.rs, audio.rs and docs/serve.md.
//
//   import { FacePlayer } from '../pkg/facekit.js';
//   import { FaceStream } from '../js/stream.js';
//   const s = new FaceStream(player);           // same origin as the page
//   await s.say('Hello there.', { voice: 'en-us' });

const TAG_META = 0x4d; // M
const TAG_AUDIO = 0x41; // A
const TAG_OPUS = 0x4f; // O
const TAG_FBA = 0x46; // F
const TAG_END = 0x45; // E
const TAG_ERROR = 0x58; // X
const OPUS_CLOCK_HZ = 48000;

/**
 * Whether this browser decodes Opus itself (WebCodecs' AudioDecoder):
 * then the server is asked for Opus, otherwise for WAV. Checked once.
 */
let opusSupport = null;
export function opusSupported() {
  opusSupport ??= (async () => {
    try {
      if (typeof AudioDecoder !== 'function') return false;
      const r = await AudioDecoder.isConfigSupported({ codec: 'opus', sampleRate: OPUS_CLOCK_HZ, numberOfChannels: 1 });
      return r.supported === true;
    } catch {
      return false;
    }
  })();
  return opusSupport;
}

/** Grows a byte buffer by appending. */
class Bytes {
  constructor() { this.buf = new Uint8Array(4096); this.length = 0; }
  push(part) {
    if (this.length + part.length > this.buf.length) {
      const grown = new Uint8Array(Math.max(this.buf.length * 2, this.length + part.length));
      grown.set(this.buf.subarray(0, this.length));
      this.buf = grown;
    }
    this.buf.set(part, this.length);
    this.length += part.length;
  }
  view() { return this.buf.subarray(0, this.length); }
}

/** Splits whole records off `bytes`: [records, bytes left over]. */
export function splitRecords(bytes) {
  const records = [];
  let at = 0;
  while (bytes.length - at >= 5) {
    const len = new DataView(bytes.buffer, bytes.byteOffset + at + 1, 4).getUint32(0, true);
    if (bytes.length - at - 5 < len) break;
    records.push({ tag: bytes[at], payload: bytes.subarray(at + 5, at + 5 + len) });
    at += 5 + len;
  }
  return [records, bytes.subarray(at)];
}

/**
 * A stream from `facekit serve` played by a FacePlayer. Events: `meta`
 * (what the stream holds), `chunk` ({frames: the time the stream covers so
 * far in frames; decoded: the frames decoded from it, fewer where the server
 * left out frames the player interpolates; bytes}), `firstframe`
 * (the face starts moving; {latencyMs}), `end` ({frames, fba_bytes,
 * audio_bytes, duration_s}), `error` ({message}).
 */
export class FaceStream extends EventTarget {
  /**
   * `options.base`: the server's URL (default: the page's origin);
   * `options.audio`: false for silence; `options.audioCoding`: 'opus' or
   * 'wav' to ask for one (default: Opus where the browser decodes it);
   * `options.audioContext`, `options.audioOutput`: where the sound goes
   * (default: a new AudioContext's destination).
   */
  constructor(player, options = {}) {
    super();
    this.player = player;
    this.base = options.base ?? '';
    this.audioWanted = options.audio ?? true;
    this.audioCoding = options.audioCoding ?? null;
    this._output = options.audioOutput ?? null;
    this.audioContext = options.audioContext ?? null;
    this._generation = 0;
    this._reset();
  }

  _reset() {
    // FBA bytes and records handed to the player, which decodes each
    // frame once, as its bytes arrive.
    this.fbaBytes = 0;
    this.fbaRecords = 0;
    this.framesDecoded = 0;
    this.wav = new Bytes();
    // Opus: packets received and decoded, the sounds scheduled
    // ({media, at, duration} in seconds: media time, AudioContext time).
    this.opusPackets = 0;
    this.opusBytes = 0;
    this.audioDecoded = 0;
    this.audioScheduled = [];
    this.meta = null;
    this.summary = null;
    this.started = false;
    this.startedAt = performance.now();
    this._chain = Promise.resolve();
    this._stopAudio();
  }

  /** Plays a stream of the served folder: `/streams/talk.fba` (or a full URL). */
  async play(path) {
    const url = /^[a-z]+:/.test(path) ? path : `${this.base}${path.startsWith('/') ? '' : '/streams/'}${path}`;
    return this._fetch(this._withAudio(url).then((u) => fetch(u)));
  }

  /** `url` with the `audio` parameter this page asks for. */
  async _withAudio(url) {
    const coding = this.audioCoding ?? ((await opusSupported()) ? null : 'wav');
    // Opus is likely: its player module loads while the server works.
    if (coding !== 'wav' && this.audioWanted) import('./opus.js').catch(() => {});
    if (!coding || /[?&]audio=/.test(url)) return url;
    return `${url}${url.includes('?') ? '&' : '?'}audio=${coding}`;
  }

  /** Says `text` through the server's espeak plugin; resolves when the stream has arrived. */
  async say(text, options = {}) {
    const body = { ...options };
    if (options.ssml) { body.ssml = text; } else { body.text = text; }
    return this._fetch(this._withAudio(`${this.base}/say`).then((u) => fetch(u, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(body),
    })));
  }

  /** Forwards a live source over the /live WebSocket; resolves when it ends. */
  live(source, config = {}) {
    const generation = this._begin();
    const base = this.base || location.origin;
    const url = `${base.replace(/^http/, 'ws')}/live?source=${encodeURIComponent(source)}`;
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(url);
      this._ws = ws;
      ws.binaryType = 'arraybuffer';
      ws.onopen = () => ws.send(JSON.stringify(config));
      ws.onmessage = (m) => {
        if (generation !== this._generation) return;
        const [records] = splitRecords(new Uint8Array(m.data));
        for (const r of records) this._record(r, generation);
      };
      ws.onerror = () => reject(this._error('the WebSocket failed'));
      ws.onclose = () => this._chain.then(() => resolve(this.summary));
    });
  }

  /** Stops what is arriving (a new say() does this itself). */
  stop() {
    this._generation += 1;
    // The face plays on to the end of what has arrived.
    this.player.streaming = false;
    if (this._abort) this._abort.abort();
    if (this._ws) this._ws.close();
    this._stopAudio();
  }

  _begin() {
    this.stop();
    this._reset();
    return this._generation;
  }

  _error(message) {
    this.dispatchEvent(new CustomEvent('error', { detail: { message } }));
    return new Error(message);
  }

  async _fetch(pending) {
    const generation = this._begin();
    const res = await pending;
    if (!res.ok) {
      let message = `HTTP ${res.status}`;
      try { message = (await res.json()).error ?? message; } catch { /* not JSON */ }
      throw this._error(message);
    }
    const reader = res.body.getReader();
    let rest = new Uint8Array(0);
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      if (generation !== this._generation) { reader.cancel(); return null; }
      const joined = new Uint8Array(rest.length + value.length);
      joined.set(rest);
      joined.set(value, rest.length);
      const [records, left] = splitRecords(joined);
      rest = left.slice();
      for (const r of records) this._record(r, generation);
    }
    await this._chain;
    if (generation === this._generation && !this.summary) throw this._error('the stream was cut off');
    return this.summary;
  }

  _record({ tag, payload }, generation) {
    const json = () => JSON.parse(new TextDecoder().decode(payload));
    switch (tag) {
      case TAG_META:
        this.meta = json();
        // The Opus player (opus.js) is loaded only for Opus streams: the
        // page's core payload stays small.
        if (this.meta.audio === 'opus' && this.audioWanted) {
          this._opusReady = import('./opus.js')
            .then((m) => {
              if (generation !== this._generation) return null;
              this._opusSound = new m.OpusSound(this, generation);
              return this._opusSound;
            })
            .catch((e) => { this._error(`no Opus player: ${e.message ?? e}`); return null; });
        }
        this.dispatchEvent(new CustomEvent('meta', { detail: this.meta }));
        break;
      case TAG_AUDIO:
        this.wav.push(payload);
        break;
      case TAG_OPUS:
        this.opusBytes += payload.length;
        if (this._opusReady) this._opusReady.then((o) => o && o.packets(payload));
        break;
      case TAG_FBA:
        this._push(payload, generation, false);
        break;
      case TAG_END:
        this._push(new Uint8Array(0), generation, true, json());
        break;
      case TAG_ERROR:
        this._error(json().error);
        break;
      default:
        break;
    }
  }

  /**
   * Hands the stream's next FBA bytes to the player, which decodes the
   * frames they complete and holds them after the others; the face's clock
   * runs on meanwhile (it waits at the end of what has come).
   */
  _push(bytes, generation, last, summary) {
    const begin = this.fbaRecords === 0;
    this.fbaRecords += 1;
    this.fbaBytes += bytes.length;
    this._chain = this._chain.then(async () => {
      // The face waits for the Opus player before it starts, so that the
      // sound starts with it.
      if (!this.started && this._opusReady) await this._opusReady;
      if (generation !== this._generation) return;
      const p = this.player;
      this.framesDecoded += p.pushStream(bytes, begin, last);
      if (!this.started && (p.duration > 0 || last)) {
        this.started = true;
        p.seek(0);
        p.play();
        const latencyMs = performance.now() - this.startedAt;
        this.dispatchEvent(new CustomEvent('firstframe', { detail: { latencyMs } }));
        this._startAudio(0);
      }
      this.dispatchEvent(new CustomEvent('chunk', { detail: { frames: Math.round(p.duration * p.fps), decoded: this.framesDecoded, bytes: this.fbaBytes } }));
      if (last) {
        this.summary = summary;
        this.dispatchEvent(new CustomEvent('end', { detail: summary }));
      }
    });
  }

  /** The sound so far as a WAV Blob (the whole file once the stream has ended). */
  wavBlob() { return new Blob([this.wav.view().slice()], { type: 'audio/wav' }); }

  /** The sound's media time now (seconds), once Opus sound is scheduled; else null. */
  audioTime() {
    return this._opusSound ? this._opusSound.time() : null;
  }

  /**
   * The media time of the sound heard now: the Web Audio clock less the
   * output latency (getOutputTimestamp: the clock's time at the speaker
   * and when that was); null before Opus sound plays. The face's clock.
   */
  heardTime() {
    const a = this.audioTime();
    if (a === null) return null;
    const ts = this.audioContext.getOutputTimestamp?.();
    if (!ts || !(ts.performanceTime > 0)) return a - (this.audioContext.outputLatency || 0);
    return a - this.audioContext.currentTime + ts.contextTime + (performance.now() - ts.performanceTime) / 1000;
  }

  async _startAudio(at) {
    if (!this.audioWanted || !this.meta) return;
    if (this.meta.audio === 'opus') {
      if (this._opusReady) this._opusReady.then((o) => o && o.start(at));
      this.player.clock = () => this.heardTime();
      return;
    }
    if (this.meta.audio !== 'wav') return;
    try {
      const Ctx = globalThis.AudioContext ?? globalThis.webkitAudioContext;
      if (!Ctx) return;
      this.audioContext ??= new Ctx();
      const ctx = this.audioContext;
      // The sound arrives ahead of the frames; what has come is decoded
      // whole and started at the face's time.
      const buffer = await ctx.decodeAudioData(this.wav.view().slice().buffer);
      const node = ctx.createBufferSource();
      node.buffer = buffer;
      node.connect(ctx.destination);
      node.start(0, Math.min(this.player.time ?? at, buffer.duration));
      this._audioNode = node;
    } catch {
      // No sound (no audio device, autoplay policy): the face still moves.
    }
  }

  _stopAudio() {
    if (this._audioNode) {
      try { this._audioNode.stop(); } catch { /* already stopped */ }
      this._audioNode = null;
    }
    if (this._opusSound) this._opusSound.stop();
    this.player.clock = null;
    this._opusSound = null;
    this._opusReady = null;
  }
}
