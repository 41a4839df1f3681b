// A re-aimed turn on the dashboard: the tv_baby_cry scenario's first 15 ms localise the cry behind
// the robot (the server is told not to wait for a clearer first direction:
// audio.doa_early_min_front_back=0); the hearing's 150 ms direction re-aims the turn to the TV at -30°. The sound panel
// then draws and names the corrected direction (not the first one), the timeline marks the
// re-aim, and the stored trial keeps the sound_direction event. Screenshot:
// artifacts/screenshots/reaim-sound-panel.png.
import { api as rest, assert, launchBrowser, newPage, screenshot, startServer, waitTrialDone } from './support/harness.mjs';

const TOKEN = 'reaim-test-operator-token-0123456789abcdef';
const TRIAL_TIMEOUT = 180000;  // a trial under ASan on a loaded machine
const api = (server, path, opts = {}) => rest(server, path, { token: TOKEN, ...opts });

let server, browser, failed = false;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`, '--set', 'audio.doa_early_min_front_back=0'] });
  browser = await launchBrowser();
  const { page, errors } = await newPage(browser);
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 30000 });

  const run = await api(server, '/api/scenarios/tv_baby_cry/run', { method: 'POST', body: { seed: 3 } });
  assert(run.status === 202 || run.status === 200, `scenario run accepted (${run.status} ${JSON.stringify(run.json)})`);
  const id = run.json.trial_id;
  assert(id, `the run names its trial (${JSON.stringify(run.json)})`);

  await page.waitForSelector('.polar-text[data-reaimed="true"]', { timeout: TRIAL_TIMEOUT });
  const text = await page.textContent('.polar-text');
  const m = /estimated (-?[\d.]+)° \(first (-?[\d.]+)°, re-aimed\)/.exec(text);
  assert(m, `the sound panel names the corrected and the first direction: "${text}"`);
  const [estimated, first] = [Number(m[1]), Number(m[2])];
  assert(Math.abs(estimated + 30) < 10, `the corrected direction is the TV's (-30°): ${estimated}`);
  // The first 15 ms point the wrong way, usually behind the robot but not always by the same
  // amount (once -84.3° under ASan); a re-aim is a first direction more than
  // kinematics.head_turn.reaim_min_deg (10°) from the corrected one, and that is what the panel shows.
  assert(Math.abs(first - estimated) > 10, `the first direction was the wrong one: ${first} vs ${estimated}`);
  const marks = await page.getAttribute('canvas.timeline', 'data-marks');
  assert((marks ?? '').split(',').includes('re-aim'), `the timeline marks the re-aim (${marks})`);

  // The stored trial: its sound_direction event, and the views at the TV.
  const stored = await waitTrialDone(server, id, { token: TOKEN, timeoutMs: TRIAL_TIMEOUT });
  const dir = stored.events.find((e) => e.type === 'sound_direction');
  assert(dir, 'the stored trial keeps the sound_direction event');
  assert(Math.abs(dir.data.world_azimuth_deg - estimated) < 0.1, `the same direction as the panel (${dir.data.world_azimuth_deg} vs ${estimated})`);
  assert(stored.stages.sound_direction, 'and lists it among the stages');
  await page.waitForFunction(() => /television/i.test(document.querySelector('#verdict, .verdict')?.textContent ?? document.body.textContent),
    null, { timeout: TRIAL_TIMEOUT });
  await screenshot(page, 'reaim-sound-panel');
  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);
  console.log('ok - a re-aimed turn is drawn where the robot finally looked');
} catch (err) {
  failed = true;
  console.error(`not ok - reaim: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
process.exitCode = failed ? 1 : 0;
