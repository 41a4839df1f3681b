// The latching E-STOP in the dashboard against the real server: pressing E-STOP shows the
// banner on every open page (live, over /ws), disables arm, trigger and the scenario run
// buttons, and the server refuses them (423) even when forced; a reload still shows the latch
// (from /api/state); a read-only page sees the banner but cannot reset; Reset clears it
// everywhere and arm works again. While the server is down every control is disabled.
// Screenshots: artifacts/screenshots/estop-*.png.
import { assert, launchBrowser, newPage, screenshot, startServer } from './support/harness.mjs';

const TOKEN = 'estop-test-operator-token-0123456789abcdef';

let server, browser, failed = false;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  browser = await launchBrowser();
  const { page, errors } = await newPage(browser);
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 30000 });
  await page.fill('#token-input', TOKEN);
  await page.click('#token-form button[type=submit]');
  await page.waitForSelector('#token-state.signed-in');
  await page.waitForSelector('.run-scenario');
  const { page: viewer, errors: viewerErrors } = await newPage(browser);  // no token
  await viewer.goto(server.url + '/');
  await viewer.waitForSelector('#connection.ok', { timeout: 30000 });

  const banner = (p) => p.$eval('#estop-banner', (b) => ({ hidden: b.hidden, visible: b.offsetHeight > 0, text: b.textContent }));
  const disabled = (p) => p.evaluate(() => ({
    arm: document.getElementById('arm').disabled,
    disarm: document.getElementById('disarm').disabled,
    stop: document.getElementById('stop').disabled,
    estop: document.getElementById('estop').disabled,
    trigger: document.querySelector('#trigger-form button[type=submit]').disabled,
    runs: [...document.querySelectorAll('.run-scenario')].map((b) => b.disabled),
    reset: document.getElementById('estop-reset').disabled,
  }));

  assert((await banner(page)).hidden, 'no banner before the E-STOP');
  let d = await disabled(page);
  assert(!d.arm && !d.trigger && d.runs.length > 0 && d.runs.every((x) => !x), `controls enabled before (${JSON.stringify(d)})`);

  // --- E-STOP: the banner appears on both pages, the motion controls go off ---
  await page.click('#estop');
  await page.waitForSelector('#estop-banner:not([hidden])', { timeout: 10000 });
  await viewer.waitForSelector('#estop-banner:not([hidden])', { timeout: 10000 });
  const b = await banner(page);
  assert(b.visible && /E-STOP latched/i.test(b.text) && /refused until an operator resets/.test(b.text), `banner says it: ${b.text}`);
  d = await disabled(page);
  assert(d.arm && d.trigger && d.runs.every((x) => x), `arm, trigger and runs disabled while latched (${JSON.stringify(d)})`);
  assert(!d.stop && !d.disarm && !d.estop && !d.reset, `stop, disarm, E-STOP and Reset stay usable (${JSON.stringify(d)})`);
  assert((await disabled(viewer)).reset, 'a read-only page cannot reset');
  await screenshot(page, 'estop-latched');

  // The server refuses them too, whatever the page's buttons say.
  const forced = await page.evaluate(async (token) => {
    const h = { Authorization: `Bearer ${token}`, 'Content-Type': 'application/json' };
    const call = async (path) => {
      const r = await fetch(path, { method: 'POST', headers: h, body: '{}' });
      return { status: r.status, body: await r.json() };
    };
    return [await call('/api/control/arm'), await call('/api/scenarios/dog_bark/run')];
  }, TOKEN);
  for (const f of forced) {
    assert(f.status === 423, `forced request refused with 423 (${f.status} ${JSON.stringify(f.body)})`);
    assert(/E-STOP/.test(f.body.error) && f.body.detail.latched === true, `423 says why: ${JSON.stringify(f.body)}`);
  }
  // the browser logs the two refused requests; they were the point
  errors.splice(0, errors.length, ...errors.filter((e) => !/status of 423/.test(e)));

  // --- a reload still shows the latch ---
  await page.reload();
  await page.waitForSelector('#connection.ok', { timeout: 30000 });
  await page.waitForSelector('#estop-banner:not([hidden])', { timeout: 10000 });
  await page.waitForSelector('.run-scenario');
  d = await disabled(page);
  assert(d.arm && d.runs.every((x) => x) && !d.reset, `after a reload: still latched (${JSON.stringify(d)})`);

  // --- Reset: gone everywhere, arm works again ---
  await page.click('#estop-reset');
  await page.waitForSelector('#estop-banner[hidden]', { state: 'attached', timeout: 10000 });
  await viewer.waitForSelector('#estop-banner[hidden]', { state: 'attached', timeout: 10000 });
  await page.waitForFunction(() => !document.getElementById('arm').disabled, null, { timeout: 10000 });
  d = await disabled(page);
  assert(!d.arm && !d.trigger && d.runs.every((x) => !x), `controls back after Reset (${JSON.stringify(d)})`);
  await page.click('#arm');
  await page.waitForFunction(() => document.getElementById('controller-state').dataset.armed === 'true' ||
    document.getElementById('controller-state').dataset.state === 'none', null, { timeout: 10000 });
  const state = await (await fetch(`${server.url}/api/state`)).json();
  assert(state.estop.latched === false, 'the server is no longer latched');
  if (state.controller) assert(state.controller.armed === true, 'arm worked after the reset');
  const explain = await page.$eval('#armed-explain', (e) => e.textContent);
  if (state.controller) assert(/Armed: a loud sound/.test(explain), `armed explained: ${explain}`);
  assert(!/armed · armed/.test(await page.$eval('#controller-state', (e) => e.textContent)), 'no "armed · armed"');
  await screenshot(page, 'estop-reset');

  // --- the server goes away: every control is disabled, the page says why ---
  await server.stop();
  await page.waitForSelector('#connection.down', { timeout: 15000 });
  d = await disabled(page);
  assert(d.arm && d.stop && d.estop && d.trigger && d.runs.every((x) => x), `controls off while disconnected (${JSON.stringify(d)})`);
  assert(await page.$eval('#controls-offline', (e) => !e.hidden), 'the page says the controls are off');
  await screenshot(page, 'estop-disconnected');

  const real = [...errors, ...viewerErrors].filter((e) => !/ERR_CONNECTION_REFUSED|WebSocket connection to .* failed/.test(e));
  assert(real.length === 0, `no console errors: ${real.join('; ')}`);
  console.log('ok - estop');
} catch (err) {
  failed = true;
  console.error(`not ok - estop: ${err.stack ?? err}`);
  if (server) console.error(`server log (tail):\n${server.log().slice(-4000)}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
  if (failed) process.exitCode = 1;
}
