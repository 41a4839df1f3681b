// The participant page: consent, the study's videos (replayable), the items (each answer is
// saved as soon as it is given; a change is stored as a new row), an optional comment, submit,
// thank-you. The participant's token comes from the link's fragment (#t=…), which browsers
// never send to servers or in Referer headers.
import { api, el } from './api.js';

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.hash.slice(1)).get('t') || '';
const base = `/api/participant/${encodeURIComponent(token)}`;
let view = null;
let commentSent = '';

function show(section) {
  for (const id of ['consent', 'survey', 'thanks']) $(id).classList.toggle('hidden', id !== section);
}

function setStatus(text, isError = false) {
  $('status').textContent = text;
  $('status').className = isError ? 'error' : 'muted';
}

function renderItems() {
  const form = $('items');
  form.replaceChildren();
  const { min, max } = view.scale;
  view.items.forEach((item, index) => {
    const saved = el('span', { class: 'saved', 'aria-live': 'polite' });
    const points = [];
    for (let v = min; v <= max; v++) {
      const input = el('input', { type: 'radio', name: item.id, value: String(v), id: `${item.id}-${v}` });
      if (view.answers[item.id] === v) input.checked = true;
      input.addEventListener('change', () => saveAnswer(item.id, v, saved, fieldset));
      points.push(el('label', { class: 'point', for: `${item.id}-${v}` }, input, String(v),
        item.anchors[String(v)] ? el('span', { class: 'muted' }, item.anchors[String(v)]) : null));
    }
    const fieldset = el('fieldset', { class: 'item', 'data-item': item.id },
      el('legend', {}, `${index + 1}. ${item.text}`, item.required ? '' : ' (optional)'),
      el('div', { class: 'scale' }, points), saved);
    form.append(fieldset);
  });
  $('scale-help').textContent = `Rate each item from ${min} to ${max}. Your answers are saved as you go; you can change them until you submit.`;
}

async function saveAnswer(item, value, saved, fieldset) {
  saved.textContent = 'saving…';
  try {
    await api(`${base}/answers`, { method: 'POST', body: { item, value } });
    view.answers[item] = value;
    saved.textContent = 'saved';
    fieldset.classList.remove('missing');
  } catch (err) {
    saved.textContent = '';
    $('submit-error').textContent = `Could not save the answer: ${err.message}`;
  }
}

function renderVideos() {
  const box = $('videos');
  box.replaceChildren();
  $('videos-card').classList.toggle('hidden', view.videos.length === 0);
  view.videos.forEach((v, i) => {
    // A stored video deleted since the study was made has no url: say so, not a dead player.
    box.append(el('div', { class: 'video' },
      el('h3', {}, v.title || `Video ${i + 1}`),
      v.url ? el('video', { src: v.url, controls: true, preload: 'metadata', playsinline: true })
        : el('p', { class: 'error' }, 'This video is not available. Please tell the experimenter.')));
  });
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
  const missing = view.items.filter((i) => i.required && view.answers[i.id] === undefined);
  for (const f of document.querySelectorAll('fieldset.item'))
    f.classList.toggle('missing', missing.some((i) => i.id === f.dataset.item));
  if (missing.length) {
    $('submit-error').textContent = `Please answer every required question (${missing.length} left).`;
    document.querySelector('fieldset.item.missing')?.scrollIntoView({ behavior: 'smooth', block: 'center' });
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
  renderVideos();
  renderItems();
  show('survey');
}

start();
