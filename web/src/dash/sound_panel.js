// The sound: a level meter (live audio_level messages when the hearing stream sends them, the
// onset's level otherwise), a trial timeline with the onset marker and stage events, a polar
// plot of the estimated azimuth (and the simulation's ground truth), and class probabilities.
const FLOOR_DB = -90;

export class SoundPanel {
  constructor(root) {
    this.meter = root.querySelector('.meter-fill');
    this.peakMark = root.querySelector('.meter-peak');
    this.meterText = root.querySelector('.meter-text');
    this.timeline = root.querySelector('canvas.timeline');
    this.polar = root.querySelector('canvas.polar');
    this.polarText = root.querySelector('.polar-text');
    this.classes = root.querySelector('.class-bars');
    this.clear();
  }

  clear() {
    this.onset = null;
    this.marks = [];
    if (this.timeline) delete this.timeline.dataset.marks;
    delete this.polarText.dataset.reaimed;
    this.classes.replaceChildren();
    this.classes.dataset.count = '0';
    this.polarText.textContent = '–';
    this.setLevel(null);
    this.drawPolar();
    this.drawTimeline();
  }

  // A live audio_level message: RMS and peak dBFS per microphone, ~10 per second.
  setLive(m) {
    const rms = Array.isArray(m.rms_dbfs) ? m.rms_dbfs : [];
    const peak = Array.isArray(m.peak_dbfs) ? m.peak_dbfs : [];
    if (!rms.length) return;
    const loudest = Math.max(...rms);
    this.setLevel(loudest, 'live RMS');
    const names = ['front', 'rear', 'left', 'right'];
    const top = peak.length ? Math.max(...peak) : NaN;
    this.meterText.textContent += `${Number.isFinite(top) ? `, peak ${top.toFixed(1)}` : ''} · ` +
      rms.map((r, i) => `${names[i] ?? i} ${r.toFixed(0)}`).join(' ');
    this.meter.parentElement.dataset.live = String(Number(this.meter.parentElement.dataset.live || 0) + 1);
    if (this.peakMark && Number.isFinite(top)) {
      const frac = Math.max(0, Math.min(1, (top - FLOOR_DB) / -FLOOR_DB));
      this.peakMark.style.left = `${(frac * 100).toFixed(1)}%`;
      this.peakMark.hidden = false;
    }
  }

  setLevel(dbfs, label = 'level') {
    const v = Number.isFinite(dbfs) ? dbfs : FLOOR_DB;
    const frac = Math.max(0, Math.min(1, (v - FLOOR_DB) / -FLOOR_DB));
    this.meter.style.width = `${(frac * 100).toFixed(1)}%`;
    this.meter.classList.toggle('hot', v > -12);
    this.meterText.textContent = Number.isFinite(dbfs) ? `${label} ${dbfs.toFixed(1)} dBFS` : 'no level yet';
  }

  onLoudSound(e) {
    if (e.ignored) return;
    this.onset = e;
    delete this.polarText.dataset.reaimed;
    if (!Number(this.meter.parentElement.dataset.live)) this.setLevel(e.level_dbfs, 'onset');
    const truth = Number.isFinite(e.true_azimuth_deg) ? `, true ${e.true_azimuth_deg.toFixed(1)}°` : '';
    const level = Number.isFinite(e.level_dbfs) ? `, onset ${e.level_dbfs.toFixed(1)} dBFS` : '';
    this.polarText.textContent = `estimated ${e.azimuth_deg.toFixed(1)}°${truth}, confidence ${(e.confidence * 100).toFixed(0)} %${level}`;
    this.drawPolar();
    this.mark(0, 'onset');
  }

  // The turn was re-aimed on the hearing's longer look (sound_direction): draw and name that one.
  onSoundDirection(e, rel) {
    if (!this.onset) return;
    const first = this.onset.azimuth_deg;
    this.onset = { ...this.onset, azimuth_deg: e.azimuth_deg, confidence: e.confidence };
    const truth = Number.isFinite(this.onset.true_azimuth_deg) ? `, true ${this.onset.true_azimuth_deg.toFixed(1)}°` : '';
    this.polarText.textContent = `estimated ${e.azimuth_deg.toFixed(1)}° (first ${first.toFixed(1)}°, re-aimed)${truth}, confidence ${(e.confidence * 100).toFixed(0)} %`;
    this.polarText.dataset.reaimed = 'true';
    this.drawPolar();
    this.mark(rel, 're-aim');
  }

  // A stage event at t seconds after the onset, for the timeline.
  mark(t, label) {
    if (!Number.isFinite(t)) return;
    this.marks.push({ t, label });
    this.timeline.dataset.marks = this.marks.map((m) => m.label).join(',');  // what the canvas shows, for tests
    this.drawTimeline();
  }

  onClasses(e) {
    this.classes.replaceChildren();
    for (const c of e.classes.slice(0, 8)) {
      const row = document.createElement('div');
      row.className = 'bar-row';
      row.dataset.name = c.name;
      const name = document.createElement('span');
      name.textContent = c.name;
      const bar = document.createElement('span');
      bar.className = 'bar';
      const fill = document.createElement('span');
      fill.style.width = `${(c.p * 100).toFixed(1)}%`;
      bar.append(fill);
      const p = document.createElement('span');
      p.className = 'num';
      p.textContent = `${(c.p * 100).toFixed(1)} %`;
      row.append(name, bar, p);
      this.classes.append(row);
    }
    this.classes.dataset.count = String(e.classes.length);
  }

  setup(canvas, height) {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth || 200;
    canvas.style.height = `${height}px`;
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(height * dpr);
    const g = canvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    return { g, w, h: height };
  }

  drawTimeline() {
    const { g, w, h } = this.setup(this.timeline, 58);
    g.clearRect(0, 0, w, h);
    const tMax = Math.max(1, ...this.marks.map((m) => m.t)) * 1.05;
    const x = (t) => 8 + ((w - 16) * t) / tMax;
    g.strokeStyle = '#8a93a6';
    g.beginPath(); g.moveTo(8, 30); g.lineTo(w - 8, 30); g.stroke();
    g.font = '10px system-ui, sans-serif';
    g.fillStyle = '#5b6478';
    g.fillText(`0 … ${tMax.toFixed(1)} s after the onset`, 8, 52);
    let row = 0;
    for (const m of this.marks) {
      const isOnset = m.label === 'onset';
      g.strokeStyle = isOnset ? '#c2412d' : '#3b6fd8';
      g.lineWidth = isOnset ? 3 : 1.5;
      g.beginPath(); g.moveTo(x(m.t), isOnset ? 8 : 22); g.lineTo(x(m.t), 38); g.stroke();
      g.fillStyle = isOnset ? '#c2412d' : '#1d2433';
      g.fillText(m.label, Math.min(x(m.t) + 2, w - 40), isOnset ? 10 : (row++ % 2 ? 44 : 20));
    }
    g.lineWidth = 1;
  }

  drawPolar() {
    const { g, w, h } = this.setup(this.polar, 170);
    const cx = w / 2, cy = h / 2, r = Math.min(w, h) / 2 - 22;
    g.clearRect(0, 0, w, h);
    g.strokeStyle = '#c9ced8';
    for (const f of [1, 0.66, 0.33]) { g.beginPath(); g.arc(cx, cy, r * f, 0, 2 * Math.PI); g.stroke(); }
    g.font = '10px system-ui, sans-serif';
    g.fillStyle = '#5b6478';
    g.textAlign = 'center';
    // NAO convention: 0° ahead (up on screen), + to the left.
    for (const a of [0, 90, 180, -90]) {
      const p = this.dir(a, r + 9);
      g.fillText(`${a}°`, cx + p.x, cy + p.y + 3);
    }
    g.textAlign = 'left';
    const ray = (deg, color, width, dash) => {
      const p = this.dir(deg, r);
      g.strokeStyle = color; g.lineWidth = width; g.setLineDash(dash);
      g.beginPath(); g.moveTo(cx, cy); g.lineTo(cx + p.x, cy + p.y); g.stroke();
      g.setLineDash([]); g.lineWidth = 1;
      g.fillStyle = color; g.beginPath(); g.arc(cx + p.x, cy + p.y, 4, 0, 2 * Math.PI); g.fill();
    };
    if (this.onset) ray(this.onset.azimuth_deg, '#c2412d', 3, []);
    if (this.onset && Number.isFinite(this.onset.true_azimuth_deg)) {
      ray(this.onset.true_azimuth_deg, '#2e9d5b', 1.5, [4, 3]);
      const p = this.dir(this.onset.true_azimuth_deg, r);
      g.strokeStyle = '#2e9d5b'; g.lineWidth = 2;
      g.beginPath(); g.arc(cx + p.x, cy + p.y, 8, 0, 2 * Math.PI); g.stroke(); g.lineWidth = 1;
    }
    g.font = '10px system-ui, sans-serif';
    g.fillStyle = '#c2412d'; g.fillText('— estimated', 2, h - 16);
    if (this.onset && Number.isFinite(this.onset.true_azimuth_deg)) { g.fillStyle = '#2e9d5b'; g.fillText('○ true (sim)', 2, h - 4); }
    g.fillStyle = '#1d2433';
    g.beginPath(); g.arc(cx, cy, 5, 0, 2 * Math.PI); g.fill();
  }

  dir(deg, radius) {
    const a = (deg * Math.PI) / 180;
    return { x: -Math.sin(a) * radius, y: -Math.cos(a) * radius };
  }
}
