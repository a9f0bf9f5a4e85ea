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

test('Generate runs the pipeline once, in its job, and later saves go through jobs too', { timeout: 180_000 }, async () => {
  const { page, url, asked } = await open([], 'c');
  // Every text the busy pill shows, as it changes.
  await page.evaluate(() => {
    window.pill = [];
    new MutationObserver(() => window.pill.push(document.querySelector('#busy-text').textContent))
      .observe(document.querySelector('#busy-text'), { childList: true, characterData: true, subtree: true });
  });
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 120_000 });
  const pill = await page.evaluate(() => window.pill);
  assert.ok(pill.some((t) => /^Generating… \d+ % · (queued|preparing|tracking|deforming|saving)/.test(t)), `the pill's percentage: ${pill}`);
  const upToJob = asked.slice(0, asked.indexOf('POST /api/jobs') + 1);
  assert.ok(upToJob.length > 0, `a job: ${asked}`);
  assert.ok(!upToJob.includes('POST /api/track') && !asked.includes('POST /api/preview'),
    `the job tracks and deforms; no tracking or preview request runs the pipeline beside it: ${asked}`);
  const first = await page.evaluate(() => ({
    id: window.wakey.state.projectId, computed: window.wakey.state.preview.computed,
    frames: window.wakey.state.preview.frames.length, kp: window.wakey.state.kp.file.keypoints.length,
    latency: document.querySelector('#latency').textContent,
  }));
  assert.equal(first.computed, 'job');
  assert.ok(first.frames > 1 && first.kp === first.frames, JSON.stringify(first));
  assert.match(first.latency, /Generated and saved/);
  // The frames on screen are the saved project's.
  const saved = await (await fetch(new URL(`/api/projects/${first.id}`, url))).json();
  const shown = await page.evaluate(() => window.wakey.state.preview.frames.map((f) => Array.from(f)));
  const d = Math.max(...saved.project.animation.frames.map((f, i) => Math.max(...f.map((q, k) => Math.max(Math.abs(q.x - shown[i][2 * k]), Math.abs(q.y - shown[i][2 * k + 1]))))));
  assert.ok(d < 1e-9, `shown as saved (${d})`);
  // Generate again with another text: the same project, saved over through a job.
  await page.click('#tab-input');
  await page.fill('#text', 'Queued again');
  const before = asked.length;
  await page.click('#generate');
  await page.waitForFunction(() => window.wakey.state.preview.computed === 'job' && !document.querySelector('#busy:not(.hidden)'), null, { timeout: 120_000 });
  await page.waitForSelector('#view-correct.active');
  const again = asked.slice(before);
  assert.ok(again.includes('POST /api/jobs') && !again.some((a) => a.startsWith('PUT ')), `${again}`);
  assert.ok(!again.includes('POST /api/track'), `the key points are kept, not tracked again: ${again}`);
  let { projects } = await (await fetch(new URL('/api/projects', url))).json();
  assert.deepEqual(projects.map((p) => p.id), [first.id], 'saved over, not beside');
  const p2 = await (await fetch(new URL(`/api/projects/${first.id}`, url))).json();
  assert.equal(p2.project.text.text, 'Queued again');
  // An explicit save after an edit: a job too, with no PUT.
  const mid = asked.length;
  await page.click('#tab-refine');
  await page.click('#save');
  await page.waitForFunction(() => /Saved\./.test(document.querySelector('#toast').textContent), null, { timeout: 120_000 });
  const saves = asked.slice(mid);
  assert.ok(saves.includes('POST /api/jobs') && !saves.some((a) => a.startsWith('PUT ')), `${saves}`);
  ({ projects } = await (await fetch(new URL('/api/projects', url))).json());
  assert.equal(projects.length, 1);
  assert.deepEqual(pageErrors, []);
  await page.close();
});

test('Cancel stops a queued job and saves nothing', { timeout: 120_000 }, async () => {
  const { page, url } = await open(['--job-workers', '0'], 'b');
  await page.click('#generate');
  await page.waitForSelector('#busy-cancel:not([hidden])', { timeout: 90_000 });
  await page.waitForFunction(() => /Generating… 0 % · queued/.test(document.querySelector('#busy-text').textContent));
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
