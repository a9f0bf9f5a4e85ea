// The preview engine off the main thread: the WebAssembly build's `Preview` (crates/wasm,
// served by `wakey serve` under /engine/), driven by app.js. Each message is
// {id, op, ...} and is answered with {id, ok, result} or {id, ok: false, error, trap}:
//   load                          instantiate the module
//   adopt {gif?, outline}         a new rest outline (JSON); `gif` (GIF bytes) when it changed
//   deform {params, keypoints, frames}   the frames (all when null), with their compute time
//   sample {options, fontData?}   the text at rest in a font and colours (before Generate):
//                                 {width, height, rgba}; the same shaping and rendering as
//                                 the pipeline's, over a one-frame GIF that holds still
let mod = null, gif = null, pv = null, still = null;

// An 8×8 one-frame GIF and three key points that do not move: deforming by them leaves the
// text at rest, so the animation's one frame is the font sample.
const STILL_GIF = 'R0lGODlhCAAIAIEAAP///+iDOi0tLQAAACH/C05FVFNDQVBFMi4wAwEAAAAh+QQABQAAACwAAAAACAAIAAACC4SPqRqNDZ9LYaECADs=';
const STILL_TRACKS = JSON.stringify({ width: 8, height: 8, frames: 1, keypoints: [[[2, 2], [6, 2], [4, 6]]], confidence: [[1, 1, 1]], subject: [0, 0, 8, 8] });

self.onmessage = async ({ data: m }) => {
  try {
    if (m.op === 'load') {
      mod = await import('/engine/wakey_wasm.js');
      await mod.default();
      self.postMessage({ id: m.id, ok: true, result: { version: mod.version() } });
    } else if (m.op === 'adopt') {
      // The GIF is kept as its bytes and decoded for each outline, so that only the
      // engine's copy of the frames stays in memory.
      if (m.gif) gif = new Uint8Array(m.gif);
      pv?.free();
      pv = null;
      const decoded = new mod.Gif(gif);
      try { pv = new mod.Preview(decoded, m.outline); } finally { decoded.free(); }
      self.postMessage({ id: m.id, ok: true, result: { points: pv.pointCount } });
    } else if (m.op === 'deform') {
      const t0 = performance.now();
      const r = pv.deform(m.params, m.keypoints, m.frames ?? undefined);
      r.ms = performance.now() - t0;
      self.postMessage({ id: m.id, ok: true, result: r }, r.points.map((p) => p.buffer));
    } else if (m.op === 'sample') {
      const t0 = performance.now();
      still ??= new mod.Gif(Uint8Array.from(atob(STILL_GIF), (c) => c.charCodeAt(0)));
      const tracks = mod.Tracks.fromJSON(STILL_TRACKS, still);
      let anim = null;
      try {
        anim = mod.animate(still, tracks, m.options, m.fontData ? new Uint8Array(m.fontData) : undefined);
        const rgba = anim.renderFrame(0);
        const r = { width: anim.width, height: anim.height, rgba, ms: performance.now() - t0 };
        self.postMessage({ id: m.id, ok: true, result: r }, [rgba.buffer]);
      } finally { tracks.free(); anim?.free(); }
    } else {
      throw new Error(`unknown engine operation '${m.op}'`);
    }
  } catch (e) {
    self.postMessage({ id: m.id, ok: false, error: e?.message || String(e), trap: e instanceof WebAssembly.RuntimeError });
  }
};
