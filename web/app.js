// Wakey's authoring app: Input → Correction → Refinement. Plain ES modules, no build step.
// Every text that came from a user or a file is shown with textContent, never as HTML.
import { ALL_POINTS_ZOOM, MAX_ZOOM, drawKeypoints, drawOutput, eventPos, falloff, frameBounds, grabRadius, offCurve, shownPoints, sizeCanvas, suspicious, doubtOf, doubtText } from './views.js';

const $ = (sel) => document.querySelector(sel);
const $$ = (sel) => [...document.querySelectorAll(sel)];

/** Builds an element; children are nodes or strings (as text). */
function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') el.className = v;
    else if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
    else el.setAttribute(k, v);
  }
  for (const c of children) el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return el;
}

// The parameter schema (GET /api/params): defaults and sliders come from it, so the app
// never keeps its own copy. DEFAULT_PARAMS: the deformation and guard defaults ("Reset").
let SCHEMA = [];
let DEFAULT_PARAMS = {};
let SLIDERS = [];
// Sliders whose 0 turns the feature off.
let OFF_AT_ZERO = new Set();

const state = {
  view: 'input',
  mode: 'text', // text | wordcloud | svg
  svg: null, // the SVG upload, in SVG mode
  gif: null, // {id, name, width, height, frames}
  font: 'bundled:inter',
  kp: null, // {file: key point JSON, doubts (the tracker's flags; null for a project saved without them), colors}
  shownKey: null, // shapeKey() of the outline on screen, which the hand edits (offsets) belong to
  preview: null,
  off: null, // off-curve flags of preview.outline
  offsets: [], // per frame: null or Float64Array(2M), glyph control point edits
  params: {}, // filled from the schema by loadSchema()
  frame: 0,
  playing: false,
  isolated: null,
  images: [],
  projectId: null,
  dirty: false,
  undo: [],
  redo: [],
  zoom: { z: 1, px: 0, py: 0 }, // the Refinement canvas's zoom and pan (canvas px)
  pointer: null, // the pointer over the Refinement canvas, canvas px
};
// For the end-to-end tests and for curious users: timings of every preview.
const stats = { previews: [] };
// Client coordinates of key point k / control point j on the current frame (tests drive drags with these).
function clientOf(canvas, t, x, y) {
  const r = canvas.getBoundingClientRect();
  const [cx, cy] = t.to(x, y);
  return { x: r.left + cx * r.width / canvas.width, y: r.top + cy * r.height / canvas.height };
}
window.wakey = {
  state, stats, autosaveMs: 2000,
  eta: (job) => eta(job),
  previewing: () => !!inflight || pending || !!localRun || !!warming || (engine.status === 'loading' && !!state.preview),
  engine: () => ({ status: engine.status, reason: engine.reason, ready: !!engineUsable() }),
  // The server's full preview for the current settings, to compare with the browser's.
  serverPreview: () => postJson('/api/preview', requestBody(false)),
  loops: () => loops(),
  keypointAt: (k) => { const p = state.kp.file.keypoints[state.frame][k]; return clientOf($('#kp-canvas'), drawT.kp, p[0], p[1]); },
  controlPointAt: (j) => { const p = framePoints(state.frame); return clientOf($('#out-canvas'), drawT.out, p[2 * j], p[2 * j + 1]); },
  // What the last Refinement drawing showed: control points drawn (on-/off-curve), the
  // zoom, and each shown point's index.
  pointsDrawn: () => ({ ...(drawT.out?.drawn || { on: 0, off: 0 }), zoom: state.zoom.z, shown: drawT.out?.shown ? [...drawT.out.shown.keys()].filter((j) => drawT.out.shown[j]) : [] }),
};

// ---------- API ----------

class ApiError extends Error {
  constructor(status, code, message) { super(message); this.status = status; this.code = code; }
}

async function api(path, opts = {}) {
  let res;
  try {
    res = await fetch(path, opts);
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, 'offline', 'Cannot reach the Wakey server. Is `wakey serve` still running?');
  }
  const type = res.headers.get('content-type') || '';
  if (!res.ok) {
    let body = {};
    if (type.includes('json')) body = await res.json().catch(() => ({}));
    const msg = body.message || `The server answered ${res.status}.`;
    throw new ApiError(res.status, body.error || 'error', res.status === 503 ? `Busy: ${msg}` : msg);
  }
  return type.includes('json') && !opts.raw ? res.json() : res;
}
const postJson = (path, body, opts = {}) =>
  api(path, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body), ...opts });

// ---------- UI helpers ----------

let toastTimer;
function toast(msg, kind = 'error') {
  const t = $('#toast');
  t.textContent = msg;
  t.className = `toast ${kind}`;
  t.dataset.at = String(performance.now());
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => t.classList.add('hidden'), kind === 'error' ? 7000 : 3000);
}
/** Hides the toast if it shows a message of this kind (a result replaces a stale error)
 * that was shown before `before` (a preview's start: an error that came later, say from an
 * upload, is not the preview's to clear). */
function clearToast(kind, before = Infinity) {
  const t = $('#toast');
  if (t.classList.contains(kind) && Number(t.dataset.at || 0) < before) { t.classList.add('hidden'); clearTimeout(toastTimer); }
}
function fail(e) {
  if (e?.name === 'AbortError') return;
  console.error(e);
  toast(e?.message || String(e));
}
let busyCount = 0;
async function busy(text, fn) {
  busyCount++;
  $('#busy-text').textContent = text;
  $('#busy').classList.remove('hidden');
  try { return await fn(); } finally { if (--busyCount === 0) $('#busy').classList.add('hidden'); }
}
// Autosave: a saved project is saved again this long after its last edit (and never during
// a preview request). The tests shorten or lengthen it through window.wakey.autosaveMs.
let autosaveTimer = 0;
function setDirty(d = true) {
  state.dirty = d;
  $('#save').textContent = d && state.projectId ? 'Save •' : 'Save';
  clearTimeout(autosaveTimer);
  if (d && state.projectId) autosaveTimer = setTimeout(autosave, window.wakey.autosaveMs);
}
async function autosave() {
  if (!state.dirty || !state.projectId) return;
  if (inflight || pending || drag || saving) { autosaveTimer = setTimeout(autosave, 500); return; }
  try {
    await save(true);
    $('#save').title = `Saved automatically at ${new Date().toLocaleTimeString()} (Ctrl+S saves now)`;
    stats.autosaves = (stats.autosaves || 0) + 1;
  } catch (e) { toast(`Autosave failed: ${e.message || e}. Your edits are kept here; try Save.`); }
}

function show(view) {
  if (view !== 'input' && !state.preview) return;
  state.view = view;
  for (const v of ['input', 'correct', 'refine']) {
    $(`#view-${v}`).classList.toggle('active', v === view);
    $(`#tab-${v}`).classList.toggle('active', v === view);
  }
  layout();
  redraw();
}

// ---------- Input view ----------

async function loadFonts() {
  const f = await api('/api/fonts');
  const sel = $('#font');
  const cur = sel.value || state.font;
  sel.replaceChildren();
  const g1 = h('optgroup', { label: 'Bundled' });
  for (const b of f.bundled) g1.append(h('option', { value: b.id }, b.family));
  sel.append(g1);
  if (f.uploaded.length) {
    const g2 = h('optgroup', { label: 'Uploaded' });
    for (const u of f.uploaded) g2.append(h('option', { value: u.id }, `${u.family || '?'} (${u.name})`));
    sel.append(g2);
  }
  if (f.system) sel.append(h('option', { value: 'system' }, 'System font…'));
  sel.value = [...sel.options].some((o) => o.value === cur) ? cur : 'bundled:inter';
}

function fontSpec() {
  const v = $('#font').value;
  if (v === 'system') return `system:${$('#system-font').value.trim()}`;
  return v || 'bundled:inter';
}

async function uploadFile(file) {
  if (!file) return null;
  return api(`/api/uploads?name=${encodeURIComponent(file.name || 'pasted')}`, { method: 'POST', body: file });
}

async function uploadGif(file) {
  try {
    const u = await busy('Uploading…', () => uploadFile(file));
    if (u.kind === 'font') throw new Error('That file is a font, not a GIF. Use "Upload a font…" for fonts.');
    if (u.kind !== 'gif') throw new Error(`That file is an ${u.kind.toUpperCase()}, not a GIF. Use the SVG mode for drawings.`);
    selectGif(u);
    // A video comes back as the animated PNG of its frames: say so.
    if (u.warnings?.length) toast(`${u.name}: ${u.warnings.join('; ')}.`, 'info');
    await loadRecent();
  } catch (e) { fail(e); }
}

function selectGif(u) {
  const changed = state.gif?.id !== u.id;
  state.gif = { id: u.id, name: u.name, width: u.width, height: u.height, frames: u.frames };
  if (changed) { state.kp = null; state.offsets = []; }
  const img = $('#gif-preview');
  img.src = `/api/uploads/${u.id}`;
  img.hidden = false;
  $('#drop-hint').hidden = true;
  $('#gif-info').textContent = `${u.name} — ${u.width}×${u.height}, ${u.frames} frames`;
  $('#generate').disabled = false;
  for (const b of $$('#recent button')) b.classList.toggle('selected', b.dataset.id === u.id);
}

async function loadRecent() {
  const { uploads } = await api('/api/uploads?kind=gif&limit=24');
  const box = $('#recent');
  box.replaceChildren();
  if (!uploads.length) box.append(h('span', { class: 'hint' }, 'Nothing uploaded yet.'));
  for (const u of uploads) {
    const b = h('button', { title: `${u.name} (${u.width}×${u.height}, ${u.frames} frames)`, onclick: () => selectGif(u) },
      h('img', { src: `/api/uploads/${u.id}`, alt: u.name, loading: 'lazy' }));
    b.dataset.id = u.id;
    if (state.gif?.id === u.id) b.classList.add('selected');
    box.append(b);
  }
}

function setMode(mode) {
  state.mode = mode;
  for (const b of $$('#input-mode .seg')) b.classList.toggle('active', b.dataset.mode === mode);
  for (const p of $$('.mode-panel')) p.hidden = p.dataset.for !== mode;
  // An SVG brings its own colours and no text, so the font and colour fields do not apply.
  for (const el of $$('.font-label, #font-upload-btn')) el.hidden = mode === 'svg';
  // Word cloud and SVG parts carry their own colours.
  $('#color').closest('label').hidden = mode !== 'text';
}

/** Whether the current mode has what it needs for a preview. */
function modeReady() {
  if (state.mode === 'wordcloud') return !!$('#cloud-words').value.trim();
  if (state.mode === 'svg') return !!state.svg;
  return !!$('#text').value.trim();
}

/** What is animated, as the API's `source` field. */
function sourceSettings() {
  if (state.mode === 'wordcloud') {
    return {
      kind: 'wordcloud', words: $('#cloud-words').value, csv: $('#cloud-csv').checked,
      palette: $('#cloud-palette').value, aspect: $('#cloud-aspect').value,
      deform_glyphs: $('#cloud-deform').checked, seed: Math.max(0, Math.round(Number($('#cloud-seed').value) || 0)),
    };
  }
  if (state.mode === 'svg') return { kind: 'svg', svg: state.svg?.id };
  return { kind: 'text' };
}

async function uploadSvg(file) {
  try {
    const u = await busy('Reading the SVG…', () => uploadFile(file));
    if (u.kind !== 'svg') throw new Error(`That file is a ${u.kind}, not an SVG.`);
    state.svg = u;
    const img = $('#svg-preview');
    img.src = `/api/uploads/${u.id}`;
    img.hidden = false;
    $('#svg-info').textContent = `${u.name} — ${u.frames} path${u.frames === 1 ? '' : 's'}, ${u.width}×${u.height}`;
    $('#svg-warnings').replaceChildren(...(u.warnings || []).map((w) => h('li', {}, w)));
    if (state.preview) { setDirty(); schedulePreview(); }
  } catch (e) { fail(e); }
  $('#svg-file').value = '';
}

function textSettings() {
  return { text: $('#text').value, size: Number($('#size').value) || 96, align: $('#align').value };
}
function styleSettings() {
  return { color: $('#color').value, background: $('#transparent').checked ? 'transparent' : $('#background').value };
}
function drawStyle() {
  return { color: $('#color').value, background: $('#background').value, transparent: $('#transparent').checked };
}

// ---------- font and colour sample (Input view, before Generate) ----------

// The text as it will be shaped, in the chosen font and colours. The engine draws it (the
// pipeline's own shaping and rendering, bundled or uploaded fonts, see engine-worker.js);
// a system font, or no engine, is drawn by the browser's canvas, which says so.
const CSS_FAMILY = { 'bundled:inter': 'Inter, sans-serif', 'bundled:akronim': 'Akronim, cursive', 'bundled:noto-sans': '"Noto Sans", sans-serif' };
const fontBytes = new Map();
let sampleTimer = 0, sampleSeq = 0;
const sampleStats = (stats.sample = { drawn: 0 }); // how many samples were drawn (tests)
function scheduleSample(ms = 120) {
  clearTimeout(sampleTimer);
  sampleTimer = setTimeout(() => drawSample().catch((e) => {
    $('#font-sample').dataset.source = 'error';
    $('#font-sample-note').textContent = `No sample: ${e.message || e}`;
  }), ms);
}

function sampleText() {
  if (state.mode === 'wordcloud') {
    const words = $('#cloud-words').value.split(/[\s,]+/).filter((w) => w && !/^\d/.test(w)).slice(0, 4);
    return words.join(' ') || 'Word cloud';
  }
  const lines = ($('#text').value.trim() || 'Wakey').split('\n').slice(0, 3).map((l) => l.slice(0, 60));
  return lines.join('\n');
}

async function drawSample() {
  const box = $('#font-sample-box');
  box.hidden = state.mode === 'svg';
  if (box.hidden) return;
  const seq = ++sampleSeq;
  const spec = fontSpec(), text = sampleText();
  const color = state.mode === 'text' ? $('#color').value : '#1d1d1f';
  const bg = drawStyle();
  const label = $('#font').selectedOptions[0]?.textContent || spec;
  let img = null, failed = '';
  const w = engine.status === 'ready' ? engine.workers[0] : null;
  if (w && !spec.startsWith('system:')) {
    let fontData;
    if (spec.startsWith('upload:')) {
      const id = spec.slice(7);
      if (!fontBytes.has(id)) fontBytes.set(id, await (await fetch(`/api/uploads/${encodeURIComponent(id)}`)).arrayBuffer());
      fontData = fontBytes.get(id).slice(0);
    }
    const options = { text, size: 48, align: $('#align').value, color, background: 'transparent' };
    if (spec.startsWith('bundled:')) options.font = spec.slice(8);
    // A font the engine cannot read (or an engine gone) falls back to the browser's drawing.
    try { img = await engineCall(w, 'sample', { options, fontData }, fontData ? [fontData] : []); } catch (e) { failed = e.message || String(e); }
  }
  if (seq !== sampleSeq) return; // a newer sample is on its way
  const c = $('#font-sample');
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const cw = Math.max(40, Math.round((c.clientWidth || 520) * dpr)), ch = Math.round(96 * dpr);
  if (c.width !== cw || c.height !== ch) { c.width = cw; c.height = ch; }
  const ctx = c.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.clearRect(0, 0, cw, ch);
  c.classList.toggle('checker', bg.transparent);
  if (!bg.transparent) { ctx.fillStyle = bg.background; ctx.fillRect(0, 0, cw, ch); }
  const pad = 8 * dpr;
  if (img) {
    const src = new OffscreenCanvas(img.width, img.height);
    src.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(img.rgba.buffer ?? img.rgba), img.width, img.height), 0, 0);
    const k = Math.min((cw - 2 * pad) / img.width, (ch - 2 * pad) / img.height, 2 * dpr);
    ctx.imageSmoothingQuality = 'high';
    ctx.drawImage(src, (cw - k * img.width) / 2, (ch - k * img.height) / 2, k * img.width, k * img.height);
  } else {
    const family = spec.startsWith('system:') ? `"${spec.slice(7).replace(/"/g, '')}", sans-serif` : CSS_FAMILY[spec] || 'sans-serif';
    const lines = text.split('\n');
    let px = 40 * dpr;
    ctx.font = `${px}px ${family}`;
    const widest = Math.max(...lines.map((l) => ctx.measureText(l).width), 1);
    px = Math.min(px, (px * (cw - 2 * pad)) / widest, (ch - 2 * pad) / (1.2 * lines.length));
    ctx.font = `${px}px ${family}`;
    ctx.fillStyle = color;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    lines.forEach((l, i) => ctx.fillText(l, cw / 2, ch / 2 + (i - (lines.length - 1) / 2) * 1.2 * px));
  }
  c.dataset.source = img ? 'engine' : 'browser';
  c.dataset.font = spec;
  c.dataset.color = color;
  sampleStats.drawn++;
  const why = img ? '' : spec.startsWith('system:') ? ' · drawn by the browser with the system font'
    : failed ? ` · approximate: drawn by the browser (the engine could not: ${failed})` : ' · approximate: drawn by the browser (the preview engine is not loaded)';
  $('#font-sample-note').textContent = `${label}${state.mode === 'text' ? `, ${color}` : ' (the palette colours apply)'}${bg.transparent ? ', transparent' : `, on ${bg.background}`}${why}`;
}

let generating = false;
/** Generate: one job on the server tracks the GIF when its key points are not known yet
 * (or their count, placement or detector changed), deforms the text and saves the project
 * (over the open one, if any), with its percentage and Cancel in the busy pill; the saved
 * animation is then shown as it is, without running the pipeline again for a preview. */
async function generate() {
  // One Generate at a time: a double click or Ctrl+Enter meanwhile makes no second project.
  if (generating) return;
  if (!state.gif) return toast('Choose a driving GIF first.');
  if (state.mode === 'text' && !$('#text').value.trim()) return toast('Type some text to animate.');
  if (state.mode === 'wordcloud' && !$('#cloud-words').value.trim()) return toast('Paste some words for the cloud.');
  if (state.mode === 'svg' && !state.svg) return toast('Choose an SVG first.');
  generating = true;
  $('#generate').disabled = true;
  resetZoom();
  try {
    const n = Math.round(Number($('#nkeypoints').value) || 10);
    const rim = Number($('#kprim').value);
    const detector = $('#detector').value;
    const retrack = state.params.keypoints !== n || state.params.keypoint_rim !== rim;
    const track = !state.kp || state.kp.detector !== detector || (detector === 'tracker' && retrack);
    if (track) {
      state.params.keypoints = n;
      state.params.keypoint_rim = rim;
    }
    const started = performance.now();
    // Hand edits belong to the outline on screen: a new text, font or source drops them.
    const key = shapeKey();
    if (state.preview && state.shownKey !== key && state.offsets.some(Boolean)) {
      state.offsets = [];
      toast('The outline changed (text or densification), so the glyph point edits were cleared.', 'info');
    }
    const body = saveBody();
    // Tracked by the job, which keeps the tracker's doubt flags with the project itself.
    if (track) { delete body.keypoints; delete body.doubts; }
    loadImages();
    while (saving) await saving.catch(() => {});
    saving = busy('Generating…', () => runJob(body, 'Generating…'));
    let p;
    try { p = await saving; } finally { saving = null; }
    if (track) {
      state.kp = { file: p.project.keypoints, doubts: p.project.doubts || null, colors: p.colors, detector };
      state.undo = []; state.redo = [];
    }
    adoptSaved(p);
    state.preview = null; // the saved animation replaces whatever was shown
    showPreview({ ...savedPreview(p), computed: 'job' }, started, false);
    state.shownKey = key;
    storeThumb(p.id);
    warmEngine();
    $('#tab-correct').disabled = false; $('#tab-refine').disabled = false; $('#save').disabled = false;
    // A stale error goes; one raised while the job ran (a bad upload, say) stays.
    clearToast('error', started);
    show('correct');
  } catch (e) { fail(e); } finally {
    generating = false;
    $('#generate').disabled = !state.gif;
  }
}

/** After a job's project is on screen: the engine takes its outline (`POST /api/outline`,
 * no tracking or deforming), so that the first change is computed in the browser. */
let warming = null;
function warmEngine() {
  if (engine.status !== 'ready' || engine.ready || warming || !state.gif || !state.kp) return;
  const key = shapeKey();
  warming = postJson('/api/outline', requestBody())
    .then((r) => (r.outline && key === shapeKey() ? adoptEngine({ engine: { outline: r.outline } }, key) : null))
    .catch((e) => console.warn('wakey: the engine outline:', e.message || e))
    .finally(() => { warming = null; });
}

function loadImages() {
  const id = state.gif.id;
  if (state.images.gif === id) return;
  state.images = Array.from({ length: state.gif.frames }, (_, f) => {
    const img = new Image();
    img.onload = () => { if (f === state.frame) redraw(); };
    img.src = `/api/uploads/${id}/frames/${f}`;
    return img;
  });
  state.images.gif = id;
}

// ---------- preview: in the browser (WebAssembly) when it can, else on the server ----------

// The server shapes the text and tracks the GIF; its preview (`/api/preview?engine=1`) also
// sends the rest outline. From then on the wasm build of the same pipeline (/engine/, the
// `Preview` class of crates/wasm) deforms it again here for every slider move or key point
// edit, until the shape itself changes (text, font, size, source, GIF, detector). Without the
// engine (the server has no wasm build, or it fails) every preview goes to the server.
const engine = { status: 'loading', reason: '', workers: [], gifId: null, ready: false, key: null };
let engineSeq = 0;
const engineCalls = new Map();

/** One request to an engine worker (web/engine-worker.js). */
function engineCall(w, op, msg = {}, transfer = []) {
  return new Promise((ok, fail) => {
    const id = ++engineSeq;
    engineCalls.set(id, { ok, fail });
    w.worker.postMessage({ id, op, ...msg }, transfer);
  });
}

// Two workers where there are two cores: drafts are computed in parallel, so a new one need
// not wait for the last to finish (each worker holds its own copy of the GIF and outline).
async function loadEngine() {
  try {
    if (typeof WebAssembly !== 'object' || typeof Worker !== 'function') throw new Error('this browser has no WebAssembly or workers');
    const n = (navigator.hardwareConcurrency || 1) >= 2 ? 2 : 1;
    for (let i = 0; i < n; i++) {
      const w = { worker: new Worker('/engine-worker.js', { type: 'module' }), busy: false };
      w.worker.onmessage = ({ data }) => {
        const c = engineCalls.get(data.id);
        engineCalls.delete(data.id);
        if (data.ok) c?.ok(data.result);
        else c?.fail(Object.assign(new Error(data.error), { trap: data.trap }));
      };
      w.worker.onerror = (e) => {
        e.preventDefault?.();
        engineOff(new Error(e.message || 'the engine worker failed'));
      };
      engine.workers.push(w);
    }
    await Promise.all(engine.workers.map((w) => engineCall(w, 'load')));
    if (engine.status === 'loading') engine.status = 'ready';
  } catch (e) {
    engineOff(e);
  }
  scheduleSample(0);
  showLatency();
  // A preview that came back while the engine was still loading carried no outline for it
  // (it was asked without ?engine=1): ask once more, so the engine takes over from here.
  // A reopened project's saved animation needs none: the first change asks for it.
  if (engine.status === 'ready' && state.preview?.computed === 'server' && !engine.ready && !inflight && state.gif) previewNow().catch(fail);
  // A project a job just made (Generate) takes the outline without a preview.
  if (state.preview?.computed === 'job') warmEngine();
}

function engineOff(e) {
  engine.status = 'off';
  engine.reason = e?.message || String(e);
  engine.ready = false;
  for (const w of engine.workers) w.worker.terminate();
  engine.workers = [];
  for (const c of engineCalls.values()) c.fail(Object.assign(new Error(engine.reason), { trap: true }));
  engineCalls.clear();
  console.warn('wakey: previews on the server:', engine.reason);
}

/** What the engine's outline depends on: when it changes, the server shapes again. */
function shapeKey() {
  return JSON.stringify([state.gif?.id, textSettings(), fontSpec(), sourceSettings(), $('#detector').value]);
}

const engineUsable = () => engine.status === 'ready' && engine.ready && engine.key === shapeKey() && state.kp?.file && state.preview;

/** After a server preview: the engine takes its outline (and the GIF, fetched once). */
async function adoptEngine(p, key) {
  const outline = p.engine?.outline;
  delete p.engine;
  if (engine.status !== 'ready') return;
  engine.ready = false;
  if (!outline) return;
  try {
    const id = state.gif.id;
    let gif = null;
    if (engine.gifId !== id) {
      gif = await (await fetch(`/api/uploads/${encodeURIComponent(id)}`)).arrayBuffer();
      engine.gifId = null;
    }
    const json = JSON.stringify(outline);
    await Promise.all(engine.workers.map((w) => engineCall(w, 'adopt', { gif, outline: json })));
    engine.gifId = id;
    engine.key = key;
    engine.ready = true;
  } catch (e) { engineOff(e); }
}

let localRun = null, localDone = null, localPending = false, localSeq = 0, localShown = 0;

/** Computes previews in the engine while changes wait and a worker is free; resolves when
 * none is left. A result older than the one on screen is dropped. */
function runLocal() {
  localPending = true;
  if (!localRun) localRun = new Promise((ok) => { localDone = ok; });
  const run = localRun;
  pump();
  return run;
}

function pump() {
  while (localPending && engineUsable()) {
    const w = engine.workers.find((x) => !x.busy);
    if (!w) return;
    localPending = false;
    localOnce(w).catch(fail).finally(() => { w.busy = false; pump(); });
  }
  if (engine.workers.some((x) => x.busy)) return;
  // Nothing in flight: done, or the engine went away and the server takes what is waiting.
  const done = localDone;
  localRun = null; localDone = null;
  if (localPending) { localPending = false; previewNow().catch(fail).finally(() => done?.()); } else done?.();
}

/** One preview in the browser: the frame on screen alone for a draft, else every frame. */
async function localOnce(w) {
  w.busy = true;
  const seq = ++localSeq;
  const started = pendingSince ?? performance.now();
  const draft = wantDraft;
  pendingSince = null; pending = false;
  const key = engine.key, base = state.preview, frame = state.frame;
  const params = { ...state.params }, keypoints = JSON.stringify(state.kp.file);
  let r;
  try {
    r = await engineCall(w, 'deform', { params, keypoints, frames: draft ? [frame] : null });
    // A draft that changed the outline (densification) cannot be mixed with the shown frames.
    if (r.frames.length < base.frames.length && r.pointCount !== base.outline.points) {
      r = await engineCall(w, 'deform', { params: { ...params, smoothness: 0 }, keypoints, frames: null });
    }
  } catch (e) {
    if (!e.trap) throw e; // a setting out of range: the user's to fix, shown as any error
    if (engine.status !== 'off') engineOff(e);
    localPending = true;
    return;
  }
  const now = state.preview;
  if (seq < localShown) return; // a newer one is on screen
  if (engine.key !== key || now.outline.points !== base.outline.points) return; // the shape changed meanwhile
  localShown = seq;
  let frames = r.points;
  if (r.frames.length < now.frames.length) {
    frames = now.frames.slice();
    r.frames.forEach((f, i) => { frames[f] = r.points[i]; });
  }
  showPreview({
    ...now,
    outline: { points: r.pointCount, contours: r.contours, parts: now.outline.parts },
    frames,
    bounds: r.bounds,
    params,
    timing_ms: { wasm: r.ms },
    computed: 'browser',
    computedFrames: r.frames,
  }, started, draft);
  state.shownKey = key;
}

// While a slider or a key point is being dragged, previews are drafts: in the browser the
// frame on screen alone, solved by itself (λ = 0); on the server every frame solved one by
// one (λ = 0). Releasing asks for the full-quality result.
function requestBody(draft = false) {
  return {
    gif: state.gif.id,
    text: textSettings(),
    font: fontSpec(),
    params: draft ? { ...state.params, smoothness: 0 } : { ...state.params },
    style: styleSettings(),
    keypoints: state.kp?.file,
    source: sourceSettings(),
    detector: $('#detector').value,
  };
}

let inflight = null, pending = false, pendingSince = null, wantDraft = false;

/** Asks for a new preview (a draft while dragging). In the browser, changes that arrive while
 * one is computed are coalesced into the next; on the server, while one is in flight.
 * `since`: when the change happened (an event's timeStamp), for the latency figures. */
function schedulePreview(draft = false, since = performance.now()) {
  wantDraft = draft;
  pendingSince ??= since;
  if (engineUsable() && !inflight) { runLocal().catch(fail); return; }
  if (inflight) { pending = true; return; }
  previewNow().catch(fail);
}

/** Calls `cb(t)` once the frame drawn now has been painted (the task after its rendering). */
function afterPaint(cb) {
  requestAnimationFrame(() => {
    const ch = new MessageChannel();
    ch.port1.onmessage = () => cb(performance.now());
    ch.port2.postMessage(0);
  });
}

async function previewNow() {
  if (engineUsable()) return runLocal();
  const started = pendingSince ?? performance.now();
  const draft = wantDraft;
  pendingSince = null; pending = false;
  const ctrl = new AbortController();
  inflight = ctrl;
  const key = shapeKey();
  try {
    const q = engine.status === 'ready' ? '?engine=1' : '';
    const p = await postJson(`/api/preview${q}`, requestBody(draft), { signal: ctrl.signal });
    if (inflight !== ctrl) return;
    p.computed = 'server';
    await adoptEngine(p, key);
    showPreview(p, started, draft);
    state.shownKey = key;
    // Asked while the engine was loading, so it carried no outline: ask again for one.
    if (!q && engine.status === 'ready' && !engine.ready) pending = true;
  } finally {
    if (inflight === ctrl) inflight = null;
    if (pending) { pending = false; schedulePreview(wantDraft); }
  }
}

function showPreview(p, started, draft) {
  const prev = state.preview, prevPoints = prev?.outline.points;
  // A draft of the same outline (a slider or key point being dragged) keeps the view, the
  // canvas size and the controls as they are: only the frame is drawn again. The full
  // preview after the drag frames the animation anew.
  const same = draft && prev?.view && prevPoints === p.outline.points && prev.frames.length === p.frames.length;
  state.preview = p;
  // What the canvases show: the server's bounds grown to every frame's points, so that no
  // frame of the animation (a second line that bobs down, say) is cut off at the edge.
  p.view = same ? prev.view : frameBounds(p);
  if (!same) state.off = offCurve(p.outline);
  if (prevPoints !== undefined && prevPoints !== p.outline.points && state.offsets.some(Boolean)) {
    state.offsets = [];
    toast('The outline changed (text or densification), so the glyph point edits were cleared.', 'info');
  }
  state.frame = Math.min(state.frame, p.frames.length - 1);
  clearToast('error', started);
  const t0 = performance.now();
  if (!same) { setupSliders(); layout(); }
  redraw();
  const drawn = performance.now();
  const entry = {
    roundtrip: drawn - started, server: p.timing_ms.server, deform: p.timing_ms.deform, wasm: p.timing_ms.wasm, draw: drawn - t0,
    draft, computed: p.computed, frames: p.computedFrames?.length ?? p.frames.length, painted: null,
  };
  stats.previews.push(entry);
  showLatency(entry);
  afterPaint((t) => { entry.painted = t - started; });
}

/** The status line: the last preview's time and where it was computed. */
function showLatency(e = stats.previews.at(-1)) {
  const el = $('#latency');
  const off = engine.status === 'off' ? ' · previews on the server (in-browser engine unavailable)' : '';
  el.dataset.engine = engine.status;
  el.title = engine.status === 'off' ? `The in-browser preview engine did not load: ${engine.reason}` : '';
  if (!e) { el.textContent = off.slice(3); return; }
  const what = e.draft ? 'Draft preview' : 'Preview';
  const n = state.preview ? `${state.preview.frames.length} frames, ${state.preview.outline.points} points` : '';
  if (e.computed === 'saved') { el.textContent = `Saved animation (${n}): shown as saved, computed again at the first change${off}`; return; }
  if (e.computed === 'job') { el.textContent = `Generated and saved: ${(e.roundtrip / 1000).toFixed(1)} s (a server job, ${n})${off}`; return; }
  el.textContent = e.computed === 'browser'
    ? `${what}: ${e.roundtrip.toFixed(0)} ms (in the browser, ${e.frames === 1 ? 'this frame' : n})`
    : `${what}: ${e.roundtrip.toFixed(0)} ms (server ${e.server.toFixed(0)} ms, ${n})${off}`;
}

/** Frame f's control points with the hand edits added. */
function framePoints(f) {
  const base = state.preview.frames[f];
  const o = state.offsets[f];
  if (!o) return base;
  const out = new Float64Array(base.length);
  for (let i = 0; i < base.length; i++) out[i] = base[i] + (o[i] || 0);
  return out;
}

function offsetList() {
  const list = [];
  state.offsets.forEach((o, frame) => {
    if (!o) return;
    for (let point = 0; point < o.length / 2; point++) {
      const dx = o[2 * point], dy = o[2 * point + 1];
      if (dx || dy) list.push({ frame, point, dx, dy });
    }
  });
  return list;
}

// ---------- drawing ----------

/** Sizes each canvas of the current view to the largest box of its aspect ratio that fits
 * the space its view leaves it (the views never scroll). */
function layout() {
  if (!state.preview || !state.gif) return;
  const b = state.preview.view;
  const aspect = (b[2] - b[0] + 32) / (b[3] - b[1] + 32);
  const fitTo = (canvas, a, fallback) => {
    const box = canvas.parentElement;
    const w = box.clientWidth || fallback, h = box.clientHeight || fallback / a;
    const cssW = Math.max(40, Math.min(w, h * a));
    canvas.style.width = `${Math.floor(cssW)}px`;
    canvas.style.height = `${Math.floor(cssW / a)}px`;
    sizeCanvas(canvas, a, cssW);
  };
  if (state.view === 'correct') {
    fitTo($('#kp-canvas'), state.gif.width / state.gif.height, 480);
    fitTo($('#out-canvas-c'), aspect, 480);
  } else if (state.view === 'refine') {
    fitTo($('#out-canvas'), aspect, 720);
  }
}

let drawT = { kp: null, out: null };
function redraw() {
  if (!state.preview) return;
  const f = state.frame;
  // Only what changed is written: the same text or value set again still costs a style and
  // layout pass, on every frame of a drag.
  const label = `${f + 1} / ${state.preview.frames.length}`, play = state.playing ? '❚❚' : '▶';
  for (const s of $$('.frame-slider')) if (Number(s.value) !== f) s.value = f;
  for (const l of $$('.frame-label')) if (l.textContent !== label) l.textContent = label;
  for (const b of $$('.play-btn')) if (b.textContent !== play) b.textContent = play;
  const pts = framePoints(f);
  if (state.view === 'correct') {
    drawT.kp = drawKeypoints($('#kp-canvas'), state.gif, state.kp, f, {
      images: state.images, showGif: $('#show-gif').checked, colors: state.kp.colors, isolated: state.isolated, active: drag?.k,
    });
    drawOutput($('#out-canvas-c'), state.preview, pts, drawStyle());
    showDoubts(f);
  } else if (state.view === 'refine') {
    const t0 = performance.now();
    drawT.out = drawOutput($('#out-canvas'), state.preview, pts, drawStyle(), {
      points: $('#show-points').checked, off: state.off, active: drag?.j, zoom: state.zoom, pointer: state.pointer,
    });
    const zl = $('#zoom-label'), zoom = `${Math.round(state.zoom.z * 100)}%`;
    if (zl.textContent !== zoom) zl.textContent = zoom;
    stats.draws?.push(performance.now() - t0);
  }
  $$('.undo-btn').forEach((b) => { if (b.disabled !== !state.undo.length) b.disabled = !state.undo.length; });
  $$('.redo-btn').forEach((b) => { if (b.disabled !== !state.redo.length) b.disabled = !state.redo.length; });
}

/** The key point caption: this frame's doubtful key points and why, else the hint. */
const KP_HINT = 'GIF and key points — drag a point to correct it';
function showDoubts(f) {
  const cap = $('#kp-caption');
  const doubts = state.kp.file.keypoints[f].map((_, k) => doubtOf(state.kp, f, k)).map((d, k) => d && { k, d, t: doubtText(d) }).filter(Boolean);
  const text = doubts.length ? `⚠ ${doubts.map((x) => `${x.k + 1}: ${x.t.short}`).join(' · ')}` : KP_HINT;
  const title = doubts.map((x) => `Key point ${x.k + 1} — ${x.t.long}`).join('\n');
  if (cap.textContent !== text) cap.textContent = text;
  if (cap.title !== title) cap.title = title;
  cap.classList.toggle('warn', doubts.length > 0);
}

function setupSliders() {
  const n = state.preview.frames.length;
  for (const s of $$('.frame-slider')) s.max = n - 1;
  renderTrackButtons();
}

function renderTrackButtons() {
  const box = $('#track-buttons');
  if (!state.kp) return;
  const n = state.kp.file.keypoints[0].length;
  box.replaceChildren();
  for (let k = 0; k < n; k++) {
    const why = {};
    state.kp.file.keypoints.forEach((_, f) => { const d = doubtOf(state.kp, f, k); if (d) (why[d.reason] ??= []).push(f + 1); });
    const doubtful = Object.keys(why).length > 0;
    const cls = ['chip', state.isolated === k ? 'isolated' : '', state.isolated != null && state.isolated !== k ? 'dimmed' : '', doubtful ? 'warn' : ''];
    const frames = (l) => (l.length > 6 ? `${l.slice(0, 6).join(', ')}… (${l.length} frames)` : l.join(', '));
    const reasons = Object.entries(why).map(([r, l]) => `${r === 'ambiguous' ? 'ambiguous match' : 'low confidence'} on frame${l.length > 1 ? 's' : ''} ${frames(l)}`);
    const dot = h('span', { class: 'dot' });
    dot.style.background = state.kp.colors[k];
    box.append(h('button', {
      class: cls.join(' '), title: doubtful ? `Isolate this trajectory. Doubtful: ${reasons.join('; ')}` : 'Isolate this trajectory',
      onclick: () => { state.isolated = state.isolated === k ? null : k; renderTrackButtons(); redraw(); },
    }, dot, `${k + 1}`));
  }
}

// ---------- playback ----------

let playT = 0, lastTs = 0;
function tick(ts) {
  if (!state.playing || !state.preview) return;
  if (lastTs) playT += ts - lastTs;
  lastTs = ts;
  const d = state.preview.delays_ms[state.frame] || 100;
  if (playT >= d) { playT -= d; state.frame = (state.frame + 1) % state.preview.frames.length; redraw(); }
  requestAnimationFrame(tick);
}
function togglePlay(on = !state.playing) {
  state.playing = on;
  lastTs = 0; playT = 0;
  if (on) requestAnimationFrame(tick);
  redraw();
}
function step(d) {
  if (!state.preview) return;
  togglePlay(false);
  const n = state.preview.frames.length;
  state.frame = (state.frame + d + n) % n;
  redraw();
}

// ---------- edits, propagation, undo ----------

function snapshot() {
  return {
    kp: state.kp.file.keypoints.map((fr) => fr.map((p) => [p[0], p[1]])),
    offsets: state.offsets.map((o) => (o ? Float64Array.from(o) : null)),
  };
}
function restore(s) {
  const kpChanged = JSON.stringify(s.kp) !== JSON.stringify(state.kp.file.keypoints);
  state.kp.file.keypoints = s.kp;
  state.offsets = s.offsets;
  setDirty();
  if (kpChanged) schedulePreview();
  redraw();
}
function pushUndo() { state.undo.push(snapshot()); if (state.undo.length > 200) state.undo.shift(); state.redo = []; }
function undo() { if (!state.undo.length) return; state.redo.push(snapshot()); restore(state.undo.pop()); }
function redo() { if (!state.redo.length) return; state.undo.push(snapshot()); restore(state.redo.pop()); }

const spread = () => Number($('.spread').value);

/** Whether the animation loops, for spreading edits across the wrap: the `looping` setting,
 * or, on auto, whether the step from the last frame's key points back to the first is no
 * bigger than twice the typical step between frames (the motion closes on itself). */
function loops() {
  const l = state.params.looping;
  if (l === true || l === false) return l;
  const fr = state.kp?.file.keypoints;
  if (!fr || fr.length < 3) return false;
  const step = (a, b) => a.reduce((sum, p, k) => sum + Math.hypot(p[0] - b[k][0], p[1] - b[k][1]), 0) / a.length;
  const steps = fr.slice(1).map((f, i) => step(f, fr[i])).sort((a, b) => a - b);
  return step(fr[0], fr[fr.length - 1]) <= 2 * steps[Math.floor(steps.length / 2)] + 1e-9;
}

/** Frames between g and f: around the wrap too when the animation loops. */
function frameDistance(g, f, n, looped) {
  const d = Math.abs(g - f);
  return looped ? Math.min(d, n - d) : d;
}
let drag = null;

function kpPointerDown(ev) {
  if (!state.kp || !drawT.kp) return;
  const c = ev.currentTarget;
  const [cx, cy] = eventPos(c, ev);
  const fr = state.kp.file.keypoints[state.frame];
  let best = -1, bestD = 14 * (window.devicePixelRatio || 1);
  fr.forEach((p, k) => {
    if (state.isolated != null && state.isolated !== k) return;
    const [x, y] = drawT.kp.to(p[0], p[1]);
    const d = Math.hypot(x - cx, y - cy);
    if (d < bestD) { bestD = d; best = k; }
  });
  if (best < 0) return;
  togglePlay(false);
  pushUndo();
  drag = { kind: 'kp', k: best, start: drawT.kp.from(cx, cy), base: snapshot().kp, f: state.frame, loops: loops() };
  c.setPointerCapture(ev.pointerId);
}

function kpPointerMove(ev) {
  if (drag?.kind !== 'kp') return;
  const [cx, cy] = eventPos(ev.currentTarget, ev);
  const [x, y] = drawT.kp.from(cx, cy);
  const dx = x - drag.start[0], dy = y - drag.start[1];
  const { width, height } = state.gif;
  const n = drag.base.length, r = spread();
  for (let g = 0; g < n; g++) {
    const w = falloff(frameDistance(g, drag.f, n, drag.loops), r);
    const b = drag.base[g][drag.k];
    state.kp.file.keypoints[g][drag.k] = w
      ? [Math.min(Math.max(b[0] + w * dx, 0), width), Math.min(Math.max(b[1] + w * dy, 0), height)]
      : [b[0], b[1]];
  }
  setDirty();
  redraw();
  schedulePreview(true);
}

// Refinement canvas: zoom (wheel, +/−, Fit) and pan (drag on empty canvas, or Space+drag).
let spaceHeld = false, spacePanned = false, hoverFrame = 0;

function zoomAt(factor, cx, cy) {
  const c = $('#out-canvas'), zm = state.zoom;
  cx ??= c.width / 2; cy ??= c.height / 2;
  const z = Math.min(MAX_ZOOM, Math.max(1, zm.z * factor));
  if (z === 1) { state.zoom = { z: 1, px: 0, py: 0 }; } else {
    // The data point under (cx, cy) stays there.
    state.zoom = { z, px: cx - (cx - zm.px) * (z / zm.z), py: cy - (cy - zm.py) * (z / zm.z) };
  }
  redraw();
}
function resetZoom() { state.zoom = { z: 1, px: 0, py: 0 }; }

/** Redraws once per animation frame at most (pointer moves reveal nearby points). */
function redrawSoon() {
  if (hoverFrame) return;
  hoverFrame = requestAnimationFrame(() => { hoverFrame = 0; redraw(); });
}

function outPointerDown(ev) {
  if (!state.preview || !drawT.out) return;
  const c = ev.currentTarget;
  const [cx, cy] = eventPos(c, ev);
  state.pointer = [cx, cy];
  let best = -1;
  if ($('#show-points').checked && !spaceHeld) {
    // Only the points on show can be grabbed, the nearest within the grab radius.
    const t = drawT.out;
    const pts = framePoints(state.frame);
    const shown = t.shown || new Uint8Array(0);
    let bestD = grabRadius(t);
    // A press reveals the off-curve points near it: those count too.
    const near = drawOutputShown(pts, [cx, cy]);
    for (let j = 0; j < state.preview.outline.points; j++) {
      if (!shown[j] && !near[j]) continue;
      const [x, y] = t.to(pts[2 * j], pts[2 * j + 1]);
      const d = Math.hypot(x - cx, y - cy);
      if (d < bestD) { bestD = d; best = j; }
    }
  }
  if (best < 0) {
    // Empty canvas (or Space held): pan.
    drag = { kind: 'pan', start: [cx, cy], px: state.zoom.px, py: state.zoom.py };
    if (spaceHeld) spacePanned = true;
    c.classList.add('panning');
    c.setPointerCapture(ev.pointerId);
    return;
  }
  const pts = framePoints(state.frame);
  togglePlay(false);
  pushUndo();
  // Points that coincide with the grabbed one (a contour's closing point) move with it.
  const group = [];
  for (let j = 0; j < state.preview.outline.points; j++) {
    if (Math.hypot(pts[2 * j] - pts[2 * best], pts[2 * j + 1] - pts[2 * best + 1]) < 1e-3) group.push(j);
  }
  drag = { kind: 'cp', j: best, group, start: drawT.out.from(cx, cy), base: snapshot().offsets, f: state.frame, loops: loops() };
  c.setPointerCapture(ev.pointerId);
}

/** The points a pointer at `p` would show (without drawing). */
function drawOutputShown(pts, p) {
  return shownPoints($('#out-canvas'), state.preview.outline, pts, drawT.out, state.off, p);
}

function outPointerMove(ev) {
  const [cx, cy] = eventPos(ev.currentTarget, ev);
  state.pointer = [cx, cy];
  if (drag?.kind === 'pan') {
    state.zoom = { ...state.zoom, px: drag.px + cx - drag.start[0], py: drag.py + cy - drag.start[1] };
    if (spaceHeld) spacePanned = true;
    redrawSoon();
    return;
  }
  if (drag?.kind !== 'cp') {
    if ($('#show-points').checked && state.zoom.z < ALL_POINTS_ZOOM && !state.playing) redrawSoon();
    return;
  }
  const [x, y] = drawT.out.from(cx, cy);
  const dx = x - drag.start[0], dy = y - drag.start[1];
  const n = state.preview.frames.length, m = state.preview.outline.points, r = spread();
  for (let g = 0; g < n; g++) {
    const w = falloff(frameDistance(g, drag.f, n, drag.loops), r);
    const base = drag.base[g];
    if (!w && !base) { state.offsets[g] = null; continue; }
    const o = base ? Float64Array.from(base) : new Float64Array(2 * m);
    for (const j of drag.group) { o[2 * j] += w * dx; o[2 * j + 1] += w * dy; }
    state.offsets[g] = o;
  }
  setDirty();
  redraw();
}

function outPointerLeave() {
  if (drag) return;
  state.pointer = null;
  if ($('#show-points').checked) redrawSoon();
}

function outWheel(ev) {
  if (!state.preview) return;
  ev.preventDefault();
  const [cx, cy] = eventPos(ev.currentTarget, ev);
  // A wheel notch (100 px) zooms by about 1.25×; trackpads send smaller steps.
  const dy = ev.deltaMode === 1 ? ev.deltaY * 33 : ev.deltaY;
  zoomAt(Math.exp(-dy * 0.00223), cx, cy);
}

function pointerUp(ev) {
  if (!drag) return;
  const wasKp = drag.kind === 'kp';
  if (drag.kind === 'pan') ev?.currentTarget?.classList.remove('panning');
  drag = null;
  if (wasKp) schedulePreview(false);
  redraw();
}

// ---------- refinement controls ----------

// What moving a slider does to the result, added to the schema's description in its tooltip.
const SLIDER_HINTS = {
  alpha: 'Higher keeps each glyph closer to its own shape (stiffer, more legible, less motion); lower lets the glyphs follow the character more freely.',
  e: 'Higher makes each control point follow only its nearest key points (local, livelier motion); lower blends more key points (smoother, more uniform motion).',
  neighbors: 'More neighbours tie each control point to more of its glyph: the glyph moves more as one piece.',
  amplitude: 'Below 1 damps the motion, above 1 exaggerates it.',
  densify: 'Lower values add more control points on long straight edges, so they can bend; off keeps the font\'s own points.',
  smoothness: 'Higher smooths the motion over time (less jitter); 0 solves every frame on its own.',
  max_distortion: 'Lower keeps glyphs closer to their shape on every frame; raise it (or 0 = off) if the text looks too stiff.',
  max_glyph_scale: 'How much larger or smaller than the others one glyph may become.',
  max_glyph_offset: 'How far one glyph may drift from the line; lower keeps letters such as the o in "robot" on the line.',
  max_glyph_turn: 'How far one glyph may turn; lower keeps letters upright.',
  min_glyph_gap: 'Higher keeps more space between neighbouring letters so they never touch.',
  max_glyph_lean: 'How far a glyph may lean, in degrees; lower keeps letters upright.',
};

/** Reads the schema and builds the sliders of the Refine view from it. */
async function loadSchema() {
  SCHEMA = (await api('/api/params')).params;
  DEFAULT_PARAMS = Object.fromEntries(SCHEMA.filter((p) => p.group === 'deformation' || p.group === 'guards').map((p) => [p.name, p.default]));
  const tracker = Object.fromEntries(SCHEMA.filter((p) => p.group === 'tracker' && p.name !== 'gif_background').map((p) => [p.name, p.default]));
  state.params = { ...tracker, ...DEFAULT_PARAMS };
  SLIDERS = SCHEMA.filter((p) => p.slider).map((p) => p.name);
  OFF_AT_ZERO = new Set(SCHEMA.filter((p) => p.slider && p.off === 0 && p.slider.min === 0).map((p) => p.name));
  for (const p of SCHEMA.filter((q) => q.slider)) {
    const box = $(`#${p.group}-sliders`);
    if (!box) continue;
    const tip = [p.help, SLIDER_HINTS[p.name]].filter(Boolean).join(' ');
    const label = h('label', { for: p.name, title: tip }, p.slider.label);
    const input = h('input', { id: p.name, type: 'range', min: p.slider.min, max: p.slider.max, step: p.slider.step, title: tip });
    box.append(h('div', { class: 'slider', title: tip }, label, input, h('output')));
  }
}

function syncControls() {
  for (const id of SLIDERS) {
    const el = $(`#${id}`);
    el.value = state.params[id];
    el.nextElementSibling.textContent = OFF_AT_ZERO.has(id) && !Number(el.value) ? 'off' : el.value;
  }
  $('#mode').value = state.params.mode;
  $('#couple').checked = !!state.params.couple_glyphs;
}

// A project made elsewhere (`wakey animate --keypoint-rim 0.3`) may use a placement the
// menu does not list: it is added, so that re-tracking keeps it.
function setPlacement(rim) {
  const sel = $('#kprim');
  if (![...sel.options].some((o) => Number(o.value) === rim)) sel.append(h('option', { value: String(rim) }, `rim share ${rim}`));
  sel.value = [...sel.options].find((o) => Number(o.value) === rim).value;
}

// ---------- projects ----------

/** A title when the field is empty: the text (the server's choice), else the SVG's file
 * name or the cloud's first words. */
function defaultTitle() {
  if (state.mode === 'svg' && state.svg) return (state.svg.name || 'SVG').replace(/\.svg$/i, '') || 'SVG';
  if (state.mode === 'wordcloud') {
    const words = $('#cloud-words').value.split(/[\s,]+/).filter((w) => w && !/^\d/.test(w)).slice(0, 3);
    return words.length ? `Word cloud: ${words.join(' ')}` : 'Word cloud';
  }
  return undefined;
}

let saving = null;
async function save(quiet = false) {
  if (!state.gif || !state.kp) return;
  // One save at a time: a second waits for the first (autosave and Ctrl+S may meet).
  while (saving) await saving.catch(() => {});
  saving = saveNow(quiet);
  try { return await saving; } finally { saving = null; }
}
/** What a save sends: the settings, the key points and the tracker's doubt flags for them
 * (kept with the project, so that reopening it shows them), the hand edits and the title. */
function saveBody() {
  return {
    ...requestBody(), doubts: state.kp?.doubts || undefined, point_offsets: offsetList(),
    title: $('#title').value.trim() || defaultTitle(),
  };
}
async function saveNow(quiet) {
  const body = saveBody();
  // An autosave of an open project runs without the pill; a new project and Save show it.
  const p = quiet && state.projectId ? await runJob(body, null) : await busy('Saving…', () => runJob(body, 'Saving…'));
  adoptSaved(p);
  storeThumb(p.id);
  if (!quiet) toast('Saved.', 'info');
  return p;
}

/** The app's state after project `p` was saved: its id, title, address, nothing unsaved. */
function adoptSaved(p) {
  state.projectId = p.id;
  $('#title').value = p.title;
  history.replaceState(null, '', `#project=${p.id}`);
  setDirty(false);
}

// Projects are made and saved through the server's job queue (POST /api/jobs, with
// "project": id to save over the open one; docs/webapp.md): the busy pill shows the job's
// percentage and stage from the server, and its Cancel button cancels the job (the server
// stops it between frames and saves nothing).
const JOB_POLL_MS = 150;
/** " · about N s left", from the rate the running job's progress has moved at so far. */
function eta(job) {
  if (job.state !== 'running') { eta.since = null; return ''; }
  const now = performance.now();
  if (!eta.since || eta.id !== job.id) Object.assign(eta, { id: job.id, since: now, from: job.progress });
  const done = job.progress - eta.from;
  const secs = now - eta.since;
  if (done < 5 || secs < 500) return '';
  const left = Math.ceil(((100 - job.progress) * secs) / done / 1000);
  return ` · about ${left} s left`;
}
/** Runs `body` as a job (over the open project, if any) and answers the saved project.
 * `label`: the busy pill's text before the percentage, or null for no pill (an autosave). */
async function runJob(body, label) {
  let job = await postJson('/api/jobs', state.projectId ? { ...body, project: state.projectId } : body);
  if (label === null) {
    while (job.state === 'queued' || job.state === 'running') {
      await new Promise((r) => setTimeout(r, JOB_POLL_MS));
      job = await api(`/api/jobs/${job.id}`);
    }
    if (job.state === 'done') return await api(`/api/projects/${job.project}`);
    throw new ApiError(422, 'job_failed', job.error || 'The server could not save the project.');
  }
  const cancel = $('#busy-cancel');
  const onCancel = () => {
    cancel.disabled = true;
    $('#busy-text').textContent = 'Cancelling…';
    api(`/api/jobs/${job.id}`, { method: 'DELETE' }).catch(fail);
  };
  cancel.disabled = false;
  cancel.hidden = false;
  cancel.addEventListener('click', onCancel);
  try {
    for (;;) {
      if (job.state === 'done') return await api(`/api/projects/${job.project}`);
      if (job.state === 'failed') throw new ApiError(422, 'job_failed', job.error || 'The server could not make the project.');
      if (job.state === 'cancelled') {
        toast('Cancelled: the project was not saved.', 'info');
        const e = new Error('cancelled');
        e.name = 'AbortError';
        throw e;
      }
      if (!cancel.disabled) {
        const stage = job.state === 'queued' ? 'queued' : job.stage;
        $('#busy-text').textContent = `${label} ${Math.floor(job.progress)} %${stage ? ` · ${stage}` : ''}${eta(job)}`;
      }
      stats.jobProgress = [...(stats.jobProgress || []), job.progress];
      stats.jobStages = [...(stats.jobStages || []), job.state === 'queued' ? 'queued' : job.stage];
      await new Promise((r) => setTimeout(r, JOB_POLL_MS));
      job = await api(`/api/jobs/${job.id}`);
    }
  } finally {
    cancel.removeEventListener('click', onCancel);
    cancel.hidden = true;
  }
}

async function openProject(id) {
  const p = await busy('Opening…', () => api(`/api/projects/${encodeURIComponent(id)}`));
  const pr = p.project;
  state.projectId = p.id;
  resetZoom();
  $('#title').value = p.title;
  $('#text').value = pr.text.text;
  $('#size').value = pr.text.size;
  $('#align').value = pr.text.align;
  await loadFonts();
  const src = pr.font.source;
  const source = pr.source || { kind: 'text' };
  if (source.kind === 'wordcloud') {
    $('#cloud-words').value = source.words;
    $('#cloud-csv').checked = !!source.csv;
    $('#cloud-palette').value = source.palette;
    $('#cloud-aspect').value = source.aspect;
    $('#cloud-deform').checked = !!source.deform_glyphs;
    $('#cloud-seed').value = source.seed;
  } else if (source.kind === 'svg') {
    state.svg = { id: source.svg, name: src.slice(4) };
    $('#svg-preview').src = `/api/uploads/${source.svg}`;
    $('#svg-preview').hidden = false;
    $('#svg-info').textContent = state.svg.name;
  }
  setMode(source.kind);
  if (source.kind === 'svg') { /* an SVG has no font; keep the selection */ }
  else if (src.startsWith('system:')) { $('#font').value = 'system'; $('#system-font').value = src.slice(7); }
  else $('#font').value = src;
  $('#system-font-row').hidden = $('#font').value !== 'system';
  $('#color').value = toHex(pr.style.color, '#1d1d1f');
  $('#transparent').checked = pr.style.background === 'transparent';
  if (pr.style.background !== 'transparent') $('#background').value = toHex(pr.style.background, '#ffffff');
  const { keypoints, ...rest } = pr.params;
  state.params = { ...state.params, ...rest, keypoints };
  $('#nkeypoints').value = keypoints;
  setPlacement(state.params.keypoint_rim ?? 0.2);
  syncControls();
  selectGif({ id: p.gif, name: pr.gif.name || 'GIF', width: pr.gif.width, height: pr.gif.height, frames: pr.gif.frames });
  state.kp = { file: pr.keypoints, doubts: pr.doubts || null, colors: p.colors };
  state.undo = []; state.redo = [];
  loadImages();
  // The saved animation is shown as it is: the pipeline runs again only when something
  // that needs it changes (a slider, a key point, the text...).
  const shown = performance.now();
  state.offsets = [];
  state.preview = null; // another project's preview: nothing of it carries over
  showPreview(savedPreview(p), shown, false);
  state.shownKey = shapeKey();
  const m = state.preview.outline.points;
  for (const o of pr.point_offsets || []) {
    state.offsets[o.frame] ??= new Float64Array(2 * m);
    state.offsets[o.frame][2 * o.point] += o.dx;
    state.offsets[o.frame][2 * o.point + 1] += o.dy;
  }
  setDirty(false);
  $('#tab-correct').disabled = false; $('#tab-refine').disabled = false; $('#save').disabled = false;
  scheduleSample(0);
  show('correct');
}

/** Opens project `id`, first saving the open one if it has unsaved edits; if that save
 * fails, asks before dropping them. */
async function switchProject(id) {
  if (state.dirty && state.kp && String(id) !== String(state.projectId)) {
    clearTimeout(autosaveTimer);
    try {
      await busy('Saving…', () => save(true));
      toast(`Saved "${$('#title').value}" before opening the other project.`, 'info');
    } catch (e) {
      if (!confirm(`Your edits could not be saved (${e.message || e}). Open the other project and lose them?`)) return;
    }
  }
  await openProject(id);
}

const VERB_LETTERS = { Move: 'M', Line: 'L', Quad: 'Q', Cubic: 'C', Close: 'Z' };
const cssOf = (c) => (c ? `rgba(${c[0]},${c[1]},${c[2]},${Math.round((c[3] / 255) * 100) / 100})` : null);

/** The animation a saved project holds (`project.animation`), in the shape of a server
 * preview: the outline's topology and parts, and each frame's control points with the hand
 * edits (`point_offsets`) taken off again, as the app adds them itself. */
function savedPreview(p) {
  const pr = p.project, a = pr.animation, o = a.outline;
  const frames = a.frames.map((f) => f.flatMap((q) => [q.x, q.y]));
  for (const e of pr.point_offsets || []) {
    const f = frames[e.frame];
    if (!f || 2 * e.point + 1 >= f.length) continue;
    f[2 * e.point] -= e.dx;
    f[2 * e.point + 1] -= e.dy;
  }
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const pts of [o.points.flatMap((q) => [q.x, q.y]), ...frames]) {
    for (let i = 0; i + 1 < pts.length; i += 2) {
      x0 = Math.min(x0, pts[i]); x1 = Math.max(x1, pts[i]);
      y0 = Math.min(y0, pts[i + 1]); y1 = Math.max(y1, pts[i + 1]);
    }
  }
  if (!(x1 >= x0)) { x0 = y0 = 0; x1 = y1 = 1; }
  return {
    outline: {
      points: o.points.length,
      contours: o.contours.map((c) => ({ part: c.part, verbs: c.verbs.map((v) => VERB_LETTERS[v]).join(''), first: c.first_point, count: c.point_count })),
      parts: o.parts.map((q) => ({
        text: q.text, line: q.line, fill: cssOf(q.fill), filled: q.filled ?? true, fill_rule: q.fill_rule || 'nonzero',
        stroke: q.stroke ? { color: cssOf(q.stroke.color), width: q.stroke.width, join: q.stroke.join || 'miter', cap: q.stroke.cap || 'butt', miter_limit: q.stroke.miter_limit } : null,
      })),
    },
    frames,
    delays_ms: a.delays_ms,
    bounds: [x0, y0, x1, y1],
    font: pr.font,
    gif: { width: pr.gif.width, height: pr.gif.height, frames: pr.gif.frames },
    params: pr.params,
    timing_ms: {},
    computed: 'saved',
  };
}

function toHex(c, fallback) { return /^#[0-9a-f]{6}$/i.test(c) ? c : fallback; }

// Thumbnails: the server's project store takes no image (its request has no such field and
// drops unknown ones), so each browser keeps a small picture of the projects it saved, in
// localStorage under wakey.thumb.<id>: the middle frame, 96×64, as a WebP data URL.
const THUMB_W = 96, THUMB_H = 64;
function thumbKey(id) { return `wakey.thumb.${id}`; }
function thumbnail() {
  if (!state.preview) return null;
  const c = document.createElement('canvas');
  c.width = THUMB_W; c.height = THUMB_H;
  const f = Math.floor(state.preview.frames.length / 2);
  drawOutput(c, state.preview, framePoints(f), { ...drawStyle(), transparent: false, background: drawStyle().transparent ? '#ffffff' : drawStyle().background }, { margin: 4 });
  const url = c.toDataURL('image/webp', 0.8);
  return url.startsWith('data:image/webp') ? url : c.toDataURL('image/png');
}
function storeThumb(id, url = thumbnail()) {
  if (!url) return;
  try { localStorage.setItem(thumbKey(id), url); } catch { /* storage full or off: no thumbnail */ }
}
function thumbOf(id) { try { return localStorage.getItem(thumbKey(id)); } catch { return null; } }

/** Renames a project on the server (`PATCH`): the title alone, nothing is built again. */
async function renameProject(id, title) {
  title = title.trim();
  if (!title) return;
  const open = String(id) === String(state.projectId);
  if (open && state.dirty) {
    // The open project with unsaved edits: its title field is what saving sends.
    $('#title').value = title;
    await busy('Renaming…', () => save(true));
  } else {
    const p = await busy('Renaming…', () => api(`/api/projects/${encodeURIComponent(id)}`, {
      method: 'PATCH', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ title }),
    }));
    if (open) $('#title').value = p.title;
  }
  toast(`Renamed to "${title}".`, 'info');
}

/** Saves a copy of a project as stored, titled "… (copy)" (`POST …/copy`): nothing is built
 * again. The open project's unsaved edits are saved first. */
async function duplicateProject(id) {
  const open = String(id) === String(state.projectId);
  if (open && state.dirty) await busy('Saving…', () => save(true));
  const copy = await busy('Duplicating…', () => postJson(`/api/projects/${encodeURIComponent(id)}/copy`, {}));
  const t = thumbOf(id);
  if (t) storeThumb(copy.id, t);
  toast(`Saved a copy: "${copy.title}".`, 'info');
  return copy;
}

async function deleteProject(id, title) {
  if (!confirm(`Delete "${title}"? This cannot be undone.`)) return false;
  await api(`/api/projects/${encodeURIComponent(id)}`, { method: 'DELETE' });
  try { localStorage.removeItem(thumbKey(id)); } catch { /* nothing stored */ }
  if (String(id) === String(state.projectId)) {
    // What is on screen stays, as an unsaved new project: Save makes it again.
    state.projectId = null;
    history.replaceState(null, '', location.pathname);
    setDirty(true);
  }
  toast(`Deleted "${title}".`, 'info');
  return true;
}

/** One row of the list: thumbnail, title and date (opens it), and rename, duplicate, delete. */
function projectRow(p) {
  const thumb = thumbOf(p.id);
  const pic = thumb ? h('img', { class: 'thumb', src: thumb, alt: '' }) : h('span', { class: 'thumb none' }, (p.title || '?').slice(0, 1));
  const name = h('span', { class: 'name' }, p.title);
  const openBtn = h('button', {
    class: 'open', title: `Open "${p.title}"`,
    onclick: () => { $('#projects-panel').classList.add('hidden'); switchProject(p.id).catch(fail); },
  }, pic, h('span', { class: 'text' }, name, h('span', { class: 'when' }, new Date(p.updated_at).toLocaleString())));
  const li = h('li', {}, openBtn);
  li.dataset.id = p.id;
  const act = (label, title, fn) => h('button', { class: 'act', title, 'aria-label': title, onclick: (e) => { e.stopPropagation(); fn().catch(fail); } }, label);
  li.append(h('span', { class: 'acts' },
    act('Rename', 'Rename', async () => {
      const input = h('input', { class: 'rename', value: p.title, maxlength: '80', 'aria-label': 'New title' });
      openBtn.replaceWith(input);
      input.focus(); input.select();
      const done = async (ok) => {
        if (!input.isConnected) return;
        input.replaceWith(openBtn);
        if (ok && input.value.trim() && input.value.trim() !== p.title) { await renameProject(p.id, input.value); await listProjects(); }
      };
      input.addEventListener('keydown', (e) => {
        e.stopPropagation();
        if (e.key === 'Enter') done(true).catch(fail);
        else if (e.key === 'Escape') done(false);
      });
      input.addEventListener('blur', () => done(true).catch(fail));
    }),
    act('Duplicate', 'Duplicate', async () => { await duplicateProject(p.id); await listProjects(); }),
    act('Delete', 'Delete', async () => { if (await deleteProject(p.id, p.title)) await listProjects(); }),
  ));
  return li;
}

async function listProjects() {
  const { projects } = await api('/api/projects');
  const ul = $('#project-list');
  ul.replaceChildren();
  if (!projects.length) ul.append(h('li', { class: 'hint' }, 'No saved projects yet.'));
  for (const p of projects) ul.append(projectRow(p));
  $('#projects-panel').classList.remove('hidden');
}

async function download() {
  try {
    if (state.dirty || !state.projectId) await busy('Saving…', () => save(true));
    const v = $('#format').value;
    const preset = v.startsWith('preset:') ? v.slice(7) : null;
    const q = preset ? `preset=${encodeURIComponent(preset)}` : `format=${encodeURIComponent(v)}`;
    // Fetched rather than followed, so that a refusal (a sticker over its byte budget, no
    // ffmpeg) is shown here instead of as a failed download.
    const res = await busy(preset ? `Making the ${PRESET_NAMES[preset] || preset}… (searching the settings that fit)` : 'Exporting…',
      () => api(`/api/projects/${state.projectId}/export?${q}`, { raw: true }));
    const blob = await res.blob();
    const a = h('a', { href: URL.createObjectURL(blob), download: fileNameOf(res) || `wakey.${v}` });
    document.body.append(a); a.click(); a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 60_000);
  } catch (e) {
    if (e?.name === 'AbortError') return;
    console.error(e);
    toast(exportError(e));
  }
}

/** The file name of a download: the UTF-8 name (RFC 5987) if given, else the plain one. */
function fileNameOf(res) {
  const cd = res.headers.get('content-disposition') || '';
  const star = /filename\*=UTF-8''([^;]+)/i.exec(cd);
  if (star) { try { return decodeURIComponent(star[1]); } catch { /* the plain name */ } }
  return /filename="([^"]+)"/i.exec(cd)?.[1] || null;
}

const kb = (b) => (b >= 1e6 ? `${(b / 1e6).toFixed(2)} MB` : `${(b / 1e3).toFixed(1)} KB`);
/** An export error as a person reads it: a sticker over its budget says by how much. */
function exportError(e) {
  const m = /the (\S+) sticker cannot be made small enough: the smallest try was (\d+) bytes, (\d+) bytes over the budget of (\d+)/.exec(e?.message || '');
  if (!m) return e?.message || String(e);
  const name = m[1], [smallest, over, budget] = m.slice(2).map(Number);
  return `The ${PRESET_NAMES[name] || name} does not fit: its limit is ${kb(budget)}, and the smallest file the settings could make is ${kb(smallest)}, `
    + `${kb(over)} (${Math.ceil((100 * over) / budget)} %) over. Use shorter text, fewer words or a shorter animation, or pick another format.`;
}

/** The sticker presets (the schema's `preset` parameter): a name and the platform's rules,
 * read from the parameter's description ("telegram (.tgs, 512×512, ≤ 3 s, ≤ 64 KB)"). */
const PRESET_NAMES = {
  telegram: 'Telegram sticker', 'telegram-video': 'Telegram video sticker', whatsapp: 'WhatsApp sticker', discord: 'Discord sticker',
};
function presetRules() {
  const p = SCHEMA.find((q) => q.name === 'preset');
  if (!p) return [];
  return (p.choices || []).map((name) => {
    const i = p.help.indexOf(`${name} (`);
    const rules = i >= 0 ? p.help.slice(i + name.length + 2, p.help.indexOf(')', i)) : '';
    return { name, rules };
  });
}

/** What the format menu shows: a name people use and the file name's ending. */
const FORMAT_NAMES = {
  gif: 'GIF', svg: 'SVG (SMIL)', 'svg-css': 'SVG (CSS)', apng: 'APNG', webp: 'WebP', lottie: 'Lottie',
  dotlottie: 'dotLottie', frames: 'Frames', sprites: 'Sprite sheet', png: 'Contact sheet (PNG)',
  json: 'Project', mp4: 'MP4 video', webm: 'WebM video',
};
function formatLabel(f) {
  return `${FORMAT_NAMES[f.name] || f.name} (.${f.extension})`;
}

// ---------- wiring ----------

function wire() {
  for (const t of $$('.step')) t.addEventListener('click', () => show(t.dataset.view));
  for (const b of $$('[data-goto]')) b.addEventListener('click', () => show(b.dataset.goto));
  $('#gif-btn').addEventListener('click', () => $('#gif-file').click());
  $('#gif-file').addEventListener('change', (e) => uploadGif(e.target.files[0]));
  const drop = $('#drop');
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => { e.preventDefault(); drop.classList.remove('over'); uploadGif(e.dataTransfer.files[0]); });
  drop.addEventListener('click', (e) => { if (e.target === drop) $('#gif-file').click(); });
  document.addEventListener('paste', (e) => {
    const f = [...(e.clipboardData?.files || [])].find((x) => /^(image|video)\//.test(x.type));
    if (f) { e.preventDefault(); uploadGif(f); }
  });
  $('#font-upload-btn').addEventListener('click', () => $('#font-file').click());
  $('#font-file').addEventListener('change', async (e) => {
    try {
      const u = await busy('Uploading the font…', () => uploadFile(e.target.files[0]));
      if (u.kind !== 'font') throw new Error('That file is not a font.');
      await loadFonts();
      $('#font').value = `upload:${u.id}`;
      scheduleSample(0);
      toast(`Font "${u.family}" added.`, 'info');
    } catch (err) { fail(err); }
  });
  // FOMM's model fixes the number of key points.
  $('#detector').addEventListener('change', () => {
    const fomm = $('#detector').value === 'fomm';
    $('#nkeypoints').closest('label').hidden = fomm;
    $('#kprim').closest('label').hidden = fomm;
  });
  $('#font').addEventListener('change', () => { $('#system-font-row').hidden = $('#font').value !== 'system'; });
  // The font and colour sample follows every setting it shows.
  for (const id of ['text', 'size', 'align', 'font', 'system-font', 'color', 'background', 'transparent', 'cloud-words']) {
    $(`#${id}`).addEventListener('input', () => scheduleSample());
    $(`#${id}`).addEventListener('change', () => scheduleSample());
  }
  $('#generate').addEventListener('click', generate);
  for (const b of $$('#input-mode .seg')) b.addEventListener('click', () => {
    if (b.dataset.mode === state.mode) return;
    setMode(b.dataset.mode);
    scheduleSample(0);
    // Another kind of shape is another project: Generate saves it as a new one.
    state.projectId = null;
    $('#title').value = '';
    history.replaceState(null, '', location.pathname);
    state.offsets = [];
    if (state.preview && modeReady()) { setDirty(); schedulePreview(); }
  });
  $('#svg-btn').addEventListener('click', () => $('#svg-file').click());
  $('#svg-file').addEventListener('change', (e) => uploadSvg(e.target.files[0]));
  for (const id of ['cloud-words', 'cloud-csv', 'cloud-palette', 'cloud-aspect', 'cloud-deform', 'cloud-seed']) {
    $(`#${id}`).addEventListener('change', () => { if (state.preview && modeReady()) { setDirty(); schedulePreview(); } });
  }
  for (const id of ['text', 'size', 'align', 'font', 'system-font']) $(`#${id}`).addEventListener('change', () => { if (state.preview) { setDirty(); schedulePreview(); } });
  for (const id of ['color', 'background', 'transparent']) $(`#${id}`).addEventListener('input', () => { setDirty(); redraw(); });

  // The value is read before pausing: pausing redraws, which sets every frame slider to the
  // current frame and so would undo the scrub.
  for (const s of $$('.frame-slider')) s.addEventListener('input', () => { const f = Number(s.value); togglePlay(false); state.frame = f; redraw(); });
  for (const b of $$('.play-btn')) b.addEventListener('click', () => togglePlay());
  for (const s of $$('.spread')) s.addEventListener('input', () => {
    for (const o of $$('.spread')) o.value = s.value;
    for (const l of $$('.spread-label')) l.textContent = s.value;
  });
  for (const b of $$('.undo-btn')) b.addEventListener('click', undo);
  for (const b of $$('.redo-btn')) b.addEventListener('click', redo);
  $('#show-gif').addEventListener('change', redraw);
  $('#show-points').addEventListener('change', redraw);
  $('#show-all-tracks').addEventListener('click', () => { state.isolated = null; renderTrackButtons(); redraw(); });
  $('#next-suspicious').addEventListener('click', () => {
    const n = state.preview?.frames.length || 0;
    for (let d = 1; d <= n; d++) {
      const f = (state.frame + d) % n;
      const k = state.kp.file.keypoints[f].findIndex((_, k) => suspicious(state.kp, f, k));
      if (k >= 0) {
        togglePlay(false);
        state.frame = f; redraw();
        toast(`Frame ${f + 1}, key point ${k + 1}: ${doubtText(doubtOf(state.kp, f, k)).long}`, 'info');
        return;
      }
    }
    toast('No doubtful key points: the tracker found no match in doubt.', 'info');
  });

  const kc = $('#kp-canvas');
  kc.addEventListener('pointerdown', kpPointerDown);
  kc.addEventListener('pointermove', kpPointerMove);
  kc.addEventListener('pointerup', pointerUp);
  kc.addEventListener('pointercancel', pointerUp);
  const oc = $('#out-canvas');
  oc.addEventListener('pointerdown', outPointerDown);
  oc.addEventListener('pointermove', outPointerMove);
  oc.addEventListener('pointerup', pointerUp);
  oc.addEventListener('pointercancel', pointerUp);
  oc.addEventListener('pointerleave', outPointerLeave);
  oc.addEventListener('wheel', outWheel, { passive: false });
  $('#zoom-in').addEventListener('click', () => zoomAt(1.5));
  $('#zoom-out').addEventListener('click', () => zoomAt(1 / 1.5));
  $('#zoom-fit').addEventListener('click', () => { resetZoom(); redraw(); });

  for (const id of SLIDERS) {
    $(`#${id}`).addEventListener('input', (e) => {
      state.params[id] = Number(e.target.value);
      e.target.nextElementSibling.textContent = OFF_AT_ZERO.has(id) && !state.params[id] ? 'off' : e.target.value;
      setDirty();
      schedulePreview(true, e.timeStamp);
    });
    $(`#${id}`).addEventListener('change', (e) => schedulePreview(false, e.timeStamp));
  }
  $('#mode').addEventListener('change', (e) => { state.params.mode = e.target.value; setDirty(); schedulePreview(); });
  $('#couple').addEventListener('change', (e) => { state.params.couple_glyphs = e.target.checked; setDirty(); schedulePreview(); });
  $('#reset-params').addEventListener('click', () => { Object.assign(state.params, DEFAULT_PARAMS); syncControls(); setDirty(); schedulePreview(); });
  $('#save').addEventListener('click', () => busy('Saving…', () => save()).catch(fail));
  $('#title').addEventListener('input', () => setDirty());
  $('#download').addEventListener('click', download);
  $('#open-projects').addEventListener('click', () => listProjects().catch(fail));
  $('#close-projects').addEventListener('click', () => $('#projects-panel').classList.add('hidden'));
  window.addEventListener('resize', () => { layout(); redraw(); });
  // Leaving with edits that are not saved yet (autosave pending, or never saved) asks first.
  window.addEventListener('beforeunload', (e) => {
    if (!state.dirty || !state.kp) return;
    e.preventDefault();
    e.returnValue = '';
  });

  document.addEventListener('keydown', (e) => {
    // In text fields and on sliders, keys belong to the control (sliders step with arrows).
    const typing = /^(INPUT|TEXTAREA|SELECT)$/.test(document.activeElement?.tagName);
    const mod = e.ctrlKey || e.metaKey;
    if (mod && e.key === 'Enter') { e.preventDefault(); generate(); return; }
    if (mod && e.key.toLowerCase() === 's') { e.preventDefault(); if (state.kp) busy('Saving…', () => save()).catch(fail); return; }
    if (mod && e.key.toLowerCase() === 'z' && !(typing && document.activeElement.type !== 'range')) { e.preventDefault(); e.shiftKey ? redo() : undo(); return; }
    if (typing) return;
    if (mod && e.key.toLowerCase() === 'z') { e.preventDefault(); e.shiftKey ? redo() : undo(); return; }
    if (mod && e.key.toLowerCase() === 'y') { e.preventDefault(); redo(); return; }
    if (state.view === 'input') return;
    if (e.key === 'ArrowLeft') { e.preventDefault(); step(-1); }
    else if (e.key === 'ArrowRight') { e.preventDefault(); step(1); }
    else if (e.key === ' ') {
      // Space plays or pauses when it is let go, unless it was held to pan (Space+drag).
      e.preventDefault();
      if (!e.repeat) { spaceHeld = true; spacePanned = false; $('#out-canvas').classList.add('pan-ready'); }
    } else if (state.view === 'refine' && !mod && (e.key === '+' || e.key === '=')) { e.preventDefault(); zoomAt(1.5); }
    else if (state.view === 'refine' && !mod && e.key === '-') { e.preventDefault(); zoomAt(1 / 1.5); }
    else if (state.view === 'refine' && !mod && e.key === '0') { e.preventDefault(); resetZoom(); redraw(); }
  });
  document.addEventListener('keyup', (e) => {
    if (e.key !== ' ' || !spaceHeld) return;
    spaceHeld = false;
    $('#out-canvas').classList.remove('pan-ready');
    if (!spacePanned && state.view !== 'input' && !/^(INPUT|TEXTAREA|SELECT)$/.test(document.activeElement?.tagName)) togglePlay();
  });
}

async function init() {
  loadEngine();
  try {
    await loadSchema();
  } catch (e) { fail(e); return; }
  wire();
  syncControls();
  try {
    const health = await api('/api/health');
    const sel = $('#format');
    const files = h('optgroup', { label: 'Files' });
    for (const f of health.formats) files.append(h('option', { value: f.name, title: f.mime }, formatLabel(f)));
    sel.append(files);
    // Stickers: each preset with its platform's rules. Telegram's video stickers need the
    // WebM encoder (ffmpeg), which the server lists as the webm format where it has it.
    const hasWebm = health.formats.some((f) => f.name === 'webm');
    const stickers = h('optgroup', { label: 'Stickers' });
    for (const p of presetRules()) {
      if (p.name === 'telegram-video' && !hasWebm) continue;
      stickers.append(h('option', { value: `preset:${p.name}`, title: `${PRESET_NAMES[p.name] || p.name}: ${p.rules}. The text alone on transparency, cut to the length; frame rate and quality are searched to fit the bytes.` },
        `${PRESET_NAMES[p.name] || p.name} (${p.rules})`));
    }
    if (stickers.children.length) sel.append(stickers);
    $('#text').maxLength = health.limits.max_text_chars;
    // FOMM is offered only when the server has its weights.
    $('#detector-row').hidden = !(health.detectors || []).includes('fomm');
    $('#nkeypoints').closest('label').hidden = false;
    // The driving formats this server reads (videos where it has ffmpeg), for the file picker.
    const inputs = health.inputs || [];
    if (inputs.length) {
      $('#gif-file').accept = inputs.flatMap((f) => [f.mime, ...f.extensions.map((x) => `.${x}`)]).join(',');
      $('#drop-hint p').title = `Driving animations: ${inputs.map((f) => f.name).join(', ')}`;
      if (!inputs.some((f) => f.mime.startsWith('video/'))) $('#drop-formats').textContent = '(or an animated WebP or APNG)';
    }
    $('#drop-hint').append(h('p', { class: 'hint' },
      `Up to ${(health.limits.max_upload_bytes / 1048576).toFixed(0)} MB, ${health.limits.max_dimension}×${health.limits.max_dimension} px, ${health.limits.max_frames} frames.`));
    await Promise.all([loadFonts(), loadRecent()]);
    scheduleSample(0);
    const m = /project=(\d+)/.exec(location.hash);
    if (m) await openProject(m[1]);
  } catch (e) { fail(e); }
}

init();
