// Trial video end to end: a default scenario runs on the real server, its video is made in the
// background after Done (video.capture = always) and again when the operator requests it
// (POST /api/trials/{id}/video → 202), the file downloads with
// byte ranges, and headless Chromium plays it in a <video> element to `ended` with its duration
// within 5 % of the trial's and a decoded audio track. Then a survey video of two trials with
// title cards, and the routes' 4xx answers.
import { execFileSync } from 'node:child_process';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { assert, binary, launchBrowser, newPage, poll, screenshot, startServer } from './support/harness.mjs';

const TOKEN = 'video-test-operator-token-0123456789';
const auth = { Authorization: `Bearer ${TOKEN}` };
const SCENARIO = 'dog_bark';

async function call(server, path, { method = 'GET', body, headers = {} } = {}) {
  const res = await fetch(server.url + path, {
    method, headers: { ...headers, ...(body !== undefined ? { 'Content-Type': 'application/json' } : {}) },
    body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: res.status, json, text, headers: res.headers };
}

// Runs the scenario on the server's fear module; the trial's id once it is stored as done.
// A build whose `serve` has no fear module wired in (503) gets the same trial from
// `startle make-video --scenario` (SimRobot + the shipped models, recorded into the server's data
// directory); `automatic` then says the server's own always-capture cannot be checked.
async function runScenario(server) {
  const run = await call(server, `/api/scenarios/${SCENARIO}/run`, { method: 'POST', headers: auth, body: { seed: 3 } });
  if (run.status === 503) {
    console.log(`# serve answered 503 (${run.json?.error}): trial made by startle make-video --scenario ${SCENARIO}`);
    const out = execFileSync(binary, ['make-video', '--scenario', SCENARIO, '--seed', '3', '--data-dir', server.dataDir, '--json'],
      { env: process.env, maxBuffer: 1 << 24 }).toString().trim().split('\n');
    return { id: JSON.parse(out[out.length - 1]).trial_id, automatic: false };
  }
  assert(run.status === 202, `scenario run answered ${run.status}: ${run.text}`);
  const id = run.json.trial_id;
  await poll(`trial ${id} done`, async () => {
    const t = await call(server, `/api/trials/${id}`);
    if (t.status === 200 && ['aborted', 'interrupted'].includes(t.json.status)) throw new Error(`trial ${t.json.status}: ${t.json.abort_reason}`);
    return t.status === 200 && t.json.status === 'done';
  }, 120000);
  return { id, automatic: true };
}

// Plays `src` in a <video> in the page (started by a real click, so sound is allowed) and
// reports what Chromium saw once it ended.
async function playToEnd(page, src, timeoutMs) {
  await page.evaluate((url) => {
    document.body.innerHTML = '<button id="play">play</button><video id="v" preload="auto" controls width="640" height="480"></video>';
    const v = document.getElementById('v');
    window.videoState = { ended: false, error: null, peak: 0 };
    v.addEventListener('ended', () => { window.videoState.ended = true; });
    v.addEventListener('error', () => { window.videoState.error = v.error ? v.error.code + ' ' + v.error.message : 'error'; });
    v.src = url;
    document.getElementById('play').addEventListener('click', () => {
      // The element's sound through an analyser: proof that the audio track decodes to sound.
      const ctx = new AudioContext();
      const analyser = ctx.createAnalyser();
      ctx.createMediaElementSource(v).connect(analyser);
      analyser.connect(ctx.destination);
      const buf = new Float32Array(analyser.fftSize);
      const tick = () => {
        analyser.getFloatTimeDomainData(buf);
        for (const x of buf) window.videoState.peak = Math.max(window.videoState.peak, Math.abs(x));
        if (!window.videoState.ended) setTimeout(tick, 20);
      };
      ctx.resume().then(() => { tick(); return v.play(); }).catch((e) => { window.videoState.error = String(e); });
    });
  }, src);
  await page.waitForFunction(() => document.getElementById('v').readyState >= 1 || window.videoState.error, null, { timeout: 30000 });
  await page.click('#play');
  await page.waitForFunction(() => window.videoState.ended || window.videoState.error, null, { timeout: timeoutMs });
  return page.evaluate(() => {
    const v = document.getElementById('v');
    return { ...window.videoState, duration: v.duration, width: v.videoWidth, height: v.videoHeight,
      audioBytes: v.webkitAudioDecodedByteCount, videoBytes: v.webkitVideoDecodedByteCount,
      canPlayWebm: v.canPlayType('video/webm; codecs="vp9, opus"') };
  });
}

function ffprobe(file) {
  return JSON.parse(execFileSync('ffprobe', ['-v', 'error', '-show_streams', '-show_format', '-of', 'json', file]).toString());
}

let server, browser;
try {
  server = await startServer({ extraArgs: ['--set', `server.operator_token=${TOKEN}`, '--set', 'video.capture=always'] });
  browser = await launchBrowser();

  const { id, automatic: onServer } = await runScenario(server);
  const trial = (await call(server, `/api/trials/${id}`)).json;
  const trialDuration = trial.timings_ms.total_ms / 1000;
  assert(trialDuration > 1, `trial duration ${trialDuration} s`);

  // --- the routes' answers to bad requests ---
  assert((await call(server, `/api/trials/${id}/video`, { method: 'POST' })).status === 401, 'POST without the token is 401');
  assert((await call(server, '/api/trials/no-such-trial/video', { method: 'POST', headers: auth })).status === 404, 'unknown trial is 404');
  assert((await call(server, '/api/trials/no-such-trial/video')).status === 404, 'status of an unknown trial is 404');
  assert((await call(server, '/api/survey-videos', { method: 'POST', headers: auth, body: { trials: [] } })).status === 400, 'empty survey is 400');
  assert((await call(server, '/api/survey-videos', { method: 'POST', headers: auth, body: { trials: ['nope'] } })).status === 404, 'survey of an unknown trial is 404');
  assert((await call(server, '/api/survey-videos', { method: 'POST', headers: auth, body: { trials: [id], extra: 1 } })).status === 400, 'unknown field is 400');
  assert((await call(server, '/api/survey-videos/sv-000000000000')).status === 404, 'unknown survey video is 404');

  // --- the trial video: made by itself (video.capture = always), and again on request ---
  const waitForVideo = () => poll('the trial video', async () => {
    const s = (await call(server, `/api/trials/${id}/video`)).json;
    if (s.status === 'failed') throw new Error(`video failed: ${s.error}`);
    return s.status === 'done' ? s : null;
  }, 180000);
  if (onServer) {
    const automatic = await waitForVideo();
    assert(Math.abs(automatic.duration_s - trialDuration) < 0.1, `automatic video of ${automatic.duration_s} s`);
  }
  const started = Date.now();
  const req = await call(server, `/api/trials/${id}/video`, { method: 'POST', headers: auth });
  assert(req.status === 202, `video request answered ${req.status}: ${req.text}`);
  assert(['queued', 'encoding'].includes(req.json.status), `request status ${req.json.status}`);
  const status = await waitForVideo();
  const encodeWall = (Date.now() - started) / 1000;
  const mediaUrl = server.url + status.media;
  const media = (await call(server, `/api/trials/${id}/media`)).json.media;
  assert(media.some((m) => m.kind === 'video' && m.name === 'video.webm'), 'the video is one of the trial media');

  const range = await fetch(mediaUrl, { headers: { Range: 'bytes=0-99' } });
  assert(range.status === 206, `range request answered ${range.status}`);
  assert((await range.arrayBuffer()).byteLength === 100, 'range body has 100 bytes');
  const whole = Buffer.from(await (await fetch(mediaUrl)).arrayBuffer());
  const file = join(server.dataDir, 'downloaded.webm');
  writeFileSync(file, whole);
  const probe = ffprobe(file);
  const audioStreams = probe.streams.filter((s) => s.codec_type === 'audio');
  assert(probe.streams.some((s) => s.codec_type === 'video' && s.codec_name === 'vp9'), 'a VP9 video stream');
  assert(audioStreams.length === 1 && audioStreams[0].codec_name === 'opus', 'an Opus audio stream');

  const { page, errors } = await newPage(browser);
  const failed = [];
  page.on('response', (r) => { if (r.status() >= 400) failed.push(`${r.status()} ${r.url()}`); });
  // A bare page of the server's origin (the dashboard may not be built); no favicon there.
  await page.route('**/favicon.ico', (r) => r.fulfill({ status: 204, body: '' }));
  await page.goto(`${server.url}/api/health`);
  const played = await playToEnd(page, mediaUrl, (trialDuration + 30) * 1000);
  await screenshot(page, 'video-trial-ended');
  assert(!played.error, `the video played without error (${played.error})`);
  assert(played.ended, 'the <video> reached ended');
  const rel = Math.abs(played.duration - trialDuration) / trialDuration;
  assert(rel <= 0.05, `video ${played.duration} s vs trial ${trialDuration} s (${(100 * rel).toFixed(1)} %)`);
  assert(played.width === 640 && played.height === 480, `video size ${played.width}x${played.height}`);
  assert(played.audioBytes > 0, `Chromium decoded the audio track (${played.audioBytes} bytes)`);
  assert(played.peak > 0.01, `the audio track is not silent (peak ${played.peak})`);

  // --- a survey video: two trials, a title card each ---
  const survey = await call(server, '/api/survey-videos', { method: 'POST', headers: auth,
    body: { trials: [id, id], titles: ['Video 1: a dog barks', 'Video 2: again'] } });
  assert(survey.status === 202, `survey video request answered ${survey.status}: ${survey.text}`);
  const sv = await poll('the survey video', async () => {
    const s = (await call(server, `/api/survey-videos/${survey.json.id}`)).json;
    if (s.status === 'failed') throw new Error(`survey video failed: ${s.error}`);
    return s.status === 'done' ? s : null;
  }, 240000);
  const expected = 2 * 2.5 + 2 * trialDuration;
  const meta = await page.evaluate(async (url) => {
    const v = document.createElement('video');
    v.preload = 'metadata';
    v.src = url;
    await new Promise((ok, bad) => { v.onloadedmetadata = ok; v.onerror = () => bad(new Error('survey video failed to load')); });
    return { duration: v.duration };
  }, server.url + sv.file);
  assert(Math.abs(meta.duration - expected) / expected <= 0.05, `survey video ${meta.duration} s vs ${expected} s`);
  assert(errors.length === 0, `no console errors: ${errors.join('; ')} (failed: ${failed.join(', ')})`);

  console.log(JSON.stringify({ trial: id, trial_duration_s: trialDuration, video_duration_s: played.duration,
    encode_s: status.encode_s, request_to_done_s: encodeWall, audio_decoded_bytes: played.audioBytes,
    audio_peak: played.peak, sound: status.sound, speech: status.speech, survey_duration_s: meta.duration }));
  console.log('ok - trial video plays in Chromium with audio; survey video with title cards');
} catch (err) {
  console.error(`not ok - video: ${err.stack ?? err}`);
  if (server) console.error(`server log:\n${server.log()}`);
  process.exitCode = 1;
} finally {
  if (browser) await browser.close();
  if (server) await server.stop();
}
