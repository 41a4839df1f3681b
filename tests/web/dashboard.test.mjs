// The experimenter's dashboard in Chromium against the real server with the fear module on
// SimRobot: read-only without the token (controls disabled, forced requests get 401), then with
// the token every default scenario runs from the scenario library in ONE page session (one
// server start keeps the test short under ASan) and the page's pie chart, boxes on all three
// views, trajectory plot, class bars, timings and verdict are checked against the trial's REST
// record; the history filters and the stored-trial page replay it; the tablet layout renders;
// then the server restarts (same data dir and port) and the page reconnects and shows the next
// trial. No console errors (except the browser's own connection-refused lines while the server
// is down). Screenshots go to artifacts/screenshots/dashboard-*.png.
import { assert, launchBrowser, newPage, screenshot, startServer } from './support/harness.mjs';

const TOKEN = 'dashboard-test-operator-token-0123456789';
const TRIAL_TIMEOUT = 180000;  // a trial under ASan on a loaded machine

async function api(server, path, { method = 'GET', body, token } = {}) {
  const headers = token ? { Authorization: `Bearer ${token}` } : {};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await fetch(server.url + path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: res.status, json };
}

const round3 = (ms) => (ms / 1000).toFixed(3);

// The fear module accepts the next run once its previous trial has fully ended.
async function waitIdle(server) {
  const deadline = Date.now() + 30000;
  for (;;) {
    const s = (await api(server, '/api/state')).json;
    if (s.controller && !s.controller.trial) return;
    if (Date.now() > deadline) throw new Error(`controller still busy: ${JSON.stringify(s.controller)}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

// Waits until the live view shows a finished trial other than `previous`; returns its id.
async function waitForTrial(page, previous) {
  await page.waitForFunction((prev) => {
    const root = document.getElementById('live-trial');
    return root.dataset.trial && root.dataset.trial !== prev && root.dataset.done;
  }, previous, { timeout: TRIAL_TIMEOUT });
  return page.$eval('#live-trial', (r) => r.dataset.trial);
}

// Everything the trial panels show, read from the page.
async function readTrialPanels(page, rootSelector) {
  return page.$eval(rootSelector, (root) => ({
    trial: root.dataset.trial,
    done: root.dataset.done,
    verdict: root.querySelector('.verdict').dataset.verdict,
    sentence: root.querySelector('.sentence').textContent,
    pieLabels: JSON.parse(root.querySelector('canvas.pie').dataset.labels || '[]'),
    pieWinner: root.querySelector('canvas.pie').dataset.winner,
    views: [...root.querySelectorAll('canvas.view[data-view]')].map((c) => ({ image: c.dataset.image, boxes: c.dataset.boxes })),
    planned: Number(root.querySelector('.trajectories').dataset.planned),
    jointPlots: root.querySelectorAll('.trajectories canvas[data-joint]').length,
    topClass: root.querySelector('.class-bars .bar-row')?.dataset.name ?? '',
    timings: Object.fromEntries([...root.querySelectorAll('.timings tbody tr')].map((tr) => [tr.dataset.label, tr.children[1].textContent])),
    polar: root.querySelector('.polar-text').textContent,
  }));
}

// Waits until the panels of a finished trial are complete (images decode asynchronously).
async function waitForPanels(page, rootSelector) {
  await page.waitForFunction((sel) => {
    const root = document.querySelector(sel);
    const views = [...root.querySelectorAll('canvas.view[data-view]')];
    return root.dataset.done && views.length === 3 && views.every((c) => c.dataset.image === 'loaded' && c.dataset.boxes !== '') &&
      root.querySelector('.pie-caption').dataset.state === 'ready' &&
      Number(root.querySelector('.trajectories').dataset.planned) > 0 &&
      root.querySelector('.verdict').dataset.verdict !== '' &&
      root.querySelector('.timings tbody').dataset.state === 'ready';
  }, rootSelector, { timeout: 30000 });
}

// The page's panels against the trial's REST record.
function checkAgainstRecord(shown, record, where) {
  const stage = record.stages;
  assert(shown.trial === record.id, `${where}: trial id ${shown.trial} = ${record.id}`);
  assert(record.status === 'done', `${where}: trial ${record.id} finished (status ${record.status}, ${record.abort_reason ?? ''})`);
  assert(shown.verdict === record.verdict, `${where}: verdict shown "${shown.verdict}" = record "${record.verdict}"`);
  if (record.sentence) assert(shown.sentence.includes(record.sentence), `${where}: sentence "${shown.sentence}" shows "${record.sentence}"`);
  const pie = record.scores.pie.map((s) => s.label);
  assert(JSON.stringify(shown.pieLabels) === JSON.stringify(pie), `${where}: pie slices ${shown.pieLabels} = ${pie}`);
  const v = stage.verdict;
  const winner = v.in_view ? `${v.instance} / ${v.sound}` : '';
  assert(shown.pieWinner === winner, `${where}: highlighted slice "${shown.pieWinner}" = verdict's pair "${winner}"`);
  const detections = record.events.filter((e) => e.type === 'detections');
  assert(detections.length === 3, `${where}: three detections events in the record`);
  for (const d of detections) {
    const view = shown.views[d.data.view];
    assert(view.image === 'loaded', `${where}: view ${d.data.view} has its image`);
    assert(Number(view.boxes) === d.data.boxes.length, `${where}: view ${d.data.view} draws ${view.boxes} boxes = ${d.data.boxes.length} stored`);
  }
  // Each view draws exactly its stored boxes (above). A trial whose views hold no object at all
  // (its sound localised away from every object) draws none; that is reported, and the scenario
  // runs together must have drawn some (checked after them).
  const drawn = shown.views.reduce((a, x) => a + Number(x.boxes), 0);
  if (drawn === 0) console.log(`# ${where}: no boxes in any view (sound at ${stage.loud_sound.azimuth_deg.toFixed(1)}°)`);
  boxesDrawn += drawn;
  assert(shown.jointPlots === 10, `${where}: ten arm-joint plots`);
  assert(shown.planned === stage.motion_planned.joints.times_s.length,
    `${where}: planned keys ${shown.planned} = ${stage.motion_planned.joints.times_s.length}`);
  if (stage.sound_classes) assert(shown.topClass === stage.sound_classes.classes[0].name, `${where}: top class bar ${shown.topClass}`);
  assert(shown.timings.Total === round3(record.timings_ms.total_ms), `${where}: total ${shown.timings.Total} s = ${record.timings_ms.total_ms} ms`);
  assert(shown.timings['Sound classification'] === round3(record.timings_ms.classification_ms), `${where}: classification time`);
  // A re-aimed turn (sound_direction) shows the corrected direction and names the first one.
  const estimated = stage.sound_direction
    ? `estimated ${stage.sound_direction.azimuth_deg.toFixed(1)}° (first ${stage.loud_sound.azimuth_deg.toFixed(1)}°, re-aimed)`
    : `estimated ${stage.loud_sound.azimuth_deg.toFixed(1)}°`;
  assert(shown.polar.includes(estimated), `${where}: azimuth ${shown.polar} (expected "${estimated}")`);
  if (Number.isFinite(stage.loud_sound.true_azimuth_deg))
    assert(shown.polar.includes(`true ${stage.loud_sound.true_azimuth_deg.toFixed(1)}°`), `${where}: ground-truth azimuth shown`);
}

let server, browser, failed = false;
let boxesDrawn = 0;  // over every trial checked against its record
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  const health = (await api(server, '/api/health')).json;
  // Until `startle serve` wires the fear module in, the run/trigger/control routes answer 503 and
  // no trial can run: then only the read-only, token, layout and reconnect parts run, and the
  // test says so loudly.
  const withTrials = health.controller === true;
  if (!withTrials) console.log('# SKIP trial part: this server runs no fear module (GET /api/health controller=false); ' +
    'scenario runs, record checks and the next trial after the restart are NOT tested');
  browser = await launchBrowser();
  const { page, errors } = await newPage(browser);
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 30000 });
  await page.waitForSelector('.run-scenario');

  // --- read-only: every control disabled, a forced request is refused ---
  const enabled = await page.$$eval('.op', (els) => els.filter((e) => !e.disabled).map((e) => e.id || e.className));
  assert(enabled.length === 0, `controls disabled without the token (enabled: ${enabled})`);
  const forced = await page.evaluate(async () => Promise.all([
    fetch('/api/control/arm', { method: 'POST' }).then((r) => r.status),
    fetch('/api/scenarios/dog_bark/run', { method: 'POST' }).then((r) => r.status),
    fetch('/api/control/estop', { method: 'POST', headers: { Authorization: 'Bearer wrong-token' } }).then((r) => r.status),
  ]));
  assert(forced.every((s) => s === 401), `forced control requests get 401 (${forced})`);
  await screenshot(page, 'dashboard-readonly');

  // --- the token, asked once, kept in the tab ---
  await page.fill('#token-input', 'not-the-token');
  await page.click('#token-form button[type=submit]');
  await page.waitForFunction(() => document.querySelector('#messages').textContent.includes('refused'));
  assert(await page.$eval('#arm', (b) => b.disabled), 'a wrong token leaves the controls disabled');
  // The browser logs each refused request above ("… status of 401"); those were the point.
  const refused = errors.filter((e) => /status of 401/.test(e));
  assert(refused.length >= 4, `the browser saw the refused requests (${refused.length})`);
  errors.splice(0, errors.length, ...errors.filter((e) => !/status of 401/.test(e)));
  await page.fill('#token-input', TOKEN);
  await page.click('#token-form button[type=submit]');
  await page.waitForSelector('#token-state.signed-in');
  assert(!(await page.$eval('#arm', (b) => b.disabled)), 'controls enabled with the token');
  assert(await page.evaluate(() => sessionStorage.getItem('startle.operator_token')) !== null, 'token kept in sessionStorage');

  const session = await api(server, '/api/sessions', { method: 'POST', token: TOKEN, body: { participant: 'P-dashboard-test' } });
  assert(session.status === 201, `session created (${session.status})`);
  const sessionId = session.json.id;

  // --- every default scenario, one after the other, in this page session ---
  let previous = '';
  if (withTrials) previous = await runScenarios(page, server, sessionId);
  else {
    const { page: tablet, errors: tabletErrors } = await newPage(browser, { width: 820, height: 1180 });
    await tablet.goto(server.url + '/');
    await tablet.waitForSelector('#connection.ok', { timeout: 30000 });
    const overflow = await tablet.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert(overflow <= 0, `no horizontal scrolling at tablet width (${overflow} px too wide)`);
    await screenshot(tablet, 'dashboard-tablet');
    assert(tabletErrors.length === 0, `no console errors at tablet width: ${tabletErrors.join('; ')}`);
    await tablet.close();
  }
  assert(errors.length === 0, `no console errors before the restart: ${errors.join('; ')}`);

  // --- reconnect: the server restarts on the same port and data dir ---
  const { port, dataDir } = server;
  await server.stop();
  await page.waitForSelector('#connection.down', { timeout: 15000 });
  server = await startServer({ port, dataDir, extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  await page.waitForFunction(() => {
    const b = document.getElementById('connection');
    return b.classList.contains('ok') && Number(b.dataset.connections) >= 2;
  }, null, { timeout: 30000 });
  if (withTrials) {
    await waitIdle(server);
    const scenario = (await api(server, '/api/scenarios')).json.scenarios[0].name;
    const run = await api(server, `/api/scenarios/${scenario}/run`, { method: 'POST', token: TOKEN, body: { seed: 7 } });
    assert(run.status === 202, `run after the restart accepted (${run.status})`);
    const afterId = await waitForTrial(page, previous);
    assert(afterId === run.json.trial_id, `the page shows the next trial ${run.json.trial_id} (${afterId})`);
    await waitForPanels(page, '#live-trial');
    checkAgainstRecord(await readTrialPanels(page, '#live-trial'), (await api(server, `/api/trials/${afterId}`)).json, 'after restart');
  }
  await screenshot(page, 'dashboard-after-restart');
  // While the server was down the browser itself reports the refused connection attempts.
  const real = errors.filter((e) => !/ERR_CONNECTION_REFUSED|WebSocket connection to .* failed/.test(e));
  assert(real.length === 0, `no console errors: ${real.join('; ')}`);
  console.log('ok - dashboard');
} catch (err) {
  failed = true;
  console.error(`not ok - dashboard: ${err.stack ?? err}`);
  if (server) console.error(`server log (tail):\n${server.log().slice(-6000)}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
  if (failed) process.exitCode = 1;
}

// Runs every built-in scenario from the page and checks each trial, the history filters, the
// stored-trial page and the tablet layout; returns the last trial's id.
async function runScenarios(page, server, sessionId) {
  const scenarios = (await api(server, '/api/scenarios')).json.scenarios.filter((s) => s.source === 'builtin').map((s) => s.name);
  assert(scenarios.length >= 4, `default scenarios listed (${scenarios})`);
  let previous = '';
  const trials = {};
  for (const name of scenarios) {
    await waitIdle(server);
    const started = Date.now();
    await page.click(`button.run-scenario[data-scenario="${name}"]`);
    const id = await waitForTrial(page, previous);
    await waitForPanels(page, '#live-trial');
    const record = (await api(server, `/api/trials/${id}`)).json;
    assert(record.scenario === name, `trial ${id} is scenario ${name} (${record.scenario})`);
    checkAgainstRecord(await readTrialPanels(page, '#live-trial'), record, `live ${name}`);
    await screenshot(page, `dashboard-${name}`);
    console.log(`# ${name}: trial ${id} verdict "${record.verdict}" (expected "${record.info.expected_verdict}") in ${((Date.now() - started) / 1000).toFixed(1)} s`);
    trials[name] = record;
    previous = id;
  }

  assert(boxesDrawn > 0, `the scenario runs drew boxes (${boxesDrawn})`);

  // --- history: filters, then the stored trial replayed on its own page ---
  await page.waitForFunction((n) => document.querySelectorAll('#history tbody tr').length === n, scenarios.length);
  await page.selectOption('#history-filters [name=scenario]', scenarios[0]);
  await page.waitForFunction((id) => {
    const rows = [...document.querySelectorAll('#history tbody tr')];
    return rows.length === 1 && rows[0].dataset.trial === id;
  }, trials[scenarios[0]].id);
  await page.selectOption('#history-filters [name=scenario]', '');
  await page.selectOption('#history-filters [name=session]', sessionId);
  await page.waitForFunction((n) => document.querySelectorAll('#history tbody tr').length === n, scenarios.length);
  await page.fill('#history-filters [name=verdict]', 'no-such-verdict');
  await page.click('#history-filters button[type=submit]');
  await page.waitForFunction(() => document.querySelectorAll('#history tbody tr').length === 0);
  await page.fill('#history-filters [name=verdict]', '');
  await page.selectOption('#history-filters [name=session]', '');
  await page.waitForFunction((n) => document.querySelectorAll('#history tbody tr').length === n, scenarios.length);

  const replayName = scenarios[0];
  const { page: trialPage, errors: trialErrors } = await newPage(browser);
  await trialPage.goto(`${server.url}/trial.html?id=${trials[replayName].id}`);
  await trialPage.waitForSelector('#stored-trial[data-loaded=yes]', { timeout: 30000 });
  await waitForPanels(trialPage, '#stored-trial');
  checkAgainstRecord(await readTrialPanels(trialPage, '#stored-trial'), trials[replayName], `stored ${replayName}`);
  const mediaLinks = await trialPage.$$eval('#media-list a', (as) => as.map((a) => a.textContent));
  assert(['view0.jpg', 'view1.jpg', 'view2.jpg'].every((m) => mediaLinks.includes(m)), `media linked (${mediaLinks})`);
  await screenshot(trialPage, `dashboard-trial-${replayName}`);
  assert(trialErrors.length === 0, `no console errors on the trial page: ${trialErrors.join('; ')}`);
  await trialPage.close();

  // --- tablet width ---
  const { page: tablet, errors: tabletErrors } = await newPage(browser, { width: 820, height: 1180 });
  await tablet.goto(`${server.url}/trial.html?id=${trials[replayName].id}`);
  await tablet.waitForSelector('#stored-trial[data-loaded=yes]', { timeout: 30000 });
  await waitForPanels(tablet, '#stored-trial');
  const overflow = await tablet.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert(overflow <= 0, `no horizontal scrolling at tablet width (${overflow} px too wide)`);
  await screenshot(tablet, 'dashboard-tablet');
  assert(tabletErrors.length === 0, `no console errors at tablet width: ${tabletErrors.join('; ')}`);
  await tablet.close();

  return previous;
}
