// Shared by the WebAssembly and extension tests: where the package is, a driving GIF made
// here (so the tests need no data files), and an independent GIF decoder (omggif).
import omggif from 'omggif';
import { existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const PKG = process.env.WAKEY_WASM_PKG || join(process.env.CARGO_TARGET_DIR || join(ROOT, 'target'), 'wasm-pkg');
export const EXTENSION = join(ROOT, 'extension');

export function requirePackage() {
  if (!existsSync(join(PKG, 'web', 'wakey_wasm_bg.wasm'))) {
    throw new Error(`no WebAssembly package at ${PKG}: run ./scripts/build-wasm.sh`);
  }
}

/**
 * A cartoon-like driving GIF: a round body on a plain background that bobs, leans and
 * stretches, with two arms that wave. `frames` frames of `size`×`size`, `delayCs` centiseconds.
 */
export function makeGif({ frames = 20, size = 128, delayCs = 5 } = {}) {
  const palette = [0xffffff, 0xe8833a, 0x2d2d2d, 0x000000];
  const buf = new Uint8Array(size * size * frames + 4096);
  const w = new omggif.GifWriter(buf, size, size, { loop: 0, palette });
  for (let f = 0; f < frames; f++) {
    const t = (2 * Math.PI * f) / frames;
    const cx = size / 2 + size * 0.08 * Math.sin(t);
    const cy = size * 0.55 - size * 0.1 * Math.abs(Math.sin(t));
    const rx = size * 0.22 * (1 + 0.08 * Math.cos(2 * t));
    const ry = size * 0.24 * (1 - 0.08 * Math.cos(2 * t));
    const px = new Uint8Array(size * size);
    for (let y = 0; y < size; y++) {
      for (let x = 0; x < size; x++) {
        const dx = (x - cx) / rx, dy = (y - cy) / ry;
        let c = 0;
        if (dx * dx + dy * dy <= 1) c = 1;
        // Eyes
        for (const ex of [-0.35, 0.35]) {
          const ddx = (x - (cx + ex * rx)) / (rx * 0.12), ddy = (y - (cy - 0.25 * ry)) / (ry * 0.12);
          if (ddx * ddx + ddy * ddy <= 1) c = 2;
        }
        // Arms: thick segments from the body's sides, waving in opposite phase.
        for (const side of [-1, 1]) {
          const ax = cx + side * rx * 0.95, ay = cy;
          const ang = side * (0.6 + 0.5 * Math.sin(t + (side > 0 ? 0 : Math.PI)));
          const bx = ax + side * size * 0.16 * Math.cos(ang), by = ay - size * 0.16 * Math.sin(Math.abs(ang));
          const vx = bx - ax, vy = by - ay, len2 = vx * vx + vy * vy;
          const u = Math.max(0, Math.min(1, ((x - ax) * vx + (y - ay) * vy) / len2));
          const qx = ax + u * vx - x, qy = ay + u * vy - y;
          if (qx * qx + qy * qy <= (size * 0.035) ** 2) c = 1;
        }
        px[y * size + x] = c;
      }
    }
    w.addFrame(0, 0, size, size, px, { delay: delayCs });
  }
  return buf.slice(0, w.end());
}

/** Decodes a GIF with omggif: size, frame count and each frame's delay in ms. */
export function readGif(bytes) {
  const r = new omggif.GifReader(bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes));
  const n = r.numFrames();
  const delays = [];
  for (let i = 0; i < n; i++) delays.push(r.frameInfo(i).delay * 10);
  // Decode every frame, so a broken stream fails here.
  const rgba = new Uint8Array(r.width * r.height * 4);
  for (let i = 0; i < n; i++) r.decodeAndBlitFrameRGBA(i, rgba);
  return { width: r.width, height: r.height, frames: n, delays, lastFrame: rgba };
}
