// The Record page's webcam path in headless Chromium with its fake camera (a test pattern, no
// person): getUserMedia, MediaRecorder for ~1.5 s, the WebM's Infinity duration resolved by
// seeking to the end, frame stepping through MediaPipe Pose (lite, 5 fps), and the no-person
// message with nothing stored. The startle sound is played once too (no console errors).
import { createRequire } from 'node:module';
import { join } from 'node:path';
import { assert, chromiumArgs, screenshot, sourceDir, startServer } from './support/harness.mjs';

const TOKEN = 'record-webcam-test-operator-token-0123456789';

let server, browser, failed = false;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  const require = createRequire(join(sourceDir, 'web/package.json'));
  const { chromium } = require('playwright-core');
  browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
    args: [...chromiumArgs, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', '--autoplay-policy=no-user-gesture-required'] });
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(`${server.url}/record.html#token=${TOKEN}`);
  await page.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
  await page.selectOption('#model', '0');
  await page.fill('#fps', '5');
  await page.evaluate(async () => (await import('./record/video_source.js')).playStartleSound());

  await page.click('#camera-start');
  await page.waitForFunction(() => !document.getElementById('camera-go').disabled, null, { timeout: 20000 });
  await page.click('#camera-go');
  await page.waitForTimeout(1500);
  await page.click('#camera-stop');
  await page.waitForFunction(() => /No person|failed|review below/.test(document.getElementById('extract-state').textContent),
    null, { timeout: 150000 });
  const text = await page.textContent('#extract-state');
  console.log(`# webcam: ${text}`);
  const frames = Number(text.match(/none of the (\d+) frames/)?.[1]);
  assert(/^No person found/.test(text), `no person in the fake camera's test pattern (${text})`);
  // ~1.5 s at 5 fps: the recording's duration was found although MediaRecorder's WebM says Infinity.
  assert(frames >= 5 && frames <= 12, `frames of a ~1.5 s recording (${frames})`);
  await screenshot(page, 'record-webcam');
  const list = await (await fetch(`${server.url}/api/motion/demonstrations`)).json();
  assert(list.count === 0, 'nothing stored');
  assert(errors.length === 0, `no console errors: ${errors.join('; ')}`);
  console.log('ok - record_webcam');
} catch (err) {
  failed = true;
  console.error(`not ok - record_webcam: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
process.exitCode = failed ? 1 : 0;
