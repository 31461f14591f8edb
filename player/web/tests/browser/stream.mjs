// Starts `facekit serve` on a free loopback port and, in the demo page in
// Debian's headless Chromium (playwright-core):
// - plays STREAM_PATH (an .fba of the folder, with its .wav beside it, sent
//   as WAV records interleaved by time) through a throttled network (CDP
//   Network.emulateNetworkConditions), so that its records arrive one by
//   one over seconds while the face plays: the page's decode counters
//   (FacePlayer.stats.stream*), the stream's events, and the FAPs the page
//   holds at every frame afterwards; and the FBA the server codes for it
//   (?format=fba), fetched unthrottled, to decode natively;
// - says TEXT with Opus sound through the real espeak-ng plugin, and at
//   every frame event takes the sound's time three ways: the Web Audio
//   clock (AudioContext.currentTime), what is heard (getOutputTimestamp:
//   the clock less the output latency, mapped to the moment of the event),
//   and the latencies themselves;
// then stops the server and prints what it saw as one JSON object.
//
//   node stream.mjs FACEKIT_BIN FOLDER WEB_DIR STREAM_PATH TEXT
import { chromium } from 'playwright-core';
import { startServe } from './facekit-serve.mjs';

const [bin, folder, web, streamPath, text] = process.argv.slice(2);
const result = { errors: [], console: [] };
// Bounds against a hang on a slow machine; never timing assertions.
const READY_MS = 120000;

const served = await startServe(bin, [folder, '--port', '0', '--web', web], READY_MS);
const base = served.base;

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--autoplay-policy=no-user-gesture-required'],
});
try {
  const page = await browser.newPage({ viewport: { width: 300, height: 300 } });
  page.on('pageerror', (e) => result.errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') result.console.push(m.text()); });
  await page.goto(`${base}/demo/index.html?size=128&autoplay=0&loop=0`);
  await page.waitForFunction(() => window.facekitReady === true, null, { timeout: READY_MS });

  // The stream over a slow network: Chromium's throttling lets a 1,500
  // byte packet through a tick, so the FBA (a few hundred bytes a second of
  // frames) would come in two or three bursts; the WAV beside it (16 KB a
  // second, each second's sound sent before its frames) at 32 KB a second
  // spreads the FBA records over the stream's first seconds.
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Network.enable');
  await cdp.send('Network.emulateNetworkConditions', {
    offline: false, latency: 20, downloadThroughput: 32000, uploadThroughput: 1500000,
  });
  result.stream = await page.evaluate(async ([path, readyMs]) => {
    const { FaceStream } = await import('/js/stream.js');
    const p = window.facekitPlayer;
    const t0 = performance.now();
    const before = { ...p.stats };
    const seen = { events: [], framesWhileArriving: 0, waits: 0 };
    // The WAV's records come over the wire; the page plays no sound.
    const s = new FaceStream(p, { audio: false, audioCoding: 'wav' });
    let ended = false;
    for (const name of ['meta', 'firstframe', 'chunk', 'end', 'error']) {
      s.addEventListener(name, (e) => {
        seen.events.push({ name, ms: performance.now() - t0, detail: name === 'meta' ? null : e.detail });
        if (name === 'end') ended = true;
      });
    }
    // Frames drawn before the stream's end: the face moves while it comes.
    const times = new Set();
    const onFrame = (e) => { if (!ended) times.add(e.detail.index); };
    p.addEventListener('frame', onFrame);
    try {
      seen.summary = await s.play(path);
    } catch (e) {
      seen.failure = String(e.message ?? e);
    }
    const until = performance.now() + (p.duration - p.time) * 1000 + readyMs;
    while (performance.now() < until && p.playing) await new Promise((r) => setTimeout(r, 50));
    p.removeEventListener('frame', onFrame);
    seen.framesWhileArriving = times.size;
    seen.stats = Object.fromEntries(['streamPushes', 'streamBytes', 'streamFrames'].map((k) => [k, p.stats[k] - before[k]]));
    seen.fbaBytes = s.fbaBytes;
    seen.fbaRecords = s.fbaRecords;
    seen.duration = p.duration;
    seen.fps = p.fps;
    seen.endTime = p.time;
    // What the page holds at each frame: FAPs 3 (open_jaw) and 48
    // (head_pitch), evaluated without drawing.
    const x = p.x;
    seen.faps = [];
    const n = Math.round(p.duration * p.fps);
    for (let k = 0; k < n; k++) {
      x.fk_evaluate(p.handle, k / p.fps);
      seen.faps.push([x.fk_fap(p.handle, 3), x.fk_fap(p.handle, 48)]);
    }
    return seen;
  }, [streamPath, READY_MS]);
  await cdp.send('Network.emulateNetworkConditions', {
    offline: false, latency: 0, downloadThroughput: -1, uploadThroughput: -1,
  });
  // The FBA the server coded for that stream, as one file.
  const fbaReply = await fetch(`${base}${streamPath}?format=fba`);
  result.servedFba = fbaReply.ok ? Array.from(new Uint8Array(await fbaReply.arrayBuffer())) : `HTTP ${fbaReply.status}`;

  // Opus say(): the face's time at each frame event against the sound's.
  result.sync = await page.evaluate(async ([text, readyMs]) => {
    const { FaceStream } = await import('/js/stream.js');
    const p = window.facekitPlayer;
    const ctx = new AudioContext();
    await ctx.resume();
    const s = new FaceStream(p, { audioContext: ctx });
    const seen = { frames: [], baseLatency: ctx.baseLatency, outputLatency: [] };
    const onFrame = (e) => {
      const origin = s._opusSound?.origin;
      if (origin === null || origin === undefined) return;
      const now = performance.now();
      const ts = ctx.getOutputTimestamp();
      const heardAt = (t) => (ts.performanceTime > 0 ? ts.contextTime + (t - ts.performanceTime) / 1000 - origin : null);
      // The sound heard at the event, and at the moment the frame's time
      // was taken from the clock (detail.at, before its evaluation and draw).
      seen.frames.push({ face: e.detail.time, clock: ctx.currentTime - origin, heard: heardAt(now), heardAtTime: heardAt(e.detail.at), outputLatency: ctx.outputLatency });
    };
    p.addEventListener('frame', onFrame);
    s.addEventListener('meta', (e) => { seen.meta = e.detail; });
    try {
      seen.summary = await s.say(text, { voice: 'en-us', seed: 1 });
    } catch (e) {
      seen.failure = String(e.message ?? e);
    }
    const until = performance.now() + (p.duration - p.time) * 1000 + readyMs;
    while (performance.now() < until && p.playing) await new Promise((r) => setTimeout(r, 50));
    p.removeEventListener('frame', onFrame);
    seen.duration = p.duration;
    seen.drawMs = p.stats.frames ? (p.stats.evaluateMs + p.stats.uploadMs + p.stats.drawMs) / p.stats.frames : null;
    s.stop();
    await ctx.close();
    return seen;
  }, [text, READY_MS]);
} catch (e) {
  result.failure = String(e.stack ?? e);
} finally {
  await browser.close();
  result.serverExit = await served.stop();
}
console.log(JSON.stringify(result));
