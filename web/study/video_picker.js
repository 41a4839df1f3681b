// The study form's video picker: stored trials listed with a preview (their rendered video, made
// on request when there is none yet), added to the study in the order picked, each with the
// title participants see; a trial filmed by the webcam can be added as filmed. Survey videos and outside URLs can still be added by id or address.
import { ApiError, api, el } from './api.js';
import { Rest } from '../dash/rest.js';

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export function createVideoPicker({ token, picked, trials, other, otherButton }) {
  const chosen = [];  // [{title, trial | survey_video | url, label}]

  function renderPicked() {
    picked.replaceChildren();
    if (!chosen.length) picked.append(el('p', { class: 'muted' }, 'No videos yet: add stored trials below.'));
    chosen.forEach((v, i) => {
      const title = el('input', { type: 'text', value: v.title, size: 24, 'aria-label': `title of video ${i + 1}` });
      title.addEventListener('input', () => { v.title = title.value; });
      const move = (d) => () => { chosen.splice(i + d, 0, chosen.splice(i, 1)[0]); renderPicked(); };
      picked.append(el('div', { class: 'picked-video', 'data-source': v.label },
        el('span', { class: 'muted' }, `${i + 1}.`), title, el('code', {}, v.label),
        el('button', { type: 'button', class: 'secondary small', disabled: i === 0, onclick: move(-1), title: 'earlier' }, '↑'),
        el('button', { type: 'button', class: 'secondary small', disabled: i === chosen.length - 1, onclick: move(1), title: 'later' }, '↓'),
        el('button', { type: 'button', class: 'secondary small remove', onclick: () => { chosen.splice(i, 1); renderPicked(); } }, 'remove')));
    });
  }

  function add(source, label) {
    chosen.push({ title: `Reaction ${chosen.length + 1}`, ...source, label });
    renderPicked();
  }

  // The trial's video in the row's preview slot; with none yet, a button that makes it.
  async function preview(trial, slot) {
    slot.replaceChildren(el('span', { class: 'muted' }, 'loading…'));
    let status = await api(`/api/trials/${encodeURIComponent(trial.id)}/video`, { token });
    if (status.status === 'none' || status.status === 'failed') {
      const make = el('button', { type: 'button', class: 'secondary small make-video' }, 'Make video');
      slot.replaceChildren(el('span', { class: 'muted' }, status.status === 'failed' ? `video failed: ${status.error ?? ''} ` : 'no video yet '), make);
      await new Promise((resolve) => make.addEventListener('click', resolve, { once: true }));
      status = await api(`/api/trials/${encodeURIComponent(trial.id)}/video`, { method: 'POST', token, body: {} });
    }
    while (status.status !== 'done') {
      if (status.status === 'failed') { slot.replaceChildren(el('span', { class: 'error' }, `video failed: ${status.error ?? ''}`)); return; }
      const pct = typeof status.progress === 'number' ? ` ${Math.round(status.progress * 100)} %` : '';
      slot.replaceChildren(el('span', { class: 'muted' }, `making the video…${pct}`));
      await sleep(500);
      status = await api(`/api/trials/${encodeURIComponent(trial.id)}/video`, { token });
    }
    // Fetched with the operator token, so the preview plays whether or not reads are public.
    const blob = await new Rest(() => token).blob(status.media);
    slot.replaceChildren(el('video', { src: URL.createObjectURL(blob), controls: true, preload: 'metadata', class: 'preview' }));
  }

  // A trial filmed by the dashboard's webcam can be shown as filmed instead of rendered.
  function offerCamera(trial, toolbar) {
    api(`/api/trials/${encodeURIComponent(trial.id)}/camera`, { token }).then((s) => {
      if (s.status !== 'done') return;
      toolbar.append(el('button', { type: 'button', class: 'secondary small add-camera-button',
        title: 'the webcam recording of this trial instead of the rendered robot',
        onclick: () => add({ trial: trial.id, source: 'camera' }, `trial:${trial.id}/camera`) }, 'Add camera video'));
    }).catch(() => {});
  }

  async function loadTrials() {
    const { trials: list } = await api('/api/trials?status=done&limit=50', { token });
    trials.replaceChildren();
    if (!list.length) trials.append(el('p', { class: 'muted' }, 'No completed trials yet: run a scenario on the dashboard first.'));
    for (const t of list) {
      const slot = el('div', { class: 'preview-slot' });
      const when = t.started_at ? new Date(t.started_at * 1000).toLocaleString() : '';
      trials.append(el('div', { class: 'trial-row', 'data-trial': t.id },
        el('div', { class: 'toolbar' },
          el('span', {}, el('strong', {}, t.scenario || 'trial'), ` · ${when} · verdict ${t.verdict ?? '—'} · `, el('code', {}, t.id)),
          el('button', { type: 'button', class: 'secondary small preview-button', onclick: () => preview(t, slot).catch((e) => {
            slot.replaceChildren(el('span', { class: 'error' }, e instanceof ApiError ? e.message : String(e)));
          }) }, 'Preview'),
          el('button', { type: 'button', class: 'secondary small add-button', onclick: () => add({ trial: t.id }, `trial:${t.id}`) }, 'Add')),
        slot));
      offerCamera(t, trials.lastElementChild.querySelector('.toolbar'));
    }
  }

  otherButton.addEventListener('click', () => {
    const text = other.value.trim();
    if (!text) return;
    if (text.startsWith('survey:')) add({ survey_video: text.slice(7).trim() }, text);
    else add({ url: text }, text);
    other.value = '';
  });

  renderPicked();
  return {
    load: loadTrials,
    // The study definition's `videos`.
    videos: () => chosen.map(({ label, ...v }) => ({ ...v, title: v.title.trim() })),
    clear: () => { chosen.length = 0; renderPicked(); },
  };
}
