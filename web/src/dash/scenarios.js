// The scenario library: built-in and user scenarios with a run button each, and a form that
// creates a user scenario from an uploaded sound and scene objects with photos (multipart PUT).
export const OBJECTS = ['dog', 'human', 'window', 'door', 'television'];

export class ScenarioLibrary {
  constructor(root, rest, { onMessage, onList }) {
    this.root = root;
    this.rest = rest;
    this.say = onMessage;
    this.onList = onList;
    this.list = root.querySelector('#scenario-list');
    this.form = root.querySelector('#scenario-form');
    this.objects = root.querySelector('#scenario-objects');
    root.querySelector('#add-object').addEventListener('click', () => this.addObjectRow());
    this.form.addEventListener('submit', (ev) => { ev.preventDefault(); this.create(); });
    this.addObjectRow();
  }

  async refresh() {
    const r = await this.rest.get('/api/scenarios');
    const items = r.scenarios || [];
    this.list.replaceChildren(...items.map((s) => {
      const li = document.createElement('li');
      li.dataset.scenario = s.name;
      const run = document.createElement('button');
      run.type = 'button';
      run.className = 'op run-scenario';
      run.textContent = 'run';
      run.dataset.scenario = s.name;
      run.disabled = !this.rest.tokenSource();
      run.addEventListener('click', () => this.run(s.name));
      const title = document.createElement('strong');
      title.textContent = s.name;
      const meta = document.createElement('span');
      meta.className = 'small';
      meta.textContent = ` ${s.source} · expects ${s.expected_verdict ?? '?'}`;
      const desc = document.createElement('div');
      desc.className = 'small';
      desc.textContent = s.description || '';
      li.append(run, ' ', title, meta, desc);
      return li;
    }));
    this.onList?.(items);
  }

  async run(name) {
    const seed = this.root.querySelector('#run-seed').value;
    try {
      const r = await this.rest.post(`/api/scenarios/${encodeURIComponent(name)}/run`, seed === '' ? {} : { seed: Number(seed) });
      this.say(`running ${name}: trial ${r.trial_id}`);
      return r.trial_id;
    } catch (err) { this.say(`run ${name}: ${err.message} (HTTP ${err.status})`, true); return null; }
  }

  addObjectRow() {
    const row = document.createElement('fieldset');
    row.className = 'object-row';
    row.innerHTML = `
      <label>object <select class="op obj-object">${OBJECTS.map((o) => `<option>${o}</option>`).join('')}</select></label>
      <label>photo <input type="file" class="op obj-photo" accept="image/jpeg,image/png" required></label>
      <label>azimuth ° <input type="number" class="op obj-azimuth" min="-180" max="180" step="any" value="0" required></label>
      <label>distance m <input type="number" class="op obj-distance" min="0.3" max="30" step="any" value="2"></label>
      <label>height m <input type="number" class="op obj-height" min="0.05" max="5" step="any" value="0.6"></label>
      <button type="button" class="op remove-object">remove</button>`;
    row.querySelector('.remove-object').addEventListener('click', () => row.remove());
    for (const el of row.querySelectorAll('.op')) el.disabled = !this.rest.tokenSource();
    this.objects.append(row);
  }

  async create() {
    const f = this.form;
    const name = f.querySelector('#sc-name').value.trim();
    const sound = f.querySelector('#sc-sound').files[0];
    if (!sound) { this.say('choose a sound file', true); return; }
    const form = new FormData();
    const safe = (prefix, file) => `${prefix}${(file.name.match(/\.[A-Za-z0-9]+$/) || [''])[0].toLowerCase()}`;
    const soundName = safe('sound', sound);
    form.append('sound', sound, soundName);
    const objects = [];
    [...this.objects.querySelectorAll('.object-row')].forEach((row, i) => {
      const photo = row.querySelector('.obj-photo').files[0];
      if (!photo) return;
      const photoName = safe(`photo${i}`, photo);
      form.append(`photo${i}`, photo, photoName);
      objects.push({ object: row.querySelector('.obj-object').value, photo: photoName,
        azimuth_deg: Number(row.querySelector('.obj-azimuth').value),
        distance_m: Number(row.querySelector('.obj-distance').value),
        height_m: Number(row.querySelector('.obj-height').value) });
    });
    const scenario = {
      name, description: f.querySelector('#sc-description').value,
      sound: { file: soundName, class: f.querySelector('#sc-class').value.trim(),
        azimuth_deg: Number(f.querySelector('#sc-azimuth').value), distance_m: Number(f.querySelector('#sc-distance').value) },
      scene: { objects },
      expected_verdict: f.querySelector('#sc-expected').value.trim(),
    };
    form.append('scenario', JSON.stringify(scenario));
    try {
      await this.rest.putForm(`/api/scenarios/${encodeURIComponent(name)}`, form);
      this.say(`scenario ${name} saved`);
      await this.refresh();
    } catch (err) { this.say(`save ${name}: ${err.message}${err.detail ? ` — ${JSON.stringify(err.detail)}` : ''} (HTTP ${err.status})`, true); }
  }
}
