// User study end to end in Chromium: the operator creates a study and participant links on
// /study/admin.html, one expert and one non-expert answer on their own pages, more answers
// arrive through the API, and the results page shows the Table 3-style table (p < 0.05 in
// bold) and the boxplots, which export as SVG and PNG. Bad input gets 4xx and loses nothing.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { assert, binary, launchBrowser, newPage, screenshot, startServer } from './support/harness.mjs';

const TOKEN = 'study-test-operator-token-0123456789';
const auth = { Authorization: `Bearer ${TOKEN}` };

async function call(server, path, { method = 'GET', body, headers = {} } = {}) {
  const res = await fetch(server.url + path, {
    method, headers: { ...headers, ...(body !== undefined ? { 'Content-Type': 'application/json' } : {}) },
    body: body === undefined ? undefined : typeof body === 'string' ? body : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* CSV or empty */ }
  return { status: res.status, json, text };
}

async function answerOnPage(browser, link, answers, comment, shot) {
  const { page, errors } = await newPage(browser);
  await page.goto(link);
  await page.click('#consent-button');
  await page.waitForSelector('#survey:not(.hidden)');
  for (const [item, value] of Object.entries(answers)) {
    const saved = page.waitForResponse((r) => r.url().endsWith('/answers') && r.request().method() === 'POST');
    await page.check(`input[name="${item}"][value="${value}"]`);
    assert((await saved).status() === 201, `answer ${item} saved`);
  }
  // A change of mind is stored as a new row.
  const first = Object.keys(answers)[0];
  await page.check(`input[name="${first}"][value="${answers[first] === 5 ? 4 : 5}"]`);
  await page.waitForFunction((item) => document.querySelector(`fieldset[data-item="${item}"] .saved`).textContent === 'saved', first);
  await page.check(`input[name="${first}"][value="${answers[first]}"]`);
  await page.waitForFunction((item) => document.querySelector(`fieldset[data-item="${item}"] .saved`).textContent === 'saved', first);
  if (comment) await page.fill('#comment', comment);
  if (shot) await screenshot(page, shot);
  await page.click('#submit');
  await page.waitForSelector('#thanks:not(.hidden)');
  return { page, errors };
}

let server, browser;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  browser = await launchBrowser();

  // --- operator: create the study and two links on the admin page ---
  const { page: admin, errors: adminErrors } = await newPage(browser);
  await admin.goto(`${server.url}/study/admin.html#token=${TOKEN}`);
  await admin.waitForSelector('#content:not(.hidden)');
  await admin.fill('#study-title', 'Fear module survey (browser test)');
  await admin.selectOption('#instrument', 'startle_fear_module');
  await admin.fill('#groups', 'expert, non-expert');
  await admin.click('#create button[type=submit]');
  await admin.waitForSelector('.study[data-study]');
  const studyId = await admin.getAttribute('.study[data-study]', 'data-study');
  for (const group of ['expert', 'non-expert']) {
    await admin.selectOption('.study select', group);
    await admin.click('.study .toolbar button');
    await admin.waitForSelector(`.links li[data-group="${group}"]`);
  }
  const links = Object.fromEntries(await admin.$$eval('.links li', (lis) => lis.map((li) => [li.dataset.group, li.querySelector('a').href])));
  assert(links.expert && links['non-expert'], 'one link per group');
  assert(links.expert !== links['non-expert'], 'links differ');

  // --- two participants answer on their own pages ---
  const expertAnswers = { Q1: 4, Q2: 2, Q3: 5, Q4: 4, Q5: 4, Q6: 3, Q7: 4, Q8: 3, Q9: 3, Q10: 3 };
  const noviceAnswers = { Q1: 3, Q2: 3, Q3: 3, Q4: 3, Q5: 3, Q6: 3, Q7: 3, Q8: 2, Q9: 4, Q10: 2 };
  const expert = await answerOnPage(browser, links.expert, expertAnswers, 'It turned its head very quickly.', 'study-participant');
  await screenshot(expert.page, 'study-participant-thanks');
  const novice = await answerOnPage(browser, links['non-expert'], noviceAnswers);
  // The comment, typed and then submitted (its blur and the submit both send it), is stored once.
  const exported = (await call(server, `/api/studies/${studyId}/export?format=json`, { headers: auth })).json;
  const comments = exported.comments.filter((c) => c.text === 'It turned its head very quickly.');
  assert(comments.length === 1, `the comment is stored once (${JSON.stringify(exported.comments)})`);

  // Re-opening a used link shows the thank-you page, not the questionnaire.
  await novice.page.reload();
  await novice.page.waitForSelector('#thanks:not(.hidden)');

  // --- more participants through the API (so the tests have n >= 2 per group) ---
  const extra = { expert: [[5, 4], [4, 5], [5, 5]], 'non-expert': [[3, 2], [2, 3], [3, 3]] };  // [Q3, Q4]
  for (const [group, rows] of Object.entries(extra)) {
    const made = await call(server, `/api/studies/${studyId}/participants`, { method: 'POST', headers: auth, body: { group, count: rows.length } });
    assert(made.status === 201, `links made (${made.status})`);
    for (const [i, p] of made.json.participants.entries()) {
      assert((await call(server, `/api/participant/${p.token}/consent`, { method: 'POST' })).status === 200, 'consent');
      const answers = Object.entries(group === 'expert' ? expertAnswers : noviceAnswers).map(([item, value]) => ({ item, value }));
      // Some spread on the other items (Q6 stays identical in both groups).
      answers.forEach((a, k) => { if (!['Q3', 'Q4', 'Q6'].includes(a.item)) a.value = Math.min(5, Math.max(1, a.value + ((i * 7 + k) % 3) - 1)); });
      answers.find((a) => a.item === 'Q3').value = rows[i][0];
      answers.find((a) => a.item === 'Q4').value = rows[i][1];
      assert((await call(server, `/api/participant/${p.token}/answers`, { method: 'POST', body: { answers } })).status === 201, 'answers');
      assert((await call(server, `/api/participant/${p.token}/submit`, { method: 'POST' })).status === 200, 'submit');
    }
  }

  // --- bad input: clear 4xx, nothing stored lost ---
  const expertToken = new URL(links.expert).hash.slice(3);
  const before = (await call(server, `/api/studies/${studyId}/export?format=long`, { headers: auth })).text;
  const bad = [
    [await call(server, `/api/studies/${studyId}/results`), 401, 'results without the operator token'],
    [await call(server, `/api/studies/${studyId}/results`, { headers: { Authorization: 'Bearer wrong' } }), 401, 'results with a wrong token'],
    [await call(server, `/api/participant/${'0'.repeat(64)}`), 404, 'unknown token'],
    [await call(server, '/api/participant/not-a-token/consent', { method: 'POST' }), 404, 'malformed token'],
    [await call(server, `/api/participant/${expertToken}/answers`, { method: 'POST', body: { item: 'Q1', value: 1 } }), 409, 'reused token'],
    [await call(server, `/api/participant/${expertToken}/submit`, { method: 'POST' }), 409, 'submitting twice'],
    [await call(server, `/api/studies/${studyId}/participants`, { method: 'POST', headers: auth, body: { group: 'robots' } }), 422, 'unknown group'],
    [await call(server, '/api/studies', { method: 'POST', headers: auth, body: '{"title": ' }), 400, 'malformed JSON'],
    [await call(server, '/api/studies', { method: 'POST', headers: auth, body: { title: 'x', instrument: 'nope', groups: ['a'] } }), 422, 'unknown instrument'],
    [await call(server, '/api/studies/999/results', { headers: auth }), 404, 'unknown study'],
  ];
  const fresh = (await call(server, `/api/studies/${studyId}/participants`, { method: 'POST', headers: auth, body: { group: 'expert' } })).json.participants[0];
  await call(server, `/api/participant/${fresh.token}/consent`, { method: 'POST' });
  bad.push([await call(server, `/api/participant/${fresh.token}/answers`, { method: 'POST', body: { item: 'Q1', value: 6 } }), 422, 'out-of-range answer']);
  bad.push([await call(server, `/api/participant/${fresh.token}/answers`, { method: 'POST', body: { answers: [{ item: 'Q1', value: 3 }, { item: 'Q2', value: 0 }] } }), 422, 'batch with one bad answer']);
  bad.push([await call(server, `/api/participant/${fresh.token}/answers`, { method: 'POST', body: { item: 'Q99', value: 3 } }), 422, 'unknown item']);
  bad.push([await call(server, `/api/participant/${fresh.token}/submit`, { method: 'POST' }), 422, 'submit with items missing']);
  // CSV import: the same analysis as `startle analyze`; malformed CSV is a 422 naming the line.
  const csvHeaders = { ...auth, 'Content-Type': 'text/csv' };
  const good = await call(server, '/api/analyze?group=group', { method: 'POST', headers: csvHeaders, body: 'participant,group,Q1\n1,a,4\n2,a,5\n3,b,2\n4,b,3\n' });
  assert(good.status === 200 && good.json.items.Q1.student.df === 2, `CSV import analysed (${good.text})`);
  const ragged = await call(server, '/api/analyze?group=group', { method: 'POST', headers: csvHeaders, body: 'group,Q1\na,4\nb,2,7\n' });
  bad.push([ragged, 422, 'malformed CSV import']);
  assert(ragged.json && ragged.json.error.includes('line 3'), `CSV error names the line (${ragged.text})`);
  bad.push([await call(server, '/api/analyze?group=group', { method: 'POST', body: 'group,Q1\na,1\n' }), 401, 'CSV import without the token']);
  bad.push([await call(server, '/api/analyze?group=nope', { method: 'POST', headers: csvHeaders, body: 'group,Q1\na,1\nb,2\n' }), 422, 'CSV import with an unknown group column']);
  for (const [res, want, what] of bad) {
    assert(res.status === want, `${what}: HTTP ${res.status}, want ${want} (${res.text})`);
    assert(res.json && typeof res.json.error === 'string' && res.json.error.length > 0, `${what}: JSON error message`);
  }
  const after = (await call(server, `/api/studies/${studyId}/export?format=long`, { headers: auth })).text;
  assert(after === before, 'rejected requests stored nothing and changed nothing');
  const longRows = after.trim().split('\n').slice(1);
  assert(longRows.length === 8 * 10 + 4, `every answer row kept, changes included (${longRows.length})`);
  assert(longRows.filter((r) => r.split(',')[5] === '0').length === 4, 'superseded rows marked current=0');

  // --- results page ---
  const { page: results, errors: resultErrors } = await newPage(browser, { width: 1280, height: 900 });
  await results.goto(`${server.url}/study/results.html?study=${studyId}#token=${TOKEN}`);
  await results.waitForSelector('#content:not(.hidden)');
  const rows = await results.$$eval('#results-table tbody tr', (trs) => trs.length);
  assert(rows === 10, `10 item rows (${rows})`);
  const boxes = await results.$$eval('#boxplot svg g.box', (gs) => gs.length);
  assert(boxes === 20, `one box per item and group (${boxes})`);
  const boldItems = await results.$$eval('#results-table tbody tr', (trs) => trs.filter((tr) => tr.querySelector('td.significant')).map((tr) => tr.dataset.item));
  assert(boldItems.includes('Q3') && boldItems.includes('Q4'), `Q3 and Q4 differ significantly and are bold (${boldItems})`);
  assert(!boldItems.includes('Q6'), 'Q6 (identical answers) is not bold');
  await screenshot(results, 'study-results');

  // Exports: SVG and PNG of the boxplots, CSV (wide) that `startle analyze` reads to the same t.
  const svgDownload = results.waitForEvent('download');
  await results.click('#export-svg');
  const svgPath = await (await svgDownload).path();
  assert(readFileSync(svgPath, 'utf8').includes('<svg'), 'SVG export is an SVG');
  const pngDownload = results.waitForEvent('download');
  await results.click('#export-png');
  const png = readFileSync(await (await pngDownload).path());
  assert(png.subarray(1, 4).toString() === 'PNG' && png.length > 2000, `PNG export is a PNG (${png.length} bytes)`);
  const csvDownload = results.waitForEvent('download');
  await results.click('#export-wide');
  const wide = readFileSync(await (await csvDownload).path(), 'utf8');
  const dir = mkdtempSync(join(tmpdir(), 'startle-study-'));
  writeFileSync(join(dir, 'wide.csv'), wide);
  const out = execFileSync(binary, ['analyze', '--csv', join(dir, 'wide.csv'), '--group', 'group', '--json']).toString().trim().split('\n').pop();
  const analysed = JSON.parse(out);
  const api = (await call(server, `/api/studies/${studyId}/results`, { headers: auth })).json;
  for (const item of ['Q1', 'Q3', 'Q4', 'Q10']) {
    const a = analysed.items[item].student.t, b = api.comparison.items[item].student.t;
    assert(a === b || Math.abs(a - b) < 1e-12, `${item}: analyze on the export gives the page's t (${a} vs ${b})`);
  }
  assert(api.participants.expert === 4 && api.participants['non-expert'] === 4, 'four submitted per group');

  for (const [name, errs] of [['admin', adminErrors], ['expert', expert.errors], ['novice', novice.errors], ['results', resultErrors]])
    assert(errs.length === 0, `${name} page: no console errors, got: ${errs.join('; ')}`);
  console.log('ok - user study');
} catch (err) {
  console.error(`not ok - user study: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
  process.exitCode = 1;
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
