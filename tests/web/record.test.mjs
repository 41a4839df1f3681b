// The Record page end to end in headless Chromium (SwiftShader WebGL2, no GPU): videos made here
// with ffmpeg from Debian's darknet photos are uploaded through the file input, stepped frame by
// frame through MediaPipe Pose (lite model, 5 fps, about a second), reviewed and stored; the
// stored demonstration must have human arm proportions, and a video without a person must give a
// clear message and store nothing. A browser without WebGL2 must say so instead of failing.
import { execFileSync } from 'node:child_process';
import { cpSync, existsSync, mkdtempSync, readdirSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { assert, chromiumArgs, launchBrowser, newPage, screenshot, sourceDir, startServer } from './support/harness.mjs';

const TOKEN = 'record-test-operator-token-0123456789';
const PERSON = '/usr/share/darknet/data/person.jpg';  // Debian's darknet package
const NOBODY = '/usr/share/darknet/data/eagle.jpg';

function makeVideos(dir) {
  const common = ['-loglevel', 'error', '-y', '-loop', '1', '-framerate', '5'];
  const person = join(dir, 'person.webm');
  // The photo's person (seen from behind, dog and horse beside her), panned slowly: 1.2 s at 5 fps.
  execFileSync('ffmpeg', [...common, '-i', PERSON, '-t', '2', '-vf',
    "crop=240:330:x='110+20*t':y=60,scale=360:496,format=yuv420p", '-c:v', 'libvpx', '-b:v', '1M', person]);
  const nobody = join(dir, 'eagle.webm');
  execFileSync('ffmpeg', [...common, '-i', NOBODY, '-t', '0.6', '-vf', 'scale=480:-2,format=yuv420p',
    '-c:v', 'libvpx', '-b:v', '1M', nobody]);
  return { person, nobody };
}

async function api(server, path, { method = 'GET', body } = {}) {
  const res = await fetch(server.url + path, { method, headers: { Authorization: `Bearer ${TOKEN}`,
    ...(body ? { 'Content-Type': 'application/json' } : {}) }, body: body ? JSON.stringify(body) : undefined });
  return { status: res.status, json: await res.json() };
}

async function extract(page, file, until) {
  const t0 = Date.now();
  await page.setInputFiles('#video-file', file);
  await page.waitForFunction((re) => new RegExp(re).test(document.getElementById('extract-state').textContent),
    until, { timeout: 150000 });
  const text = await page.textContent('#extract-state');
  console.log(`# ${file.split('/').pop()}: ${((Date.now() - t0) / 1000).toFixed(1)} s: ${text}`);
  return text;
}

const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];

let server, browser, failed = false;
try {
  if (!existsSync(PERSON) || !existsSync(NOBODY)) throw new Error(`${PERSON} / ${NOBODY} missing: install Debian's darknet package`);
  const scratch = mkdtempSync(join(tmpdir(), 'startle-record-'));
  const videos = makeVideos(scratch);
  // Retraining swaps networks in motion.models_dir: a copy, never the repository's models/motion.
  const models = join(scratch, 'models');
  cpSync(join(sourceDir, 'models', 'motion'), models, { recursive: true, filter: (f) => !/\.(md|cpp|hpp)$/.test(f) });
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`, '--set', `motion.models_dir=${models}`] });
  browser = await launchBrowser();
  const { page, errors } = await newPage(browser, { width: 1200, height: 900 });
  await page.goto(`${server.url}/record.html#token=${TOKEN}`);
  await page.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
  assert(await page.isHidden('#webgl-error'), 'WebGL2 is there (SwiftShader): no WebGL2 message');
  assert((await page.textContent('#token-state')) === 'operator', 'signed in from #token=');
  await page.selectOption('#model', '0');  // lite: the first MediaPipe frame takes 8–20 s headless
  await page.fill('#fps', '5');
  await page.fill('#subject', 'photo01');
  await page.selectOption('#fear-class', 'cover_head');

  // --- no person: a clear message, no review, nothing stored ---
  const none = await extract(page, videos.nobody, 'No person|failed|review below');
  assert(/^No person found/.test(none), `no-person message (${none})`);
  assert(await page.isHidden('#review-panel'), 'no review without a person');
  await screenshot(page, 'record-no-person');
  assert((await api(server, '/api/motion/demonstrations')).json.count === 0, 'nothing stored for the eagle');

  // --- the person: extracted, reviewed, stored ---
  const found = await extract(page, videos.person, 'No person|failed|review below');
  assert(/review below/.test(found), `person found (${found})`);
  const total = Number(found.match(/^(\d+) frames at 5 fps/)?.[1]);
  assert(total === 10 || total === 11, `2 s stepped at 5 fps (${found})`);
  assert(await page.$eval('#extract-progress', (p) => p.value) === 1, 'progress complete');
  // She is seen from behind with her left arm in front of her body: MediaPipe reports it with low
  // visibility, so at the default mask (0.5) it is never seen and the page will not send it.
  const masked = await page.textContent('#measures');
  await screenshot(page, 'record-review-masked');
  if (/never seen/.test(masked)) {
    assert(await page.isDisabled('#accept'), `accept disabled while a joint is never seen (${masked})`);
    await page.fill('#min-visibility', '0');  // the reviewer keeps MediaPipe's estimates of occluded joints
    await page.dispatchEvent('#min-visibility', 'input');
  }
  assert(!/never seen/.test(await page.textContent('#measures')), 'every joint kept');
  await page.$eval('#trim-start', (el) => { el.value = '1'; el.dispatchEvent(new Event('input')); });
  assert(await page.isEnabled('#accept'), 'accept enabled');
  await page.click('#accept');
  await page.waitForFunction(() => /stored|Not stored/.test(document.getElementById('store-state').textContent), null, { timeout: 30000 });
  const storedText = await page.textContent('#store-state');
  assert(/^stored /.test(storedText), `stored (${storedText})`);
  await page.waitForFunction(() => document.querySelectorAll('#demos tbody tr td').length > 1);
  await screenshot(page, 'record-stored');
  // On a phone (390 px wide) with the review and the stored list shown: nothing wider than the screen.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  const phone = await page.evaluate(() => ({ scroll: document.documentElement.scrollWidth, width: window.innerWidth,
    wide: [...document.querySelectorAll('body *')].filter((e) => e.getBoundingClientRect().right > window.innerWidth + 1)
      .map((e) => e.id || e.tagName.toLowerCase()).slice(0, 8) }));
  assert(phone.scroll <= phone.width, `no horizontal scrolling on a phone (${phone.scroll} > ${phone.width}: ${phone.wide})`);
  await screenshot(page, 'record-phone');
  await page.setViewportSize({ width: 1200, height: 900 });

  const list = (await api(server, '/api/motion/demonstrations')).json;
  assert(list.count === 1, `one demonstration stored (${list.count})`);
  const d = (await api(server, `/api/motion/demonstrations/${list.demonstrations[0].id}`)).json;
  assert(d.fear_class === 'cover_head' && d.subject === 'photo01' && d.fps === 5, `labels ${d.fear_class} ${d.subject} ${d.fps}`);
  assert(d.frames.length === total - 1, `the first frame trimmed off (${d.frames.length} of ${total})`);
  assert(existsSync(join(server.dataDir, 'motion', 'demonstrations', `${d.id}.json`)), 'clip file in the motion dataset');
  // Rows: landmarks 11, 13, 15, 12, 14, 16 (xyz each).
  const P = (row, k) => row.slice(3 * k, 3 * k + 3);
  const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  const m = (a, b) => median(d.frames.map((r) => dist(P(r, a), P(r, b))));
  const shoulders = m(0, 3);
  const segments = { 'L upper arm': m(0, 1), 'L forearm': m(1, 2), 'R upper arm': m(3, 4), 'R forearm': m(4, 5) };
  console.log(`# stored ${d.id}: shoulder width ${shoulders.toFixed(3)} m, ` +
    Object.entries(segments).map(([k, v]) => `${k} ${v.toFixed(3)} m`).join(', '));
  assert(shoulders >= 0.2 && shoulders <= 0.5, `shoulder width ${shoulders}`);
  for (const [k, v] of Object.entries(segments)) assert(v >= 0.15 && v <= 0.45, `${k} ${v}`);
  for (const r of d.frames) assert(r.length === 18 && r.every(Number.isFinite), 'finite rows of 18');

  // --- retrain from the page: a 1-epoch run on the synthetic set + the recording, which the
  // eval gate then judges; either way the page reports the outcome and the old file is safe ---
  await page.selectOption('#retrain-class', 'cover_head');
  await page.fill('#retrain-epochs', '1');
  await page.fill('#retrain-seconds', '30');
  await page.click('#retrain');
  await page.waitForFunction(() => /Passed|Eval failed|Failed|not started/.test(document.getElementById('retrain-state').textContent),
    null, { timeout: 150000 });
  const outcome = await page.textContent('#retrain-state');
  console.log(`# retrain from the page: ${outcome}`);
  assert(/^(Passed eval and swapped in|Eval failed)/.test(outcome), `retrain outcome shown (${outcome})`);
  assert(await page.$eval('#retrain-progress', (p) => p.value) === 1, 'retrain progress complete');
  const jobs = (await api(server, '/api/motion/retrain')).json.jobs;
  assert(jobs.length === 1 && jobs[0].data.recorded === 1 && jobs[0].data.synthetic === 40, `job data ${JSON.stringify(jobs[0]?.data)}`);
  const kept = readdirSync(models).filter((f) => f.endsWith('.motion-prev'));
  assert(jobs[0].status === 'swapped' ? kept.length === 1 : kept.length === 0, `old network kept only on a swap (${kept})`);
  await screenshot(page, 'record-retrain');
  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);

  // --- no WebGL2: a clear message instead of MediaPipe's cryptic loadGraph error ---
  const require = createRequire(join(sourceDir, 'web/package.json'));
  const { chromium } = require('playwright-core');
  const plain = await chromium.launch({ executablePath: '/usr/bin/chromium', args: [...chromiumArgs, '--disable-webgl', '--disable-webgl2'] });
  try {
    const p2 = await plain.newPage();
    await p2.goto(`${server.url}/record.html`);
    await p2.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
    const msg = await p2.textContent('#webgl-error');
    assert(await p2.isVisible('#webgl-error') && /WebGL2/.test(msg), `WebGL2 message (${msg})`);
    assert(await p2.isDisabled('#video-file'), 'file input disabled without WebGL2');
    await screenshot(p2, 'record-no-webgl2');
  } finally {
    await plain.close();
  }
  console.log('ok - record');
} catch (err) {
  failed = true;
  console.error(`not ok - record: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
process.exitCode = failed ? 1 : 0;
