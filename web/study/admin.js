// The operator's study page: create a study (instrument, groups, videos, options), make
// participant links per group, see progress, open the results.
import { api, el, operatorToken, setOperatorToken } from './api.js';
import { createVideoPicker } from './video_picker.js';

const $ = (id) => document.getElementById(id);
let token = operatorToken();
let picker = null;

function linkUrl(p) { return new URL(p.link, location.origin).href; }

async function renderStudies() {
  const { studies } = await api('/api/studies', { token });
  const box = $('studies');
  box.replaceChildren();
  if (!studies.length) box.append(el('p', { class: 'muted' }, 'No studies yet.'));
  for (const s of studies.slice().reverse()) {
    const { participants } = await api(`/api/studies/${s.id}/participants`, { token });
    const list = el('ul', { class: 'links' }, participants.map((p) => el('li', { 'data-group': p.group },
      `${p.group} #${p.id} — ${p.completed_at ? 'submitted' : p.consented_at ? 'started' : 'not opened'} — `,
      el('a', { href: linkUrl(p), target: '_blank', rel: 'noreferrer', class: 'participant-link' }, linkUrl(p)))));
    const group = el('select', {}, s.definition.groups.map((g) => el('option', { value: g }, g)));
    const count = el('input', { type: 'number', min: 1, max: 500, value: 1, style: 'width:5em' });
    const add = el('button', { type: 'button', class: 'secondary', onclick: async () => {
      try {
        await api(`/api/studies/${s.id}/participants`, { method: 'POST', token, body: { group: group.value, count: Number(count.value) } });
        renderStudies();
      } catch (err) { $('status').textContent = err.message; }
    } }, 'Add links');
    box.append(el('div', { class: 'study', 'data-study': s.id },
      el('h3', {}, `#${s.id} ${s.definition.title}`),
      el('p', { class: 'muted' }, `${s.instrument.title} v${s.instrument.version} · groups: ${s.definition.groups.join(', ')} · ${s.participants} links, ${s.completed} submitted · `,
        el('a', { href: `results.html?study=${s.id}`, class: 'results-link' }, 'results')),
      el('div', { class: 'toolbar' }, group, count, add), list));
  }
}

async function start() {
  try {
    const { instruments } = await api('/api/instruments', { token });
    $('instrument').replaceChildren(...instruments.map((i) => el('option', { value: i.id }, `${i.title} (${i.items} items, v${i.version})`)));
    $('login').classList.add('hidden');
    $('content').classList.remove('hidden');
    $('status').textContent = '';
    picker ??= createVideoPicker({ token, picked: $('picked-videos'), trials: $('trial-list'), other: $('video-other'), otherButton: $('video-other-add') });
    picker.load().catch((err) => { $('trial-list').textContent = `cannot list trials: ${err.message}`; });
    await renderStudies();
  } catch (err) {
    if (err.status === 401 || err.status === 403) {
      $('status').textContent = 'Enter the operator token.';
      $('login').classList.remove('hidden');
    } else $('status').textContent = err.message;
  }
}

$('login').addEventListener('submit', (e) => {
  e.preventDefault();
  token = $('token').value.trim();
  setOperatorToken(token);
  start();
});

$('create').addEventListener('submit', async (e) => {
  e.preventDefault();
  // The server checks that each video plays (422 naming the one that does not).
  const videos = picker ? picker.videos() : [];
  const body = {
    title: $('study-title').value.trim(),
    instrument: $('instrument').value,
    groups: $('groups').value.split(',').map((g) => g.trim()).filter(Boolean),
    videos,
    options: { randomize_item_order: $('randomize').checked, comment: $('comment').checked,
      ratings: videos.length ? $('ratings').value : 'once', randomize_video_order: $('randomize-videos').checked,
      require_watched: videos.length > 0 && $('require-watched').checked,
      consent_text: $('consent-text').value, thank_you_text: $('thanks-text').value,
      required: $('all-required').checked ? 'all' : [] },
  };
  try {
    const s = await api('/api/studies', { method: 'POST', token, body });
    $('create-status').textContent = `created study #${s.id}`;
    $('create-status').className = 'ok';
    await renderStudies();
  } catch (err) {
    $('create-status').textContent = err.message;
    $('create-status').className = 'error';
  }
});

start();
