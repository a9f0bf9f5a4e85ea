// The unpacked extension in headless Chromium: its popup page is driven like a person
// would (choose a GIF, type, generate, download), and the context menu's path is run
// through the service worker. Needs ./scripts/build-wasm.sh (it fills extension/pkg).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { gunzipSync } from 'node:zlib';
import { launchPersistent } from './chromium.mjs';
import { EXTENSION, makeGif, readGif } from './wasm-helpers.mjs';

if (!existsSync(join(EXTENSION, 'pkg', 'wakey_wasm_bg.wasm'))) {
  throw new Error('extension/pkg is missing: run ./scripts/build-wasm.sh');
}
const FRAMES = 14;
const gifBytes = makeGif({ frames: FRAMES, size: 112, delayCs: 7 });

let ctx, id, worker;
before(async () => {
  ctx = await launchPersistent([`--disable-extensions-except=${EXTENSION}`, `--load-extension=${EXTENSION}`]);
  worker = ctx.serviceWorkers()[0] || (await ctx.waitForEvent('serviceworker', { timeout: 20_000 }));
  id = new URL(worker.url()).host;
});
after(async () => {
  await ctx?.close();
});

async function popup() {
  const page = await ctx.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(`chrome-extension://${id}/popup.html`);
  // Settled: the engine is loaded, and a remembered GIF (from an earlier test) is animated.
  await page.waitForSelector('body:not([data-state=loading]):not([data-state=busy])', { timeout: 20_000 });
  return { page, errors };
}

test('popup: choose a GIF, generate, download a GIF with every frame; settings persist', async () => {
  const { page, errors } = await popup();
  assert.match(await page.textContent('#status'), /Choose a GIF/);
  await page.fill('#text', 'Hello');
  await page.selectOption('#font', 'akronim');
  await page.setInputFiles('#file', { name: 'blob.gif', mimeType: 'image/gif', buffer: Buffer.from(gifBytes) });
  await page.waitForSelector(`body[data-frames="${FRAMES}"][data-state=ready]`, { timeout: 20_000 });
  assert.match(await page.textContent('#status'), new RegExp(`${FRAMES} frames`));
  // A draft (frames one by one) was shown before the smoothed result.
  const draftMs = Number(await page.evaluate(() => document.body.dataset.draftMs));
  assert.ok(Number.isFinite(draftMs) && draftMs > 0, `draft time ${draftMs}`);
  console.log(`first (draft) result after ${draftMs} ms`);
  assert.match(await page.textContent('#drop'), /blob\.gif/);
  // The preview canvas shows the animation.
  const size = await page.$eval('#preview', (c) => [c.width, c.height]);
  assert.ok(size[0] > 50 && size[1] > 20, `canvas ${size}`);
  await page.screenshot({ path: '/tmp/wakey-extension-popup.png' });

  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  assert.equal(dl.suggestedFilename(), 'wakey-hello.gif');
  const out = readGif(readFileSync(await dl.path()));
  assert.equal(out.frames, FRAMES);
  assert.deepEqual([out.width, out.height], size);

  await page.click('.formats label:has(input[value=svg])');
  const [svgDl] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  assert.equal(svgDl.suggestedFilename(), 'wakey-hello.svg');
  assert.match(readFileSync(await svgDl.path(), 'utf8'), /^<\?xml|^<svg/);
  assert.deepEqual(errors, []);
  await page.close();

  // Reopened: the last settings and GIF come back, and it regenerates by itself.
  const again = await popup();
  await again.page.waitForSelector(`body[data-frames="${FRAMES}"]`, { timeout: 20_000 });
  assert.equal(await again.page.inputValue('#text'), 'Hello');
  assert.equal(await again.page.inputValue('#font'), 'akronim');
  assert.ok(await again.page.isChecked('input[name=format][value=svg]'));
  await again.page.close();
});

test('popup: sticker presets show their rules and write files within them', async () => {
  const { page, errors } = await popup();
  const title = await page.getAttribute('.stickers label[data-preset=telegram]', 'title');
  assert.match(title, /^Telegram sticker: \.tgs, 512×512, ≤ 3 s, ≤ 64 KB\./);
  assert.match(await page.getAttribute('.stickers label[data-preset=discord]', 'title'), /320×320, ≤ 512 KB/);
  await page.fill('#text', 'Hi');
  await page.setInputFiles('#file', { name: 'blob.gif', mimeType: 'image/gif', buffer: Buffer.from(gifBytes) });
  await page.waitForSelector(`body[data-frames="${FRAMES}"][data-state=ready]`, { timeout: 20_000 });
  await page.click('.stickers label:has(input[value="preset:telegram"])');
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60_000 }), page.click('#download')]);
  assert.equal(dl.suggestedFilename(), 'wakey-hi-telegram.tgs');
  const tgs = readFileSync(await dl.path());
  assert.ok(tgs.length <= 64_000, `${tgs.length} bytes`);
  const lottie = JSON.parse(gunzipSync(tgs).toString('utf8'));
  assert.deepEqual([lottie.w, lottie.h], [512, 512]);
  assert.ok((lottie.op - lottie.ip) / lottie.fr <= 3 + 1e-9);
  assert.match(await page.textContent('#status'), /within the Telegram sticker rules/);
  await page.click('.stickers label:has(input[value="preset:discord"])');
  const [png] = await Promise.all([page.waitForEvent('download', { timeout: 60_000 }), page.click('#download')]);
  const apng = readFileSync(await png.path());
  assert.equal(png.suggestedFilename(), 'wakey-hi-discord.apng');
  assert.deepEqual([apng.readUInt32BE(16), apng.readUInt32BE(20)], [320, 320]);
  assert.ok(apng.length <= 512 * 1024);
  // Set back, so the next popup starts on GIF.
  await page.click('.formats label:has(input[value=gif])');
  assert.deepEqual(errors, []);
  await page.close();
});

test('popup: text changed while animating reaches the preview', async () => {
  const { page, errors } = await popup();
  await page.fill('#text', 'First');
  await page.setInputFiles('#file', { name: 'blob.gif', mimeType: 'image/gif', buffer: Buffer.from(gifBytes) });
  // Asked again while the first run is busy: the request is kept, not dropped.
  await page.evaluate(() => {
    document.getElementById('text').value = 'Second';
    document.getElementById('generate').click();
  });
  await page.waitForSelector('body[data-state=ready][data-text="Second"]', { timeout: 30_000 });
  assert.deepEqual(errors, []);
  await page.close();
});

test('popup: a file that is not a GIF gives a readable error', async () => {
  const { page } = await popup();
  await page.setInputFiles('#file', { name: 'note.gif', mimeType: 'image/gif', buffer: Buffer.from('not a gif') });
  await page.waitForSelector('body[data-state=error]');
  assert.match(await page.textContent('#status'), /note\.gif: cannot use the animation/);
  await page.close();
});

test('popup: an APNG, an animated WebP and a WebM video drive the text too', async () => {
  // The test GIF made into each by ffmpeg (scripts/setup.sh installs it; a missing ffmpeg
  // fails this test rather than skipping it).
  const dir = mkdtempSync(join(tmpdir(), 'wakey-ext-'));
  try {
    const gif = join(dir, 'c.gif');
    writeFileSync(gif, gifBytes);
    const make = (name, args) => {
      execFileSync('ffmpeg', ['-v', 'error', '-y', '-i', gif, ...args, join(dir, name)]);
      return readFileSync(join(dir, name));
    };
    const inputs = [
      ['c.apng', 'image/apng', make('c.apng', ['-f', 'apng', '-plays', '0'])],
      ['c.webp', 'image/webp', make('c.webp', ['-c:v', 'libwebp_anim', '-lossless', '1', '-loop', '0'])],
      ['c.webm', 'video/webm', make('c.webm', ['-c:v', 'libvpx-vp9', '-pix_fmt', 'yuv420p', '-b:v', '1M'])],
    ];
    const { page, errors } = await popup();
    for (const [name, mimeType, buffer] of inputs) {
      await page.setInputFiles('#file', { name, mimeType, buffer });
      await page.waitForFunction(
        (n) => document.body.dataset.state === 'ready' && document.getElementById('drop').textContent.includes(n),
        name, { timeout: 60_000 });
      const frames = Number(await page.evaluate(() => document.body.dataset.frames));
      const thumb = await page.$eval('#thumb', (i) => i.src);
      if (mimeType.startsWith('video/')) {
        // Decoded by the browser, sampled at 15 fps: the 0.98 s clip gives 14 to 16 frames,
        // and the thumbnail is its first frame.
        assert.ok(frames >= 14 && frames <= 16, `${name}: ${frames} frames`);
        assert.match(thumb, /^data:image\/png/);
      } else if (name.endsWith('.webp')) {
        // libwebp's animation encoder merges frames that repeat the one before (12 of 14 here).
        assert.ok(frames >= FRAMES - 2 && frames <= FRAMES, `${name}: ${frames} frames`);
        assert.match(thumb, /^blob:/);
      } else {
        assert.equal(frames, FRAMES, `${name}: every frame, as the GIF`);
        assert.match(thumb, /^blob:/);
      }
      assert.match(await page.textContent('#status'), new RegExp(`${frames} frames`));
    }
    // A video the browser cannot decode: a readable error, and the last animation stays.
    const junk = Buffer.concat([Buffer.from([0x1a, 0x45, 0xdf, 0xa3]), Buffer.alloc(400, 7)]);
    await page.setInputFiles('#file', { name: 'junk.webm', mimeType: 'video/webm', buffer: junk });
    await page.waitForSelector('body[data-state=error]', { timeout: 20_000 });
    assert.match(await page.textContent('#status'), /junk\.webm: this browser cannot decode the video/);
    assert.deepEqual(errors, []);
    await page.close();
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('context menu: the service worker fetches the image and opens Wakey with it', async () => {
  const url = `data:image/gif;base64,${Buffer.from(gifBytes).toString('base64')}`;
  const opened = ctx.waitForEvent('page', { timeout: 20_000 });
  await worker.evaluate((srcUrl) => globalThis.wakeyOnMenu({ menuItemId: 'wakey-animate-gif', srcUrl }), url);
  const page = await opened;
  assert.match(page.url(), /popup\.html\?from=menu/);
  await page.waitForSelector(`body[data-frames="${FRAMES}"][data-state=ready]`, { timeout: 20_000 });
  await page.close();
  // The menu is on videos too (GIPHY's "GIFs" are MP4s): the popup decodes the fetched video.
  const dir = mkdtempSync(join(tmpdir(), 'wakey-menu-'));
  try {
    const gif = join(dir, 'c.gif'), webm = join(dir, 'c.webm');
    writeFileSync(gif, gifBytes);
    execFileSync('ffmpeg', ['-v', 'error', '-y', '-i', gif, '-c:v', 'libvpx-vp9', '-pix_fmt', 'yuv420p', '-b:v', '1M', webm]);
    const video = `data:video/webm;base64,${readFileSync(webm).toString('base64')}`;
    const again = ctx.waitForEvent('page', { timeout: 20_000 });
    await worker.evaluate((srcUrl) => globalThis.wakeyOnMenu({ menuItemId: 'wakey-animate-gif', srcUrl }), video);
    const p2 = await again;
    await p2.waitForFunction(() => document.body.dataset.state === 'ready' && Number(document.body.dataset.frames) >= 14, null, { timeout: 60_000 });
    assert.match(await p2.$eval('#thumb', (i) => i.src), /^data:image\/png/, 'the video\'s first frame');
    await p2.close();
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
