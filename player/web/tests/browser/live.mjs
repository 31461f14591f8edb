// Starts `facekit serve --live-plugin livelink` on a free loopback port,
// opens the demo page in Debian's headless Chromium (playwright-core) and
// plays the Live Link Face receiver through the page's JS API
// (FaceStream.live over the /live WebSocket) while the calling test sends
// packets to the UDP port; stops after the player holds enough frames or a
// deadline, stops the server, and prints what it saw as one JSON object.
//
//   node live.mjs FACEKIT_BIN FOLDER WEB_DIR UDP_PORT FRAMES
//
// FRAMES: how many frames the page must hold before it stops the stream.
import { chromium } from 'playwright-core';
import { startServe } from './facekit-serve.mjs';

const [bin, folder, web, port, frames] = process.argv.slice(2);
const result = { errors: [], console: [] };
// Bounds against a hang on a slow machine; never timing assertions.
const READY_MS = 60000;
const LIVE_MS = 60000;

const served = await startServe(bin, [folder, '--port', '0', '--web', web, '--live-plugin', 'livelink'], READY_MS);
const base = served.base;

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage({ viewport: { width: 300, height: 300 } });
  page.on('pageerror', (e) => result.errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') result.console.push(m.text()); });
  await page.goto(`${base}/demo/index.html?size=128&autoplay=0&loop=0`);
  await page.waitForFunction(() => window.facekitReady === true, null, { timeout: READY_MS });
  result.live = await page.evaluate(async ([port, want, liveMs]) => {
    const { FaceStream } = await import('/js/stream.js');
    const p = window.facekitPlayer;
    const t0 = performance.now();
    const seen = { events: [], faps: [] };
    const s = new FaceStream(p, { audio: false });
    let held = 0;
    for (const name of ['meta', 'firstframe', 'chunk', 'end', 'error']) {
      s.addEventListener(name, (e) => {
        seen.events.push({ name, ms: performance.now() - t0, detail: e.detail });
        if (name === 'chunk') held = e.detail.frames;
      });
    }
    let frameEvents = 0;
    p.addEventListener('frame', () => { frameEvents += 1; });
    const ended = s.live('livelink', { port }).then(
      (summary) => ({ summary }),
      (e) => ({ failure: String(e.message ?? e) }),
    );
    let outcome = null;
    ended.then((o) => { outcome = o; });
    while (performance.now() - t0 < liveMs && held < want && !outcome) {
      await new Promise((r) => setTimeout(r, 50));
    }
    seen.held = held;
    // Where the face was while the stream came: playing, not stuck at 0.
    seen.timeAtHeld = p.time;
    seen.durationAtHeld = p.duration;
    seen.stoppedEarly = outcome;
    // Stop the source; the face plays on to the end of what arrived.
    s.stop();
    const until = performance.now() + (p.duration - p.time) * 1000 + 10000;
    while (performance.now() < until && p.playing) await new Promise((r) => setTimeout(r, 20));
    seen.endTime = p.time;
    seen.duration = p.duration;
    seen.fps = p.fps;
    seen.frameEvents = frameEvents;
    // What the face shows at each frame of what arrived: open_jaw (3) and
    // head_yaw (49), drawn one by one.
    p.pause();
    const n = Math.round(p.duration * p.fps);
    for (let k = 0; k < n; k++) {
      p.seek(k / p.fps);
      const index = p.renderNow();
      seen.faps.push({ index, jaw: p.x.fk_fap(p.handle, 3), yaw: p.x.fk_fap(p.handle, 49) });
    }
    return seen;
  }, [Number(port), Number(frames), LIVE_MS]);
} catch (e) {
  result.failure = String(e.stack ?? e);
} finally {
  await browser.close();
  result.serverExit = await served.stop();
  result.serverErr = served.stderr();
}
console.log(JSON.stringify(result));
