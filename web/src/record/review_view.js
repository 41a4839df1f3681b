// The review step: joint-height trajectories over time with the trim window, a front-view stick
// figure of one frame, and the subject's median shoulder width and arm segment lengths.
// Indices into a frame (poseWorldLandmarks 11..16): 0 L shoulder, 1 R shoulder, 2 L elbow,
// 3 R elbow, 4 L wrist, 5 R wrist.
const SEGMENTS = [[0, 1, 'shoulders'], [0, 2, 'L upper arm'], [2, 4, 'L forearm'], [1, 3, 'R upper arm'], [3, 5, 'R forearm']];
const SERIES = [[4, 'L wrist', '#c2412d'], [5, 'R wrist', '#1f6fb2'], [2, 'L elbow', '#e8a33d'], [3, 'R elbow', '#5fa8d3']];

const JOINTS = ['L shoulder', 'R shoulder', 'L elbow', 'R elbow', 'L wrist', 'R wrist'];
let minVisibility = 0.5;  // joints seen with less are masked (the server interpolates them)
export function setMinVisibility(v) { minVisibility = v; }
const seen = (p) => p && p[3] >= minVisibility;
const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

function median(values) {
  if (!values.length) return NaN;
  const s = [...values].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

// Frames in which MediaPipe found a person.
export function personFrames(frames) {
  return frames.filter((f) => f).length;
}

// Joints masked in every frame (the server refuses those: nothing to interpolate from).
export function neverSeen(frames) {
  return JOINTS.filter((_, k) => !frames.some((f) => f && seen(f[k])));
}

export function bodyMeasures(frames) {
  const out = {};
  for (const [a, b, name] of SEGMENTS)
    out[name] = median(frames.filter((f) => f && seen(f[a]) && seen(f[b])).map((f) => dist(f[a], f[b])));
  return out;
}

export class ReviewView {
  constructor(els) { this.els = els; this.clip = null; }

  show(clip) {
    this.clip = clip;
    const last = clip.frames.length - 1;
    for (const el of [this.els.start, this.els.end, this.els.frame]) el.max = String(last);
    this.els.start.value = '0';
    this.els.end.value = String(last);
    this.els.frame.value = String(firstPerson(clip.frames));
    this.render();
  }

  // {start, end} with end exclusive, as the server takes it.
  trim() {
    const a = Number(this.els.start.value), b = Number(this.els.end.value);
    return { start: Math.min(a, b), end: Math.max(a, b) + 1 };
  }

  render() {
    if (!this.clip) return;
    const { start, end } = this.trim();
    const fps = this.clip.fps;
    this.els.startValue.textContent = `${(start / fps).toFixed(2)} s`;
    this.els.endValue.textContent = `${((end - 1) / fps).toFixed(2)} s`;
    const i = Number(this.els.frame.value);
    this.els.frameValue.textContent = `${i} (${(i / fps).toFixed(2)} s)${this.clip.frames[i] ? '' : ' – no person'}`;
    this.plot(start, end, i);
    this.stick(this.clip.frames[i]);
    const m = bodyMeasures(this.clip.frames.slice(start, end));
    const hidden = neverSeen(this.clip.frames.slice(start, end));
    this.els.measures.textContent = Object.entries(m).map(([k, v]) => `${k} ${Number.isFinite(v) ? v.toFixed(3) : '–'} m`).join(' · ')
      + (hidden.length ? ` · never seen with visibility ≥ ${minVisibility}: ${hidden.join(', ')}` : '');
  }

  plot(start, end, current) {
    const c = this.els.plot, g = c.getContext('2d');
    const frames = this.clip.frames, n = frames.length;
    const W = c.width, H = c.height, pad = 30;
    g.clearRect(0, 0, W, H);
    // Height above the hips: MediaPipe's y points down.
    let lo = Infinity, hi = -Infinity;
    for (const f of frames) if (f) for (const [k] of SERIES) if (seen(f[k])) { lo = Math.min(lo, -f[k][1]); hi = Math.max(hi, -f[k][1]); }
    if (!Number.isFinite(lo)) { lo = -0.5; hi = 0.5; }
    if (hi - lo < 0.1) { lo -= 0.05; hi += 0.05; }
    const x = (i) => pad + (W - 2 * pad) * (n > 1 ? i / (n - 1) : 0);
    const y = (v) => H - pad - (H - 2 * pad) * (v - lo) / (hi - lo);
    g.fillStyle = 'rgba(46, 125, 50, 0.08)';
    g.fillRect(x(start), pad, x(end - 1) - x(start), H - 2 * pad);
    g.strokeStyle = '#999';
    g.strokeRect(pad, pad, W - 2 * pad, H - 2 * pad);
    g.fillStyle = '#333';
    g.font = '11px sans-serif';
    g.fillText(`${hi.toFixed(2)} m`, 2, pad + 4);
    g.fillText(`${lo.toFixed(2)} m`, 2, H - pad + 4);
    g.fillText('0 s', pad, H - 10);
    g.fillText(`${((n - 1) / this.clip.fps).toFixed(1)} s`, W - pad - 24, H - 10);
    g.fillText(`joint height above the hips (masked where visibility < ${minVisibility})`, pad + 60, 16);
    SERIES.forEach(([k, , colour]) => {
      g.strokeStyle = colour;
      g.lineWidth = 2;
      g.beginPath();
      let drawing = false;
      frames.forEach((f, i) => {
        if (!f || !seen(f[k])) { drawing = false; return; }
        if (drawing) g.lineTo(x(i), y(-f[k][1])); else g.moveTo(x(i), y(-f[k][1]));
        drawing = true;
        if (n === 1) g.arc(x(i), y(-f[k][1]), 2, 0, 2 * Math.PI);
      });
      g.stroke();
    });
    // The legend goes over the curves, on a box, so it stays readable.
    g.fillStyle = 'rgba(255, 255, 255, 0.85)';
    g.fillRect(W - pad - 66, pad + 3, 62, 12 * SERIES.length + 4);
    SERIES.forEach(([, name, colour], s) => {
      g.fillStyle = colour;
      g.fillText(name, W - pad - 60, pad + 14 + 12 * s);
    });
    g.strokeStyle = '#222';
    g.lineWidth = 1;
    g.beginPath();
    g.moveTo(x(current), pad);
    g.lineTo(x(current), H - pad);
    g.stroke();
  }

  stick(frame) {
    const c = this.els.stick, g = c.getContext('2d');
    g.clearRect(0, 0, c.width, c.height);
    g.fillStyle = '#333';
    g.font = '12px sans-serif';
    if (!frame) { g.fillText('no person in this frame', 10, 20); return; }
    g.fillText('front view (as the camera sees it)', 10, 16);
    const s = c.width / 1.6;  // 1.6 m across
    const cx = c.width / 2, cy = c.height * 0.7;  // the hips (world origin)
    const px = (p) => [cx + p[0] * s, cy + p[1] * s];
    g.lineWidth = 4;
    g.lineCap = 'round';
    for (const [a, b] of SEGMENTS) {
      const ok = seen(frame[a]) && seen(frame[b]);
      g.strokeStyle = ok ? (a === 0 && b === 1 ? '#444' : (a % 2 === 0 && b % 2 === 0 ? '#c2412d' : '#1f6fb2')) : '#ccc';
      g.setLineDash(ok ? [] : [4, 4]);
      g.beginPath();
      g.moveTo(...px(frame[a]));
      g.lineTo(...px(frame[b]));
      g.stroke();
    }
    g.setLineDash([]);
    g.strokeStyle = '#bbb';
    g.lineWidth = 2;
    g.beginPath();  // torso down to the hips for orientation
    g.moveTo(...px([(frame[0][0] + frame[1][0]) / 2, (frame[0][1] + frame[1][1]) / 2]));
    g.lineTo(cx, cy);
    g.stroke();
  }
}

function firstPerson(frames) {
  const i = frames.findIndex((f) => f);
  return i < 0 ? 0 : i;
}
