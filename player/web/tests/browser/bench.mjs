// Frame rate and memory of the demo page, GPU path against CPU path, in
// Debian's headless Chromium (SwiftShader WebGL2; FACEKIT_BENCH_GL=llvmpipe
// for Mesa's llvmpipe) through playwright-core.
// A benchmark, not a test: it prints numbers and asserts nothing.
//
//   bash player/web/build.sh && node player/web/tests/browser/bench.mjs [SECONDS]
//
// For each renderer ('cpu': the engine deforms in the wasm and the page
// uploads vertices each frame; 'gpu': the FAT mesh tables are morph targets
// applied in the vertex shader), two runs of the demo sequence, looping:
// - desktop: 800 x 560 viewport, canvas 256 px;
// - phone: what DevTools' device mode sets through CDP (412 x 915 at DPR
//   2.625, mobile, touch) with Emulation.setCPUThrottlingRate 4, the demo
//   page's own canvas (480 px, shown 396 px wide).
// A third run of the CPU path in each view issues every draw but makes
// drawElements a no-op while the rate is counted: the page's frame rate
// without the software rasteriser's raster (a phone's GPU takes a
// millisecond or two for the demo face), everything else of a frame as it is.
// FACEKIT_BENCH_ANTIALIAS=1 (or 0) forces the page's multisampling on (or
// off) instead of the player's 'auto' (off on SwiftShader and at DPR >= 2).
// Frames drawn by the player's requestAnimationFrame loop are counted over
// SECONDS (5) after a second of warm-up, then a bare requestAnimationFrame
// loop in the same page gives the browser's own ceiling, and one clearing
// the canvas to a new colour each frame the ceiling for a canvas that
// changes every frame (the compositor's share); on a CPU-only
// machine the ratio is the figure to read, not the absolute rate. The
// main thread's share of a frame (the part CPU throttling slows: the wasm's
// evaluation, the upload, issuing the draws) is timed in the page, and the
// whole of a frame by drawing and reading a pixel back (which waits for
// SwiftShader, in the unthrottled GPU process), then the draw alone, whole
// and at a 1-pixel viewport (the triangles' share: vertex shading and set-up
// with no pixel filled). Memory:
// CDP Performance.getMetrics (JS heap), the wasm memory, and the PSS of
// every process of the browser (Linux smaps_rollup).
import { chromium } from 'playwright-core';
import { createServer } from 'node:http';
import { readFile } from 'node:fs/promises';
import { readFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { dirname, extname, join, normalize } from 'node:path';
import { fileURLToPath } from 'node:url';

const seconds = Number(process.argv[2] ?? 5);
const web = normalize(join(dirname(fileURLToPath(import.meta.url)), '..', '..'));
const types = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.mjs': 'text/javascript' };
const server = createServer(async (req, res) => {
  const path = normalize(join(web, decodeURIComponent(new URL(req.url, 'http://x').pathname)));
  if (!path.startsWith(web)) { res.writeHead(403).end(); return; }
  try {
    const body = await readFile(path);
    res.writeHead(200, { 'content-type': types[extname(path)] ?? 'application/octet-stream' }).end(body);
  } catch {
    res.writeHead(404).end();
  }
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${server.address().port}`;

const tag = `--facekit-bench=${process.pid}`;
// The software GPU: SwiftShader (Chromium's own, the tests' one), or with
// FACEKIT_BENCH_GL=llvmpipe Mesa's llvmpipe through ANGLE's EGL backend
// (Debian's libegl-mesa0 and libgl1-mesa-dri).
const glArgs = process.env.FACEKIT_BENCH_GL === 'llvmpipe'
  ? ['--ignore-gpu-blocklist', '--use-gl=angle', '--use-angle=gl-egl', '--ozone-platform=headless']
  : ['--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: [tag, '--no-sandbox', ...glArgs],
});

// PSS of this browser's processes (the one with our tag and its children).
function browserPss() {
  const rows = execFileSync('ps', ['-eo', 'pid=,ppid=,args='], { encoding: 'utf8' })
    .trim().split('\n').map((l) => l.trim().split(/\s+/));
  const root = rows.find((r) => r.slice(2).includes(tag));
  if (!root) return null;
  const ours = new Set([root[0]]);
  for (let grew = true; grew;) {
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

async function run(renderer, phone, noRaster) {
  const context = await browser.newContext(phone
    ? { viewport: { width: 412, height: 915 }, deviceScaleFactor: 2.625, isMobile: true, hasTouch: true }
    : { viewport: { width: 800, height: 560 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  const aa = process.env.FACEKIT_BENCH_ANTIALIAS ? `&antialias=${process.env.FACEKIT_BENCH_ANTIALIAS}` : '';
  await page.goto(`${base}/demo/index.html?autoplay=0&loop=1&renderer=${renderer}${phone ? '' : '&size=256'}${aa}`);
  await page.waitForFunction(() => window.facekitReady === true, null, { timeout: 120000 });
  const cdp = await context.newCDPSession(page);
  if (phone) {
    await cdp.send('Emulation.setDeviceMetricsOverride', { width: 412, height: 915, deviceScaleFactor: 2.625, mobile: true });
    await cdp.send('Emulation.setTouchEmulationEnabled', { enabled: true, maxTouchPoints: 5 });
    await cdp.send('Emulation.setCPUThrottlingRate', { rate: 4 });
  }
  const r = await page.evaluate(async ({ secs, noRaster }) => {
    const p = window.facekitPlayer;
    const sleep = (ms) => new Promise((res) => setTimeout(res, ms));
    // 'no raster': every frame evaluated, uploaded and its draws issued,
    // but drawElements a no-op: the page's frame rate without the
    // rasteriser's work, which a phone's GPU does in a millisecond or two.
    const drawElements = p.gl.drawElements;
    if (noRaster) p.gl.drawElements = () => {};
    p.loop = true;
    p.playDemo();
    await sleep(1000);
    const s0 = { ...p.stats };
    const w0 = performance.now();
    await sleep(secs * 1000);
    const s1 = { ...p.stats };
    const dt = (performance.now() - w0) / 1000;
    p.pause();
    p.gl.drawElements = drawElements;
    const n = s1.frames - s0.frames;
    let bare = 0;
    let on = true;
    const f = () => { bare++; if (on) requestAnimationFrame(f); };
    requestAnimationFrame(f);
    const b0 = performance.now();
    await sleep(2000);
    on = false;
    const bareFps = bare / ((performance.now() - b0) / 1000);
    // The ceiling for a canvas that changes every frame: the same loop
    // clearing the player's canvas to a new colour (the compositor's and
    // SwiftShader's work for a changed canvas, without the face).
    const gl = p.gl;
    let cleared = 0;
    on = true;
    const g = () => {
      cleared++;
      gl.clearColor((cleared % 64) / 64, 0.2, 0.3, 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      if (on) requestAnimationFrame(g);
    };
    requestAnimationFrame(g);
    const c0 = performance.now();
    await sleep(2000);
    on = false;
    const clearFps = cleared / ((performance.now() - c0) / 1000);
    // The whole cost of one frame, the GPU's work included: draw, then read
    // a pixel back, which waits until the drawing is done (median of 9).
    const px = new Uint8Array(4);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const costs = [];
    for (let i = 0; i < 9; i++) {
      p.seek((0.4 + i * 0.61) % p.duration);
      const c0 = performance.now();
      p.renderNow();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
      costs.push(performance.now() - c0);
    }
    costs.sort((a, b) => a - b);
    // The draw alone (the frame's meshes drawn again, no evaluation), whole
    // and with a 1-pixel viewport: what the rasteriser spends on the
    // triangles (vertex shading, set-up, clipping) before any pixel.
    const drawn = (viewport) => {
      const own = gl.viewport;
      if (viewport) gl.viewport = () => own.call(gl, 0, 0, 1, 1);
      const t = [];
      for (let i = 0; i < 9; i++) {
        const c0 = performance.now();
        p._draw();
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
        t.push(performance.now() - c0);
      }
      gl.viewport = own;
      return t.sort((a, b) => a - b)[4];
    };
    const drawOnlyMs = drawn(false);
    const trianglesOnlyMs = drawn(true);
    const per = (k) => (n > 0 ? (s1[k] - s0[k]) / n : null);
    return {
      gpu: p.gpu,
      antialias: p.antialias,
      canvas: p.canvas.width,
      frames: n,
      fps: n / dt,
      bareRafFps: bareFps,
      clearRafFps: clearFps,
      evaluateMs: per('evaluateMs'),
      uploadMs: per('uploadMs'),
      drawMs: per('drawMs'),
      syncFrameMs: costs[4],
      drawOnlyMs,
      trianglesOnlyMs,
      wasmMemoryBytes: p.x.memory.buffer.byteLength,
    };
  }, { secs: seconds, noRaster });
  await cdp.send('Performance.enable');
  const { metrics } = await cdp.send('Performance.getMetrics');
  const m = Object.fromEntries(metrics.map((x) => [x.name, x.value]));
  r.jsHeapUsedBytes = m.JSHeapUsedSize;
  r.jsHeapTotalBytes = m.JSHeapTotalSize;
  r.browserPss = browserPss();
  r.errors = errors;
  await context.close();
  return r;
}

const mb = (b) => (b == null ? '-' : `${(b / 1048576).toFixed(1)} MB`);
const out = { pssAtLaunch: browserPss(), runs: [] };
try {
  for (const phone of [false, true]) {
    for (const [renderer, noRaster] of [['cpu', false], ['gpu', false], ['cpu', true]]) {
      const r = await run(renderer, phone, noRaster);
      r.renderer = noRaster ? `${renderer}, no raster` : renderer;
      r.view = phone ? 'phone 4x' : 'desktop';
      out.runs.push(r);
      const f = (v) => (v == null ? '-' : v.toFixed(2));
      console.log(`${r.view.padEnd(8)} ${r.renderer} (gpu path ${r.gpu}, canvas ${r.canvas} px, antialias ${r.antialias}): ${f(r.fps)} fps (bare rAF ${f(r.bareRafFps)} fps, ratio ${f(r.fps / r.bareRafFps)}; canvas cleared each frame ${f(r.clearRafFps)} fps, ratio ${f(r.fps / r.clearRafFps)}); ` +
        `main thread per frame: evaluate ${f(r.evaluateMs)} ms, upload ${f(r.uploadMs)} ms, issue draws ${f(r.drawMs)} ms; ` +
        `a frame drawn and waited for ${f(r.syncFrameMs)} ms (its draw alone ${f(r.drawOnlyMs)} ms, at a 1-pixel viewport ${f(r.trianglesOnlyMs)} ms); ` +
        `JS heap ${mb(r.jsHeapUsedBytes)} (total ${mb(r.jsHeapTotalBytes)}), wasm ${mb(r.wasmMemoryBytes)}, ` +
        `browser PSS ${mb(r.browserPss?.total)} (renderer ${mb(r.browserPss?.byType.renderer)}, gpu ${mb(r.browserPss?.byType['gpu-process'])})` +
        (r.errors.length ? `; errors: ${r.errors.join(' | ')}` : ''));
    }
  }
  console.log(`browser PSS at launch ${mb(out.pssAtLaunch?.total)}; load average ${readFileSync('/proc/loadavg', 'utf8').split(' ').slice(0, 3).join(' ')}`);
  if (process.env.FACEKIT_BENCH_JSON) console.log(JSON.stringify(out));
} finally {
  await browser.close();
  server.close();
}
