// Times the WebAssembly build in headless Chromium, stage by stage, with the same calls
// as `cargo run --release -p wakey-wasm --example bench` natively; prints both and the
// ratios. Not a test (speed goals are benchmarks): `node bench-wasm.mjs [GIF] [TEXT]`.
// Default GIF: ../shared/data/driving/puppy-sticker.gif (20 frames), else one made here.
import { readFileSync, existsSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { join, extname } from 'node:path';
import { launch } from './chromium.mjs';
import { PKG, ROOT, makeGif, requirePackage } from './wasm-helpers.mjs';

requirePackage();
const shared = join(ROOT, '../shared/data/driving/puppy-sticker.gif');
const path = process.argv[2] || (existsSync(shared) ? shared : null);
const text = process.argv[3] || 'Wakey';
const bytes = path ? readFileSync(path) : makeGif({ frames: 20, size: 256 });

const browser = await launch();
const page = await browser.newPage();
const types = { '.js': 'text/javascript', '.wasm': 'application/wasm' };
await page.route('http://wakey.test/**', (route) => {
  const p = new URL(route.request().url()).pathname;
  if (p === '/') return route.fulfill({ contentType: 'text/html', body: '<!doctype html><title>bench</title>' });
  return route.fulfill({ contentType: types[extname(p)] || 'application/octet-stream', body: readFileSync(join(PKG, p)) });
});
await page.goto('http://wakey.test/');
const wasm = await page.evaluate(
  async ({ gifBytes, text }) => {
    const t0 = performance.now();
    const w = await import('/web/wakey_wasm.js');
    await w.default();
    const init = performance.now() - t0;
    const bytes = new Uint8Array(gifBytes);
    const opts = { text };
    const median = (f, runs = 7) => {
      const ts = [];
      for (let i = 0; i < runs; i++) {
        const s = performance.now();
        f();
        ts.push(performance.now() - s);
      }
      return ts.sort((a, b) => a - b)[runs >> 1];
    };
    // The very first result, cold: module ready, then GIF → first frame on screen, as the
    // extension shows it: a draft with frames solved one by one (smoothness 0).
    const c0 = performance.now();
    {
      const g = new w.Gif(bytes);
      const a = w.animate(g, w.track(g, opts), { ...opts, smoothness: 0 });
      a.renderFrame(0);
    }
    const coldFirst = performance.now() - c0;
    const gif = new w.Gif(bytes);
    const tracks = w.track(gif, opts);
    const anim = w.animate(gif, tracks, opts);
    const n = gif.frameCount;
    return {
      frames: n,
      init,
      coldFirstFrame: coldFirst,
      decode: median(() => new w.Gif(bytes).free()),
      track: median(() => w.track(gif, opts).free()),
      animate: median(() => w.animate(gif, tracks, opts).free()),
      render: median(() => {
        for (let i = 0; i < n; i++) anim.renderFrame(i);
      }),
      encodeGif: median(() => anim.encode('gif')),
      encodeSvg: median(() => anim.encode('svg')),
      firstFrame: median(() => {
        const g = new w.Gif(bytes);
        const t = w.track(g, opts);
        const a = w.animate(g, t, opts);
        a.renderFrame(0);
        a.free(); t.free(); g.free();
      }),
      generateGif: median(() => w.generate(bytes, opts, 'gif')),
    };
  },
  { gifBytes: [...bytes], text },
);
await browser.close();

let native = null;
if (path) {
  const out = execFileSync('cargo', ['run', '--quiet', '--release', '-p', 'wakey-wasm', '--example', 'bench', '--', path, text], {
    cwd: ROOT,
    encoding: 'utf8',
    stdio: ['ignore', 'pipe', 'inherit'],
  });
  native = JSON.parse(out.trim().split('\n').pop());
}
const n = wasm.frames;
console.log(`${path || 'generated GIF'}, "${text}", ${n} frames; module init ${wasm.init.toFixed(0)} ms, cold first frame ${wasm.coldFirstFrame.toFixed(0)} ms`);
console.log('| stage | wasm (ms) | wasm per frame (ms) | native (ms) | ratio |');
console.log('|---|---:|---:|---:|---:|');
for (const k of ['decode', 'track', 'animate', 'render', 'encodeGif', 'encodeSvg', 'firstFrame', 'generateGif']) {
  const nat = native ? native[k] : NaN;
  console.log(`| ${k} | ${wasm[k].toFixed(1)} | ${(wasm[k] / n).toFixed(2)} | ${nat.toFixed(1)} | ${(wasm[k] / nat).toFixed(2)}× |`);
}
