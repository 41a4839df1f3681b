// The scenario library: built-in and user scenarios with a run button each (user ones also edit
// and delete), and a form that creates or edits a user scenario from an uploaded sound and scene
// objects with photos (multipart PUT). The form offers only what the server accepts: the sound
// classifier's classes, the objects the detector can report, and those objects or "not in view"
// as the expected verdict (GET /api/scenarios → vocabulary).
export class ScenarioLibrary {
  // enabledFor(el): whether an operator control may be used now (token, stream, E-STOP); the
  // rows and buttons this library adds later follow it like the page's other controls.
  constructor(root, rest, { onMessage, onList, enabledFor = () => Boolean(rest.tokenSource()) }) {
    this.root = root;
    this.rest = rest;
    this.say = onMessage;
    this.onList = onList;
    this.enabledFor = enabledFor;
    this.vocabulary = { sound_classes: [], objects: [], verdicts: ['not in view'] };
    this.editing = null;  // the user scenario being edited: {name, scenario, files}
    this.list = root.querySelector('#scenario-list');
    this.form = root.querySelector('#scenario-form');
    this.objects = root.querySelector('#scenario-objects');
    root.querySelector('#add-object').addEventListener('click', () => this.addObjectRow());
    root.querySelector('#sc-cancel').addEventListener('click', () => this.stopEditing());
    this.form.addEventListener('submit', (ev) => { ev.preventDefault(); this.create(); });
  }

  setVocabulary(v) {
    if (!v) return;
    this.vocabulary = v;
    const fill = (select, values) => {
      const current = select.value;
      select.replaceChildren(...values.map((x) => new Option(x.replaceAll('_', ' '), x)));
      if (values.includes(current)) select.value = current;
    };
    fill(this.form.querySelector('#sc-class'), v.sound_classes);
    fill(this.form.querySelector('#sc-expected'), v.verdicts);
    for (const sel of this.objects.querySelectorAll('.obj-object')) fill(sel, v.objects);
    if (!this.objects.querySelector('.object-row')) this.addObjectRow();
  }

  async refresh() {
    const r = await this.rest.get('/api/scenarios');
    this.setVocabulary(r.vocabulary);
    const items = r.scenarios || [];
    this.list.replaceChildren(...items.map((s) => {
      const li = document.createElement('li');
      li.dataset.scenario = s.name;
      const run = document.createElement('button');
      run.type = 'button';
      run.className = 'op moves run-scenario';
      run.textContent = 'run';
      run.dataset.scenario = s.name;
      run.disabled = !this.enabledFor(run);
      run.addEventListener('click', () => this.run(s.name));
      const title = document.createElement('strong');
      title.textContent = s.name;
      const meta = document.createElement('span');
      meta.className = 'small';
      meta.textContent = ` ${s.source} · expects ${s.expected_verdict ?? '?'}`;
      const desc = document.createElement('div');
      desc.className = 'small';
      desc.textContent = s.description || '';
      li.append(run, ' ', title, meta);
      if (s.source === 'user') {
        const edit = document.createElement('button');
        edit.type = 'button';
        edit.className = 'op edit-scenario';
        edit.textContent = 'edit';
        edit.addEventListener('click', () => this.edit(s.name));
        const del = document.createElement('button');
        del.type = 'button';
        del.className = 'op delete-scenario';
        del.textContent = 'delete';
        del.addEventListener('click', () => this.remove(s.name));
        edit.disabled = !this.enabledFor(edit);
        del.disabled = !this.enabledFor(del);
        li.append(' ', edit, ' ', del);
      }
      li.append(desc);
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

  async remove(name) {
    if (!window.confirm(`Delete the scenario "${name}" and its files?`)) return;
    try {
      await this.rest.request(`/api/scenarios/${encodeURIComponent(name)}`, { method: 'DELETE' });
      this.say(`scenario ${name} deleted`);
      if (this.editing?.name === name) this.stopEditing();
      await this.refresh();
    } catch (err) { this.say(`delete ${name}: ${err.message} (HTTP ${err.status})`, true); }
  }

  // Fills the form with a stored user scenario; files not chosen again are kept on the server.
  async edit(name) {
    try {
      const r = await this.rest.get(`/api/scenarios/${encodeURIComponent(name)}`);
      const sc = r.scenario;
      this.editing = { name, scenario: sc, files: r.files || [] };
      const f = this.form;
      f.querySelector('#sc-name').value = name;
      f.querySelector('#sc-name').readOnly = true;
      f.querySelector('#sc-description').value = sc.description || '';
      f.querySelector('#sc-class').value = sc.sound?.class ?? '';
      f.querySelector('#sc-azimuth').value = sc.sound?.azimuth_deg ?? 0;
      f.querySelector('#sc-distance').value = sc.sound?.distance_m ?? 2;
      f.querySelector('#sc-expected').value = sc.expected_verdict ?? '';
      f.querySelector('#sc-sound').value = '';  // the stored sound stays unless another is chosen
      f.querySelector('#sc-sound').required = false;
      f.querySelector('#sc-sound-current').textContent = sc.sound?.file ? `current: ${baseName(sc.sound.file)}` : '';
      this.objects.replaceChildren();
      for (const o of sc.scene?.objects || []) this.addObjectRow(o);
      f.querySelector('#sc-submit').textContent = 'save changes';
      f.querySelector('#sc-cancel').hidden = false;
      f.closest('details').open = true;
      this.say(`editing ${name}`);
    } catch (err) { this.say(`edit ${name}: ${err.message} (HTTP ${err.status})`, true); }
  }

  stopEditing() {
    this.editing = null;
    const f = this.form;
    f.reset();
    f.querySelector('#sc-name').readOnly = false;
    f.querySelector('#sc-sound').required = true;
    f.querySelector('#sc-sound-current').textContent = '';
    f.querySelector('#sc-submit').textContent = 'save scenario';
    f.querySelector('#sc-cancel').hidden = true;
    this.objects.replaceChildren();
    this.addObjectRow();
  }

  addObjectRow(existing = null) {
    const row = document.createElement('fieldset');
    row.className = 'object-row';
    const objects = this.vocabulary.objects;
    row.innerHTML = `
      <label>object <select class="op obj-object">${objects.map((o) => `<option value="${o}">${o}</option>`).join('')}</select></label>
      <label>photo <input type="file" class="op obj-photo" accept="image/jpeg,image/png"${existing ? '' : ' required'}></label>
      <span class="small obj-photo-current"></span>
      <label>azimuth ° <input type="number" class="op obj-azimuth" min="-180" max="180" step="any" value="0" required></label>
      <label>distance m <input type="number" class="op obj-distance" min="0.3" max="30" step="any" value="2"></label>
      <label>height m <input type="number" class="op obj-height" min="0.05" max="5" step="any" value="0.6"></label>
      <button type="button" class="op remove-object">remove</button>`;
    row.querySelector('.remove-object').addEventListener('click', () => row.remove());
    if (existing) {
      row.dataset.photo = existing.photo;  // kept unless a new photo is chosen
      row.querySelector('.obj-object').value = existing.object;
      row.querySelector('.obj-photo-current').textContent = `current: ${baseName(existing.photo)}`;
      row.querySelector('.obj-azimuth').value = existing.azimuth_deg ?? 0;
      row.querySelector('.obj-distance').value = existing.distance_m ?? 2;
      row.querySelector('.obj-height').value = existing.height_m ?? 0.6;
    }
    for (const el of row.querySelectorAll('.op')) el.disabled = !this.enabledFor(el);
    this.objects.append(row);
  }

  async create() {
    const f = this.form;
    const name = f.querySelector('#sc-name').value.trim();
    const sound = f.querySelector('#sc-sound').files[0];
    const editing = this.editing && this.editing.name === name ? this.editing : null;
    if (!sound && !editing) { this.say('choose a sound file', true); return; }
    const form = new FormData();
    // A new upload gets a fresh name, so that an edit never clobbers a file the stored scenario
    // still names until the save succeeds.
    const stamp = Date.now().toString(36);
    const safe = (prefix, file) => `${prefix}-${stamp}${(file.name.match(/\.[A-Za-z0-9]+$/) || [''])[0].toLowerCase()}`;
    let soundName = editing ? relativeName(editing.scenario.sound?.file, editing) : '';
    if (sound) {
      soundName = safe('sound', sound);
      form.append('sound', sound, soundName);
    }
    const objects = [];
    [...this.objects.querySelectorAll('.object-row')].forEach((row, i) => {
      const photo = row.querySelector('.obj-photo').files[0];
      let photoName = row.dataset.photo ? relativeName(row.dataset.photo, editing) : '';
      if (photo) {
        photoName = safe(`photo${i}`, photo);
        form.append(`photo${i}`, photo, photoName);
      }
      if (!photoName) return;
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
      this.stopEditing();  // an empty form again (and no file left chosen for the next one)
      await this.refresh();
    } catch (err) {
      const field = err.detail?.field ? ` (field ${err.detail.field})` : '';
      this.say(`save ${name}: ${err.message}${field} (HTTP ${err.status})`, true);
    }
  }
}

function baseName(path) { return String(path ?? '').split('/').pop(); }

// A stored scenario names its own uploads by absolute path (resolved when it was saved); sent
// back, they become the bare file names again. Files elsewhere (a Debian sound) stay absolute.
function relativeName(path, editing) {
  if (!path) return '';
  const base = baseName(path);
  return editing && editing.files.includes(base) ? base : path;
}
