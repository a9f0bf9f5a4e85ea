// The preview engine off the main thread: the WebAssembly build's `Preview` (crates/wasm,
// served by `wakey serve` under /engine/), driven by app.js. Each message is
// {id, op, ...} and is answered with {id, ok, result} or {id, ok: false, error, trap}:
//   load                          instantiate the module
//   adopt {gif?, outline}         a new rest outline (JSON); `gif` (GIF bytes) when it changed
//   deform {params, keypoints, frames}   the frames (all when null), with their compute time
let mod = null, gif = null, pv = null;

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
    } else {
      throw new Error(`unknown engine operation '${m.op}'`);
    }
  } catch (e) {
    self.postMessage({ id: m.id, ok: false, error: e?.message || String(e), trap: e instanceof WebAssembly.RuntimeError });
  }
};
