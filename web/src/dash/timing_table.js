// The per-trial stage timing table next to the paper's Table 2 averages. Per-picture and
// per-image rows are the means of the three views; -1 from the server means "not reached".
const ROWS = [
  ['Robot\'s movement delay after sound occurrence', (t) => t.onset_to_first_command_ms, 0.86],
  ['Taking pictures and saving (per picture)', (t) => mean(t.capture_ms), 1.92],
  ['Object detection (per image)', (t) => mean(t.detection_ms), 0.934],
  ['Sound classification', (t) => t.classification_ms, 0.124],
  ['Communication delay', () => undefined, 1.21],
  ['Onset detected + localised', (t) => t.onset_to_detection_ms],
  ['Arm command sent', (t) => t.onset_to_arm_command_ms],
  ['Motion generation', (t) => t.motion_generation_ms],
  ['Retargeting', (t) => t.retarget_ms],
  ['Head/body turn', (t) => t.turn_ms],
  ['Waiting for the clip', (t) => t.clip_wait_ms],
  ['Scoring (Eq. 2)', (t) => t.scoring_ms],
  ['Onset → verdict', (t) => t.onset_to_verdict_ms],
  ['Speech', (t) => t.speech_ms],
  ['Total', (t) => t.total_ms],
];

function mean(v) {
  if (!Array.isArray(v)) return v;
  const ok = v.filter((x) => Number.isFinite(x) && x >= 0);
  return ok.length ? ok.reduce((a, b) => a + b, 0) / ok.length : -1;
}

export class TimingTable {
  constructor(tbody) { this.tbody = tbody; this.clear(); }

  clear() { this.partial = {}; this.render(null); }

  // While the trial runs: the stages known so far (from its events), the rest "–"; the final
  // timings event replaces them all.
  update(fields) {
    if (this.tbody.dataset.state === 'ready') return;
    Object.assign(this.partial, fields);
    this.render(this.partial, true);
  }

  // timings: StageTimings JSON (milliseconds).
  render(timings, partial = false) {
    this.tbody.replaceChildren();
    this.tbody.dataset.state = !timings ? 'empty' : partial ? 'partial' : 'ready';
    for (const [label, get, paper] of ROWS) {
      const tr = document.createElement('tr');
      tr.dataset.label = label;
      const ms = timings ? get(timings) : undefined;
      const value = partial
        ? (ms === undefined || !Number.isFinite(ms) || ms < 0 ? '–' : (ms / 1000).toFixed(3))
        : ms === undefined ? 'n/a (sim)' : ms < 0 ? 'not reached' : (ms / 1000).toFixed(3);
      const cells = [label, !timings ? '…' : value, paper === undefined ? '' : paper.toFixed(3)];
      for (const [i, text] of cells.entries()) {
        const td = document.createElement('td');
        td.textContent = text;
        if (i > 0) td.className = 'num';
        tr.append(td);
      }
      this.tbody.append(tr);
    }
  }
}
