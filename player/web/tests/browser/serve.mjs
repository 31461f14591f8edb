// Starts `facekit serve` on a free loopback port, plays a stream from it and
// a say() in the demo page in Debian's headless Chromium (playwright-core),
// stops the server, and prints what it saw as one JSON object.
//
//   node serve.mjs FACEKIT_BIN FOLDER WEB_DIR STREAM_PATH
//
// FOLDER holds STREAM_PATH (an .fba); WEB_DIR is player/web with pkg/ built.
import { chromium } from 'playwright-core';
import { startServe } from './facekit-serve.mjs';

const [bin, folder, web, streamPath] = process.argv.slice(2);
const result = { errors: [], console: [] };

const served = await startServe(bin, [folder, '--port', '0', '--web', web], 60000);
const base = served.base;
result.base = base;

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--autoplay-policy=no-user-gesture-required'],
});
try {
  const page = await browser.newPage({ viewport: { width: 400, height: 400 } });
  page.on('pageerror', (e) => result.errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') result.console.push(m.text()); });
  await page.goto(`${base}/demo/index.html?size=128&autoplay=0&loop=0`);
  await page.waitForFunction(() => window.facekitReady === true, null, { timeout: 60000 });
  result.faces = await page.evaluate(async () => (await fetch('/faces')).json());

  // The page's side: the player's viseme events and the stream's events,
  // each with the time it came.
  const run = async (what, arg) => page.evaluate(async ([what, arg]) => {
    const { FaceStream } = await import('/js/stream.js');
    const p = window.facekitPlayer;
    const t0 = performance.now();
    const seen = { visemes: [], events: [] };
    const onViseme = (e) => seen.visemes.push({ viseme: e.detail.viseme, ms: performance.now() - t0 });
    p.addEventListener('viseme', onViseme);
    // The WAV path here (pages without WebCodecs); Opus below.
    const s = new FaceStream(p, { audioCoding: 'wav' });
    for (const name of ['meta', 'firstframe', 'chunk', 'end', 'error']) {
      s.addEventListener(name, (e) => seen.events.push({ name, ms: performance.now() - t0, detail: e.detail }));
    }
    try {
      seen.summary = what === 'say' ? await s.say(arg, { voice: 'en-us', seed: 1 }) : await s.play(arg);
    } catch (e) {
      seen.failure = String(e.message ?? e);
    }
    // Let the face play on to the end of what arrived.
    const until = performance.now() + (p.duration - p.time) * 1000 + 500;
    while (performance.now() < until && p.playing) await new Promise((r) => setTimeout(r, 50));
    p.removeEventListener('viseme', onViseme);
    seen.duration = p.duration;
    seen.audioBytes = s.wavBlob().size;
    return seen;
  }, [what, arg]);

  result.stream = await run('play', streamPath);
  result.say = await run('say', 'Hello there. How are you today?');
  // Opus: the page's default where WebCodecs decodes it. The sound goes
  // through an analyser (to see it play) on a context of the test's own;
  // the face's and the sound's clocks are sampled as it plays.
  result.sayOpus = await page.evaluate(async (text) => {
    const { FaceStream, opusSupported } = await import('/js/stream.js');
    const p = window.facekitPlayer;
    const ctx = new AudioContext();
    await ctx.resume();
    const analyser = ctx.createAnalyser();
    analyser.fftSize = 1024;
    analyser.connect(ctx.destination);
    const s = new FaceStream(p, { audioContext: ctx, audioOutput: analyser });
    const seen = { supported: await opusSupported(), visemes: [], samples: [], frames: [] };
    // Each frame the player draws, with the sound's time as it draws it.
    const onViseme = (e) => seen.visemes.push({ viseme: e.detail.viseme, face: e.detail.time, audio: s.audioTime() });
    const onFrame = (e) => { const audio = s.audioTime(); if (audio !== null) seen.frames.push({ face: e.detail.time, audio }); };
    p.addEventListener('viseme', onViseme);
    p.addEventListener('frame', onFrame);
    s.addEventListener('meta', (e) => { seen.meta = e.detail; });
    const buf = new Float32Array(analyser.fftSize);
    let sampling = true;
    const sampler = (async () => {
      while (sampling) {
        const audio = s.audioTime();
        if (audio !== null && p.playing) {
          analyser.getFloatTimeDomainData(buf);
          let e = 0;
          for (const v of buf) e += v * v;
          seen.samples.push({ face: p.time, audio, rms: Math.sqrt(e / buf.length) });
        }
        await new Promise((r) => setTimeout(r, 20));
      }
    })();
    try {
      seen.summary = await s.say(text, { voice: 'en-us', seed: 1 });
    } catch (e) {
      seen.failure = String(e.message ?? e);
    }
    const until = performance.now() + (p.duration - p.time) * 1000 + 500;
    while (performance.now() < until && p.playing) await new Promise((r) => setTimeout(r, 50));
    sampling = false;
    await sampler;
    p.removeEventListener('viseme', onViseme);
    p.removeEventListener('frame', onFrame);
    Object.assign(seen, {
      duration: p.duration, opusPackets: s.opusPackets, opusBytes: s.opusBytes,
      audioDecoded: s.audioDecoded, scheduled: s.audioScheduled, wavBytes: s.wavBlob().size,
      ctxState: ctx.state,
    });
    s.stop();
    await ctx.close();
    return seen;
  }, 'Hello there. How are you today?');
  result.badSay = await page.evaluate(async () => {
    const r = await fetch('/say', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"text": 3}' });
    return { status: r.status, body: await r.json() };
  });
} catch (e) {
  result.failure = String(e.stack ?? e);
} finally {
  await browser.close();
  result.serverExit = await served.stop();
}
console.log(JSON.stringify(result));
