// Arm joint trajectories (paper Fig. 7): one small plot per arm joint, the planned trajectory
// (motion_planned) against the executed angles (joints events), with the joint's limits from
// the robot model drawn as dashed lines. Time axis: seconds since the sound onset.
import { Chart, LineController, LineElement, PointElement, LinearScale, Legend, Tooltip } from 'chart.js';

Chart.register(LineController, LineElement, PointElement, LinearScale, Legend, Tooltip);

export const ARM_JOINTS = ['LShoulderPitch', 'LShoulderRoll', 'LElbowYaw', 'LElbowRoll', 'LWristYaw',
  'RShoulderPitch', 'RShoulderRoll', 'RElbowYaw', 'RElbowRoll', 'RWristYaw'];
const DEG = 180 / Math.PI;

export class TrajectoryPlot {
  constructor(container, status) {
    this.container = container;
    this.status = status;
    this.limits = {};
    this.charts = new Map();
    for (const name of ARM_JOINTS) {
      const cell = document.createElement('div');
      cell.className = 'joint-plot';
      const canvas = document.createElement('canvas');
      canvas.dataset.joint = name;
      cell.append(canvas);
      container.append(cell);
      this.charts.set(name, new Chart(canvas, {
        type: 'line',
        // Chart.js draws the lowest `order` last, i.e. on top: the executed angles over the plan
        // (where they follow it closely the plan would otherwise hide them), limits underneath.
        data: { datasets: [
          { label: 'planned', data: [], borderColor: '#3b6fd8', borderWidth: 1.5, pointRadius: 0, order: 1 },
          { label: 'executed', data: [], borderColor: '#e0803a', borderWidth: 2, pointRadius: 0, borderDash: [], order: 0 },
          { label: 'limits', data: [], borderColor: '#c2412d', borderWidth: 1, pointRadius: 0, borderDash: [4, 3], order: 2 },
          { label: '', data: [], borderColor: '#c2412d', borderWidth: 1, pointRadius: 0, borderDash: [4, 3], order: 2 },
        ] },
        options: {
          animation: false, responsive: true, maintainAspectRatio: false, parsing: false, normalized: true,
          scales: {
            x: { type: 'linear', title: { display: false }, ticks: { font: { size: 9 }, maxTicksLimit: 5 } },
            y: { type: 'linear', ticks: { font: { size: 9 }, maxTicksLimit: 5 } },
          },
          plugins: {
            title: { display: false },
            legend: { display: false },
            tooltip: { enabled: false },
          },
        },
        plugins: [{ id: 'jointName', afterDraw: (chart) => {
          const { ctx, chartArea } = chart;
          ctx.save();
          ctx.font = '600 10px system-ui, sans-serif';
          ctx.fillStyle = '#1d2433';
          ctx.fillText(`${name} (°)`, chartArea.left + 4, chartArea.top + 11);
          ctx.restore();
        } }],
      }));
    }
    this.clear();
  }

  // limits: {JointName: {min_rad, max_rad}} from the robot model.
  setLimits(limits) { this.limits = limits || {}; this.redraw(); }

  clear() {
    this.planned = null;
    this.executed = new Map(ARM_JOINTS.map((n) => [n, []]));
    this.container.dataset.planned = '0';
    this.container.dataset.executed = '0';
    this.status.textContent = 'waiting for the motion plan…';
    this.redraw();
  }

  // data: motion_planned event (t = onset-relative time of the arm command).
  setPlanned(event) {
    const j = event.joints;
    const t0 = event.t || 0;
    this.planned = new Map();
    j.joint_names.forEach((name, idx) => {
      this.planned.set(name, j.times_s.map((ts, k) => ({ x: t0 + ts, y: j.angles[k][idx] * DEG })));
    });
    this.container.dataset.planned = String(j.times_s.length);
    this.status.textContent = `planned: ${event.fear_class} (${j.times_s.length} keys, ${j.times_s.at(-1)?.toFixed(2)} s)`;
    this.redraw();
  }

  addExecuted(event) {
    let n = 0;
    for (const name of ARM_JOINTS) {
      const a = event.angles?.[name];
      if (typeof a !== 'number') continue;
      const points = this.executed.get(name);
      points.push({ x: event.t, y: a * DEG });
      // Stored and live samples can arrive out of order after a catch-up: keep the line in time order.
      if (points.length > 1 && points.at(-2).x > event.t) points.sort((p, q) => p.x - q.x);
      n = points.length;
    }
    if (n) this.container.dataset.executed = String(n);
    this.scheduleRedraw();
  }

  scheduleRedraw() {
    if (this.pending) return;
    this.pending = requestAnimationFrame(() => { this.pending = null; this.redraw(); });
  }

  redraw() {
    for (const [name, chart] of this.charts) {
      const planned = this.planned?.get(name) || [];
      const executed = this.executed?.get(name) || [];
      const xs = [...planned, ...executed].map((p) => p.x);
      const x0 = xs.length ? Math.min(0, ...xs) : 0;
      const x1 = xs.length ? Math.max(...xs) : 1;
      const lim = this.limits[name];
      const ds = chart.data.datasets;
      ds[0].data = planned;
      ds[1].data = executed;
      ds[2].data = lim ? [{ x: x0, y: lim.min_rad * DEG }, { x: x1, y: lim.min_rad * DEG }] : [];
      ds[3].data = lim ? [{ x: x0, y: lim.max_rad * DEG }, { x: x1, y: lim.max_rad * DEG }] : [];
      chart.options.scales.x.min = x0;
      chart.options.scales.x.max = x1;
      chart.update('none');
      // What the chart draws last (on top), for tests and for anyone inspecting the page.
      chart.canvas.dataset.top = chart.getSortedVisibleDatasetMetas()[0]?.label ?? '';
    }
  }
}
