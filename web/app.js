// The operator page: picks a run, polls its camera, state, tree and operator request, follows its
// events and keeps the runs list and results table up to date.
import {askToken, followEvents, getJson, postJson} from './api.js';
import {CameraView} from './camera.js';
import {MapView} from './map.js';
import {renderTree} from './tree.js';
import {loadScenarios, onStart, renderResults, renderRuns} from './runs.js';

const $ = (id) => document.getElementById(id);
const camera = new CameraView();
const map = new MapView();
let runId = null;
let runInfo = null;
let stopEvents = null;

function banner(text) {
  $('banner').textContent = text || '';
  $('banner').hidden = !text;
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
  $('event-log').innerHTML = '';
  if (stopEvents) stopEvents();
  stopEvents = id ? followEvents(id, logEvent) : null;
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
  } catch (error) { banner(`${error.message}`); }
}

async function refreshReport() {
  if (!runId) return renderResults(null, null);
  try { renderResults(await getJson(`/api/runs/${runId}/report`), runId); } catch { /* not yet */ }
}

const isLive = () => runInfo && runInfo.live;

async function refreshState() {
  if (!isLive()) return;
  try { map.update(await getJson(`/api/runs/${runId}/state`)); } catch { /* no snapshot yet */ }
}

async function refreshTree() {
  if (!isLive()) return;
  try { renderTree(await getJson(`/api/runs/${runId}/tree`)); } catch { /* no snapshot yet */ }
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
  try { await loadScenarios(); } catch (error) { banner(error.message); }
  const fromHash = /run=([^&]+)/.exec(location.hash);
  if (fromHash) select(fromHash[1]);
  every(1000, refreshRun);
  every(2000, refreshRuns);
  every(2000, refreshReport);
  every(200, refreshState);
  every(250, () => (isLive() ? camera.pollCamera() : null));
  every(300, () => (isLive() ? camera.pollOperator() : null));
  every(500, refreshTree);
}
main();
