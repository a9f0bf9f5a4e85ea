// End-to-end tests of the web app's word cloud and SVG modes in headless Chromium.
// Needs `cargo build -p wakey-cli` first (uses ../../target/debug/wakey).
// WAKEY_SCREENSHOTS=dir saves screenshots of the new modes there.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';
import omggif from 'omggif';
import { openApp, idle as waitIdle } from './server.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let app, server, url, browser, page, tmp, gifPath, svgPath;
const pageErrors = [];

// A red square (filled), an open zig-zag with only a blue stroke, a gradient circle (flattened, with a warning).
const SVG = `<svg xmlns="http://www.w3.org/2000/svg" width="120" height="80" viewBox="0 0 120 80">
  <rect x="10" y="10" width="50" height="50" fill="#e63946"/>
  <path d="M70 70 L85 20 L100 70 L112 20" fill="none" stroke="#1d3557" stroke-width="6"/>
  <linearGradient id="g"><stop offset="0" stop-color="#ffb703"/><stop offset="1" stop-color="#fb8500"/></linearGradient>
  <circle cx="35" cy="70" r="8" fill="url(#g)"/>
</svg>`;

async function shot(name) {
  if (!SHOTS) return;
  mkdirSync(SHOTS, { recursive: true });
  await page.screenshot({ path: join(SHOTS, `${name}.png`) });
}

/** The frame count of a GIF file, read by omggif. */
const gifFrames = (buf) => new omggif.GifReader(new Uint8Array(buf)).numFrames();

const idle = () => waitIdle(page);

/** How many canvas pixels are close to each of the given colours. */
function countColors(canvasSel, colors) {
  return page.evaluate(([sel, colors]) => {
    const c = document.querySelector(sel);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const rgb = colors.map((h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16)));
    const n = rgb.map(() => 0);
    for (let i = 0; i < d.length; i += 4) {
      rgb.forEach((q, k) => { if (Math.abs(d[i] - q[0]) + Math.abs(d[i + 1] - q[1]) + Math.abs(d[i + 2] - q[2]) < 24) n[k]++; });
    }
    return n;
  }, [canvasSel, colors]);
}

before(async () => {
  app = await openApp('shapes', { errors: pageErrors, pageOptions: { acceptDownloads: true } });
  ({ url, page, tmp, server, browser } = app);
  gifPath = app.gif;
  svgPath = join(tmp, 'shape.svg');
  writeFileSync(svgPath, SVG);
});

after(() => app?.close());

test('a word cloud: generate, see its colours, download the GIF, reopen', async () => {
  await page.click('#input-mode [data-mode="wordcloud"]');
  assert.ok(await page.isVisible('#cloud-words'));
  assert.ok(!(await page.isVisible('#text')), 'the text field belongs to the text mode');
  await page.fill('#cloud-words', 'coffee,9\nmorning,6\nsunrise,4\nwake,3\nstretch,2\nyawn,2\nbirds,1');
  await page.check('#cloud-csv');
  await page.selectOption('#cloud-palette', 'sunset');
  await page.selectOption('#cloud-aspect', '1:1');
  await shot('wordcloud-input');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  const p = await page.evaluate(() => {
    const pr = window.wakey.state.preview;
    return { parts: pr.outline.parts.length, fills: new Set(pr.outline.parts.map((p) => p.fill)).size, frames: pr.frames.length, project: window.wakey.state.projectId };
  });
  assert.equal(p.parts, 'coffeemorningsunrisewakestretchyawnbirds'.length, 'one part per letter of the seven words');
  assert.ok(p.fills >= 3, `the words take several palette colours (${p.fills})`);
  assert.ok(p.project, 'generating saved a project');
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
  await page.uncheck('#show-points');
  // The canvas shows the palette, not the single text colour.
  const fillColors = await page.evaluate(() => [...new Set(window.wakey.state.preview.outline.parts.map((p) => p.fill))]);
  const hex = fillColors.map((f) => '#' + f.match(/\d+/g).slice(0, 3).map((v) => Number(v).toString(16).padStart(2, '0')).join(''));
  const counts = await countColors('#out-canvas', hex);
  assert.ok(counts.filter((n) => n > 50).length >= 3, `several palette colours are drawn: ${hex} ${counts}`);
  await shot('wordcloud-refine');

  await page.selectOption('#format', 'gif');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  const path = join(tmp, 'cloud.gif');
  await dl.saveAs(path);
  assert.equal(gifFrames(readFileSync(path)), p.frames);

  // Reopening the project brings the word cloud mode back.
  await page.goto(`${url}#project=${p.project}`);
  await page.reload();
  await page.waitForSelector('#view-correct.active');
  await idle();
  const again = await page.evaluate(() => ({ mode: window.wakey.state.mode, parts: window.wakey.state.preview.outline.parts.length, words: document.querySelector('#cloud-words').value }));
  assert.equal(again.mode, 'wordcloud');
  assert.equal(again.parts, p.parts);
  assert.match(again.words, /coffee,9/);
  assert.deepEqual(pageErrors, []);
});

test('an SVG: upload, see warnings, fills and strokes in the preview', async () => {
  await page.click('#tab-input');
  await page.click('#input-mode [data-mode="svg"]');
  await page.setInputFiles('#svg-file', svgPath);
  await page.waitForFunction(() => window.wakey.state.svg && document.querySelector('#svg-info').textContent.includes('×'));
  assert.match(await page.textContent('#svg-info'), /3 paths/);
  assert.match(await page.textContent('#svg-warnings'), /gradient/i, 'the flattened gradient is reported');
  await shot('svg-input');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  await page.click('#tab-refine');
  await page.uncheck('#show-points');
  const [red, blue, textColor] = await countColors('#out-canvas', ['#e63946', '#1d3557', '#1d1d1f']);
  assert.ok(red > 500, `the square keeps its red fill (${red} px)`);
  assert.ok(blue > 100, `the zig-zag keeps its blue stroke (${blue} px)`);
  assert.ok(textColor < 50, `nothing is painted in the default text colour (${textColor} px)`);
  await shot('svg-refine');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  const path = join(tmp, 'shape.gif');
  await dl.saveAs(path);
  assert.ok(gifFrames(readFileSync(path)) > 1);
  assert.deepEqual(pageErrors, []);
});

test('bad shapes show readable errors', async () => {
  await page.click('#tab-input');
  await page.click('#input-mode [data-mode="wordcloud"]');
  await page.fill('#cloud-words', 'the and of');
  await page.uncheck('#cloud-csv');
  await page.click('#generate');
  await page.waitForSelector('#toast:not(.hidden)');
  assert.match(await page.textContent('#toast'), /no words/);
  await page.click('#input-mode [data-mode="svg"]');
  const txt = join(tmp, 'notes.svg');
  writeFileSync(txt, '<svg xmlns="http://www.w3.org/2000/svg"><text>hi</text></svg>');
  // Every message the toast shows from here on, so that one shown and replaced between two
  // polls is still seen, and a failure says what the toast showed instead.
  await page.evaluate(() => {
    window.__toasts = [];
    const t = document.querySelector('#toast');
    new MutationObserver(() => { if (!t.classList.contains('hidden')) window.__toasts.push(t.textContent); })
      .observe(t, { childList: true, characterData: true, subtree: true, attributes: true });
  });
  const answered = page.waitForResponse((r) => r.url().includes('/api/uploads') && r.request().method() === 'POST', { timeout: 60_000 });
  await page.setInputFiles('#svg-file', txt);
  assert.equal((await answered).status(), 422, 'the SVG is refused');
  try {
    await page.waitForFunction(() => window.__toasts.some((t) => /path|shape|nothing/i.test(t)), null, { timeout: 30_000 });
  } catch (e) {
    throw new Error(`the upload's error never showed; the toast showed ${JSON.stringify(await page.evaluate(() => window.__toasts))}, now "${await page.textContent('#toast')}"`);
  }
});
