// Runs: the start form, the runs list, and the selected run's results in the form of the paper's
// tables (per class: placed / total, success, collection time mean and std); the runs' plots are in
// plots.js.
import {getJson, postJson} from './api.js';

const $ = (id) => document.getElementById(id);
const ORDER = ['cover_plate_a', 'cover_plate_b', 'battery_module', 'l_bracket'];
const NAMES = {cover_plate_a: 'cover plate A', cover_plate_b: 'cover plate B',
               battery_module: 'battery module', l_bracket: 'L-shape bracket'};

export async function loadScenarios() {
  const select = $('scenario-select');
  const {scenarios} = await getJson('/api/scenarios');
  select.innerHTML = '';
  for (const s of scenarios) {
    const option = document.createElement('option');
    option.value = s.name;
    option.textContent = s.name;
    option.title = s.description || '';
    select.appendChild(option);
  }
  if (scenarios.some((s) => s.name === 'mini')) select.value = 'mini';
}

export function onStart(callback) {
  $('start-form').addEventListener('submit', async (event) => {
    event.preventDefault();
    const body = {scenario: $('scenario-select').value, seed: Number($('seed-input').value || 1),
                  operator: $('operator-select').value, realtime_factor: Number($('rtf-input').value || 0)};
    try {
      const {id} = await postJson('/api/runs', body);
      callback(id, null);
    } catch (error) { callback(null, error); }
  });
}

export function renderRuns(runs, selectedId, onSelect) {
  const body = $('runs-table').querySelector('tbody');
  body.innerHTML = '';
  for (const run of runs) {
    const row = document.createElement('tr');
    row.dataset.id = run.id;
    if (run.id === selectedId) row.classList.add('selected');
    // Totals over every part recorded (ended trials and an interrupted one); a run with no part
    // recorded yet shows its current progress.
    const recorded = run.trials_total > 0;
    const placed = recorded ? `${run.trials_placed}/${run.trials_total}` : `${run.parts_placed}/${run.parts_total}`;
    const simTime = run.trials > 0 ? run.trials_sim_time_s_mean : run.sim_time_s;
    const cells = [run.id, run.scenario, run.seed ?? '', run.operator, run.status,
                   placed, `${Number(simTime).toFixed(1)} s`];
    for (const value of cells) {
      const cell = document.createElement('td');
      cell.textContent = value;
      row.appendChild(cell);
    }
    row.onclick = () => onSelect(run.id);
    body.appendChild(row);
  }
}

function classNames(summary) {
  const present = Object.keys(summary.classes || {});
  return ORDER.filter((c) => present.includes(c)).concat(present.filter((c) => !ORDER.includes(c)));
}

export function renderResults(report, runId) {
  $('results-run').textContent = runId ? `run ${runId}` : '';
  const body = $('results-table').querySelector('tbody');
  body.innerHTML = '';
  const summary = (report && report.summary) || {classes: {}};
  const names = classNames(summary);
  const row = (cells, cls) => {
    const tr = document.createElement('tr');
    if (cls) tr.className = cls;
    cells.forEach((value, i) => {
      const td = document.createElement('td');
      td.textContent = value;
      if (i > 0) td.className = 'num';
      tr.appendChild(td);
    });
    body.appendChild(tr);
    return tr;
  };
  for (const name of names) {
    const c = summary.classes[name];
    const tr = row([NAMES[name] || name, `${c.placed}/${c.total}`,
                    c.total ? `${(100 * c.placed / c.total).toFixed(1)} %` : '-',
                    Number(c.time_s_mean).toFixed(1), Number(c.time_s_std).toFixed(1)]);
    tr.dataset.class = name;
  }
  if (names.length) {
    row(['total', `${summary.placed}/${summary.total}`, `${(100 * summary.success_rate).toFixed(1)} %`,
         `${Number(summary.sim_time_s_mean).toFixed(1)} (trial)`, ''], 'total');
  }
  renderFailures(report);
}

// Every part that did not end in its bin, with the reason its last attempt failed.
function renderFailures(report) {
  const table = $('results-failures');
  const body = table.querySelector('tbody');
  body.innerHTML = '';
  for (const trial of (report && report.trials) || []) {
    for (const part of trial.parts || []) {
      if (part.outcome === 'placed') continue;
      const tr = document.createElement('tr');
      for (const value of [trial.seed, part.id, part.outcome, part.failure_reason || '-',
                           part.failure_attempt ?? '']) {
        const td = document.createElement('td');
        td.textContent = value;
        tr.appendChild(td);
      }
      body.appendChild(tr);
    }
  }
  table.hidden = body.children.length === 0;
}

// Compare runs: the grouped statistics of `evbsort report` (GET /api/report, the same code) over
// every ended trial of the server's store, one group per value of the chosen fields, each success
// rate with its 95% Wilson interval drawn as a bar.
const COMPARE_BY = ['scenario', 'operator', 'tree'];

export function groupLabel(group) {
  const entries = Object.entries(group || {});
  return entries.length ? entries.map(([field, value]) => `${field}=${value}`).join(' ') : 'all trials';
}

const percent = (x) => `${(100 * x).toFixed(1)}`;
const seconds = (x) => Number(x).toFixed(1);

// The interval [low, high] on a 0-100 % track, with the rate as a tick.
function intervalCell(rate, ci) {
  const td = document.createElement('td');
  td.className = 'ci';
  const text = document.createElement('span');
  text.textContent = `${percent(ci[0])} – ${percent(ci[1])} %`;
  const track = document.createElement('span');
  track.className = 'ci-track';
  track.title = `95% Wilson interval ${percent(ci[0])} – ${percent(ci[1])} %, rate ${percent(rate)} %`;
  const range = document.createElement('span');
  range.className = 'ci-range';
  range.style.left = `${100 * ci[0]}%`;
  range.style.width = `${100 * (ci[1] - ci[0])}%`;
  const tick = document.createElement('span');
  tick.className = 'ci-rate';
  tick.style.left = `${100 * rate}%`;
  track.append(range, tick);
  td.append(text, track);
  return td;
}

function renderCompare(answer) {
  const body = $('compare-table').querySelector('tbody');
  body.innerHTML = '';
  const row = (cls, group, cells, figures) => {
    const tr = document.createElement('tr');
    tr.className = cls;
    tr.dataset.group = group;
    for (const [value, numeric] of cells) {
      const td = document.createElement('td');
      td.textContent = value;
      if (numeric) td.className = 'num';
      tr.appendChild(td);
    }
    tr.insertBefore(intervalCell(figures.success_rate, figures.success_ci95), tr.children[5]);
    body.appendChild(tr);
    return tr;
  };
  for (const g of answer.groups) {
    const label = groupLabel(g.group);
    const tr = row('group-row', label, [
      [label], [g.trials, true], ['all'], [`${g.placed}/${g.total}`, true],
      [`${percent(g.success_rate)} %`, true], [seconds(g.trial_time_s.mean), true],
      [seconds(g.trial_time_s.std), true], [seconds(g.trial_time_s.median), true],
      [Number(g.operator_requests.mean).toFixed(1), true]], g);
    tr.title = `times per trial; time per placed part: mean ${seconds(g.placed_part_time_s.mean)} s, ` +
               `median ${seconds(g.placed_part_time_s.median)} s`;
    const present = Object.keys(g.classes);
    const names = ORDER.filter((c) => present.includes(c)).concat(present.filter((c) => !ORDER.includes(c)));
    for (const name of names) {
      const c = g.classes[name];
      const classRow = row('class-row', label, [
        [''], ['', true], [NAMES[name] || name], [`${c.placed}/${c.total}`, true],
        [`${percent(c.success_rate)} %`, true], [seconds(c.time_s.mean), true],
        [seconds(c.time_s.std), true], [seconds(c.time_s.median), true], ['', true]], c);
      classRow.dataset.class = name;
    }
  }
  $('compare-info').textContent = answer.groups.length
    ? `${answer.trials} ended trial(s) of the store in ${answer.groups.length} group(s)`
    : 'no ended trial in the store yet';
}

export class RunsCompare {
  constructor() {
    this.by = [...COMPARE_BY];
    this.fields = null;
    this.shown = '';
  }

  // A checkbox per field the server groups by, in its order.
  renderFields(fields) {
    this.fields = fields;
    const box = $('compare-by');
    box.innerHTML = 'group by';
    for (const field of fields) {
      const label = document.createElement('label');
      const input = document.createElement('input');
      input.type = 'checkbox';
      input.value = field;
      input.checked = this.by.includes(field);
      input.onchange = () => {
        this.by = [...box.querySelectorAll('input:checked')].map((i) => i.value);
        this.refresh();
      };
      label.append(input, ` ${field}`);
      box.appendChild(label);
    }
  }

  async refresh() {
    const by = this.by.join(',');
    let answer;
    try {
      answer = await getJson(`/api/report?by=${encodeURIComponent(by)}`);
    } catch (error) {
      $('compare-info').textContent = `unavailable: ${error.message}`;
      return;
    }
    if (by !== this.by.join(',')) return;  // the choice changed meanwhile: its own answer follows
    if (!this.fields) this.renderFields(answer.fields);
    // Rebuilt only when the figures change, so that a poll does not reset the reader's hover.
    const text = JSON.stringify(answer);
    if (text === this.shown) return;
    this.shown = text;
    renderCompare(answer);
  }
}
