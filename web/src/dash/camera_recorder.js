// "Record camera": films a real NAO with the experimenter's webcam around every trial and
// uploads it as the trial's camera.webm (POST /api/trials/{id}/camera). The sound that starts a
// trial cannot be foreseen, so the webcam is recorded all the time into short "takes" (one
// MediaRecorder each) and only a take that covers a trial is kept: the newest take that began at
// least `preRollS` before the onset (or the oldest one, if none did). It is uploaded when the
// trial ends, with the span the server keeps: from `preRollS` before the onset to the end.
// Takes are replaced every `takeS` seconds while no trial runs, the old one kept until the new
// one has recorded the pre-roll, so there is always a take reaching back far enough.
//
// Times are this page's clock (performance.now()). A trial's onset is the earliest receive time
// minus the event's own time since the onset (every trial event carries it as `t`): the
// stream's delay can only make the onset look later, so the earliest estimate is the best.

const MIME_CHOICES = ['video/webm;codecs=vp9,opus', 'video/webm;codecs=vp8,opus', 'video/webm'];

export class CameraRecorder {
  constructor(rest, { onMessage = () => {}, onStored = () => {}, preRollS = 1, tailS = 0.5, takeS = 30 } = {}) {
    this.rest = rest;
    this.say = onMessage;
    this.onStored = onStored;
    this.preRollS = preRollS;
    this.tailS = tailS;
    this.takeS = takeS;
    this.stream = null;
    this.takes = [];       // {recorder, chunks, startedAt, done (Promise of the Blob)}
    this.trials = new Map(); // trial id → {onset, take}
    this.uploading = new Set(); // takes of ended trials, kept for their upload
    this.timer = null;
    this.mime = MIME_CHOICES.find((m) => globalThis.MediaRecorder?.isTypeSupported?.(m)) || '';
  }

  get recording() { return Boolean(this.stream); }

  async start() {
    if (this.stream) return;
    if (!navigator.mediaDevices?.getUserMedia) throw new Error('this browser cannot record a camera (needs https or localhost)');
    try {
      this.stream = await navigator.mediaDevices.getUserMedia({ video: true, audio: true });
    } catch {
      // A webcam without a microphone (or a refused microphone) still films the robot.
      this.stream = await navigator.mediaDevices.getUserMedia({ video: true });
    }
    this.newTake();
    this.timer = setInterval(() => this.rotate(), 1000);
  }

  stop() {
    clearInterval(this.timer);
    this.timer = null;
    for (const t of this.takes) this.finishTake(t);
    this.takes = [];
    this.trials.clear();
    for (const track of this.stream?.getTracks() ?? []) track.stop();
    this.stream = null;
  }

  newTake() {
    const recorder = new MediaRecorder(this.stream, this.mime ? { mimeType: this.mime } : {});
    const take = { recorder, chunks: [], startedAt: null };
    take.done = new Promise((resolve) => {
      recorder.addEventListener('dataavailable', (e) => { if (e.data.size) take.chunks.push(e.data); });
      recorder.addEventListener('stop', () => resolve(new Blob(take.chunks, { type: recorder.mimeType || 'video/webm' })));
    });
    take.started = new Promise((resolve) => recorder.addEventListener('start', () => { take.startedAt = performance.now(); resolve(); }));
    recorder.start(1000);
    this.takes.push(take);
    return take;
  }

  finishTake(take) {
    if (take.recorder.state !== 'inactive') take.recorder.stop();
    return take.done;
  }

  pinned(take) { return this.uploading.has(take) || [...this.trials.values()].some((t) => t.take === take); }

  // While no trial runs: a fresh take once the newest is `takeS` old; takes older than the
  // newest one that already covers the pre-roll are dropped.
  rotate() {
    if (!this.stream) return;
    const now = performance.now();
    const newest = this.takes[this.takes.length - 1];
    // A trial whose end never came (the stream dropped it) stops holding its take after 10 min.
    for (const [id, t] of this.trials) if (now - t.onset > 600000) { this.trials.delete(id); this.release(t.take); }
    if (this.trials.size === 0 && newest && newest.startedAt !== null && now - newest.startedAt > this.takeS * 1000) this.newTake();
    const covering = this.takes.filter((t) => t.startedAt !== null && now - t.startedAt >= (this.preRollS + 0.5) * 1000);
    const keepFrom = covering.length ? this.takes.indexOf(covering[covering.length - 1]) : 0;
    for (const t of this.takes.slice(0, keepFrom)) if (!this.pinned(t)) this.finishTake(t);
    this.takes = this.takes.filter((t, i) => i >= keepFrom || this.pinned(t));
  }

  // Every stream message: trial events pin a take, trial_done uploads it, an abort drops it.
  handle(m) {
    if (!this.stream || !m?.trial || typeof m.t !== 'number') return;
    const now = performance.now();
    let trial = this.trials.get(m.trial);
    if (!trial) {
      if (m.type === 'trial_done' || m.type === 'trial_aborted') return;  // began before recording did
      trial = { onset: now - m.t * 1000, take: null };
      this.trials.set(m.trial, trial);
    }
    trial.onset = Math.min(trial.onset, now - m.t * 1000);
    if (!trial.take) trial.take = this.takeFor(trial.onset);
    if (m.type === 'trial_done') {
      this.trials.delete(m.trial);
      this.uploading.add(trial.take);
      setTimeout(() => this.upload(m.trial, trial, performance.now()), this.tailS * 1000);
    } else if (m.type === 'trial_aborted') {
      this.trials.delete(m.trial);
      this.release(trial.take);
    }
  }

  takeFor(onset) {
    const started = this.takes.filter((t) => t.startedAt !== null);
    const early = started.filter((t) => t.startedAt <= onset - this.preRollS * 1000);
    return early.length ? early[early.length - 1] : (started[0] ?? this.takes[0]);
  }

  // A take no trial needs any more stops, unless it is the one recording for the next trial.
  release(take) {
    if (!take || this.pinned(take)) return;
    if (take === this.takes[this.takes.length - 1]) return;
    this.finishTake(take);
    this.takes = this.takes.filter((t) => t !== take);
  }

  async upload(id, trial, end) {
    const take = trial.take;
    if (!take || !this.stream) return;
    await take.started;
    // The take goes to the server; a fresh one keeps filming for the next trial.
    if (take === this.takes[this.takes.length - 1]) this.newTake();
    this.takes = this.takes.filter((t) => t !== take);
    const from = Math.max(trial.onset - this.preRollS * 1000, take.startedAt);
    const startS = (from - take.startedAt) / 1000;
    const durationS = (end - from) / 1000;
    const blob = await this.finishTake(take);
    this.uploading.delete(take);
    const q = `start_s=${startS.toFixed(3)}&duration_s=${durationS.toFixed(3)}`;
    try {
      await this.rest.request(`/api/trials/${encodeURIComponent(id)}/camera?${q}`,
        { method: 'POST', body: blob, headers: { 'Content-Type': blob.type.split(';')[0] || 'video/webm' } });
      this.say(`camera: trial ${id} uploaded (${(blob.size / 1e6).toFixed(1)} MB, ${((trial.onset - from) / 1000).toFixed(1)} s before the onset)`);
      this.onStored(id);
    } catch (err) {
      this.say(`camera: trial ${id} not stored: ${err.message}`, true);
    }
  }
}
