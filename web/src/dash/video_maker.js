// "Make video" for one stored trial: choose the style (analysis: camera view, boxes, captions;
// stimulus: the rendered robot without text, for surveys), request it, follow the worker's
// progress, then link — and on the trial page play — the result. A style made before is shown
// at once on the trial page.
const STYLES = [['analysis', 'analysis'], ['stimulus', 'stimulus (survey)']];
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function make(tag, attrs = {}, text = '') {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text) node.textContent = text;
  return node;
}

export function videoMaker(rest, trialId, { player = false, canMake = true } = {}) {
  const root = make('span', { class: 'video-maker', 'data-trial': trialId });
  const style = make('select', { class: 'video-style', 'aria-label': 'video style' });
  for (const [value, label] of STYLES) style.append(new Option(label, value));
  const button = make('button', { type: 'button', class: 'make-video' }, 'make video');
  const progress = make('progress', { class: 'video-progress', max: '1', value: '0' });
  progress.hidden = true;
  const state = make('span', { class: 'video-state small' });
  const link = make('a', { class: 'video-link', target: '_blank', rel: 'noreferrer' });
  link.hidden = true;
  const video = player ? make('video', { class: 'video-player', controls: '', preload: 'metadata' }) : null;
  if (video) video.hidden = true;
  root.append(style, button, progress, state, link);
  if (video) root.append(video);
  if (!canMake) { button.disabled = true; button.title = 'sign in with the operator token to make videos'; }

  const statusPath = () => `/api/trials/${encodeURIComponent(trialId)}/video?style=${style.value}`;

  async function show(s) {
    progress.hidden = true;
    link.hidden = false;
    link.href = s.media;
    link.textContent = `${s.media.split('/').pop()}${s.duration_s ? ` (${Number(s.duration_s).toFixed(1)} s)` : ''}`;
    state.textContent = '';
    root.dataset.state = 'done';
    if (video) {
      // Through the REST client, so it plays whether or not reads need the token.
      video.src = URL.createObjectURL(await rest.blob(s.media));
      video.hidden = false;
    }
  }

  async function follow(s) {
    while (s.status === 'queued' || s.status === 'encoding') {
      progress.hidden = false;
      progress.value = s.progress ?? 0;
      state.textContent = s.status === 'queued' ? 'queued…' : `encoding ${Math.round(100 * (s.progress ?? 0))} %`;
      root.dataset.state = s.status;
      if (s.progress > 0) root.dataset.sawProgress = 'yes';
      await sleep(400);
      s = await rest.get(statusPath());
    }
    if (s.status === 'done') return show(s);
    progress.hidden = true;
    root.dataset.state = s.status;
    state.textContent = s.status === 'failed' ? `failed: ${s.error}` : '';
    state.className = s.status === 'failed' ? 'video-state small error' : 'video-state small';
  }

  async function refresh() {
    link.hidden = true;
    if (video) video.hidden = true;
    const s = await rest.get(statusPath());
    if (s.status === 'none') { state.textContent = ''; root.dataset.state = 'none'; return; }
    await follow(s);
  }

  button.addEventListener('click', async () => {
    button.disabled = true;
    try {
      await follow(await rest.post(`/api/trials/${encodeURIComponent(trialId)}/video`, { style: style.value }));
    } catch (err) {
      state.textContent = `${err.message}${err.status ? ` (HTTP ${err.status})` : ''}`;
      state.className = 'video-state small error';
    } finally { button.disabled = !canMake; }
  });
  style.addEventListener('change', () => { if (player) refresh().catch(() => {}); });
  root.refresh = refresh;
  return root;
}
