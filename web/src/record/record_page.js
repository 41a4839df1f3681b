// The Record page: pick a video file or record from the webcam, extract arm landmarks in the
// browser, review and trim, store the accepted demonstration, and retrain a class (operator).
import { Rest, ApiError } from '../dash/rest.js';
import { clearToken, getToken, onTokenChange, setToken, takeTokenFromHash } from '../dash/token.js';
import { PoseExtractor, webgl2Problem } from './pose_extractor.js';
import { ReviewView, neverSeen, personFrames, setMinVisibility } from './review_view.js';
import { WebcamRecorder, showFile } from './video_source.js';

const $ = (id) => document.getElementById(id);
const rest = new Rest(getToken);
const extractor = new PoseExtractor();
const video = $('video');
const review = new ReviewView({ plot: $('trajectory'), stick: $('stick'), start: $('trim-start'), end: $('trim-end'),
  frame: $('frame-slider'), startValue: $('trim-start-value'), endValue: $('trim-end-value'),
  frameValue: $('frame-value'), measures: $('measures') });
let clip = null;       // {fps, frames, source}
let sourceName = '';
let webcam = null;
let busy = false;

function state(el, text, kind = '') {
  el.textContent = text;
  el.className = `state ${kind}`;
}

function errorText(err) {
  if (err instanceof ApiError) {
    const detail = err.detail && typeof err.detail === 'object' ? ` (${JSON.stringify(err.detail)})` : '';
    return `${err.message}${detail}`;
  }
  return String(err.message ?? err);
}

// ---- operator token ----
function showToken() {
  const signed = !!getToken();
  $('token-state').textContent = signed ? 'operator' : 'read-only';
  $('token-form').hidden = signed;
  for (const el of document.querySelectorAll('.op')) el.disabled = !signed || (el.id === 'accept' && !acceptable());
}
$('token-form').addEventListener('submit', async (e) => {
  e.preventDefault();
  if (!(await setToken($('token-input').value.trim()))) alert('the server did not accept this token');
});
onTokenChange(showToken);

// ---- classes ----
async function loadClasses() {
  const { config } = await rest.get('/api/config');
  const classes = config?.motion?.classes ?? [];
  for (const sel of [$('fear-class'), $('retrain-class')])
    sel.innerHTML = classes.map((c) => `<option value="${c}">${c.replaceAll('_', ' ')}</option>`).join('');
}

// ---- extraction ----
async function extract(name) {
  if (busy) return;
  busy = true;
  clip = null;
  $('review-panel').hidden = true;
  state($('store-state'), '');
  const fps = Number($('fps').value) || 15;
  const complexity = Number($('model').value);
  const progress = $('extract-progress');
  progress.value = 0;
  try {
    state($('extract-state'), 'loading MediaPipe Pose (the first frame can take 10–20 s without a GPU)…');
    const t0 = performance.now();
    const result = await extractor.extract(video, fps, complexity, (done, total) => {
      progress.value = done / total;
      state($('extract-state'), `frame ${done} of ${total} (${((performance.now() - t0) / 1000).toFixed(1)} s)`);
    });
    const people = personFrames(result.frames);
    if (people < 2) {
      state($('extract-state'), `No person found: MediaPipe Pose saw a person in ${people === 0 ? 'none' : 'only one'} of the `
        + `${result.frames.length} frames. Nothing was stored; use a video with the upper body in view.`, 'bad');
      return;
    }
    clip = { fps, frames: result.frames, source: name };
    state($('extract-state'), `${result.frames.length} frames at ${fps} fps, a person in ${people}; review below`, 'good');
    $('review-panel').hidden = false;
    review.show(clip);
    showToken();
  } catch (err) {
    state($('extract-state'), `Landmark extraction failed: ${errorText(err)}`, 'bad');
  } finally {
    busy = false;
  }
}

$('video-file').addEventListener('change', async () => {
  const file = $('video-file').files[0];
  if (!file) return;
  sourceName = file.name;
  showFile(video, file);
  await extract(sourceName);
});

// ---- webcam ----
$('camera-start').addEventListener('click', async () => {
  try {
    webcam = new WebcamRecorder(video);
    await webcam.start();
    $('camera-go').disabled = false;
    state($('extract-state'), 'camera on: press go, react to the sound, then stop');
  } catch (err) {
    state($('extract-state'), `No camera: ${errorText(err)}`, 'bad');
  }
});
$('camera-go').addEventListener('click', () => {
  webcam.go($('startle-sound').checked);
  $('camera-go').disabled = true;
  $('camera-stop').disabled = false;
  state($('extract-state'), 'recording…');
});
$('camera-stop').addEventListener('click', async () => {
  $('camera-stop').disabled = true;
  const blob = await webcam.stop();
  sourceName = `webcam-${new Date().toISOString().replace(/[:.]/g, '-')}.webm`;
  showFile(video, blob);
  await extract(sourceName);
});

// ---- review, accept, discard ----
$('min-visibility').addEventListener('input', () => {
  setMinVisibility(Math.min(1, Math.max(0, Number($('min-visibility').value) || 0)));
  review.render();
  showToken();
});
for (const id of ['trim-start', 'trim-end', 'frame-slider']) $(id).addEventListener('input', () => { review.render(); showToken(); });

function acceptable() {
  if (!clip) return false;
  const { start, end } = review.trim();
  const part = clip.frames.slice(start, end);
  return personFrames(part) >= 2 && neverSeen(part).length === 0;
}

$('accept').addEventListener('click', async () => {
  if (!clip) return;
  $('accept').disabled = true;
  try {
    const stored = await rest.post('/api/motion/demonstrations', {
      fear_class: $('fear-class').value, subject: $('subject').value.trim(), fps: clip.fps,
      landmark_ids: [11, 12, 13, 14, 15, 16], frames: clip.frames, trim: review.trim(), source: clip.source,
      min_visibility: Math.min(1, Math.max(0, Number($('min-visibility').value) || 0)) });
    state($('store-state'), `stored ${stored.id} (${stored.frames} frames, ${stored.duration_s.toFixed(2)} s)`, 'good');
    clip = null;
    $('review-panel').dataset.stored = stored.id;
    await loadDemos();
  } catch (err) {
    state($('store-state'), `Not stored: ${errorText(err)}`, 'bad');
    $('accept').disabled = false;
  }
});
$('discard').addEventListener('click', () => {
  clip = null;
  $('review-panel').hidden = true;
  state($('extract-state'), 'discarded');
});

// ---- dataset ----
async function loadDemos() {
  const { demonstrations } = await rest.get('/api/motion/demonstrations');
  const body = $('demos').querySelector('tbody');
  body.innerHTML = '';
  for (const d of demonstrations) {
    const tr = document.createElement('tr');
    for (const v of [d.id, d.fear_class, d.subject, d.frames, d.duration_s.toFixed(2)]) {
      const td = document.createElement('td');
      td.textContent = String(v);
      tr.append(td);
    }
    const td = document.createElement('td');
    const del = document.createElement('button');
    del.textContent = 'delete';
    del.className = 'op';
    del.disabled = !getToken();
    del.addEventListener('click', async () => {
      if (!confirm(`delete ${d.id}?`)) return;
      await rest.request(`/api/motion/demonstrations/${encodeURIComponent(d.id)}`, { method: 'DELETE' });
      await loadDemos();
    });
    td.append(del);
    tr.append(td);
    body.append(tr);
  }
  if (!demonstrations.length) body.innerHTML = '<tr><td colspan="6">none yet</td></tr>';
}

// ---- retraining ----
$('retrain').addEventListener('click', async () => {
  const out = $('retrain-state');
  try {
    const job = await rest.post('/api/motion/retrain', { fear_class: $('retrain-class').value,
      epochs: Number($('retrain-epochs').value), max_seconds: Number($('retrain-seconds').value) });
    $('retrain').disabled = true;
    state(out, `job ${job.id}: ${job.data.synthetic} synthetic + ${job.data.recorded} recorded demonstrations`);
    await followJob(job.id);
  } catch (err) {
    state(out, `Retraining not started: ${errorText(err)}`, 'bad');
  } finally {
    showToken();
  }
});

async function followJob(id) {
  const out = $('retrain-state');
  for (;;) {
    const job = await rest.get(`/api/motion/retrain/${encodeURIComponent(id)}`);
    $('retrain-progress').value = job.progress;
    const last = job.epochs?.[job.epochs.length - 1];
    const nll = last ? `, validation NLL ${last.validation_nll.toFixed(3)}` : '';
    if (!job.done) state(out, `${job.status}: epoch ${job.epoch} of ${job.params.epochs}${nll}`);
    else {
      const e = job.eval ? ` realism ${job.eval.realism_ratio.toFixed(2)}, diversity ${job.eval.diversity_ratio.toFixed(2)}.` : '';
      if (job.status === 'swapped') state(out, `Passed eval and swapped in.${e} Old network kept as ${job.previous_file ?? '(none)'}; restart the server to use it.`, 'good');
      else if (job.status === 'rejected') state(out, `Eval failed (${job.gate_failures.join('; ')}):${e} The old network stays.`, 'bad');
      else state(out, `Failed: ${job.error}`, 'bad');
      return;
    }
    await new Promise((r) => setTimeout(r, 1000));
  }
}

// ---- start ----
const problem = webgl2Problem();
if (problem) {
  $('webgl-error').textContent = problem;
  $('webgl-error').hidden = false;
  for (const id of ['video-file', 'camera-start']) $(id).disabled = true;
}
const hashToken = takeTokenFromHash();
if (hashToken && !(await setToken(hashToken))) clearToken();
showToken();
try {
  await loadClasses();
  await loadDemos();
} catch (err) {
  state($('extract-state'), `server: ${errorText(err)}`, 'bad');
}
document.body.dataset.ready = '1';
