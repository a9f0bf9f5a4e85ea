// A new project is made through the server's job queue (POST /api/jobs), in Chromium at
// 1280×800: the busy pill shows the server's percentage and stage, and its Cancel button
// cancels the job so that nothing is saved. The second server runs no job workers
// (`--job-workers 0`), so its job stays queued until it is cancelled: no race with a fast
// machine. WAKEY_SCREENSHOTS=dir saves the pill. Needs target/debug/wakey (cargo build).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { launch } from './chromium.mjs';
import { WAKEY, startServer } from './server.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let browser, tmp, gif;
const servers = [];
const pageErrors = [];

before(async () => {
  assert.ok(existsSync(WAKEY), `build the CLI first: cargo build --workspace --bin wakey (${WAKEY})`);
  tmp = mkdtempSync(join(tmpdir(), 'wakey-jobs-'));
  gif = join(tmp, 'sample.gif');
  execFileSync(WAKEY, ['sample', '-o', gif, '--quiet']);
  browser = await launch();
});

after(async () => {
  await browser?.close();
  for (const s of servers) s.kill();
  if (tmp) rmSync(tmp, { recursive: true, force: true });
});

async function open(extra, name) {
  const s = await startServer(join(tmp, name), extra);
  servers.push(s.proc);
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  const asked = [];
  page.on('request', (r) => asked.push(`${r.method()} ${new URL(r.url()).pathname}`));
  await page.goto(s.url);
  await page.setInputFiles('#gif-file', gif);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.includes('frames'));
  await page.fill('#text', 'Queued');
  return { page, url: s.url, asked };
}

test('Generate saves through a queued job and shows its progress', { timeout: 120_000 }, async () => {
  const { page, url, asked } = await open([], 'a');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 90_000 });
  const id = await page.evaluate(() => window.wakey.state.projectId);
  assert.ok(id, 'a project was saved');
  assert.ok(asked.includes('POST /api/jobs'), `the project came from a job: ${asked}`);
  assert.ok(!asked.includes('POST /api/projects'), `and not from the synchronous route: ${asked}`);
  const seen = await page.evaluate(() => window.wakey.stats.jobProgress);
  assert.ok(seen.length >= 1 && seen.every((p, i) => p >= 0 && p <= 100 && (i === 0 || p >= seen[i - 1])), `progress ${seen}`);
  const { projects } = await (await fetch(new URL('/api/projects', url))).json();
  assert.deepEqual(projects.map((p) => p.id), [id]);
  // The estimate of the time left, from the rate the progress has moved at: none at first,
  // then 60 % left at 30 % in 0.6 s is about 1.2 s.
  const [first, later] = await page.evaluate(async () => {
    const a = window.wakey.eta({ id: 99, state: 'running', progress: 10 });
    await new Promise((r) => setTimeout(r, 600));
    return [a, window.wakey.eta({ id: 99, state: 'running', progress: 40 })];
  });
  assert.equal(first, '');
  assert.match(later, /^ · about [1-3] s left$/);
  assert.ok(await page.isHidden('#busy-cancel'));
  await page.close();
});

test('Cancel stops a queued job and saves nothing', { timeout: 120_000 }, async () => {
  const { page, url } = await open(['--job-workers', '0'], 'b');
  await page.click('#generate');
  await page.waitForSelector('#busy-cancel:not([hidden])', { timeout: 90_000 });
  await page.waitForFunction(() => /Saving… 0 % · queued/.test(document.querySelector('#busy-text').textContent));
  // The pill covers no main action (issue #20: it used to sit on Generate).
  const overlap = await page.evaluate(() => {
    const a = document.querySelector('#busy').getBoundingClientRect();
    const b = document.querySelector('#generate').getBoundingClientRect();
    return !(a.right <= b.left || b.right <= a.left || a.bottom <= b.top || b.bottom <= a.top);
  });
  assert.equal(overlap, false, 'the busy pill does not cover Generate');
  if (SHOTS) {
    mkdirSync(SHOTS, { recursive: true });
    await page.screenshot({ path: join(SHOTS, 'webapp-job-cancel.png') });
  }
  await page.click('#busy-cancel');
  await page.waitForFunction(() => /Cancelled: the project was not saved/.test(document.querySelector('#toast').textContent));
  await page.waitForSelector('#busy', { state: 'hidden' });
  assert.ok(await page.isHidden('#busy-cancel'));
  assert.equal(await page.evaluate(() => window.wakey.state.projectId), null);
  const { projects } = await (await fetch(new URL('/api/projects', url))).json();
  assert.deepEqual(projects, []);
  assert.deepEqual(pageErrors, []);
  await page.close();
});
