// Videos inside the questionnaire, in Chromium: a scenario runs on the real server; on
// /study/admin.html the operator previews the stored trial (making its video from the picker),
// adds it and its media file as the study's two videos, and asks for per-video ratings in a
// randomised order that unlock when a video has played to the end. A participant whose stored
// order is reversed watches (skipping to the end does not count), rates each video and submits;
// the exports show each answer's video, its position in that participant's order and when it was
// watched, and the results split by video.
import { assert, launchBrowser, newPage, poll, screenshot, startServer } from './support/harness.mjs';

const TOKEN = 'study-videos-operator-token-0123456789';
const auth = { Authorization: `Bearer ${TOKEN}` };

async function call(server, path, { method = 'GET', body, headers = {} } = {}) {
  const res = await fetch(server.url + path, {
    method, headers: { ...headers, ...(body !== undefined ? { 'Content-Type': 'application/json' } : {}) },
    body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* CSV */ }
  return { status: res.status, json, text, type: res.headers.get('content-type') };
}

function parseCsv(text) {
  const [header, ...rows] = text.trim().split('\n').map((l) => l.split(','));
  return rows.map((r) => Object.fromEntries(header.map((h, i) => [h, r[i] ?? ''])));
}

// Plays the block's video at 4x speed from `from` (seconds before the end, or the start) to its end.
async function play(page, video, { fromEnd } = {}) {
  await page.evaluate(async ({ video, fromEnd }) => {
    const v = document.querySelector(`.video-block[data-video="${video}"] video`);
    if (v.readyState < 1) await new Promise((ok) => v.addEventListener('loadedmetadata', ok, { once: true }));
    v.muted = true;
    v.currentTime = fromEnd === undefined ? 0 : Math.max(0, v.duration - fromEnd);
    v.playbackRate = 4;
    const ended = new Promise((ok) => v.addEventListener('ended', ok, { once: true }));
    await v.play();
    await ended;
  }, { video, fromEnd });
}

let server, browser;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`] });
  browser = await launchBrowser();

  // --- a stored trial to show ---
  const run = await call(server, '/api/scenarios/dog_bark/run', { method: 'POST', headers: auth, body: { seed: 3 } });
  assert(run.status === 202, `scenario run answered ${run.status}: ${run.text}`);
  const trialId = run.json.trial_id;
  await poll(`trial ${trialId} done`, async () => {
    const t = await call(server, `/api/trials/${trialId}`);
    if (t.status === 200 && ['aborted', 'interrupted'].includes(t.json.status)) throw new Error(`trial ${t.json.status}`);
    return t.status === 200 && t.json.status === 'done';
  }, 120000);

  // --- operator: preview (making the video from the picker), add, options, create ---
  const { page: admin, errors: adminErrors } = await newPage(browser, { width: 1280, height: 1100 });
  await admin.goto(`${server.url}/study/admin.html#token=${TOKEN}`);
  const row = `.trial-row[data-trial="${trialId}"]`;
  await admin.waitForSelector(row);
  await admin.click(`${row} .preview-button`);
  await admin.click(`${row} .make-video`);  // the trial has no video yet: the picker offers to make it
  await admin.waitForFunction((sel) => {
    const v = document.querySelector(`${sel} video.preview`);
    return v && v.readyState >= 1 && v.duration > 1;
  }, row, { timeout: 240000 });
  const media = (await call(server, `/api/trials/${trialId}/video`)).json.media;
  assert(media && media.startsWith(`/api/trials/${trialId}/media/`), `the trial's video is a media file (${media})`);
  await admin.click(`${row} .add-button`);
  await admin.fill('#video-other', media);
  await admin.click('#video-other-add');
  await admin.fill('.picked-video:nth-child(2) input', 'Reaction 2 (file)');
  await admin.fill('#study-title', 'Per-video ratings (browser test)');
  await admin.selectOption('#instrument', 'startle_fear_module');
  await admin.selectOption('#ratings', 'per_video');
  await admin.check('#randomize-videos');
  assert(await admin.isChecked('#require-watched'), 'items unlock after watching by default');
  await screenshot(admin, 'study-videos-admin');
  await admin.click('#create button[type=submit]');
  await admin.waitForSelector('.study[data-study]');
  const studyId = await admin.getAttribute('.study[data-study]', 'data-study');
  const study = (await call(server, `/api/studies/${studyId}`, { headers: auth })).json;
  assert(JSON.stringify(study.definition.videos) === JSON.stringify([{ title: 'Reaction 1', trial: trialId }, { title: 'Reaction 2 (file)', url: media }]),
    `the study's videos (${JSON.stringify(study.definition.videos)})`);
  const o = study.definition.options;
  assert(o.ratings === 'per_video' && o.randomize_video_order && o.require_watched, `options stored (${JSON.stringify(o)})`);

  // --- each participant's video order is drawn once and kept ---
  const made = await call(server, `/api/studies/${studyId}/participants`, { method: 'POST', headers: auth, body: { group: 'expert', count: 20 } });
  assert(made.status === 201, `links made (${made.status})`);
  const orders = [];
  for (const p of made.json.participants) {
    const a = (await call(server, `/api/participant/${p.token}`)).json.videos.map((v) => v.index);
    const b = (await call(server, `/api/participant/${p.token}`)).json.videos.map((v) => v.index);
    assert(a.join() === b.join(), 'the order is stored, not redrawn');
    orders.push({ p, order: a.join() });
  }
  assert(orders.some((x) => x.order === '0,1') && orders.some((x) => x.order === '1,0'), `both orders drawn (${orders.map((x) => x.order)})`);
  const participant = orders.find((x) => x.order === '1,0').p;
  const view = (await call(server, `/api/participant/${participant.token}`)).json;
  for (const v of view.videos) {
    const file = await fetch(server.url + v.url, { headers: { Range: 'bytes=0-99' } });
    assert(file.status === 206 && file.headers.get('content-type').startsWith('video/'), `video ${v.index} plays from ${v.url} (${file.status})`);
  }

  // --- the participant: reversed order, locked items, watching, per-video ratings ---
  const { page, errors } = await newPage(browser, { width: 1100, height: 1200 });
  await page.goto(new URL(participant.link, server.url).href);
  await page.click('#consent-button');
  await page.waitForSelector('#survey:not(.hidden)');
  const blocks = await page.$$eval('.video-block', (bs) => bs.map((b) => b.dataset.video));
  assert(blocks.join() === '1,0', `videos shown in the participant's order (${blocks})`);
  const disabled = await page.$$eval('.video-block input[type=radio]', (is) => is.filter((i) => i.disabled).length);
  assert(disabled === 2 * 10 * 5, `every item locked before watching (${disabled} disabled)`);
  const early = await call(server, `/api/participant/${participant.token}/answers`, { method: 'POST', body: { item: 'Q1', value: 3, video: 1 } });
  assert(early.status === 422 && early.json.error.includes('to the end'), `answer before watching refused (${early.status} ${early.text})`);
  await screenshot(page, 'study-videos-locked');

  // Skipping to the end is not watching.
  await play(page, 1, { fromEnd: 0.3 });
  await page.waitForFunction(() => document.querySelector('.video-block[data-video="1"] .watched-note').textContent.includes('whole video'));
  assert(await page.isDisabled('.video-block[data-video="1"] input[name="Q1"][value="3"]'), 'still locked after skipping to the end');
  const ratings = { 1: { Q1: 4, Q2: 2, Q3: 5, Q4: 4, Q5: 4, Q6: 3, Q7: 4, Q8: 3, Q9: 3, Q10: 3 },
    0: { Q1: 2, Q2: 4, Q3: 1, Q4: 2, Q5: 2, Q6: 3, Q7: 2, Q8: 1, Q9: 5, Q10: 1 } };
  for (const video of [1, 0]) {
    const watched = page.waitForResponse((r) => r.url().endsWith(`/videos/${video}/watched`) && r.request().method() === 'POST');
    await play(page, video);
    assert((await watched).status() === 200, `video ${video} reported watched`);
    await page.waitForSelector(`.video-block[data-video="${video}"] .video[data-watched="true"]`);
    for (const [item, value] of Object.entries(ratings[video])) {
      const saved = page.waitForResponse((r) => r.url().endsWith('/answers') && r.request().method() === 'POST');
      await page.check(`.video-block[data-video="${video}"] input[name="${item}"][value="${value}"]`);
      const res = await saved;
      assert(res.status() === 201, `answer ${item} of video ${video} saved (${res.status()})`);
      assert(JSON.parse(res.request().postData()).video === video, 'the answer names its video');
    }
  }
  await screenshot(page, 'study-videos-rated');
  await page.click('#submit');
  await page.waitForSelector('#thanks:not(.hidden)');

  // --- exports: each answer's video, its position in this participant's order, watched ---
  const long = parseCsv((await call(server, `/api/studies/${studyId}/export?format=long`, { headers: auth })).text);
  const mine = long.filter((r) => r.participant === String(participant.id));
  assert(mine.length === 20, `20 answer rows for the participant (${mine.length})`);
  for (const r of mine) {
    const video = Number(r.video_index);
    assert(Number(r.value) === ratings[video][r.item], `${r.item} of video ${video}: ${r.value}`);
    assert(r.video_position === (video === 1 ? '1' : '2'), `video ${video} was at position ${r.video_position}`);
    assert(r.video_id === (video === 0 ? `trial:${trialId}` : media), `video ${video} id ${r.video_id}`);
    assert(/^\d{4}-\d\d-\d\dT/.test(r.video_watched_at), `video ${video} watched at ${r.video_watched_at}`);
  }
  const json = (await call(server, `/api/studies/${studyId}/export?format=json`, { headers: auth })).json;
  const record = json.participants.find((p) => p.participant === participant.id);
  assert(record.videos.map((v) => `${v.index}@${v.position}`).join() === '1@1,0@2', `JSON order ${JSON.stringify(record.videos)}`);
  assert(record.videos.every((v) => v.watched_at), 'JSON export: both watched');
  const wide = parseCsv((await call(server, `/api/studies/${studyId}/export?format=wide&video=1&include_incomplete=1`, { headers: auth })).text);
  const wideRow = wide.find((r) => r.participant === String(participant.id));
  assert(wideRow.watched === '1' && wideRow.video_position === '1' && wideRow.Q3 === '5', `wide export of video 2 (${JSON.stringify(wideRow)})`);
  const others = wide.filter((r) => r.participant !== String(participant.id));
  assert(others.length === 19 && others.every((r) => r.watched === '0' && r.Q1 === ''), 'the others watched and rated nothing');

  // --- results split by video (page and API) ---
  const byVideo = (await call(server, `/api/studies/${studyId}/results?video=0`, { headers: auth })).json;
  assert(byVideo.video === 0 && byVideo.items.Q9.groups.expert.mean === 5, `results of video 1 (${JSON.stringify(byVideo.items.Q9)})`);
  const pooled = (await call(server, `/api/studies/${studyId}/results`, { headers: auth })).json;
  assert(pooled.video === null && pooled.items.Q9.groups.expert.mean === 4, `pooled results are the participant's mean (${pooled.items.Q9.groups.expert.mean})`);
  assert(pooled.videos.length === 2 && pooled.videos.every((v) => v.watched_by === 1), `videos listed with watchers (${JSON.stringify(pooled.videos)})`);
  const { page: results, errors: resultErrors } = await newPage(browser, { width: 1280, height: 900 });
  await results.goto(`${server.url}/study/results.html?study=${studyId}#token=${TOKEN}`);
  await results.waitForSelector('#content:not(.hidden)');
  assert(await results.isVisible('#video-choice'), 'the results page offers the video choice');
  const q9 = () => results.$eval('#results-table tr[data-item="Q9"] td:nth-child(3)', (td) => td.textContent);
  assert((await q9()).startsWith('4.000'), `pooled Q9 on the page (${await q9()})`);
  await results.selectOption('#video-select', '1');
  await results.waitForFunction(() => document.querySelector('#results-table tr[data-item="Q9"] td:nth-child(3)').textContent.startsWith('3.000'));
  await screenshot(results, 'study-videos-results');

  for (const [name, errs] of [['admin', adminErrors], ['participant', errors], ['results', resultErrors]])
    assert(errs.length === 0, `${name} page: no console errors, got: ${errs.join('; ')}`);
  console.log('ok - study videos: picked with a preview, per-video ratings in a stored random order, watched, exported');
} catch (err) {
  console.error(`not ok - study videos: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
  process.exitCode = 1;
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
