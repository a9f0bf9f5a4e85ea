// Drawing: the text animation from control points (Path2D), the GIF with its key points,
// and the geometry the drag handlers need. No network here.

export const LOW_CONFIDENCE = 0.5; // wakey_render::LOW_CONFIDENCE

/** Maps data coordinates into a canvas, keeping the aspect ratio, with a margin. */
export function fit(canvas, box, margin = 16) {
  const [x0, y0, x1, y1] = box;
  const w = Math.max(x1 - x0, 1e-6), h = Math.max(y1 - y0, 1e-6);
  const s = Math.min((canvas.width - 2 * margin) / w, (canvas.height - 2 * margin) / h);
  const ox = (canvas.width - s * w) / 2 - s * x0;
  const oy = (canvas.height - s * h) / 2 - s * y0;
  return {
    s, ox, oy,
    to: (x, y) => [ox + s * x, oy + s * y],
    from: (cx, cy) => [(cx - ox) / s, (cy - oy) / s],
  };
}

/** Canvas pixel coordinates of a pointer event. */
export function eventPos(canvas, ev) {
  const r = canvas.getBoundingClientRect();
  return [(ev.clientX - r.left) * canvas.width / r.width, (ev.clientY - r.top) * canvas.height / r.height];
}

/** Sizes a canvas's backing store for an aspect ratio at a CSS width. */
export function sizeCanvas(canvas, aspect, cssWidth) {
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.round(cssWidth * dpr);
  const h = Math.round(w / Math.max(aspect, 0.05));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
}

/** The outline on one frame as a Path2D. `pts` is a flat [x, y, …] array in data units.
 * With `part`, only that part's contours. */
export function outlinePath(outline, pts, t, part = null) {
  const path = new Path2D();
  for (const c of outline.contours) {
    if (part !== null && c.part !== part) continue;
    let i = c.first;
    const p = () => { const q = t.to(pts[2 * i], pts[2 * i + 1]); i++; return q; };
    for (const v of c.verbs) {
      if (v === 'M') { const a = p(); path.moveTo(a[0], a[1]); }
      else if (v === 'L') { const a = p(); path.lineTo(a[0], a[1]); }
      else if (v === 'Q') { const a = p(), b = p(); path.quadraticCurveTo(a[0], a[1], b[0], b[1]); }
      else if (v === 'C') { const a = p(), b = p(), d = p(); path.bezierCurveTo(a[0], a[1], b[0], b[1], d[0], d[1]); }
      else if (v === 'Z') path.closePath();
    }
  }
  return path;
}

/** Which points are off-curve (Bézier controls), from the verbs. */
export function offCurve(outline) {
  const off = new Uint8Array(outline.points);
  for (const c of outline.contours) {
    let i = c.first;
    for (const v of c.verbs) {
      if (v === 'Q') { off[i] = 1; i += 2; }
      else if (v === 'C') { off[i] = 1; off[i + 1] = 1; i += 3; }
      else if (v === 'M' || v === 'L') i += 1;
    }
  }
  return off;
}

/** The box that holds the outline on every frame: the preview's bounds grown to all frames'
 * control points (a Bézier curve stays inside its control points' hull) and to the widest
 * stroke. */
export function frameBounds(preview) {
  let [x0, y0, x1, y1] = preview.bounds;
  for (const pts of preview.frames) {
    for (let i = 0; i + 1 < pts.length; i += 2) {
      const x = pts[i], y = pts[i + 1];
      if (x < x0) x0 = x; else if (x > x1) x1 = x;
      if (y < y0) y0 = y; else if (y > y1) y1 = y;
    }
  }
  const reach = Math.max(0, ...(preview.outline.parts || []).map((_, i) => strokeReach(preview, i)));
  return [x0 - reach, y0 - reach, x1 + reach, y1 + reach];
}

/** How far part `i`'s stroke reaches beyond its path on any frame, as the exporters' canvas
 * counts it (wakey_render's canvas.rs): half its width, times √2 with square caps, and at a
 * miter join 1/sin(θ/2) half-widths on the sharpest corner within the miter limit. */
export function strokeReach(preview, i) {
  const st = preview.outline.parts?.[i]?.stroke;
  if (!st || !(st.width > 0)) return 0;
  let factor = st.cap === 'square' ? Math.SQRT2 : 1;
  const join = st.join || 'miter', limit = st.miter_limit ?? 4;
  if (join === 'miter' && limit > factor) {
    for (const c of preview.outline.contours) {
      if (c.part !== i) continue;
      const on = [];
      let k = 0, closed = false;
      for (const v of c.verbs) {
        if (v === 'M' || v === 'L') on.push(k++);
        else if (v === 'Q') { k += 2; on.push(k - 1); } else if (v === 'C') { k += 3; on.push(k - 1); } else if (v === 'Z') closed = true;
      }
      for (const pts of preview.frames) {
        let m = k;
        const x = (j) => pts[2 * (c.first + j)], y = (j) => pts[2 * (c.first + j) + 1];
        if (closed && m > 1 && Math.hypot(x(m - 1) - x(0), y(m - 1) - y(0)) < 1e-9) m--;
        for (const j of on) {
          if (j >= m || (!closed && (j === 0 || j + 1 >= m))) continue;
          const p = (j + m - 1) % m, n = (j + 1) % m;
          const ax = x(p) - x(j), ay = y(p) - y(j), bx = x(n) - x(j), by = y(n) - y(j);
          const la = Math.hypot(ax, ay), lb = Math.hypot(bx, by);
          if (la < 1e-9 || lb < 1e-9) continue;
          const cos = Math.min(1, Math.max(-1, (ax * bx + ay * by) / (la * lb)));
          const half = Math.sqrt((1 - cos) / 2);
          if (half > 0 && 1 / half <= limit) factor = Math.max(factor, 1 / half);
        }
      }
    }
  }
  return (st.width / 2) * factor;
}

// Control points, level of detail. Within NEAR_POINTER CSS px of the pointer every point is
// drawn. Elsewhere on-curve points (where the outline passes) come first, thinned along each
// contour so that shown points are at least SPACING CSS px apart on screen; the off-curve
// points (Bézier handles) join them, thinned the same way, once the view is zoomed in
// ALL_POINTS_ZOOM times or more. Zooming in spreads the points, so more of them show.
export const NEAR_POINTER = 56;
export const SPACING = 12;
export const ALL_POINTS_ZOOM = 2;
export const MAX_ZOOM = 32;

/** The outline's fit into the canvas, then the user's zoom `z` about the canvas origin and
 * pan (`px`, `py` canvas px): what the Refinement canvas shows. */
export function viewTransform(canvas, box, zoom = { z: 1, px: 0, py: 0 }) {
  const b = fit(canvas, box, 16 * (window.devicePixelRatio || 1));
  const s = b.s * zoom.z, ox = b.ox * zoom.z + zoom.px, oy = b.oy * zoom.z + zoom.py;
  return {
    s, ox, oy, z: zoom.z,
    to: (x, y) => [ox + s * x, oy + s * y],
    from: (cx, cy) => [(cx - ox) / s, (cy - oy) / s],
  };
}

/** Which control points are shown (and can be grabbed): 1 for each point drawn. `pointer`:
 * canvas px of the pointer over the canvas, or null. Points off the canvas are not. */
export function shownPoints(canvas, outline, pts, t, off, pointer) {
  const m = off.length, shown = new Uint8Array(m);
  const dpr = window.devicePixelRatio || 1;
  const near = NEAR_POINTER * dpr, gap = SPACING * dpr, all = t.z >= ALL_POINTS_ZOOM;
  const pad = 8 * dpr, w = canvas.width + pad, hgt = canvas.height + pad;
  const firsts = outline.contours.map((c) => c.first).sort((a, b) => a - b);
  for (let c = 0; c < firsts.length; c++) {
    const end = c + 1 < firsts.length ? firsts[c + 1] : m;
    let lx = Infinity, ly = Infinity;
    for (let j = firsts[c]; j < end; j++) {
      const x = t.ox + t.s * pts[2 * j], y = t.oy + t.s * pts[2 * j + 1];
      if (x < -pad || y < -pad || x > w || y > hgt) continue;
      if (pointer && Math.abs(x - pointer[0]) < near && Math.abs(y - pointer[1]) < near
        && Math.hypot(x - pointer[0], y - pointer[1]) < near) { shown[j] = 1; continue; }
      if (off[j] && !all) continue;
      if (Math.abs(x - lx) < gap && Math.abs(y - ly) < gap && Math.hypot(x - lx, y - ly) < gap) continue;
      shown[j] = 1; lx = x; ly = y;
    }
  }
  return shown;
}

/** How far (canvas px) from a control point a press still grabs it: 10 CSS px at fit, up
 * to 16 zoomed in (the nearest shown point wins). */
export function grabRadius(t) {
  const dpr = window.devicePixelRatio || 1;
  return Math.min(16, 10 * Math.sqrt(t.z)) * dpr;
}

/** Marker radius (canvas px): smaller where many points are shown, larger zoomed in. */
function markerRadius(t, count) {
  const dpr = window.devicePixelRatio || 1;
  const base = count > 6000 ? 1.5 : 2;
  return dpr * Math.min(3, base * (t.z >= ALL_POINTS_ZOOM ? 1.25 : 1));
}

/** Draws frame points `pts` of the preview into `canvas`. With `opts.points`, the control
 * points that `shownPoints` picks, in two batched paths (on-curve filled, off-curve rings);
 * `opts.zoom` is the view's zoom and pan, `opts.pointer` the pointer's canvas px. Returns the
 * transform, with `shown` (the flags) and `drawn` (counts) when points are drawn. */
export function drawOutput(canvas, preview, pts, style, opts = {}) {
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (!style.transparent) { ctx.fillStyle = style.background; ctx.fillRect(0, 0, canvas.width, canvas.height); }
  const t = opts.zoom ? viewTransform(canvas, preview.view || preview.bounds, opts.zoom) : fit(canvas, preview.view || preview.bounds, opts.margin ?? 16 * (window.devicePixelRatio || 1));
  t.z ??= 1;
  drawParts(ctx, preview.outline, pts, t, style.color);
  if (opts.points) {
    const off = opts.off || offCurve(preview.outline);
    const shown = shownPoints(canvas, preview.outline, pts, t, off, opts.pointer || null);
    let on = 0, offN = 0;
    for (let j = 0; j < shown.length; j++) if (shown[j]) { if (off[j]) offN++; else on++; }
    const r = markerRadius(t, on + offN);
    const onPath = new Path2D(), offPath = new Path2D();
    for (let j = 0; j < shown.length; j++) {
      if (!shown[j]) continue;
      const x = t.ox + t.s * pts[2 * j], y = t.oy + t.s * pts[2 * j + 1];
      const p = off[j] ? offPath : onPath;
      p.moveTo(x + r, y);
      p.arc(x, y, r, 0, Math.PI * 2);
    }
    ctx.fillStyle = '#e8590c';
    ctx.fill(onPath);
    if (offN) {
      ctx.fillStyle = '#fff'; ctx.fill(offPath);
      ctx.strokeStyle = '#e8590c'; ctx.lineWidth = Math.max(1, 0.55 * r); ctx.stroke(offPath);
    }
    if (opts.active != null && opts.active >= 0) {
      const [x, y] = t.to(pts[2 * opts.active], pts[2 * opts.active + 1]);
      ctx.beginPath(); ctx.arc(x, y, 2 * Math.max(r, 2), 0, Math.PI * 2);
      ctx.fillStyle = off[opts.active] ? '#fff' : '#e8590c'; ctx.fill();
      ctx.strokeStyle = '#e8590c'; ctx.lineWidth = 1.5; ctx.stroke();
    }
    t.shown = shown;
    t.drawn = { on, off: offN, radius: r };
  }
  return t;
}

/** Paints each part as the exporters do: its own fill (or none) with its fill rule, then
 * its stroke (width in data units). Text parts have no colour and take `color`. */
export function drawParts(ctx, outline, pts, t, color) {
  const parts = outline.parts || [];
  const plain = parts.every((p) => !p.fill && p.filled !== false && !p.stroke && p.fill_rule !== 'evenodd');
  if (plain) {
    // One path for all glyphs: the common case, and the fastest.
    ctx.fillStyle = color;
    ctx.fill(outlinePath(outline, pts, t), 'nonzero');
    return;
  }
  parts.forEach((p, i) => {
    const path = outlinePath(outline, pts, t, i);
    if (p.filled !== false) {
      ctx.fillStyle = p.fill || color;
      ctx.fill(path, p.fill_rule === 'evenodd' ? 'evenodd' : 'nonzero');
    }
    if (p.stroke && p.stroke.width > 0) {
      ctx.strokeStyle = p.stroke.color || color;
      ctx.lineWidth = p.stroke.width * t.s;
      ctx.lineJoin = p.stroke.join || 'miter';
      // SVG's default miter limit (the canvas's is 10), as the exporters draw it.
      ctx.miterLimit = p.stroke.miter_limit ?? 4;
      ctx.lineCap = p.stroke.cap || 'butt';
      ctx.stroke(path);
    }
  });
}

/** Why key point k on frame f deserves a look, or null: the tracker's doubt flag
 * (`/api/track`'s `doubts`, one rule, calibrated in crates/motion/tests/flags.rs), as
 * `{reason: 'low-confidence', confidence}` or `{reason: 'ambiguous', px}`; a saved project
 * keeps them. A project saved without them (before they were kept) has its confidences
 * only: there, a confidence below 0.5, marked `approximate`. */
export function doubtOf(kp, f, k) {
  if (kp.doubts) return kp.doubts[f]?.[k] || null;
  const c = kp.file.confidence?.[f]?.[k];
  return c !== undefined && c < LOW_CONFIDENCE ? { reason: 'low-confidence', confidence: c, approximate: true } : null;
}

/** Whether key point k on frame f deserves a look (see doubtOf). */
export function suspicious(kp, f, k) {
  return !!doubtOf(kp, f, k);
}

/** A doubt in words: `short` for a caption, `long` for a tooltip. */
export function doubtText(d) {
  if (d.reason === 'ambiguous') {
    const px = Math.round(d.px);
    return {
      short: `ambiguous match, ${px} px off the body's motion`,
      long: `Ambiguous: where the whole character's motion puts this point (${px} px away) looks nearly as good a match, so it may have slid along an edge. Drag it to where it belongs.`,
    };
  }
  const c = d.confidence !== undefined ? ` (${Number(d.confidence).toFixed(2)})` : '';
  const approx = d.approximate ? ' (Approximate: this project was saved before projects kept the tracker\'s flags, so only a confidence below 0.5 is shown.)' : '';
  return {
    short: `low confidence${c}`,
    long: `Low confidence${c}: this part of the character looks unlike it does on frame 1 here, so the point may be lost (it leans on its neighbours). Drag it to where it belongs.${approx}`,
  };
}

/** Draws the GIF frame (if shown) and every visible key point with its trajectory. */
export function drawKeypoints(canvas, gif, kp, f, opts) {
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const t = fit(canvas, [0, 0, gif.width, gif.height], 0);
  const img = opts.images?.[f];
  if (opts.showGif && img && img.complete && img.naturalWidth) {
    ctx.imageSmoothingEnabled = t.s < 1;
    ctx.drawImage(img, t.ox, t.oy, gif.width * t.s, gif.height * t.s);
  } else {
    ctx.fillStyle = '#fff';
    ctx.fillRect(t.ox, t.oy, gif.width * t.s, gif.height * t.s);
  }
  const frames = kp.file.keypoints;
  const n = frames[0]?.length || 0;
  const dpr = window.devicePixelRatio || 1;
  for (let k = 0; k < n; k++) {
    if (opts.isolated != null && opts.isolated !== k) continue;
    const col = opts.colors[k] || '#333';
    // Trajectory over all frames.
    ctx.beginPath();
    frames.forEach((fr, g) => { const [x, y] = t.to(fr[k][0], fr[k][1]); g ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.strokeStyle = col; ctx.globalAlpha = opts.isolated === k ? 0.9 : 0.35; ctx.lineWidth = 1.5 * dpr; ctx.stroke();
    ctx.globalAlpha = 1;
    const [x, y] = t.to(frames[f][k][0], frames[f][k][1]);
    if (suspicious(kp, f, k)) {
      ctx.beginPath(); ctx.arc(x, y, 11 * dpr, 0, Math.PI * 2);
      ctx.setLineDash([4 * dpr, 3 * dpr]); ctx.strokeStyle = '#d62728'; ctx.lineWidth = 2 * dpr; ctx.stroke(); ctx.setLineDash([]);
    }
    ctx.beginPath(); ctx.arc(x, y, (k === opts.active ? 8 : 6) * dpr, 0, Math.PI * 2);
    ctx.fillStyle = col; ctx.fill(); ctx.strokeStyle = '#fff'; ctx.lineWidth = 2 * dpr; ctx.stroke();
  }
  return t;
}

/** Weight of an edit `d` frames away with a spread of `spread` frames: a raised cosine. */
export function falloff(d, spread) {
  d = Math.abs(d);
  if (d > spread) return 0;
  return 0.5 * (1 + Math.cos(Math.PI * d / (spread + 1)));
}
