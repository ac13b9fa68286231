// Browser test (ctest label `browser`): Debian's Chromium, driven by playwright-core, operates a
// `mini` run through the web page. It starts `evbsort serve`, starts the run with the web operator,
// clicks each requested init point where the scene's truth projects it (true part pose from /state,
// true camera pose and intrinsics of the frame, 3D points from assets/models/<class>.init), submits,
// accepts, and checks that every part reaches its own bin and that the results table fills in.
// Screenshots go to --out (under the build directory).
//
// usage: node operator_test.mjs --evbsort build/evbsort --root REPO --out DIR [--timeout-s 300]
import {spawn} from 'node:child_process';
import {mkdirSync, mkdtempSync, readFileSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';

const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, value, i, all) =>
  (value.startsWith('--') ? [...pairs, [value.slice(2), all[i + 1]]] : pairs), []));
const evbsort = args.evbsort;
const root = args.root;
const out = args.out || join(root, 'build', 'browser-artifacts');
const timeoutS = Number(args['timeout-s'] || 300);
if (!evbsort || !root) {
  console.error('usage: node operator_test.mjs --evbsort PATH --root REPO --out DIR');
  process.exit(2);
}
let chromium;
try {
  ({chromium} = await import('playwright-core'));
} catch {
  console.error('playwright-core is missing: run `npm ci` in tests/browser (scripts/setup does)');
  process.exit(1);
}
mkdirSync(out, {recursive: true});
const work = mkdtempSync(join(tmpdir(), 'evb-browser-'));
const started = Date.now();
const log = (...m) => console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s]`, ...m);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const failures = [];
function check(condition, message) {
  if (!condition) { failures.push(message); console.error('FAIL:', message); }
  return condition;
}

// ------------------------------------------------------------------ geometry from the truth
function rotation(q) {  // [w, x, y, z] -> row-major 3x3
  const [w, x, y, z] = q;
  return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]];
}
const apply = (R, p, v) => [0, 1, 2].map((i) => R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2] + p[i]);
const applyT = (R, p, v) => { const d = [v[0] - p[0], v[1] - p[1], v[2] - p[2]];
  return [0, 1, 2].map((i) => R[0][i] * d[0] + R[1][i] * d[1] + R[2][i] * d[2]); };

function initPoints(partClass) {
  const text = readFileSync(join(root, 'assets', 'models', `${partClass}.init`), 'utf8');
  const symmetric = /symmetric under a half turn/.test(text);
  const rows = text.split('\n').map((l) => l.replace(/#.*/, '').trim()).filter(Boolean);
  const n = Number(rows[0]);
  return {symmetric, points: rows.slice(1, 1 + n).map((r) => r.split(/\s+/).map(Number))};
}

// The clicks for `request`: the part of the requested class, among those still in the tray, whose
// init points all project inside the frame, nearest the image centre. A part symmetric under a
// half turn is clicked starting on the side nearest to the camera, as its .init file says.
function clicksFor(request, state) {
  const camera = state.camera;
  if (!camera || !camera.X_WC || !camera.intrinsics) return {error: 'the state publishes no camera truth (X_WC, intrinsics)'};
  const K = camera.intrinsics;
  const R_WC = rotation(camera.X_WC.q);
  const p_WC = camera.X_WC.p;
  const {symmetric, points} = initPoints(request.class);
  let best = null;
  for (const part of state.parts.filter((p) => p.class === request.class && !/bin/.test(p.where))) {
    const R_WO = rotation(part.q);
    let chosen = null;  // the variant of this part whose first edge is nearest the camera
    for (const flip of symmetric ? [false, true] : [false]) {
      const p_O = points.map(([x, y, z]) => (flip ? [-x, -y, z] : [x, y, z]));
      const p_C = p_O.map((p) => applyT(R_WC, p_WC, apply(R_WO, part.p, p)));
      if (p_C.some((p) => p[2] <= 0.05)) continue;
      const uv = p_C.map((p) => ({u: K.fx * p[0] / p[2] + K.cx, v: K.fy * p[1] / p[2] + K.cy}));
      if (uv.some(({u, v}) => u < 2 || v < 2 || u > K.width - 3 || v > K.height - 3)) continue;
      const edgeDistance = Math.hypot(...p_C[0].map((c, i) => (c + p_C[1][i]) / 2));
      if (!chosen || edgeDistance < chosen.edgeDistance) chosen = {part: part.id, uv, edgeDistance};
    }
    if (!chosen) continue;
    chosen.centre = chosen.uv.reduce((s, {u, v}) => s + Math.hypot(u - K.cx, v - K.cy), 0) / chosen.uv.length;
    if (!best || chosen.centre < best.centre) best = chosen;
  }
  return best || {error: `no ${request.class} of /state projects wholly into frame ${request.frame}`};
}

// ------------------------------------------------------------------------------ the server
const db = join(work, 'browser.db');
const server = spawn(evbsort, ['--root', root, 'serve', '--port', '0', '--db', db],
                     {stdio: ['ignore', 'pipe', 'pipe']});
let serverOutput = '';
server.stderr.on('data', (d) => { serverOutput += d; });
const base = await new Promise((resolve, reject) => {
  let text = '';
  server.stdout.on('data', (d) => {
    text += d;
    const m = /listening on (http:\/\/[^/\s]+)\//.exec(text);
    if (m) resolve(m[1]);
  });
  server.on('exit', (code) => reject(new Error(`evbsort serve exited with ${code}: ${serverOutput}`)));
  setTimeout(() => reject(new Error('evbsort serve did not start in 30 s')), 30000);
});
log('server at', base);
const api = async (path, init) => {
  const response = await fetch(base + path, init);
  const body = await response.json().catch(() => null);
  return {status: response.status, body};
};

let context;
let exitCode = 1;
try {
  const profile = mkdtempSync(join(tmpdir(), 'evb-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: {width: 1400, height: 1000},
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
           '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
  const page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (error) => check(false, `page error: ${error.message}`));
  page.on('console', (message) => { if (message.type() === 'error') log('console:', message.text()); });
  await page.goto(base + '/');
  await page.waitForSelector('#scenario-select option[value="mini"]', {state: 'attached', timeout: 10000});
  await page.selectOption('#scenario-select', 'mini');
  await page.fill('#seed-input', '1');
  await page.selectOption('#operator-select', 'web');
  await page.fill('#rtf-input', '0');
  await page.click('#start-btn');
  await page.waitForFunction(() => /run=/.test(location.hash) || !document.getElementById('banner').hidden,
                             null, {timeout: 60000});
  if (!/run=/.test(await page.evaluate(() => location.hash))) {
    await page.screenshot({path: join(out, '01-start-failed.png')});
    throw new Error(`the page could not start the run: ${await page.textContent('#banner')}`);
  }
  const runId = /run=([^&]+)/.exec(await page.evaluate(() => location.hash))[1];
  log('run', runId, 'started from the page');
  await page.screenshot({path: join(out, '01-started.png')});

  const deadline = Date.now() + timeoutS * 1000;
  const answered = new Map();  // request_id -> part id clicked
  let shots = 0;
  let accepted = 0;
  let rejected = 0;
  for (;;) {
    if (Date.now() > deadline) { check(false, `the run did not finish in ${timeoutS} s`); break; }
    const info = (await api(`/api/runs/${runId}`)).body;
    if (!['running', 'paused', 'created'].includes(info.status)) {
      check(info.status === 'finished', `the run ended ${info.status}: ${info.failure || ''}`);
      break;
    }
    const request = (await api(`/api/runs/${runId}/operator`)).body;
    if (!request || !request.pending || answered.get(request.request_id) === 'accepted') { await sleep(300); continue; }
    // The page shows the request's panel and a frame at least as new as the request's.
    await page.waitForSelector('#operator-panel', {state: 'visible', timeout: 20000});
    await page.waitForFunction((frame) => {
      const m = /frame (\d+)/.exec(document.getElementById('camera-info').textContent);
      return m && Number(m[1]) >= frame && document.getElementById('op-class').textContent !== '-';
    }, request.frame, {timeout: 20000});
    const state = (await api(`/api/runs/${runId}/state`)).body;
    const clicks = clicksFor(request, state);
    if (clicks.error && /projects wholly/.test(clicks.error)) {
      // No part of the class is wholly in this view: a person would say so; the simulated
      // operator's answer does (the robot moves on to the next view point).
      log(`request ${request.request_id}: no ${request.class} in frame ${request.frame}; operator/auto`);
      const skipped = await api(`/api/runs/${runId}/operator/auto`, {method: 'POST'});
      check(skipped.status === 200, `operator/auto answered ${skipped.status}`);
      answered.set(request.request_id, 'skipped');
      continue;
    }
    if (!check(!clicks.error, clicks.error)) break;
    check(clicks.uv.length === request.labels.length, `${clicks.uv.length} points for ${request.labels.length} labels`);
    log(`request ${request.request_id}: ${request.class} on frame ${request.frame} -> ${clicks.part}`,
        clicks.uv.map(({u, v}) => `(${u.toFixed(1)}, ${v.toFixed(1)})`).join(' '));
    // The page polls the request: let it take this one up before clicking.
    await page.waitForFunction((first) => document.getElementById('op-next-label').textContent === first,
                               request.labels[0], {timeout: 20000});
    await sleep(1000);
    // The clicks go to viewport coordinates: bring the whole image into view first (clicking
    // Start may have scrolled the page down to the runs panel).
    await page.locator('#camera-canvas').scrollIntoViewIfNeeded();
    const canvas = await page.locator('#camera-canvas').boundingBox();
    for (let i = 0; i < clicks.uv.length; ++i) {
      const label = await page.textContent('#op-next-label');
      check(label === request.labels[i], `the page asks for '${label}', the request for '${request.labels[i]}'`);
      const {u, v} = clicks.uv[i];
      await page.mouse.click(canvas.x + u * canvas.width / 640, canvas.y + v * canvas.height / 480);
    }
    await page.screenshot({path: join(out, `${String(++shots + 1).padStart(2, '0')}-clicked-${request.class}.png`)});
    await page.click('#op-submit');
    await page.waitForSelector('#op-result', {state: 'visible', timeout: 60000});
    await page.screenshot({path: join(out, `${String(++shots + 1).padStart(2, '0')}-overlay-${request.class}.png`)});
    if (await page.isEnabled('#op-accept')) {
      await page.click('#op-accept');
      answered.set(request.request_id, 'accepted');
      ++accepted;
      log(`accepted: ${await page.textContent('#op-quality')}`);
      await page.waitForSelector('#op-result', {state: 'hidden', timeout: 10000});
    } else {
      ++rejected;
      log(`rejected: ${await page.textContent('#op-rejection')}`);
      if (!check(rejected <= 3, 'the tracker rejected the true points more than 3 times')) break;
      await page.click('#op-retry');
    }
  }

  // Every part in its own bin, the report complete, the page's results table filled in.
  const state = (await api(`/api/runs/${runId}/state`)).body;
  for (const part of state.parts || []) {
    check(/^in_own_bin/.test(part.where), `${part.id} ended ${part.where}`);
  }
  const report = (await api(`/api/runs/${runId}/report`)).body;
  check(report && report.summary && report.summary.placed === report.summary.total && report.summary.total > 0,
        `report: ${JSON.stringify(report && report.summary)}`);
  check(accepted >= (report && report.summary ? report.summary.total : 1), `accepted ${accepted} requests`);
  await page.waitForFunction(() => {
    const total = document.querySelector('#results-table tr.total');
    return total && /^(\d+)\/\1$/.test(total.children[1].textContent) && !/^0\//.test(total.children[1].textContent);
  }, null, {timeout: 15000}).catch(() => check(false, 'the results table did not show every part placed'));
  const rows = await page.$$eval('#results-table tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
  log('results table:', JSON.stringify(rows));
  check(rows.length >= 2, 'the results table has class rows and a total');
  // Compare runs: the store's one ended trial, grouped by scenario, operator and tree, with the
  // figures and the Wilson interval GET /api/report gives.
  const group = 'operator=web scenario=mini tree=default';
  await page.waitForFunction((g) => [...document.querySelectorAll('#compare-table tr.group-row')]
    .some((tr) => tr.dataset.group === g), group, {timeout: 15000})
    .catch(() => check(false, `the compare table has no group row '${group}'`));
  const groups = await page.$$eval('#compare-table tr.group-row', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
  log('compare table:', JSON.stringify(groups));
  const answer = (await api('/api/report?by=scenario,operator,tree')).body;
  const figures = answer && answer.groups && answer.groups[0];
  check(groups.length === 1 && figures && groups[0][1] === '1' &&
        groups[0][3] === `${figures.placed}/${figures.total}`, 'the compare table shows the one trial of the run');
  check(figures && groups.length === 1 &&
        groups[0][5].startsWith(`${(100 * figures.success_ci95[0]).toFixed(1)} – ${(100 * figures.success_ci95[1]).toFixed(1)} %`),
        `the compare table's interval is the API's: ${groups[0] && groups[0][5]}`);
  await page.screenshot({path: join(out, `${String(++shots + 1).padStart(2, '0')}-finished.png`), fullPage: true});
  log(`accepted ${accepted}, rejected ${rejected}; screenshots in ${out}`);
  exitCode = failures.length === 0 ? 0 : 1;
} catch (error) {
  console.error('FAIL:', error.stack || error);
  exitCode = 1;
} finally {
  if (context) await context.close().catch(() => {});
  server.kill('SIGTERM');
  await new Promise((r) => { server.on('exit', r); setTimeout(r, 15000); });
  rmSync(work, {recursive: true, force: true});
}
console.log(exitCode === 0 ? 'PASS' : `FAILED (${failures.length} checks)`);
process.exit(exitCode);
