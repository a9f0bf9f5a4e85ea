//! Wakey in the browser: the pipeline as a WebAssembly module (wasm-bindgen).
//!
//! The JS API, documented in `docs/wasm.md` (wasm-bindgen writes the `.d.ts`):
//!
//! ```js
//! import init, { Gif, track, animate, generate } from './wakey_wasm.js';
//! await init();
//! const gif = new Gif(bytes);                       // decode: gif.frameCount, gif.width, gif.delays()
//! const tracks = track(gif, { keypoints: 10 });     // built-in tracker
//! const anim = animate(gif, tracks, { text: 'Hi', font: 'akronim', color: 'tomato' });
//! const rgba = anim.renderFrame(0);                 // anim.width × anim.height straight RGBA
//! const out = anim.encode('gif');                   // or 'svg', 'lottie', 'tgs', 'apng', 'webp', …
//! const quick = generate(bytes, { text: 'Hi' }, 'gif'); // all of it in one call
//! ```
//!
//! The same calls from Rust (what the JS functions run, natively):
//!
//! ```
//! use wakey_wasm::engine;
//!
//! let bytes = wakey::sample::gif().unwrap();
//! let opts = engine::Options::from_json(r#"{"text": "Hi", "maxGlyphLean": 12}"#)?;
//! let svg = engine::generate(&bytes, &opts, "svg", None)?;
//! assert!(svg.starts_with(b"<svg"));
//! # Ok::<(), String>(())
//! ```
//!
//! The pipeline logic lives in the `wakey` facade; [`engine`] adapts it to plain values and
//! this file only converts to and from JS. Panics: `wasm32-unknown-unknown` cannot unwind,
//! so the `catch_unwind` that `wakey-text` puts around rustybuzz does not catch there; a
//! panic aborts the module (a `RuntimeError: unreachable` in JS, logged to the console by
//! the hook set in [`start`]) and the module must be re-instantiated. Inputs are checked
//! up front, so this needs a bug or a font that breaks the shaper.

#![warn(missing_docs)]

pub mod engine;

use engine::Options;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
const TS_TYPES: &'static str = r##"
/**
 * Settings of a job: `text`, `font`, and every parameter of the schema (`GET /api/params`
 * on a server, `wakey::settings::PARAMS` in Rust) by its camelCase name. Every field is
 * optional; a missing one keeps the default. A test checks this list against the schema.
 */
export interface WakeyOptions {
  /** The text; `\n` breaks lines. Needed by `animate` and `generate`. */
  text?: string;
  /** A bundled font: "inter" (default, Inter Bold), "akronim" or "noto-sans". */
  font?: string;
  /** Pixels per em (96). */
  size?: number;
  align?: "left" | "center" | "right";
  letterSpacing?: number;
  /** Multiple of the size (1.2). */
  lineHeight?: number;
  /** CSS colour of the text ("#1d1d1f"). */
  color?: string;
  /** CSS colour of the background, or "transparent" ("#ffffff"). */
  background?: string;
  /** Pixels around the animation (16). */
  margin?: number;
  /** Number of motion key points N (10). */
  keypoints?: number;
  /** How far key points sit towards the character's rim, 0 to 1 (0.2). */
  keypointRim?: number;
  /** The GIF's background colour, when the automatic guess fails. */
  gifBackground?: string;
  /** Shape preservation α (2); 0 turns the optimisation off. */
  alpha?: number;
  /** Inverse-distance exponent e (2). */
  e?: number;
  /** Laplacian neighbours K (3). */
  neighbors?: number;
  mode?: "relative" | "absolute";
  /** Scales all motion (1). */
  amplitude?: number;
  /** Temporal smoothness λ (0.06); 0 solves frames one by one. */
  smoothness?: number;
  /** Whether the animation loops; null or missing decides from the key points. */
  looping?: boolean | null;
  coupleGlyphs?: boolean;
  /** Longest outline segment in line heights before it is split; 0 = off. */
  densify?: number;
  /** The geometry guard (true). */
  guard?: boolean;
  /** Legibility guard: most similarity residual of a glyph (0.12); 0 = off. */
  maxDistortion?: number;
  /** Legibility guard: most size ratio against the word's median glyph (1.3); 0 = off. */
  maxGlyphScale?: number;
  /** Legibility guard: most offset from the word's line, in line heights (0 = off). */
  maxGlyphOffset?: number;
  /** Legibility guard: most turn against the word's line, in degrees (0 = off). */
  maxGlyphTurn?: number;
  /** Spacing guard: clearance between neighbouring glyphs in line heights (0.01); 0 = off. */
  minGlyphGap?: number;
  /** Lean guard: most lean from the line's normal, in degrees (8); 0 = off. */
  maxGlyphLean?: number;
  /** Output: the driving GIF beside or behind the text (raster formats; `generate` only). */
  compose?: "left" | "right" | "top" | "bottom" | "behind" | null;
  /** Output: pixels between the GIF and the text with `compose` beside (8). */
  composeGap?: number;
  /** Output: playback speed factor (1). */
  speed?: number;
  /** Output: resample to this constant frame rate; null keeps the GIF's timing. */
  fps?: number | null;
  /** Output: how many times to play; 0 = forever. */
  loop?: number;
  /** Output: play forward, then backward. */
  pingPong?: boolean;
  /** Output: keep frames "A..B" (end excluded; "4..", "..10", "2..=5"). */
  trim?: string | null;
  /** Output, GIF: a palette per frame or one global palette. */
  gifPalette?: "frame" | "global";
  /** Output, GIF: dithering. */
  dither?: "none" | "ordered" | "floyd-steinberg";
  /** Output, GIF: the colour edges are blended onto where there is no alpha. */
  matte?: string | null;
  /** Output, WebP: lossy at this quality (0–100); null = lossless. */
  quality?: number | null;
  /** Output, MP4/WebM (not in the browser build): constant-quality factor. */
  crf?: number | null;
  /** Output, vector formats: move paths linearly between frames. */
  interpolate?: boolean;
  /** Output: a sticker within a platform's rules ("telegram" writes .tgs in the browser). */
  preset?: "telegram" | "telegram-video" | "whatsapp" | "discord" | null;
}

/** Output format names (`formats()` lists them); file extensions such as "lottie.json" work too. */
export type WakeyFormat =
  | "gif" | "svg" | "svg-css" | "lottie" | "dotlottie" | "tgs" | "apng" | "webp" | "png" | "json" | "frames"
  | "sprites";
"##;

#[wasm_bindgen]
extern "C" {
    /// The options object (`WakeyOptions`), or `undefined` for the defaults.
    #[wasm_bindgen(typescript_type = "WakeyOptions | undefined")]
    pub type OptionsArg;

    /// A format name or file extension (`WakeyFormat`).
    #[wasm_bindgen(typescript_type = "WakeyFormat | string")]
    pub type FormatArg;

    #[wasm_bindgen(js_namespace = console, js_name = error)]
    fn console_error(s: &str);
}

/// Runs when the module is instantiated: panics go to the console before the trap.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| console_error(&format!("wakey-wasm panicked: {info}"))));
}

fn err(e: String) -> JsError {
    JsError::new(&e)
}

fn options(v: &OptionsArg) -> Result<Options, JsError> {
    let v: &JsValue = v.as_ref();
    if v.is_undefined() || v.is_null() {
        return Ok(Options::default());
    }
    if !v.is_object() {
        return Err(JsError::new("options must be an object such as { text: 'Hi', color: 'tomato' }"));
    }
    let json = js_sys::JSON::stringify(v)
        .map_err(|_| JsError::new("options cannot be converted to JSON"))?
        .as_string()
        .unwrap_or_default();
    Options::from_json(&json).map_err(err)
}

fn format_name(v: &FormatArg) -> Result<String, JsError> {
    let v: &JsValue = v.as_ref();
    v.as_string().ok_or_else(|| JsError::new("the format must be a string such as 'gif', 'svg' or 'lottie'"))
}

/// A decoded GIF: every frame composited to the full canvas.
#[wasm_bindgen]
pub struct Gif {
    inner: wakey::motion::DecodedGif,
}

#[wasm_bindgen]
impl Gif {
    /// Decodes a driving animation: GIF, APNG or animated WebP, told apart by its first bytes.
    /// Throws on anything else (a video too: decode it in the browser and use `fromFrames`).
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8]) -> Result<Gif, JsError> {
        Ok(Gif { inner: engine::decode(bytes).map_err(err)? })
    }

    /// An animation from frames decoded elsewhere (a video through the browser's decoder):
    /// `delaysMs.length` frames of `width × height` straight RGBA one after another in `rgba`.
    /// Throws when the sizes disagree or the frames are over the limits.
    #[wasm_bindgen(js_name = fromFrames)]
    pub fn from_frames(width: u32, height: u32, rgba: &[u8], delays_ms: &[u32]) -> Result<Gif, JsError> {
        Ok(Gif { inner: engine::from_frames(width, height, rgba, delays_ms).map_err(err)? })
    }

    /// Width in pixels.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.inner.width
    }

    /// Height in pixels.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.inner.height
    }

    /// Number of frames.
    #[wasm_bindgen(getter, js_name = frameCount)]
    pub fn frame_count(&self) -> usize {
        self.inner.frames.len()
    }

    /// Each frame's display time in milliseconds.
    pub fn delays(&self) -> Vec<u32> {
        wakey::pipeline::gif_delays(&self.inner)
    }

    /// Frame `i` as straight RGBA, `width × height × 4` bytes (for `new ImageData(...)`).
    pub fn frame(&self, i: usize) -> Result<js_sys::Uint8ClampedArray, JsError> {
        let f = self.inner.frames.get(i).ok_or_else(|| {
            JsError::new(&format!("frame {i} does not exist: the GIF has {} frames", self.inner.frames.len()))
        })?;
        Ok(js_sys::Uint8ClampedArray::from(&f.rgba[..]))
    }
}

/// Key point tracks: N points on every frame, in GIF pixels.
#[wasm_bindgen]
pub struct Tracks {
    inner: wakey::core::KeypointTracks,
}

#[wasm_bindgen]
impl Tracks {
    /// Reads key point JSON (the CLI's key point file, or `toJSON()`), checked against the GIF.
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(json: &str, gif: &Gif) -> Result<Tracks, JsError> {
        Ok(Tracks { inner: engine::tracks_from_json(json, &gif.inner).map_err(err)? })
    }

    /// The key point JSON layout of the CLI.
    #[wasm_bindgen(js_name = toJSON)]
    pub fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// Number of key points N.
    #[wasm_bindgen(getter)]
    pub fn count(&self) -> usize {
        self.inner.count()
    }

    /// Number of frames.
    #[wasm_bindgen(getter, js_name = frameCount)]
    pub fn frame_count(&self) -> usize {
        self.inner.frame_count()
    }

    /// Key points of frame `f` as `[x0, y0, x1, y1, …]`.
    pub fn points(&self, f: usize) -> Result<Vec<f64>, JsError> {
        let pts = self.inner.frames.get(f).ok_or_else(|| {
            JsError::new(&format!("frame {f} does not exist: the tracks have {} frames", self.inner.frame_count()))
        })?;
        Ok(pts.iter().flat_map(|p| [p.x, p.y]).collect())
    }
}

/// Tracks key points on a GIF with the built-in tracker (`keypoints` and `gifBackground`
/// of the options count).
#[wasm_bindgen]
pub fn track(gif: &Gif, options: &OptionsArg) -> Result<Tracks, JsError> {
    Ok(Tracks { inner: engine::track(&gif.inner, &self::options(options)?).map_err(err)? })
}

/// An animation: the text deformed on every frame of the GIF, with its style.
#[wasm_bindgen]
pub struct Animation {
    project: wakey::Project,
}

/// Shapes the text and deforms it by the tracks. `fontData` (TTF, OTF, WOFF, WOFF2 bytes)
/// replaces the bundled `font`.
#[wasm_bindgen]
pub fn animate(
    gif: &Gif,
    tracks: &Tracks,
    options: &OptionsArg,
    #[wasm_bindgen(js_name = fontData)] font_data: Option<Vec<u8>>,
) -> Result<Animation, JsError> {
    let o = self::options(options)?;
    let project = engine::animate(&gif.inner, &tracks.inner, &o, font_data.as_deref(), None).map_err(err)?;
    Ok(Animation { project })
}

#[wasm_bindgen]
impl Animation {
    /// Reopens a project file (`toJSON()`, or one saved by `wakey animate -o x.json`).
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(json: &str) -> Result<Animation, JsError> {
        Ok(Animation { project: wakey::Project::from_json(json).map_err(|e| err(e.to_string()))? })
    }

    /// The project file: text, font, parameters, style, key points and every frame.
    #[wasm_bindgen(js_name = toJSON)]
    pub fn to_json(&self) -> String {
        self.project.to_json()
    }

    /// Number of frames.
    #[wasm_bindgen(getter, js_name = frameCount)]
    pub fn frame_count(&self) -> usize {
        self.project.animation.frames.len()
    }

    /// Canvas width in pixels, shared by every frame.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        engine::canvas_size(&self.project).0
    }

    /// Canvas height in pixels, shared by every frame.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        engine::canvas_size(&self.project).1
    }

    /// Delay of each frame in milliseconds.
    pub fn delays(&self) -> Vec<u32> {
        self.project.animation.delays_ms.clone()
    }

    /// Changes `color`, `background` and `margin` without deforming again; other fields
    /// are ignored.
    #[wasm_bindgen(js_name = setStyle)]
    pub fn set_style(&mut self, options: &OptionsArg) -> Result<(), JsError> {
        self.project.style = self::options(options)?.style(&self.project.style).map_err(err)?;
        Ok(())
    }

    /// Frame `i` as straight RGBA, `width × height × 4` bytes (for `new ImageData(...)`).
    #[wasm_bindgen(js_name = renderFrame)]
    pub fn render_frame(&self, i: usize) -> Result<js_sys::Uint8ClampedArray, JsError> {
        let (_, _, px) = engine::render_frame(&self.project, i).map_err(err)?;
        Ok(js_sys::Uint8ClampedArray::from(&px[..]))
    }

    /// Encodes the animation: "gif", "svg", "svg-css", "lottie", "dotlottie", "tgs" (Telegram's
    /// gzipped Lottie), "apng", "webp", "png" (contact sheet), "json" (project), "frames" or
    /// "sprites" (zips). `options` may give the output options (`speed`, `loop`, `fps`,
    /// `trim`, `pingPong`, `gifPalette`, `dither`, `matte`, `interpolate`, `preset`).
    pub fn encode(&self, format: &FormatArg, options: Option<OptionsArg>) -> Result<Vec<u8>, JsError> {
        let f = engine::format(&format_name(format)?).map_err(err)?;
        let o = options.as_ref().map(self::options).transpose()?.unwrap_or_default();
        engine::encode_with(&self.project, f, &o, None).map_err(err)
    }
}

/// The deformation stage alone, for previews: built once from a GIF and the rest outline
/// a server sent (`engine.outline` of `POST /api/preview?engine=1`), it deforms the outline
/// again for new parameters or key points, without shaping or tracking.
///
/// ```js
/// const pv = new Preview(gif, JSON.stringify(outline)); // a Gif, and the outline's JSON
/// const r = pv.deform({ alpha: 4 }, JSON.stringify(keypointFile));        // every frame
/// const d = pv.deform({ alpha: 4 }, JSON.stringify(keypointFile), [3]);   // a draft of frame 3
/// // r.frames: frame indices; r.points[i]: Float64Array [x0, y0, …] of frame r.frames[i];
/// // r.pointCount; r.bounds: [x0, y0, x1, y1]; r.contours: [{part, verbs, first, count}]
/// // (as /api/preview's outline.contours; densification changes them)
/// ```
#[wasm_bindgen]
pub struct Preview {
    inner: engine::Preview,
}

#[wasm_bindgen]
impl Preview {
    /// `outline` is the JSON of the rest outline; the engine keeps a copy of `gif`.
    #[wasm_bindgen(constructor)]
    pub fn new(gif: &Gif, outline: &str) -> Result<Preview, JsError> {
        Ok(Preview { inner: engine::Preview::new(gif.inner.clone(), outline).map_err(err)? })
    }

    /// Frames of the GIF the preview deforms over.
    #[wasm_bindgen(getter, js_name = frameCount)]
    pub fn frame_count(&self) -> usize {
        self.inner.frame_count()
    }

    /// Control points of the rest outline (before densification).
    #[wasm_bindgen(getter, js_name = pointCount)]
    pub fn point_count(&self) -> usize {
        self.inner.point_count()
    }

    /// Deforms with the options' deformation and guard parameters and the key point JSON.
    /// `frames` (optional): only these frames, solved one by one (a draft); each equals the
    /// full result's frame at `smoothness: 0`.
    pub fn deform(&self, options: &OptionsArg, keypoints: &str, frames: Option<Vec<u32>>) -> Result<JsValue, JsError> {
        let o = self::options(options)?;
        let only: Option<Vec<usize>> = frames.map(|f| f.into_iter().map(|i| i as usize).collect());
        let r = self.inner.deform(&o, keypoints, only.as_deref()).map_err(err)?;
        let out = js_sys::Object::new();
        let set = |k: &str, v: &JsValue| js_sys::Reflect::set(&out, &JsValue::from_str(k), v).map(|_| ());
        let idx = js_sys::Array::new();
        for f in &r.frames {
            idx.push(&JsValue::from(*f as u32));
        }
        let pts = js_sys::Array::new();
        for p in &r.points {
            pts.push(&js_sys::Float64Array::from(&p[..]));
        }
        let bounds = js_sys::Array::new();
        for b in r.bounds {
            bounds.push(&JsValue::from(b));
        }
        let contours = js_sys::Array::new();
        for (part, verbs, first, count) in &r.contours {
            let c = js_sys::Object::new();
            for (k, v) in [
                ("part", JsValue::from(*part)),
                ("verbs", JsValue::from_str(verbs)),
                ("first", JsValue::from(*first)),
                ("count", JsValue::from(*count)),
            ] {
                js_sys::Reflect::set(&c, &JsValue::from_str(k), &v)
                    .map_err(|_| JsError::new("cannot build the result object"))?;
            }
            contours.push(&c);
        }
        set("frames", &idx)
            .and_then(|_| set("contours", &contours))
            .and_then(|_| set("points", &pts))
            .and_then(|_| set("pointCount", &JsValue::from(r.point_count as u32)))
            .and_then(|_| set("bounds", &bounds))
            .map_err(|_| JsError::new("cannot build the result object"))?;
        Ok(out.into())
    }
}

/// The whole pipeline in one call: GIF bytes in, encoded bytes out.
#[wasm_bindgen]
pub fn generate(
    #[wasm_bindgen(js_name = gifBytes)] gif_bytes: &[u8],
    options: &OptionsArg,
    format: &FormatArg,
    #[wasm_bindgen(js_name = fontData)] font_data: Option<Vec<u8>>,
) -> Result<Vec<u8>, JsError> {
    let o = self::options(options)?;
    engine::generate(gif_bytes, &o, &format_name(format)?, font_data.as_deref()).map_err(err)
}

/// The MIME type of a format ("image/gif", "image/svg+xml", "video/lottie+json", …).
#[wasm_bindgen]
pub fn mime(format: &FormatArg) -> Result<String, JsError> {
    Ok(engine::format(&format_name(format)?).map_err(err)?.mime().to_string())
}

/// The file extension of a format, without the dot ("gif", "lottie.json", …).
#[wasm_bindgen]
pub fn extension(format: &FormatArg) -> Result<String, JsError> {
    Ok(engine::format(&format_name(format)?).map_err(err)?.extension().to_string())
}

/// The bundled font names the `font` option takes, default first.
#[wasm_bindgen]
pub fn fonts() -> Vec<String> {
    wakey::text::bundled::NAMES.iter().map(|s| s.to_string()).collect()
}

/// The parameter schema as JSON: `{"params": [{name, option, type, default, min, max, off,
/// help, ...}]}`; `option` is the name in the options object.
#[wasm_bindgen]
pub fn params() -> String {
    wakey::settings::schema_json().to_string()
}

/// The output format names `encode` and `generate` take.
#[wasm_bindgen]
pub fn formats() -> Vec<String> {
    wakey::Format::ALL.iter().map(|f| f.name().to_string()).collect()
}

/// This build's version (the workspace version).
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_typescript_options_list_every_parameter() {
        for p in wakey::PARAMS {
            assert!(include_str!("lib.rs").contains(&format!("  {}?:", p.camel())), "WakeyOptions lacks {}", p.camel());
        }
    }
}
