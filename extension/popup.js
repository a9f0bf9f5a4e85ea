// The popup (also opened as a tab by the context menu). Everything runs here, in
// WebAssembly: decode, track, deform, render and encode. No network, no server.
// The engine (pkg/, the wasm package) is imported dynamically so that a copy of the
// extension without it says so instead of staying at "Loading…".
let Gif, track, animate, extension, mime, params;
const ENGINE = './pkg/wakey_wasm.js';

const $ = (id) => document.getElementById(id);
const ui = {
  drop: $('drop'), file: $('file'), thumb: $('thumb'), dropText: $('drop-text'),
  text: $('text'), font: $('font'), color: $('color'), background: $('background'),
  canvas: $('preview'), placeholder: $('placeholder'),
  generate: $('generate'), download: $('download'), copy: $('copy'), status: $('status'),
};
const SETTINGS = ['text', 'font', 'color', 'background', 'format'];
// The last GIF is remembered too, when small enough to keep in storage.
const MAX_REMEMBERED_GIF = 4 * 1024 * 1024;

const state = { gif: null, gifName: '', tracks: null, anim: null, frames: [], timer: 0, busy: false, again: false, output: null };
const storage = globalThis.chrome?.storage?.local;

function setStatus(text, kind = 'ready') {
  ui.status.textContent = text;
  document.body.dataset.state = kind;
}

function format() {
  return document.querySelector('input[name=format]:checked').value;
}

// Any other parameter of the schema (`params()` of the wasm module lists them, with their
// defaults and ranges), stored under `params` as {camelCaseName: value}: the popup shows
// only the common ones, but every parameter reaches the pipeline.
let extraParams = {};

function options() {
  return {
    ...extraParams,
    text: ui.text.value.replace(/\r\n?/g, '\n'),
    font: ui.font.value,
    color: ui.color.value,
    background: ui.background.value,
  };
}

function b64encode(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

function b64decode(s) {
  return Uint8Array.from(atob(s), (c) => c.charCodeAt(0));
}

async function saveSettings() {
  if (!storage) return;
  const settings = { ...options(), format: format() };
  await storage.set({ settings });
}

async function loadSettings() {
  if (!storage) return {};
  const { settings, lastGif, pendingGif, params } = await storage.get(['settings', 'lastGif', 'pendingGif', 'params']);
  if (params && typeof params === 'object') extraParams = params;
  if (settings) {
    for (const k of SETTINGS) {
      if (settings[k] == null) continue;
      if (k === 'format') {
        const r = document.querySelector(`input[name=format][value="${settings.format}"]`);
        if (r) r.checked = true;
      } else {
        ui[k].value = settings[k];
      }
    }
  }
  if (pendingGif) await storage.remove('pendingGif');
  return { lastGif, pendingGif };
}

// Videos (MP4, WebM) are decoded by the browser itself: sampled at this rate, as the
// frames of the animation the engine tracks (its limits on frames and pixels still hold).
const VIDEO_FPS = 15;
const MAX_VIDEO_PIXELS = 200_000_000; // the engine's limit on the pixels of all frames

/** The MIME type of a driving animation from its first bytes (as the engine tells them). */
function animationType(b) {
  if (b.length >= 8 && String.fromCharCode(b[4], b[5], b[6], b[7]) === 'ftyp') return 'video/mp4';
  if (b.length >= 4 && b[0] === 0x1a && b[1] === 0x45 && b[2] === 0xdf && b[3] === 0xa3) return 'video/webm';
  if (b.length >= 8 && b[0] === 0x89 && b[1] === 0x50) return 'image/png';
  if (b.length >= 12 && String.fromCharCode(b[8], b[9], b[10], b[11]) === 'WEBP') return 'image/webp';
  return 'image/gif';
}

/** A video's frames through a <video> element: seeks to each sample time and reads the
 * frame back from a canvas. Resolves to the engine's `Gif`, throws a readable error. */
async function videoGif(bytes, type, name) {
  const url = URL.createObjectURL(new Blob([bytes], { type }));
  const v = document.createElement('video');
  v.muted = true;
  v.preload = 'auto';
  try {
    await new Promise((resolve, reject) => {
      v.addEventListener('loadeddata', resolve, { once: true });
      v.addEventListener('error', () => reject(new Error('this browser cannot decode the video (or it is damaged)')), { once: true });
      v.src = url;
    });
    const { videoWidth: w, videoHeight: h, duration } = v;
    if (!w || !h || !Number.isFinite(duration) || duration <= 0) throw new Error('the video has no frames this browser can show');
    const n = Math.max(1, Math.round(duration * VIDEO_FPS));
    if (w * h * n > MAX_VIDEO_PIXELS) {
      throw new Error(`the video is too long or too large: ${n} frames of ${w}×${h} at ${VIDEO_FPS} fps are over the limit of ${MAX_VIDEO_PIXELS / 1e6} million pixels; cut it shorter or smaller`);
    }
    const canvas = document.createElement('canvas');
    canvas.width = w;
    canvas.height = h;
    const ctx = canvas.getContext('2d', { willReadFrequently: true });
    const rgba = new Uint8Array(w * h * 4 * n);
    for (let i = 0; i < n; i++) {
      const t = Math.min((i + 0.5) / VIDEO_FPS, duration - 1e-3);
      await new Promise((resolve, reject) => {
        v.addEventListener('seeked', resolve, { once: true });
        v.addEventListener('error', () => reject(new Error('the video could not be read to its end')), { once: true });
        v.currentTime = t;
      });
      ctx.clearRect(0, 0, w, h);
      ctx.drawImage(v, 0, 0, w, h);
      rgba.set(ctx.getImageData(0, 0, w, h).data, i * w * h * 4);
      if (i % 5 === 0) setStatus(`Reading ${name}: frame ${i + 1} of ${n}…`, 'busy');
    }
    const gif = Gif.fromFrames(w, h, rgba, new Uint32Array(n).fill(Math.round(1000 / VIDEO_FPS)));
    ctx.putImageData(new ImageData(new Uint8ClampedArray(rgba.buffer, 0, w * h * 4), w, h), 0, 0);
    return { gif, thumb: canvas.toDataURL('image/png') };
  } finally {
    v.removeAttribute('src');
    v.load();
    URL.revokeObjectURL(url);
  }
}

/** Takes a driving animation's bytes (GIF, APNG, WebP, or a video the browser decodes):
 * decodes (once) and tracks (once), then generates. */
async function useGif(bytes, name, remember = true) {
  // A run in progress must not touch the GIF freed here: it stops at its next pause.
  if (state.busy) state.again = true;
  state.gif?.free();
  state.tracks?.free();
  state.gif = state.tracks = null;
  const type = animationType(bytes);
  let thumb = null;
  try {
    if (type.startsWith('video/')) ({ gif: state.gif, thumb } = await videoGif(bytes, type, name));
    else state.gif = new Gif(bytes);
  } catch (e) {
    setStatus(`${name}: ${e.message}`, 'error');
    return;
  }
  state.gifName = name;
  if (ui.thumb.src.startsWith('blob:')) URL.revokeObjectURL(ui.thumb.src);
  ui.thumb.src = thumb || URL.createObjectURL(new Blob([bytes], { type }));
  ui.thumb.hidden = false;
  ui.dropText.innerHTML = '';
  const b = document.createElement('strong');
  b.textContent = name;
  ui.dropText.append(b, document.createElement('br'),
    `${state.gif.frameCount} frames · ${state.gif.width}×${state.gif.height} · click to change`);
  ui.generate.disabled = false;
  if (remember && storage && bytes.length <= MAX_REMEMBERED_GIF) {
    storage.set({ lastGif: { name, data: b64encode(bytes) } }).catch(() => {});
  }
  await generate();
}

/** Deforms the text by the GIF's motion and starts the preview. A request made while one
 * is running is not dropped: the running one stops at its next pause and the newest
 * settings are animated (so text typed during a long run always reaches the preview). */
async function generate() {
  clearTimeout(debounce);
  if (state.busy) {
    state.again = true;
    return;
  }
  if (!state.gif) return;
  state.busy = true;
  try {
    do {
      state.again = false;
      await generateOnce();
    } while (state.again && state.gif);
  } finally {
    state.busy = false;
  }
}

async function generateOnce() {
  setStatus('Animating…', 'busy');
  // Let the status paint before the synchronous work.
  await new Promise((r) => setTimeout(r, 0));
  if (state.again) return;
  try {
    const t0 = performance.now();
    if (!state.tracks) state.tracks = track(state.gif, extraParams);
    const opts = options();
    // A draft first (frames solved one by one, several times faster), so something moves
    // within a second; then the full result with temporal smoothing replaces it.
    show(animate(state.gif, state.tracks, { ...opts, smoothness: 0 }));
    const draftMs = Math.round(performance.now() - t0);
    document.body.dataset.draftMs = String(draftMs);
    setStatus(`${state.anim.frameCount} frames · draft in ${draftMs} ms · smoothing…`, 'busy');
    await new Promise((r) => setTimeout(r, 0));
    if (state.again) return;
    show(animate(state.gif, state.tracks, opts));
    const ms = Math.round(performance.now() - t0);
    setStatus(`${state.anim.frameCount} frames · ${state.anim.width}×${state.anim.height} px · ${ms} ms`);
    ui.download.disabled = ui.copy.disabled = false;
    document.body.dataset.frames = String(state.anim.frameCount);
    document.body.dataset.text = opts.text;
  } catch (e) {
    if (!state.again) setStatus(e.message || String(e), 'error');
  }
}

/** Makes `anim` the current animation and previews it. */
function show(anim) {
  state.anim?.free();
  state.anim = anim;
  state.output = null;
  renderPreview();
}

/** Renders every frame once, then plays them with the GIF's delays. */
function renderPreview() {
  const a = state.anim;
  clearTimeout(state.timer);
  ui.canvas.width = a.width;
  ui.canvas.height = a.height;
  // Shown as large as the box allows, small animations scaled up (CSS pixels only).
  const scale = Math.min(330 / a.width, 190 / a.height, 3);
  ui.canvas.style.width = `${Math.round(a.width * scale)}px`;
  ui.canvas.style.height = `${Math.round(a.height * scale)}px`;
  const ctx = ui.canvas.getContext('2d');
  state.frames = [];
  for (let i = 0; i < a.frameCount; i++) state.frames.push(new ImageData(a.renderFrame(i), a.width, a.height));
  const delays = a.delays();
  ui.canvas.classList.remove('empty');
  ui.placeholder.hidden = true;
  let i = 0;
  const step = () => {
    ctx.putImageData(state.frames[i], 0, 0);
    state.timer = setTimeout(step, Math.max(20, delays[i]));
    i = (i + 1) % state.frames.length;
  };
  step();
}

/** Restyles without deforming again (colour and background only). */
function restyle() {
  if (!state.anim) return;
  try {
    state.anim.setStyle({ color: ui.color.value, background: ui.background.value });
    state.output = null;
    renderPreview();
  } catch (e) {
    setStatus(e.message, 'error');
  }
}

// Sticker presets (the engine's `preset` output option): each writes its platform's format
// within all its rules, searching frame rate and quality to fit the bytes. Telegram's video
// stickers need ffmpeg, which the browser build has not.
const PRESET_FORMAT = { telegram: 'tgs', whatsapp: 'webp', discord: 'apng' };
const PRESET_NAMES = { telegram: 'Telegram sticker', whatsapp: 'WhatsApp sticker', discord: 'Discord sticker' };

/** Each sticker button's tooltip: the platform's rules, from the preset parameter's help
 * ("telegram (.tgs, 512×512, ≤ 3 s, ≤ 64 KB)"). */
function describePresets() {
  let p = null;
  try { p = JSON.parse(params()).params.find((q) => q.name === 'preset'); } catch { /* no rules shown */ }
  for (const label of document.querySelectorAll('.stickers label[data-preset]')) {
    const name = label.dataset.preset;
    const i = p?.help?.indexOf(`${name} (`) ?? -1;
    const rules = i >= 0 ? p.help.slice(i + name.length + 2, p.help.indexOf(')', i)) : '';
    label.title = `${PRESET_NAMES[name]}${rules ? `: ${rules}` : ''}. The text alone on transparency, cut to the length; frame rate and quality are searched to fit the bytes.`;
  }
}

const kb = (b) => `${(b / 1e3).toFixed(1)} KB`;
/** An encoding error as a person reads it: a sticker over its budget says by how much. */
function readable(e) {
  const msg = e?.message || String(e);
  const m = /the (\S+) sticker cannot be made small enough: the smallest try was (\d+) bytes, (\d+) bytes over the budget of (\d+)/.exec(msg);
  if (!m) return msg;
  const [smallest, over, budget] = m.slice(2).map(Number);
  return `The ${PRESET_NAMES[m[1]] || m[1]} does not fit: its limit is ${kb(budget)}, and the smallest file the settings could make is ${kb(smallest)}, `
    + `${kb(over)} (${Math.ceil((100 * over) / budget)} %) over. Use shorter text or pick another format.`;
}

function encoded() {
  if (!state.output || state.output.format !== format()) {
    const f = format();
    const preset = f.startsWith('preset:') ? f.slice(7) : null;
    const real = preset ? PRESET_FORMAT[preset] : f;
    const t0 = performance.now();
    const bytes = preset ? state.anim.encode(real, { preset }) : state.anim.encode(f);
    state.output = { format: f, real, preset, bytes, ms: performance.now() - t0 };
  }
  return state.output;
}

function fileName(f, preset = null) {
  const slug = ui.text.value.trim().toLowerCase().replace(/[^\p{L}\p{N}]+/gu, '-').replace(/^-|-$/g, '').slice(0, 40);
  return `wakey-${slug || 'text'}${preset ? `-${preset}` : ''}.${extension(f)}`;
}

function download() {
  try {
    const out = encoded();
    const url = URL.createObjectURL(new Blob([out.bytes], { type: mime(out.real) }));
    const a = document.createElement('a');
    a.href = url;
    a.download = fileName(out.real, out.preset);
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10_000);
    setStatus(`Saved ${a.download} (${Math.ceil(out.bytes.length / 1024)} KB${out.preset ? `, within the ${PRESET_NAMES[out.preset]} rules` : ''})`);
  } catch (e) {
    setStatus(readable(e), 'error');
  }
}

// The async clipboard takes PNG images only, so a GIF is copied as a PNG still of its
// middle frame (where the motion usually shows); SVG and Lottie are text, copied as is.
async function copy() {
  try {
    const f = format();
    if (f.startsWith('preset:')) {
      setStatus('Stickers are files: use Download, then send the file');
      return;
    }
    if (f === 'gif') {
      const a = state.anim;
      const c = new OffscreenCanvas(a.width, a.height);
      c.getContext('2d').putImageData(state.frames[Math.floor(a.frameCount / 2)], 0, 0);
      const blob = await c.convertToBlob({ type: 'image/png' });
      await navigator.clipboard.write([new ClipboardItem({ 'image/png': blob })]);
      setStatus('Copied a PNG still (clipboards take no animated GIFs: use Download for the GIF)');
    } else {
      await navigator.clipboard.writeText(new TextDecoder().decode(encoded().bytes));
      setStatus(`Copied the ${f === 'svg' ? 'SVG' : 'Lottie JSON'} as text`);
    }
  } catch (e) {
    setStatus(`Could not copy: ${e.message}`, 'error');
  }
}

async function fromFile(file) {
  if (!file) return;
  setStatus(`Reading ${file.name}…`, 'busy');
  await useGif(new Uint8Array(await file.arrayBuffer()), file.name);
}

let debounce = 0;
function later(fn, ms = 250) {
  clearTimeout(debounce);
  debounce = setTimeout(fn, ms);
}

async function main() {
  const { lastGif, pendingGif } = await loadSettings();
  try {
    const engine = await import(ENGINE);
    await engine.default();
    ({ Gif, track, animate, extension, mime, params } = engine);
    describePresets();
  } catch (e) {
    // Generate stays disabled; the message says what is missing and how to get it.
    document.body.dataset.engine = 'failed';
    setStatus(
      `The animation engine failed to load (${e.message || e}). This copy of the extension lacks its ` +
        'WebAssembly module (pkg/wakey_wasm.js and pkg/wakey_wasm_bg.wasm): install a built zip, ' +
        'or run ./scripts/build-wasm.sh and ./scripts/build-extension.sh.',
      'error',
    );
    return;
  }
  document.body.dataset.engine = 'ready';
  setStatus('Choose a GIF (or an APNG, a WebP, a video) to start');

  ui.file.addEventListener('change', () => fromFile(ui.file.files[0]));
  for (const el of [ui.drop, document.body]) {
    el.addEventListener('dragover', (e) => {
      e.preventDefault();
      ui.drop.classList.add('over');
    });
    el.addEventListener('dragleave', () => ui.drop.classList.remove('over'));
    el.addEventListener('drop', (e) => {
      e.preventDefault();
      ui.drop.classList.remove('over');
      fromFile(e.dataTransfer.files[0]);
    });
  }
  ui.drop.addEventListener('keydown', (e) => {
    if (e.key === 'Enter' || e.key === ' ') ui.file.click();
  });
  ui.text.addEventListener('input', () => {
    saveSettings();
    later(generate, 400);
  });
  ui.font.addEventListener('change', () => {
    saveSettings();
    generate();
  });
  for (const el of [ui.color, ui.background]) {
    el.addEventListener('input', () => {
      saveSettings();
      restyle();
    });
  }
  document.querySelectorAll('input[name=format]').forEach((r) => r.addEventListener('change', saveSettings));
  ui.generate.addEventListener('click', generate);
  ui.download.addEventListener('click', download);
  ui.copy.addEventListener('click', copy);

  if (pendingGif?.error) setStatus(`${pendingGif.name}: ${pendingGif.error}`, 'error');
  else if (pendingGif?.data) await useGif(b64decode(pendingGif.data), pendingGif.name);
  else if (lastGif?.data) await useGif(b64decode(lastGif.data), lastGif.name, false);
}

main();
