// Load measurement (not a ctest): does a run slow down while 10 browser-like clients poll its
// camera and state at 10 Hz? Runs the same `mini` trial (auto operator, as fast as possible)
// alternately without and with the pollers and prints the run's wall time for each.
//
// usage: node load_probe.mjs --evbsort build/evbsort --root REPO [--pairs 2] [--clients 10]
import {spawn} from 'node:child_process';
import {mkdtempSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';

const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, value, i, all) =>
  (value.startsWith('--') ? [...pairs, [value.slice(2), all[i + 1]]] : pairs), []));
const pairs = Number(args.pairs || 2);
const clients = Number(args.clients || 10);
const scenario = args.scenario || 'mini';
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const work = mkdtempSync(join(tmpdir(), 'evb-load-'));
const server = spawn(args.evbsort, ['--root', args.root, 'serve', '--port', '0', '--db', join(work, 'load.db')],
                     {stdio: ['ignore', 'pipe', 'inherit']});
const base = await new Promise((resolve, reject) => {
  let text = '';
  server.stdout.on('data', (d) => { text += d; const m = /listening on (http:\/\/[^/\s]+)\//.exec(text); if (m) resolve(m[1]); });
  server.on('exit', (code) => reject(new Error(`serve exited ${code}`)));
});

async function trial(withLoad, seed) {
  const created = await fetch(`${base}/api/runs`, {method: 'POST', headers: {'Content-Type': 'application/json'},
    body: JSON.stringify({scenario, seed, operator: 'auto', realtime_factor: 0})}).then((r) => r.json());
  const id = created.id;
  let running = true;
  let requests = 0;
  let bytes = 0;
  let latencySum = 0;
  let errors = 0;
  const poller = async () => {
    while (running) {
      const start = performance.now();
      for (const path of ['camera.png', 'state']) {
        try {
          const response = await fetch(`${base}/api/runs/${id}/${path}`);
          const body = await response.arrayBuffer();
          if (response.ok) bytes += body.byteLength; else if (response.status !== 404) ++errors;
          ++requests;
        } catch { ++errors; }
      }
      const took = performance.now() - start;
      latencySum += took;
      await sleep(Math.max(0, 100 - took));  // 10 Hz per client
    }
  };
  const pollers = withLoad ? Array.from({length: clients}, poller) : [];
  let info;
  for (;;) {
    info = await fetch(`${base}/api/runs/${id}`).then((r) => r.json());
    if (!['created', 'running', 'paused'].includes(info.status)) break;
    await sleep(250);
  }
  running = false;
  await Promise.all(pollers);
  return {id, status: info.status, wall_s: info.wall_time_s, sim_s: info.sim_time_s, placed: `${info.parts_placed}/${info.parts_total}`,
          requests, mb: bytes / 1e6, cycle_ms: requests ? latencySum / (requests / 2) : 0, errors};
}

const results = {quiet: [], loaded: []};
try {
  for (let i = 0; i < pairs; ++i) {
    for (const withLoad of [false, true]) {
      const r = await trial(withLoad, 1);
      (withLoad ? results.loaded : results.quiet).push(r);
      console.log(`${withLoad ? `${clients} pollers` : 'no pollers'}: run ${r.id} ${r.status} ${r.placed}, wall ${r.wall_s.toFixed(2)} s, ` +
                  `sim ${r.sim_s.toFixed(1)} s` + (withLoad ? `, ${r.requests} requests (${(r.requests / r.wall_s).toFixed(0)}/s), ` +
                  `${r.mb.toFixed(1)} MB, camera+state cycle ${r.cycle_ms.toFixed(1)} ms, ${r.errors} errors` : ''));
    }
  }
  const mean = (list) => list.reduce((s, r) => s + r.wall_s, 0) / list.length;
  const quiet = mean(results.quiet);
  const loaded = mean(results.loaded);
  console.log(`mean wall time: ${quiet.toFixed(2)} s without, ${loaded.toFixed(2)} s with ${clients} pollers at 10 Hz: ` +
              `slowdown ${(100 * (loaded / quiet - 1)).toFixed(1)} %`);
} finally {
  server.kill('SIGTERM');
  await new Promise((r) => { server.on('exit', r); setTimeout(r, 10000); });
  rmSync(work, {recursive: true, force: true});
}
