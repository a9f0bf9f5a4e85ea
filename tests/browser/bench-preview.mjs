// The web app's α-slider drag, timed: "Hello\nrobot" in Akronim over an 8-frame GIF, in
// headless Chromium at 1280×800 (issue #20's bar: the preview follows at ≥ 20 updates a
// second). webapp-preview.test.mjs runs the same scenario and checks what it does; this file
// measures it: `node bench-preview.mjs [runs]` prints one JSON line per run and a summary
// with the date and the machine's load (at the start, then the 1/5/15-minute averages at the
// end), for a mouse drag and for a 60 Hz stream of input events (not a test: speed goals are
// benchmarks).
// Needs target/debug/wakey (or WAKEY_BIN) and the wasm build (./scripts/build-wasm.sh).
import { mkdtempSync, writeFileSync } from 'node:fs';
import { loadavg, tmpdir, cpus } from 'node:os';
import { join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch } from './chromium.mjs';
import { startServer } from './server.mjs';
import { PKG, makeGif, requirePackage } from './wasm-helpers.mjs';

export const TEXT = 'Hello\nrobot';

/** A data dir, an 8-frame 256×256 GIF made here, and `wakey serve` with the wasm build. */
export async function serve() {
  requirePackage();
  const tmp = mkdtempSync(join(tmpdir(), 'wakey-preview-'));
  const gif = join(tmp, 'eight.gif');
  writeFileSync(gif, makeGif({ frames: 8, size: 256 }));
  process.env.WAKEY_WASM_DIR ??= join(PKG, 'web');
  const s = await startServer(join(tmp, 'data'));
  return { ...s, gif, tmp };
}

/** Opens the app, generates the text over the GIF and goes to Refinement. */
export async function openRefine(page, url, gif) {
  await page.goto(url);
  await page.setInputFiles('#gif-file', gif);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.includes('frames'));
  await page.fill('#text', TEXT);
  await page.waitForFunction(() => [...document.querySelectorAll('#font option')].some((o) => o.value === 'bundled:akronim'));
  await page.selectOption('#font', 'bundled:akronim');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 60_000 });
  await idle(page);
  await page.click('#view-correct [data-goto="refine"]');
  await page.waitForSelector('#view-refine.active');
  await idle(page);
}

export const idle = (page) => page.waitForFunction(
  () => window.wakey.state.preview && !window.wakey.previewing() && !document.querySelector('#busy:not(.hidden)'),
  null, { timeout: 60_000 },
);

/**
 * Drags the α slider from its value to `to` in `steps` mouse moves `gapMs` apart (a fast
 * hand: the app coalesces what it cannot keep up with), releases, and waits for the full
 * preview. Returns the previews made (window.wakey.stats entries), the drag's duration and
 * the /api/preview requests seen meanwhile.
 */
export async function dragAlpha(page, { to = 6, steps = 60, gapMs = 8 } = {}) {
  const requests = [];
  const onReq = (r) => { if (new URL(r.url()).pathname === '/api/preview') requests.push(r.url()); };
  page.on('request', onReq);
  const n0 = await page.evaluate(() => window.wakey.stats.previews.length);
  const box = await page.locator('#alpha').boundingBox();
  const y = box.y + box.height / 2;
  const [min, max] = await page.evaluate(() => [Number(document.querySelector('#alpha').min), Number(document.querySelector('#alpha').max)]);
  // Chromium's thumb is 16 px wide, so the track is 16 px shorter than the box.
  const at = (v) => box.x + 8 + (box.width - 16) * ((v - min) / (max - min));
  const from = await page.evaluate(() => window.wakey.state.params.alpha);
  await page.mouse.move(at(from), y);
  await page.mouse.down();
  const t0 = Date.now();
  for (let i = 1; i <= steps; i++) {
    await page.mouse.move(at(from + ((to - from) * i) / steps), y);
    if (gapMs) await page.waitForTimeout(gapMs);
  }
  const dragMs = Date.now() - t0;
  await page.mouse.up();
  await idle(page);
  // The last preview's paint time is recorded a frame later.
  await page.waitForFunction((n) => window.wakey.stats.previews.slice(n).every((p) => p.painted !== null), n0);
  page.off('request', onReq);
  const previews = await page.evaluate((n) => window.wakey.stats.previews.slice(n), n0);
  return { previews, dragMs, requests, inputs: steps };
}

/**
 * The same drag as a steady stream of `input` events at `hz` for `ms` (a mouse reports at
 * 60 Hz or more), dispatched in the page, then `change`. The mouse drag above is paced by
 * the test driver's round trips, which on a loaded machine send fewer events than a hand.
 */
export async function streamAlpha(page, { to = 6, ms = 2000, hz = 60 } = {}) {
  const n0 = await page.evaluate(() => window.wakey.stats.previews.length);
  const { dragMs, inputs } = await page.evaluate(({ to, ms, hz }) => new Promise((done) => {
    const el = document.querySelector('#alpha');
    const from = Number(el.value), t0 = performance.now();
    let inputs = 0;
    const iv = setInterval(() => {
      const t = Math.min(1, (performance.now() - t0) / ms);
      el.value = String(from + (to - from) * t);
      el.dispatchEvent(new Event('input', { bubbles: true }));
      inputs++;
      if (t >= 1) {
        clearInterval(iv);
        el.dispatchEvent(new Event('change', { bubbles: true }));
        done({ dragMs: performance.now() - t0, inputs });
      }
    }, 1000 / hz);
  }), { to, ms, hz });
  await idle(page);
  await page.waitForFunction((n) => window.wakey.stats.previews.slice(n).every((p) => p.painted !== null), n0);
  const previews = await page.evaluate((n) => window.wakey.stats.previews.slice(n), n0);
  return { previews, dragMs, requests: [], inputs };
}

export const median = (xs) => { const s = xs.slice().sort((a, b) => a - b); return s.length ? s[Math.floor(s.length / 2)] : NaN; };

/** The figures of one drag: drafts per second while dragging, and input → painted times. */
export function figures({ previews, dragMs, inputs }) {
  const drafts = previews.filter((p) => p.draft);
  const full = previews.filter((p) => !p.draft);
  return {
    drafts: drafts.length,
    dragMs: Math.round(dragMs),
    inputsPerSecond: (1000 * inputs) / dragMs,
    updatesPerSecond: (1000 * drafts.length) / dragMs,
    inputToPaintMedianMs: median(drafts.map((p) => p.painted)),
    inputToPaintMaxMs: Math.max(...drafts.map((p) => p.painted)),
    draftComputeMedianMs: median(drafts.map((p) => p.wasm ?? p.server)),
    drawMedianMs: median(drafts.map((p) => p.draw)),
    fullComputeMs: full.at(-1)?.wasm ?? full.at(-1)?.server,
    fullInputToPaintMs: full.at(-1)?.painted,
    computed: [...new Set(previews.map((p) => p.computed))],
  };
}

if (resolve(process.argv[1] || '') === fileURLToPath(import.meta.url)) {
  const runs = Number(process.argv[2]) || 3;
  const s = await serve();
  const browser = await launch();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    await openRefine(page, s.url, s.gif);
    const info = await page.evaluate(() => ({
      frames: window.wakey.state.preview.frames.length, points: window.wakey.state.preview.outline.points,
      engine: window.wakey.engine(),
    }));
    if (!info.engine.ready) throw new Error(`the in-browser engine is not in use: ${JSON.stringify(info.engine)}`);
    const load0 = loadavg()[0];
    const summary = {};
    for (const [mode, drag] of [['mouse', dragAlpha], ['stream60Hz', streamAlpha]]) {
      const all = [];
      for (let r = 0; r < runs; r++) {
        // Back and forth, so each run starts where the last one ended.
        const f = figures(await drag(page, { to: r % 2 ? 2 : 6 }));
        all.push(f);
        console.log(JSON.stringify({ mode, ...f }));
      }
      summary[mode] = {
        updatesPerSecondMedian: median(all.map((f) => f.updatesPerSecond)),
        inputsPerSecondMedian: median(all.map((f) => f.inputsPerSecond)),
        inputToPaintMedianMs: median(all.map((f) => f.inputToPaintMedianMs)),
        draftComputeMedianMs: median(all.map((f) => f.draftComputeMedianMs)),
        drawMedianMs: median(all.map((f) => f.drawMedianMs)),
        fullComputeMedianMs: median(all.map((f) => f.fullComputeMs)),
      };
    }
    console.log(JSON.stringify({
      date: new Date().toISOString(), load: [load0, ...loadavg()].map((l) => Number(l.toFixed(2))), cores: cpus().length,
      text: TEXT, font: 'akronim', ...info, viewport: '1280x800', runs, ...summary,
    }));
  } finally {
    await browser.close();
    s.proc.kill();
  }
}
