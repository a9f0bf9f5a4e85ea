// An SVG's stroke is not cut off at the canvas edge (issue #20), in Chromium at 1280×800: a
// zigzag stroked with sharp miter joins (each miter reaches 2.85 half-widths past the path,
// where the canvases used to add one) is drawn whole on every frame in the Correction and
// Refinement canvases, and in the GIF and SVG downloads (whose canvas is the exporters').
// WAKEY_SCREENSHOTS=dir saves the Refinement canvas. Needs target/debug/wakey (cargo build).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import omggif from 'omggif';
import { openApp, idle as waitIdle } from './server.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let app, server, url, browser, page, tmp;
const pageErrors = [];
const idle = () => waitIdle(page);
const ZIGZAG = '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 100">'
  + '<polyline points="10,90 40,10 70,90 100,10 130,90" fill="none" stroke="#cc0000" stroke-width="12"/></svg>';
const isRed = (r, g, b) => r > 150 && g < 110 && b < 110;

/** Red pixels on the outermost two rows and columns of a canvas, over every frame. */
async function edgeInk(sel) {
  const n = await page.evaluate(() => window.wakey.state.preview.frames.length);
  let total = 0;
  for (let f = 0; f < n; f++) {
    total += await page.evaluate(({ sel, f }) => {
      // The view's frame slider draws that frame.
      const slider = document.querySelector(`${sel === '#out-canvas' ? '#view-refine' : '#view-correct'} .frame-slider`);
      slider.value = f;
      slider.dispatchEvent(new Event('input'));
      const c = document.querySelector(sel);
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let k = 0;
      for (let y = 0; y < c.height; y++) {
        for (let x = 0; x < c.width; x++) {
          if (x > 1 && y > 1 && x < c.width - 2 && y < c.height - 2) continue;
          const i = 4 * (y * c.width + x);
          if (d[i] > 150 && d[i + 1] < 110 && d[i + 2] < 110) k++;
        }
      }
      return k;
    }, { sel, f });
  }
  return { total, frames: n };
}

before(async () => {
  app = await openApp('stroke', { errors: pageErrors });
  ({ url, page, tmp, server, browser } = app);
  writeFileSync(join(tmp, 'zigzag.svg'), ZIGZAG);
  await page.click('#input-mode [data-mode="svg"]');
  await page.setInputFiles('#svg-file', join(tmp, 'zigzag.svg'));
  await page.waitForFunction(() => /path/.test(document.querySelector('#svg-info').textContent));
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 90_000 });
  await idle();
});

after(() => app?.close());

test('the app\'s canvases draw the whole stroke on every frame', { timeout: 120_000 }, async () => {
  const stroke = await page.evaluate(() => window.wakey.state.preview.outline.parts[0].stroke);
  assert.equal(stroke.join, 'miter');
  const c = await edgeInk('#out-canvas-c');
  assert.equal(c.total, 0, `Correction: the stroke touches the canvas edge (${c.total} px over ${c.frames} frames)`);
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
  await page.uncheck('#show-points');
  const r = await edgeInk('#out-canvas');
  assert.equal(r.total, 0, `Refinement: the stroke touches the canvas edge (${r.total} px)`);
  // And it is drawn at all: the red is there.
  const red = await page.evaluate(() => {
    const c = document.querySelector('#out-canvas');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let k = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 150 && d[i + 1] < 110 && d[i + 2] < 110) k++;
    return k;
  });
  assert.ok(red > 1000, `the stroke is drawn (${red} px)`);
  if (SHOTS) { mkdirSync(SHOTS, { recursive: true }); await page.locator('#out-canvas').screenshot({ path: join(SHOTS, 'webapp-stroke.png') }); }
});

test('the GIF and SVG downloads hold the whole stroke on every frame', { timeout: 120_000 }, async () => {
  await page.selectOption('#format', 'gif');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  const bytes = readFileSync(await dl.path());
  const g = new omggif.GifReader(new Uint8Array(bytes));
  const rgba = new Uint8Array(g.width * g.height * 4);
  let edge = 0, ink = 0;
  for (let f = 0; f < g.numFrames(); f++) {
    g.decodeAndBlitFrameRGBA(f, rgba);
    for (let y = 0; y < g.height; y++) {
      for (let x = 0; x < g.width; x++) {
        const i = 4 * (y * g.width + x);
        if (!isRed(rgba[i], rgba[i + 1], rgba[i + 2])) continue;
        ink++;
        if (x === 0 || y === 0 || x === g.width - 1 || y === g.height - 1) edge++;
      }
    }
  }
  assert.ok(ink > 1000, `the GIF has the stroke (${ink} px)`);
  assert.equal(edge, 0, `the GIF's stroke touches its edge (${edge} px over ${g.numFrames()} frames)`);

  await page.selectOption('#format', 'svg');
  const [sdl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  const svg = readFileSync(await sdl.path(), 'utf8');
  const m = /viewBox="0 0 (\d+) (\d+)"/.exec(svg);
  assert.ok(m, 'the SVG has a viewBox');
  assert.deepEqual([Number(m[1]), Number(m[2])], [g.width, g.height], 'the SVG shows the same canvas as the GIF');
  assert.match(svg, /stroke-width="[\d.]+"/);
  assert.deepEqual(pageErrors, []);
});
