// Browser test (ctest label `browser`): debugging a `mini` run's tree from the page. A breakpoint
// set by name on Grasp pauses the run when a Grasp starts; the graph opens the subtree to show the
// node it stopped at, whose details show the part it grasps; Resume goes on. A broken tree typed
// into the editor is refused with its line; the tree with the collection order reversed is
// reloaded and, once the part in hand is placed, the next part collected is the bracket, the first
// class of the new order.
//
// usage: node tree_debug_test.mjs --evbsort build/evbsort --root REPO --out DIR [--timeout-s 240]
import {join} from 'node:path';
import {Checks, openPage, parseArgs, sleep, startRunFromPage, startServer} from './harness.mjs';

const args = parseArgs('node tree_debug_test.mjs --evbsort PATH --root REPO --out DIR');
const timeoutS = Number(args['timeout-s'] || 240);
const checks = new Checks();
const {log, check} = {log: checks.log.bind(checks), check: checks.check.bind(checks)};
const classSubtrees = ['collect_cover_plate_a', 'collect_cover_plate_b', 'collect_battery_module', 'collect_l_bracket'];

const server = await startServer(args.evbsort, args.root);
log('server at', server.base);
let context;
let exitCode = 1;
try {
  let page;
  ({context, page} = await openPage(checks));
  const runId = await startRunFromPage(page, server.base,
                                       {scenario: 'mini', seed: 1, operator: 'none', realtimeFactor: 2});
  log('run', runId, 'started from the page');
  await page.waitForSelector('.tree-graph .node', {timeout: 20000});
  await page.fill('#bp-node', 'Grasp');
  await page.click('#bp-add');
  await page.waitForFunction(() => /Grasp/.test(document.getElementById('bp-list').textContent), null, {timeout: 10000});

  // The run pauses at the first Grasp, and the graph shows it.
  await page.waitForFunction(() => /paused at Grasp/.test(document.getElementById('tree-paused').textContent),
                             null, {timeout: timeoutS * 1000});
  const paused = (await server.api(`/api/runs/${runId}/tree`)).body;
  check(paused.status === 'paused' && paused.breakpoint_hit && paused.breakpoint_hit.type === 'Grasp',
        `the run is ${paused.status} at ${JSON.stringify(paused.breakpoint_hit)}`);
  log('paused at', paused.breakpoint_hit.path, 'at', paused.breakpoint_hit.sim_time_s, 's');
  await page.waitForSelector('#run-status.paused, #run-status:text("paused")', {timeout: 10000}).catch(() => {});
  check(await page.isEnabled('#resume-btn'), 'Resume is disabled while paused at a breakpoint');
  const hitBox = await page.waitForSelector('.tree-graph .node.hit[data-type="Grasp"]', {timeout: 10000});
  await hitBox.click();
  await page.waitForSelector('#node-details table.ports', {timeout: 10000});
  const details = await page.textContent('#node-details');
  check(/object_id/.test(details) && /cover_plate_a/.test(details), `the Grasp's details: ${details.slice(0, 200)}`);
  await page.screenshot({path: join(args.out, 'tree-debug-breakpoint.png'), fullPage: true});
  await sleep(600);
  const still = (await server.api(`/api/runs/${runId}`)).body;
  check(Math.abs(still.sim_time_s - paused.sim_time_s) < 1e-6, `the world moved while paused: ${still.sim_time_s} vs ${paused.sim_time_s}`);

  // The editor: a broken tree is refused with its line, the reversed order is accepted.
  await page.click('#bp-clear');
  await page.click('#tree-edit-btn');
  await page.waitForFunction(() => /collect_l_bracket/.test(document.getElementById('tree-xml').value), null, {timeout: 10000});
  const shipped = await page.inputValue('#tree-xml');
  await page.fill('#tree-xml', shipped.replace('</Sequence>', '</Sequenc>'));
  await page.click('#tree-reload-btn');
  await page.waitForFunction(() => /line \d+/.test(document.getElementById('tree-reload-result').textContent), null, {timeout: 10000});
  log('broken tree:', await page.textContent('#tree-reload-result'));
  const lines = shipped.split('\n');
  const subtreeLines = lines.map((l, i) => [l, i]).filter(([l]) => /<SubTree /.test(l));
  // A SubTree element may span two lines (its attributes wrap): move whole elements.
  const elements = [];
  for (let i = 0; i < lines.length; ++i) {
    if (!/<SubTree /.test(lines[i])) continue;
    let j = i;
    while (!/\/>\s*$/.test(lines[j])) ++j;
    elements.push({from: i, to: j});
  }
  check(elements.length === 4 && subtreeLines.length === 4, `the shipped tree has ${elements.length} class subtrees`);
  const first = elements[0].from, last = elements[elements.length - 1].to;
  const reversed = [...lines.slice(0, first),
                    ...elements.slice().reverse().flatMap((e) => lines.slice(e.from, e.to + 1)),
                    ...lines.slice(last + 1)].join('\n');
  await page.fill('#tree-xml', reversed);
  await page.click('#tree-reload-btn');
  await page.waitForFunction(() => /version 2 pending/.test(document.getElementById('tree-reload-result').textContent), null, {timeout: 10000});
  log('reload:', await page.textContent('#tree-reload-result'));

  // Resume: plate A is placed with the first tree, then the second takes over with the bracket.
  await page.click('#resume-btn');
  await page.waitForFunction(() => /tree v2/.test(document.getElementById('tree-version').textContent), null, {timeout: timeoutS * 1000});
  let firstStarted = null;
  const deadline = Date.now() + timeoutS * 1000;
  while (!firstStarted && Date.now() < deadline) {
    const statuses = await page.evaluate((names) => Object.fromEntries(names.map((n) => {
      const box = document.querySelector(`.tree-graph .node[data-name="${n}"]`);
      return [n, box ? box.dataset.status : 'missing'];
    })), classSubtrees.slice(1));
    firstStarted = Object.keys(statuses).find((n) => statuses[n] !== 'IDLE' && statuses[n] !== 'missing') || null;
    if (!firstStarted) await sleep(100);
  }
  check(firstStarted === 'collect_l_bracket', `after the reload ${firstStarted} started first`);
  await page.screenshot({path: join(args.out, 'tree-debug-reloaded.png'), fullPage: true});

  for (;;) {
    if (Date.now() > deadline) { check(false, `the run did not finish in ${timeoutS} s`); break; }
    const info = (await server.api(`/api/runs/${runId}`)).body;
    if (!['running', 'paused', 'created'].includes(info.status)) {
      check(info.status === 'finished', `the run ended ${info.status}: ${info.failure || ''}`);
      break;
    }
    await sleep(500);
  }
  const report = (await server.api(`/api/runs/${runId}/report`)).body;
  const trial = report && report.trials && report.trials[0];
  check(report && report.summary && report.summary.placed === 4, `report: ${JSON.stringify(report && report.summary)}`);
  check(trial && trial.tree_versions && trial.tree_versions.length === 2, `tree versions: ${JSON.stringify(trial && trial.tree_versions)}`);
  const versionOf = Object.fromEntries(((trial && trial.parts) || []).map((p) => [p.class, p.tree_version]));
  check(versionOf.cover_plate_a === 1 && versionOf.l_bracket === 2 && versionOf.cover_plate_b === 2,
        `parts by tree version: ${JSON.stringify(versionOf)}`);
  exitCode = checks.failures.length === 0 ? 0 : 1;
} catch (error) {
  console.error('FAIL:', error.stack || error);
  exitCode = 1;
} finally {
  if (context) await context.close().catch(() => {});
  await server.stop();
}
console.log(exitCode === 0 ? 'PASS' : `FAILED (${checks.failures.length} checks)`);
process.exit(exitCode);
