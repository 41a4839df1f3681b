// Catch-up after a reload in the middle of a trial, against the real server with the fear module:
// a scenario runs; once the store has its views, detections, pie and plan but the trial is still
// going (speaking / finishing the arm motion) the page is reloaded, and the reloaded page shows
// that trial's three views with their boxes, the pie, the planned joints (and, as the trial ends,
// its verdict) — compared with the trial's REST record — with the executed joints drawn on top
// of the plan. Screenshot: artifacts/screenshots/catchup-*.png.
import { api as rest, assert, launchBrowser, newPage, screenshot, sleep, startServer, waitIdle as waitIdleAs } from './support/harness.mjs';

const TOKEN = 'catchup-test-operator-token-0123456789abc';
const TRIAL_TIMEOUT = 180000;

const api = (server, path, opts = {}) => rest(server, path, { token: TOKEN, ...opts });

const waitIdle = (server) => waitIdleAs(server, { token: TOKEN });

// Polls the stored trial until it has the scores (so views, boxes, pie and plan are all stored)
// and returns the record — or null when it finished before we got there.
async function waitMidTrial(server, id) {
  const deadline = Date.now() + TRIAL_TIMEOUT;
  for (;;) {
    const r = await api(server, `/api/trials/${id}`);
    const t = r.status === 200 ? r.json : null;  // 404 until its first event is stored
    if (t && t.status !== 'running') return null;
    const types = new Set((t?.events ?? []).map((e) => e.type));
    const views = (t?.media ?? []).filter((m) => /^view\d\.jpg$/.test(m.name)).length;
    if (types.has('scores') && types.has('motion_planned') && views === 3) return t;
    if (Date.now() > deadline) throw new Error(`trial ${id} did not get to its scores`);
    await sleep(50);
  }
}

let server, browser, failed = false;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  if (!(await api(server, '/api/health')).json.controller) throw new Error('this server runs no fear module: catch-up cannot be tested');
  browser = await launchBrowser();
  const { page, errors } = await newPage(browser);
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 30000 });

  let id = null, mid = null;
  for (let attempt = 0; attempt < 3 && !mid; ++attempt) {
    await waitIdle(server);
    const run = await api(server, '/api/scenarios/dog_bark/run', { method: 'POST', body: {} });
    assert(run.status === 202, `run accepted (${run.status})`);
    id = run.json.trial_id;
    mid = await waitMidTrial(server, id);
    if (!mid) console.log(`# trial ${id} ended before the reload point; running another`);
  }
  assert(mid, 'caught a trial in the middle');

  // --- reload now, while the trial is still running ---
  await page.reload();
  await page.waitForSelector('#connection.ok', { timeout: 30000 });
  const runningAtReload = (await api(server, `/api/trials/${id}`)).json.status === 'running';
  await page.waitForFunction((trial) => {
    const root = document.getElementById('live-trial');
    const views = [...root.querySelectorAll('canvas.view[data-view]')];
    return root.dataset.trial === trial && views.length === 3 && views.every((c) => c.dataset.image === 'loaded' && c.dataset.boxes !== '') &&
      root.querySelector('.pie-caption').dataset.state === 'ready' && Number(root.querySelector('.trajectories').dataset.planned) > 0;
  }, id, { timeout: 30000 });
  const shown = await page.$eval('#live-trial', (root) => ({
    trial: root.dataset.trial,
    caughtUp: root.dataset.caughtUp,
    boxes: [...root.querySelectorAll('canvas.view[data-view]')].map((c) => Number(c.dataset.boxes)),
    pie: JSON.parse(root.querySelector('canvas.pie').dataset.labels || '[]'),
    planned: Number(root.querySelector('.trajectories').dataset.planned),
    header: root.querySelector('.trial-header').textContent,
  }));
  assert(shown.caughtUp === id, `the page caught up with ${id} from the store (${shown.caughtUp})`);
  const detections = mid.events.filter((e) => e.type === 'detections');
  for (const d of detections) assert(shown.boxes[d.data.view] === d.data.boxes.length, `view ${d.data.view}: ${shown.boxes[d.data.view]} boxes = ${d.data.boxes.length} stored`);
  const pie = mid.events.find((e) => e.type === 'scores').data.pie.map((p) => p.label);
  assert(JSON.stringify(shown.pie) === JSON.stringify(pie), `pie ${shown.pie} = stored ${pie}`);
  const planned = mid.events.find((e) => e.type === 'motion_planned').data.joints.times_s.length;
  assert(shown.planned === planned, `planned keys ${shown.planned} = ${planned}`);
  const seed = mid.info.seed;
  assert(shown.header.includes(`seed ${seed}`), `header names the seed ${seed}: ${shown.header}`);
  await screenshot(page, 'catchup-reloaded');
  console.log(`# reloaded ${runningAtReload ? 'while the trial was running' : 'just as it ended'}`);

  // --- the stream carries on: the same trial finishes on the reloaded page ---
  await page.waitForFunction((trial) => {
    const root = document.getElementById('live-trial');
    return root.dataset.trial === trial && root.dataset.done && root.querySelector('.verdict').dataset.verdict !== '';
  }, id, { timeout: TRIAL_TIMEOUT });
  const record = (await api(server, `/api/trials/${id}`)).json;
  assert(record.status === 'done', `trial finished (${record.status} ${record.abort_reason ?? ''})`);
  const verdict = await page.$eval('#live-trial .verdict', (v) => v.dataset.verdict);
  assert(verdict === record.verdict, `verdict shown ${verdict} = ${record.verdict}`);
  // executed joints: some were drawn, and on top of the plan
  const plots = await page.$$eval('#live-trial .trajectories canvas[data-joint]', (cs) => cs.map((c) => c.dataset.top));
  assert(plots.length === 10 && plots.every((t) => t === 'executed'), `executed drawn on top in every joint plot (${plots})`);
  const executed = Number(await page.$eval('#live-trial .trajectories', (t) => t.dataset.executed));
  assert(executed > 0, `executed joint samples shown (${executed})`);
  await screenshot(page, 'catchup-done');

  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);
  console.log('ok - catchup');
} catch (err) {
  failed = true;
  console.error(`not ok - catchup: ${err.stack ?? err}`);
  if (server) console.error(`server log (tail):\n${server.log().slice(-4000)}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
  if (failed) process.exitCode = 1;
}
