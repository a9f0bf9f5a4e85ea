// Previews computed in the browser (issue #20, requirement 1), in headless Chromium at
// 1280×800: "Hello\nrobot" in Akronim over an 8-frame GIF. With the wasm engine the app
// deforms the α-slider drafts and the full preview itself, and its frames are the server's;
// without it, the app previews through the server and says so. Speed figures are printed
// here and measured by bench-preview.mjs (docs/webapp.md), not asserted.
// Needs target/debug/wakey and the wasm build (./scripts/build-wasm.sh).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { launch } from './chromium.mjs';
import { dragAlpha, figures, openRefine, serve } from './bench-preview.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let s, browser;

before(async () => {
  s = await serve();
  browser = await launch();
});

after(async () => {
  await browser?.close();
  s?.proc.kill();
});

const maxDiff = (a, b) => {
  assert.equal(a.length, b.length);
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
};

test('the server serves the engine with the right types and a CSP that lets it compile', async () => {
  const wasm = await fetch(new URL('/engine/wakey_wasm_bg.wasm', s.url));
  assert.equal(wasm.status, 200);
  assert.equal(wasm.headers.get('content-type'), 'application/wasm');
  const bytes = new Uint8Array(await wasm.arrayBuffer());
  assert.deepEqual([...bytes.subarray(0, 4)], [0, 0x61, 0x73, 0x6d], 'a WebAssembly module');
  const js = await fetch(new URL('/engine/wakey_wasm.js', s.url));
  assert.match(js.headers.get('content-type'), /^text\/javascript/);
  assert.match(await js.text(), /class Preview/);
  for (const bad of ['/engine/package.json', '/engine/..%2F..%2FCargo.toml', '/engine/wakey_wasm.d.ts']) {
    assert.equal((await fetch(new URL(bad, s.url))).status, 404, bad);
  }
  const page = await fetch(s.url);
  assert.match(page.headers.get('content-security-policy'), /script-src 'self' 'wasm-unsafe-eval'/);
});

test('an α drag is previewed in the browser, and its full preview is the server\'s', async () => {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await openRefine(page, s.url, s.gif);
  const info = await page.evaluate(() => ({
    engine: window.wakey.engine(), frames: window.wakey.state.preview.frames.length,
    points: window.wakey.state.preview.outline.points, status: document.querySelector('#latency').dataset.engine,
  }));
  assert.ok(info.engine.ready, `the engine is in use (${JSON.stringify(info.engine)})`);
  assert.equal(info.status, 'ready');
  assert.equal(info.frames, 8);
  assert.ok(info.points > 500, `Akronim has many control points (${info.points})`);
  // A frame in the middle of the motion.
  for (let i = 0; i < 3; i++) await page.keyboard.press('ArrowRight');
  const f = await page.evaluate(() => window.wakey.state.frame);
  assert.equal(f, 3);
  const before = await page.evaluate(() => window.wakey.state.preview.frames.map((x) => Array.from(x)));

  const run = await dragAlpha(page, { to: 6 });
  const fig = figures(run);
  console.log(`α drag, ${info.frames} frames, ${info.points} points: ${fig.drafts} drafts in ${fig.dragMs} ms ` +
    `(${fig.inputsPerSecond.toFixed(1)} mouse events/s) = ` +
    `${fig.updatesPerSecond.toFixed(1)} updates/s; input → painted median ${fig.inputToPaintMedianMs.toFixed(1)} ms ` +
    `(max ${fig.inputToPaintMaxMs.toFixed(1)}), draft compute median ${fig.draftComputeMedianMs.toFixed(1)} ms, ` +
    `full preview ${fig.fullComputeMs.toFixed(0)} ms`);
  if (SHOTS) {
    mkdirSync(SHOTS, { recursive: true });
    await page.screenshot({ path: join(SHOTS, 'preview-in-browser.png') });
  }
  // Computed here: every preview of the drag, drafts of the frame on screen, no request.
  assert.deepEqual(run.requests, [], 'no /api/preview while dragging');
  assert.deepEqual(fig.computed, ['browser']);
  assert.ok(fig.drafts >= 5, `drafts while dragging (${fig.drafts})`);
  assert.ok(run.previews.filter((p) => p.draft).every((p) => p.frames === 1), 'a draft is the frame on screen');
  const last = run.previews.at(-1);
  assert.equal(last.draft, false, 'the settled preview is the full one');
  assert.equal(last.frames, 8);
  assert.ok(run.previews.every((p) => p.painted > 0), 'each update was painted');
  const alpha = await page.evaluate(() => window.wakey.state.params.alpha);
  assert.ok(alpha > 5.5 && alpha <= 6.5, `α followed the drag (${alpha})`);
  const latency = await page.evaluate(() => document.querySelector('#latency').textContent);
  assert.match(latency, /in the browser/);

  // The frames changed, on screen and on every frame.
  const after = await page.evaluate(() => window.wakey.state.preview.frames.map((x) => Array.from(x)));
  const moved = maxDiff(before[f], after[f]);
  console.log(`frame ${f} moved by up to ${moved.toFixed(2)} text units`);
  assert.ok(moved > 0.05, 'the frame on screen changed');
  // The server, asked for the same settings, gives the same frames (it rounds to 0.01).
  const server = await page.evaluate(() => window.wakey.serverPreview());
  assert.equal(server.frames.length, after.length);
  const d = Math.max(...server.frames.map((fr, i) => maxDiff(fr, after[i])));
  console.log(`browser vs server frames: largest difference ${d.toFixed(4)} (text units)`);
  assert.ok(d < 0.05, `the browser's frames are the server's (largest difference ${d})`);
  assert.deepEqual(errors, []);
  await page.close();
});

test('an engine that finishes loading after the first preview still takes over', async () => {
  // A slow machine: the module arrives only once the server's first preview is on screen,
  // which was therefore asked without the outline the engine needs.
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  let release;
  const held = new Promise((ok) => { release = ok; });
  await ctx.route('**/engine/wakey_wasm_bg.wasm', async (route) => { await held; await route.continue(); });
  const page = await ctx.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(s.url);
  await page.setInputFiles('#gif-file', s.gif);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.includes('frames'));
  await page.fill('#text', 'Hi');
  await page.click('#generate');
  await page.waitForFunction(() => window.wakey.state.preview, null, { timeout: 60_000 });
  const early = await page.evaluate(() => window.wakey.engine());
  assert.equal(early.status, 'loading', `the module was held back (${JSON.stringify(early)})`);
  release();
  await page.waitForFunction(() => window.wakey.engine().ready, null, { timeout: 60_000 });
  assert.deepEqual(errors, []);
  await ctx.close();
});

test('without the engine, the app previews through the server and says so', async () => {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.route('**/engine/**', (r) => r.fulfill({ status: 404, contentType: 'application/json', body: '{"error":{"message":"none"}}' }));
  await openRefine(page, s.url, s.gif);
  const info = await page.evaluate(() => ({
    engine: window.wakey.engine(), status: document.querySelector('#latency').dataset.engine,
    text: document.querySelector('#latency').textContent, title: document.querySelector('#latency').title,
  }));
  assert.equal(info.engine.status, 'off');
  assert.equal(info.status, 'off');
  assert.match(info.text, /on the server/);
  assert.match(info.title, /did not load/);
  const before = await page.evaluate(() => Array.from(window.wakey.state.preview.frames[2]));
  const run = await dragAlpha(page, { to: 6, steps: 10, gapMs: 60 });
  assert.ok(run.requests.length >= 2, `previews asked of the server (${run.requests.length})`);
  assert.ok(run.requests.every((u) => !u.includes('engine=1')), 'no engine data asked for');
  assert.deepEqual(figures(run).computed, ['server']);
  assert.equal(run.previews.at(-1).draft, false);
  const after = await page.evaluate(() => Array.from(window.wakey.state.preview.frames[2]));
  const moved = maxDiff(before, after);
  assert.ok(moved > 0.05, `the preview changed (${moved})`);
  assert.deepEqual(errors, []);
  await page.close();
});
