// One stored trial replayed from the store: its events drive the same panels as the live view,
// the captured images come from the trial's media, and every media file is linked.
import { Rest, mediaUrl } from './rest.js';
import { getToken } from './token.js';
import { TrialView } from './trial_view.js';
import { loadRobotModel } from './robot_model.js';
import { videoMaker } from './video_maker.js';

const rest = new Rest(getToken);
const id = new URLSearchParams(location.search).get('id');
const root = document.getElementById('stored-trial');
const status = document.getElementById('load-state');

async function main() {
  if (!id) throw new Error('no trial id in the address (trial.html?id=…)');
  const view = new TrialView(root, { live: false });
  try { view.setRobotModel(await loadRobotModel(rest)); } catch (err) { status.textContent = `robot model: ${err.message}`; }
  const t = await rest.get(`/api/trials/${encodeURIComponent(id)}`);
  document.title = `startle · trial ${t.id}`;
  const meta = document.getElementById('trial-meta');
  const started = new Date(t.started_at * 1000).toLocaleString();
  meta.textContent = `${t.scenario || '(trigger)'} · ${t.status}${t.abort_reason ? ` (${t.abort_reason})` : ''} · started ${started}` +
    `${t.session_id ? ` · session ${t.session_id}` : ''}`;
  await view.loadStored(t);
  showSeed(t);
  if (t.status !== 'done' && t.status !== 'aborted') root.dataset.done = t.status;
  if (t.status === 'done') {
    const maker = videoMaker(rest, t.id, { player: true, canMake: Boolean(getToken()) });
    document.getElementById('video-maker').replaceChildren(maker);
    document.getElementById('video-panel').hidden = false;
    maker.refresh().catch((err) => { status.textContent = `video: ${err.message}`; });
  }
  showCamera(t.id).catch((err) => { document.getElementById('camera-status').textContent = `camera: ${err.message}`; });
  const list = document.getElementById('media-list');
  list.replaceChildren(...t.media.map((m) => {
    const li = document.createElement('li');
    const a = document.createElement('a');
    a.href = mediaUrl(t.id, m.name);
    a.textContent = m.name;
    li.append(a, ` ${m.kind}, ${(m.bytes / 1024).toFixed(1)} KiB`);
    return li;
  }));
  const events = document.getElementById('event-list');
  events.replaceChildren(...t.events.map((e) => {
    const li = document.createElement('li');
    li.textContent = `${e.t.toFixed(3)} s  #${e.seq} ${e.type}`;
    return li;
  }));
  status.textContent = `${t.events.length} events replayed`;
  root.dataset.loaded = 'yes';
}

// The webcam recording (dashboard "record camera"): played when stored, followed while the
// server is still cutting it (an upload arrives just after the trial ends).
async function showCamera(trialId) {
  const panel = document.getElementById('camera-panel');
  const text = document.getElementById('camera-status');
  const video = document.getElementById('camera-video');
  for (;;) {
    const s = await rest.get(`/api/trials/${encodeURIComponent(trialId)}/camera`);
    panel.dataset.state = s.status;
    if (s.status === 'none') return;
    panel.hidden = false;
    if (s.status === 'done') {
      video.src = s.media;
      video.hidden = false;
      text.textContent = 'filmed by the dashboard\'s webcam, from 1 s before the sound to the end of the trial';
      return;
    }
    if (s.status === 'failed') { text.textContent = `the camera video could not be stored: ${s.error}`; text.className = 'error'; return; }
    text.textContent = `camera video: ${s.status}…`;
    await new Promise((resolve) => setTimeout(resolve, 1000));
  }
}

// The trial's seed (stored with it) and, for a scenario trial, a replay: the same scenario with
// the same seed gives the same fear class and arm motion.
function showSeed(t) {
  const seed = t.info?.seed;
  if (seed === undefined || seed === null) return;
  document.getElementById('seed-row').hidden = false;
  document.getElementById('trial-seed').textContent = String(seed);
  const button = document.getElementById('replay-seed');
  const state = document.getElementById('replay-state');
  if (!t.scenario) { button.hidden = true; state.textContent = '(a trigger: replay it from the dashboard with its sound and this seed)'; return; }
  button.disabled = !getToken();
  if (!getToken()) state.textContent = 'sign in on the dashboard (this tab) to replay';
  button.addEventListener('click', async () => {
    try {
      const r = await rest.post(`/api/scenarios/${encodeURIComponent(t.scenario)}/run`, { seed });
      state.innerHTML = '';
      const a = document.createElement('a');
      a.href = `trial.html?id=${encodeURIComponent(r.trial_id)}`;
      a.textContent = `started trial ${r.trial_id}`;
      state.append(a);
    } catch (err) { state.textContent = `${err.message} (HTTP ${err.status})`; state.className = 'error'; }
  });
}

main().catch((err) => { status.textContent = `cannot load the trial: ${err.message}`; status.className = 'error'; });
