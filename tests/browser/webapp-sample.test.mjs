// The font and colour sample on the Input view, before Generate, in Chromium at 1280×800:
// the text in the chosen font (drawn by the in-browser engine, the pipeline's own shaping),
// colour and background, following each change, with no request to the pipeline; an
// uploaded font gives the same picture as the bundled font it is a copy of; a system font is
// drawn by the browser, which the note says. WAKEY_SCREENSHOTS=dir saves the Input view.
// Needs target/debug/wakey (cargo build) and the wasm build (./scripts/build-wasm.sh).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { launch } from './chromium.mjs';
import { WAKEY, startServer } from './server.mjs';
import { PKG, ROOT, requirePackage } from './wasm-helpers.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let server, url, browser, page, tmp;
const pageErrors = [], pipeline = [];

/** Waits for a sample newer than the last one seen, then reads its pixels. */
let seen = 0;
async function sample() {
  await page.waitForFunction((n) => window.wakey.stats.sample.drawn > n, seen, { timeout: 30_000 });
  // Settled: no newer sample within 300 ms.
  let n;
  do { n = await page.evaluate(() => window.wakey.stats.sample.drawn); await page.waitForTimeout(300); }
  while (n !== await page.evaluate(() => window.wakey.stats.sample.drawn));
  seen = n;
  return page.evaluate(() => {
    const c = document.querySelector('#font-sample');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const count = (f) => { let k = 0; for (let i = 0; i < d.length; i += 4) if (f(d[i], d[i + 1], d[i + 2], d[i + 3])) k++; return k; };
    let hash = 0;
    for (let i = 0; i < d.length; i += 4) hash = (hash * 31 + (d[i] >> 4)) | 0;
    return {
      source: c.dataset.source, font: c.dataset.font, note: document.querySelector('#font-sample-note').textContent,
      red: count((r, g, b, a) => a > 200 && r > 180 && g < 80 && b < 80),
      blue: count((r, g, b, a) => a > 200 && b > 180 && r < 80 && g < 80),
      yellowBg: count((r, g, b) => r > 240 && g > 220 && b < 60),
      clear: count((r, g, b, a) => a === 0),
      hash, size: [c.width, c.height],
    };
  });
}

before(async () => {
  assert.ok(existsSync(WAKEY), `build the CLI first: cargo build -p wakey-cli (${WAKEY})`);
  requirePackage();
  process.env.WAKEY_WASM_DIR ??= join(PKG, 'web');
  tmp = mkdtempSync(join(tmpdir(), 'wakey-sample-'));
  const s = await startServer(join(tmp, 'data'));
  server = s.proc;
  url = s.url;
  browser = await launch();
  page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('request', (r) => { if (/\/api\/(preview|track|projects)/.test(r.url())) pipeline.push(r.url()); });
  await page.goto(url);
  await page.waitForFunction(() => window.wakey.engine().status === 'ready', null, { timeout: 30_000 });
});

after(async () => {
  await browser?.close();
  server?.kill();
  if (tmp) rmSync(tmp, { recursive: true, force: true });
});

test('the sample shows the text in the chosen font and colour, drawn by the engine', { timeout: 60_000 }, async () => {
  await page.fill('#text', 'Hello\nrobot');
  await page.evaluate(() => { const c = document.querySelector('#color'); c.value = '#e01010'; c.dispatchEvent(new Event('input', { bubbles: true })); });
  const inter = await sample();
  assert.equal(inter.source, 'engine');
  assert.equal(inter.font, 'bundled:inter');
  assert.ok(inter.red > 500, `red text (${inter.red} red pixels)`);
  assert.match(inter.note, /^Inter.*#e01010, on #ffffff$/);

  await page.selectOption('#font', 'bundled:akronim');
  const akronim = await sample();
  assert.equal(akronim.font, 'bundled:akronim');
  assert.notEqual(akronim.hash, inter.hash, 'another font, another picture');
  // Akronim's hairlines have far less ink than Inter Bold.
  assert.ok(akronim.red > 100 && akronim.red < 0.7 * inter.red, `Akronim ${akronim.red} against Inter ${inter.red} red pixels`);

  await page.evaluate(() => { const c = document.querySelector('#color'); c.value = '#1010e0'; c.dispatchEvent(new Event('input', { bubbles: true })); });
  const blue = await sample();
  assert.ok(blue.blue > 100 && blue.red === 0, `the colour follows (${blue.blue} blue, ${blue.red} red)`);
  await page.evaluate(() => { const c = document.querySelector('#background'); c.value = '#ffee00'; c.dispatchEvent(new Event('input', { bubbles: true })); });
  const yellow = await sample();
  assert.ok(yellow.yellowBg > 0.5 * yellow.size[0] * yellow.size[1], 'the background colour shows behind the text');
  await page.check('#transparent');
  const clear = await sample();
  assert.ok(clear.clear > 0.5 * clear.size[0] * clear.size[1], 'transparent: the canvas is clear (a checkerboard behind)');
  assert.match(clear.note, /transparent/);
  if (SHOTS) { mkdirSync(SHOTS, { recursive: true }); await page.screenshot({ path: join(SHOTS, 'webapp-font-sample.png') }); }
  await page.uncheck('#transparent');
  assert.deepEqual(pipeline, [], 'no tracking, preview or project request for the sample');
});

test('an uploaded font draws the same as the bundled font it copies; a system font says how it is drawn', { timeout: 60_000 }, async () => {
  await page.selectOption('#font', 'bundled:noto-sans');
  const bundled = await sample();
  await page.setInputFiles('#font-file', join(ROOT, 'crates/text/fonts/NotoSans-Regular.ttf'));
  await page.waitForFunction(() => document.querySelector('#font').value.startsWith('upload:'));
  const uploaded = await sample();
  assert.equal(uploaded.source, 'engine');
  assert.match(uploaded.font, /^upload:/);
  assert.equal(uploaded.hash, bundled.hash, 'the same picture from the uploaded copy');

  const hasSystem = await page.evaluate(() => [...document.querySelectorAll('#font option')].some((o) => o.value === 'system'));
  if (hasSystem) {
    await page.selectOption('#font', 'system');
    await page.fill('#system-font', 'DejaVu Sans');
    const sys = await sample();
    assert.equal(sys.source, 'browser');
    assert.match(sys.note, /drawn by the browser with the system font/);
    assert.ok(sys.blue > 100, 'the text is drawn');
  }
  assert.deepEqual(pageErrors, []);
});
