// Playback with the control points shown, timed: a 60-word cloud in Inter (about 15k control
// points; Akronim has six times as many) over a 24-frame GIF at 25 frames a second, in headless Chromium at 1280×800, on
// the Refinement view (issue #20: with the points on, word-cloud playback dropped to 3–4
// fps). `node bench-points.mjs [seconds] [font]` (a bundled font, default inter) plays for that long (default 4) with the points
// on, then off, and prints one JSON line each and a summary with the date and the machine's
// load: the animation frames shown per second (the GIF asks for 25), the browser's
// animation callbacks per second (60 when nothing blocks it) and the median time of one
// redraw (window.wakey.stats.draws). Not a test: speed goals are benchmarks.
// Needs target/debug/wakey (or WAKEY_BIN).
import { mkdtempSync, writeFileSync } from 'node:fs';
import { cpus, loadavg, tmpdir } from 'node:os';
import { join } from 'node:path';
import { launch } from './chromium.mjs';
import { startServer } from './server.mjs';
import { makeGif } from './wasm-helpers.mjs';
import { idle, median } from './bench-preview.mjs';

/** 60 words, the k-th said 61 - k times: the cloud keeps all 60, at sizes by frequency. */
export function cloudText() {
  const words = ('morning coffee sunrise wake stretch yawn birds window light kettle toast honey '
    + 'garden breeze shower towel mirror smile jacket shoes street bicycle market bakery bread '
    + 'butter orange juice paper music radio dance window yellow purple silver golden river '
    + 'bridge station ticket travel journey forest mountain valley meadow flower blossom cherry '
    + 'pepper salad dinner candle blanket pillow dream starry moon quiet').split(' ');
  const uniq = [...new Set(words)].slice(0, 60);
  return uniq.flatMap((w, k) => Array(61 - k).fill(w)).join(' ');
}

/** Opens the app, generates a word cloud in a bundled font and goes to Refinement. */
export async function openCloud(page, url, gif, font = 'inter') {
  await page.goto(url);
  await page.setInputFiles('#gif-file', gif);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.includes('frames'));
  await page.click('#input-mode [data-mode="wordcloud"]');
  await page.fill('#cloud-words', cloudText());
  await page.waitForFunction((f) => [...document.querySelectorAll('#font option')].some((o) => o.value === `bundled:${f}`), font);
  await page.selectOption('#font', `bundled:${font}`);
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 120_000 });
  await idle(page);
  await page.click('#view-correct [data-goto="refine"]');
  await page.waitForSelector('#view-refine.active');
  await idle(page);
}

/** Plays for `ms` and counts animation frames shown, animation callbacks and redraw times. */
export async function play(page, ms) {
  return page.evaluate((ms) => new Promise((done) => {
    const w = window.wakey;
    w.stats.draws = [];
    let callbacks = 0, shown = 0, last = w.state.frame;
    const t0 = performance.now();
    const count = () => {
      callbacks++;
      if (w.state.frame !== last) { shown++; last = w.state.frame; }
      if (performance.now() - t0 < ms) requestAnimationFrame(count);
      else {
        document.querySelector('#view-refine .play-btn').click();
        const s = (performance.now() - t0) / 1000;
        const d = w.stats.draws.slice().sort((a, b) => a - b);
        done({ framesPerSecond: shown / s, callbacksPerSecond: callbacks / s, drawMedianMs: d[Math.floor(d.length / 2)], draws: d.length });
      }
    };
    document.querySelector('#view-refine .play-btn').click();
    requestAnimationFrame(count);
  }), ms);
}

if (process.argv[1]?.endsWith('bench-points.mjs')) {
  const ms = 1000 * (Number(process.argv[2]) || 4);
  const font = process.argv[3] || 'inter';
  const tmp = mkdtempSync(join(tmpdir(), 'wakey-points-'));
  const gif = join(tmp, 'gif24.gif');
  writeFileSync(gif, makeGif({ frames: 24, size: 256, delayCs: 4 }));
  const s = await startServer(join(tmp, 'data'));
  const browser = await launch();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    await openCloud(page, s.url, gif, font);
    const info = await page.evaluate(() => ({ frames: window.wakey.state.preview.frames.length, points: window.wakey.state.preview.outline.points }));
    const load0 = loadavg()[0];
    await page.check('#show-points');
    const on = await play(page, ms);
    console.log(JSON.stringify({ points: 'on', ...on }));
    await page.uncheck('#show-points');
    const off = await play(page, ms);
    console.log(JSON.stringify({ points: 'off', ...off }));
    console.log(JSON.stringify({
      date: new Date().toISOString(), load: [load0, ...loadavg()].map((l) => Number(l.toFixed(2))), cores: cpus().length,
      font, ...info, gifFps: 25, viewport: '1280x800', seconds: ms / 1000,
      pointsOn: on, pointsOff: off,
    }));
  } finally {
    await browser.close();
    s.proc.kill();
  }
}

export { median };
