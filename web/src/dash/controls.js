// Operator controls: token entry (asked once per tab), arm/disarm, stop, e-stop and its reset,
// fear-class mode, sensitivity, and a trial triggered from an uploaded or recorded sound with an
// azimuth. Every control is disabled until the server has accepted the token and while the
// stream is down (what they show may be stale); while the server's E-STOP is latched the banner
// says so and everything that would move the robot (class "moves") stays disabled.
import { getToken, setToken, clearToken, onTokenChange } from './token.js';
import { recordWav } from './wav_recorder.js';

export class Controls {
  // onAction(): after an accepted arm/disarm/stop/E-STOP/reset, so that the page reloads what it
  // shows from /api/state (not every action changes the controller's state and sends an event:
  // disarming an idle robot still ends the "disarmed by the restart" notice).
  constructor(root, rest, { onMessage, onAction = () => {} }) {
    this.root = root;
    this.rest = rest;
    this.say = onMessage;
    this.onAction = onAction;
    this.recorded = null;
    this.connected = false;
    this.estop = { latched: false };
    this.banner = document.getElementById('estop-banner');
    const $ = (s) => root.querySelector(s);
    this.$ = $;
    $('#token-form').addEventListener('submit', async (ev) => {
      ev.preventDefault();
      const t = $('#token-input').value.trim();
      if (!t) return;
      if (await setToken(t)) { $('#token-input').value = ''; this.say('operator token accepted'); }
      else this.say('the server refused this token', true);
    });
    $('#token-forget').addEventListener('click', () => clearToken());
    onTokenChange(() => this.refreshEnabled());

    const action = (id, path, body) => $(id).addEventListener('click', () => this.act(path, body));
    action('#arm', '/api/control/arm');
    action('#disarm', '/api/control/disarm');
    action('#stop', '/api/control/stop', { reason: 'operator stop' });
    action('#estop', '/api/control/estop');
    this.banner?.querySelector('#estop-reset').addEventListener('click', () => this.act('/api/control/reset'));
    $('#fear-mode').addEventListener('change', () => this.updateFearForm());
    $('#fear-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.setFearMode(); });
    $('#sensitivity').addEventListener('change', () => this.setSensitivity());
    $('#sensitivity').addEventListener('input', () => { $('#sensitivity-value').textContent = Number($('#sensitivity').value).toFixed(2); });
    $('#trigger-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.trigger(); });
    $('#record').addEventListener('click', () => this.record());
    this.refreshEnabled();
  }

  authorized() { return Boolean(getToken()); }

  latched() { return Boolean(this.estop?.latched); }

  // Whether the control `el` (class "op", "moves" when it would move the robot) may be used now.
  enabledFor(el) {
    return this.authorized() && this.connected && !(this.latched() && el.classList.contains('moves'));
  }

  refreshEnabled() {
    const ok = this.authorized();
    const live = ok && this.connected;
    for (const el of document.querySelectorAll('.op')) el.disabled = !this.enabledFor(el);
    const reset = this.banner?.querySelector('#estop-reset');
    if (reset) {
      reset.disabled = !live;
      reset.title = live ? '' : (ok ? 'the server is not connected' : 'enter the operator token to reset');
    }
    const offline = this.$('#controls-offline');
    if (offline) offline.hidden = this.connected;
    this.$('#token-state').textContent = ok ? 'operator: signed in' : 'read-only (enter the operator token)';
    this.$('#token-state').className = ok ? 'signed-in' : 'read-only';
    this.$('#token-form').hidden = ok;
    this.$('#token-forget').hidden = !ok;
    this.updateFearForm();
  }

  // The stream's state: controls act on a server the page can see, never on a stale view.
  setConnected(connected) {
    this.connected = connected;
    const s = this.$('#controller-state');
    if (!connected && s.dataset.state && s.dataset.state !== 'none' && !s.textContent.endsWith('(last known)'))
      s.textContent = `${s.textContent} (last known)`;  // showState() writes the fresh one on reconnect
    this.refreshEnabled();
  }

  // The server's E-STOP latch ({latched, since, reason, source}) from /api/state or a state event.
  showEstop(latch) {
    if (!latch) return;
    const was = this.latched();
    this.estop = latch;
    if (this.banner) {
      this.banner.hidden = !latch.latched;
      this.banner.dataset.latched = String(Boolean(latch.latched));
      if (latch.latched) {
        const since = latch.since ? new Date(latch.since).toLocaleTimeString() : 'before this server started';
        this.banner.querySelector('.estop-detail').textContent =
          `since ${since}${latch.reason && latch.reason !== 'emergency stop' ? ` (${latch.reason})` : ''}. ` +
          'Runs, triggers and arming are refused until an operator resets it.';
      }
    }
    document.body.classList.toggle('estop-latched', this.latched());
    if (was !== this.latched()) this.say(this.latched() ? 'E-STOP latched' : 'E-STOP reset');
    this.refreshEnabled();
  }

  // Reflects the controller state from /api/state or a state event.
  showState(controller, fearClasses) {
    const s = this.$('#controller-state');
    if (!controller) { s.textContent = 'fear module not running on this server'; s.dataset.state = 'none'; return; }
    if (!controller.state) return;
    // "armed" is a state of its own; other states say "· armed" when the next loud sound would
    // start a trial once this one is over.
    s.textContent = controller.state === 'armed' || !controller.armed ? controller.state : `${controller.state} · armed`;
    s.dataset.state = controller.state;
    s.dataset.armed = String(Boolean(controller.armed));
    const explain = this.$('#armed-explain');
    if (explain) {
      explain.textContent = controller.armed
        ? 'Armed: a loud sound in the room starts a trial.'
        : 'Disarmed: loud sounds in the room are ignored.';
      explain.textContent += ' Scenario runs and triggers work either way, unless the E-STOP is latched.';
    }
    if (fearClasses?.length) {
      const sel = this.$('#fear-class');
      if (sel.options.length !== fearClasses.length) sel.replaceChildren(...fearClasses.map((c) => new Option(c, c)));
    }
    // fear_class_mode: "random" | "fixed" | "per_sound" (with fixed_class / per_sound beside it).
    const mode = typeof controller.fear_class_mode === 'string' ? controller.fear_class_mode : controller.fear_class_mode?.mode;
    if (mode && document.activeElement?.closest('#fear-form') == null) {
      this.$('#fear-mode').value = mode;
      if (controller.fixed_class) this.$('#fear-class').value = controller.fixed_class;
      if (controller.per_sound && Object.keys(controller.per_sound).length) this.$('#per-sound').value = JSON.stringify(controller.per_sound);
      this.updateFearForm();
    }
    if (Number.isFinite(controller.sensitivity) && document.activeElement !== this.$('#sensitivity')) {
      this.$('#sensitivity').value = controller.sensitivity;
      this.$('#sensitivity-value').textContent = controller.sensitivity.toFixed(2);
    }
  }

  updateFearForm() {
    const mode = this.$('#fear-mode').value;
    this.$('#fear-class').hidden = mode !== 'fixed';
    this.$('#per-sound').hidden = mode !== 'per_sound';
  }

  async act(path, body) {
    try {
      const r = await this.rest.post(path, body);
      this.say(`${path.split('/').pop()}: ok${r?.state?.state ? ` (${r.state.state})` : ''}`);
      this.onAction();
    } catch (err) { this.say(`${path}: ${err.message} (HTTP ${err.status})`, true); }
  }

  async setFearMode() {
    const mode = this.$('#fear-mode').value;
    const body = { mode };
    if (mode === 'fixed') body.class = this.$('#fear-class').value;
    if (mode === 'per_sound') {
      try { body.per_sound = JSON.parse(this.$('#per-sound').value || '{}'); } catch { this.say('per-sound map must be JSON', true); return; }
    }
    try { await this.rest.put('/api/control/fear_class', body); this.say(`fear class mode: ${mode}`); }
    catch (err) { this.say(`fear class: ${err.message} (HTTP ${err.status})`, true); }
  }

  async setSensitivity() {
    const value = Number(this.$('#sensitivity').value);
    try { await this.rest.put('/api/control/sensitivity', { value }); this.say(`sensitivity ${value.toFixed(2)}`); }
    catch (err) { this.say(`sensitivity: ${err.message} (HTTP ${err.status})`, true); }
  }

  async record() {
    const secs = 3;
    this.say(`recording ${secs} s…`);
    try {
      this.recorded = await recordWav(secs);
      this.$('#recorded').textContent = `recorded ${(this.recorded.size / 1024).toFixed(0)} KiB`;
      this.say('recorded; press "trigger" to use it');
    } catch (err) { this.say(`recording failed: ${err.message}`, true); }
  }

  async trigger() {
    const file = this.$('#trigger-sound').files[0];
    const sound = file || this.recorded;
    if (!sound) { this.say('choose or record a sound first', true); return; }
    const form = new FormData();
    form.append('sound', sound, file ? file.name : 'recorded.wav');
    form.append('azimuth_deg', this.$('#trigger-azimuth').value);
    const scene = this.$('#trigger-scene').value;
    if (scene) form.append('scenario', scene);
    const seed = this.$('#trigger-seed').value;
    if (seed !== '') form.append('seed', seed);
    try { const r = await this.rest.postForm('/api/trigger', form); this.say(`triggered trial ${r.trial_id}`); }
    catch (err) { this.say(`trigger: ${err.message} (HTTP ${err.status})`, true); }
  }
}
