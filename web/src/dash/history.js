// Stored trials, newest first, filtered by session, scenario and verdict; each links to its
// replay page and can be made into a video (either style) from its row.
import { videoMaker } from './video_maker.js';

export class History {
  constructor(root, rest) {
    this.root = root;
    this.rest = rest;
    this.tbody = root.querySelector('#history tbody');
    this.filters = root.querySelector('#history-filters');
    this.filters.addEventListener('change', () => this.refresh());
    this.filters.addEventListener('submit', (ev) => { ev.preventDefault(); this.refresh(); });
  }

  setOptions(select, values) {
    const current = select.value;
    select.replaceChildren(new Option('any', ''), ...values.map((v) => new Option(v.label ?? v, v.value ?? v)));
    select.value = values.some((v) => (v.value ?? v) === current) ? current : '';
  }

  async loadFilterOptions(scenarios) {
    this.setOptions(this.filters.querySelector('[name=scenario]'), scenarios.map((s) => s.name));
    await this.loadSessions();
  }

  async loadSessions() {
    const sessions = await this.rest.get('/api/sessions');
    const list = sessions.sessions || sessions || [];
    this.setOptions(this.filters.querySelector('[name=session]'),
      list.map((s) => ({ value: s.id, label: `${s.id}${s.participant ? ` (${s.participant})` : ''}` })));
  }

  async refresh() {
    await this.loadSessions();
    const q = new URLSearchParams();
    for (const key of ['session', 'scenario', 'verdict']) {
      const v = this.filters.querySelector(`[name=${key}]`).value.trim();
      if (v) q.set(key, v);
    }
    q.set('limit', '50');
    const r = await this.rest.get(`/api/trials?${q}`);
    this.tbody.replaceChildren(...r.trials.map((t) => {
      const tr = document.createElement('tr');
      tr.dataset.trial = t.id;
      const cells = [new Date(t.started_at * 1000).toLocaleTimeString(), t.scenario || '(trigger)',
        t.verdict ?? '', t.status, t.fear_class ?? '', t.session_id ?? ''];
      const link = document.createElement('a');
      link.href = `trial.html?id=${encodeURIComponent(t.id)}`;
      link.textContent = t.id;
      const first = document.createElement('td');
      first.append(link);
      tr.append(first);
      for (const c of cells) { const td = document.createElement('td'); td.textContent = c; tr.append(td); }
      const video = document.createElement('td');
      if (t.status === 'done') video.append(videoMaker(this.rest, t.id));
      tr.append(video);
      return tr;
    }));
    this.root.querySelector('#history-total').textContent = `${r.total} trial(s)`;
  }
}
