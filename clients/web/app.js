/* rotord dashboard: submit a request, follow the jobs, plot the results.
 *
 * Plain JavaScript, no libraries, no network beyond the daemon that served
 * the page.  Parts, top to bottom:
 *   api      fetch with the bearer token (kept in sessionStorage)
 *   models   the model JSON, one shaft or several (no disk or shaft name
 *            assumed): disks, bearings, output node names, plot labels
 *   form     presets (GET /v1/presets, or paper alone on a daemon without
 *            it), rub boxes and node lists from the preset's model, the
 *            request document, problem pointers
 *   jobs     the job table: every page of GET /v1/jobs (limit/after), a
 *            search over id, analysis, status, name, tags and key
 *            parameters, a link per job (#job=ID), boxes to compare; each
 *            active job is followed by SSE read through fetch (EventSource
 *            cannot send the Authorization header), with long polls
 *            (?wait=) as the fallback
 *   charts   SVG line/point charts (legends outside the data, log axis,
 *            clearance circles, failed points), heat maps, the model drawing
 *   plots    orbit, spectrum (order axis to the last significant peak),
 *            bifurcation by regime, waterfall heat map, Campbell with the
 *            damping ratio and the mode shapes at its critical speeds, the
 *            unbalance response's Bode plot (semi-major axis, log, and phase
 *            of x over speed, per node and line; the summary names its
 *            resonance peaks and amplification factors);
 *            several results overlaid (#compare=ID,ID);
 *            failed sweep points marked, counted and explained
 *   downloads JSON, CSV (the daemon's ?format=csv) and PNG of each chart
 * Each drawn chart is an <svg data-kind="orbit" data-points="N"> so tests can
 * check that it holds data.
 */
'use strict';

const FINAL = ['successful', 'failed', 'dismissed'];
const UM = 1e6; // metres to micrometres

/* ---------------------------------------------------------------- api -- */

const TOKEN_KEY = 'rotord-token';

class ApiError extends Error {
  constructor(status, problem) {
    super(`${status} ${problem.title || ''}${problem.detail ? ': ' + problem.detail : ''}`);
    this.status = status;
    this.problem = problem;
  }
}

function authHeaders(extra) {
  const h = Object.assign({ Accept: 'application/json' }, extra || {});
  const token = sessionStorage.getItem(TOKEN_KEY);
  if (token) h.Authorization = 'Bearer ' + token;
  return h;
}

/* One call; resolves to the decoded JSON, rejects with ApiError. */
async function api(method, path, body) {
  const init = { method, headers: authHeaders() };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    init.headers['Content-Type'] = 'application/json';
  }
  const res = await fetch(path, init);
  const text = await res.text();
  let doc = null;
  try { doc = text ? JSON.parse(text) : null; } catch (e) { doc = { detail: text }; }
  if (!res.ok) {
    if (res.status === 401) showTokenNeeded();
    throw new ApiError(res.status, doc || {});
  }
  return doc;
}

const sleep = ms => new Promise(resolve => setTimeout(resolve, ms));

/* Raw text of a GET (CSV); rejects with ApiError. */
async function apiText(path, accept) {
  const res = await fetch(path, { headers: authHeaders({ Accept: accept }) });
  const text = await res.text();
  if (!res.ok) {
    let doc = {};
    try { doc = JSON.parse(text); } catch (e) { doc = { detail: text }; }
    throw new ApiError(res.status, doc);
  }
  return text;
}

/* ------------------------------------------------------------- models -- */
/* The model JSON read the same way for one shaft ("shaft") and several
 * ("shafts", disks and bearings on a {shaft, node}, inter-shaft bearings
 * with "between").  Nothing here knows a disk or shaft name. */

const Model = {
  shafts(m) {
    const raw = m && typeof m.shafts === 'object' && m.shafts ? m.shafts : { shaft: (m && m.shaft) || {} };
    const out = [];
    for (const [name, s] of Object.entries(raw)) {
      if (!s || typeof s !== 'object') continue;
      const z = [Number(s.z0 || 0)];
      for (const e of s.elements || []) z.push(z[z.length - 1] + Number(e.L || 0));
      out.push(Object.assign({}, s, { name, z, speed_ratio: s.speed_ratio === undefined ? 1 : s.speed_ratio }));
    }
    return out;
  },
  several(m) { return !!(m && m.shafts && Object.keys(m.shafts).length > 1); },
  first(m) { const s = Model.shafts(m); return s.length ? s[0].name : 'shaft'; },
  parts(m, key) {
    return Object.entries((m && m[key]) || {}).filter(([, v]) => v && typeof v === 'object')
      .sort((a, b) => (a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : 0))
      .map(([name, v]) => Object.assign({}, v, { name, shaft: v.between ? undefined : v.shaft || Model.first(m) }));
  },
  disks(m) { return Model.parts(m, 'disks'); },
  bearings(m) { return Model.parts(m, 'bearings'); },
  nodeName(m, shaft, k) { return Model.several(m) ? `${shaft}.node${k}` : `node${k}`; },
  /* every output node name: disks, bearings, rings, shaft nodes */
  outputNodes(m) {
    const names = Model.disks(m).map(d => d.name);
    for (const b of Model.bearings(m)) {
      names.push(b.name);
      if ((b.type || 'ball') === 'ball' && !b.between) names.push(b.name + '.ring');
    }
    for (const s of Model.shafts(m)) s.z.forEach((z, k) => names.push(Model.nodeName(m, s.name, k + 1)));
    return names;
  },
  /* how plots name a result entry: with its shaft when known */
  label(entry, m) {
    const node = entry.node || '?';
    let shaft = entry.shaft, snode = entry.shaft_node;
    if (shaft === undefined && m && Model.several(m)) {
      const p = Model.disks(m).concat(Model.bearings(m)).find(x => x.name === node);
      if (p && p.shaft) { shaft = p.shaft; snode = p.node; }
    }
    if (shaft === undefined || node.startsWith(shaft + '.')) return node;
    return snode ? `${node} (${shaft} node ${snode})` : `${node} (${shaft})`;
  },
};

/* --------------------------------------------------------------- form -- */

const form = document.getElementById('job-form');
const SWEEP_DEFAULTS = {
  bifurcation: { param: 'speed', from: 500, to: 3000, step: 100 },
  waterfall: { param: 'G', from: 2.5, to: 10, step: 2.5 },
  campbell: { param: 'speed', from: 0, to: 3000, step: 50 },
  regime_map: { param: 'speed', from: 500, to: 3000, step: 250 },
  continuation: { param: 'speed', from: 500, to: 3000, step: 50 },
  unbalance_response: { param: 'speed', from: 0, to: 3000, step: 50 },
  frequency_response: { param: 'frequency', from: 0, to: 3000, step: 10 },
};
// analyses with no sweep, and those whose points are periodic orbits
const UNSWEPT = ['response', 'periodic'];
// the linear analyses over speed: no run speed, no rub, no solver, no DOF
const LINEAR = ['campbell', 'unbalance_response', 'critical_speed_map'];
// linear at the run speed: no rub, no solver (the speed is sent)
const LINEAR_AT_SPEED = ['frequency_response'];
let presetModel = null;       // the selected preset's model (GET /v1/presets/{name})

function field(name) { return form.elements.namedItem(name); }
function num(name) {
  const v = field(name).value.trim();
  return v === '' ? undefined : Number(v);
}

/* Shows the fields that the chosen analysis uses. */
function updateFormFor(analysis) {
  for (const el of form.querySelectorAll('[data-for]')) {
    el.hidden = !el.dataset.for.split(' ').includes(analysis);
  }
  const sweep = SWEEP_DEFAULTS[analysis];
  if (sweep) {
    // a frequency response sweeps the excitation frequency, no other
    field('sweep.param').value = sweep.param === 'frequency' ? 'speed' : sweep.param;
    field('sweep.param').disabled = LINEAR.includes(analysis) || sweep.param === 'frequency';
    for (const k of ['from', 'to', 'step']) field('sweep.' + k).value = sweep[k];
  }
  disableSwept();
}

/* An axis's parameter: its model path when one is typed, else the choice
 * (prefix 'sweep' or 'sweep.y'). */
function sweptParam(prefix) {
  const p = field(prefix + '.path');
  const path = p && !p.closest('[hidden]') ? p.value.trim() : '';
  return path || field(prefix + '.param').value;
}

/* The swept parameter's own field is not used: grey it out. */
function disableSwept() {
  const analysis = field('analysis').value;
  const swept = UNSWEPT.includes(analysis) ? [] : analysis === 'critical_speed_map' ? ['k']
    : analysis === 'frequency_response' ? ['frequency'] : [sweptParam('sweep')];
  if (analysis === 'regime_map') swept.push(sweptParam('sweep.y'));
  field('speed').disabled = swept.includes('speed');
  field('G').disabled = swept.includes('G');
}

/* The presets: GET /v1/presets, or only "paper" on a daemon without that
 * route (404). */
async function loadPresets() {
  const select = document.getElementById('preset');
  let list;
  try {
    list = (await api('GET', '/v1/presets')).presets;
  } catch (err) {
    if (!(err instanceof ApiError) || err.status !== 404) throw err;
    list = [{ name: 'paper', title: 'paper' }];
  }
  select.replaceChildren(...list.map(p => {
    const o = document.createElement('option');
    o.value = p.name;
    o.textContent = p.title && p.title !== p.name ? `${p.name}: ${p.title}` : p.name;
    return o;
  }));
  select.value = list.some(p => p.name === 'paper') ? 'paper' : list[0].name;
  await selectPreset(select.value);
}

/* The form's rub boxes, output nodes and sweep DOFs from the preset's model. */
async function selectPreset(name) {
  presetModel = await api('GET', '/v1/presets/' + encodeURIComponent(name));
  const rub = document.getElementById('rub-boxes');
  const disks = Model.disks(presetModel);
  rub.replaceChildren(...disks.map(d => {
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.name = 'rub.' + d.name;
    box.dataset.disk = d.name;
    box.checked = !!(d.rub && d.rub.delta);
    box.disabled = !(d.rub && (d.rub.delta || d.rub.k_o));
    label.title = box.disabled ? 'this disk has no rub parameters' : `δ = ${fmt((d.rub.delta || 0) * UM)} µm`;
    label.append(box, ' ' + Model.label({ node: d.name }, presetModel));
    return label;
  }));
  const nodes = Model.outputNodes(presetModel);
  const out = field('output.nodes');
  out.replaceChildren(...nodes.map(n => new Option(n, n)));
  const first = disks.length ? disks[0].name : nodes[0];
  out.value = first;
  const dof = field('sweep.dof');
  dof.replaceChildren(...nodes.flatMap(n => [new Option(n + '.y', n + '.y'), new Option(n + '.x', n + '.x')]));
  dof.value = first + '.y';
  const input = field('sweep.input');   // a frequency response's force
  input.replaceChildren(...nodes.flatMap(n => [new Option(n + '.x', n + '.x'), new Option(n + '.y', n + '.y')]));
  input.value = first + '.x';
  form.dataset.defaultNode = first;
  const drawing = document.getElementById('model-drawing');
  drawing.replaceChildren(modelDrawing(presetModel, rubFlags()));
  showRequestPreview();
}

function rubFlags() {
  const rub = {};
  for (const box of form.querySelectorAll('#rub-boxes input[data-disk]')) rub[box.dataset.disk] = box.checked;
  return rub;
}

/* The request document of the form: only the fields the analysis uses;
 * preset, output nodes and sweep DOF only when not the defaults. */
function requestFromForm() {
  const analysis = field('analysis').value;
  const req = { analysis };
  const preset = document.getElementById('preset').value;
  if (preset && preset !== 'paper') req.preset = preset;
  const sweeping = !UNSWEPT.includes(analysis);
  const param = analysis === 'critical_speed_map' ? 'k' : analysis === 'frequency_response' ? 'frequency'
    : sweeping ? sweptParam('sweep') : null;
  const yparam = analysis === 'regime_map' ? sweptParam('sweep.y') : null;
  if (!LINEAR.includes(analysis) && param !== 'speed' && yparam !== 'speed') req.speed = num('speed');
  req.attitude = field('attitude').value;
  if (param !== 'G' && yparam !== 'G') req.G = num('G');
  const def = form.dataset.defaultNode;
  if (!LINEAR.includes(analysis) && !LINEAR_AT_SPEED.includes(analysis)) {
    req.rub = rubFlags();
    const solver = {};
    for (const k of ['transient_revs', 'record_revs', 'steps_per_rev']) {
      const v = num('solver.' + k);
      if (v !== undefined) solver[k] = v;
    }
    const transient = field('solver.transient');
    if (transient && transient.value) solver.transient = transient.value;
    const period = num('solver.period_revs');
    if (period !== undefined && ['periodic', 'continuation'].includes(analysis)) solver.period_revs = period;
    if (Object.keys(solver).length) req.solver = solver;
  }
  const lyapunov = num('output.lyapunov');
  if (lyapunov && ['response', 'bifurcation', 'regime_map'].includes(analysis)) req.output = { lyapunov };
  if (['response', 'unbalance_response', 'frequency_response'].includes(analysis)) {
    const nodes = [...field('output.nodes').selectedOptions].map(o => o.value);
    if (nodes.length && !(nodes.length === 1 && nodes[0] === def)) req.output = Object.assign(req.output || {}, { nodes });
  }
  const opMin = num('output.operating_min'), opMax = num('output.operating_max');
  if (['unbalance_response', 'campbell'].includes(analysis) && (opMin !== undefined || opMax !== undefined)) {
    // both or neither: one alone is the daemon's error to show, at its field
    req.output = Object.assign(req.output || {}, { operating_speeds: [opMin, opMax].map(v => (v === undefined ? null : v)) });
  }
  if (['campbell', 'unbalance_response', 'frequency_response'].includes(analysis) && field('linearisation').checked) {
    req.linearisation = 'loaded';
  }
  if (analysis === 'critical_speed_map') {
    req.sweep = { from: num('csm.from'), to: num('csm.to'), points: num('csm.points'),
      speeds: { from: 0, to: num('csm.speeds_to'), step: num('csm.speeds_step') } };
    if (!field('csm.synchronous').checked) req.sweep.synchronous = false;
    for (const o of [req.sweep, req.sweep.speeds]) for (const k of Object.keys(o)) if (o[k] === undefined) delete o[k];
  } else if (analysis === 'regime_map') {
    req.sweep = {
      x: { param, from: num('sweep.from'), to: num('sweep.to'), step: num('sweep.step') },
      y: { param: yparam, from: num('sweep.y.from'), to: num('sweep.y.to'), step: num('sweep.y.step') },
    };
    const dof = field('sweep.dof').value;
    if (dof && dof !== def + '.y') req.sweep.dof = dof;
  } else if (sweeping) {
    req.sweep = { param, from: num('sweep.from'), to: num('sweep.to'), step: num('sweep.step') };
    const dof = field('sweep.dof').value;
    if (analysis === 'frequency_response') {
      const input = field('sweep.input').value;
      if (input && input !== def + '.x') req.sweep.input = input;
    } else if (!LINEAR.includes(analysis) && dof && dof !== def + '.y') req.sweep.dof = dof;
    if (analysis === 'campbell') {
      const z = num('sweep.max_zeta');
      if (z !== undefined) req.sweep.max_zeta = z;
    }
    if (analysis === 'continuation') {
      const max = num('sweep.max_points');
      if (max !== undefined) req.sweep.max_points = max;
      if (field('sweep.doubled').checked) req.sweep.doubled = true;
    }
  }
  for (const k of Object.keys(req)) if (req[k] === undefined) delete req[k];
  return req;
}

function showRequestPreview() {
  document.getElementById('request-json').textContent =
    JSON.stringify(requestFromForm(), null, 2);
}

function setFormMessage(text, isError) {
  const m = document.getElementById('form-message');
  m.textContent = text;
  m.className = isError ? 'error' : '';
}

/* Marks the inputs named by the problem's JSON pointers and lists them. */
function showProblem(err) {
  for (const el of form.querySelectorAll('.invalid')) el.classList.remove('invalid');
  const errors = (err.problem && err.problem.errors) || [];
  const lines = [err.message];
  for (const e of errors) {
    lines.push(`${e.pointer || '(document)'}: ${e.message}`);
    let el = null;
    for (let p = e.pointer; p && !el; p = p.slice(0, p.lastIndexOf('/'))) {
      el = form.querySelector(`[data-pointer="${p}"]`);
    }
    if (el) el.classList.add('invalid');
  }
  setFormMessage(lines.join('\n'), true);
}

async function onSubmit(ev) {
  ev.preventDefault();
  const button = document.getElementById('submit');
  button.disabled = true;
  for (const el of form.querySelectorAll('.invalid')) el.classList.remove('invalid');
  try {
    const job = await api('POST', '/v1/jobs', requestFromForm());
    setFormMessage(job.cached ? `job ${short(job.id)}: cached result` : `job ${short(job.id)} submitted`);
    autoPlot = job.id;
    upsertJob(job);
    follow(job);
  } catch (err) {
    if (err instanceof ApiError) showProblem(err);
    else setFormMessage('rotord is not reachable: ' + err.message, true);
  } finally {
    button.disabled = false;
  }
}

/* ------------------------------------------------------------- token -- */

function showTokenNeeded() {
  const input = document.getElementById('token');
  input.classList.add('invalid');
  input.focus();
}

function initToken() {
  const input = document.getElementById('token');
  input.value = sessionStorage.getItem(TOKEN_KEY) || '';
  document.getElementById('token-form').addEventListener('submit', ev => {
    ev.preventDefault();
    const t = input.value.trim();
    if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
    input.classList.remove('invalid');
    loadPresets().catch(err => setFormMessage('presets: ' + err.message, true));
    loadJobs();
  });
}

async function checkHealth() {
  const el = document.getElementById('health');
  try {
    const res = await fetch('/healthz');
    el.textContent = res.ok ? 'up' : 'down';
    el.className = 'health ' + (res.ok ? 'up' : 'down');
  } catch (e) {
    el.textContent = 'down';
    el.className = 'health down';
  }
}

/* --------------------------------------------------------------- jobs -- */

const jobs = new Map();      // id -> job document
const following = new Set(); // ids with a live follower
let autoPlot = null;         // the job submitted here: plotted when it succeeds
let shownJob = null;
let nextCursor = null;       // GET /v1/jobs "next" of the last page loaded
let loadingAll = null;
const selected = new Set();  // ids ticked for comparison
// page size: ?limit=N in the page's URL (tests), else 50
const PAGE = Math.max(1, Math.min(1000, Number(new URLSearchParams(location.search).get('limit')) || 50));

const short = id => id.slice(0, 8);

function upsertJob(job) {
  const old = jobs.get(job.id) || {};
  jobs.set(job.id, Object.assign(old, job));
  renderJobs();
  if (job.status === 'successful' && autoPlot === job.id) {
    autoPlot = null;
    location.hash = 'job=' + job.id;
  }
}

const rows = new Map();     // id -> its <tr>, updated in place (buttons stay clickable)

/* The words a job is found by: id, analysis, status, name, tags, and the
 * key parameters when the daemon lists them. */
function searchText(job) {
  const parts = [job.id, job.analysis, job.status, job.name || '', (job.tags || []).join(' ')];
  for (const key of ['params', 'parameters', 'summary']) {
    if (job[key] && typeof job[key] === 'object') {
      for (const [k, v] of Object.entries(job[key])) parts.push(`${k}=${typeof v === 'object' ? JSON.stringify(v) : v}`);
    }
  }
  return parts.join(' ').toLowerCase();
}

function matches(job, query) {
  return query.split(/\s+/).filter(Boolean).every(w => searchText(job).includes(w));
}

function renderJobs() {
  const body = document.querySelector('#jobs tbody');
  const query = document.getElementById('job-search').value.trim().toLowerCase();
  const list = [...jobs.values()].sort((a, b) => (b.created || '').localeCompare(a.created || ''))
    .filter(job => !query || matches(job, query));
  list.forEach((job, i) => {
    let tr = rows.get(job.id);
    if (!tr) {
      tr = jobRow(job);
      rows.set(job.id, tr);
    }
    updateRow(tr, job);
    if (body.children[i] !== tr) body.insertBefore(tr, body.children[i] || null);
  });
  const keep = new Set(list.map(j => j.id));
  for (const tr of [...body.children]) if (!keep.has(tr.dataset.id)) tr.remove();
  document.getElementById('jobs-empty').hidden = list.length > 0;
  document.getElementById('jobs-empty').textContent = jobs.size ? 'No job matches.' : 'No jobs yet.';
  document.getElementById('jobs-count').textContent =
    `${list.length} of ${jobs.size} job${jobs.size === 1 ? '' : 's'}${nextCursor ? ' loaded, more on the daemon' : ''}`;
  document.getElementById('more-jobs').hidden = !nextCursor;
  const cmp = document.getElementById('compare');
  cmp.disabled = selected.size < 2;
  cmp.textContent = `compare (${selected.size})`;
}

/* A new row: compare box, id (a link to #job=ID), name and tags, analysis,
 * status badge, progress bar, created, actions. */
function jobRow(job) {
  const tr = document.createElement('tr');
  tr.dataset.id = job.id;
  const cell = cls => {
    const td = document.createElement('td');
    if (cls) td.className = cls;
    tr.append(td);
    return td;
  };
  const box = document.createElement('input');
  box.type = 'checkbox';
  box.className = 'pick';
  box.title = 'select for comparison';
  box.addEventListener('change', () => {
    if (box.checked) selected.add(job.id); else selected.delete(job.id);
    renderJobs();
  });
  cell().append(box);
  const id = cell('id');
  const link = document.createElement('a');
  link.href = '#job=' + job.id;
  link.textContent = short(job.id);
  link.title = job.id;
  id.append(link);
  cell('name');
  cell().textContent = job.analysis || '';
  cell().append(document.createElement('span'));
  const bar = document.createElement('progress');
  bar.max = 100;
  cell().append(bar);
  cell().textContent = job.created ? new Date(job.created).toLocaleString() : '';
  cell('job-actions');
  return tr;
}

/* Brings a row up to date; the buttons change only with the status. */
function updateRow(tr, job) {
  tr.classList.toggle('selected', job.id === shownJob);
  tr.querySelector('input.pick').disabled = job.status !== 'successful';
  tr.querySelector('input.pick').checked = selected.has(job.id);
  const name = tr.querySelector('td.name');
  const tags = (job.tags || []).map(t => '#' + t).join(' ');
  name.textContent = [job.name, tags].filter(Boolean).join(' ');
  const badge = tr.querySelector('span');
  badge.className = 'status ' + job.status;
  badge.textContent = job.status;
  badge.title = job.error ? job.error.detail || job.error.title || '' : '';
  const bar = tr.querySelector('progress');
  bar.value = job.progress || 0;
  bar.title = (job.progress || 0) + ' %';
  if (tr.dataset.status === job.status) return;
  tr.dataset.status = job.status;
  const actions = tr.querySelector('td.job-actions');
  actions.replaceChildren();
  if (job.status === 'successful') actions.append(button('plot', () => { location.hash = 'job=' + job.id; }));
  if (!FINAL.includes(job.status)) actions.append(button('cancel', () => cancelJob(job.id)));
}

function button(label, onClick, cls) {
  const b = document.createElement('button');
  b.type = 'button';
  b.className = cls || 'link';
  b.textContent = label;
  b.addEventListener('click', onClick);
  return b;
}

/* One page of GET /v1/jobs?limit=&after=; returns whether more remain. */
async function loadPage(after) {
  const page = await api('GET', `/v1/jobs?limit=${PAGE}` + (after ? '&after=' + encodeURIComponent(after) : ''));
  for (const job of page.jobs) {
    upsertJob(job);
    if (!FINAL.includes(job.status)) follow(job);
  }
  nextCursor = page.next || null;
  renderJobs();
  return !!nextCursor;
}

async function loadJobs() {
  try {
    await loadPage(null);
  } catch (err) {
    setFormMessage('job list: ' + err.message, true);
  }
}

/* Every remaining page (for a search over all jobs, or "all"). */
function loadAllJobs() {
  if (!loadingAll) {
    loadingAll = (async () => {
      try {
        while (nextCursor && await loadPage(nextCursor)) { /* next page */ }
      } catch (err) {
        setFormMessage('job list: ' + err.message, true);
      } finally {
        loadingAll = null;
      }
    })();
  }
  return loadingAll;
}

async function cancelJob(id) {
  try { upsertJob(await api('DELETE', '/v1/jobs/' + id)); } catch (err) { setFormMessage(err.message, true); }
}

/* Follows a job until it ends: SSE first, long polls when the stream is
 * not available or ends early (e.g. the daemon restarted). */
async function follow(job) {
  if (following.has(job.id) || FINAL.includes(job.status)) return;
  following.add(job.id);
  try {
    try {
      await followEvents(job.id);
    } catch (err) {
      if (err instanceof ApiError && err.status === 401) return;
    }
    await followPolling(job.id);
  } finally {
    following.delete(job.id);
  }
}

/* Reads text/event-stream through fetch; resolves after the "end" event. */
async function followEvents(id) {
  const res = await fetch(`/v1/jobs/${id}/events`, { headers: authHeaders({ Accept: 'text/event-stream' }) });
  if (!res.ok) throw new ApiError(res.status, await res.json().catch(() => ({})));
  if (!res.body || !res.body.getReader) throw new Error('no streaming fetch');
  const reader = res.body.getReader();
  const decoder = new TextDecoder();
  let buffer = '';
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += decoder.decode(value, { stream: true }).replace(/\r\n?/g, '\n');
    let cut;
    while ((cut = buffer.indexOf('\n\n')) >= 0) {
      const block = buffer.slice(0, cut);
      buffer = buffer.slice(cut + 2);
      let name = 'message';
      const data = [];
      for (const line of block.split('\n')) {
        if (line.startsWith(':')) continue;
        const colon = line.indexOf(':');
        const key = colon < 0 ? line : line.slice(0, colon);
        const val = colon < 0 ? '' : line.slice(colon + 1).replace(/^ /, '');
        if (key === 'event') name = val; else if (key === 'data') data.push(val);
      }
      if (!data.length) continue;
      upsertJob(JSON.parse(data.join('\n')));
      if (name === 'end') {
        reader.cancel();
        return;
      }
    }
  }
}

/* Long polls GET /v1/jobs/{id}?wait=30 until the job ends; retries with
 * backoff while the daemon is unreachable. */
async function followPolling(id) {
  let delay = 500;
  for (;;) {
    try {
      const job = await api('GET', `/v1/jobs/${id}?wait=30`);
      upsertJob(job);
      if (FINAL.includes(job.status)) return;
      delay = 500;
    } catch (err) {
      if (err instanceof ApiError && err.status !== 503 && err.status !== 429) return;
      await sleep(delay);
      delay = Math.min(delay * 2, 10000);
    }
  }
}

/* ------------------------------------------------------------- charts -- */

const SVGNS = 'http://www.w3.org/2000/svg';
const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#17becf'];
const FAILED = '#d62728';
let chartCount = 0;

function svgEl(name, attrs, parent) {
  const e = document.createElementNS(SVGNS, name);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.append(e);
  return e;
}

/* About n round tick values covering [lo, hi]. */
function ticks(lo, hi, n) {
  const span = hi - lo;
  const raw = span / Math.max(1, n);
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 2.5, 5, 10].map(m => m * mag).find(s => s >= raw) || raw;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

function fmt(v) {
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(1);
  return String(Number(v.toPrecision(4)));
}

function extent(values, fallback) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (lo === Infinity) return fallback || [0, 1];
  if (lo === hi) { const d = Math.abs(lo) * 0.1 || 1; return [lo - d, hi + d]; }
  return [lo, hi];
}

/* A chart as an <svg>.  opts: title, xlabel, ylabel, series [{label, x, y,
 * colour, dash, points}], xrange, yrange, equal (same scale on both axes),
 * logY, vlines [x], markers [{x, y, label}], circles [{cx, cy, r, colour,
 * label}] (data units), failed [x] (failed sweep points, marked at their
 * value), legend (default: outside the data, to the right).  null/NaN
 * values break a line. */
function chart(kind, opts) {
  const legendItems = opts.series.filter(s => s.label).length + (opts.circles || []).filter(c => c.label).length +
    ((opts.failed || []).length ? 1 : 0);
  const W = 640, H = opts.height || 360, L = 68, R = legendItems ? 176 : 16, T = 30, B = 46;
  const pw = W - L - R, ph = H - T - B;
  const svg = svgEl('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', 'aria-label': opts.title });
  svg.dataset.kind = kind;
  const log = !!opts.logY, logx = !!opts.logX;
  const ty = v => (log ? (v > 0 ? Math.log10(v) : NaN) : v);
  const tx = v => (logx ? (v > 0 ? Math.log10(v) : NaN) : v);
  const allX = opts.series.flatMap(s => s.x.map(tx)), allY = opts.series.flatMap(s => s.y.map(ty));
  for (const c of opts.circles || []) { allX.push(c.cx - c.r, c.cx + c.r); allY.push(c.cy - c.r, c.cy + c.r); }
  let [x0, x1] = opts.xrange ? opts.xrange.map(tx) : extent(allX);
  let [y0, y1] = opts.yrange ? opts.yrange.map(ty) : extent(allY);
  if (log && !opts.yrange) y0 = Math.max(y0, y1 - 5);   // five decades
  if (opts.equal) { // same metres per pixel on both axes
    const sx = (x1 - x0) / pw, sy = (y1 - y0) / ph, s = Math.max(sx, sy) * 1.05;
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    [x0, x1] = [cx - s * pw / 2, cx + s * pw / 2];
    [y0, y1] = [cy - s * ph / 2, cy + s * ph / 2];
  } else {
    const padY = opts.yrange ? 0 : (y1 - y0) * 0.05;
    const padX = opts.xrange || !opts.series.some(s => s.points) ? 0 : (x1 - x0) * 0.02;
    [x0, x1, y0, y1] = [x0 - padX, x1 + padX, y0 - padY, y1 + padY];
  }
  const X = v => L + (tx(v) - x0) / (x1 - x0) * pw;
  const Xraw = v => L + (v - x0) / (x1 - x0) * pw;
  const Y = v => T + ph - (ty(v) - y0) / (y1 - y0) * ph;
  const Yraw = v => T + ph - (v - y0) / (y1 - y0) * ph;

  const clipId = 'clip' + (++chartCount);
  svgEl('rect', { x: L, y: T, width: pw, height: ph }, svgEl('clipPath', { id: clipId }, svg));
  const grid = svgEl('g', { class: 'grid' }, svg);
  const axes = svgEl('g', { class: 'tick' }, svg);
  const xt = logx ? ticks(Math.ceil(x0), Math.floor(x1), Math.max(1, Math.floor(x1) - Math.ceil(x0))) : ticks(x0, x1, 6);
  for (const v of xt) {
    svgEl('line', { x1: Xraw(v), x2: Xraw(v), y1: T, y2: T + ph }, grid);
    svgEl('text', { x: Xraw(v), y: T + ph + 15, 'text-anchor': 'middle' }, axes).textContent = logx ? fmt(Math.pow(10, v)) : fmt(v);
  }
  const yt = log ? ticks(Math.ceil(y0), Math.floor(y1), Math.max(1, Math.floor(y1) - Math.ceil(y0))) : ticks(y0, y1, 5);
  for (const v of yt) {
    svgEl('line', { x1: L, x2: L + pw, y1: Yraw(v), y2: Yraw(v) }, grid);
    svgEl('text', { x: L - 5, y: Yraw(v) + 4, 'text-anchor': 'end' }, axes).textContent = log ? fmt(Math.pow(10, v)) : fmt(v);
  }
  svgEl('rect', { class: 'axis', x: L, y: T, width: pw, height: ph }, svg);
  svgEl('text', { class: 'title', x: L, y: 18 }, svg).textContent = opts.title;
  svgEl('text', { x: L + pw / 2, y: H - 8, 'text-anchor': 'middle' }, svg).textContent = opts.xlabel;
  svgEl('text', { x: 14, y: T + ph / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${T + ph / 2})` },
    svg).textContent = opts.ylabel;

  const plot = svgEl('g', { 'clip-path': `url(#${clipId})`, class: 'data' }, svg);
  svg.dataset.plot = [L, T, pw, ph].join(' ');
  for (const x of opts.vlines || []) {
    svgEl('line', { x1: X(x), x2: X(x), y1: T, y2: T + ph, stroke: '#d62728', 'stroke-dasharray': '2 3' }, plot);
  }
  let drawn = 0;
  opts.series.forEach((s, i) => {
    const colour = s.colour || PALETTE[i % PALETTE.length];
    if (s.points) {
      const g = svgEl('g', { fill: colour, class: 'series' }, plot);
      if (s.group) g.dataset.group = s.group;
      for (let k = 0; k < s.x.length; k++) {
        if (!Number.isFinite(tx(s.x[k])) || !Number.isFinite(ty(s.y[k]))) continue;
        svgEl('circle', { cx: X(s.x[k]).toFixed(1), cy: Y(s.y[k]).toFixed(1), r: 1.8 }, g);
        drawn++;
      }
    } else {
      let d = '', pen = false;
      for (let k = 0; k < s.x.length; k++) {
        if (!Number.isFinite(tx(s.x[k])) || !Number.isFinite(ty(s.y[k]))) { pen = false; continue; }
        d += (pen ? 'L' : 'M') + X(s.x[k]).toFixed(1) + ' ' + Y(s.y[k]).toFixed(1);
        pen = true;
        drawn++;
      }
      if (d) {
        const p = svgEl('path', { d, fill: 'none', stroke: colour, 'stroke-width': s.width || 1.2, class: 'series',
          'stroke-dasharray': s.dash || 'none' }, plot);
        if (s.group) p.dataset.group = s.group;
      }
    }
  });
  for (const c of opts.circles || []) {
    const g = svgEl('g', { class: 'clearance', 'data-node': c.node || '' }, plot);
    const rx = Math.abs(X(c.cx + c.r) - X(c.cx));
    svgEl('circle', { cx: X(c.cx), cy: Y(c.cy), r: rx, fill: 'none', stroke: c.colour, 'stroke-dasharray': '5 3',
      'stroke-width': 1.2, 'data-r': c.r, 'data-cx': c.cx, 'data-cy': c.cy }, g);
    svgEl('path', { d: `M${X(c.cx) - 6} ${Y(c.cy)}h12M${X(c.cx)} ${Y(c.cy) - 6}v12`, stroke: c.colour, 'stroke-width': 1.5,
      class: 'stator' }, g);
  }
  for (const m of opts.markers || []) {
    svgEl('circle', { cx: X(m.x), cy: Y(m.y), r: 4, fill: '#d62728', class: 'marker', 'data-x': m.x, 'data-y': m.y }, plot);
    const right = X(m.x) > L + pw - 40;
    svgEl('text', { x: X(m.x) + (right ? -5 : 5), y: Y(m.y) + 14, fill: '#d62728',
      'text-anchor': right ? 'end' : 'start' }, plot).textContent = m.label;
  }
  const failed = opts.failed || [];
  if (failed.length) {
    const g = svgEl('g', { class: 'failed' }, svg);
    for (const f of failed) {
      const x = X(f.value);
      svgEl('line', { x1: x, x2: x, y1: T, y2: T + ph, stroke: FAILED, 'stroke-dasharray': '1 3' }, g);
      const cross = svgEl('path', { d: `M${x - 5} ${T + ph - 11}l10 10M${x + 5} ${T + ph - 11}l-10 10`, stroke: FAILED,
        'stroke-width': 2, class: 'failed-point', 'data-value': f.value }, g);
      svgEl('title', {}, cross).textContent = f.text;
    }
  }
  // the legend, outside the data (right of the plot area)
  const legend = svgEl('g', { class: 'legend' }, svg);
  const items = opts.series.filter(s => s.label).map(s => ({ label: s.label, colour: s.colour ||
      PALETTE[opts.series.indexOf(s) % PALETTE.length], points: s.points, dash: s.dash }))
    .concat((opts.circles || []).filter(c => c.label).map(c => ({ label: c.label, colour: c.colour, dash: '5 3' })))
    .concat(failed.length ? [{ label: opts.failedLabel || `failed (${failed.length})`, colour: FAILED, cross: true }] : []);
  items.forEach((it, i) => {
    const y = T + 10 + i * 16, x = L + pw + 10;
    if (it.cross) svgEl('path', { d: `M${x} ${y - 8}l10 8M${x + 10} ${y - 8}l-10 8`, stroke: it.colour, 'stroke-width': 2 }, legend);
    else svgEl('rect', { x, y: y - 7, width: 12, height: it.points ? 8 : 3, fill: it.colour }, legend);
    const t = svgEl('text', { x: x + 16, y, class: 'legend-label' }, legend);
    t.textContent = it.label.length > 26 ? it.label.slice(0, 25) + '…' : it.label;
    if (it.label.length > 26) svgEl('title', {}, t).textContent = it.label;
  });
  svg.dataset.points = String(drawn);
  svg.dataset.series = String(opts.series.length);
  svg.dataset.failed = String(failed.length);
  svg.dataset.xmax = String(logx ? Math.pow(10, x1) : x1);
  return svg;
}

/* A heat map: cells of z over x (columns) and y (rows); null cells are
 * left empty.  opts: title, xlabel, ylabel, zlabel, x, y, z [rows][cols],
 * xrange, log, failed [{value, text}] (rows). */
function heatmap(kind, opts) {
  const W = 640, H = 360, L = 68, R = 110, T = 30, B = 46;
  const pw = W - L - R, ph = H - T - B;
  const svg = svgEl('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', 'aria-label': opts.title });
  svg.dataset.kind = kind;
  const edges = v => {
    if (v.length === 1) { const d = Math.abs(v[0]) * 0.1 || 0.5; return [v[0] - d, v[0] + d]; }
    const mids = v.slice(1).map((b, i) => (v[i] + b) / 2);
    return [v[0] - (mids[0] - v[0])].concat(mids, [v[v.length - 1] + (v[v.length - 1] - mids[mids.length - 1])]);
  };
  const order = opts.y.map((v, i) => i).sort((a, b) => opts.y[a] - opts.y[b]);
  const ys = order.map(i => opts.y[i]), xe = edges(opts.x), ye = edges(ys);
  const [x0, x1] = opts.xrange || [xe[0], xe[xe.length - 1]];
  const [y0, y1] = [ye[0], ye[ye.length - 1]];
  const X = v => L + (v - x0) / (x1 - x0) * pw, Y = v => T + ph - (v - y0) / (y1 - y0) * ph;
  const vals = opts.z.flat().filter(v => Number.isFinite(v) && (!opts.log || v > 0));
  const zmax = vals.length ? Math.max(...vals) : 1;
  const zmin = opts.log ? Math.max(zmax * 1e-5, Math.min(...vals)) : 0;
  const scale = v => (opts.log ? (Math.log10(Math.max(v, zmin)) - Math.log10(zmin)) / (Math.log10(zmax) - Math.log10(zmin) || 1)
    : v / (zmax || 1));
  const colour = t => { // viridis-like ramp
    const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
    const u = Math.max(0, Math.min(1, t)) * (stops.length - 1), i = Math.min(stops.length - 2, Math.floor(u)), f = u - i;
    return 'rgb(' + stops[i].map((c, k) => Math.round(c + f * (stops[i + 1][k] - c))).join(',') + ')';
  };
  const clipId = 'clip' + (++chartCount);
  svgEl('rect', { x: L, y: T, width: pw, height: ph }, svgEl('clipPath', { id: clipId }, svg));
  const cells = svgEl('g', { 'clip-path': `url(#${clipId})`, class: 'cells' }, svg);
  let n = 0;
  order.forEach((i, r) => {
    const row = opts.z[i] || [];
    const g = svgEl('g', { class: 'row', 'data-value': opts.y[i], 'data-cells': row.length }, cells);
    row.forEach((v, c) => {
      if (!Number.isFinite(v) || X(xe[c]) > L + pw) return;
      svgEl('rect', { x: X(xe[c]).toFixed(1), y: Y(ye[r + 1]).toFixed(1), width: (X(xe[c + 1]) - X(xe[c]) + 0.5).toFixed(1),
        height: (Y(ye[r]) - Y(ye[r + 1]) + 0.5).toFixed(1), fill: colour(scale(v)) }, g);
      n++;
    });
  });
  const axes = svgEl('g', { class: 'tick' }, svg);
  for (const v of ticks(x0, x1, 6)) svgEl('text', { x: X(v), y: T + ph + 15, 'text-anchor': 'middle' }, axes).textContent = fmt(v);
  for (const v of ticks(y0, y1, 5)) svgEl('text', { x: L - 5, y: Y(v) + 4, 'text-anchor': 'end' }, axes).textContent = fmt(v);
  svgEl('rect', { class: 'axis', x: L, y: T, width: pw, height: ph }, svg);
  for (const f of opts.failed || []) {
    const y = Y(f.value);
    const cross = svgEl('path', { d: `M${L + 2} ${y - 5}l10 10M${L + 12} ${y - 5}l-10 10`, stroke: FAILED, 'stroke-width': 2,
      class: 'failed-point', 'data-value': f.value }, svg);
    svgEl('title', {}, cross).textContent = f.text;
  }
  // colour bar, outside the data
  const bx = L + pw + 16;
  for (let k = 0; k < 50; k++) {
    svgEl('rect', { x: bx, y: T + ph - (k + 1) * ph / 50, width: 12, height: ph / 50 + 0.5, fill: colour(k / 49) }, svg);
  }
  const zt = opts.log ? [zmin, Math.sqrt(zmin * zmax), zmax] : [0, zmax / 2, zmax];
  zt.forEach((v, k) => { svgEl('text', { x: bx + 16, y: T + ph - k * ph / 2 + 4, class: 'tick' }, svg).textContent = fmt(v); });
  svgEl('text', { x: bx + 70, y: T + ph / 2, 'text-anchor': 'middle', transform: `rotate(-90 ${bx + 70} ${T + ph / 2})` },
    svg).textContent = opts.zlabel;
  svgEl('text', { class: 'title', x: L, y: 18 }, svg).textContent = opts.title;
  svgEl('text', { x: L + pw / 2, y: H - 8, 'text-anchor': 'middle' }, svg).textContent = opts.xlabel;
  svgEl('text', { x: 14, y: T + ph / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${T + ph / 2})` },
    svg).textContent = opts.ylabel;
  svg.dataset.points = String(n);
  svg.dataset.rows = String(opts.y.length);
  svg.dataset.failed = String((opts.failed || []).length);
  return svg;
}

/* A side view of the model (z to the right, radius up, to scale): shaft
 * elements, numbered nodes, disks (the solid disk of their m and Ip),
 * bearings to ground, inter-shaft bearings, stators of disks with rub
 * parameters (red when rub is on). */
function modelDrawing(m, rub) {
  const W = 640, H = 250, L = 20, R = 20, T = 24, B = 20;
  const svg = svgEl('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', 'aria-label': 'model drawing' });
  svg.dataset.kind = 'model';
  const shafts = Model.shafts(m), disks = Model.disks(m), bearings = Model.bearings(m);
  if (!shafts.length || !shafts.some(s => (s.elements || []).length)) {
    svgEl('text', { x: 20, y: 40 }, svg).textContent = 'no complete model to draw';
    return svg;
  }
  const zmin = Math.min(...shafts.map(s => s.z[0])), zmax = Math.max(...shafts.map(s => s.z[s.z.length - 1]));
  const rmax = Math.max(...shafts.flatMap(s => (s.elements || []).map(e => Math.max(e.R || 0, e.R_end || 0))), 1e-3);
  const shape = d => {
    const r = d.m > 0 && d.Ip > 0 ? Math.sqrt(2 * d.Ip / d.m) : 3 * rmax;
    return r;
  };
  const rtop = Math.max(rmax * 3, ...disks.map(d => shape(d) + Math.max((d.rub && d.rub.delta) || 0, 0.05 * shape(d))));
  const span = zmax - zmin || 1;
  const yspan = 2 * rtop + 3 * rmax;
  const s = Math.min((W - L - R) / (span * 1.08), (H - T - B) / (yspan * 1.15));
  const X = z => L + (z - zmin + span * 0.04) * s, Y = r => T + (H - T - B) / 2 - r * s - rmax * s;
  const colours = ['#8c9bb5', '#c9a66b', '#8fbf8f', '#c98f8f'];
  const several = Model.several(m);
  const counts = { shafts: 0, nodes: 0, disks: 0, bearings: 0, stators: 0 };
  const title = svgEl('text', { class: 'title', x: L, y: 16 }, svg);
  shafts.forEach((sh, si) => {
    const g = svgEl('g', { class: 'shaft', 'data-shaft': sh.name }, svg);
    (sh.elements || []).forEach((e, k) => {
      const z0 = sh.z[k], z1 = sh.z[k + 1], R2 = e.R || 0, r2 = e.r || 0;
      // a conical element's radii at its second node (R_end, r_end)
      const Re = e.R_end === undefined ? R2 : e.R_end, re = e.r_end === undefined ? r2 : e.r_end;
      const hollow = r2 > 0 || re > 0;
      const bands = hollow ? [[r2, R2, re, Re], [-R2, -r2, -Re, -re]] : [[-R2, R2, -Re, Re]];
      for (const [lo, hi, lo1, hi1] of bands) {
        const pts = [[z0, hi], [z1, hi1], [z1, lo1], [z0, lo]].map(([z, y]) => `${X(z)},${Y(y)}`).join(' ');
        svgEl('polygon', { points: pts, fill: colours[si % 4],
          stroke: '#333', 'stroke-width': 0.6, 'fill-opacity': hollow ? 0.6 : 0.9 }, g);
      }
    });
    counts.shafts++;
  });
  for (const d of disks) {
    const sh = shafts.find(x => x.name === d.shaft);
    if (!sh || !(d.node >= 1 && d.node <= sh.z.length)) continue;
    const z = sh.z[d.node - 1], r = shape(d);
    const lens = (sh.elements || []).slice(Math.max(0, d.node - 2), d.node).map(e => e.L || 0);
    const rho = sh.rho || 7850, thickRaw = d.m > 0 ? d.m / (rho * Math.PI * r * r) : 0.3 * Math.min(...lens);
    const thick = Math.min(thickRaw, 0.6 * Math.min(...(lens.length ? lens : [span])));
    const g = svgEl('g', { class: 'disk', 'data-disk': d.name }, svg);
    svgEl('rect', { x: X(z - thick / 2), y: Y(r), width: thick * s, height: 2 * r * s, fill: '#4a6fa5', stroke: '#1d2433' }, g);
    svgEl('text', { x: X(z), y: Y(r) - 12, 'text-anchor': 'middle', class: 'part-label' }, g).textContent = d.name;
    counts.disks++;
    const rb = d.rub || {};
    if (rb.delta || rb.k_o) {
      const gap = Math.max(rb.delta || 0, 0.05 * r), on = !!(rub && rub[d.name]);
      const st = svgEl('g', { class: 'stator' + (on ? ' on' : ''), 'data-disk': d.name }, svg);
      for (const sign of [1, -1]) {
        const yEdge = sign > 0 ? Y(r + gap) - 4 : Y(-(r + gap));
        svgEl('rect', { x: X(z - thick), y: yEdge, width: 2 * thick * s, height: 4, fill: on ? '#d62728' : '#9aa1ad' }, st);
      }
      svgEl('title', {}, st).textContent = `stator of ${d.name}: δ = ${fmt((rb.delta || 0) * UM)} µm, ${typeof rb.stator === 'object' ? 'at {x, y}' : rb.stator || 'rest'}${on ? ', rub on' : ''}`;
      counts.stators++;
    }
  }
  for (const b of bearings) {
    const g = svgEl('g', { class: 'bearing', 'data-bearing': b.name }, svg);
    if (b.between) {
      const ends = b.between.map(e => { const sh = shafts.find(x => x.name === e.shaft); return sh && sh.z[e.node - 1]; });
      if (ends.length === 2 && ends.every(v => v !== undefined)) {
        svgEl('path', { d: `M${X(ends[0])} ${Y(rmax * 1.3)}H${X(ends[1])}`, stroke: '#9467bd', 'stroke-width': 3 }, g);
        svgEl('text', { x: X((ends[0] + ends[1]) / 2), y: Y(rmax * 1.3) - 4, 'text-anchor': 'middle', class: 'part-label' }, g)
          .textContent = b.name;
        counts.bearings++;
      }
      continue;
    }
    const sh = shafts.find(x => x.name === b.shaft);
    if (!sh || !(b.node >= 1 && b.node <= sh.z.length)) continue;
    const z = sh.z[b.node - 1], w = Math.max(8, 0.03 * span * s);
    const rr = Math.max(...(sh.elements || []).slice(Math.max(0, b.node - 2), b.node).map(e => e.R || 0));
    const yTop = Y(-rr), yGround = Y(-rtop - rmax);
    svgEl('rect', { x: X(z) - w / 2, y: yTop, width: w, height: yGround - yTop, fill: '#eee', stroke: '#333' }, g);
    if ((b.type || 'ball') === 'ball') {
      svgEl('circle', { cx: X(z) - w / 4, cy: yTop + 4, r: 2.5, fill: '#555' }, g);
      svgEl('circle', { cx: X(z) + w / 4, cy: yTop + 4, r: 2.5, fill: '#555' }, g);
    }
    svgEl('path', { d: `M${X(z) - w} ${yGround}h${2 * w}` + [0, 1, 2, 3].map(k => `M${X(z) - w + k * w * 0.66} ${yGround}l-4 6`).join(''),
      stroke: '#333' }, g);
    svgEl('text', { x: X(z), y: yGround + 16, 'text-anchor': 'middle', class: 'part-label' }, g).textContent =
      `${b.name} (${b.type || 'ball'})`;
    counts.bearings++;
  }
  shafts.forEach(sh => {
    const g = svgEl('g', { class: 'nodes' }, svg);
    sh.z.forEach((z, k) => {
      const t = svgEl('g', { class: 'node', 'data-node': Model.nodeName(m, sh.name, k + 1) }, g);
      svgEl('circle', { cx: X(z), cy: Y(0), r: several ? 8 : 6.5, fill: '#fff', stroke: '#333', 'stroke-width': 0.7 }, t);
      svgEl('text', { x: X(z), y: Y(0) + 3.5, 'text-anchor': 'middle', class: 'node-label' }, t).textContent =
        several ? `${sh.name}${k + 1}` : String(k + 1);
      counts.nodes++;
    });
  });
  title.textContent = `Model: ${counts.shafts} shaft${counts.shafts === 1 ? '' : 's'} (${shafts.map(x => `${x.name} ×${fmt(x.speed_ratio)}`).join(', ')}), ` +
    `${counts.nodes} nodes, ${counts.disks} disks, ${counts.bearings} bearings, ${counts.stators} stators`;
  Object.entries(counts).forEach(([k, v]) => { svg.dataset[k] = String(v); });
  return svg;
}

/* -------------------------------------------------------------- plots -- */

const REGIME_COLOURS = {
  'period-1': '#1f77b4', 'period-n': '#2ca02c', 'quasi-periodic': '#ff7f0e',
  chaotic: '#d62728', unresolved: '#7f7f7f',
};
const OTHER_REGIME = '#bcbd22';   // a label this dashboard does not know yet
const PARAM_LABELS = { speed: 'speed Ω (rad/s)', G: 'maneuver load G', 'maneuver.v': 'flight speed v (m/s)',
  k: 'support stiffness k (N/m)', frequency: 'frequency ω (rad/s)' };
const PARAM_UNITS = { speed: 'rad/s', 'maneuver.v': 'm/s', k: 'N/m', frequency: 'rad/s' };
const paramLabel = p => PARAM_LABELS[p] || p;
const um = a => a.map(v => (v === null ? NaN : v * UM));
const opt = { log: false, lines: false };   // plot options from the result panel

const sweepOf = r => r.bifurcation || r.waterfall || r.campbell || r.regime_map || r.unbalance_response ||
  r.critical_speed_map || r.frequency_response || null;
const paramOf = r => { const s = sweepOf(r); return s ? s.param || (r.request.sweep || {}).param || 'speed' : null; };
REGIME_COLOURS['quasi-periodic-forced'] = '#9467bd';
REGIME_COLOURS.failed = '#000000';

/* The request of one point of a sweep: param = value set into a copy of
 * the result's (self-contained) request, as core's sweep would. */
function pointRequest(q, param, value) {
  const r = JSON.parse(JSON.stringify(q));
  delete r.sweep;
  r.analysis = 'response';
  if (param === 'speed') r.speed = value;
  else if (param === 'G') r.G = value;
  else if (param === 'maneuver.v') r.maneuver = Object.assign({}, r.maneuver, { v: value });
  else {
    const m = r.model, path = param.split('.');
    const setAt = (obj, keys) => {   // a full path into the model
      let o = obj;
      for (const k of keys.slice(0, -1)) { if (o[k] === undefined) return false; o = o[k]; }
      if (typeof o[keys[keys.length - 1]] !== 'number') return false;
      o[keys[keys.length - 1]] = value;
      return true;
    };
    if (!setAt(m, path)) {           // a shorthand: that member of every disk / bearing
      for (const group of ['disks', 'bearings'])
        for (const part of Object.values(m[group] || {})) setAt(part, path);
    }
  }
  return r;
}

/* A regime map: one cell per (x, y), coloured by its label; hover shows
 * the cell's figures, a click runs that point as a response. */
function regimeMapChart(r) {
  const mp = r.regime_map, xs = mp.x.values, ys = mp.y.values;
  const W = 640, H = 380, L = 68, R = 150, T = 30, B = 46, pw = W - L - R, ph = H - T - B;
  const svg = svgEl('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', 'aria-label': 'regime map' });
  svg.dataset.kind = 'regime_map';
  const edges = v => {
    if (v.length === 1) { const d = Math.abs(v[0]) * 0.1 || 0.5; return [v[0] - d, v[0] + d]; }
    const mids = v.slice(1).map((b, i) => (v[i] + b) / 2);
    return [v[0] - (mids[0] - v[0])].concat(mids, [v[v.length - 1] + (v[v.length - 1] - mids[mids.length - 1])]);
  };
  const sortIdx = v => v.map((x, i) => i).sort((a, b) => v[a] - v[b]);
  const ox = sortIdx(xs), oy = sortIdx(ys);
  const xe = edges(ox.map(i => xs[i])), ye = edges(oy.map(i => ys[i]));
  const X = v => L + (v - xe[0]) / (xe[xe.length - 1] - xe[0]) * pw;
  const Y = v => T + ph - (v - ye[0]) / (ye[ye.length - 1] - ye[0]) * ph;
  const cells = svgEl('g', { class: 'cells' }, svg), seen = new Set();
  let n = 0;
  oy.forEach((iy, ry) => ox.forEach((ix, rx) => {
    const label = mp.regime[iy][ix];
    seen.add(label);
    const rect = svgEl('rect', { x: X(xe[rx]).toFixed(1), y: Y(ye[ry + 1]).toFixed(1),
      width: (X(xe[rx + 1]) - X(xe[rx]) + 0.5).toFixed(1), height: (Y(ye[ry]) - Y(ye[ry + 1]) + 0.5).toFixed(1),
      fill: REGIME_COLOURS[label] || OTHER_REGIME, class: 'cell', 'data-regime': label,
      'data-x': xs[ix], 'data-y': ys[iy] }, cells);
    const f = (mp.failures || []).find(e => e.index === iy * xs.length + ix);
    svgEl('title', {}, rect).textContent = `${mp.x.param} = ${fmt(xs[ix])}, ${mp.y.param} = ${fmt(ys[iy])}: ${label}` +
      (mp.period[iy][ix] > 1 ? ` (period ${mp.period[iy][ix]})` : '') +
      `, p2p ${fmt(mp.p2p[iy][ix] * UM)} µm` +
      (mp.lambda1 && mp.lambda1[iy][ix] !== null ? `, λ1 ${fmt(mp.lambda1[iy][ix])} ± ${fmt(mp.lambda1_error[iy][ix])} 1/s` : '') +
      (mp.contact_fraction[iy][ix] > 0 ? `, rub contact ${fmt(100 * mp.contact_fraction[iy][ix])} %, ${fmt(mp.max_normal_force[iy][ix])} N` : '') +
      (f ? ' — ' + failureText(f, mp.x.param) : '') + ' (click: run this point)';
    rect.addEventListener('click', async () => {
      try {
        const one = pointRequest(pointRequest(r.request, mp.x.param, xs[ix]), mp.y.param, ys[iy]);
        const job = await api('POST', '/v1/jobs', one);
        autoPlot = job.id;
        upsertJob(job);
        follow(job);
        setFormMessage(`job ${short(job.id)}: the map's point ${mp.x.param} = ${fmt(xs[ix])}, ${mp.y.param} = ${fmt(ys[iy])}`);
      } catch (err) {
        setFormMessage('the point could not be submitted: ' + err.message, true);
      }
    });
    n++;
  }));
  const axes = svgEl('g', { class: 'tick' }, svg);
  for (const v of ticks(xe[0], xe[xe.length - 1], 6)) svgEl('text', { x: X(v), y: T + ph + 15, 'text-anchor': 'middle' }, axes).textContent = fmt(v);
  for (const v of ticks(ye[0], ye[ye.length - 1], 5)) svgEl('text', { x: L - 5, y: Y(v) + 4, 'text-anchor': 'end' }, axes).textContent = fmt(v);
  svgEl('rect', { class: 'axis', x: L, y: T, width: pw, height: ph }, svg);
  // legend outside the data: each label with its count
  const lg = svgEl('g', { class: 'legend' }, svg);
  [...seen].sort().forEach((label, k) => {
    svgEl('rect', { x: L + pw + 14, y: T + 4 + 16 * k, width: 10, height: 10, fill: REGIME_COLOURS[label] || OTHER_REGIME }, lg);
    svgEl('text', { x: L + pw + 28, y: T + 13 + 16 * k, class: 'tick' }, lg).textContent = `${label} (${(mp.counts || {})[label] || 0})`;
  });
  svgEl('text', { class: 'title', x: L, y: 18 }, svg).textContent = 'Regime map: ' + conditions(r);
  svgEl('text', { x: L + pw / 2, y: H - 8, 'text-anchor': 'middle' }, svg).textContent = paramLabel(mp.x.param);
  svgEl('text', { x: 14, y: T + ph / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${T + ph / 2})` },
    svg).textContent = paramLabel(mp.y.param);
  svg.dataset.points = String(n);
  return svg;
}

/* The conditions in one line: speed (unless swept), attitude and G (unless
 * swept), rub, the swept parameter with its range. */
function conditions(r) {
  const q = r.request || {}, parts = [];
  if (r.regime_map) {   // two swept parameters
    const mp = r.regime_map, swept = [mp.x.param, mp.y.param];
    for (const ax of [mp.x, mp.y]) {
      const v = ax.values, unit = PARAM_UNITS[ax.param];
      parts.push(`${{ speed: 'speed Ω', G: 'G' }[ax.param] || ax.param} ${fmt(v[0])}…${fmt(v[v.length - 1])}${unit ? ' ' + unit : ''} (${v.length})`);
    }
    if (!swept.includes('speed')) parts.push(`Ω = ${fmt(q.speed)} rad/s`);
    if (q.attitude && q.attitude !== 'none') parts.push(swept.includes('G') ? q.attitude : `${q.attitude}, G = ${fmt(q.G || 0)}`);
    const rub = Object.keys(q.rub || {}).filter(d => q.rub[d]).sort();
    if (rub.length) parts.push('rub ' + rub.join(', '));
    return parts.join(' · ');
  }
  const param = paramOf(r);
  if (param) {
    const s = sweepOf(r), v = s.values || s.stiffness || s.frequencies || s.speeds || [];
    const name = { speed: 'speed Ω', G: 'G', k: 'support stiffness k', frequency: 'frequency ω' }[param] || param;
    const unit = PARAM_UNITS[param];
    parts.push(v.length ? `${name} swept ${fmt(v[0])}…${fmt(v[v.length - 1])}${unit ? ' ' + unit : ''} (${v.length} points)` : `${name} swept`);
  }
  if (!LINEAR.includes(q.analysis) && param !== 'speed' && q.speed !== undefined) parts.push(`Ω = ${fmt(q.speed)} rad/s`);
  if (q.attitude && q.attitude !== 'none') parts.push(param === 'G' ? q.attitude : `${q.attitude}, G = ${fmt(q.G || 0)}`);
  else if (param !== 'G' && !LINEAR.includes(q.analysis)) parts.push('no maneuver');
  const rub = Object.keys(q.rub || {}).filter(d => q.rub[d]).sort();
  if (rub.length) parts.push('rub ' + rub.join(', '));
  return parts.join(' · ');
}

function failureText(f, param) {
  const p = f.problem || {}, unit = PARAM_UNITS[param];
  let t = `${param} = ${fmt(f.value)}${unit ? ' ' + unit : ''}: ${p.cause || p.title || 'failed'}`;
  if (p.t) t += ` at t = ${Number(p.t.toPrecision(4))} s`;
  if (p.whirl) t += `, whirl ${p.whirl}`;
  return t;
}

/* The stator clearance of a rubbing disk: centre (m) and radius δ (m). */
function clearance(r, node) {
  const q = r.request || {};
  if (!(q.rub || {})[node]) return null;
  const disk = (((q.model || {}).disks) || {})[node] || {}, rub = disk.rub || {};
  if (!rub.delta) return null;
  let cx = 0, cy = 0;
  if (rub.stator && typeof rub.stator === 'object') { cx = rub.stator.x || 0; cy = rub.stator.y || 0; }
  else if (rub.stator !== 'axis') { const st = ((r.model || {}).static || {})[node] || {}; cx = st.x || 0; cy = st.y || 0; }
  return { cx, cy, r: rub.delta };
}

/* runs: [{r, label}] of one or more results; one series per run and node. */
function orbitChart(runs) {
  const series = [], circles = [];
  const many = runs.length > 1;
  runs.forEach((run, j) => {
    const entries = many ? run.r.orbit.slice(0, 1) : run.r.orbit;
    entries.forEach((o, i) => {
      const colour = PALETTE[(many ? j : i) % PALETTE.length];
      const name = Model.label(o, run.r.request.model);
      series.push({ label: many ? `${run.label}: ${name}` : name, x: um(o.x), y: um(o.y), colour, group: run.id });
      const c = clearance(run.r, o.node);
      if (c) circles.push({ cx: c.cx * UM, cy: c.cy * UM, r: c.r * UM, colour, node: o.node, label: `${o.node} clearance δ = ${fmt(c.r * UM)} µm` });
    });
  });
  return chart('orbit', {
    title: 'Orbit' + (many ? ' (comparison)' : ': ' + conditions(runs[0].r)), xlabel: 'x (µm)', ylabel: 'y (µm)',
    equal: true, series, circles,
  });
}

/* The order past the last peak of at least 1 % of the largest amplitude. */
function significantOrder(s) {
  const top = Math.max(...s.amp_x, ...s.amp_y);
  const orders = (s.peaks_x || []).concat(s.peaks_y || []).filter(p => top > 0 && p.amp >= 0.01 * top).map(p => p.order);
  if (!orders.length) return s.order[s.order.length - 1];
  return Math.min(s.order[s.order.length - 1], Math.max(1.5, 1.15 * Math.max(...orders) + 0.25));
}

function spectrumChart(runs) {
  const many = runs.length > 1, series = [];
  let top = 0;
  runs.forEach((run, j) => {
    const s = run.r.spectrum[0], name = Model.label(s, run.r.request.model);
    top = Math.max(top, significantOrder(s));
    if (many) series.push({ label: `${run.label}: ${name} y`, x: s.order, y: um(s.amp_y), colour: PALETTE[j % PALETTE.length], group: run.id });
    else series.push({ label: `${name} x`, x: s.order, y: um(s.amp_x) }, { label: `${name} y`, x: s.order, y: um(s.amp_y) });
  });
  const s0 = runs[0].r.spectrum[0];
  return chart('spectrum', {
    title: 'Spectrum' + (many ? ' (comparison)' : ': ' + conditions(runs[0].r)), ylabel: 'amplitude (µm)',
    xlabel: `order (multiples of f = ${s0.f_rot_hz.toFixed(2)} Hz)`, series, xrange: [0, top], logY: opt.log,
  });
}

function bifurcationChart(runs) {
  const many = runs.length > 1, series = [], failed = [];
  runs.forEach((run, j) => {
    const b = run.r.bifurcation, groups = new Map();
    b.values.forEach((v, i) => {
      if (b.regime[i] === 'failed') return;
      const key = many ? run.label : b.regime[i];
      const g = groups.get(key) || { x: [], y: [] };
      for (const p of b.points[i]) { g.x.push(v); g.y.push(p * UM); }
      groups.set(key, g);
    });
    for (const [key, g] of [...groups.entries()].sort((a, b2) => a[0].localeCompare(b2[0]))) {
      series.push({ label: key, x: g.x, y: g.y, points: true, group: many ? run.id : key,
        colour: many ? PALETTE[j % PALETTE.length] : REGIME_COLOURS[key] || OTHER_REGIME });
    }
    for (const f of b.failures || []) failed.push({ value: f.value, text: (many ? run.label + ': ' : '') + failureText(f, b.param) });
  });
  const b0 = runs[0].r.bifurcation, [node, comp] = [b0.dof.slice(0, b0.dof.lastIndexOf('.')), b0.dof.slice(b0.dof.lastIndexOf('.') + 1)];
  const n = runs.reduce((k, run) => k + run.r.bifurcation.values.length, 0);
  return chart('bifurcation', {
    title: 'Bifurcation' + (many ? ' (comparison)' : ': ' + conditions(runs[0].r)), xlabel: paramLabel(b0.param),
    ylabel: `Poincaré points, ${Model.label({ node }, runs[0].r.request.model)} ${comp} (µm)`, series, failed,
    failedLabel: `failed (${failed.length} of ${n})`,
  });
}

function waterfallChart(r) {
  const w = r.waterfall, key = w.amp_y ? 'amp_y' : 'amp_x', rows = w[key];
  const z = rows.map(row => (row || []).map(v => v * UM));
  const sig = w.order.filter((o, c) => rows.some(row => row && row[c] >= 0.05 * Math.max(...rows.flat())));
  const top = sig.length ? Math.min(w.order[w.order.length - 1], Math.max(1.5, 1.15 * Math.max(...sig) + 0.25)) : undefined;
  return heatmap('waterfall', {
    title: 'Waterfall: ' + conditions(r), xlabel: 'order (multiples of f)', ylabel: paramLabel(w.param),
    zlabel: `${key} ${w.dof} (µm)`, x: w.order, y: w.values, z, log: opt.log, xrange: top ? [0, top] : undefined,
    failed: (w.failures || []).map(f => ({ value: f.value, text: failureText(f, w.param) })),
  });
}

function campbellCharts(r) {
  const c = r.campbell, top = c.speeds[c.speeds.length - 1];
  const freqs = c.modes.flatMap(m => m.freq).filter(Number.isFinite);
  const style = m => ({ colour: m.whirl === 'forward' ? '#1f77b4' : '#ff7f0e', dash: m.whirl === 'forward' ? 'none' : '5 3' });
  const series = c.modes.map(m => Object.assign({ x: c.speeds, y: m.freq.map(f => (f === null ? NaN : f)) }, style(m)));
  const fw = c.modes.findIndex(m => m.whirl === 'forward'), bw = c.modes.findIndex(m => m.whirl !== 'forward');
  if (fw >= 0) series[fw].label = 'forward whirl';
  if (bw >= 0) series[bw].label = 'backward whirl';
  const ratios = [1].concat(opt.lines ? [0.5, 2] : []);
  for (const k of ratios) {
    series.push({ label: k === 1 ? '1x (f = Ω)' : `${k}x (f = ${k}Ω)`, x: [c.speeds[0], top], y: [k * c.speeds[0], k * top],
      colour: '#000', width: k === 1 ? 1.6 : 1, dash: k === 1 ? 'none' : '2 3', group: `line-${k}x` });
  }
  for (const l of c.lines || []) {
    if (l.ratio === 1) continue;
    series.push({ label: `${l.label || l.ratio + 'x'} line`, x: [c.speeds[0], top], y: [l.ratio * c.speeds[0], l.ratio * top],
      colour: '#555', dash: '6 2 2 2', group: `line-${l.label || l.ratio}` });
  }
  const freq = chart('campbell', {
    title: 'Campbell: ' + conditions(r), xlabel: 'speed Ω (rad/s)', ylabel: 'natural frequency (rad/s)',
    xrange: [c.speeds[0], top], yrange: [0, Math.min(Math.max(...freqs, top), 3 * top) * 1.05],
    series, vlines: c.critical_speeds,
    markers: c.critical_speeds.map(s => ({ x: s, y: s, label: fmt(Math.round(s)) })),
    failed: (c.failures || []).map(f => ({ value: f.value, text: failureText(f, 'speed') })),
  });
  const zs = c.modes.map(m => Object.assign({ x: c.speeds, y: (m.zeta || []).map(v => (v === null ? NaN : v)) }, style(m)));
  if (fw >= 0) zs[fw].label = 'forward whirl';
  if (bw >= 0) zs[bw].label = 'backward whirl';
  zs.push({ label: 'ζ = 0 (stability limit)', x: [c.speeds[0], top], y: [0, 0], colour: '#d62728', width: 1 });
  // the stability thresholds: where a mode's ζ changes sign
  const zeta = chart('campbell-zeta', {
    title: 'Damping ratio of the modes (below 0: unstable)', xlabel: 'speed Ω (rad/s)', ylabel: 'damping ratio ζ',
    xrange: [c.speeds[0], top], series: zs, height: 260,
    markers: (c.stability_thresholds || []).map(t => ({ x: t.speed, y: 0,
      label: `${t.onset ? 'unstable above' : 'stable above'} ${fmt(Math.round(t.speed))}` })),
  });
  const shapes = modeShapeChart(r);
  return shapes ? [freq, zeta, shapes] : [freq, zeta];
}

/* The mode shapes at the critical speeds (the forward 1x crossings, at
 * most six): each shaft node's orbit semi-major axis, signed by the phase
 * of its larger component (the result makes it real and positive at the
 * largest node), against z. */
function modeShapeChart(r) {
  const c = r.campbell, nodes = c.shape_nodes || [];
  const xs = (c.crossings || []).filter(x => x.shape && x.whirl === 'forward').slice(0, 6);
  if (!xs.length || !nodes.length) return null;
  const signed = sh => sh.major.map((m, i) => {
    const re = Math.hypot(sh.x_re[i], sh.x_im[i]) >= Math.hypot(sh.y_re[i], sh.y_im[i]) ? sh.x_re[i] : sh.y_re[i];
    return re < 0 ? -m : m;
  });
  const shafts = [...new Set(nodes.map(n => n.shaft))];
  const series = [], points = [];
  xs.forEach((x, k) => {
    const y = signed(x.shape);
    shafts.forEach((sh, j) => {
      const idx = nodes.map((n, i) => (n.shaft === sh ? i : -1)).filter(i => i >= 0);
      series.push({ label: j ? null : `${fmt(x.speed)} rad/s`, x: idx.map(i => nodes[i].z), y: idx.map(i => y[i]),
        colour: PALETTE[k % PALETTE.length], dash: j ? '5 3' : 'none', group: `shape-${k}` });
    });
    // the bearings' outer rings and the casings, points at their z in the same scale
    const sn = c.support_nodes || [];
    if (x.shape.supports && sn.length) {
      points.push({ label: k ? null : 'rings, casings', x: sn.map(n => n.z), y: signed(x.shape.supports),
        colour: PALETTE[k % PALETTE.length], points: true, group: `supports-${k}` });
    }
  });
  series.push(...points);
  return chart('mode-shapes', {
    title: 'Mode shapes at the critical speeds', xlabel: 'axial position z (m)',
    ylabel: 'semi-major axis, signed (largest = 1)', series, yrange: [-1.05, 1.05], height: 300,
  });
}

/* The unbalance response's Bode plot: the orbit's semi-major axis (µm, log
 * axis) against speed, one series per node (colour) and excitation line
 * (dash), failed speeds marked; under it the phase of x in degrees, made
 * continuous along the speeds (undefined where x does not move). */
function unbalanceCharts(r) {
  const u = r.unbalance_response, speeds = u.speeds, lines = u.lines || [];
  const dashes = ['none', '5 3', '2 3', '6 2 2 2'];
  const major = [], phase = [];
  lines.forEach((l, li) => (l.nodes || []).forEach((e, ni) => {
    const name = Model.label(e, r.request.model);
    const common = { label: lines.length > 1 ? `${name}, ${l.label}` : name, x: speeds,
      colour: PALETTE[ni % PALETTE.length], dash: dashes[li % dashes.length], group: `${l.label}-${e.node}` };
    major.push(Object.assign({ y: e.major.map(v => (v === null ? NaN : v * UM)) }, common));
    let prev = null, shift = 0;
    const deg = e.x_phase.map((p, i) => {
      if (p === null || !e.x_amp[i]) return NaN;
      const d = p * 180 / Math.PI;
      if (prev !== null) shift -= 360 * Math.round((d + shift - prev) / 360);
      prev = d + shift;
      return prev;
    });
    phase.push(Object.assign({ y: deg }, common));
  }));
  const xrange = speeds.length > 1 ? [Math.min(...speeds), Math.max(...speeds)] : undefined;
  const amp = chart('unbalance_response', {
    title: 'Unbalance response: ' + conditions(r), xlabel: 'speed Ω (rad/s)', ylabel: 'orbit semi-major axis (µm)',
    series: major, logY: true, xrange,
    // each node's resonance peaks (found between the speeds) with API 684's amplification factor
    markers: lines.flatMap(l => (l.nodes || []).flatMap(e => (e.peaks || []).map(p => ({ x: p.speed, y: p.amplitude * UM,
      label: p.amplification_factor === null ? '' : `AF ${fmt(p.amplification_factor)}` })))),
    failed: (u.failures || []).map(f => ({ value: f.value, text: failureText(f, 'speed') })),
    failedLabel: `failed (${(u.failures || []).length} of ${speeds.length})`,
  });
  const ph = chart('unbalance-phase', {
    title: 'Phase of x (x = x_amp cos(ωt + phase))', xlabel: 'speed Ω (rad/s)', ylabel: 'phase of x (°)',
    series: phase, xrange, height: 260,
  });
  return [amp, ph];
}

/* The frequency response: the receptance of x (solid) and y (dashed) of
 * each output node (m/N, log) against the excitation frequency, and their
 * phases (degrees, continuous) under it. */
function frequencyCharts(r) {
  const fr = r.frequency_response, ws = fr.frequencies;
  const amp = [], phase = [];
  (fr.nodes || []).forEach((e, ni) => {
    const name = Model.label(e, r.request.model);
    for (const [comp, dash] of [['x', 'none'], ['y', '5 3']]) {
      const common = { label: `${name} ${comp}/F`, x: ws, colour: PALETTE[ni % PALETTE.length], dash, group: `${e.node}-${comp}` };
      amp.push(Object.assign({ y: e[comp + '_amp'].map(v => (v === null ? NaN : v)) }, common));
      let prev = null, shift = 0;
      phase.push(Object.assign({ y: e[comp + '_phase'].map((p, i) => {
        if (p === null || !e[comp + '_amp'][i]) return NaN;
        const d = p * 180 / Math.PI;
        if (prev !== null) shift -= 360 * Math.round((d + shift - prev) / 360);
        prev = d + shift;
        return prev;
      }) }, common));
    }
  });
  const xrange = ws.length > 1 ? [Math.min(...ws), Math.max(...ws)] : undefined;
  return [chart('frequency_response', {
    title: 'Frequency response: ' + conditions(r), xlabel: 'excitation frequency ω (rad/s)',
    ylabel: `receptance to a force at ${fr.input} (m/N)`, series: amp, logY: true, xrange,
    // each receptance's resonance peaks (found between the frequencies) with their Q
    markers: (fr.nodes || []).flatMap(e => ['x', 'y'].flatMap(c => (e[c + '_peaks'] || []).map(p => ({ x: p.frequency, y: p.amplitude,
      label: p.amplification_factor === null ? '' : `Q ${fmt(p.amplification_factor)}` })))),
    failed: (fr.failures || []).map(f => ({ value: f.value, text: failureText(f, 'frequency') })),
    failedLabel: `failed (${(fr.failures || []).length} of ${ws.length})`,
  }), chart('frequency-phase', {
    title: 'Phase (x = amp cos(ωt + phase) for F = cos ωt)', xlabel: 'excitation frequency ω (rad/s)', ylabel: 'phase (°)',
    series: phase, xrange, height: 260,
  })];
}

/* The undamped critical speed map: each mode's critical speed against the
 * support stiffness (log-log), the swept bearings' own stiffness against
 * speed (grey; kxx solid, kyy dashed) and where the modes meet them
 * (markers with their speeds); failed stiffnesses marked. */
function criticalMapChart(r) {
  const c = r.critical_speed_map, ks = c.stiffness;
  const series = (c.modes || []).map((m, j) => ({ label: `mode ${j + 1}`, x: ks,
    y: m.speed.map(v => (v === null ? NaN : v)), group: `mode-${j}`, width: 1.6 }));
  // another spool's line (two spools): its j-th critical speed, dashed
  for (const ln of c.lines || []) {
    const top = Math.max(0, ...ln.critical.map(row => row.length));
    for (let j = 0; j < top; j++) {
      series.push({ label: `mode ${j + 1} (${ln.label})`, x: ks, y: ln.critical.map(row => (j < row.length ? row[j].speed : NaN)),
        colour: PALETTE[j % PALETTE.length], dash: '5 3', group: `line-${ln.label}-${j}`, width: 1.2 });
    }
  }
  for (const sp of c.support || []) {
    for (const [key, dash] of [['kxx', 'none'], ['kyy', '5 3']]) {
      if (sp[key]) series.push({ label: `${sp.bearing} ${key}`, x: sp[key], y: c.speeds, colour: '#777777', dash,
        width: 1, group: `support-${sp.bearing}-${key}` });
    }
  }
  const crit = (c.modes || []).flatMap(m => m.speed).concat((c.lines || []).flatMap(ln => ln.critical.flat().map(x => x.speed)))
    .filter(v => v > 0);
  const top = c.speeds.length ? Math.max(...c.speeds) : 1;
  return chart('critical_speed_map', {
    title: 'Undamped critical speed map: ' + conditions(r), xlabel: 'support stiffness k (N/m)',
    ylabel: c.synchronous === false ? 'natural frequency at rest (rad/s)' : 'critical speed (rad/s)', series, logX: true, logY: true,
    xrange: ks.length > 1 ? [Math.min(...ks), Math.max(...ks)] : undefined,
    yrange: crit.length ? [0.8 * Math.min(...crit), top] : undefined,
    markers: (c.intersections || []).map(x => ({ x: x.stiffness, y: x.speed, label: fmt(x.speed) })),
    failed: (c.failures || []).map(f => ({ value: f.value, text: failureText(f, 'k') })),
    failedLabel: `failed (${(c.failures || []).length} of ${ks.length})`,
  });
}

function failuresTable(r) {
  const s = sweepOf(r);
  if (!s || !(s.failures || []).length) return null;
  const param = paramOf(r);
  const table = document.createElement('table');
  table.className = 'failures';
  table.innerHTML = `<caption>${s.failures.length} of ${(s.values || s.speeds || s.regime.flat()).length} sweep points failed</caption>` +
    `<thead><tr><th>#</th><th>${paramLabel(param)}</th><th>cause</th><th>t (s)</th><th>whirl</th><th>detail</th></tr></thead>`;
  const body = document.createElement('tbody');
  for (const f of s.failures) {
    const p = f.problem || {}, tr = document.createElement('tr');
    for (const v of [f.index, fmt(f.value), p.cause || '', p.t !== undefined ? fmt(p.t) : '', p.whirl || '', p.detail || '']) {
      const td = document.createElement('td');
      td.textContent = v;
      tr.append(td);
    }
    body.append(tr);
  }
  table.append(body);
  return table;
}

function summary(r) {
  const q = r.request, parts = [q.analysis, conditions(r)];
  if (r.orbit) {
    const s = r.orbit[0].stats;
    parts.push(`${Model.label(r.orbit[0], q.model)} p2p x ${fmt(s.x.p2p * UM)} µm, y ${fmt(s.y.p2p * UM)} µm`);
  }
  if (r.rub) {
    for (const [d, v] of Object.entries(r.rub)) parts.push(`${d} contact ${fmt(100 * v.contact_fraction)} %, peak ${fmt(v.max_normal_force)} N`);
  }
  // each bearing's largest load over the record (the force on the shaft)
  for (const [b, v] of Object.entries(r.bearings || {})) parts.push(`${b} load max ${fmt(v.max)} N`);
  const s = sweepOf(r);
  if (s && (s.failures || []).length) parts.push(`${s.failures.length} of ${(s.values || s.stiffness || s.frequencies || s.speeds || s.regime.flat()).length} points failed`);
  if (r.regime_map) parts.push(Object.entries(r.regime_map.counts).map(([k, v]) => `${v} ${k}`).join(', '));
  if (r.campbell) {
    // with each critical speed's log decrement (its mode's damping there)
    const fw = (r.campbell.crossings || []).filter(x => x.whirl === 'forward').sort((a, b) => a.speed - b.speed);
    parts.push('critical speeds ' + (fw.length ? fw.map(x => fmt(x.speed) + (x.log_dec === undefined || x.log_dec === null ? '' :
      ` (δ ${fmt(x.log_dec)}${marginText(x)})`)) : r.campbell.critical_speeds.map(v => fmt(v))).join(', ') + ' rad/s');
    const onsets = (r.campbell.stability_thresholds || []).filter(t => t.onset);
    if (onsets.length) {
      const t = onsets[0];
      parts.push(`unstable above ${fmt(t.speed)} rad/s (mode ${t.mode + 1}, ${t.whirl}, ${fmt(t.freq)} rad/s)`);
    }
  }
  // linearised about each speed's operating point: the bearings' largest load there
  const lin = ['campbell', 'unbalance_response', 'frequency_response'].map(k => r[k]).find(x => x && (x.operating_points || x.operating_point));
  if (lin) {
    const loads = [].concat(lin.operating_points || [lin.operating_point]).filter(Boolean)
      .flatMap(op => Object.values(op.bearing_loads).map(f => Math.hypot(f.x, f.y)));
    parts.push('linearised about the operating point' + (loads.length ? `, bearing loads up to ${fmt(Math.max(...loads))} N` : ''));
  }
  if (r.critical_speed_map) {
    // where the modes meet the bearings' own stiffness: the critical speeds they predict
    const by = {};
    for (const x of r.critical_speed_map.intersections || []) (by[`mode ${x.mode + 1}`] = by[`mode ${x.mode + 1}`] || []).push(x.speed);
    for (const [m, v] of Object.entries(by)) parts.push(`${m} meets the bearings at ${fmt(Math.min(...v))}…${fmt(Math.max(...v))} rad/s`);
  }
  for (const l of (r.unbalance_response && r.unbalance_response.lines) || []) {
    for (const e of l.nodes || []) {
      // each node's resonance peaks (found between the speeds) with API 684's
      // amplification factor; else its largest semi-major axis on the grid
      if ((e.peaks || []).length) {
        for (const p of e.peaks) {
          const af = p.amplification_factor === null ? '' : `, AF ${fmt(p.amplification_factor)}`;
          parts.push(`${e.node} ${l.label} peak ${fmt(p.amplitude * UM)} µm at ${fmt(p.speed)} rad/s${af}${marginText(p)}`);
        }
        continue;
      }
      let k = -1;
      e.major.forEach((v, i) => { if (v !== null && (k < 0 || v > e.major[k])) k = i; });
      if (k >= 0) parts.push(`${e.node} ${l.label} largest ${fmt(e.major[k] * UM)} µm at ${fmt(r.unbalance_response.speeds[k])} rad/s`);
    }
  }
  for (const e of (r.frequency_response && r.frequency_response.nodes) || []) {
    // each receptance's resonance peaks with its Q (the amplification factor)
    for (const c of ['x', 'y']) {
      for (const p of e[c + '_peaks'] || []) {
        const q = p.amplification_factor === null ? '' : `, Q ${fmt(p.amplification_factor)}`;
        parts.push(`${e.node} ${c}/F peak ${fmt(p.amplitude)} m/N at ${fmt(p.frequency)} rad/s${q}`);
      }
    }
  }
  if (r.stats) parts.push(`${r.stats.steps} steps in ${fmt(r.stats.wall_s)} s`);
  return parts.join(' · ');
}

/* With the operating range (output.operating_speeds): a peak's or critical
 * speed's separation margin and API 617's requirement, for the summary. */
function marginText(p) {
  if (p.separation_margin === undefined) return '';
  return `, margin ${fmt(p.separation_margin)}%` + (p.required_separation_margin === null ? ''
    : ` (API 617: ${fmt(p.required_separation_margin)}%${p.meets_separation_margin ? '' : ', not met'})`);
}

/* ---------------------------------------------------- result, compare -- */

const resultCache = new Map();   // id -> result document
let shownRuns = [];              // [{id, r, label}] in the result panel

async function getResult(id) {
  if (!resultCache.has(id)) resultCache.set(id, await api('GET', `/v1/jobs/${id}/result`));
  return resultCache.get(id);
}

/* A run's label in a comparison: its name, else what differs in a line. */
function runLabel(id, r) {
  const job = jobs.get(id) || {};
  return job.name ? `${job.name} (${short(id)})` : `${short(id)} ${conditions(r).split(' · ').slice(0, 2).join(' · ')}`;
}

function figure(svg, name) {
  const fig = document.createElement('figure');
  fig.append(svg);
  const cap = document.createElement('figcaption');
  cap.append(button('PNG', () => downloadPng(svg, name), 'small'));
  fig.append(cap);
  return fig;
}

function renderRuns() {
  const runs = shownRuns, figures = [];
  if (!runs.length) return;
  const stem = runs.length > 1 ? 'compare-' + runs.map(x => short(x.id)).join('-') : short(runs[0].id);
  const all = kind => runs.every(x => x.r[kind]);
  if (all('orbit')) figures.push(figure(orbitChart(runs), stem + '-orbit.png'));
  if (all('spectrum')) figures.push(figure(spectrumChart(runs), stem + '-spectrum.png'));
  if (all('bifurcation')) figures.push(figure(bifurcationChart(runs), stem + '-bifurcation.png'));
  if (runs.length === 1) {
    const r = runs[0].r;
    if (r.waterfall) figures.push(figure(waterfallChart(r), stem + '-waterfall.png'));
    if (r.regime_map) figures.push(figure(regimeMapChart(r), stem + '-map.png'));
    if (r.campbell) campbellCharts(r).forEach((svg, i) => figures.push(figure(svg, stem + ['-campbell.png', '-zeta.png', '-shapes.png'][i])));
    if (r.unbalance_response) unbalanceCharts(r).forEach((svg, i) => figures.push(figure(svg, stem + (i ? '-phase.png' : '-bode.png'))));
    if (r.critical_speed_map) figures.push(figure(criticalMapChart(r), stem + '-critical_speed_map.png'));
    if (r.frequency_response) frequencyCharts(r).forEach((svg, i) => figures.push(figure(svg, stem + (i ? '-frf-phase.png' : '-frf.png'))));
    // stability.js: continuation, Floquet multipliers, Lyapunov exponents
    for (const [member, draw] of ((window.RotordStability && window.RotordStability.plots) || [])) {
      const svg = r[member] && draw(r);
      if (svg) figures.push(figure(svg, `${stem}-${svg.dataset.kind || member}.png`));
    }
    const model = (r.request || {}).model;
    if (model) figures.push(figure(modelDrawing(model, r.request.rub), stem + '-model.png'));
  }
  document.getElementById('plots').replaceChildren(...figures);
  const fails = runs.length === 1 ? failuresTable(runs[0].r) : null;
  document.getElementById('failures').replaceChildren(...(fails ? [fails] : []));
  if (runs.length > 1 && !figures.length) {
    document.getElementById('plots').textContent = 'These results have no plot in common (orbit, spectrum or bifurcation).';
  }
}

let showSeq = 0;   // the latest showRuns call; an older one that resumes later drops its work

async function showRuns(ids) {
  const panel = document.getElementById('result-panel');
  const seq = ++showSeq;
  try {
    const runs = [];
    for (const id of ids) {
      const r = await getResult(id);
      runs.push({ id, r, label: runLabel(id, r) });
    }
    if (seq !== showSeq) return;   // a later call (a click, a hash change) owns the panel
    shownRuns = runs;
    if (shownRuns.length > 1) {   // label each run by what differs between them
      const parts = shownRuns.map(x => conditions(x.r).split(' · '));
      shownRuns.forEach((x, i) => {
        const own = parts[i].filter(p => !parts.every(q => q.includes(p)));
        const job = jobs.get(x.id) || {};
        x.label = `${job.name || short(x.id)}${own.length ? ' ' + own.join(' · ') : ''}`;
      });
    }
    shownJob = ids.length === 1 ? ids[0] : null;
    renderJobs();
    const one = ids.length === 1;
    document.getElementById('result-title').textContent = one ? `job ${short(ids[0])}` : `comparing ${ids.length} jobs`;
    document.getElementById('result-summary').replaceChildren(...shownRuns.map(x => {
      const p = document.createElement('div');
      p.textContent = (one ? '' : x.label + ' — ') + summary(x.r);
      return p;
    }));
    document.getElementById('downloads').hidden = !one;
    if (one) {
      const tables = document.getElementById('csv-table');
      const have = csvTables(shownRuns[0].r);
      tables.replaceChildren(...have.map(t => new Option(t, t)));
    }
    renderRuns();
    panel.hidden = false;
    panel.dataset.job = ids.join(',');
  } catch (err) {
    setFormMessage('result: ' + err.message, true);
  }
}

/* The CSV tables a result has (docs/api.md, "CSV"; api/csv.c decides the
 * same way), the analysis's main table first. */
function csvTables(r) {
  const has = {
    orbit: r.orbit, spectrum: r.spectrum, peaks: r.spectrum,
    poincare: r.poincare || (r.periodic && r.periodic.poincare), rub: r.rub,
    bifurcation: r.bifurcation, waterfall: r.waterfall, campbell: r.campbell,
    campbell_shapes: r.campbell, campbell_crossings: r.campbell,
    campbell_thresholds: r.campbell, campbell_support_shapes: r.campbell, regime_map: r.regime_map,
    sfd: r.sfd && Object.keys(r.sfd).length, failures: sweepOf(r),
    continuation: r.continuation, bifurcation_points: r.continuation,
    multipliers: r.periodic || r.continuation,
    lyapunov: r.lyapunov || (r.bifurcation && r.bifurcation.lyapunov),
    unbalance_response: r.unbalance_response, unbalance_peaks: r.unbalance_response,
    critical_speed_map: r.critical_speed_map, support_intersections: r.critical_speed_map,
    frequency_response: r.frequency_response, frequency_peaks: r.frequency_response,
  };
  const names = Object.keys(has).filter(t => has[t]);
  const main = ['bifurcation', 'waterfall', 'campbell', 'regime_map', 'continuation', 'unbalance_response',
    'critical_speed_map', 'frequency_response'].find(t => r[t]) ||
    (r.periodic ? 'multipliers' : 'orbit');
  return names.includes(main) ? [main].concat(names.filter(t => t !== main)) : names;
}

/* #job=ID shows one result, #compare=ID,ID,... overlays several. */
function route() {
  const m = /^#(job|compare)=([0-9a-f,]+)$/.exec(location.hash);
  if (!m) return;
  const ids = m[2].split(',').filter(Boolean);
  if (m[1] === 'compare') { selected.clear(); ids.forEach(id => selected.add(id)); }
  showRuns(m[1] === 'job' ? ids.slice(0, 1) : ids);
}

/* ---------------------------------------------------------- downloads -- */

function saveBlob(blob, name) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

async function downloadJson() {
  const run = shownRuns[0];
  saveBlob(new Blob([JSON.stringify(run.r)], { type: 'application/json' }), `${short(run.id)}-result.json`);
}

async function downloadCsv() {
  const run = shownRuns[0], table = document.getElementById('csv-table').value;
  try {
    const text = await apiText(`/v1/jobs/${run.id}/result?format=csv&table=${encodeURIComponent(table)}`, 'text/csv');
    saveBlob(new Blob([text], { type: 'text/csv' }), `${short(run.id)}-${table}.csv`);
  } catch (err) {
    setFormMessage('CSV: ' + err.message, true);
  }
}

/* The chart's SVG with the page's chart styles inlined, drawn on a canvas
 * at 2x and saved as PNG. */
function downloadPng(svg, name) {
  const copy = svg.cloneNode(true);
  const vb = svg.viewBox.baseVal;
  copy.setAttribute('xmlns', SVGNS);
  copy.setAttribute('width', vb.width);
  copy.setAttribute('height', vb.height);
  const style = svgEl('style', {});
  style.textContent = 'text{font:12px sans-serif;fill:#1d2433}.title{font-weight:600;font-size:13px}' +
    '.tick text,text.tick{font-size:11px;fill:#6b7385}.grid line{stroke:#e6e9ef}.axis{stroke:#8a93a5;fill:none}' +
    '.part-label,.node-label{font-size:10px}';
  copy.insertBefore(style, copy.firstChild);
  svgEl('rect', { width: '100%', height: '100%', fill: '#fff' }, null);
  copy.insertBefore(svgEl('rect', { width: vb.width, height: vb.height, fill: '#fff' }), style.nextSibling);
  const img = new Image();
  const url = URL.createObjectURL(new Blob([new XMLSerializer().serializeToString(copy)], { type: 'image/svg+xml' }));
  img.onload = () => {
    const canvas = document.createElement('canvas');
    canvas.width = vb.width * 2;
    canvas.height = vb.height * 2;
    const ctx = canvas.getContext('2d');
    ctx.scale(2, 2);
    ctx.drawImage(img, 0, 0);
    URL.revokeObjectURL(url);
    canvas.toBlob(b => saveBlob(b, name), 'image/png');
  };
  img.src = url;
}

/* --------------------------------------------------------------- init -- */

async function init() {
  initToken();
  form.addEventListener('submit', onSubmit);
  form.addEventListener('input', () => { disableSwept(); showRequestPreview(); });
  form.addEventListener('change', ev => {
    if (ev.target.dataset && ev.target.dataset.disk && presetModel) {
      document.getElementById('model-drawing').replaceChildren(modelDrawing(presetModel, rubFlags()));
    }
  });
  field('analysis').addEventListener('change', () => { updateFormFor(field('analysis').value); showRequestPreview(); });
  document.getElementById('preset').addEventListener('change', ev => {
    selectPreset(ev.target.value).catch(err => setFormMessage('preset: ' + err.message, true));
  });
  document.getElementById('refresh').addEventListener('click', loadJobs);
  document.getElementById('more-jobs').addEventListener('click', loadAllJobs);
  document.getElementById('job-search').addEventListener('input', ev => {
    renderJobs();
    if (ev.target.value.trim()) loadAllJobs();   // search every job, not the loaded page
  });
  document.getElementById('compare').addEventListener('click', () => {
    location.hash = 'compare=' + [...selected].join(',');
  });
  document.getElementById('log-scale').addEventListener('change', ev => { opt.log = ev.target.checked; renderRuns(); });
  document.getElementById('extra-lines').addEventListener('change', ev => { opt.lines = ev.target.checked; renderRuns(); });
  document.getElementById('download-json').addEventListener('click', downloadJson);
  document.getElementById('download-csv').addEventListener('click', downloadCsv);
  window.addEventListener('hashchange', route);
  updateFormFor(field('analysis').value);
  checkHealth();
  setInterval(checkHealth, 15000);
  try {
    await loadPresets();
  } catch (err) {
    if (!(err instanceof ApiError && err.status === 401)) setFormMessage('presets: ' + err.message, true);
  }
  showRequestPreview();
  await loadJobs();
  route();
}

init();
