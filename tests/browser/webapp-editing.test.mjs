// The authoring app's safety nets and small edges, in Chromium at 1280×800: Generate cannot
// run twice at once (no duplicate projects), a stale "Type some text" error goes away over a
// result, edits are autosaved, leaving with unsaved edits asks first, opening another project
// saves the open one, the format menu has human names, every slider has a tooltip (α and e
// say which way to move them), an SVG project gets a title, and the doubtful key points are the
// tracker's flags, each with its reason.
// Needs target/debug/wakey (cargo build).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { openApp, idle as waitIdle } from './server.mjs';

let app, server, url, browser, page, tmp, gif;
const pageErrors = [];

const idle = () => waitIdle(page);
const projects = async () => (await (await fetch(new URL('/api/projects', url))).json()).projects;
const project = async (id) => (await fetch(new URL(`/api/projects/${id}`, url))).json();

before(async () => {
  app = await openApp('editing', { errors: pageErrors });
  ({ url, page, tmp, server, browser } = app);
  gif = app.gif;
});

after(() => app?.close());

test('a stale "Type some text" error is cleared by the result', { timeout: 90_000 }, async () => {
  await page.fill('#text', '');
  await page.click('#generate');
  await page.waitForSelector('#toast:not(.hidden)');
  assert.match(await page.textContent('#toast'), /Type some text/);
  await page.fill('#text', 'Hi');
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  assert.ok(await page.locator('#toast').evaluate((t) => t.classList.contains('hidden')), 'the error still shows over the result');
});

test('Generate runs once however often it is clicked: one project, not two', { timeout: 90_000 }, async () => {
  await page.click('#tab-input');
  const before = (await projects()).length;
  await page.fill('#text', 'Twice');
  // A new kind of project (switching back to Text starts one), then a double click and Ctrl+Enter.
  await page.click('#input-mode .seg[data-mode=wordcloud]');
  await page.click('#input-mode .seg[data-mode=text]');
  await page.dblclick('#generate');
  await page.keyboard.press('Control+Enter');
  await page.waitForSelector('#view-correct.active');
  await idle();
  await page.waitForTimeout(300);
  const after = await projects();
  assert.equal(after.length, before + 1, `${after.length - before} projects made`);
  assert.equal(after.filter((p) => p.title === 'Twice').length, 1);
});

test('edits are autosaved', { timeout: 90_000 }, async () => {
  await page.evaluate(() => { window.wakey.autosaveMs = 300; });
  await page.click('#tab-refine');
  const id = await page.evaluate(() => window.wakey.state.projectId);
  const alpha0 = (await project(id)).project.params.alpha;
  await page.locator('#alpha').fill('5.5');
  await page.locator('#alpha').dispatchEvent('change');
  assert.equal(await page.evaluate(() => window.wakey.state.dirty), true);
  await page.waitForFunction(() => !window.wakey.state.dirty, null, { timeout: 15_000 });
  const saved = (await project(id)).project.params.alpha;
  assert.notEqual(saved, alpha0);
  assert.equal(saved, 5.5);
  assert.match(await page.getAttribute('#save', 'title'), /Saved automatically/);
});

test('leaving with unsaved edits asks first', { timeout: 90_000 }, async () => {
  await page.evaluate(() => { window.wakey.autosaveMs = 600_000; });
  await page.locator('#alpha').fill('4');
  await page.locator('#alpha').dispatchEvent('change');
  assert.equal(await page.evaluate(() => window.wakey.state.dirty), true);
  // What the browser does before it leaves: a cancelled beforeunload makes it ask.
  const asks = () => page.evaluate(() => {
    const e = new Event('beforeunload', { cancelable: true });
    window.dispatchEvent(e);
    return e.defaultPrevented;
  });
  assert.equal(await asks(), true, 'leaving with unsaved edits does not ask');
  // Once saved, leaving asks nothing.
  await page.keyboard.press('Control+s');
  await page.waitForFunction(() => !window.wakey.state.dirty);
  assert.equal(await asks(), false, 'leaving after saving still asks');
  await page.reload();
  await page.waitForSelector('#view-correct.active');
  await idle();
});

test('opening another project saves the edits of the open one first', { timeout: 90_000 }, async () => {
  await page.evaluate(() => { window.wakey.autosaveMs = 600_000; });
  const id = await page.evaluate(() => window.wakey.state.projectId);
  await page.click('#tab-refine');
  await page.locator('#alpha').fill('7');
  await page.locator('#alpha').dispatchEvent('change');
  await page.waitForFunction(() => !window.wakey.previewing());
  assert.equal(await page.evaluate(() => window.wakey.state.dirty), true);
  await page.click('#open-projects');
  await page.waitForSelector('#project-list li button');
  const other = page.locator('#project-list li button', { hasText: /^Hi/ });
  await other.click();
  await page.waitForFunction((id) => String(window.wakey.state.projectId) !== String(id), id);
  await idle();
  assert.equal((await project(id)).project.params.alpha, 7, 'the edit was saved before switching');
  assert.equal(await page.inputValue('#text'), 'Hi');
});

test('the format menu uses human names', { timeout: 90_000 }, async () => {
  const labels = await page.$$eval('#format option', (os) => os.map((o) => o.textContent));
  // MP4 and WebM where the server has ffmpeg (scripts/setup.sh installs it).
  for (const want of ['GIF (.gif)', 'SVG (CSS) (.svg)', 'dotLottie (.lottie)', 'Frames (.zip)', 'Lottie (.lottie.json)', 'WebP (.webp)', 'MP4 video (.mp4)', 'WebM video (.webm)']) {
    assert.ok(labels.includes(want), `no "${want}" in ${labels.join(', ')}`);
  }
  // The raw names the menu once showed (the format's name in capitals).
  for (const raw of ['FRAMES', 'DOTLOTTIE', 'SVG-CSS', 'SPRITES', 'JSON', 'LOTTIE', 'WEBP']) {
    assert.ok(!labels.some((l) => l.startsWith(`${raw} (`)), `raw name ${raw} in ${labels.join(', ')}`);
  }
});

test('every slider has a tooltip; α and e say which way to move them', { timeout: 90_000 }, async () => {
  const tips = await page.$$eval('input[type=range]', (xs) => xs.map((x) => [x.id || x.className, x.title]));
  assert.ok(tips.length >= 10, `${tips.length} sliders`);
  for (const [name, title] of tips) assert.ok(title && title.length > 20, `slider ${name} has no tooltip`);
  const tip = Object.fromEntries(tips);
  assert.match(tip.alpha, /Higher keeps each glyph closer to its own shape/);
  assert.match(tip.e, /Higher makes each control point follow only its nearest key points/);
  assert.equal(await page.getAttribute('label[for=alpha]', 'title'), tip.alpha);
});

test('on a looping GIF an edit on the first frame spreads around the loop to the last frames', { timeout: 90_000 }, async () => {
  await page.click('#tab-correct');
  await page.waitForSelector('#view-correct.active');
  await idle();
  assert.equal(await page.evaluate(() => window.wakey.loops()), true, 'the sample GIF loops');
  const slider = page.locator('#view-correct .frame-slider');
  await slider.fill('0');
  assert.equal(await page.evaluate(() => window.wakey.state.frame), 0);
  const before = await page.evaluate(() => window.wakey.state.kp.file.keypoints.map((f) => f[0].slice()));
  const at = await page.evaluate(() => window.wakey.keypointAt(0));
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  for (let s = 1; s <= 6; s++) await page.mouse.move(at.x + 5 * s, at.y);
  await page.mouse.up();
  const after = await page.evaluate(() => window.wakey.state.kp.file.keypoints.map((f) => f[0].slice()));
  const n = after.length;
  const moved = (g) => Math.hypot(after[g][0] - before[g][0], after[g][1] - before[g][1]);
  assert.ok(moved(0) > 5, `frame 1 moved ${moved(0)}`);
  assert.ok(moved(n - 1) > 0.5 && moved(n - 1) < moved(0), `the last frame moved ${moved(n - 1)} (spread ±3 wraps)`);
  assert.ok(moved(1) > 0.5, `frame 2 moved ${moved(1)}`);
  assert.ok(Math.abs(moved(n - 1) - moved(1)) < 1e-6, 'the wrap is symmetric');
  assert.equal(moved(n - 4), 0, 'four frames back is beyond the spread');
  await page.keyboard.press('Control+z');
});

test('an SVG project gets a title', { timeout: 90_000 }, async () => {
  const svg = join(tmp, 'Happy star.svg');
  writeFileSync(svg, '<svg xmlns="http://www.w3.org/2000/svg" width="120" height="120"><path d="M60 5 L75 45 L115 45 L83 70 L95 110 L60 85 L25 110 L37 70 L5 45 L45 45 Z" fill="#e8590c"/></svg>');
  await page.click('#tab-input');
  await page.click('#input-mode .seg[data-mode=svg]');
  await page.setInputFiles('#svg-file', svg);
  await page.waitForFunction(() => document.querySelector('#svg-info').textContent.includes('path'));
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  const id = await page.evaluate(() => window.wakey.state.projectId);
  assert.equal(await page.inputValue('#title'), 'Happy star');
  assert.equal((await projects()).find((p) => String(p.id) === String(id))?.title, 'Happy star');
  assert.deepEqual(pageErrors, []);
});

test('doubtful key points are the tracker\'s flags, each with its reason', { timeout: 90_000 }, async () => {
  // Back to text (the test before made an SVG project) on the sample GIF.
  await page.click('#tab-input');
  await page.click('#input-mode .seg[data-mode=text]');
  await page.fill('#text', 'Doubts');
  await idle();
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active');
  await idle();
  const kp = await page.evaluate(() => ({ doubts: window.wakey.state.kp.doubts, n: window.wakey.state.kp.file.keypoints[0].length }));
  assert.ok(Array.isArray(kp.doubts), 'the app keeps the tracker\'s doubts');
  const flagged = [...new Set(kp.doubts.flatMap((row) => row.flatMap((d, k) => (d ? [k] : []))))].sort((a, b) => a - b);
  const reasons = new Set(kp.doubts.flat().filter(Boolean).map((d) => d.reason));
  // The sample's waving arms give both kinds (deterministic tracking).
  assert.deepEqual([...reasons].sort(), ['ambiguous', 'low-confidence']);
  // One rule: the ⚠ trajectories are exactly those the tracker flagged, and say why.
  const chips = await page.$$eval('#track-buttons .chip', (cs) => cs.map((c) => ({ warn: c.classList.contains('warn'), title: c.title })));
  assert.deepEqual(chips.flatMap((c, k) => (c.warn ? [k] : [])), flagged);
  for (const k of flagged) assert.match(chips[k].title, /Doubtful: (ambiguous match|low confidence) on frames? \d/);
  // Next doubtful goes to the first flagged frame and says what is wrong there.
  await page.evaluate(() => { window.wakey.state.frame = 0; });
  await page.click('#next-suspicious');
  const first = kp.doubts.findIndex((row) => row.some(Boolean));
  assert.equal(await page.evaluate(() => window.wakey.state.frame), first);
  const k = kp.doubts[first].findIndex(Boolean);
  const toast = await page.textContent('#toast');
  assert.match(toast, new RegExp(`^Frame ${first + 1}, key point ${k + 1}: (Ambiguous|Low confidence)`));
  const cap = await page.$eval('#kp-caption', (c) => ({ text: c.textContent, title: c.title, warn: c.classList.contains('warn') }));
  assert.ok(cap.warn && cap.text.startsWith(`⚠ ${k + 1}: `), cap.text);
  assert.match(cap.title, /^Key point \d+ — (Ambiguous|Low confidence)/);
  // A frame without doubts shows the plain hint.
  const clean = kp.doubts.findIndex((row) => !row.some(Boolean));
  await page.evaluate((f) => { window.wakey.state.frame = f; }, clean);
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowLeft');
  assert.equal(await page.evaluate(() => window.wakey.state.frame), clean);
  assert.match(await page.textContent('#kp-caption'), /^GIF and key points/);
  assert.deepEqual(pageErrors, []);
});
