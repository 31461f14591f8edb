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
  args: [`--facekit-run=${process.pid}`, '--no-sandbox', '--autoplay-policy=no-user-gesture-required', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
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
    const phone = await browser.newContext({ viewport: { width: 412, height: 800 }, deviceScaleFactor: 2.625, isMobile: true, hasTouch: true });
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
    result.phoneAntialias = await pp.evaluate(() => ({ dpr: devicePixelRatio, chosen: window.facekitPlayer.antialias, context: window.facekitPlayer.gl.getContextAttributes().antialias }));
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

  // A GLB that facekit wrote (the Rust test wrote the demo face's), given
  // by URL: it shows the same face as the demo face, and its morph targets
  // move it.
  if (opt.glb) {
    await page.route('**/test-face.glb', (route) => route.fulfill({ body: readFileSync(opt.glb), contentType: 'model/gltf-binary' }));
    // The same GLB through facekit-gltf's compaction (KHR_mesh_quantization
    // + EXT_meshopt_compression, what `facekit convert --compact` writes).
    await page.route('**/test-face-compact.glb', (route) => route.fulfill({ body: readFileSync(opt.compactGlb), contentType: 'model/gltf-binary' }));
    result.glb = await page.evaluate(async () => {
      const p = window.facekitPlayer;
      const gl = p.gl;
      const pixels = () => {
        p.renderNow();
        const px = new Uint8Array(gl.drawingBufferWidth * gl.drawingBufferHeight * 4);
        gl.readPixels(0, 0, gl.drawingBufferWidth, gl.drawingBufferHeight, gl.RGBA, gl.UNSIGNED_BYTE, px);
        return px;
      };
      const compare = (a, b) => {
        let same = 0;
        let face = 0;
        for (let i = 0; i < a.length; i += 4) {
          const d = Math.max(Math.abs(a[i] - b[i]), Math.abs(a[i + 1] - b[i + 1]), Math.abs(a[i + 2] - b[i + 2]));
          if (d <= 24) same++;
          if (a[i] !== 40 || a[i + 1] !== 44 || a[i + 2] !== 52) face++;
        }
        return { same: same / (a.length / 4), facePixels: face };
      };
      p.clearFaps();
      await p.loadFace('demo');
      const demo = pixels();
      const t0 = performance.now();
      await p.load('../test-face.glb');
      const loadMs = performance.now() - t0;
      const glb = pixels();
      const vertexCount = p.vertexCount;
      p.setFaps({ 3: 700 });
      const jaw = pixels();
      p.clearFaps();
      const out = { kind: p.faceKind, loadMs, vertexCount, neutral: compare(glb, demo), jaw: compare(jaw, glb) };
      // The compact GLB draws as the plain one, neutral and with the jaw open.
      await p.load('../test-face-compact.glb');
      const compactGlb = pixels();
      p.setFaps({ 3: 700 });
      const compactJaw = pixels();
      p.clearFaps();
      out.compact = {
        kind: p.faceKind, vertexCount: p.vertexCount,
        neutral: compare(compactGlb, glb), jaw: compare(compactJaw, jaw), moved: compare(compactJaw, compactGlb),
      };
      await p.loadFace('demo');
      return out;
    });
  }

  // A sound attached through Web Audio drives the frame time: the time
  // advances while it plays, and stands still when its AudioContext is
  // suspended although animation frames go on; a mark is passed on the way.
  result.audio = await page.evaluate(async () => {
    const p = window.facekitPlayer;
    const rate = 16000;
    const n = rate * 3;
    const wav = new DataView(new ArrayBuffer(44 + n * 2));
    const str = (o, t) => [...t].forEach((c, i) => wav.setUint8(o + i, c.charCodeAt(0)));
    str(0, 'RIFF'); wav.setUint32(4, 36 + n * 2, true); str(8, 'WAVEfmt ');
    wav.setUint32(16, 16, true); wav.setUint16(20, 1, true); wav.setUint16(22, 1, true);
    wav.setUint32(24, rate, true); wav.setUint32(28, rate * 2, true); wav.setUint16(32, 2, true); wav.setUint16(34, 16, true);
    str(36, 'data'); wav.setUint32(40, n * 2, true);
    for (let i = 0; i < n; i++) wav.setInt16(44 + i * 2, Math.round(8000 * Math.sin((2 * Math.PI * 220 * i) / rate)), true);
    const marks = [];
    p.addEventListener('mark', (e) => marks.push(e.detail.name));
    p.clearFaps();
    p.loop = false;
    await p.attachAudio(wav.buffer);
    p.setMarks([{ time: 0.2, name: 'hello' }, { time: 5.9, name: 'late' }]);
    const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
    // Frames drawn: wait for a few (a loaded machine may draw one every few
    // hundred ms), at most 20 s.
    const framesDrawn = async (k) => {
      const f0 = p.stats.frames;
      for (let i = 0; i < 400 && p.stats.frames < f0 + k; i++) await sleep(50);
      return p.stats.frames - f0;
    };
    p.playDemo();
    await sleep(900);
    await framesDrawn(2);
    const clockOn = p.audioClock;
    const t1 = p.time;
    await p.audioContext.suspend();
    // While suspended the time must not move, however many frames are drawn.
    await framesDrawn(1);
    const t2 = p.time;
    const framesWhileSuspended = await framesDrawn(3);
    await sleep(300);
    const t3 = p.time;
    await p.audioContext.resume();
    // Resumed, the time moves on (at most 20 s of waiting for it).
    for (let i = 0; i < 400 && p.time <= t3; i++) await sleep(50);
    const t4 = p.time;
    p.pause();
    await p.attachAudio(null);
    return { state: p.audioContext.state, clockOn, t1, t2, t3, t4, framesWhileSuspended, marks };
  });

  // The frame the Rust test compares with facekit-render.
  await page.evaluate((t) => {
    const p = window.facekitPlayer;
    p.clearFaps();
    p.playDemo();
    p.pause();
    p.seek(t);
    p.renderNow();
  }, opt.frameTime ?? 2.6);
  // Drawn by the GPU path (the FAT mesh tables in the vertex shader; on
  // SwiftShader 'auto' would choose the CPU path), then by the CPU path
  // (the engine deforms, vertices uploaded).
  // The first switch to the GPU path fetches its module (gpu.js,
  // facekit-gpu.wasm): the CPU path draws until it is there, the promise
  // resolves once the GPU path draws.
  result.gpuPath = await page.evaluate(async () => {
    const p = window.facekitPlayer;
    const frames = p.stats.frames;
    const pending = p.setRenderer('gpu');
    const before = p.gpu;
    p.renderNow();
    const drewBefore = p.stats.frames > frames;
    await pending;
    p.renderNow();
    const modules = performance.getEntriesByType('resource').map((e) => e.name.split('/').pop())
      .filter((n) => n === 'gpu.js' || n === 'facekit-gpu.wasm');
    return { before, drewBefore, after: p.gpu, modules };
  });
  await canvas.screenshot({ path: join(outDir, 'frame.png') });
  result.cpuPath = await page.evaluate(() => {
    const p = window.facekitPlayer;
    p.setRenderer('cpu');
    p.renderNow();
    return !p.gpu;
  });
  await canvas.screenshot({ path: join(outDir, 'frame-cpu.png') });
  result.softwareGl = await page.evaluate(() => { const p = window.facekitPlayer; p.setRenderer('auto'); p.renderNow(); return p.softwareGl; });
  // Multisampling: 'auto' leaves it off on SwiftShader (it made a frame
  // two to three times as slow), true asks for it; the drawing buffer is kept
  // only when asked. Players made on canvases of their own, then dropped.
  result.contexts = await page.evaluate(() => {
    const Player = window.facekitPlayer.constructor;
    const x = window.facekitPlayer.x;
    const made = (options) => {
      const q = new Player(document.createElement('canvas'), x, options);
      const a = q.gl.getContextAttributes();
      q.destroy();
      return { chosen: q.antialias, antialias: a.antialias, preserveDrawingBuffer: a.preserveDrawingBuffer };
    };
    return {
      page: made({}),
      asked: made({ antialias: true, preserveDrawingBuffer: true }),
      off: made({ antialias: false }),
    };
  });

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
    // The device as CDP sets it (what DevTools' device mode does): a Pixel 7
    // sized screen with touch, then the CPU throttled 4x.
    await pcdp.send('Emulation.setDeviceMetricsOverride', { width: 412, height: 915, deviceScaleFactor: 2.625, mobile: true });
    await pcdp.send('Emulation.setTouchEmulationEnabled', { enabled: true, maxTouchPoints: 5 });
    await pcdp.send('Emulation.setCPUThrottlingRate', { rate: 4 });
    result.phone = { page: await measureFps(ppage), bareRafFps: await baseline(ppage) };
    await pcdp.send('Performance.enable');
    const pm = (await pcdp.send('Performance.getMetrics')).metrics;
    result.phone.metrics = Object.fromEntries(pm.filter((m) => /Heap|Nodes|Documents|Frames|Listeners/.test(m.name)).map((m) => [m.name, m.value]));
    result.phone.wasmMemoryBytes = await ppage.evaluate(() => window.facekitPlayer.x.memory.buffer.byteLength);
    result.phone.browserPssBytes = browserPss();
    if (opt.phoneShot) {
      await ppage.evaluate(() => { const p = window.facekitPlayer; p.pause(); p.seek(2.6); p.renderNow(); });
      await sleep(500);
      await ppage.screenshot({ path: opt.phoneShot });
    }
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
  // Back faces: a face of six quads (as a compact face) in a 3 x 2 grid,
  // read back pixel by pixel. A solid mesh's quad shows only when it winds
  // counter-clockwise towards the camera in its own coordinates, also
  // under a transform that mirrors it; a mesh that is not solid shows both.
  const cullPage = await openDemo(context, 'size=120&autoplay=0&loop=0');
  result.culling = await cullPage.evaluate(async () => {
    const p = window.facekitPlayer;
    const out = [];
    const u8 = (v) => out.push(v & 255);
    const u32 = (v) => { for (let i = 0; i < 4; i++) out.push((v >>> (8 * i)) & 255); };
    const f32 = (...vs) => { for (const v of vs) out.push(...new Uint8Array(new Float32Array([v]).buffer)); };
    const str = (t) => { const b = new TextEncoder().encode(t); u32(b.length); out.push(...b); };
    // name, centre as written, solid, wound clockwise, under the mirror.
    const quads = [
      ['front', [-2, 1], true, false, false], ['back', [0, 1], true, true, false],
      ['twoSidedBack', [2, 1], false, true, false], ['mirroredFront', [2, -1], true, false, true],
      ['mirroredBack', [0, -1], true, true, true], ['twoSidedFront', [2, -1], false, false, false],
    ];
    for (const c of 'FKF2') u8(c.charCodeAt(0));
    str('culling');
    u32(quads.length);
    for (const [name, [cx, cy], solid, cw, mirrored] of quads) {
      str(name);
      u32(4);
      for (const [dx, dy] of [[-0.4, -0.4], [0.4, -0.4], [0.4, 0.4], [-0.4, 0.4]]) f32(cx + dx, cy + dy, 0);
      u32(0);
      u32(2);
      for (const i of cw ? [0, 2, 1, 0, 3, 2] : [0, 1, 2, 0, 2, 3]) u32(i);
      f32(0.8, 0.8, 0.8, 0, 0, 0, 0, 0, 0, 0.2, 0.2, 0);
      out.push(...new Uint8Array(new Int32Array([mirrored ? 0 : -1]).buffer));
      u8(solid ? 1 : 0);
    }
    u32(1);
    str('mirror');
    u8(7);
    out.push(...new Uint8Array(new Int32Array([-1]).buffer));
    f32(0, 0, 0, 0, 0, 1, 0, -1, 1, 1, 0, 0, 0);
    u32(0);
    u8(0);
    u32(0);
    await p.loadFace(new Uint8Array(out));
    const gl = p.gl;
    const { eye, aspect } = p.camera();
    const f = 1 / Math.tan(p.fovY * 0.5);
    const w = p.canvas.width;
    const h = p.canvas.height;
    const seen = {};
    for (const path of ['cpu', 'gpu']) {
      await p.setRenderer(path);
      p.renderNow();
      const shown = { gpu: p.gpu };
      const px = new Uint8Array(4);
      for (const [name, [cx, cy], , , mirrored] of quads) {
        // Where the quad's centre is seen (the mirror turns x).
        const x = mirrored ? -cx : cx;
        const sx = Math.round(((x - eye[0]) * f / aspect / eye[2] + 1) * 0.5 * w);
        const sy = Math.round(((cy - eye[1]) * f / eye[2] + 1) * 0.5 * h);
        gl.readPixels(sx, sy, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
        shown[name] = [0, 1, 2].some((c) => Math.abs(px[c] - p.background[c]) > 8);
      }
      seen[path] = shown;
    }
    return { ...seen, kind: p.faceKind };
  });
  await cullPage.close();
  result.seen = await page.evaluate(() => ({ errors: window.seen.errors }));
  await context.close();
} catch (e) {
  result.failure = String(e && e.stack ? e.stack : e);
} finally {
  await browser.close();
}
process.stdout.write(JSON.stringify(result) + '\n');
