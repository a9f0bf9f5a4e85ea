// End-to-end tests of the authoring web app (`wakey serve`) in headless Chromium.
// Needs `cargo build -p wakey-cli` first (uses ../../target/debug/wakey).
// WAKEY_SCREENSHOTS=dir saves a screenshot of each view there.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { readFileSync, mkdirSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import omggif from 'omggif';
import { openApp, idle as waitIdle } from './server.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const SHOTS = process.env.WAKEY_SCREENSHOTS;
let app, server, url, browser, page, tmp, gifPath;
const pageErrors = [];

async function shot(name) {
  if (!SHOTS) return;
  mkdirSync(SHOTS, { recursive: true });
  await page.screenshot({ path: join(SHOTS, `${name}.png`) });
}

/** The frame count of a GIF file, read by omggif. */
const gifFrames = (buf) => new omggif.GifReader(new Uint8Array(buf)).numFrames();

async function drag(from, dx, dy) {
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  for (let s = 1; s <= 6; s++) await page.mouse.move(from.x + (dx * s) / 6, from.y + (dy * s) / 6);
  await page.mouse.up();
}

const idle = () => waitIdle(page);

before(async () => {
  app = await openApp('webapp', { errors: pageErrors, pageOptions: { acceptDownloads: true }, upload: false });
  ({ url, page, tmp, server, browser } = app);
  gifPath = app.gif;
  assert.match(url, /^http:\/\/127\.0\.0\.1:\d+\/$/);
});

after(() => app?.close());

test('upload a GIF, type text and generate', async () => {
  await page.setInputFiles('#gif-file', gifPath);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.includes('frames'));
  // The history refreshes after the upload answers; wait for it rather than race it.
  await page.waitForFunction(() => document.querySelectorAll('#recent button').length >= 1, null, { timeout: 10_000 });
  assert.equal(await page.locator('#recent button').count(), 1, 'the upload is in the history');
  await page.fill('#text', 'Wakey');
  await shot('input');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  const s = await page.evaluate(() => ({
    frames: window.wakey.state.preview.frames.length,
    kps: window.wakey.state.kp.file.keypoints[0].length,
    project: window.wakey.state.projectId,
    chips: document.querySelectorAll('#track-buttons .chip').length,
  }));
  assert.ok(s.frames > 1);
  assert.equal(s.kps, 10);
  assert.equal(s.chips, 10, 'one button per trajectory');
  assert.ok(s.project, 'generating saved a project');
  await page.waitForFunction(() => window.wakey.state.images.every((i) => i.complete));
  await shot('correction');
  assert.deepEqual(pageErrors, []);
});

test('drag a key point on one frame and see the output change', async () => {
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowRight');
  const f = await page.evaluate(() => window.wakey.state.frame);
  assert.equal(f, 2, 'arrow keys step frames');
  const before = await page.evaluate(() => ({
    pts: window.wakey.state.preview.frames[2].slice(),
    img: document.querySelector('#out-canvas-c').toDataURL(),
    n: window.wakey.stats.previews.length,
  }));
  const at = await page.evaluate(() => window.wakey.keypointAt(0));
  await drag(at, 40, -30);
  await page.waitForFunction((n) => window.wakey.stats.previews.length > n && !window.wakey.previewing(), before.n);
  await page.waitForTimeout(300);
  await idle();
  const after = await page.evaluate(() => ({
    pts: window.wakey.state.preview.frames[2],
    img: document.querySelector('#out-canvas-c').toDataURL(),
    kp: window.wakey.state.kp.file.keypoints,
  }));
  const moved = after.pts.reduce((m, v, i) => Math.max(m, Math.abs(v - before.pts[i])), 0);
  assert.ok(moved > 0.5, `the text moved on frame 2 (by ${moved})`);
  assert.notEqual(after.img, before.img, 'the drawn result changed');
  await shot('correction-edited');
  // Undo restores the key points.
  await page.keyboard.press('Control+z');
  const restored = await page.evaluate(() => window.wakey.state.kp.file.keypoints[2][0]);
  assert.notDeepEqual(restored, after.kp[2][0]);
});

test('drag a control point, then undo', async () => {
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
  await page.waitForTimeout(100);
  const at = await page.evaluate(() => window.wakey.controlPointAt(0));
  await drag(at, 25, 25);
  const edited = await page.evaluate(() => {
    const s = window.wakey.state;
    return { here: s.offsets[s.frame] ? Math.hypot(s.offsets[s.frame][0], s.offsets[s.frame][1]) : 0, undo: s.undo.length };
  });
  assert.ok(edited.here > 1, `the control point moved (${edited.here})`);
  const spread = await page.evaluate(() => {
    const s = window.wakey.state;
    const n = s.preview.frames.length;
    const next = s.offsets[(s.frame + 1) % n];
    return next ? Math.hypot(next[0], next[1]) : 0;
  });
  assert.ok(spread > 0 && spread < edited.here, 'the edit spread to the next frame, weaker');
  await shot('refinement');
  await page.click('#view-refine .undo-btn');
  const undone = await page.evaluate(() => window.wakey.state.offsets.every((o) => !o || o.every((v) => v === 0)));
  assert.ok(undone, 'undo removed the edit');
  await page.keyboard.press('Control+Shift+z');
  const redone = await page.evaluate(() => window.wakey.state.offsets.some((o) => o && o.some((v) => v !== 0)));
  assert.ok(redone, 'redo brought it back');
});

test('slider changes preview live; latency', async () => {
  const n0 = await page.evaluate(() => window.wakey.stats.previews.length);
  // A real drag: many input events, one change at the end.
  const box = await page.locator('#alpha').boundingBox();
  const y = box.y + box.height / 2;
  // The α slider runs 0..10; Chromium's thumb is 16 px wide, so the track is 16 px shorter than the box.
  const at = (v) => box.x + 8 + (box.width - 16) * (v / 10);
  await page.mouse.move(at(await page.evaluate(() => window.wakey.state.params.alpha)), y);
  await page.mouse.down();
  for (let i = 1; i <= 12; i++) {
    await page.mouse.move(at(2 + 0.1 * i), y);
    await page.waitForTimeout(60);
  }
  await page.mouse.up();
  await page.waitForFunction(() => !window.wakey.previewing());
  await page.waitForTimeout(300);
  const times = await page.evaluate((n0) => window.wakey.stats.previews.slice(n0), n0);
  assert.ok(times.length >= 3, `previews while dragging (${times.length})`);
  const med = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
  const info = await page.evaluate(() => ({ f: window.wakey.state.preview.frames.length, m: window.wakey.state.preview.outline.points }));
  for (const [label, ts] of [['draft (while dragging)', times.filter((t) => t.draft)], ['full', times.filter((t) => !t.draft)]]) {
    if (ts.length) console.log(`preview latency, ${label} (${info.f} frames, ${info.m} points, ${ts.length} previews): round trip median ${med(ts.map((t) => t.roundtrip)).toFixed(1)} ms, ${ts[0].computed === 'browser' ? 'in-browser compute' : 'server'} median ${med(ts.map((t) => t.server ?? t.wasm)).toFixed(1)} ms`);
  }
  // Whatever the drafts, the settled preview is the full-quality one.
  assert.equal(times[times.length - 1].draft, false, 'the last preview is not a draft');
  const alpha = await page.evaluate(() => window.wakey.state.params.alpha);
  assert.ok(alpha > 2.5 && alpha < 4, `α followed the drag (${alpha})`);
  assert.ok(times.some((t) => t.draft), 'drafts while dragging');
});

test('the legibility sliders reach the deformation', async () => {
  // The distortion cap at 0 (off) lets the glyphs deform more than at its default.
  const set = async (v) => {
    await page.locator('#max_distortion').fill(String(v));
    await page.locator('#max_distortion').dispatchEvent('change');
    await page.waitForTimeout(100);
    await page.waitForFunction(() => !window.wakey.previewing());
  };
  assert.equal(await page.evaluate(() => window.wakey.state.params.max_distortion), 0.12);
  const frames = () => page.evaluate(() => JSON.stringify(window.wakey.state.preview.frames));
  const capped = await frames();
  await set(0);
  assert.equal(await page.locator('#max_distortion + output').textContent(), 'off');
  assert.equal(await page.evaluate(() => window.wakey.state.params.max_distortion), 0);
  assert.notEqual(await frames(), capped, 'the preview changed with the cap');
  await set(0.12);
});

test('the letter clearance and lean sliders reach the deformation', async () => {
  const set = async (id, v) => {
    await page.locator(`#${id}`).fill(String(v));
    await page.locator(`#${id}`).dispatchEvent('change');
    await page.waitForTimeout(100);
    await page.waitForFunction(() => !window.wakey.previewing());
  };
  for (const [id, def] of [['min_glyph_gap', 0.01], ['max_glyph_lean', 8]]) {
    assert.equal(await page.evaluate((k) => window.wakey.state.params[k], id), def);
    await set(id, 0);
    assert.equal(await page.locator(`#${id} + output`).textContent(), 'off');
    assert.equal(await page.evaluate((k) => window.wakey.state.params[k], id), 0);
    await set(id, def);
  }
});

test('download a GIF and decode it', async () => {
  await page.selectOption('#format', 'gif');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  const path = join(tmp, 'out.gif');
  await dl.saveAs(path);
  const buf = readFileSync(path);
  const frames = await page.evaluate(() => window.wakey.state.preview.frames.length);
  assert.equal(gifFrames(buf), frames);
  assert.match(dl.suggestedFilename(), /\.gif$/);
});

test('reload, and reopen the project', async () => {
  const saved = await page.evaluate(() => ({
    id: window.wakey.state.projectId,
    alpha: window.wakey.state.params.alpha,
    offsets: window.wakey.state.offsets.filter(Boolean).length,
  }));
  assert.equal(await page.evaluate(() => window.wakey.state.dirty), false, 'download saved the edits');
  await page.reload();
  await page.waitForSelector('#view-correct.active');
  await idle();
  const back = await page.evaluate(() => ({
    id: window.wakey.state.projectId,
    alpha: window.wakey.state.params.alpha,
    offsets: window.wakey.state.offsets.filter(Boolean).length,
    text: document.querySelector('#text').value,
  }));
  assert.deepEqual(back, { ...saved, text: 'Wakey' });
  // From the project list, in a fresh page.
  await page.goto(url);
  await page.click('#open-projects');
  await page.waitForSelector('#project-list li button');
  await page.click('#project-list li button');
  await page.waitForSelector('#view-correct.active');
  await idle();
  assert.equal(await page.evaluate(() => window.wakey.state.projectId), saved.id);
  assert.deepEqual(pageErrors, []);
});

test('bad uploads show a readable error', async () => {
  await page.click('#tab-input');
  const bad = join(tmp, 'bad.gif');
  execFileSync('sh', ['-c', `printf 'GIF89a-broken' > ${bad}`]);
  await page.setInputFiles('#gif-file', bad);
  await page.waitForSelector('#toast:not(.hidden)');
  const msg = await page.textContent('#toast');
  assert.ok(msg.length > 10 && !/undefined|\[object/.test(msg), msg);
});

test('a hostile file name is shown as text, never run as HTML', async () => {
  // The name a user's file could have: markup that would run if it reached innerHTML.
  const name = '"><img src=x onerror="window.__xss=1">.gif';
  const hostile = join(tmp, name);
  execFileSync('cp', [gifPath, hostile]);
  const dialogs = [];
  const onDialog = (d) => { dialogs.push(d.message()); d.dismiss(); };
  page.on('dialog', onDialog);
  await page.setInputFiles('#gif-file', hostile);
  await page.waitForFunction((n) => document.querySelector('#gif-info').textContent.includes(n), name);
  // The history shows it as the button's title and the thumbnail's alt text (attributes, not markup).
  await page.waitForFunction((n) => [...document.querySelectorAll('#recent button')].some((b) => b.title.startsWith(n) && b.querySelector('img').alt === n), name, { timeout: 10_000 });
  await page.waitForTimeout(300); // time for a broken image to fire its onerror
  await shot('hostile-name');
  const found = await page.evaluate(() => ({
    xss: window.__xss,
    injected: document.querySelectorAll('img[src="x"], img[onerror], [onerror]').length,
    info: document.querySelector('#gif-info').textContent,
  }));
  page.off('dialog', onDialog);
  assert.equal(found.xss, undefined, 'no handler ran');
  assert.equal(found.injected, 0, 'no element was injected');
  assert.ok(found.info.startsWith(name), found.info);
  assert.deepEqual(dialogs, []);
  assert.deepEqual(pageErrors, []);
});

test('key points placed towards the rim are tracked again and kept in the project', async () => {
  await page.click('#tab-input');
  // The last upload was the hostile-named copy of the sample: the same frames.
  const spread = () => page.evaluate(() => {
    const pts = window.wakey.state.kp.file.keypoints[0];
    const c = pts.reduce((a, p) => [a[0] + p[0] / pts.length, a[1] + p[1] / pts.length], [0, 0]);
    return pts.reduce((a, p) => a + Math.hypot(p[0] - c[0], p[1] - c[1]), 0) / pts.length;
  });
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  const centres = await spread();
  await page.click('#tab-input');
  // The placement sits in the folded "Tracking" section.
  if (!(await page.locator('#kprim').isVisible())) await page.click('details:has(#kprim) > summary');
  await page.selectOption('#kprim', '0.85');
  await shot('input-tracking');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  assert.equal(await page.evaluate(() => window.wakey.state.params.keypoint_rim), 0.85);
  const rim = await spread();
  assert.ok(rim > centres + 3, `spread ${centres.toFixed(1)} px at the centres, ${rim.toFixed(1)} px towards the rim`);
  await shot('correction-rim');
  // Generating saved it with the project; opening the project restores it.
  await page.reload();
  await page.waitForSelector('#view-correct.active');
  await idle();
  assert.equal(await page.locator('#kprim').inputValue(), '0.85');
  assert.equal(await page.evaluate(() => window.wakey.state.params.keypoint_rim), 0.85);
  assert.deepEqual(pageErrors, []);
});

test('an MP4 or an animated WebP drives the text like a GIF', async () => {
  await page.click('#tab-input');
  // The sample made into each by ffmpeg (scripts/setup.sh installs it; the server has it too).
  const mp4 = join(tmp, 'dance.mp4'), webp = join(tmp, 'dance.webp');
  execFileSync('ffmpeg', ['-v', 'error', '-y', '-i', gifPath, '-c:v', 'libx264', '-pix_fmt', 'yuv420p', '-crf', '12', mp4]);
  execFileSync('ffmpeg', ['-v', 'error', '-y', '-i', gifPath, '-c:v', 'libwebp_anim', '-lossless', '1', '-loop', '0', webp]);
  // The file picker offers what the server reads (/api/health's inputs).
  const accept = await page.$eval('#gif-file', (i) => i.accept);
  for (const t of ['image/gif', 'image/webp', 'image/apng', 'video/mp4', 'video/webm', '.mov']) assert.ok(accept.includes(t), `${t} in ${accept}`);
  await page.setInputFiles('#gif-file', webp);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.startsWith('dance.webp'));
  await page.setInputFiles('#gif-file', mp4);
  await page.waitForFunction(() => document.querySelector('#gif-info').textContent.startsWith('dance.mp4'));
  const frames = gifFrames(readFileSync(gifPath));
  assert.match(await page.textContent('#gif-info'), new RegExp(`${frames} frames`));
  // The server kept the video as the APNG of its frames, and says so.
  assert.match(await page.textContent('#toast'), new RegExp(`dance\\.mp4: the MP4/MOV video was converted to an animated PNG of its ${frames} frames`));
  await page.waitForFunction(() => { const i = document.querySelector('#gif-preview'); return i.complete && i.naturalWidth > 0; });
  await shot('input-video');
  // Generate runs on it, and the correction view steps through its frames.
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  assert.equal(await page.evaluate(() => window.wakey.state.preview.frames.length), frames);
  await page.waitForFunction(() => window.wakey.state.images.every((i) => i.complete && i.naturalWidth > 0));
  await shot('correction-video');
  assert.deepEqual(pageErrors, []);
});
