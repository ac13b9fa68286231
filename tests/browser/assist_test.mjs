// Browser test (ctest label `browser`): a `mini` run in assist mode. The robot initialises its
// tracker itself and the page shows its proposal drawn on the frame; the person (this test)
// only presses Accept. Checks that each proposal is shown as the robot's, that Accept lets the
// run go on, and that every part ends in its own bin with no clicks.
//
// usage: node assist_test.mjs --evbsort build/evbsort --root REPO --out DIR [--timeout-s 240]
import {join} from 'node:path';
import {Checks, openPage, parseArgs, sleep, startRunFromPage, startServer} from './harness.mjs';

const args = parseArgs('node assist_test.mjs --evbsort PATH --root REPO --out DIR');
const timeoutS = Number(args['timeout-s'] || 240);
const checks = new Checks();
const {log, check} = {log: checks.log.bind(checks), check: checks.check.bind(checks)};

const server = await startServer(args.evbsort, args.root);
log('server at', server.base);
let context;
let exitCode = 1;
try {
  let page;
  ({context, page} = await openPage(checks));
  const runId = await startRunFromPage(page, server.base,
                                       {scenario: 'mini', seed: 1, operator: 'assist', realtimeFactor: 0});
  log('assist run', runId, 'started from the page');
  const deadline = Date.now() + timeoutS * 1000;
  const done = new Set();
  let accepted = 0;
  let clicksAsked = 0;
  for (;;) {
    if (Date.now() > deadline) { check(false, `the run did not finish in ${timeoutS} s`); break; }
    const info = (await server.api(`/api/runs/${runId}`)).body;
    if (!['running', 'paused', 'created'].includes(info.status)) {
      check(info.status === 'finished', `the run ended ${info.status}: ${info.failure || ''}`);
      break;
    }
    const request = (await server.api(`/api/runs/${runId}/operator`)).body;
    if (!request || !request.pending || done.has(request.request_id)) { await sleep(200); continue; }
    if (!request.proposed) {
      // The robot found nothing that passed its gate: a person would click; none should be needed.
      ++clicksAsked;
      log(`request ${request.request_id}: ${request.class} asks for clicks; operator/auto`);
      await server.api(`/api/runs/${runId}/operator/auto`, {method: 'POST'});
      done.add(request.request_id);
      continue;
    }
    // The page shows the proposal as the robot's, with Accept enabled.
    await page.waitForSelector('#op-result', {state: 'visible', timeout: 20000});
    await page.waitForFunction(() => /robot found/.test(document.getElementById('op-quality').textContent),
                               null, {timeout: 20000});
    check(await page.isEnabled('#op-accept'), 'Accept is disabled on a proposal');
    check(await page.isDisabled('#op-submit'), 'Submit is enabled with no clicks');
    await page.screenshot({path: join(args.out, `assist-${String(accepted + 1).padStart(2, '0')}-${request.class}.png`)});
    log(`proposal ${request.request_id}: ${await page.textContent('#op-quality')}`);
    await page.click('#op-accept');
    await page.waitForSelector('#op-result', {state: 'hidden', timeout: 20000});
    done.add(request.request_id);
    ++accepted;
  }
  const report = (await server.api(`/api/runs/${runId}/report`)).body;
  const trial = report && report.trials && report.trials[0];
  check(report && report.summary && report.summary.total > 0 && report.summary.placed === report.summary.total,
        `report: ${JSON.stringify(report && report.summary)}`);
  check(clicksAsked === 0, `${clicksAsked} requests asked for clicks`);
  check(trial && trial.self_initialisations === accepted && accepted >= 4,
        `accepted ${accepted} proposals, the report counts ${trial && trial.self_initialisations}`);
  check(report && report.operator === 'assist', `the report's operator is ${report && report.operator}`);
  await page.screenshot({path: join(args.out, 'assist-finished.png'), fullPage: true});
  log(`accepted ${accepted} proposals`);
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
