// The dashboard's smaller promises (issue 22) against the real server with the fear module on
// SimRobot: /api/config reports the port the server really listens on; on an idle server the
// live camera panel and the level meter are fed by the live `frames` and `audio_level` streams;
// while a trial runs the stage table fills in stage by stage (never "…" once a trial is shown);
// the verdict detail names the best pair (no "human made the laughing"); the history's verdict
// filter takes any case and any part; the trial page shows the stored seed and its replay button
// runs the scenario again with that seed and the same arm motion; after a restart of an armed
// server the page says the robot was disarmed by the restart, until an operator arms or disarms.
// Screenshots: artifacts/screenshots/details-*.png.
import { api as rest, assert, launchBrowser, newPage, screenshot, sleep, startServer, waitIdle as waitIdleAs, waitTrialDone } from './support/harness.mjs';

const TOKEN = 'details-test-operator-token-0123456789abcd';
const TRIAL_TIMEOUT = 180000;  // a trial under ASan on a loaded machine
const SEED = 424242;

const api = (server, path, opts = {}) => rest(server, path, { token: TOKEN, ...opts });

const waitIdle = (server) => waitIdleAs(server, { token: TOKEN });

const waitDone = (server, id) => waitTrialDone(server, id, { token: TOKEN, timeoutMs: TRIAL_TIMEOUT });

const motionOf = (t) => t.events.find((e) => e.type === 'motion_planned')?.data;

let server, browser, failed = false;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });

  // --- /api/config says where the server listens (the harness passes --port) ---
  const cfg = (await api(server, '/api/config')).json.config;
  assert(cfg.server.port === server.port, `/api/config reports port ${cfg.server.port}, the server listens on ${server.port}`);

  const withTrials = (await api(server, '/api/health')).json.controller === true;
  if (!withTrials) console.log('# SKIP: this server runs no fear module (GET /api/health controller=false); ' +
    'live streams, stage table, seeds and the restart notice are NOT tested');

  browser = await launchBrowser();
  const { page, errors } = await newPage(browser);
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 30000 });
  await page.fill('#token-input', TOKEN);
  await page.click('#token-form button[type=submit]');
  await page.waitForSelector('#token-state.signed-in');
  await page.waitForSelector('.run-scenario[data-scenario="dog_bark"]');

  if (withTrials) {
    // --- live camera and level meter on an idle server ---
    await page.waitForFunction(() => document.getElementById('live-view').dataset.image === 'loaded' &&
      Number(document.querySelector('#live-trial .meter').dataset.live) >= 3, null, { timeout: 30000 });
    const count = () => page.evaluate(() => ({ frames: Number(document.getElementById('live-view').dataset.frames || 0),
      levels: Number(document.querySelector('#live-trial .meter').dataset.live || 0), t: performance.now() }));
    const a = await count();
    await sleep(3000);
    const b = await count();
    const secs = (b.t - a.t) / 1000;
    const fps = (b.frames - a.frames) / secs, lps = (b.levels - a.levels) / secs;
    console.log(`# dashboard: ${fps.toFixed(1)} live frames/s (capped at 10), ${lps.toFixed(1)} levels/s`);
    assert(fps >= 5, `live frames reach the page (${fps.toFixed(1)}/s)`);
    assert(lps >= 5, `audio_level messages reach the meter (${lps.toFixed(1)}/s)`);
    const meter = await page.$eval('#live-trial .meter-text', (e) => e.textContent);
    assert(/^live RMS -?\d+(\.\d)? dBFS, peak/.test(meter), `the meter shows the live level: ${meter}`);
    assert(/head yaw -?\d+\.\d°/.test(await page.$eval('#live-title', (e) => e.textContent)), 'the live panel names the head yaw');
    await screenshot(page, 'details-live');

    // --- a trial with a chosen seed; the stage table as it fills in ---
    await page.evaluate(() => {
      const tbody = document.querySelector('#live-trial .timings tbody');
      window.timingSnapshots = [];
      new MutationObserver(() => window.timingSnapshots.push({
        trial: document.getElementById('live-trial').dataset.trial,
        state: tbody.dataset.state,
        cells: [...tbody.querySelectorAll('tr')].map((tr) => tr.children[1].textContent),
      })).observe(tbody, { childList: true, attributes: true });
    });
    await waitIdle(server);
    await page.fill('#run-seed', String(SEED));
    await page.click('.run-scenario[data-scenario="dog_bark"]');
    await page.waitForFunction(() => /running dog_bark: trial /.test(document.getElementById('messages').textContent), null, { timeout: 15000 });
    const id = await page.$eval('#messages', (m) => [...m.children].map((li) => li.textContent)
      .find((t) => /running dog_bark: trial /.test(t)).match(/running dog_bark: trial (\S+)/)[1]);
    await page.waitForFunction((trial) => {
      const root = document.getElementById('live-trial');
      return root.dataset.trial === trial && root.dataset.done && root.querySelector('.timings tbody').dataset.state === 'ready';
    }, id, { timeout: TRIAL_TIMEOUT });
    const record = await waitDone(server, id);
    assert(record.status === 'done', `trial ${id} finished (${record.status} ${record.abort_reason ?? ''})`);
    assert(record.info.seed === SEED, `the seed typed in is stored (${record.info.seed})`);
    const snaps = (await page.evaluate(() => window.timingSnapshots)).filter((s) => s.trial === id);
    const partial = snaps.filter((s) => s.state === 'partial');
    const numeric = (s) => s.cells.filter((c) => /^-?\d+\.\d{3}$/.test(c)).length;
    assert(partial.length > 0, `the stage table filled in while the trial ran (${snaps.map((s) => s.state)})`);
    assert(partial.every((s) => !s.cells.includes('…')), 'no "…" once the trial is shown');
    assert(Math.max(...partial.map(numeric)) >= 2, `stages shown before the end (${Math.max(...partial.map(numeric))} numbers)`);
    assert(snaps.at(-1).state === 'ready', 'the final timings replace the partial ones');

    const detail = await page.$eval('#live-trial .verdict-detail', (e) => e.textContent);
    assert(!/ made the /.test(detail), `the verdict detail reads well: ${detail}`);
    if (record.verdict !== 'not in view') assert(/best pair: .+ \+ the sound "/.test(detail), `best pair named: ${detail}`);
    await screenshot(page, 'details-trial');

    // --- the history's verdict filter: any case, any part ---
    const typed = record.verdict.toUpperCase().slice(0, Math.max(2, Math.ceil(record.verdict.length / 2)));
    const filtered = page.waitForResponse((r) => r.url().includes('/api/trials?') && r.url().includes('verdict='));
    await page.fill('#history-filters [name=verdict]', typed);
    await page.press('#history-filters [name=verdict]', 'Enter');
    await filtered;
    await page.waitForSelector(`#history tbody tr[data-trial="${id}"]`, { timeout: 10000 });
    const verdicts = await page.$$eval('#history tbody tr', (trs) => trs.map((tr) => tr.children[3].textContent));
    assert(verdicts.every((v) => v.toLowerCase().includes(typed.toLowerCase())), `"${typed}" finds ${record.verdict} and only matching rows (${verdicts})`);

    // --- the trial page: the seed, and a replay with it ---
    await page.goto(`${server.url}/trial.html?id=${encodeURIComponent(id)}`);  // same tab: the token stays
    await page.waitForSelector('#stored-trial[data-loaded="yes"]', { timeout: 30000 });
    assert(await page.$eval('#seed-row', (e) => !e.hidden && e.offsetHeight > 0), 'the seed row is shown');
    assert(await page.$eval('#trial-seed', (e) => e.textContent) === String(SEED), 'the trial page shows the stored seed');
    assert(await page.$eval('#replay-seed', (b) => !b.disabled), 'replay enabled for a signed-in tab');
    await waitIdle(server);
    await page.click('#replay-seed');
    await page.waitForSelector('#replay-state a', { timeout: 15000 });
    const replayId = new URL(await page.$eval('#replay-state a', (a) => a.href)).searchParams.get('id');
    const replay = await waitDone(server, replayId);
    assert(replayId !== id && replay.scenario === 'dog_bark', `the replay is a new dog_bark trial (${replayId})`);
    assert(replay.info.seed === SEED, `the replay ran with the seed (${replay.info.seed})`);
    const [m1, m2] = [motionOf(record), motionOf(replay)];
    assert(m1 && m2 && m1.fear_class === m2.fear_class, `same fear class (${m1?.fear_class} / ${m2?.fear_class})`);
    assert(JSON.stringify(m1.joints) === JSON.stringify(m2.joints), 'the same arm trajectory');
    await screenshot(page, 'details-trial-page');

    // --- arm, restart: the page says the restart disarmed the robot ---
    await page.goto(server.url + '/');
    await page.waitForSelector('#connection.ok', { timeout: 30000 });
    await page.waitForFunction(() => !document.getElementById('arm').disabled, null, { timeout: 10000 });
    assert(await page.$eval('#restart-notice', (e) => e.hidden), 'no restart notice on a fresh server');
    await waitIdle(server);
    await page.click('#arm');
    await page.waitForFunction(() => document.getElementById('controller-state').dataset.armed === 'true', null, { timeout: 10000 });
    const { port, dataDir } = server;
    await server.stop();
    await page.waitForSelector('#connection.down', { timeout: 15000 });
    server = await startServer({ port, dataDir, extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
    await page.waitForFunction(() => {
      const b = document.getElementById('connection');
      return b.classList.contains('ok') && Number(b.dataset.connections) >= 2;
    }, null, { timeout: 30000 });
    await page.waitForSelector('#restart-notice:not([hidden])', { timeout: 10000 });
    const after = await page.evaluate(() => ({
      notice: document.getElementById('restart-notice').textContent,
      armed: document.getElementById('controller-state').dataset.armed,
      explain: document.getElementById('armed-explain').textContent,
    }));
    assert(/disarmed by the restart/.test(after.notice), `the notice says why: ${after.notice}`);
    assert(after.armed === 'false' && /^Disarmed/.test(after.explain), `the page shows it disarmed (${JSON.stringify(after)})`);
    assert((await api(server, '/api/state')).json.controller.armed === false, 'the restarted server is disarmed');
    await screenshot(page, 'details-restart-notice');
    await page.click('#disarm');  // an operator has seen it
    await page.waitForSelector('#restart-notice[hidden]', { state: 'attached', timeout: 10000 });
    assert((await api(server, '/api/state')).json.disarmed_by_restart === false, 'the server forgets it too');
  }

  const real = errors.filter((e) => !/ERR_CONNECTION_REFUSED|WebSocket connection to .* failed/.test(e));
  assert(real.length === 0, `no console errors: ${real.join('; ')}`);
  console.log('ok - dashboard_details');
} catch (err) {
  failed = true;
  console.error(`not ok - dashboard_details: ${err.stack ?? err}`);
  if (server) console.error(`server log (tail):\n${server.log().slice(-4000)}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
  if (failed) process.exitCode = 1;
}
