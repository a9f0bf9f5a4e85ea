// Sticker presets in the web app's Download menu, in Chromium at 1280×800: each preset is
// listed with its platform's rules (read from the server's parameter schema), a Telegram
// sticker and a Discord sticker download and meet their rules as read from their bytes, and
// a text too long for Telegram's 64 KB gets a readable error saying by how much.
// WAKEY_SCREENSHOTS=dir saves the error as shown. Needs target/debug/wakey (cargo build).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync } from 'node:fs';
import { gunzipSync } from 'node:zlib';
import { join } from 'node:path';
import { openApp, idle as waitIdle } from './server.mjs';

const SHOTS = process.env.WAKEY_SCREENSHOTS;
let app, server, url, browser, page, tmp, hasWebm;
const pageErrors = [];
const idle = () => waitIdle(page);

async function generate(text, font) {
  await page.click('#tab-input');
  await page.fill('#text', text);
  await page.selectOption('#font', font);
  await page.click('#generate');
  await page.waitForSelector('#view-correct.active', { timeout: 90_000 });
  await idle();
  await page.click('#tab-refine');
  await page.waitForSelector('#view-refine.active');
}

async function downloadAs(value, name) {
  await page.selectOption('#format', value);
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 120_000 }), page.click('#download')]);
  const path = join(tmp, name);
  await dl.saveAs(path);
  return { bytes: readFileSync(path), name: dl.suggestedFilename() };
}

before(async () => {
  app = await openApp('stickers', { errors: pageErrors });
  ({ url, page, tmp, server, browser } = app);
  hasWebm = (await (await fetch(new URL('/api/health', url))).json()).formats.some((f) => f.name === 'webm');
  await page.waitForFunction(() => [...document.querySelectorAll('#font option')].some((o) => o.value === 'bundled:akronim'));
});

after(() => app?.close());

test('the Download menu lists the sticker presets with their rules', async () => {
  const opts = await page.evaluate(() => [...document.querySelectorAll('#format optgroup[label="Stickers"] option')]
    .map((o) => ({ value: o.value, text: o.textContent, title: o.title })));
  const want = ['preset:telegram', ...(hasWebm ? ['preset:telegram-video'] : []), 'preset:whatsapp', 'preset:discord'];
  assert.deepEqual(opts.map((o) => o.value), want);
  const byValue = Object.fromEntries(opts.map((o) => [o.value, o]));
  assert.match(byValue['preset:telegram'].text, /^Telegram sticker \(\.tgs, 512×512, ≤ 3 s, ≤ 64 KB\)$/);
  assert.match(byValue['preset:whatsapp'].text, /WhatsApp sticker \(\.webp, 512×512, ≤ 500 KB\)/);
  assert.match(byValue['preset:discord'].text, /Discord sticker \(\.apng, 320×320, ≤ 512 KB\)/);
  if (hasWebm) assert.match(byValue['preset:telegram-video'].text, /VP9.*256 KB/);
  for (const o of opts) assert.match(o.title, /fit the bytes/, `${o.value} explains the search in its tooltip`);
  // The plain formats stay under their own heading.
  assert.ok(await page.evaluate(() => !!document.querySelector('#format optgroup[label="Files"] option[value="gif"]')));
});

test('a Telegram sticker and a Discord sticker download and meet their rules', { timeout: 240_000 }, async () => {
  await generate('Hi', 'bundled:inter');
  const tgs = await downloadAs('preset:telegram', 'hi.tgs');
  assert.match(tgs.name, /\.tgs$/);
  assert.ok(tgs.bytes.length <= 64_000, `${tgs.bytes.length} bytes, at most 64 KB`);
  const lottie = JSON.parse(gunzipSync(tgs.bytes).toString('utf8'));
  assert.equal(lottie.w, 512);
  assert.equal(lottie.h, 512);
  assert.ok((lottie.op - lottie.ip) / lottie.fr <= 3 + 1e-9, 'at most 3 s');
  assert.ok(lottie.fr <= 60, 'at most 60 fps');

  const apng = await downloadAs('preset:discord', 'hi.apng');
  assert.match(apng.name, /\.apng$/);
  assert.ok(apng.bytes.length <= 512 * 1024);
  assert.equal(apng.bytes.subarray(12, 16).toString('latin1'), 'IHDR');
  assert.equal(apng.bytes.readUInt32BE(16), 320);
  assert.equal(apng.bytes.readUInt32BE(20), 320);
  assert.ok(apng.bytes.includes(Buffer.from('acTL')), 'an animated PNG');
  assert.ok(await page.locator('#toast').evaluate((t) => t.classList.contains('hidden') || !t.classList.contains('error')), 'no error shown');
});

test('a sticker over its byte budget says readably by how much', { timeout: 240_000 }, async () => {
  await generate('Hello robot, how are you today? A longer text', 'bundled:akronim');
  const asked = page.waitForResponse((r) => r.url().includes('/export?preset=telegram'), { timeout: 120_000 });
  await page.selectOption('#format', 'preset:telegram');
  await page.click('#download');
  const res = await asked;
  assert.equal(res.status(), 422);
  const body = await res.json();
  const m = /smallest try was (\d+) bytes, (\d+) bytes over the budget of 64000/.exec(body.message);
  assert.ok(m, body.message);
  await page.waitForSelector('#toast.error:not(.hidden)');
  const text = await page.textContent('#toast');
  const overKb = (Number(m[2]) / 1e3).toFixed(1);
  assert.match(text, /^The Telegram sticker does not fit: its limit is 64\.0 KB/);
  assert.ok(text.includes(`${overKb} KB (${Math.ceil(Number(m[2]) / 640)} %) over`), text);
  assert.match(text, /shorter text/);
  if (SHOTS) { mkdirSync(SHOTS, { recursive: true }); await page.screenshot({ path: join(SHOTS, 'webapp-sticker-error.png') }); }
  assert.ok(!text.includes('tried'), 'the list of settings tried stays out of the message');
  assert.deepEqual(pageErrors, []);
});
