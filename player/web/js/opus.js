// The sound of an Opus stream from `facekit serve`, for stream.js's
// FaceStream: each `O` record's packets decoded as they arrive by the
// browser's own decoder (WebCodecs' AudioDecoder: no decoder in the
// payload), each 20 ms scheduled on the Web Audio clock at its media time,
// and the face kept on that clock. Loaded by stream.js only when a stream
// carries Opus (the record format: player/server/src/audio.rs).

// Opus timestamps and pre-skip count at 48 kHz (RFC 7845).
const OPUS_CLOCK_HZ = 48000;

/** The packets of an `O` record: [number of the first, packets]. */
export function opusPackets(payload) {
  const first = new DataView(payload.buffer, payload.byteOffset, 4).getUint32(0, true);
  const packets = [];
  let at = 4;
  while (at < payload.length) {
    const len = payload[at];
    if (len === 0 || at + 1 + len > payload.length) throw new Error('a malformed Opus record');
    packets.push(payload.subarray(at + 1, at + 1 + len));
    at += 1 + len;
  }
  return [first, packets];
}

/** One stream's Opus sound; `stream` is the FaceStream (its counters are kept there). */
export class OpusSound {
  constructor(stream, generation) {
    this.stream = stream;
    this.generation = generation;
    this.origin = null;
    this.pending = [];
    this.nodes = [];
    this.following = false;
    try {
      this.decoder = new AudioDecoder({
        output: (data) => {
          if (this.decoder === null) { data.close(); return; }
          stream.audioDecoded += 1;
          this.pending.push(data);
          this.schedule();
        },
        error: (e) => stream._error(`the Opus decoder failed: ${e.message ?? e}`),
      });
      this.decoder.configure({ codec: 'opus', sampleRate: OPUS_CLOCK_HZ, numberOfChannels: 1 });
    } catch {
      // No decoder after all: the face still moves, silently.
      this.decoder = null;
    }
  }

  /** The sound's media time now (seconds), once it plays; else null. */
  time() {
    const ctx = this.stream.audioContext;
    return this.origin === null || !ctx ? null : ctx.currentTime - this.origin;
  }

  /** An `O` record: its packets to the decoder, each with its time. */
  packets(payload) {
    const [first, packets] = opusPackets(payload);
    const us = this.stream.meta.packet_us;
    for (const [i, data] of packets.entries()) {
      this.stream.opusPackets += 1;
      if (!this.decoder || this.decoder.state !== 'configured') continue;
      this.decoder.decode(new EncodedAudioChunk({ type: 'key', timestamp: (first + i) * us, duration: us, data }));
    }
  }

  /**
   * Starts the sound with the face's first drawn frame: in the next
   * animation frame, after the player has drawn (its first frame after
   * play() counts no time, and under load that frame comes late), media
   * time 0 is put on the AudioContext's clock where the face is then.
   */
  start(at) {
    const s = this.stream;
    try {
      const Ctx = globalThis.AudioContext ?? globalThis.webkitAudioContext;
      if (!Ctx || !this.decoder) return;
      s.audioContext ??= new Ctx();
    } catch {
      return; // No sound (no audio device): the face still moves.
    }
    requestAnimationFrame(() => {
      if (this.decoder === null) return;
      this.origin = s.audioContext.currentTime - (s.player.time ?? at);
      this.schedule();
      this.follow();
    });
  }

  /**
   * The decoded sound on the AudioContext's clock: packet n sounds from
   * n * packet_us less the encoder's delay (pre_skip), at origin + that.
   * Sound whose time has passed (it came late) starts part way in.
   */
  schedule() {
    const s = this.stream;
    const ctx = s.audioContext;
    if (this.origin === null || !ctx) return;
    const skip = (s.meta.pre_skip ?? 0) / OPUS_CLOCK_HZ;
    for (const data of this.pending) {
      const media = data.timestamp / 1e6 - skip;
      const n = data.numberOfFrames;
      const buffer = ctx.createBuffer(1, n, data.sampleRate);
      const plane = new Float32Array(n);
      data.copyTo(plane, { planeIndex: 0, format: 'f32-planar' });
      data.close();
      buffer.copyToChannel(plane, 0);
      const at = this.origin + media;
      const late = ctx.currentTime - at;
      if (late >= buffer.duration) continue;
      const node = ctx.createBufferSource();
      node.buffer = buffer;
      node.connect(s._output ?? ctx.destination);
      if (late > 0) node.start(0, late); else node.start(at);
      node.onended = () => { const k = this.nodes.indexOf(node); if (k >= 0) this.nodes.splice(k, 1); };
      this.nodes.push(node);
      s.audioScheduled.push({ media, at, duration: buffer.duration });
    }
    this.pending = [];
  }

  /**
   * Keeps the face on the sound's clock: each animation frame, after the
   * player has drawn, its time is set to the sound's, so the next frame it
   * draws is the sound's time then (the player's own clock counts frame
   * intervals, which drift from the sound's under load).
   */
  follow() {
    if (this.following) return;
    this.following = true;
    const step = () => {
      const a = this.time();
      if (a === null) { this.following = false; return; }
      const p = this.stream.player;
      if (p.playing && a >= 0 && a < p.duration && Math.abs(p.time - a) > 0.002) p.seek(a);
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  stop() {
    for (const node of this.nodes) {
      try { node.stop(); } catch { /* already stopped */ }
    }
    this.nodes = [];
    if (this.decoder && this.decoder.state !== 'closed') this.decoder.close();
    this.decoder = null;
    for (const data of this.pending) data.close();
    this.pending = [];
    this.origin = null;
  }
}
