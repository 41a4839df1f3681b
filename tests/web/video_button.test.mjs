// The "make video" button, in Chromium: on a stored trial's page the operator chooses the
// stimulus style, follows the worker's progress and plays the result (at the configured
// video.stimulus size — 640x360 here to keep the test short; the 1280x720 default is checked by
// tests/video/stimulus_test.cpp — and as long as the trial); in the dashboard's history the same
// trial's row makes its analysis video and links it.
import { assert, launchBrowser, newPage, poll, screenshot, startServer } from './support/harness.mjs';

const TOKEN = 'video-button-operator-token-0123456789';
const auth = { Authorization: `Bearer ${TOKEN}` };

async function call(server, path, { method = 'GET', body } = {}) {
  const res = await fetch(server.url + path, {
    method, headers: { ...auth, ...(body !== undefined ? { 'Content-Type': 'application/json' } : {}) },
    body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: res.status, json, text };
}

let server, browser;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`,
    '--set', 'video.stimulus.width=640', '--set', 'video.stimulus.height=360'] });
  browser = await launchBrowser();
  const run = await call(server, '/api/scenarios/dog_bark/run', { method: 'POST', body: { seed: 3 } });
  assert(run.status === 202, `scenario run answered ${run.status}: ${run.text}`);
  const id = run.json.trial_id;
  const trial = await poll(`trial ${id} done`, async () => {
    const t = (await call(server, `/api/trials/${id}`)).json;
    return t && t.status === 'done' ? t : null;
  }, 120000);
  const trialSeconds = trial.timings_ms.total_ms / 1000;

  // Bad style names are refused before anything is queued.
  const bad = await call(server, `/api/trials/${id}/video`, { method: 'POST', body: { style: 'cartoon' } });
  assert(bad.status === 400 && bad.json.error.includes('stimulus'), `unknown style refused (${bad.status} ${bad.text})`);

  // --- the trial page: stimulus style, progress, playback ---
  const { page, errors } = await newPage(browser, { width: 1280, height: 1400 });
  await page.goto(`${server.url}/#token=${TOKEN}`);  // signs this tab in
  await page.waitForSelector('#history tbody tr');
  await page.goto(`${server.url}/trial.html?id=${encodeURIComponent(id)}`);
  await page.waitForSelector('#video-panel:not([hidden]) .video-maker[data-state="none"]');
  await page.selectOption('#video-panel .video-style', 'stimulus');
  await page.click('#video-panel .make-video');
  await page.waitForFunction(() => document.querySelector('#video-panel .video-maker').dataset.state === 'done', null, { timeout: 300000 });
  assert(await page.$eval('#video-panel .video-maker', (m) => m.dataset.sawProgress === 'yes'), 'the page showed the encoding progress');
  const played = await page.evaluate(async () => {
    const v = document.querySelector('#video-panel video.video-player');
    if (v.readyState < 1) await new Promise((ok, bad) => { v.onloadedmetadata = ok; v.onerror = () => bad(new Error('video error')); });
    return { width: v.videoWidth, height: v.videoHeight, duration: v.duration, link: document.querySelector('#video-panel .video-link').textContent };
  });
  assert(played.width === 640 && played.height === 360, `stimulus video ${played.width}x${played.height} (video.stimulus 640x360)`);
  assert(Math.abs(played.duration - trialSeconds) < 0.15, `stimulus video ${played.duration} s for a ${trialSeconds} s trial`);
  assert(played.link.startsWith('stimulus.'), `linked as ${played.link}`);
  await page.evaluate(() => { document.querySelector('#video-panel video.video-player').currentTime = 1.0; });
  await page.waitForTimeout(300);
  await screenshot(page, 'trial-page-stimulus-video');

  // --- history: the row's own button, analysis style ---
  await page.goto(`${server.url}/`);
  const row = `#history tbody tr[data-trial="${id}"]`;
  await page.waitForSelector(`${row} .video-maker`);
  await page.selectOption(`${row} .video-style`, 'analysis');
  await page.click(`${row} .make-video`);
  await page.waitForFunction((sel) => document.querySelector(`${sel} .video-maker`).dataset.state === 'done', row, { timeout: 300000 });
  const href = await page.getAttribute(`${row} .video-link`, 'href');
  assert(href === `/api/trials/${id}/media/video.webm`, `history links the analysis video (${href})`);
  const status = (await call(server, `/api/trials/${id}/video?style=stimulus`)).json;
  assert(status.status === 'done' && status.style === 'stimulus', `both styles kept (${JSON.stringify(status)})`);
  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);
  console.log('ok - make video: stimulus from the trial page with progress, analysis from history');
} catch (err) {
  console.error(`not ok - video button: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
  process.exitCode = 1;
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
