// The Refinement canvas's control points in Chromium at 1280×800, on "Hello robot" in
// Akronim (about 2,400 points, most of them Bézier handles): level of detail (on-curve
// points first; off-curve points near the pointer or when zoomed in), so that the markers
// cover little of the glyphs; wheel and button zoom about the pointer; pan by dragging the
// background or with Space+drag; grabbing and dragging a point while zoomed; Space alone
// still plays. WAKEY_SCREENSHOTS=dir saves the canvas at fit and zoomed in.
// Needs target/debug/wakey (cargo build).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { openApp, idle as waitIdle } from './server.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let app, server, url, browser, page, tmp;
const pageErrors = [];

const idle = () => waitIdle(page);
const drawn = () => page.evaluate(() => window.wakey.pointsDrawn());
const at = (j) => page.evaluate((j) => window.wakey.controlPointAt(j), j);
/** Points (of `kind`: 'on', 'off' or 'all') whose position is on the canvas but farther
 * than `gap` CSS px from every drawn point: where the outline has no marker. */
const bare = (kind, gap) => page.evaluate(({ kind, gap }) => {
  const w = window.wakey, off = w.state.off;
  const c = document.querySelector('#out-canvas').getBoundingClientRect();
  const shown = w.pointsDrawn().shown.map((k) => w.controlPointAt(k));
  let n = 0;
  for (let j = 0; j < off.length; j++) {
    if ((kind === 'on' && off[j]) || (kind === 'off' && !off[j])) continue;
    const q = w.controlPointAt(j);
    if (q.x < c.left + 2 || q.x > c.right - 2 || q.y < c.top + 2 || q.y > c.bottom - 2) continue;
    if (!shown.some((s) => Math.hypot(s.x - q.x, s.y - q.y) <= gap)) n++;
  }
  return n;
}, { kind, gap });
/** The share of the points on the canvas that are drawn. */
const shareShown = () => page.evaluate(() => {
  const w = window.wakey, c = document.querySelector('#out-canvas').getBoundingClientRect();
  let inView = 0;
  for (let j = 0; j < w.state.off.length; j++) {
    const q = w.controlPointAt(j);
    if (q.x >= c.left && q.x <= c.right && q.y >= c.top && q.y <= c.bottom) inView++;
  }
  return w.pointsDrawn().shown.length / inView;
});
const nextFrame = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
async function shot(name) {
  if (!SHOTS) return;
  mkdirSync(SHOTS, { recursive: true });
  await page.locator('#out-canvas').screenshot({ path: join(SHOTS, `webapp-points-${name}.png`) });
}

/** Pixels of the canvas that are not the white background, and those that differ from `base`. */
async function inkStats(base = null) {
  return page.evaluate((base) => {
    const c = document.querySelector('#out-canvas');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let ink = 0, changed = 0;
    const px = new Uint8Array(c.width * c.height);
    for (let i = 0; i < px.length; i++) {
      const r = d[4 * i], g = d[4 * i + 1], b = d[4 * i + 2];
      px[i] = r < 200 || g < 200 || b < 200 ? 1 : 0;
      ink += px[i];
      if (base && base[i] && (Math.abs(r - 29) + Math.abs(g - 29) + Math.abs(b - 31) > 60)) changed++;
    }
    return { ink, changed, px: base ? null : Array.from(px) };
  }, base);
}

before(async () => {
  app = await openApp('points', { errors: pageErrors });
  ({ url, page, tmp, server, browser } = app);
  await page.fill('#text', 'Hello\nrobot');
  await page.waitForFunction(() => [...document.querySelectorAll('#font option')].some((o) => o.value === 'bundled:akronim'));
  await page.selectOption('#font', 'bundled:akronim');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 90_000 });
  await idle();
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
  await idle();
});

after(() => app?.close());

test('at fit, only on-curve points are drawn, and they cover little of the glyphs', { timeout: 60_000 }, async () => {
  await page.mouse.move(5, 400); // off the canvas
  await nextFrame();
  const counts = await page.evaluate(() => {
    const off = window.wakey.state.off;
    return { total: off.length, off: off.reduce((a, b) => a + b, 0) };
  });
  assert.ok(counts.total > 2000, `Akronim's "Hello robot" has many points (${counts.total})`);
  const d = await drawn();
  assert.equal(d.zoom, 1);
  assert.equal(d.off, 0, 'no Bézier handle is drawn away from the pointer at fit');
  assert.ok(d.on > 100 && d.on < counts.total - counts.off, `on-curve points are spaced out (${d.on} of ${counts.total - counts.off})`);
  assert.equal(await bare('on', 12.5), 0, 'every on-curve point is within 12 px of a drawn one');
  await shot('fit');
  // How much of the text's ink the markers cover: points off, then on. Akronim's strokes
  // are hairlines, so even small markers cover much: every point drawn (before level of
  // detail) covered 73 %, this 35 % (2026-12-22).
  await page.uncheck('#show-points');
  const plain = await inkStats();
  await page.check('#show-points');
  await nextFrame();
  const marked = await inkStats(plain.px);
  const covered = marked.changed / plain.ink;
  console.log(`markers cover ${(100 * covered).toFixed(1)} % of the glyphs' ink (${d.on} of ${counts.total} points drawn, radius ${d.radius.toFixed(1)} px)`);
  assert.ok(covered < 0.45, `the markers cover ${(100 * covered).toFixed(1)} % of the glyphs' ink`);
});

test('the pointer reveals the off-curve points near it, and only those', { timeout: 60_000 }, async () => {
  const j = await page.evaluate(() => window.wakey.state.off.findIndex((o, j) => o && j > 40));
  const p = await at(j);
  await page.mouse.move(p.x, p.y);
  await nextFrame();
  const d = await drawn();
  const offTotal = await page.evaluate(() => window.wakey.state.off.reduce((a, b) => a + b, 0));
  assert.ok(d.off > 0, 'handles near the pointer are drawn');
  assert.ok(d.off < offTotal / 4, `only nearby handles are drawn (${d.off} of ${offTotal})`);
  const far = await page.evaluate(({ shown, p }) => shown.filter((j) => window.wakey.state.off[j]).map((j) => {
    const q = window.wakey.controlPointAt(j);
    return Math.hypot(q.x - p.x, q.y - p.y);
  }).filter((dist) => dist > 57), { shown: d.shown, p });
  assert.deepEqual(far, [], 'no handle far from the pointer is drawn');
  assert.ok(d.shown.includes(j), 'the handle under the pointer is drawn');
});

test('the wheel zooms about the pointer, and from 200 % handles show and points spread out', { timeout: 60_000 }, async () => {
  await page.mouse.move(5, 400);
  await nextFrame();
  const atFit = await shareShown();
  const j = await page.evaluate(() => window.wakey.state.off.findIndex((o, j) => !o && j > 200));
  const p = await at(j);
  // The pointer sits on whole CSS pixels (Chromium reports the wheel's position so), so it
  // goes to the pixel nearest the point, and the point must end where zooming about that
  // pixel takes it: the pixel stays put, everything else moves away from it `zoom` times.
  const m = { x: Math.round(p.x), y: Math.round(p.y) };
  await page.mouse.move(m.x, m.y);
  for (let i = 0; i < 4; i++) { await page.mouse.wheel(0, -100); await nextFrame(); }
  const d = await drawn();
  assert.ok(d.zoom >= 2 && d.zoom < 4, `four wheel notches zoom in about 2.4× (${d.zoom})`);
  const q = await at(j);
  const want = { x: m.x + d.zoom * (p.x - m.x), y: m.y + d.zoom * (p.y - m.y) };
  assert.ok(Math.hypot(q.x - want.x, q.y - want.y) < 0.25, `zoomed about the pointer (${p.x},${p.y} → ${q.x},${q.y}, expected ${want.x},${want.y})`);
  assert.ok(Math.hypot(q.x - p.x, q.y - p.y) < 1.5, `the point under the pointer stays there (${p.x},${p.y} → ${q.x},${q.y})`);
  assert.equal(await page.textContent('#zoom-label'), `${Math.round(d.zoom * 100)}%`);
  assert.ok(d.off > 0, 'handles are drawn away from the pointer too');
  await page.mouse.move(5, 400);
  await nextFrame();
  const away = await drawn();
  assert.ok(away.off > 0, 'zoomed in, handles are drawn without the pointer near');
  const zoomed = await shareShown();
  assert.ok(zoomed > 1.5 * atFit, `zoomed in, a larger share of the points in view shows (${(100 * zoomed).toFixed(0)} % against ${(100 * atFit).toFixed(0)} % at fit)`);
  assert.equal(await bare('all', 12.5), 0, 'every point in view is within 12 px of a drawn one');
  await page.mouse.move(p.x, p.y);
  await nextFrame();
  await shot('zoomed');
});

test('zoomed in, a point is grabbed near it and follows the pointer; Ctrl+Z undoes it', { timeout: 60_000 }, async () => {
  const box = await page.locator('#out-canvas').boundingBox();
  const j = await page.evaluate(({ box }) => {
    const w = window.wakey;
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    let best = -1, bd = Infinity;
    for (const k of w.pointsDrawn().shown) {
      const q = w.controlPointAt(k);
      const d = Math.hypot(q.x - cx, q.y - cy);
      if (d < bd) { bd = d; best = k; }
    }
    return best;
  }, { box });
  const p = await at(j);
  // 5 px beside it: within the zoomed grab radius (more than the 4 px minimum).
  await page.mouse.move(p.x + 5, p.y);
  await page.mouse.down();
  await page.mouse.move(p.x + 25, p.y + 12, { steps: 4 });
  await page.mouse.up();
  const q = await at(j);
  assert.ok(Math.abs(q.x - (p.x + 20)) < 1.5 && Math.abs(q.y - (p.y + 12)) < 1.5, `the point moved with the pointer (${p.x},${p.y} → ${q.x},${q.y})`);
  assert.ok(await page.evaluate(() => window.wakey.state.offsets.some(Boolean)), 'an edit was recorded');
  await page.keyboard.press('Control+z');
  const r = await at(j);
  assert.ok(Math.hypot(r.x - p.x, r.y - p.y) < 0.5, 'undo put it back');
});

test('dragging the background pans, Space+drag pans over a point without moving it, +/−/Fit', { timeout: 60_000 }, async () => {
  const box = await page.locator('#out-canvas').boundingBox();
  const j = (await drawn()).shown[0];
  // A corner of the canvas with no point near it.
  const empty = await page.evaluate(({ box }) => {
    const w = window.wakey;
    const pts = w.pointsDrawn().shown.map((k) => w.controlPointAt(k));
    for (const [x, y] of [[box.x + 6, box.y + 6], [box.x + box.width - 6, box.y + 6], [box.x + 6, box.y + box.height - 6], [box.x + box.width - 6, box.y + box.height - 6]]) {
      if (pts.every((q) => Math.hypot(q.x - x, q.y - y) > 30)) return { x, y };
    }
    return null;
  }, { box });
  assert.ok(empty, 'a corner of the zoomed canvas is empty');
  const p = await at(j);
  await page.mouse.move(empty.x, empty.y);
  await page.mouse.down();
  await page.mouse.move(empty.x + (empty.x < box.x + box.width / 2 ? 40 : -40), empty.y + (empty.y < box.y + box.height / 2 ? 30 : -30), { steps: 5 });
  await page.mouse.up();
  await nextFrame();
  const q = await at(j);
  const dx = empty.x < box.x + box.width / 2 ? 40 : -40, dy = empty.y < box.y + box.height / 2 ? 30 : -30;
  assert.ok(Math.abs(q.x - p.x - dx) < 1.5 && Math.abs(q.y - p.y - dy) < 1.5, `the view panned with the drag (${p.x},${p.y} → ${q.x},${q.y})`);
  assert.ok(!(await page.evaluate(() => window.wakey.state.offsets.some(Boolean))), 'panning edits nothing');

  // Space+drag starting on a point pans too, and Space let go after a pan does not play.
  const k = (await drawn()).shown.find(Boolean);
  const a = await at(k);
  await page.mouse.move(a.x, a.y);
  await page.keyboard.down(' ');
  await page.mouse.down();
  await page.mouse.move(a.x - 30, a.y - 20, { steps: 5 });
  await page.mouse.up();
  await page.keyboard.up(' ');
  await nextFrame();
  const b = await at(k);
  assert.ok(Math.abs(b.x - a.x + 30) < 1.5 && Math.abs(b.y - a.y + 20) < 1.5, `Space+drag panned (${a.x},${a.y} → ${b.x},${b.y})`);
  assert.ok(!(await page.evaluate(() => window.wakey.state.offsets.some(Boolean))), 'Space+drag moved no point');
  assert.equal(await page.evaluate(() => window.wakey.state.playing), false, 'Space held to pan does not play');

  const z0 = (await drawn()).zoom;
  await page.click('#zoom-in');
  assert.ok(Math.abs((await drawn()).zoom - z0 * 1.5) < 1e-9, '+ zooms in 1.5×');
  await page.click('#zoom-out');
  await page.click('#zoom-out');
  assert.ok(Math.abs((await drawn()).zoom - z0 / 1.5) < 1e-9, '− zooms out 1.5×');
  await page.click('#zoom-fit');
  assert.equal((await drawn()).zoom, 1, 'Fit goes back to 100 %');
  assert.equal(await page.textContent('#zoom-label'), '100%');

  // Space alone (pointer anywhere) still plays and pauses.
  await page.mouse.move(5, 400);
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.wakey.state.playing), true, 'Space plays');
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.wakey.state.playing), false, 'Space pauses');
  assert.deepEqual(pageErrors, []);
});
