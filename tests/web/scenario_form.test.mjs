// The scenario library's create / edit / delete against the real server: the form offers only
// the server's vocabulary (the classifier's sound classes; the objects the detector can report,
// which for the shipped detector are all five of Table 1; those or "not in view" as the
// verdict), creates a scenario from an uploaded sound and photo, edits it (keeping the files it
// does not replace), and deletes it; a forced bad scenario gets 422 naming the field and is not
// stored. Screenshot: artifacts/screenshots/scenario-form.png.
import { readFileSync } from 'node:fs';
import { api as rest, assert, launchBrowser, newPage, screenshot, sourceDir, startServer } from './support/harness.mjs';

const TOKEN = 'scenario-form-test-operator-token-0123456789';
const dogBark = JSON.parse(readFileSync(`${sourceDir}/config/scenarios/dog_bark.json`, 'utf8'));
const SOUND = dogBark.sound.file;
const PHOTO = dogBark.scene.objects[0].photo;

const api = (server, path, opts = {}) => rest(server, path, { token: TOKEN, ...opts });

let server, browser, failed = false;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  browser = await launchBrowser();
  const { page, errors } = await newPage(browser);
  page.on('dialog', (d) => d.accept());
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 30000 });
  await page.fill('#token-input', TOKEN);
  await page.click('#token-form button[type=submit]');
  await page.waitForSelector('#token-state.signed-in');
  await page.click('#scenario-panel summary');

  // --- the form offers exactly the server's vocabulary ---
  const vocabulary = (await api(server, '/api/scenarios')).json.vocabulary;
  const options = await page.evaluate(() => ({
    classes: [...document.querySelectorAll('#sc-class option')].map((o) => o.value),
    verdicts: [...document.querySelectorAll('#sc-expected option')].map((o) => o.value),
    objects: [...document.querySelectorAll('.obj-object option')].map((o) => o.value),
  }));
  assert(JSON.stringify(options.classes) === JSON.stringify(vocabulary.sound_classes), `sound classes offered = the classifier's (${options.classes})`);
  assert(JSON.stringify(options.objects) === JSON.stringify(vocabulary.objects), `objects offered = the detector's (${options.objects})`);
  assert(JSON.stringify(options.verdicts) === JSON.stringify([...vocabulary.objects, 'not in view']), `verdicts offered (${options.verdicts})`);
  assert(['dog', 'door', 'human', 'television', 'window'].every((o) => options.objects.includes(o)), `the shipped detector's five objects (${options.objects})`);

  // --- create ---
  await page.fill('#sc-name', 'form_dog');
  await page.fill('#sc-description', 'made in the browser');
  await page.setInputFiles('#sc-sound', SOUND);
  await page.selectOption('#sc-class', 'dog_bark');
  await page.fill('#sc-azimuth', '30');
  await page.selectOption('#sc-expected', 'dog');
  await page.selectOption('.object-row .obj-object', 'dog');
  await page.setInputFiles('.object-row .obj-photo', PHOTO);
  await page.fill('.object-row .obj-azimuth', '30');
  await page.click('#sc-submit');
  await page.waitForSelector('li[data-scenario="form_dog"] .edit-scenario', { timeout: 15000 });
  let stored = (await api(server, '/api/scenarios/form_dog')).json;
  assert(stored.scenario.sound.class === 'dog_bark' && stored.scenario.expected_verdict === 'dog', `stored as entered: ${JSON.stringify(stored.scenario)}`);
  assert(stored.files.length === 2, `sound and photo uploaded (${stored.files})`);
  const soundFile = stored.scenario.sound.file;

  // --- edit: change the verdict and description, keep the files ---
  await page.click('li[data-scenario="form_dog"] .edit-scenario');
  await page.waitForFunction(() => document.getElementById('sc-name').readOnly && document.getElementById('sc-expected').value === 'dog');
  assert(await page.$eval('#sc-class', (s) => s.value) === 'dog_bark', 'the form shows the stored class');
  await page.selectOption('#sc-expected', 'not in view');
  await page.fill('#sc-description', 'edited in the browser');
  await screenshot(page, 'scenario-form');
  await page.click('#sc-submit');
  await page.waitForFunction(() => document.getElementById('messages').textContent.includes('form_dog saved') &&
    !document.getElementById('sc-name').readOnly, null, { timeout: 15000 });
  stored = (await api(server, '/api/scenarios/form_dog')).json;
  assert(stored.scenario.expected_verdict === 'not in view' && stored.scenario.description === 'edited in the browser', `edited: ${JSON.stringify(stored.scenario)}`);
  assert(stored.scenario.sound.file === soundFile, `the sound is kept (${stored.scenario.sound.file})`);
  assert(stored.scenario.scene.objects.length === 1 && stored.files.includes(stored.scenario.scene.objects[0].photo), 'the photo is kept');
  const run = await api(server, '/api/scenarios/form_dog/run', { method: 'POST', body: {} });
  assert(run.status === 202 || run.status === 503, `the edited scenario runs (${run.status})`);

  // --- a forced bad scenario: 422 naming the field, nothing stored ---
  const bad = await page.evaluate(async (token) => {
    const r = await fetch('/api/scenarios/banana', { method: 'PUT', headers: { Authorization: `Bearer ${token}`, 'Content-Type': 'application/json' },
      body: JSON.stringify({ sound: { file: '/usr/share/sounds/x.wav', class: 'dog_bark', azimuth_deg: 0 }, scene: { objects: [] }, expected_verdict: 'banana' }) });
    return { status: r.status, body: await r.json() };
  }, TOKEN);
  assert(bad.status === 422 && bad.body.detail.field === 'expected_verdict', `banana refused: ${JSON.stringify(bad)}`);
  assert((await api(server, '/api/scenarios/banana')).status === 404, 'banana not stored');
  errors.splice(0, errors.length, ...errors.filter((e) => !/status of 422/.test(e)));

  // --- delete ---
  if (run.status === 202) {
    const deadline = Date.now() + 120000;
    while ((await api(server, '/api/state')).json.controller?.trial && Date.now() < deadline) await new Promise((r) => setTimeout(r, 200));
  }
  await page.click('li[data-scenario="form_dog"] .delete-scenario');
  await page.waitForSelector('li[data-scenario="form_dog"]', { state: 'detached', timeout: 15000 });
  assert((await api(server, '/api/scenarios/form_dog')).status === 404, 'deleted on the server');

  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);
  console.log('ok - scenario_form');
} catch (err) {
  failed = true;
  console.error(`not ok - scenario_form: ${err.stack ?? err}`);
  if (server) console.error(`server log (tail):\n${server.log().slice(-4000)}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
  if (failed) process.exitCode = 1;
}
