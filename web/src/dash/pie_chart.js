// The Eq. 2 score pie (paper Fig. 10): one slice per instance/sound pair, the server's small
// shares already grouped as "others", the winning pair pulled out and outlined.
import { Chart, PieController, ArcElement, Legend, Tooltip } from 'chart.js';

Chart.register(PieController, ArcElement, Legend, Tooltip);

const PALETTE = ['#3b6fd8', '#e0803a', '#3aa76d', '#c24b6a', '#8a63c9', '#c9a227', '#2aa7b8', '#7d8597'];
const OTHERS = '#b8bec9';

export class PieChart {
  constructor(canvas, caption) {
    this.caption = caption;
    this.chart = new Chart(canvas, {
      type: 'pie',
      data: { labels: [], datasets: [{ data: [], backgroundColor: [], borderColor: [], borderWidth: [], offset: [] }] },
      options: {
        animation: false, responsive: true, maintainAspectRatio: false,
        plugins: {
          legend: { position: 'bottom', labels: { boxWidth: 12, font: { size: 11 } } },
          tooltip: { callbacks: { label: (c) => ` ${c.label}: ${(c.raw * 100).toFixed(1)} %` } },
        },
      },
    });
    this.clear();
  }

  clear() {
    this.scored = false;
    this.pie = [];
    this.winner = null;
    this.labels = [];
    this.set([], null);
    this.caption.textContent = 'waiting for scores…';
    this.caption.dataset.state = 'empty';
  }

  // pie: [{label, score, share, members?}]; winnerLabel: "instance / sound" or null.
  set(pie, winnerLabel) {
    const ds = this.chart.data.datasets[0];
    this.labels = pie.map((s) => s.label);
    this.winner = winnerLabel && this.labels.includes(winnerLabel) ? winnerLabel : null;
    this.chart.data.labels = pie.map((s) => `${s.label} (${(s.share * 100).toFixed(0)} %)`);
    ds.data = pie.map((s) => s.share);
    ds.backgroundColor = pie.map((s, i) => (s.label === 'others' ? OTHERS : PALETTE[i % PALETTE.length]));
    ds.borderColor = pie.map((s) => (s.label === this.winner ? '#111' : '#fff'));
    ds.borderWidth = pie.map((s) => (s.label === this.winner ? 3 : 1));
    ds.offset = pie.map((s) => (s.label === this.winner ? 18 : 0));
    this.chart.update();
    // For tests and screen readers: the slices and the winner as plain data.
    this.chart.canvas.dataset.labels = JSON.stringify(this.labels);
    this.chart.canvas.dataset.winner = this.winner || '';
    this.chart.canvas.setAttribute('aria-label', pie.map((s) => `${s.label} ${(s.share * 100).toFixed(0)} %`).join(', '));
    if (this.scored) {
      this.caption.textContent = !pie.length ? 'no pair could be scored' : this.winner ? `winner: ${this.winner}` : 'no winner in view';
      this.caption.dataset.state = 'ready';
    }
  }

  // Called when the pair scores arrive before the verdict: the best pair is provisional.
  setScores(scores) { this.scored = true; this.pie = scores.pie || []; this.set(this.pie, null); }

  setVerdict(verdict) {
    const label = verdict.in_view && verdict.instance && verdict.sound ? `${verdict.instance} / ${verdict.sound}` : null;
    this.set(this.pie || [], label);
  }
}
