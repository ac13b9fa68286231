// Browser test (ctest label `browser`): the page's 3D view and plots in Debian's Chromium, driven by
// playwright-core. It starts `evbsort serve` and a `mini` run with the web operator, holds it at
// its start, and checks that the 3D canvas (`#scene-3d canvas`) draws the robot where the view's
// camera and the robot's pose put it: the pixels that change when the robot is hidden lie in the
// robot's box projected by this test's own pinhole model, and are not the background. Then the
// run goes on until the base has driven half a metre: the robot's pixels move as its projected
// base does. Last, the plots' canvases exist and hold data: the timeline (class, action, operator
// waits), the time per class, and the runs compared. Screenshots go to --out.
//
// usage: node scene3d_test.mjs --evbsort build/evbsort --root REPO --out DIR [--timeout-s 240]
import {spawn} from 'node:child_process';
import {mkdirSync, mkdtempSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';

const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, value, i, all) =>
  (value.startsWith('--') ? [...pairs, [value.slice(2), all[i + 1]]] : pairs), []));
const {evbsort, root} = args;
const out = args.out || join(root || '.', 'build', 'browser-artifacts');
const timeoutS = Number(args['timeout-s'] || 240);
if (!evbsort || !root) {
  console.error('usage: node scene3d_test.mjs --evbsort PATH --root REPO --out DIR');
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
const work = mkdtempSync(join(tmpdir(), 'evb-scene3d-'));
const started = Date.now();
const log = (...m) => console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s]`, ...m);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const failures = [];
function check(condition, message) {
  if (!condition) { failures.push(message); console.error('FAIL:', message); }
  return condition;
}

// ------------------------------------------------------- the view's camera, projected by hand
const sub = (a, b) => a.map((v, i) => v - b[i]);
const dot = (a, b) => a.reduce((s, v, i) => s + v * b[i], 0);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => { const n = Math.hypot(...a); return a.map((v) => v / n); };

// A point of W to canvas pixels for a camera at `position` looking at `target` (vertical field of
// view fov_deg, drawing buffer width x height); null behind the near plane.
function project(camera, p) {
  const f = unit(sub(camera.target, camera.position));
  const r = unit(cross(f, camera.up));
  const u = cross(r, f);
  const d = sub(p, camera.position);
  const depth = dot(d, f);
  if (depth <= camera.near) return null;
  const t = Math.tan((camera.fov_deg * Math.PI) / 360);
  const ndcX = dot(d, r) / (depth * t * camera.aspect);
  const ndcY = dot(d, u) / (depth * t);
  return [((ndcX + 1) / 2) * camera.width, ((1 - ndcY) / 2) * camera.height];
}

// The robot's box (in base_link) at its base pose, projected: the pixel rectangle it covers.
function robotBox(camera, robot) {
  const {min, max} = robot.box_B;
  const {x, y, yaw} = robot.base;
  const pixels = [];
  for (const cx of [min[0], max[0]]) for (const cy of [min[1], max[1]]) for (const cz of [min[2], max[2]]) {
    const p = [x + Math.cos(yaw) * cx - Math.sin(yaw) * cy, y + Math.sin(yaw) * cx + Math.cos(yaw) * cy, cz];
    const pixel = project(camera, p);
    if (!pixel) return null;
    pixels.push(pixel);
  }
  const margin = 3;  // antialiased edges
  return {x0: Math.min(...pixels.map((p) => p[0])) - margin, x1: Math.max(...pixels.map((p) => p[0])) + margin,
          y0: Math.min(...pixels.map((p) => p[1])) - margin, y1: Math.max(...pixels.map((p) => p[1])) + margin,
          base: project(camera, [x, y, 0])};
}

// In the page: renders the frozen view with and without the robot and returns where they differ,
// counted inside and outside `box`, and how many of the differing pixels show the background.
function robotPixels(box) {
  const view = window.__scene3d;
  const canvas = view.canvas();
  const grab = () => {
    const copy = document.createElement('canvas');
    copy.width = canvas.width;
    copy.height = canvas.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(canvas, 0, 0);
    return ctx.getImageData(0, 0, copy.width, copy.height).data;
  };
  view.setRobotVisible(true);
  const withRobot = grab();
  view.setRobotVisible(false);
  const without = grab();
  view.setRobotVisible(true);
  const bg = [(view.background >> 16) & 255, (view.background >> 8) & 255, view.background & 255];
  let inside = 0, outside = 0, background = 0, sx = 0, sy = 0;
  for (let y = 0; y < canvas.height; ++y) {
    for (let x = 0; x < canvas.width; ++x) {
      const i = 4 * (y * canvas.width + x);
      const diff = Math.abs(withRobot[i] - without[i]) + Math.abs(withRobot[i + 1] - without[i + 1]) +
                   Math.abs(withRobot[i + 2] - without[i + 2]);
      if (diff < 24) continue;
      if (x >= box.x0 && x <= box.x1 && y >= box.y0 && y <= box.y1) ++inside; else ++outside;
      sx += x;
      sy += y;
      const bgDiff = Math.abs(withRobot[i] - bg[0]) + Math.abs(withRobot[i + 1] - bg[1]) + Math.abs(withRobot[i + 2] - bg[2]);
      if (bgDiff < 12) ++background;
    }
  }
  const n = inside + outside;
  return {inside, outside, background, centroid: n ? [sx / n, sy / n] : null};
}

// ------------------------------------------------------------------------------ the server
const server = spawn(evbsort, ['--root', root, 'serve', '--port', '0', '--db', join(work, 'scene3d.db')],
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
const post = (path, body = {}) => api(path, {method: 'POST', headers: {'Content-Type': 'application/json'},
                                            body: JSON.stringify(body)});

let context;
let exitCode = 1;
try {
  // The run, held at its start while the page loads.
  const created = await post('/api/runs', {scenario: 'mini', seed: 1, operator: 'web', realtime_factor: 3});
  if (created.status !== 201) throw new Error(`cannot start a run: ${JSON.stringify(created.body)}`);
  const runId = created.body.id;
  for (let i = 0; i < 100; ++i) {
    if ((await post(`/api/runs/${runId}/pause`)).status === 200) break;
    await sleep(50);
  }
  log('run', runId, 'started and paused');

  const profile = mkdtempSync(join(tmpdir(), 'evb-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, viewport: {width: 1400, height: 1000},
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
           '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
  const page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (error) => check(false, `page error: ${error.message}`));
  page.on('console', (message) => { if (message.type() === 'error') log('console:', message.text()); });
  await page.goto(`${base}/#run=${runId}`);
  await page.waitForSelector('#scene-3d canvas', {timeout: 30000});
  await page.waitForFunction(() => window.__scene3d && window.__scene3d.ready && window.__scene3d.state,
                             null, {timeout: 60000});
  const counts = await page.evaluate(() => window.__scene3d.counts());
  log('drawn:', JSON.stringify(counts));
  for (const body of ['floor', 'table', 'tray', 'kr500_left', 'kr500_right', 'bin_cover_plate_a', 'bin_l_bracket']) {
    check(counts.static_bodies.includes(body), `the 3D view has no ${body}`);
  }
  const shown = await page.evaluate(() => window.__scene3d.state);
  check(counts.parts === shown.parts.length && counts.parts > 0, `${counts.parts} parts drawn, ${shown.parts.length} in the state`);
  check(counts.laser === shown.laser_points.length, `${counts.laser} laser points drawn, ${shown.laser_points.length} in the state`);

  // Where the robot is drawn now, measured on a still view.
  const measure = async (name) => {
    await page.evaluate(() => window.__scene3d.freeze(true));
    const camera = await page.evaluate(() => window.__scene3d.camera());
    const robot = await page.evaluate(() => window.__scene3d.robot());
    const box = robotBox(camera, robot);
    if (!check(box, `${name}: the robot is behind the view's camera`)) return null;
    const pixels = await page.evaluate(robotPixels, box);
    await page.locator('#scene-section').screenshot({path: join(out, `scene3d-${name}.png`)});
    await page.evaluate(() => window.__scene3d.freeze(false));
    log(`${name}: base (${robot.base.x.toFixed(2)}, ${robot.base.y.toFixed(2)}), box`,
        `[${box.x0.toFixed(0)}..${box.x1.toFixed(0)}] x [${box.y0.toFixed(0)}..${box.y1.toFixed(0)}] px,`,
        `robot pixels ${pixels.inside} inside / ${pixels.outside} outside, ${pixels.background} background`);
    check(pixels.inside >= 300, `${name}: only ${pixels.inside} robot pixels in its projected box`);
    check(pixels.outside <= 0.01 * pixels.inside, `${name}: ${pixels.outside} robot pixels outside its projected box`);
    check(pixels.background <= 0.01 * pixels.inside, `${name}: ${pixels.background} robot pixels have the background's colour`);
    return {robot, box, pixels};
  };
  const atStart = await measure('start');
  const startState = await page.evaluate(() => window.__scene3d.state);
  check(atStart && Math.hypot(atStart.robot.base.x - startState.base_truth.x, atStart.robot.base.y - startState.base_truth.y) < 1e-6,
        'the robot is not drawn at the state\'s true base pose');

  // A base move: the run goes on until the base has driven half a metre.
  await post(`/api/runs/${runId}/resume`);
  const deadline = Date.now() + timeoutS * 1000;
  let moved = null;
  while (Date.now() < deadline) {
    const now = await page.evaluate(() => window.__scene3d.state && window.__scene3d.state.base_truth);
    if (now && Math.hypot(now.x - atStart.robot.base.x, now.y - atStart.robot.base.y) >= 0.5) { moved = now; break; }
    const request = (await api(`/api/runs/${runId}/operator`)).body;
    if (request && request.pending) await post(`/api/runs/${runId}/operator/auto`);
    await sleep(200);
  }
  if (check(moved, `the base did not drive 0.5 m in ${timeoutS} s`)) {
    await post(`/api/runs/${runId}/pause`);
    await sleep(500);  // the page takes the paused state up
    const after = await measure('moved');
    if (atStart && after) {
      const baseShift = Math.hypot(after.box.base[0] - atStart.box.base[0], after.box.base[1] - atStart.box.base[1]);
      const pixelShift = Math.hypot(after.pixels.centroid[0] - atStart.pixels.centroid[0],
                                    after.pixels.centroid[1] - atStart.pixels.centroid[1]);
      log(`the projected base moved ${baseShift.toFixed(1)} px, the robot's pixels ${pixelShift.toFixed(1)} px`);
      check(baseShift > 10, `the base's projection moved only ${baseShift.toFixed(1)} px`);
      check(pixelShift > 0.5 * baseShift && pixelShift < 2 * baseShift + 20,
            `the robot's pixels moved ${pixelShift.toFixed(1)} px for a base move of ${baseShift.toFixed(1)} px`);
    }
    await post(`/api/runs/${runId}/resume`);
  }

  // The plots: the timeline has the class and an action; an operator wait once a request closed.
  const waitDeadline = Date.now() + timeoutS * 1000;
  let intervals = [];
  while (Date.now() < waitDeadline) {
    intervals = await page.evaluate(() => (window.__plots ? window.__plots.intervals() : []));
    if (intervals.some((i) => i.key === 'operator' && i.end > i.start)) break;
    const request = (await api(`/api/runs/${runId}/operator`)).body;
    if (request && request.pending) { await sleep(1500); await post(`/api/runs/${runId}/operator/auto`); }
    await sleep(300);
  }
  const keys = new Set(intervals.map((i) => i.key));
  log('timeline lanes:', [...keys].join(', '));
  check(keys.has('class:cover_plate_a'), 'the timeline has no cover plate A interval');
  check(keys.has('action:NavigateTo'), 'the timeline has no NavigateTo interval');
  check(keys.has('operator'), 'the timeline has no operator wait');
  await page.waitForFunction(() => window.__plots && window.__plots.runsSuccess().points > 0 &&
                             window.__plots.classBars().values > 0, null, {timeout: 20000})
    .catch(() => check(false, 'the class bars or the runs compared got no data'));
  for (const [name, selector] of [['timeline', '#timeline-plot canvas'], ['classBars', '#class-plot canvas'],
                                  ['runsSuccess', '#runs-success-plot canvas'], ['runsTime', '#runs-time-plot canvas']]) {
    check(await page.locator(selector).count() > 0, `no canvas ${selector}`);
    const summary = await page.evaluate((n) => window.__plots[n](), name);
    log(`${name}: ${JSON.stringify(summary)}`);
    check(summary.points > 0 && summary.values > 0, `the ${name} plot has no data`);
  }
  await page.screenshot({path: join(out, 'scene3d-page.png'), fullPage: true});
  await post(`/api/runs/${runId}/stop`);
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
