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
