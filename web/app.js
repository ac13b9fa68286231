// The operator page: picks a run, polls its camera, state, tree and operator request, follows its
// events and keeps the runs list and results table up to date. The 3D view and the plots load
// their libraries on their own: without them (not installed) the rest of the page still works.
import {askToken, followEvents, getJson, postJson} from './api.js';
import {CameraView} from './camera.js';
import {MapView} from './map.js';
import {TreeView} from './tree.js';
import {RunsCompare, loadScenarios, onStart, renderResults, renderRuns} from './runs.js';

const $ = (id) => document.getElementById(id);
const camera = new CameraView();
const map = new MapView();
let scene3d = null;     // the 3D view once three.js and urdf-loader have loaded
let runPlots = null;    // the run's timeline and time per class, once uPlot has loaded
let comparison = null;  // the runs compared
const reports = new Map();  // run id -> report of an ended run (it no longer changes)
let runId = null;
let runInfo = null;
const treeView = new TreeView({onRunChanged: (info) => showRun(info), banner: (text) => banner(text)});
let stopEvents = null;

function banner(text) {
  $('banner').textContent = text || '';
  $('banner').hidden = !text;
}

function onEvent(event) {
  logEvent(event);
  if (runPlots) runPlots.onEvent(event);
}

function unavailable(element, what, error) {
  element.innerHTML = '';
  const note = document.createElement('div');
  note.className = 'unavailable';
  note.textContent = `${what} is unavailable: ${error.message}. Its libraries come from web/node_modules: ` +
                     'run scripts/setup (npm ci in web/) and reload.';
  element.appendChild(note);
}

async function loadScene3d() {
  const element = $('scene-3d');
  try {
    const {Scene3D, debugHandle} = await import('./scene3d.js');
    scene3d = new Scene3D(element);
    window.__scene3d = debugHandle(scene3d);
    $('follow-robot').onchange = (event) => scene3d.setFollow(event.target.checked);
    if (runId) scene3d.setRun(runId).catch((error) => banner(`3D view: ${error.message}`));
  } catch (error) {
    unavailable(element, 'The 3D view', error);
  }
}

async function loadPlots() {
  try {
    const {RunPlots, RunsComparison, plotsHandle} = await import('./plots.js');
    runPlots = new RunPlots($('timeline-plot'), $('class-plot'));
    comparison = new RunsComparison($('runs-success-plot'), $('runs-time-plot'));
    window.__plots = plotsHandle(runPlots, comparison);
    window.addEventListener('resize', () => { runPlots.resize(); comparison.resize(); });
    // The stream was followed before the plots loaded: follow it again from the run's start.
    if (runId) followRun(runId);
  } catch (error) {
    unavailable($('timeline-plot'), 'The plots', error);
  }
}

// One event stream per page, from the run's first event (the timeline needs them all; the hub keeps
// the last 4096).
function followRun(id) {
  if (stopEvents) stopEvents();
  $('event-log').innerHTML = '';
  if (runPlots) runPlots.reset();
  stopEvents = id ? followEvents(id, onEvent, {fromStart: true}) : null;
}

function logEvent(event) {
  const log = $('event-log');
  const item = document.createElement('li');
  const data = event.data || {};
  const text = event.type === 'status' ? `${data.path ?? data.uid}: ${data.prev ?? ''} -> ${data.status ?? ''}`
             : JSON.stringify(data);
  item.textContent = `[${Number(event.sim_time_s).toFixed(1)} s] ${event.type} ${text}`;
  item.dataset.type = event.type;
  log.appendChild(item);
  while (log.children.length > 200) log.removeChild(log.firstChild);
  log.scrollTop = log.scrollHeight;
}

function select(id) {
  if (id === runId) return;
  runId = id;
  runInfo = null;
  location.hash = id ? `run=${id}` : '';
  camera.setRun(id);
  map.setRun(id);
  treeView.setRun(id);
  if (id) treeView.refreshBreakpoints().catch(() => {});
  if (scene3d) scene3d.setRun(id).catch((error) => banner(`3D view: ${error.message}`));
  $('timeline-info').textContent = id ? `run ${id}` : '';
  followRun(id);
  refreshRun();
  refreshRuns();
  refreshReport();
}

function showRun(info) {
  runInfo = info;
  $('run-title').textContent = info ? `run ${info.id}: ${info.scenario}, seed ${info.seed}, ${info.operator} operator` : 'no run selected';
  const status = info ? info.status : '-';
  $('run-status').textContent = status;
  $('run-status').className = `badge ${status}`;
  $('run-figures').textContent = info
    ? `${info.parts_placed}/${info.parts_total} placed, sim ${Number(info.sim_time_s).toFixed(1)} s` +
      (info.realtime_factor_measured ? `, x${Number(info.realtime_factor_measured).toFixed(1)}` : '')
    : '';
  const live = info && info.live && ['running', 'paused', 'created'].includes(status);
  $('pause-btn').disabled = !(live && status === 'running');
  $('resume-btn').disabled = !(live && status === 'paused');
  $('stop-btn').disabled = !live;
}

async function refreshRun() {
  if (!runId) return showRun(null);
  try { showRun(await getJson(`/api/runs/${runId}`)); } catch (error) { banner(error.message); }
}

async function refreshRuns() {
  try {
    const {runs} = await getJson('/api/runs?limit=50');
    renderRuns(runs, runId, select);
    banner('');
    refreshComparison(runs).catch(() => {});
  } catch (error) { banner(`${error.message}`); }
}

// The newest runs that recorded parts, oldest first; an ended run's report is fetched once.
async function refreshComparison(runs) {
  if (!comparison) return;
  const chosen = runs.filter((r) => r.trials_total > 0 || r.live).slice(0, 8).reverse();
  const rows = [];
  for (const run of chosen) {
    let report = reports.get(run.id);
    if (!report) {
      report = await getJson(`/api/runs/${run.id}/report`).catch(() => null);
      const ended = !['running', 'paused', 'created'].includes(run.status);
      if (report && ended) reports.set(run.id, report);
    }
    rows.push({id: run.id, report});
  }
  comparison.update(rows);
}

async function refreshReport() {
  if (!runId) return renderResults(null, null);
  try { renderResults(await getJson(`/api/runs/${runId}/report`), runId); } catch { /* not yet */ }
}

const isLive = () => runInfo && runInfo.live;

async function refreshState() {
  if (!isLive()) return;
  let state;
  try { state = await getJson(`/api/runs/${runId}/state`); } catch { return; /* no snapshot yet */ }
  map.update(state);
  if (scene3d) scene3d.update(state);
  if (runPlots) runPlots.setTime(state.sim_time_s);
}

async function refreshTree() {
  if (!isLive()) return;
  let tree;
  try { tree = await getJson(`/api/runs/${runId}/tree`); } catch { return; /* no snapshot yet */ }
  treeView.update(tree);
}

// Each poller waits for its previous request, so a slow server is never flooded.
function every(ms, task) {
  const loop = async () => {
    try { await task(); } finally { setTimeout(loop, ms); }
  };
  loop();
}

for (const action of ['pause', 'resume', 'stop']) {
  $(`${action}-btn`).onclick = async () => {
    try { showRun(await postJson(`/api/runs/${runId}/${action}`)); } catch (error) { banner(error.message); }
  };
}
$('token-btn').onclick = () => { askToken(); refreshRuns(); loadScenarios().catch(() => {}); };

onStart((id, error) => {
  if (error) return banner(`Cannot start: ${error.message} (${error.where})`);
  banner('');
  select(id);
});

async function main() {
  loadScene3d();
  loadPlots();
  try { await loadScenarios(); } catch (error) { banner(error.message); }
  const fromHash = /run=([^&]+)/.exec(location.hash);
  if (fromHash) select(fromHash[1]);
  every(1000, refreshRun);
  every(2000, refreshRuns);
  every(2000, refreshReport);
  const compare = new RunsCompare();
  every(5000, () => compare.refresh());
  // 10 Hz, the rate the run publishes its state at in real time; the server serialises each state
  // once for every client.
  every(100, refreshState);
  every(250, () => (isLive() ? camera.pollCamera() : null));
  every(300, () => (isLive() ? camera.pollOperator() : null));
  every(500, refreshTree);
}
main();
