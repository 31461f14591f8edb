// Drives the demo page in Debian's headless Chromium (playwright-core, no
// browser download) and prints what it saw as one JSON object.
//
//   node run.mjs BASE_URL OUT_DIR '{"frameTime": 2.6, "size": 256, "pageShot": "...", "measure": true}'
//
// BASE_URL serves player/web (demo/ and pkg/). OUT_DIR receives frame.png
// (the canvas at frameTime with nothing pushed) for the Rust test to compare
// with facekit-render.
import { chromium } from 'playwright-core';
import { join } from 'node:path';
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';

const [base, outDir, optText] = process.argv.slice(2);
const opt = JSON.parse(optText ?? '{}');
const size = opt.size ?? 256;
const result = { errors: [], console: [] };

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  // The tag finds this browser's processes for the memory figure.
  args: [`--facekit-run=${process.pid}`, '--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
// Proportional set size (Linux smaps_rollup: each shared page divided among
// the processes that map it) of this browser's processes: the browser and
// all its children (GPU, renderers, utilities), in bytes.
function browserPss() {
  const rows = execFileSync('ps', ['-eo', 'pid=,ppid=,args='], { encoding: 'utf8' })
    .trim().split('\n').map((l) => l.trim().split(/\s+/));
  const root = rows.find((r) => r.slice(2).some((a) => a === `--facekit-run=${process.pid}`));
  if (!root) return null;
  const ours = new Set([root[0]]);
  let grew = true;
  while (grew) {
    grew = false;
    for (const r of rows) if (!ours.has(r[0]) && ours.has(r[1])) { ours.add(r[0]); grew = true; }
  }
  const byType = {};
  let total = 0;
  for (const r of rows.filter((x) => ours.has(x[0]))) {
    try {
      const m = readFileSync(`/proc/${r[0]}/smaps_rollup`, 'utf8').match(/^Pss:\s+(\d+) kB/m);
      if (!m) continue;
      const type = (r.slice(2).find((a) => a.startsWith('--type=')) ?? '--type=browser').slice(7);
      byType[type] = (byType[type] ?? 0) + Number(m[1]) * 1024;
      total += Number(m[1]) * 1024;
    } catch { /* the process ended */ }
  }
  return { total, byType };
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function openDemo(context, query) {
  const page = await context.newPage();
  page.on('pageerror', (e) => result.errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') result.console.push(m.text()); });
  await page.goto(`${base}/demo/index.html?${query}`);
  await page.waitForFunction(() => window.facekitReady === true, null, { timeout: 30000 });
  return page;
}

try {
  await sleep(1000);
  result.browserPssAtLaunchBytes = browserPss();
  const context = await browser.newContext({ viewport: { width: 800, height: 560 } });
  const page = await openDemo(context, `size=${size}&autoplay=0&loop=0`);
  result.loaded = true;
  result.webgl2 = await page.evaluate(() => !!window.facekitPlayer.gl);
  // The wasm needs nothing from the page (no wasm-bindgen glue).
  result.wasmImports = await page.evaluate(async () => WebAssembly.Module.imports(
    await WebAssembly.compileStreaming(fetch('../pkg/facekit.wasm'))).map((i) => `${i.module}.${i.name}`));

  // The page's side: listeners on the player's events.
  await page.evaluate(() => {
    const p = window.facekitPlayer;
    window.seen = { frames: [], visemes: [], ends: 0, errors: [] };
    p.addEventListener('frame', (e) => window.seen.frames.push(e.detail.index));
    p.addEventListener('viseme', (e) => window.seen.visemes.push(e.detail.viseme));
    p.addEventListener('end', () => { window.seen.ends += 1; });
    p.addEventListener('error', (e) => window.seen.errors.push(e.detail.message));
  });

  // Play the demo sequence to its end (it plays in real time).
  const t0 = Date.now();
  await page.evaluate(() => window.facekitPlayer.playDemo());
  await page.waitForFunction(() => window.seen.ends > 0, null, { timeout: 60000 });
  result.playWallSeconds = (Date.now() - t0) / 1000;
  Object.assign(result, await page.evaluate(() => {
    const p = window.facekitPlayer;
    return {
      duration: p.duration,
      fps: p.fps,
      endTime: p.time,
      frameEvents: window.seen.frames.length,
      distinctFrames: new Set(window.seen.frames).size,
      lastFrame: window.seen.frames[window.seen.frames.length - 1],
      visemes: [...new Set(window.seen.visemes)].sort((a, b) => a - b),
      ends: window.seen.ends,
      stats: { ...p.stats },
    };
  }));

  // The page drives the face: a FAP pushed from JS reaches the engine and
  // changes the picture; the engine answers with a frame event.
  const canvas = page.locator('#face');
  await page.evaluate(() => { const p = window.facekitPlayer; p.seek(1.0); p.renderNow(); });
  const before = await canvas.screenshot();
  const jawBefore = await page.evaluate(() => {
    const p = window.facekitPlayer;
    const before = p.fap(3);
    p.setFaps({ 3: 900 });
    p.renderNow();
    return before;
  });
  const after = await canvas.screenshot();
  result.jawChangedPicture = !before.equals(after);
  Object.assign(result, await page.evaluate(() => {
    const p = window.facekitPlayer;
    const n = window.seen.frames.length;
    p.seek(1.2);
    p.renderNow();
    return { jawAfter: p.fap(3), frameEventAfterSeek: window.seen.frames.slice(n) };
  }));
  result.jawBefore = jawBefore;

  // Errors come back as events with where they are.
  result.badFap = await page.evaluate(async () => {
    const p = window.facekitPlayer;
    const bad = new TextEncoder().encode('2.1 bad 25 2\n1 1 0\n');
    try { await p.loadFap(bad); return { rejected: false, events: window.seen.errors }; } catch (e) {
      return { rejected: true, message: String(e.message), events: window.seen.errors };
    }
  });
  // A .fap stream given as bytes plays: FAP 3 at 0 then 600.
  result.fapStream = await page.evaluate(async () => {
    const p = window.facekitPlayer;
    p.clearFaps();
    const mask = (on) => Array.from({ length: 68 }, (_, i) => (on.includes(i + 1) ? 1 : 0)).join(' ');
    const text = `2.1 test 25 3\n${mask([3])}\n0 0\n${mask([3])}\n1 300\n${mask([3])}\n2 600\n`;
    await p.loadFap(new TextEncoder().encode(text));
    p.seek(2 / 25);
    p.renderNow();
    return { duration: p.duration, jawAtEnd: p.fap(3) };
  });

  // A phone-sized viewport with touch: a tap blinks (FAP 19 shut), a drag
  // turns the head (FAP 49).
  {
    const phone = await browser.newContext({ viewport: { width: 412, height: 800 }, isMobile: true, hasTouch: true });
    const pp = await openDemo(phone, 'size=320&autoplay=0&loop=1');
    const box = await pp.locator('#face').boundingBox();
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    await pp.touchscreen.tap(cx, cy);
    result.touchTap = await pp.evaluate(() => { const p = window.facekitPlayer; p.renderNow(); return { blinks: window.facekitBlinks ?? 0, fap19: p.fap(19) }; });
    const pc = await phone.newCDPSession(pp);
    await pc.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: [{ x: cx, y: cy }] });
    for (let k = 1; k <= 5; k++) {
      await pc.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: [{ x: cx + k * 16, y: cy }] });
    }
    result.touchDragFap49 = await pp.evaluate(() => { const p = window.facekitPlayer; p.renderNow(); return p.fap(49); });
    await pc.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
    result.phoneCanvasWidth = box.width;
    await phone.close();
  }

  // An FBA bitstream given as bytes plays (the Rust test encoded it).
  if (opt.fba) {
    result.fbaStream = await page.evaluate(async ({ bytes, t }) => {
      const p = window.facekitPlayer;
      p.clearFaps();
      await p.loadFap(new Uint8Array(bytes));
      p.seek(t);
      p.renderNow();
      return { duration: p.duration, fap48: p.fap(48) };
    }, { bytes: opt.fba, t: opt.fbaTime });
  }

  // The frame the Rust test compares with facekit-render.
  await page.evaluate((t) => {
    const p = window.facekitPlayer;
    p.clearFaps();
    p.playDemo();
    p.pause();
    p.seek(t);
    p.renderNow();
  }, opt.frameTime ?? 2.6);
  await canvas.screenshot({ path: join(outDir, 'frame.png') });

  if (opt.measure) {
    // Frame rate while playing (looping), against a bare requestAnimationFrame
    // loop in the same browser: SwiftShader renders on the CPU, so the ratio
    // is the figure, not the absolute rate.
    const measureFps = async (pg) => pg.evaluate(async () => {
      const p = window.facekitPlayer;
      p.loop = true;
      p.playDemo();
      await new Promise((r) => setTimeout(r, 500));
      const s0 = { ...p.stats };
      const w0 = performance.now();
      await new Promise((r) => setTimeout(r, 3000));
      const s1 = { ...p.stats };
      const dt = (performance.now() - w0) / 1000;
      const n = s1.frames - s0.frames;
      p.pause();
      return {
        fps: n / dt,
        evaluateMs: (s1.evaluateMs - s0.evaluateMs) / n,
        uploadMs: (s1.uploadMs - s0.uploadMs) / n,
        drawMs: (s1.drawMs - s0.drawMs) / n,
      };
    });
    const baseline = async (pg) => pg.evaluate(async () => {
      let n = 0;
      let run = true;
      const f = () => { n++; if (run) requestAnimationFrame(f); };
      requestAnimationFrame(f);
      await new Promise((r) => setTimeout(r, 2000));
      run = false;
      return n / 2;
    });
    result.desktop = { page: await measureFps(page), bareRafFps: await baseline(page) };
    const cdp = await context.newCDPSession(page);
    await cdp.send('Performance.enable');
    const { metrics } = await cdp.send('Performance.getMetrics');
    result.metrics = Object.fromEntries(metrics.filter((m) => /Heap|Nodes|Documents|Frames|Listeners/.test(m.name)).map((m) => [m.name, m.value]));
    result.memory = await cdp.send('Memory.getDOMCounters').catch(() => null);
    const heap = await page.evaluate(() => (performance.memory ? performance.memory.usedJSHeapSize : null));
    result.performanceMemoryUsed = heap;
    result.browserPssBytes = browserPss();
    result.wasmMemoryBytes = await page.evaluate(() => window.facekitPlayer.x.memory.buffer.byteLength);

    // A phone: mobile viewport with touch, CPU throttled 4x.
    const phone = await browser.newContext({
      viewport: { width: 412, height: 915 }, deviceScaleFactor: 2.625, isMobile: true, hasTouch: true,
    });
    const ppage = await openDemo(phone, 'size=360&autoplay=0&loop=1');
    const pcdp = await phone.newCDPSession(ppage);
    await pcdp.send('Emulation.setCPUThrottlingRate', { rate: 4 });
    result.phone = { page: await measureFps(ppage), bareRafFps: await baseline(ppage) };
    await phone.close();
  }

  if (opt.pageShot) {
    // The page as a person sees it: the default canvas, mid-speech, with
    // joy pushed from the page.
    const shot = await browser.newContext({ viewport: { width: 1000, height: 640 } });
    const sp = await openDemo(shot, 'autoplay=0');
    await sp.evaluate(() => {
      const p = window.facekitPlayer;
      p.playDemo();
      p.pause();
      p.seek(2.6);
    });
    await sp.selectOption('#expression', '1');
    await sp.locator('#seek').evaluate((e) => { e.value = 2.6; });
    await sleep(1500);
    await sp.screenshot({ path: opt.pageShot });
    await shot.close();
  }
  result.seen = await page.evaluate(() => ({ errors: window.seen.errors }));
  await context.close();
} catch (e) {
  result.failure = String(e && e.stack ? e.stack : e);
} finally {
  await browser.close();
}
process.stdout.write(JSON.stringify(result) + '\n');
