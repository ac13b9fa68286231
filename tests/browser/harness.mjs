// What every browser test needs: its arguments, playwright-core's Chromium, an `evbsort serve` on
// a free port with a store of its own, a page, and a list of failed checks.
import {spawn} from 'node:child_process';
import {mkdirSync, mkdtempSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/// `--name value` pairs of the command line; exits with a usage line when evbsort or root is missing.
export function parseArgs(usage) {
  const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, value, i, all) =>
    (value.startsWith('--') ? [...pairs, [value.slice(2), all[i + 1]]] : pairs), []));
  if (!args.evbsort || !args.root) {
    console.error(`usage: ${usage}`);
    process.exit(2);
  }
  args.out = args.out || join(args.root, 'build', 'browser-artifacts');
  mkdirSync(args.out, {recursive: true});
  return args;
}

export class Checks {
  constructor() {
    this.failures = [];
    this.started = Date.now();
  }
  log(...m) { console.log(`[${((Date.now() - this.started) / 1000).toFixed(1)} s]`, ...m); }
  check(condition, message) {
    if (!condition) { this.failures.push(message); console.error('FAIL:', message); }
    return condition;
  }
}

/// Starts `evbsort serve --port 0` with a store in a temporary folder; resolves to
/// {base, api(path, init), stop()}.
export async function startServer(evbsort, root) {
  const work = mkdtempSync(join(tmpdir(), 'evb-browser-'));
  const server = spawn(evbsort, ['--root', root, 'serve', '--port', '0', '--db', join(work, 'browser.db')],
                       {stdio: ['ignore', 'pipe', 'pipe']});
  let output = '';
  server.stderr.on('data', (d) => { output += d; });
  const base = await new Promise((resolve, reject) => {
    let text = '';
    server.stdout.on('data', (d) => {
      text += d;
      const m = /listening on (http:\/\/[^/\s]+)\//.exec(text);
      if (m) resolve(m[1]);
    });
    server.on('exit', (code) => reject(new Error(`evbsort serve exited with ${code}: ${output}`)));
    setTimeout(() => reject(new Error('evbsort serve did not start in 30 s')), 30000);
  });
  const api = async (path, init) => {
    const response = await fetch(base + path, init);
    const body = await response.json().catch(() => null);
    return {status: response.status, body};
  };
  const stop = async () => {
    server.kill('SIGTERM');
    await new Promise((r) => { server.on('exit', r); setTimeout(r, 15000); });
    rmSync(work, {recursive: true, force: true});
  };
  return {base, api, stop};
}

/// Debian's Chromium, headless, with one page; resolves to {context, page}. Page errors fail checks.
export async function openPage(checks) {
  let chromium;
  try {
    ({chromium} = await import('playwright-core'));
  } catch {
    console.error('playwright-core is missing: run `npm ci` in tests/browser (scripts/setup does)');
    process.exit(1);
  }
  const profile = mkdtempSync(join(tmpdir(), 'evb-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: {width: 1400, height: 1000},
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
           '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
  const page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (error) => checks.check(false, `page error: ${error.message}`));
  page.on('console', (message) => { if (message.type() === 'error') checks.log('console:', message.text()); });
  return {context, page};
}

/// Starts a run from the page's form; resolves to its id.
export async function startRunFromPage(page, base, {scenario, seed, operator, realtimeFactor}) {
  await page.goto(base + '/');
  await page.waitForSelector(`#scenario-select option[value="${scenario}"]`, {state: 'attached', timeout: 10000});
  await page.selectOption('#scenario-select', scenario);
  await page.fill('#seed-input', String(seed));
  await page.selectOption('#operator-select', operator);
  await page.fill('#rtf-input', String(realtimeFactor));
  await page.click('#start-btn');
  await page.waitForFunction(() => /run=/.test(location.hash) || !document.getElementById('banner').hidden,
                             null, {timeout: 60000});
  const hash = await page.evaluate(() => location.hash);
  if (!/run=/.test(hash)) throw new Error(`the page could not start the run: ${await page.textContent('#banner')}`);
  return /run=([^&]+)/.exec(hash)[1];
}
