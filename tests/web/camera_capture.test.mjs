// "Record camera" on the dashboard, in Chromium with its fake webcam: the operator turns it on
// (preview shown), a scenario trial runs, and the page uploads the recording; the server keeps it
// from 1 s before the sound's onset to the trial's end as camera.webm (so it is the trial's
// length plus the pre-roll and a short tail), the trial page plays it, and a survey video made
// from the camera ({"source": "camera"}) has its length. Turning the toggle off releases the
// webcam, and the next trial has no recording.
import { assert, fakeMediaArgs, launchBrowser, newPage, poll, screenshot, startServer, api, waitIdle } from './support/harness.mjs';

const TOKEN = 'camera-capture-operator-token-0123456789';

let server, browser;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  browser = await launchBrowser({ args: fakeMediaArgs });
  const { page, errors } = await newPage(browser, { width: 1280, height: 1000 });
  await page.goto(`${server.url}/#token=${TOKEN}`);  // signs this tab in
  await page.waitForSelector('#record-camera:not([disabled])', { timeout: 30000 });
  await page.check('#record-camera');
  await page.waitForSelector('#camera-toggle[data-state="on"]', { timeout: 20000 });
  await page.waitForFunction(() => document.getElementById('camera-preview').videoWidth > 0, null, { timeout: 20000 });
  await page.waitForTimeout(2500);  // the webcam has filmed more than the 1 s pre-roll
  await screenshot(page, 'dashboard-record-camera');

  const run = await api(server, '/api/scenarios/dog_bark/run', { method: 'POST', body: { seed: 3 }, token: TOKEN });
  assert(run.status === 202, `scenario run answered ${run.status}`);
  const id = run.json.trial_id;
  const trial = await poll(`trial ${id} done`, async () => {
    const t = (await api(server, `/api/trials/${id}`)).json;
    return t && t.status === 'done' ? t : null;
  }, 120000);
  const trialSeconds = trial.timings_ms.total_ms / 1000;
  const camera = await poll('the camera video stored', async () => {
    const s = (await api(server, `/api/trials/${id}/camera`)).json;
    if (s.status === 'failed') throw new Error(`camera video failed: ${s.error}`);
    return s.status === 'done' ? s : null;
  }, 120000);
  console.log(`# trial ${trialSeconds.toFixed(2)} s, camera video ${camera.duration_s.toFixed(2)} s (${camera.width}x${camera.height})`);
  // 1 s before the onset + the trial + the 0.5 s tail (+1.5 s), give or take the stream's delay:
  // the page dates the onset by the earliest event, so a slow start of the stream under load
  // shortens the pre-roll by that delay, a late timer lengthens the tail.
  assert(camera.duration_s >= trialSeconds + 1.0 && camera.duration_s <= trialSeconds + 2.5,
    `camera video ${camera.duration_s} s for a ${trialSeconds} s trial (expected ~${(trialSeconds + 1.5).toFixed(2)} s)`);
  assert(camera.width > 0 && camera.height > 0 && camera.audio === true, `camera video has picture and sound (${JSON.stringify(camera)})`);
  await page.waitForFunction(() => [...document.querySelectorAll('#messages li')].some((li) => /camera: trial .* uploaded/.test(li.textContent)));

  // The trial page plays it.
  await page.goto(`${server.url}/trial.html?id=${encodeURIComponent(id)}`);
  await page.waitForSelector('#camera-panel[data-state="done"]:not([hidden])', { timeout: 20000 });
  const played = await page.evaluate(async () => {
    const v = document.getElementById('camera-video');
    if (v.readyState < 1) await new Promise((ok, bad) => { v.onloadedmetadata = ok; v.onerror = () => bad(new Error('video error')); });
    if (!Number.isFinite(v.duration)) { v.currentTime = 1e9; await new Promise((ok) => { v.ondurationchange = ok; setTimeout(ok, 3000); }); }
    v.currentTime = 1.0;
    await new Promise((ok) => { v.onseeked = ok; setTimeout(ok, 3000); });
    return { width: v.videoWidth, height: v.videoHeight, duration: v.duration, src: v.currentSrc };
  });
  assert(played.width === camera.width && played.height === camera.height, `the page plays the ${camera.width}x${camera.height} recording (${JSON.stringify(played)})`);
  assert(Math.abs(played.duration - camera.duration_s) < 0.2, `played ${played.duration} s of ${camera.duration_s} s`);
  assert(played.src.endsWith(`/api/trials/${id}/media/camera.webm`), `plays camera.webm (${played.src})`);
  await screenshot(page, 'trial-page-camera-video');

  // A survey video made of the camera recording: a title card and the recording.
  const survey = await api(server, '/api/survey-videos', { method: 'POST', token: TOKEN, body: { trials: [id], source: 'camera' } });
  assert(survey.status === 202, `survey from the camera answered ${survey.status} ${JSON.stringify(survey.json)}`);
  const made = await poll('the survey video', async () => {
    const s = (await api(server, `/api/survey-videos/${survey.json.id}`)).json;
    if (s.status === 'failed') throw new Error(`survey video failed: ${s.error}`);
    return s.status === 'done' ? s : null;
  }, 300000);
  assert(Math.abs(made.trial_duration_s - camera.duration_s) < 0.1 && made.sound === 'camera',
    `the survey shows the recording (${made.trial_duration_s} s of ${camera.duration_s} s, sound ${made.sound})`);

  // Off: the webcam is released and the next trial has no recording.
  await page.goto(`${server.url}/`);
  await page.waitForSelector('#record-camera:not([disabled])');
  assert(!(await page.isChecked('#record-camera')), 'record camera starts off on a fresh page');
  await page.check('#record-camera');
  await page.waitForSelector('#camera-toggle[data-state="on"]', { timeout: 20000 });
  await page.uncheck('#record-camera');
  await page.waitForSelector('#camera-toggle[data-state="off"]');
  const released = await page.evaluate(() => ({ hidden: document.getElementById('camera-preview').hidden,
    stream: document.getElementById('camera-preview').srcObject }));
  assert(released.hidden && released.stream === null, 'the preview is gone when the toggle is off');
  await waitIdle(server, { token: TOKEN });
  const second = await api(server, '/api/scenarios/dog_bark/run', { method: 'POST', body: { seed: 4 }, token: TOKEN });
  const secondId = second.json.trial_id;
  await poll(`trial ${secondId} done`, async () => (await api(server, `/api/trials/${secondId}`)).json?.status === 'done', 120000);
  await page.waitForTimeout(1500);
  const none = (await api(server, `/api/trials/${secondId}/camera`)).json;
  assert(none.status === 'none', `no recording while the toggle is off (${JSON.stringify(none)})`);
  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);
  console.log('ok - record camera: uploaded with its pre-roll, played on the trial page, used by a survey video');
} catch (err) {
  console.error(`not ok - camera capture: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
  process.exitCode = 1;
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
