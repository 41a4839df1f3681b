// The participant page: consent, the study's videos in this participant's order, the items
// (each answer is saved as soon as it is given; a change is stored as a new row), an optional
// comment, submit, thank-you. Rated once, the items follow all videos; rated per video, each
// video has its own items. With `require_watched`, items unlock when their video (rated once:
// every video) has played to the end, which is reported to the server and stored. The token
// comes from the link's fragment (#t=…), which browsers never send to servers or in Referer
// headers.
import { api, el } from './api.js';

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.hash.slice(1)).get('t') || '';
const base = `/api/participant/${encodeURIComponent(token)}`;
let view = null;
let commentSent = '';
const forms = [];  // [{video: index | null, form, lockNote}]

function show(section) {
  for (const id of ['consent', 'survey', 'thanks']) $(id).classList.toggle('hidden', id !== section);
}

function setStatus(text, isError = false) {
  $('status').textContent = text;
  $('status').className = isError ? 'error' : 'muted';
}

const perVideo = () => view.options.ratings === 'per_video';

function answersFor(video) {
  if (video === null) return view.answers;
  return (view.video_answers[String(video)] ??= {});
}

// Unlocked when nothing has to be watched first, or its video (rated once: every video) was.
function unlocked(video) {
  if (!view.options.require_watched) return true;
  return video === null ? view.videos.every((v) => v.watched) : view.videos.some((v) => v.index === video && v.watched);
}

function updateLocks() {
  for (const { video, form, lockNote } of forms) {
    const open = unlocked(video);
    for (const input of form.querySelectorAll('input')) input.disabled = !open;
    form.closest('.video-block, .card')?.classList.toggle('locked', !open);
    lockNote.classList.toggle('hidden', open);
  }
}

// One form of the items (radio names are per form, so each video's form can reuse item ids).
function itemForm(video) {
  const { min, max } = view.scale;
  const form = el('form', { class: 'items', novalidate: true, 'data-video': video === null ? '' : String(video) });
  if (video === null) form.id = 'items';
  const suffix = video === null ? '' : `-v${video}`;
  view.items.forEach((item, index) => {
    const saved = el('span', { class: 'saved', 'aria-live': 'polite' });
    const points = [];
    for (let v = min; v <= max; v++) {
      const id = `${item.id}${suffix}-${v}`;
      const input = el('input', { type: 'radio', name: item.id, value: String(v), id });
      if (answersFor(video)[item.id] === v) input.checked = true;
      input.addEventListener('change', () => saveAnswer(video, item.id, v, saved, fieldset));
      points.push(el('label', { class: 'point', for: id }, input, String(v),
        item.anchors[String(v)] ? el('span', { class: 'muted' }, item.anchors[String(v)]) : null));
    }
    const fieldset = el('fieldset', { class: 'item', 'data-item': item.id, 'data-video': video === null ? '' : String(video) },
      el('legend', {}, `${index + 1}. ${item.text}`, item.required ? '' : ' (optional)'),
      el('div', { class: 'scale' }, points), saved);
    form.append(fieldset);
  });
  const lockNote = el('p', { class: 'lock-note hidden' },
    video === null ? 'Watch every video to the end to unlock the questions.' : 'Watch this video to the end to unlock its questions.');
  forms.push({ video, form, lockNote });
  return [lockNote, form];
}

async function saveAnswer(video, item, value, saved, fieldset) {
  saved.textContent = 'saving…';
  try {
    await api(`${base}/answers`, { method: 'POST', body: video === null ? { item, value } : { item, value, video } });
    answersFor(video)[item] = value;
    saved.textContent = 'saved';
    fieldset.classList.remove('missing');
  } catch (err) {
    saved.textContent = '';
    $('submit-error').textContent = `Could not save the answer: ${err.message}`;
  }
}

// Watched = played to the end with (nearly) all of it actually played, not skipped to the end.
function playedFraction(player) {
  if (!Number.isFinite(player.duration) || player.duration <= 0) return 1;
  let played = 0;
  for (let i = 0; i < player.played.length; i++) played += player.played.end(i) - player.played.start(i);
  return played / player.duration;
}

function videoPlayer(v, number) {
  const box = el('div', { class: 'video', 'data-index': String(v.index), 'data-position': String(v.position) },
    el('h3', {}, v.title || `Video ${number}`));
  // A stored video deleted since the study was made has no url: say so, not a dead player.
  if (!v.url) {
    box.append(el('p', { class: 'error' }, 'This video is not available. Please tell the experimenter.'));
    return box;
  }
  const player = el('video', { src: v.url, controls: true, preload: 'metadata', playsinline: true });
  const note = el('p', { class: 'muted watched-note' }, v.watched ? 'Watched.' : '');
  player.addEventListener('ended', async () => {
    if (v.watched) return;
    if (playedFraction(player) < 0.95) { note.textContent = 'Please watch the whole video, without skipping ahead.'; return; }
    try {
      await api(`${base}/videos/${v.index}/watched`, { method: 'POST' });
      v.watched = true;
      box.dataset.watched = 'true';
      note.textContent = 'Watched.';
      updateLocks();
    } catch (err) { note.textContent = `Could not record that you watched it: ${err.message}`; }
  });
  if (v.watched) box.dataset.watched = 'true';
  box.append(player, note);
  return box;
}

function renderSurvey() {
  const blocks = $('blocks');
  blocks.replaceChildren();
  forms.length = 0;
  const { min, max } = view.scale;
  $('scale-help').textContent = `Rate each item from ${min} to ${max}. Your answers are saved as you go; you can change them until you submit.`;
  const n = view.videos.length;
  if (perVideo()) {
    view.videos.forEach((v, k) => {
      blocks.append(el('section', { class: 'card video-block', 'data-video': String(v.index) },
        el('h2', {}, `Video ${k + 1} of ${n}`), videoPlayer(v, k + 1), el('h3', {}, 'Questions about this video'), ...itemForm(v.index)));
    });
  } else {
    if (n) {
      blocks.append(el('section', { class: 'card', id: 'videos-card' }, el('h2', {}, 'Videos'),
        el('p', { class: 'muted' }, 'Watch each video; you can replay them at any time while answering.'),
        el('div', { id: 'videos' }, view.videos.map((v, k) => videoPlayer(v, k + 1)))));
    }
    blocks.append(el('section', { class: 'card' }, el('h2', {}, 'Questions'), ...itemForm(null)));
  }
  updateLocks();
}

// Sent on blur and again before submit: one request at a time, so that a blur caused by the
// submit click and the submit itself do not both store the same text.
let commentInFlight = null;
async function sendComment() {
  if (commentInFlight) await commentInFlight.catch(() => {});
  const text = $('comment').value.trim();
  if (!view.options.comment || !text || text === commentSent) return;
  commentInFlight = api(`${base}/comment`, { method: 'POST', body: { text } }).then(() => { commentSent = text; });
  try { await commentInFlight; } finally { commentInFlight = null; }
}

async function submit() {
  $('submit-error').textContent = '';
  const unwatched = forms.filter((f) => !unlocked(f.video));
  let missing = 0;
  for (const { video, form } of forms)
    for (const f of form.querySelectorAll('fieldset.item')) {
      const item = view.items.find((i) => i.id === f.dataset.item);
      const isMissing = item.required && answersFor(video)[item.id] === undefined;
      f.classList.toggle('missing', isMissing);
      missing += isMissing ? 1 : 0;
    }
  if (unwatched.length || missing) {
    $('submit-error').textContent = unwatched.length ? 'Please watch every video to the end and answer its questions.'
      : `Please answer every required question (${missing} left).`;
    document.querySelector('fieldset.item.missing, .locked')?.scrollIntoView({ behavior: 'smooth', block: 'center' });
    return;
  }
  $('submit').disabled = true;
  try {
    await sendComment();
    view = await api(`${base}/submit`, { method: 'POST' });
    finish();
  } catch (err) {
    $('submit-error').textContent = err.message;
    $('submit').disabled = false;
  }
}

function finish() {
  if (view.options.thank_you_text) $('thanks-text').textContent = view.options.thank_you_text;
  show('thanks');
  setStatus('');
}

async function start() {
  if (!token) { setStatus('This page needs your personal participant link.', true); return; }
  try {
    view = await api(base);
  } catch (err) {
    setStatus(err.status === 404 ? 'This participant link is not valid.' : `Could not load the questionnaire: ${err.message}`, true);
    return;
  }
  document.title = view.study.title;
  $('title').textContent = view.study.title;
  setStatus('');
  if (view.state.completed) { finish(); return; }
  $('consent-text').textContent = view.options.consent_text ||
    'You are invited to watch short videos of a robot and answer a few questions about them. Participation is voluntary and anonymous; you can stop at any time.';
  $('comment-card').classList.toggle('hidden', !view.options.comment);
  $('consent-button').addEventListener('click', async () => {
    try {
      view = await api(`${base}/consent`, { method: 'POST' });
      enterSurvey();
    } catch (err) { setStatus(err.message, true); }
  });
  $('submit').addEventListener('click', submit);
  $('comment').addEventListener('blur', () => sendComment().catch((e) => { $('submit-error').textContent = e.message; }));
  if (view.state.consented) enterSurvey(); else show('consent');
}

function enterSurvey() {
  renderSurvey();
  show('survey');
}

start();
