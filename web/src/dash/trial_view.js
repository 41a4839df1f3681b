// Everything shown about one trial, fed event by event: live from /ws or replayed from the
// store. Events are flat objects {type, trial, t, seq, ...data} (the /ws message format).
import { FrameView } from './frame_view.js';
import { PieChart } from './pie_chart.js';
import { TrajectoryPlot } from './trajectory_plot.js';
import { Arms3D } from './arms_3d.js';
import { SoundPanel } from './sound_panel.js';
import { VerdictPanel } from './verdict_panel.js';
import { TimingTable } from './timing_table.js';
import { mediaUrl } from './rest.js';

const VIEW_NAMES = ['θ', 'θ − 15°', 'θ + 15°'];

export class TrialView {
  constructor(root, { live = false } = {}) {
    this.root = root;
    this.live = live;
    this.views = [0, 1, 2].map((i) => new FrameView(root.querySelector(`canvas.view[data-view="${i}"]`),
      root.querySelector(`.view-title[data-view="${i}"]`)));
    this.pie = new PieChart(root.querySelector('canvas.pie'), root.querySelector('.pie-caption'));
    this.trajectory = new TrajectoryPlot(root.querySelector('.trajectories'), root.querySelector('.trajectory-status'));
    this.arms = new Arms3D(root.querySelector('.arms3d'), root.querySelector('.arms-status'));
    this.sound = new SoundPanel(root.querySelector('.sound-panel'));
    this.verdict = new VerdictPanel(root.querySelector('.verdict-panel'));
    this.timings = new TimingTable(root.querySelector('.timings tbody'));
    this.header = root.querySelector('.trial-header');
    root.querySelector('.replay-arms')?.addEventListener('click', () => this.arms.replay());
    this.trialId = null;
    this.pendingFrames = new Map();  // frame_id → view, from the JSON half of a frame message
    this.seen = new Set();           // seq of the events applied for this trial (live and stored may overlap)
    this.detectionMs = [];           // per view, for the timing table while the trial runs
  }

  setRobotModel(model) {
    this.trajectory.setLimits(model.joints);
    this.arms.build(model.lengths_mm);
  }

  reset(trialId) {
    this.trialId = trialId;
    this.seen = new Set();
    this.detectionMs = [];
    this.root.dataset.trial = trialId || '';
    this.root.dataset.done = '';
    this.views.forEach((v, i) => { v.clear(); v.setTitle(`view ${i}: ${VIEW_NAMES[i]}`); });
    this.pie.clear();
    this.trajectory.clear();
    this.sound.clear();
    this.verdict.clear();
    this.timings.clear();
    this.header.textContent = trialId ? `trial ${trialId}` : 'no trial yet';
  }

  // Returns true when the event belongs to this view (a new trial resets it when live).
  handle(e) {
    if (!e.trial) return false;
    if (e.trial !== this.trialId) {
      if (!this.live) return false;
      this.reset(e.trial);
    }
    if (Number.isFinite(e.seq)) {
      if (this.seen.has(e.seq)) return true;  // already shown (a stored event the stream also sent)
      this.seen.add(e.seq);
    }
    const rel = Number.isFinite(e.t) ? e.t : undefined;
    switch (e.type) {
      case 'trial_started':
        this.header.textContent = `trial ${e.trial} · ${e.scenario || e.source} · seed ${e.seed} · ${e.robot}`;
        this.verdict.setExpected(e.expected_verdict);
        if (rel !== undefined) this.timings.update({ onset_to_first_command_ms: rel * 1000 });  // exact at the end
        break;
      case 'loud_sound': this.sound.onLoudSound(e); break;
      case 'sound_direction': this.sound.onSoundDirection(e, rel); break;
      case 'motion_planned':
        if (rel !== undefined) this.timings.update({ onset_to_arm_command_ms: rel * 1000 });
        this.trajectory.setPlanned(e);
        this.arms.setTrajectory(e.joints);
        this.sound.mark(rel, 'arms');
        if (!this.live) this.arms.replay();
        break;
      case 'joints':
        this.trajectory.addExecuted(e);
        if (this.live) this.arms.pose(e.angles);
        break;
      case 'frame':
        this.pendingFrames.set(e.frame_id, e.view);
        if (e.view >= 0 && e.view < 3) {
          this.views[e.view].setTitle(`view ${e.view}: ${VIEW_NAMES[e.view]} = ${e.view_azimuth_deg.toFixed(1)}°`);
          this.sound.mark(rel, `view ${e.view}`);
        }
        break;
      case 'detections':
        if (e.view >= 0 && e.view < 3) {
          this.views[e.view].setDetections(e);
          if (Number.isFinite(e.detection_ms)) {
            this.detectionMs[e.view] = e.detection_ms;
            this.timings.update({ detection_ms: this.detectionMs.filter((x) => x !== undefined) });
          }
        }
        break;
      case 'sound_classes':
        this.sound.onClasses(e);
        this.sound.mark(rel, 'classes');
        if (Number.isFinite(e.classification_ms)) this.timings.update({ classification_ms: e.classification_ms });
        break;
      case 'scores': this.pie.setScores(e); break;
      case 'verdict':
        if (rel !== undefined) this.timings.update({ onset_to_verdict_ms: rel * 1000 });
        this.verdict.setVerdict(e);
        this.pie.setVerdict(e);
        for (const v of this.views) v.setHighlight(e.in_view ? e.object : null);
        this.sound.mark(rel, 'verdict');
        break;
      case 'speech':
        this.verdict.setSpeech(e.trial, e, { autoplay: this.live });
        break;
      case 'timings': this.timings.render(e); break;
      case 'trial_done':
        if (e.timings_ms && this.timings.tbody.dataset.state !== 'ready') this.timings.render(e.timings_ms);
        this.root.dataset.done = 'done';
        break;
      case 'trial_aborted':
        this.verdict.verdict.textContent = `aborted: ${e.reason}`;
        this.root.dataset.done = 'aborted';
        break;
      default: break;
    }
    return true;
  }

  // Everything the store has of a trial (GET /api/trials/{id}): its events so far and the views'
  // images from its media. Used by the stored-trial page and by the dashboard to catch up with
  // the running or last trial after a (re)load; live events that overlap are skipped by seq.
  async loadStored(t) {
    if (t.id !== this.trialId) this.reset(t.id);
    for (const e of t.events) this.handle(flatten(t.id, e));
    const images = new Set((t.media || []).map((m) => m.name));
    await Promise.all([0, 1, 2].map(async (i) => {
      if (!images.has(`view${i}.jpg`) || this.views[i].canvas.dataset.image === 'loaded') return;
      try {
        const res = await fetch(mediaUrl(t.id, `view${i}.jpg`));
        if (!res.ok) throw new Error(`view ${i} image: HTTP ${res.status}`);
        const bitmap = await createImageBitmap(await res.blob());
        if (this.trialId === t.id) this.views[i].setImage(bitmap);  // unless a newer trial took over meanwhile
      } catch (err) { console.warn(err.message); }
    }));
  }

  // The binary half of a live frame message.
  handleFrame(f) {
    if (f.trial !== this.trialId || f.view < 0 || f.view > 2) return false;
    this.views[f.view].setJpeg(f.jpeg).catch((err) => console.warn('frame decode failed', err.message));
    return true;
  }
}

// A stored event {seq, type, t, data} as a /ws-style flat event.
export function flatten(trialId, stored) {
  const data = stored.data && typeof stored.data === 'object' && !Array.isArray(stored.data) ? stored.data : { data: stored.data };
  return { ...data, type: stored.type, trial: trialId, t: stored.t, seq: stored.seq };
}
