// Shared pieces of the browser tests: start the real startle binary on a free port with a
// scratch data directory, launch Debian's Chromium headless through playwright-core, collect
// console errors, save screenshots under artifacts/screenshots/.
import { spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

export const sourceDir = process.env.STARTLE_SOURCE_DIR ?? new URL('../../..', import.meta.url).pathname;
export const binary = process.env.STARTLE_BINARY ?? join(sourceDir, 'build/server/startle');
const require = createRequire(join(sourceDir, 'web/package.json'));
const { chromium } = require('playwright-core');

export const chromiumArgs = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

export async function freePort() {
  return new Promise((resolve, reject) => {
    const srv = createServer();
    srv.listen(0, '127.0.0.1', () => { const { port } = srv.address(); srv.close(() => resolve(port)); });
    srv.on('error', reject);
  });
}

// Starts `startle serve` and resolves once /api/health answers. extraArgs go to `serve`.
export async function startServer({ extraArgs = [], dataDir, port } = {}) {
  port ??= await freePort();
  dataDir ??= mkdtempSync(join(tmpdir(), 'startle-web-'));
  const args = ['serve', '--port', String(port), '--set', `server.data_dir=${dataDir}`,
    '--set', `server.web_root=${join(sourceDir, 'web/dist')}`, ...extraArgs];
  const proc = spawn(binary, args, { stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env } });
  let log = '';
  proc.stdout.on('data', (d) => { log += d; });
  proc.stderr.on('data', (d) => { log += d; });
  const url = `http://127.0.0.1:${port}`;
  const deadline = Date.now() + 60000;
  for (;;) {
    if (proc.exitCode !== null) throw new Error(`startle exited (${proc.exitCode}):\n${log}`);
    try { if ((await fetch(`${url}/api/health`)).ok) break; } catch { /* not up yet */ }
    if (Date.now() > deadline) { proc.kill('SIGKILL'); throw new Error(`startle did not come up:\n${log}`); }
    await new Promise((r) => setTimeout(r, 100));
  }
  return { url, port, dataDir, proc, log: () => log,
    async stop(signal = 'SIGTERM') {
      if (proc.exitCode !== null) return;
      const done = new Promise((r) => proc.once('exit', r));
      proc.kill(signal);
      await done;
    } };
}

// `args`: more Chromium switches (e.g. fakeMediaArgs).
export async function launchBrowser({ args = [] } = {}) {
  return chromium.launch({ executablePath: '/usr/bin/chromium', args: [...chromiumArgs, ...args],
    headless: true });
}

// Chromium's fake webcam and microphone (a moving test pattern and a beep), allowed without asking.
export const fakeMediaArgs = ['--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream'];

// A page that records console errors and page errors into `errors`.
export async function newPage(browser, viewport = { width: 1280, height: 800 }) {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  return { page, errors };
}

export async function screenshot(page, name) {
  const dir = join(sourceDir, 'artifacts', 'screenshots');
  mkdirSync(dir, { recursive: true });
  const file = join(dir, `${name}.png`);
  await page.screenshot({ path: file, fullPage: true });
  return file;
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Calls `fn` every 250 ms until it returns something truthy (returned), or throws after timeoutMs.
export async function poll(what, fn, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > deadline) throw new Error(`timed out waiting for ${what}`);
    await sleep(250);
  }
}

// One JSON REST call to a test server (with the operator token when given): {status, json},
// json null when the body is not JSON.
export async function api(server, path, { method = 'GET', body, token } = {}) {
  const headers = token ? { Authorization: `Bearer ${token}` } : {};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await fetch(server.url + path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  return { status: res.status, json: await res.json().catch(() => null) };
}

// Waits until the server's controller runs no trial.
export async function waitIdle(server, { token, timeoutMs = 60000 } = {}) {
  const deadline = Date.now() + timeoutMs;
  while ((await api(server, '/api/state', { token })).json?.controller?.trial) {
    if (Date.now() > deadline) throw new Error('controller stayed busy');
    await sleep(100);
  }
}

// Waits until the stored trial `id` has finished (done or aborted) and returns it.
export async function waitTrialDone(server, id, { token, timeoutMs = 180000 } = {}) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const r = await api(server, `/api/trials/${id}`, { token });
    if (r.status === 200 && r.json.status !== 'running') return r.json;
    if (Date.now() > deadline) throw new Error(`trial ${id} did not finish`);
    await sleep(200);
  }
}

export function assert(cond, message) {
  if (!cond) throw new Error(`assertion failed: ${message}`);
}

// Runs `body` with a server and a browser, always cleaning up; exits non-zero on failure.
export async function runBrowserTest(name, body) {
  let server, browser;
  try {
    server = await startServer();
    browser = await launchBrowser();
    await body({ server, browser });
    console.log(`ok - ${name}`);
  } catch (err) {
    console.error(`not ok - ${name}: ${err.stack ?? err}`);
    if (server) console.error(`server log:\n${server.log()}`);
    process.exitCode = 1;
  } finally {
    if (browser) await browser.close();
    if (server) await server.stop();
  }
}

export { writeFileSync };
