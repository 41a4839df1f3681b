// The served start page loads in Chromium, reports the server as connected, and logs no errors.
import { assert, newPage, runBrowserTest, screenshot } from './support/harness.mjs';

await runBrowserTest('status page', async ({ server, browser }) => {
  const { page, errors } = await newPage(browser);
  await page.goto(server.url + '/');
  await page.waitForSelector('#connection.ok', { timeout: 15000 });
  const version = await page.textContent('#version');
  const health = await (await fetch(server.url + '/api/health')).json();
  assert(version === health.version, `version shown (${version}) equals /api/health (${health.version})`);
  await screenshot(page, 'status-page');
  assert(errors.length === 0, `no console errors, got: ${errors.join('; ')}`);
});
