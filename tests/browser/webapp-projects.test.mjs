// Project management in the web app, in Chromium at 1280×800: the Projects list shows a
// thumbnail of each project this browser saved, and renames, duplicates and deletes projects
// (the open one and others) through the project endpoints, by title alone (PATCH and
// POST …/copy: the stored animation is kept, nothing is built again); a duplicate keeps the
// key point and control point edits. WAKEY_SCREENSHOTS=dir saves the list.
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
const projects = async () => (await (await fetch(new URL('/api/projects', url))).json()).projects;
const project = async (id) => (await fetch(new URL(`/api/projects/${id}`, url))).json();
const row = (id) => `#project-list li[data-id="${id}"]`;

async function generate(text) {
  await page.click('#tab-input');
  await page.fill('#text', text);
  // Each Generate from the Input view after a project is open saves over it; a new project
  // needs the kind switched (or a fresh page), so the page is reloaded for each.
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 90_000 });
  await idle();
  return page.evaluate(() => window.wakey.state.projectId);
}

async function openList() {
  await page.click('#open-projects');
  await page.waitForSelector('#projects-panel:not(.hidden) #project-list li[data-id]');
}

before(async () => {
  app = await openApp('projects', { errors: pageErrors, dialogs: true });
  ({ url, page, tmp, server, browser } = app);
});

after(() => app?.close());

let first, second;

test('each saved project has a thumbnail in the list', { timeout: 120_000 }, async () => {
  first = await generate('First');
  await page.goto(url); // a new page: Generate makes a second project
  await page.waitForSelector('#recent button');
  await page.click('#recent button');
  second = await generate('Second');
  assert.notEqual(first, second);
  await openList();
  for (const id of [first, second]) {
    const src = await page.getAttribute(`${row(id)} img.thumb`, 'src');
    assert.match(src, /^data:image\/(webp|png);base64,/, `project ${id} has a thumbnail`);
  }
  // The thumbnail shows the text: ink on a white ground.
  const ink = await page.evaluate(async (sel) => {
    const img = document.querySelector(sel);
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let dark = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 128) dark++;
    return { dark, size: [c.width, c.height] };
  }, `${row(second)} img.thumb`);
  assert.deepEqual(ink.size, [96, 64]);
  assert.ok(ink.dark > 30, `the thumbnail has the text's ink (${ink.dark} dark pixels)`);
  if (SHOTS) { mkdirSync(SHOTS, { recursive: true }); await page.screenshot({ path: join(SHOTS, 'webapp-projects.png') }); }
});

/** The project requests the page sends while `f` runs: "METHOD path". */
async function projectRequests(f) {
  const seen = [];
  const on = (r) => { const u = new URL(r.url()); if (u.pathname.startsWith('/api/projects')) seen.push(`${r.method()} ${u.pathname}`); };
  page.on('request', on);
  try { await f(); } finally { page.off('request', on); }
  return seen;
}

test('rename another project and the open one from the list', { timeout: 120_000 }, async () => {
  const frames = (await project(first)).project.animation.frames;
  const sent = await projectRequests(async () => {
    await page.click(`${row(first)} button[title="Rename"]`);
    await page.fill(`#project-list input.rename`, 'The first one');
    await page.press(`#project-list input.rename`, 'Enter');
    await page.waitForFunction((id) => [...document.querySelectorAll(`#project-list li[data-id="${id}"] .name`)].some((n) => n.textContent === 'The first one'), first, { timeout: 60_000 });
  });
  assert.ok(sent.includes(`PATCH /api/projects/${first}`), `renamed by PATCH: ${sent}`);
  assert.ok(!sent.some((r) => r.startsWith('PUT')), `nothing built again: ${sent}`);
  assert.deepEqual((await project(first)).project.animation.frames, frames, 'the stored animation is kept');
  assert.equal((await project(first)).title, 'The first one');
  assert.equal((await project(second)).title, 'Second', 'the other project keeps its title');
  assert.equal(await page.inputValue('#title'), 'Second', 'the open project is not the renamed one');

  await page.click(`${row(second)} button[title="Rename"]`);
  await page.fill(`#project-list input.rename`, 'Second, renamed');
  await page.press(`#project-list input.rename`, 'Enter');
  await page.waitForFunction(() => document.querySelector('#title').value === 'Second, renamed', null, { timeout: 60_000 });
  await idle();
  assert.equal((await project(second)).title, 'Second, renamed');
  assert.equal(await page.evaluate(() => window.wakey.state.dirty), false);
});

test('duplicate keeps the edits; delete removes the copy', { timeout: 180_000 }, async () => {
  // An edit to a key point on the open project, saved, so the copy has something to keep.
  await page.click('#projects-panel #close-projects');
  await page.click('#tab-correct');
  await page.waitForSelector('#view-correct.active');
  const p = await page.evaluate(() => window.wakey.keypointAt(0));
  await page.mouse.move(p.x, p.y);
  await page.mouse.down();
  await page.mouse.move(p.x + 15, p.y + 10, { steps: 4 });
  await page.mouse.up();
  await idle();
  const before = (await projects()).length;
  await openList();
  const sent = await projectRequests(async () => {
    await page.click(`${row(second)} button[title="Duplicate"]`);
    await page.waitForFunction((n) => document.querySelectorAll('#project-list li[data-id]').length === n, before + 1, { timeout: 60_000 });
  });
  assert.ok(sent.includes(`POST /api/projects/${second}/copy`), `copied on the server: ${sent}`);
  const list = await projects();
  assert.equal(list.length, before + 1);
  const copy = list.find((q) => q.title === 'Second, renamed (copy)');
  assert.ok(copy, `a copy titled "… (copy)": ${list.map((q) => q.title)}`);
  const [orig, dup] = [await project(second), await project(copy.id)];
  assert.deepEqual(dup.project.keypoints, orig.project.keypoints, 'the copy has the edited key points');
  assert.equal(dup.project.text.text, 'Second');
  const shown = await page.evaluate(() => window.wakey.state.kp.file.keypoints);
  // The server keeps three decimals.
  const worst = Math.max(...shown.flatMap((fr, f) => fr.flatMap((q, k) => q.map((v, i) => Math.abs(v - orig.project.keypoints.keypoints[f][k][i])))));
  assert.ok(worst < 1e-3, `the edit was saved before copying (off by ${worst})`);
  assert.ok(await page.getAttribute(`${row(copy.id)} img.thumb`, 'src'), 'the copy has the thumbnail too');
  assert.equal(await page.evaluate(() => window.wakey.state.projectId), second, 'the original stays open');

  await page.click(`${row(copy.id)} button[title="Delete"]`);
  await page.waitForFunction((id) => !document.querySelector(`#project-list li[data-id="${id}"]`), copy.id, { timeout: 30_000 });
  assert.ok(!(await projects()).some((q) => q.id === copy.id), 'deleted on the server');
  assert.equal((await fetch(new URL(`/api/projects/${copy.id}`, url))).status, 404);
  assert.equal(await page.evaluate((id) => localStorage.getItem(`wakey.thumb.${id}`), copy.id), null, 'its thumbnail is gone');

  // Deleting the open project keeps the work on screen as an unsaved new project.
  await page.click(`${row(second)} button[title="Delete"]`);
  await page.waitForFunction((id) => !document.querySelector(`#project-list li[data-id="${id}"]`), second, { timeout: 30_000 });
  assert.equal(await page.evaluate(() => window.wakey.state.projectId), null);
  assert.equal(await page.evaluate(() => window.wakey.state.dirty), true, 'the work is kept, unsaved');
  assert.deepEqual(pageErrors, []);
});

test('reopening shows the saved animation at once; the pipeline runs again only at the first edit', { timeout: 180_000 }, async () => {
  // A hand edit on a control point, saved, so the saved frames include point offsets.
  await page.goto(`${url}#project=${first}`);
  await page.reload();
  await page.waitForSelector('#view-correct.active', { timeout: 90_000 });
  await idle();
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
  const at = await page.evaluate(() => window.wakey.controlPointAt(0));
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  await page.mouse.move(at.x + 20, at.y + 15, { steps: 5 });
  await page.mouse.up();
  await page.click('#save');
  await page.waitForFunction(() => !window.wakey.state.dirty && !document.querySelector('#busy:not(.hidden)'), null, { timeout: 60_000 });
  const saved = (await project(first)).project;
  assert.ok(saved.point_offsets?.length > 0, 'the edit was saved');

  // Reopened by a reload: every request the page makes is recorded.
  const asked = [];
  const onRequest = (r) => asked.push(`${r.method()} ${new URL(r.url()).pathname}`);
  page.on('request', onRequest);
  await page.reload();
  await page.waitForSelector('#view-correct.active', { timeout: 60_000 });
  await idle();
  // The engine finishing its load afterwards asks for nothing either.
  await page.waitForFunction(() => window.wakey.engine().status !== 'loading', null, { timeout: 60_000 });
  await page.waitForTimeout(500);
  const runs = () => asked.filter((a) => /\/api\/(preview|track)$/.test(a) || /^(POST|PUT) \/api\/projects/.test(a));
  assert.ok(asked.includes(`GET /api/projects/${first}`), `the project was read: ${asked}`);
  assert.deepEqual(runs(), [], 'no preview, tracking or generation before the first edit');

  // What is shown is the saved animation: its frames with the hand edits added back.
  const shown = await page.evaluate(() => {
    const s = window.wakey.state;
    const c = document.querySelector('#out-canvas-c');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let ink = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 128 && d[i + 3] > 0) ink++;
    return {
      computed: s.preview.computed, frames: s.preview.frames.map((f, g) => Array.from(f, (v, i) => v + (s.offsets[g]?.[i] || 0))),
      offsets: s.offsets.filter(Boolean).length, ink, latency: document.querySelector('#latency').textContent,
      doubts: s.kp.doubts,
    };
  });
  assert.equal(shown.computed, 'saved');
  // The tracker's doubt flags came back with the project, as saved.
  assert.ok(Array.isArray(shown.doubts) && shown.doubts.length === saved.keypoints.keypoints.length, 'the flags are kept');
  assert.deepEqual(shown.doubts, saved.doubts);
  assert.equal(shown.frames.length, saved.animation.frames.length);
  let worst = 0;
  saved.animation.frames.forEach((f, g) => f.forEach((q, j) => {
    worst = Math.max(worst, Math.abs(q.x - shown.frames[g][2 * j]), Math.abs(q.y - shown.frames[g][2 * j + 1]));
  }));
  assert.ok(worst < 1e-9, `the saved frames are shown as saved (off by ${worst})`);
  assert.ok(shown.offsets > 0, 'the hand edits are back');
  assert.ok(shown.ink > 50, `the text is drawn (${shown.ink} dark pixels)`);
  assert.match(shown.latency, /Saved animation/);

  // The pipeline gives the same frames for the same settings (the server rounds to 0.01).
  const fresh = await page.evaluate(async () => (await window.wakey.serverPreview()).frames);
  const base = await page.evaluate(() => window.wakey.state.preview.frames.map((f) => Array.from(f)));
  const diff = Math.max(...fresh.flatMap((f, g) => f.map((v, i) => Math.abs(v - base[g][i]))));
  assert.ok(diff < 0.011, `the saved animation is what the pipeline makes (off by ${diff})`);
  asked.length = 0;

  // The first edit runs it again.
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
  await page.locator('#alpha').fill('6');
  await page.locator('#alpha').dispatchEvent('change');
  await page.waitForFunction(() => window.wakey.state.preview.computed !== 'saved', null, { timeout: 60_000 });
  await idle();
  page.off('request', onRequest);
  assert.ok(runs().some((a) => a === 'POST /api/preview'), `the edit asked for a preview: ${asked}`);
  assert.deepEqual(pageErrors, []);
});
