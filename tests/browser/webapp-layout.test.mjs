// The authoring app's layout at 1280×800 in Chromium: no main action of any view lies below
// the fold (bounding boxes inside the window, the page does not scroll, and the element is
// what a click at its centre hits), and a two-line text stays whole on every frame of the
// playing preview (no ink on the canvas's edge, the canvas inside the window).
// Needs target/debug/wakey (cargo build). WAKEY_SCREENSHOTS=dir saves the views there.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { openApp, idle as waitIdle } from './server.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
const W = 1280, H = 800;
let app, server, url, browser, page, tmp;
const pageErrors = [];

async function shot(name) {
  if (!SHOTS) return;
  mkdirSync(SHOTS, { recursive: true });
  await page.screenshot({ path: join(SHOTS, `layout-${name}.png`) });
}

const idle = () => waitIdle(page);

/** Asserts that each selector's element is visible, inside the 1280×800 window, and is what
 * a click at its centre reaches; and that the page itself does not scroll. */
async function assertInView(view, selectors) {
  const found = await page.evaluate((sels) => sels.map((s) => {
    const el = document.querySelector(s);
    if (!el) return { s, missing: true };
    const r = el.getBoundingClientRect();
    const hit = document.elementFromPoint(r.left + r.width / 2, r.top + r.height / 2);
    return { s, box: [r.left, r.top, r.right, r.bottom].map(Math.round), shown: r.width > 0 && r.height > 0, hit: !!hit && (hit === el || el.contains(hit) || hit.contains(el) && hit.tagName === 'LABEL') };
  }), selectors);
  for (const f of found) {
    assert.ok(!f.missing, `${view}: ${f.s} is missing`);
    assert.ok(f.shown, `${view}: ${f.s} is not shown`);
    const [l, t, r, b] = f.box;
    assert.ok(l >= 0 && t >= 0 && r <= W && b <= H, `${view}: ${f.s} at ${f.box} lies outside the ${W}×${H} window`);
    assert.ok(f.hit, `${view}: ${f.s} is covered by another element`);
  }
  const scroll = await page.evaluate(() => [document.scrollingElement.scrollHeight, innerHeight, scrollY]);
  assert.ok(scroll[0] <= scroll[1], `${view}: the page scrolls (${scroll[0]} px tall in a ${scroll[1]} px window)`);
}

before(async () => {
  app = await openApp('layout', { errors: pageErrors, viewport: { width: W, height: H } });
  ({ url, page, tmp, server, browser } = app);
});

after(() => app?.close());

test('Input: Generate is in sight, also with the tracking options open', async () => {
  await page.fill('#text', 'Hello\nrobot');
  await page.click('details:has(#kprim) > summary');
  await assertInView('Input', ['#generate', '#text', '#gif-btn, #gif-preview']);
  await shot('input');
});

test('Correction: the frame slider, Undo, the trajectory buttons and Refine → are in sight', async () => {
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  await page.waitForFunction(() => window.wakey.state.images.every((i) => i.complete));
  await assertInView('Correction', ['#view-correct .frame-slider', '#view-correct .play-btn', '#view-correct .undo-btn',
    '#view-correct .redo-btn', '#next-suspicious', '#track-buttons .chip:last-child', '#show-all-tracks',
    '#view-correct [data-goto=refine]', '#view-correct [data-goto=input]', '#kp-canvas', '#out-canvas-c']);
  await shot('correction');
});

test('Refinement: the frame slider, Undo, α and Download are in sight', async () => {
  await page.click('#view-correct [data-goto=refine]');
  await page.waitForSelector('#view-refine.active');
  await assertInView('Refinement', ['#view-refine .frame-slider', '#view-refine .play-btn', '#view-refine .undo-btn',
    '#view-refine .redo-btn', '#alpha', '#e', '#format', '#download', '#view-refine [data-goto=correct]', '#out-canvas']);
  await shot('refinement');
});

test('a two-line text is whole on every frame of the preview, in both views', async () => {
  const n = await page.evaluate(() => window.wakey.state.preview.frames.length);
  assert.ok(n > 4, `${n} frames`);
  // The text has two lines: the outline's points span two line heights.
  for (const [view, canvas] of [['refine', '#out-canvas'], ['correct', '#out-canvas-c']]) {
    await page.click(`#tab-${view}`);
    await page.waitForSelector(`#view-${view}.active`);
    let inkFrames = 0;
    for (let f = 0; f < n; f++) {
      // As a user scrubs: the frame slider's input event draws frame f.
      const got = await page.evaluate(({ f, canvas }) => {
        const s = document.querySelector(`#view-${window.wakey.state.view} .frame-slider`);
        s.value = String(f);
        s.dispatchEvent(new Event('input'));
        const c = document.querySelector(canvas);
        const { width: w, height: h } = c;
        const d = c.getContext('2d').getImageData(0, 0, w, h).data;
        const dark = (x, y) => { const i = 4 * (y * w + x); return d[i] + d[i + 1] + d[i + 2] < 300 && d[i + 3] > 128; };
        let edge = 0, ink = 0;
        const ring = 3;
        for (let y = 0; y < h; y++) {
          for (let x = 0; x < w; x++) {
            if (!dark(x, y)) continue;
            ink++;
            if (x < ring || y < ring || x >= w - ring || y >= h - ring) edge++;
          }
        }
        // The lowest and highest ink rows, as a share of the height.
        let top = h, bottom = -1;
        for (let y = 0; y < h; y++) for (let x = 0; x < w; x += 2) if (dark(x, y)) { top = Math.min(top, y); bottom = Math.max(bottom, y); }
        const r = c.getBoundingClientRect();
        return { max: s.max, val: s.value, view: window.wakey.state.view, edge, ink, top: top / h, bottom: bottom / h, box: [r.top, r.bottom, r.left, r.right].map(Math.round), frame: window.wakey.state.frame };
      }, { f, canvas });
      assert.equal(got.frame, f, JSON.stringify(got));
      assert.equal(got.edge, 0, `${view}, frame ${f}: ${got.edge} ink pixels on the canvas edge (cut off)`);
      assert.ok(got.box[0] >= 0 && got.box[1] <= H && got.box[2] >= 0 && got.box[3] <= W, `${view}, frame ${f}: canvas at ${got.box} leaves the window`);
      if (got.ink > 0) inkFrames++;
      // Both lines are drawn: ink spans well over half the canvas height.
      assert.ok(got.bottom - got.top > 0.45, `${view}, frame ${f}: ink spans ${(got.bottom - got.top).toFixed(2)} of the height`);
    }
    assert.equal(inkFrames, n);
  }
  // And while it plays.
  await page.click('#view-correct .play-btn');
  await page.waitForTimeout(400);
  assert.ok(await page.evaluate(() => window.wakey.state.playing));
  await shot('correction-playing');
  await page.click('#view-correct .play-btn');
  assert.deepEqual(pageErrors, []);
});

test('the views still fit after the window shrinks to 1280×720 and grows back', async () => {
  await page.setViewportSize({ width: W, height: 720 });
  await page.waitForTimeout(200);
  const scroll = await page.evaluate(() => [document.scrollingElement.scrollHeight, innerHeight]);
  assert.ok(scroll[0] <= scroll[1], `the page scrolls at 1280×720 (${scroll})`);
  const b = await page.evaluate(() => document.querySelector('#view-correct [data-goto=refine]').getBoundingClientRect().bottom);
  assert.ok(b <= 720, `Refine → at ${b}`);
  await page.setViewportSize({ width: W, height: H });
});
