// Our animated SVG (SMIL and CSS) and Lottie JSON, played in headless Chromium (Lottie by the
// real lottie-web player from npm), paused at the middle of several frames and screenshotted.
// Each screenshot is compared with our own raster frame (PNG from `wakey render -o x.zip`).
//
// Threshold: the mean absolute difference over RGB (0–255) must be below MAX_MAD, well below
// the difference to a frame half the animation away, and below the difference to the next
// frame, so a player showing the wrong frame (or none) fails. Chromium (Skia) and tiny-skia
// anti-alias edges differently, so edge pixels differ by a few levels. Measured on this 300×152
// canvas (Chromium 14x, lottie-web 5.13): SMIL and CSS 0.17–0.23, Lottie 0.47–0.50 (its
// cubics are our quadratics raised exactly, but flattened differently); a frame half the
// animation away differs by about 40, and the next frame by several. MAX_MAD = 2 leaves room
// for anti-aliasing changes across Chromium versions while staying far below a frame error.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, existsSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { inflateRawSync } from 'node:zlib';
import { launch } from './chromium.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const WAKEY = process.env.WAKEY_BIN || join(here, '../../target/debug/wakey');
const LOTTIE = join(here, 'node_modules/lottie-web/build/player/lottie.min.js');
const MAX_MAD = 2;

/** Every entry of a zip (central directory; stored or deflated). */
function unzip(buf) {
  let eocd = buf.length - 22;
  while (eocd >= 0 && buf.readUInt32LE(eocd) !== 0x06054b50) eocd--;
  assert.ok(eocd >= 0, 'zip end record');
  const count = buf.readUInt16LE(eocd + 10);
  let p = buf.readUInt32LE(eocd + 16);
  const out = new Map();
  for (let i = 0; i < count; i++) {
    assert.equal(buf.readUInt32LE(p), 0x02014b50);
    const method = buf.readUInt16LE(p + 10);
    const size = buf.readUInt32LE(p + 20);
    const nameLen = buf.readUInt16LE(p + 28);
    const extraLen = buf.readUInt16LE(p + 30);
    const commentLen = buf.readUInt16LE(p + 32);
    const local = buf.readUInt32LE(p + 42);
    const name = buf.toString('utf8', p + 46, p + 46 + nameLen);
    const dataAt = local + 30 + buf.readUInt16LE(local + 26) + buf.readUInt16LE(local + 28);
    const raw = buf.subarray(dataAt, dataAt + size);
    out.set(name, method === 8 ? inflateRawSync(raw) : raw);
    p += 46 + nameLen + extraLen + commentLen;
  }
  return out;
}

let dir, browser, frames, meta, svgSmil, svgCss, lottieJson;

before(async () => {
  assert.ok(existsSync(WAKEY), `${WAKEY} is missing: run cargo build -p wakey-cli first`);
  dir = mkdtempSync(join(tmpdir(), 'wakey-playback-'));
  const run = (...args) => execFileSync(WAKEY, ['-q', ...args], { cwd: dir });
  run('sample', '-o', 's.gif');
  run('animate', '--gif', 's.gif', '--text', 'Wakey', '--size', '80', '--color', '#2b59c3', '--margin', '12', '-o', 'p.json');
  run('render', 'p.json', '-o', 'a.svg');
  run('render', 'p.json', '--format', 'svg-css', '-o', 'c.svg');
  run('render', 'p.json', '-o', 'a.lottie.json');
  run('render', 'p.json', '-o', 'f.zip');
  const zip = unzip(readFileSync(join(dir, 'f.zip')));
  meta = JSON.parse(zip.get('frames.json').toString());
  frames = meta.frames.map((f) => zip.get(f.file));
  svgSmil = readFileSync(join(dir, 'a.svg'), 'utf8');
  svgCss = readFileSync(join(dir, 'c.svg'), 'utf8');
  lottieJson = JSON.parse(readFileSync(join(dir, 'a.lottie.json'), 'utf8'));
  browser = await launch();
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

/** Frame indices to check and the time (ms) at the middle of each. */
function samples() {
  const n = frames.length;
  const picks = [...new Set([0, Math.floor(n / 4), Math.floor(n / 2), Math.floor((3 * n) / 4), n - 1])];
  const starts = [];
  let t = 0;
  for (const f of meta.frames) {
    starts.push(t);
    t += f.duration;
  }
  return picks.map((k) => ({ k, t: starts[k] + meta.frames[k].duration / 2 }));
}

/** Mean absolute RGB difference between two PNGs, decoded by the browser itself. */
async function mad(page, a, b) {
  return page.evaluate(
    async ([a, b]) => {
      const load = async (b64) => {
        const img = new Image();
        img.src = 'data:image/png;base64,' + b64;
        await img.decode();
        const c = new OffscreenCanvas(img.width, img.height);
        const g = c.getContext('2d');
        g.fillStyle = '#fff';
        g.fillRect(0, 0, img.width, img.height);
        g.drawImage(img, 0, 0);
        return { w: img.width, h: img.height, d: g.getImageData(0, 0, img.width, img.height).data };
      };
      const [x, y] = [await load(a), await load(b)];
      if (x.w !== y.w || x.h !== y.h) return { error: `sizes ${x.w}x${x.h} vs ${y.w}x${y.h}` };
      let sum = 0;
      for (let i = 0; i < x.d.length; i += 4) {
        for (let k = 0; k < 3; k++) sum += Math.abs(x.d[i + k] - y.d[i + k]);
      }
      return { mad: sum / ((x.d.length / 4) * 3) };
    },
    [a.toString('base64'), b.toString('base64')],
  );
}

async function newPage() {
  const page = await browser.newPage({ viewport: { width: meta.width, height: meta.height }, deviceScaleFactor: 1 });
  return page;
}

async function shot(page) {
  return page.screenshot({ clip: { x: 0, y: 0, width: meta.width, height: meta.height } });
}

/** Checks each sampled time: `seek(page, t)` must show our frame k. */
async function checkPlayer(name, page, seek) {
  const results = [];
  for (const { k, t } of samples()) {
    await seek(page, t);
    const png = await shot(page);
    const same = await mad(page, png, frames[k]);
    assert.ok(!same.error, `${name} frame ${k}: ${same.error}`);
    const other = (k + Math.floor(frames.length / 2)) % frames.length;
    const diff = await mad(page, png, frames[other]);
    const next = (k + 1) % frames.length;
    const step = await mad(page, png, frames[next]);
    results.push(`${k}: ${same.mad.toFixed(2)} (vs frame ${other}: ${diff.mad.toFixed(2)}, next: ${step.mad.toFixed(2)})`);
    const neighbours = (await mad(page, frames[k], frames[next])).mad;
    if (neighbours > 2 * MAX_MAD) {
      assert.ok(same.mad < step.mad, `${name} at ${t} ms looks more like frame ${next} than frame ${k}`);
    }
    assert.ok(same.mad < MAX_MAD, `${name} at ${t} ms differs from frame ${k} by ${same.mad.toFixed(2)}`);
    assert.ok(
      same.mad * 3 < diff.mad,
      `${name} at ${t} ms is not clearly frame ${k}: ${same.mad.toFixed(2)} vs ${diff.mad.toFixed(2)} for frame ${other}`,
    );
  }
  console.log(`${name}: mean abs difference per sampled frame: ${results.join('; ')}`);
}

const page0 = (svg) => `<!doctype html><html><body style="margin:0;background:#fff">${svg.replace('<svg ', '<svg style="display:block" ')}</body></html>`;

test('SMIL SVG plays our frames in Chromium', async () => {
  const page = await newPage();
  await page.setContent(page0(svgSmil));
  await checkPlayer('SMIL', page, async (p, t) => {
    await p.evaluate((t) => {
      const s = document.querySelector('svg');
      s.pauseAnimations();
      s.setCurrentTime(t / 1000);
    }, t);
  });
  await page.close();
});

test('CSS-animated SVG plays our frames in Chromium', async () => {
  const page = await newPage();
  await page.setContent(page0(svgCss));
  const count = await page.evaluate(() => document.getAnimations().length);
  assert.ok(count > 1, `the CSS SVG runs ${count} animations`);
  await checkPlayer('CSS', page, async (p, t) => {
    await p.evaluate((t) => {
      for (const a of document.getAnimations()) {
        a.pause();
        a.currentTime = t;
      }
    }, t);
  });
  await page.close();
});

test('Lottie JSON plays our frames in lottie-web', async () => {
  const page = await newPage();
  await page.setContent(
    `<!doctype html><html><body style="margin:0;background:#fff"><div id="l" style="width:${meta.width}px;height:${meta.height}px"></div></body></html>`,
  );
  await page.addScriptTag({ path: LOTTIE });
  await page.evaluate(async (data) => {
    window.anim = lottie.loadAnimation({
      container: document.getElementById('l'),
      renderer: 'svg',
      loop: false,
      autoplay: false,
      animationData: data,
    });
    await new Promise((r) => (window.anim.isLoaded ? r() : window.anim.addEventListener('DOMLoaded', r)));
  }, lottieJson);
  const fr = lottieJson.fr;
  await checkPlayer('Lottie', page, async (p, t) => {
    await p.evaluate(([t, fr]) => window.anim.goToAndStop((t * fr) / 1000, true), [t, fr]);
  });
  await page.close();
});

// Firefox (Debian's firefox-esr, installed by scripts/setup.sh): one headless start per sampled
// time, the page seeking and pausing the animation in an inline script before the load event,
// when Firefox takes its screenshot. The comparison runs in Chromium's canvas, as above.
const FIREFOX = process.env.WAKEY_FIREFOX || '/usr/bin/firefox-esr';

function firefoxShot(html, name) {
  const page = join(dir, `${name}.html`);
  const png = join(dir, `${name}.png`);
  writeFileSync(page, html);
  const profile = mkdtempSync(join(tmpdir(), 'wakey-firefox-'));
  try {
    execFileSync(FIREFOX, ['--headless', '--no-remote', '--profile', profile, '--window-size', `${meta.width},${meta.height}`,
      '--screenshot', png, `file://${page}`], { stdio: 'ignore', timeout: 60_000 });
  } finally {
    rmSync(profile, { recursive: true, force: true });
  }
  return readFileSync(png);
}

async function checkFirefox(name, svg, seekScript) {
  const page = await newPage();
  await page.setContent('<!doctype html><title>compare</title>');
  const results = [];
  for (const { k, t } of samples()) {
    const html = `${page0(svg).replace('</body>', `<script>${seekScript(t)}</script></body>`)}`;
    const png = firefoxShot(html, `${name}-${k}`);
    const same = await mad(page, png, frames[k]);
    assert.ok(!same.error, `${name} frame ${k}: ${same.error}`);
    const other = (k + Math.floor(frames.length / 2)) % frames.length;
    const diff = await mad(page, png, frames[other]);
    results.push(`${k}: ${same.mad.toFixed(2)} (vs frame ${other}: ${diff.mad.toFixed(2)})`);
    assert.ok(same.mad < MAX_MAD, `Firefox ${name} at ${t} ms differs from frame ${k} by ${same.mad.toFixed(2)}`);
    assert.ok(same.mad * 3 < diff.mad, `Firefox ${name} at ${t} ms is not clearly frame ${k}`);
  }
  console.log(`Firefox ${name}: mean abs difference per sampled frame: ${results.join('; ')}`);
  await page.close();
}

test('SMIL and CSS SVG play our frames in Firefox', { skip: !existsSync(FIREFOX) && 'no Firefox' }, async () => {
  await checkFirefox('SMIL', svgSmil, (t) => `const s = document.querySelector('svg'); s.pauseAnimations(); s.setCurrentTime(${t / 1000});`);
  await checkFirefox('CSS', svgCss, (t) => `for (const a of document.getAnimations()) { a.pause(); a.currentTime = ${t}; }`);
});
