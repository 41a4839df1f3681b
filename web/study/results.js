// The results page (operator only): a Table 3-style comparison (means/SDs per group, Student's
// and Welch's t, Mann–Whitney U, Cohen's d; p < 0.05 in bold), grouped boxplots (Fig. 11) with
// SVG/PNG export, subscale scores with Cronbach's alpha, and CSV/JSON exports.
import { api, downloadAuthenticated, el, operatorToken, saveBlob, setOperatorToken } from './api.js';
import { groupedBoxplot, svgText, svgToPng } from './boxplot.js';

const $ = (id) => document.getElementById(id);
const studyId = new URLSearchParams(location.search).get('study');
let token = operatorToken();
let results = null;

const fmt = (v, d = 3) => (v === null || v === undefined || Number.isNaN(v) ? '–' : Number(v).toFixed(d));
const fmtP = (p) => (p === null || p === undefined ? '–' : p < 0.001 ? '<0.001' : Number(p).toFixed(3));

function cell(text, cls) { return el('td', { class: cls }, text); }

function renderTable() {
  const table = $('results-table');
  table.replaceChildren();
  const c = results.comparison;
  const groups = c ? c.groups : results.groups;
  table.append(el('thead', {}, el('tr', {},
    el('th', {}, 'Item'), el('th', {}, 'Question'),
    groups.map((g) => el('th', {}, `${g} mean (SD)`)),
    c ? [el('th', {}, 't'), el('th', {}, 'df'), el('th', {}, 'p'), el('th', {}, 'Welch t'), el('th', {}, 'Welch p'),
      el('th', {}, 'U'), el('th', {}, 'MW p'), el('th', {}, 'd')] : [])));
  const body = el('tbody');
  for (const [id, item] of Object.entries(results.items)) {
    const row = el('tr', { 'data-item': id }, cell(id), cell(item.text, 'text'),
      groups.map((g) => {
        const d = item.groups[g];
        return cell(d && d.n ? `${fmt(d.mean)} (${fmt(d.sd)}) n=${d.n}` : '–');
      }));
    if (c) {
      const r = c.items[id];
      const sig = (p) => (p !== null && p < 0.05 ? 'significant' : undefined);
      row.append(cell(fmt(r.student.t, 2)), cell(fmt(r.student.df, 0)), cell(fmtP(r.student.p), sig(r.student.p)),
        cell(fmt(r.welch.t, 2)), cell(fmtP(r.welch.p), sig(r.welch.p)),
        cell(fmt(r.mann_whitney.u, 1)), cell(fmtP(r.mann_whitney.p), sig(r.mann_whitney.p)), cell(fmt(r.cohen_d, 2)));
    }
    body.append(row);
  }
  table.append(body);
  $('table-note').textContent = c
    ? `Differences are ${groups[0]} − ${groups[1]}. Student's t assumes equal variances; Welch's does not. p < 0.05 in bold.`
    : 'Tests need answers from at least two groups.';
}

function renderSubscales() {
  const table = $('subscale-table');
  table.replaceChildren();
  const c = results.subscale_comparison;
  table.append(el('thead', {}, el('tr', {}, el('th', {}, 'Subscale'), el('th', {}, 'Items'), el('th', {}, "Cronbach's α"),
    results.groups.map((g) => el('th', {}, `${g} mean (SD)`)), c ? [el('th', {}, 't'), el('th', {}, 'p')] : [])));
  const body = el('tbody');
  for (const s of results.subscales) {
    const row = el('tr', {}, cell(s.name), cell(s.items.join(', '), 'text'), cell(fmt(s.cronbach_alpha, 2)),
      results.groups.map((g) => cell(s.groups[g].n ? `${fmt(s.groups[g].mean)} (${fmt(s.groups[g].sd)})` : '–')));
    if (c) {
      const r = c.items[s.id];
      row.append(cell(fmt(r.student.t, 2)), cell(fmtP(r.student.p), r.student.p !== null && r.student.p < 0.05 ? 'significant' : undefined));
    }
    body.append(row);
  }
  table.append(body);
}

function renderBoxplot() {
  const items = Object.entries(results.items).map(([id, item]) => ({
    id, groups: Object.fromEntries(results.groups.map((g) => [g, item.groups[g].values])) }));
  const svg = groupedBoxplot({ items, groups: results.groups, scale: results.scale, title: results.study.title });
  $('boxplot').replaceChildren(svg);
}

// Per-video ratings: results for one video, or (empty) each participant's mean over the videos.
const chosenVideo = () => $('video-select').value;

function renderVideoChoice() {
  const perVideo = results.ratings === 'per_video';
  $('video-choice').classList.toggle('hidden', !perVideo);
  if (!perVideo || $('video-select').options.length) return;
  $('video-select').replaceChildren(el('option', { value: '' }, 'all videos (mean per participant)'),
    ...results.videos.map((v) => el('option', { value: String(v.index) }, `${v.index + 1}. ${v.title || v.id} (watched by ${v.watched_by})`)));
}

async function load() {
  const params = new URLSearchParams();
  if ($('incomplete').checked) params.set('include_incomplete', '1');
  if (chosenVideo()) params.set('video', chosenVideo());
  const q = params.size ? `?${params}` : '';
  try {
    const [r, study] = await Promise.all([api(`/api/studies/${studyId}/results${q}`, { token }),
      api(`/api/studies/${studyId}`, { token })]);
    results = r;
    $('login').classList.add('hidden');
    $('status').textContent = '';
    $('title').textContent = r.study.title;
    document.title = `${r.study.title} — results`;
    const counts = Object.entries(r.participants).map(([g, n]) => `${g}: ${n}`).join(', ');
    $('summary').textContent = `${r.instrument.title} (version ${r.instrument.version}). Participants included — ${counts}. ` +
      `${study.participants} links, ${study.completed} submitted.`;
    renderVideoChoice();
    renderTable();
    renderBoxplot();
    renderSubscales();
    $('content').classList.remove('hidden');
  } catch (err) {
    if (err.status === 401 || err.status === 403) {
      $('status').textContent = 'Enter the operator token to see the results.';
      $('login').classList.remove('hidden');
    } else {
      $('status').textContent = err.message;
      $('status').className = 'error';
    }
  }
}

$('login').addEventListener('submit', (e) => {
  e.preventDefault();
  token = $('token').value.trim();
  setOperatorToken(token);
  load();
});
$('incomplete').addEventListener('change', load);
$('video-select').addEventListener('change', load);
const fail = (err) => { $('status').textContent = err.message; $('status').className = 'error'; };
const incomplete = () => ($('incomplete').checked ? '&include_incomplete=1' : '');
const videoQuery = () => (chosenVideo() ? `&video=${chosenVideo()}` : '');
$('export-wide').addEventListener('click', () => downloadAuthenticated(`/api/studies/${studyId}/export?format=wide${incomplete()}${videoQuery()}`, token,
  chosenVideo() ? `study-${studyId}-video${Number(chosenVideo()) + 1}-wide.csv` : `study-${studyId}-wide.csv`).catch(fail));
$('export-long').addEventListener('click', () => downloadAuthenticated(`/api/studies/${studyId}/export?format=long`, token, `study-${studyId}-long.csv`).catch(fail));
$('export-json').addEventListener('click', () => downloadAuthenticated(`/api/studies/${studyId}/export?format=json`, token, `study-${studyId}.json`).catch(fail));
$('export-svg').addEventListener('click', () => {
  saveBlob(new Blob([svgText($('boxplot').querySelector('svg'))], { type: 'image/svg+xml' }), `study-${studyId}-boxplots.svg`);
});
$('export-png').addEventListener('click', () => svgToPng($('boxplot').querySelector('svg')).then((b) => saveBlob(b, `study-${studyId}-boxplots.png`)).catch(fail));

if (!studyId) { $('status').textContent = 'No study selected (results.html?study=ID).'; }
else load();
