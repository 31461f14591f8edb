// `facekit serve` for the browser scripts (serve.mjs, stream.mjs, live.mjs):
// started on a free loopback port (port 0: the server picks one and prints
// its URL), and stopped, SIGKILL if SIGTERM has not ended it in 20 s.
import { spawn } from 'node:child_process';

/**
 * Starts `BIN serve ARGS...` and waits up to `readyMs` for its URL.
 * Returns { base, stderr(), stop() }; stop() resolves to the exit
 * ({ code, signal }) or 'timeout'.
 */
export async function startServe(bin, args, readyMs) {
  const server = spawn(bin, ['serve', ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '';
  let err = '';
  server.stderr.on('data', (d) => { err += d; });
  const exited = new Promise((resolve) => server.on('exit', (code, signal) => resolve({ code, signal })));
  const base = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`facekit serve printed no URL: ${out} ${err}`)), readyMs);
    server.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) { clearTimeout(timer); resolve(`http://127.0.0.1:${m[1]}`); }
    });
    server.on('exit', () => reject(new Error(`facekit serve exited: ${err}`)));
  });
  const stop = async () => {
    server.kill('SIGTERM');
    const timeout = new Promise((r) => setTimeout(() => r('timeout'), 20000));
    const exit = await Promise.race([exited, timeout]);
    if (exit === 'timeout') server.kill('SIGKILL');
    return exit;
  };
  return { base, stderr: () => err, stop };
}
