// The live dashboard: connection + token handling, the current trial (from /ws), operator
// controls, the scenario library and the history list.
import { Rest } from './rest.js';
import { getToken, setToken, takeTokenFromHash } from './token.js';
import { WsClient } from './ws_client.js';
import { connectionBadge } from './connection_badge.js';
import { TrialView } from './trial_view.js';
import { FrameView } from './frame_view.js';
import { Controls } from './controls.js';
import { ScenarioLibrary } from './scenarios.js';
import { History } from './history.js';
import { loadRobotModel } from './robot_model.js';
import { CameraRecorder } from './camera_recorder.js';

const rest = new Rest(getToken);
const log = document.getElementById('messages');

function say(text, isError = false) {
  const li = document.createElement('li');
  li.textContent = `${new Date().toLocaleTimeString()} ${text}`;
  if (isError) li.className = 'error';
  log.prepend(li);
  while (log.children.length > 30) log.lastChild.remove();
}

const view = new TrialView(document.getElementById('live-trial'), { live: true });
const liveView = new FrameView(document.getElementById('live-view'), null);
const controls = new Controls(document.getElementById('controls'), rest, {
  onMessage: say,
  onAction: () => refreshState().catch((err) => say(`state: ${err.message}`, true)),
});
const history = new History(document.getElementById('history-panel'), rest);
const scenarios = new ScenarioLibrary(document.getElementById('scenario-panel'), rest, {
  onMessage: say,
  enabledFor: (el) => controls.enabledFor(el),
  onList: (items) => {
    controls.refreshEnabled();  // the new run buttons follow token, connection and E-STOP
    const scene = document.getElementById('trigger-scene');
    scene.replaceChildren(new Option('(current view)', ''), ...items.map((s) => new Option(s.name, s.name)));
    history.loadFilterOptions(items).catch((err) => say(`sessions: ${err.message}`, true));
  },
});
async function refreshState() {
  const s = await rest.get('/api/state');
  controls.showState(s.controller, s.fear_classes);
  controls.showEstop(s.estop);
  document.getElementById('restart-notice').hidden = !s.disarmed_by_restart;
  document.getElementById('session').textContent = s.active_session ? `session ${s.active_session}` : 'no active session';
  return s;
}

// Catch-up: the running trial (else the last one) as the store has it so far — views, boxes,
// pie, plan, verdict — so that a reload or a reconnect mid-trial shows what already happened;
// the stream fills in the rest (events seen twice are skipped by seq).
let catchingUp = null;
async function catchUp(state) {
  const id = state?.controller?.trial || (await rest.get('/api/trials?limit=1')).trials?.[0]?.id;
  // A trial the stream is showing live that is not this one started since: it stays.
  const followingAnother = () => view.trialId && view.trialId !== id && !view.root.dataset.done;
  if (!id || followingAnother()) return;
  const t = await rest.get(`/api/trials/${encodeURIComponent(id)}`);
  if (followingAnother()) return;
  await view.loadStored(t);
  if (view.trialId === t.id) view.root.dataset.caughtUp = t.id;
}
function catchUpSoon(state) {
  if (catchingUp) return catchingUp;
  catchingUp = catchUp(state).catch((err) => say(`catch-up: ${err.message}`, true)).finally(() => { catchingUp = null; });
  return catchingUp;
}

const camera = new CameraRecorder(rest, { onMessage: say, onStored: () => refreshHistorySoon() });
cameraToggle(document.getElementById('record-camera'), camera);

// The "record camera" checkbox: asks for the webcam, shows its preview and says what happens.
function cameraToggle(box, recorder) {
  const label = document.getElementById('camera-toggle');
  const state = document.getElementById('camera-state');
  const preview = document.getElementById('camera-preview');
  box.addEventListener('change', async () => {
    if (!box.checked) {
      recorder.stop();
      preview.srcObject = null;
      preview.hidden = true;
      state.textContent = '';
      label.dataset.state = 'off';
      return;
    }
    label.dataset.state = 'starting';
    try {
      await recorder.start();
      preview.srcObject = recorder.stream;
      preview.hidden = false;
      preview.play().catch(() => {});
      state.textContent = 'recording: each trial is kept from 1 s before its sound';
      label.dataset.state = 'on';
    } catch (err) {
      box.checked = false;
      state.textContent = `no camera: ${err.message}`;
      label.dataset.state = 'off';
      say(`camera: ${err.message}`, true);
    }
  });
}

let historyTimer = null;
function refreshHistorySoon() {
  clearTimeout(historyTimer);
  historyTimer = setTimeout(() => history.refresh().catch((err) => say(`history: ${err.message}`, true)), 300);
}

const badge = connectionBadge(document.getElementById('connection'));
new WsClient({
  topics: ['trial', 'state', 'frames', 'joints', 'audio_level'],
  rates: { frames: 10, joints: 25, audio_level: 20 },
  tokenSource: () => getToken() || '',
  onState: (state, connections) => {
    badge(state, connections);
    controls.setConnected(state === 'open');
    // After a (re)connect, catch up with what happened while the stream was down.
    if (state === 'open') {
      refreshState().then((s) => catchUpSoon(s)).catch((err) => say(`state: ${err.message}`, true));
      refreshHistorySoon();
    }
  },
  onMessage: (m) => {
    if (m.type === 'state') {
      controls.showState({ state: m.state, armed: m.armed });
      if (m.estop) controls.showEstop(m.estop);
      refreshState().catch(() => {});
      return;
    }
    if (m.type === 'audio_level') {
      view.sound.setLive(m);
      return;
    }
    if (m.type === 'frame' && (m.view === -1 || !m.trial)) return;  // live view: the binary half follows
    if (m.type === 'error') { say(`stream: ${m.error}`, true); return; }
    camera.handle(m);
    if (view.handle(m)) {
      if (m.type === 'trial_started') say(`trial ${m.trial} started (${m.scenario || m.source})`);
      if (m.type === 'trial_done' || m.type === 'trial_aborted') {
        say(`trial ${m.trial} ${m.type === 'trial_done' ? `done: ${m.verdict}` : `aborted: ${m.reason}`}`);
        refreshHistorySoon();
      }
    }
  },
  onFrame: (f) => {
    if (f.view === -1) {
      liveView.setJpeg(f.jpeg).catch(() => {});
      liveView.canvas.dataset.frames = String(Number(liveView.canvas.dataset.frames || 0) + 1);  // for tests and the curious
      document.getElementById('live-title').textContent = `live view · head yaw ${f.headYawDeg.toFixed(1)}°`;
    } else view.handleFrame(f);
  },
});

fetch('/api/health', { cache: 'no-store' }).then((r) => r.json()).then((h) => {
  document.getElementById('version').textContent = h.version;
}).catch(() => {});

(async () => {
  const fromHash = takeTokenFromHash();
  if (fromHash && !(await setToken(fromHash))) say('the token in the link was refused', true);
  controls.refreshEnabled();
  try { view.setRobotModel(await loadRobotModel(rest)); } catch (err) { say(`robot model: ${err.message}`, true); }
  await scenarios.refresh().catch((err) => say(`scenarios: ${err.message}`, true));
  await history.refresh().catch((err) => say(`history: ${err.message}`, true));
})();
