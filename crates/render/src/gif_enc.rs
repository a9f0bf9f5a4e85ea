use std::borrow::Cow;
use std::collections::HashMap;
#[cfg(test)]
use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};

use gif::{DisposalMethod, Encoder, Frame, Repeat};
use quantette::color_space::{oklab_to_srgb8, srgb8_to_oklab};
use quantette::deps::palette::{Oklab, Srgb};
use quantette::wu::{BinnerF32x3, WuF32x3};
use quantette::{PaletteCounts, PaletteSize, Pipeline, QuantizeMethod};

use crate::{Background, RenderError, Rgba, Style};

/// How to build each frame's palette when it has more colours than fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Quantizer {
    /// Wu's method in Oklab: fast and good.
    #[default]
    Wu,
    /// k-means refinement of Wu's palette: slower, a little better on many-coloured frames.
    Kmeans,
}

/// Where the colours come from (`"frame"` or `"global"` in JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PaletteMode {
    /// A palette per frame: best colours, a little larger files.
    #[default]
    #[serde(rename = "frame")]
    PerFrame,
    /// One global palette for the whole animation: no colour shifts between frames and no
    /// per-frame palettes to store.
    Global,
}

/// How colours that are not in the palette are approximated (`"none"`, `"ordered"` or
/// `"floyd-steinberg"` in JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Dither {
    /// The nearest palette colour (Oklab): flat areas stay flat, gradients band.
    #[default]
    None,
    /// An 8×8 Bayer matrix: position-stable, so static areas do not shimmer between frames.
    Ordered,
    /// Floyd–Steinberg error diffusion: the smoothest gradients, but noise can move between frames.
    FloydSteinberg,
}

/// GIF encoding options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GifOptions {
    /// Colour that partly transparent pixels are composited over (GIF has 1-bit alpha).
    /// Pick the colour of the page the GIF will sit on. RGBA for symmetry with
    /// [`Background`]; the alpha is ignored.
    pub matte: [u8; 4],
    /// Pixels with alpha below this are fully transparent; 128 means "below 50 %".
    pub alpha_threshold: u8,
    /// How each palette is built.
    pub quantizer: Quantizer,
    /// Colours per palette, transparent entry included: 2..=256.
    pub max_colors: u16,
    /// Encode only the rectangle that changed since the previous frame (much smaller files).
    pub optimize: bool,
    /// One palette per frame or one for the whole animation.
    pub palette: PaletteMode,
    /// Used only where a palette has fewer colours than the frame.
    pub dither: Dither,
    /// How many times to play: 0 = forever, 1 = once (no NETSCAPE loop block), n = n times.
    pub loops: u32,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            matte: [255, 255, 255, 255],
            alpha_threshold: 128,
            quantizer: Quantizer::Wu,
            max_colors: 256,
            optimize: true,
            palette: PaletteMode::PerFrame,
            dither: Dither::None,
            loops: 0,
        }
    }
}

impl GifOptions {
    /// Defaults with the matte set to the style's background colour (white if transparent),
    /// so that anti-aliased edges blend into what is behind them.
    pub fn for_style(style: &Style) -> GifOptions {
        let matte = match style.background {
            Background::Color([r, g, b, _]) => [r, g, b, 255],
            Background::Transparent => [255, 255, 255, 255],
        };
        GifOptions { matte, ..GifOptions::default() }
    }
}

/// A pixel after alpha thresholding: 0 is transparent, else `0xFF_RRGGBB`.
const CLEAR: u32 = 0;

/// Encodes an animated GIF that loops `opts.loops` times (0 = forever). Every frame is kept with
/// its own delay (rounded to centiseconds, at least 2 cs, since browsers slow down shorter
/// delays). Each frame gets its own palette, or all share one global palette
/// ([`PaletteMode`]): exact when the colours fit, else quantised and optionally dithered.
pub fn encode_gif(frames: &[Rgba], delays_ms: &[u32], opts: &GifOptions) -> Result<Vec<u8>, RenderError> {
    // The shared check's side limit (16384) is within GIF's 16-bit sizes.
    let (w, h) = crate::check_frames(frames, delays_ms)?;
    let targets: Vec<Vec<u32>> = frames.iter().map(|f| flatten(f, opts)).collect();
    let plan = plan_rects(&targets, w as usize, h as usize, opts.optimize);
    let max_colors = opts.max_colors.clamp(2, 256) as usize;
    let global = match opts.palette {
        PaletteMode::Global => Some(global_palette(&targets, max_colors, opts.quantizer)),
        PaletteMode::PerFrame => None,
    };

    let err = |e: gif::EncodingError| RenderError::Gif(e.to_string());
    let mut out = Vec::new();
    {
        let global_rgb: Vec<u8> = global.as_ref().map(|g| g.rgb_table()).unwrap_or_default();
        let mut enc = Encoder::new(&mut out, w as u16, h as u16, &global_rgb).map_err(err)?;
        let repeat = match opts.loops {
            0 => Repeat::Infinite,
            // Finite(0) writes no loop block: played once.
            n => Repeat::Finite((n - 1).min(u16::MAX as u32) as u16),
        };
        enc.set_repeat(repeat).map_err(err)?;
        for (i, t) in targets.iter().enumerate() {
            let (r, dispose) = plan[i];
            let mut pixels = Vec::with_capacity(r.area());
            for y in r.y0..r.y1 {
                pixels.extend_from_slice(&t[y * w as usize + r.x0..y * w as usize + r.x1]);
            }
            let place = Place { width: r.x1 - r.x0, x0: r.x0, y0: r.y0 };
            let (palette, q) = match &global {
                Some(g) => (None, g.map(&pixels, place, opts.dither)),
                None => {
                    let q = quantize(&pixels, max_colors, opts.quantizer, place, opts.dither);
                    (Some(q.palette.clone()), q)
                }
            };
            let frame = Frame {
                delay: (delays_ms[i].saturating_add(5) / 10).clamp(2, u16::MAX as u32) as u16,
                dispose,
                transparent: q.transparent,
                left: r.x0 as u16,
                top: r.y0 as u16,
                width: (r.x1 - r.x0) as u16,
                height: (r.y1 - r.y0) as u16,
                palette,
                buffer: Cow::Owned(q.indices),
                ..Frame::default()
            };
            enc.write_frame(&frame).map_err(err)?;
        }
    }
    Ok(out)
}

fn flatten(f: &Rgba, opts: &GifOptions) -> Vec<u32> {
    let m = opts.matte.map(u32::from);
    f.data
        .chunks_exact(4)
        .map(|p| {
            let a = p[3] as u32;
            if p[3] < opts.alpha_threshold || a == 0 {
                return CLEAR;
            }
            let c = |k: usize| (p[k] as u32 * a + m[k] * (255 - a) + 127) / 255;
            0xFF00_0000 | c(0) << 16 | c(1) << 8 | c(2)
        })
        .collect()
}

/// A pixel rectangle, end-exclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct R {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl R {
    fn area(&self) -> usize {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
    fn union(self, o: R) -> R {
        R { x0: self.x0.min(o.x0), y0: self.y0.min(o.y0), x1: self.x1.max(o.x1), y1: self.y1.max(o.y1) }
    }
}

fn union(a: Option<R>, b: Option<R>) -> Option<R> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.union(b)),
        (a, b) => a.or(b),
    }
}

/// The bounding box of pixels in `within` where `pred` holds.
fn bbox(w: usize, within: R, pred: impl Fn(usize) -> bool) -> Option<R> {
    let mut out: Option<R> = None;
    for y in within.y0..within.y1 {
        let row = y * w;
        let Some(first) = (within.x0..within.x1).find(|&x| pred(row + x)) else {
            continue;
        };
        let last = (first..within.x1).rev().find(|&x| pred(row + x)).unwrap_or(first);
        out = union(out, Some(R { x0: first, y0: y, x1: last + 1, y1: y + 1 }));
    }
    out
}

/// Chooses each frame's rectangle and disposal so that the displayed picture equals every
/// target frame. Drawing a transparent index leaves the old pixel showing, so where a pixel
/// turns transparent the previous frame is disposed to background (cleared) and grown to cover
/// that pixel; the next frame then redraws whatever of itself lies in the cleared area.
fn plan_rects(targets: &[Vec<u32>], w: usize, h: usize, optimize: bool) -> Vec<(R, DisposalMethod)> {
    let full = R { x0: 0, y0: 0, x1: w, y1: h };
    let n = targets.len();
    let mut plan = vec![(full, DisposalMethod::Keep); n];
    for i in 1..n {
        let (prev, cur) = (&targets[i - 1], &targets[i]);
        if let Some(c) = bbox(w, full, |p| prev[p] != CLEAR && cur[p] == CLEAR) {
            plan[i - 1] = (plan[i - 1].0.union(c), DisposalMethod::Background);
        }
        if !optimize {
            continue;
        }
        let mut r = bbox(w, full, |p| prev[p] != cur[p]);
        let (prev_rect, prev_dispose) = plan[i - 1];
        if prev_dispose == DisposalMethod::Background {
            r = union(r, bbox(w, prev_rect, |p| cur[p] != CLEAR));
        }
        // A frame identical to the last still gets a (1-pixel) frame so that timing is kept.
        plan[i].0 = r.unwrap_or(R { x0: 0, y0: 0, x1: 1, y1: 1 });
    }
    // On looping, some players draw frame 0 over the last frame; clear what must vanish.
    if n > 1 {
        let (last, first) = (&targets[n - 1], &targets[0]);
        if let Some(c) = bbox(w, full, |p| last[p] != CLEAR && first[p] == CLEAR) {
            plan[n - 1] = (plan[n - 1].0.union(c), DisposalMethod::Background);
        }
    }
    plan
}

struct Quantized {
    /// RGB triples, the transparent entry included.
    palette: Vec<u8>,
    indices: Vec<u8>,
    transparent: Option<u8>,
}

/// Where a pixel run sits in the frame: its row width and origin, for position-stable dithering.
#[derive(Debug, Clone, Copy)]
struct Place {
    width: usize,
    x0: usize,
    y0: usize,
}

/// Multiplicative hashing: colours are already well spread, SipHash would dominate the cost.
#[derive(Default)]
struct ColorHasher(u64);

impl Hasher for ColorHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u32(&mut self, i: u32) {
        let x = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = x ^ (x >> 29);
    }
}

type ColorMap<V> = HashMap<u32, V, BuildHasherDefault<ColorHasher>>;

/// Unique colours with their counts, and each pixel as an index into them (u32::MAX for
/// transparent). Runs are common, so the last colour short-cuts the hash map.
struct Histogram {
    uniques: Vec<u32>,
    counts: Vec<u32>,
    ids: ColorMap<u32>,
    has_clear: bool,
}

impl Histogram {
    fn new() -> Histogram {
        Histogram { uniques: Vec::new(), counts: Vec::new(), ids: ColorMap::default(), has_clear: false }
    }

    fn add(&mut self, pixels: &[u32], mut pixel_ids: Option<&mut Vec<u32>>) {
        let mut last = (CLEAR, u32::MAX);
        for &p in pixels {
            if p != last.0 {
                let id = if p == CLEAR {
                    u32::MAX
                } else {
                    let (uniques, counts) = (&mut self.uniques, &mut self.counts);
                    *self.ids.entry(p).or_insert_with(|| {
                        uniques.push(p);
                        counts.push(0);
                        uniques.len() as u32 - 1
                    })
                };
                last = (p, id);
            }
            if last.1 == u32::MAX {
                self.has_clear = true;
            } else {
                self.counts[last.1 as usize] += 1;
            }
            if let Some(ids) = pixel_ids.as_deref_mut() {
                ids.push(last.1);
            }
        }
    }
}

/// A palette: exact (every colour of the input has an entry) or quantised in Oklab.
struct Palette {
    rgb: Vec<[u8; 3]>,
    lab: Vec<Oklab>,
    /// For exact palettes, colour → index.
    exact: Option<ColorMap<u8>>,
    transparent: Option<u8>,
}

impl Palette {
    fn build(hist: &Histogram, max_colors: usize, method: Quantizer, samples: impl Fn() -> Vec<Srgb<u8>>) -> Palette {
        let budget = max_colors - usize::from(hist.has_clear);
        let transparent = |n: usize| hist.has_clear.then_some(n as u8);
        if hist.uniques.len() <= budget {
            let rgb: Vec<[u8; 3]> = hist.uniques.iter().map(|&c| rgb(c)).collect();
            let exact = hist.uniques.iter().enumerate().map(|(i, &c)| (c, i as u8)).collect();
            return Palette { transparent: transparent(rgb.len()), rgb, lab: Vec::new(), exact: Some(exact) };
        }
        let srgb: Vec<Srgb<u8>> = hist
            .uniques
            .iter()
            .map(|&c| {
                let [r, g, b] = rgb(c);
                Srgb::new(r, g, b)
            })
            .collect();
        let size = PaletteSize::try_from_usize(budget).unwrap_or(PaletteSize::MAX);
        let lab = srgb8_to_oklab(&srgb);
        let palette_lab: Vec<Oklab> = match method {
            // Wu on the (colour, count) list we already have: no second pass over the pixels.
            Quantizer::Wu => PaletteCounts::new(lab.clone(), hist.counts.clone())
                .ok()
                .and_then(|pc| WuF32x3::run_palette_counts(&pc, BinnerF32x3::oklab_from_srgb8()))
                .map(|wu| wu.palette(size).into_vec())
                .unwrap_or_default(),
            Quantizer::Kmeans => {
                let samples = samples();
                match Pipeline::new()
                    .palette_size(size)
                    .ditherer(None)
                    .dedup(true)
                    .quantize_method(QuantizeMethod::kmeans())
                    .input_slice(&samples)
                {
                    Ok(p) => p.output_oklab_palette().into_vec(),
                    Err(_) => Vec::new(),
                }
            }
        };
        let palette_lab = if palette_lab.is_empty() { vec![lab[0]] } else { palette_lab };
        let rgb: Vec<[u8; 3]> = oklab_to_srgb8(&palette_lab).iter().map(|c| [c.red, c.green, c.blue]).collect();
        Palette { transparent: transparent(rgb.len()), rgb, lab: palette_lab, exact: None }
    }

    /// The palette as a GIF colour table, the transparent entry (black) included.
    fn rgb_table(&self) -> Vec<u8> {
        let mut t: Vec<u8> = self.rgb.iter().flatten().copied().collect();
        if self.transparent.is_some() || t.is_empty() {
            t.extend_from_slice(&[0, 0, 0]);
        }
        t
    }

    fn nearest_rgb(&self, cache: &mut ColorMap<u8>, c: [u8; 3]) -> u8 {
        let key = 0xFF00_0000 | (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
        if let Some(e) = &self.exact {
            if let Some(&i) = e.get(&key) {
                return i;
            }
        }
        if self.lab.is_empty() {
            // An exact palette asked for a colour it lacks (a dithered value): search in RGB.
            let d = |p: &[u8; 3]| (0..3).map(|k| (p[k] as i32 - c[k] as i32).pow(2)).sum::<i32>();
            return (0..self.rgb.len()).min_by_key(|&i| d(&self.rgb[i])).unwrap_or(0) as u8;
        }
        *cache.entry(key).or_insert_with(|| {
            let lab = srgb8_to_oklab(&[Srgb::new(c[0], c[1], c[2])])[0];
            nearest(&self.lab, lab)
        })
    }

    /// Palette indices for a run of pixels (`place.width` per row).
    fn map(&self, pixels: &[u32], place: Place, dither: Dither) -> Quantized {
        let t = self.transparent.unwrap_or(0);
        let mut cache = ColorMap::default();
        // Exact palettes need no dithering.
        let dither = if self.exact.is_some() { Dither::None } else { dither };
        let indices = match dither {
            Dither::None | Dither::Ordered => {
                let mut last = (CLEAR, t);
                pixels
                    .iter()
                    .enumerate()
                    .map(|(i, &p)| {
                        if p == CLEAR {
                            return t;
                        }
                        if dither == Dither::None && p == last.0 {
                            return last.1;
                        }
                        let mut c = rgb(p);
                        if dither == Dither::Ordered {
                            // Colours the palette holds (nearly) exactly stay flat: dithering
                            // them would only add noise to plain areas.
                            let near = self.rgb[self.nearest_rgb(&mut cache, c) as usize];
                            let err: i32 = (0..3).map(|k| (near[k] as i32 - c[k] as i32).pow(2)).sum();
                            if err > ORDERED_EXACT {
                                let (x, y) = (place.x0 + i % place.width, place.y0 + i / place.width);
                                let b = BAYER8[y % 8][x % 8] as i32 * 2 - 63; // -63..=63
                                let amp = ORDERED_SPREAD * b / 63;
                                c = c.map(|v| (v as i32 + amp).clamp(0, 255) as u8);
                            }
                        }
                        let idx = self.nearest_rgb(&mut cache, c);
                        last = (p, idx);
                        idx
                    })
                    .collect()
            }
            Dither::FloydSteinberg => self.floyd_steinberg(pixels, place.width, t, &mut cache),
        };
        let rgb_table = self.rgb_table();
        Quantized { palette: rgb_table, indices, transparent: self.transparent }
    }

    fn floyd_steinberg(&self, pixels: &[u32], width: usize, t: u8, cache: &mut ColorMap<u8>) -> Vec<u8> {
        let width = width.max(1);
        let mut err = vec![[0f32; 3]; 2 * (width + 2)];
        let mut out = Vec::with_capacity(pixels.len());
        for (y, row) in pixels.chunks(width).enumerate() {
            let (cur, next) = if y % 2 == 0 { (0, width + 2) } else { (width + 2, 0) };
            err[next..next + width + 2].iter_mut().for_each(|e| *e = [0.0; 3]);
            for (x, &p) in row.iter().enumerate() {
                if p == CLEAR {
                    out.push(t);
                    continue;
                }
                let c0 = rgb(p);
                let e = err[cur + x + 1];
                let want = [0, 1, 2].map(|k| (c0[k] as f32 + e[k]).clamp(0.0, 255.0));
                let idx = self.nearest_rgb(cache, want.map(|v| v.round() as u8));
                out.push(idx);
                let got = self.rgb[(idx as usize).min(self.rgb.len() - 1)];
                for k in 0..3 {
                    let q = want[k] - got[k] as f32;
                    err[cur + x + 2][k] += q * 7.0 / 16.0;
                    err[next + x][k] += q * 3.0 / 16.0;
                    err[next + x + 1][k] += q * 5.0 / 16.0;
                    err[next + x + 2][k] += q / 16.0;
                }
            }
        }
        out
    }
}

/// Amplitude of the ordered dither in 8-bit steps: about a quarter of the typical distance
/// between the colours of a 256-colour palette.
const ORDERED_SPREAD: i32 = 12;
/// Squared RGB distance under which a colour counts as in the palette (2 levels a channel).
const ORDERED_EXACT: i32 = 12;

const BAYER8: [[u8; 8]; 8] = [
    [0, 32, 8, 40, 2, 34, 10, 42],
    [48, 16, 56, 24, 50, 18, 58, 26],
    [12, 44, 4, 36, 14, 46, 6, 38],
    [60, 28, 52, 20, 62, 30, 54, 22],
    [3, 35, 11, 43, 1, 33, 9, 41],
    [51, 19, 59, 27, 49, 17, 57, 25],
    [15, 47, 7, 39, 13, 45, 5, 37],
    [63, 31, 55, 23, 61, 29, 53, 21],
];

fn samples_of(hist: &Histogram, ids: &[u32]) -> Vec<Srgb<u8>> {
    ids.iter()
        .filter(|&&id| id != u32::MAX)
        .map(|&id| {
            let [r, g, b] = rgb(hist.uniques[id as usize]);
            Srgb::new(r, g, b)
        })
        .collect()
}

fn quantize(pixels: &[u32], max_colors: usize, method: Quantizer, place: Place, dither: Dither) -> Quantized {
    let mut hist = Histogram::new();
    let mut ids = Vec::with_capacity(pixels.len());
    hist.add(pixels, Some(&mut ids));
    let pal = Palette::build(&hist, max_colors, method, || samples_of(&hist, &ids));
    pal.map(pixels, place, dither)
}

/// One palette from every frame's colours.
fn global_palette(targets: &[Vec<u32>], max_colors: usize, method: Quantizer) -> Palette {
    let mut hist = Histogram::new();
    for t in targets {
        hist.add(t, None);
    }
    // k-means samples: each unique colour as often as it occurs, capped for memory.
    let samples = || {
        let total: u64 = hist.counts.iter().map(|&c| c as u64).sum();
        let keep = (total / 1_000_000).max(1);
        hist.uniques
            .iter()
            .zip(&hist.counts)
            .flat_map(|(&c, &n)| {
                let [r, g, b] = rgb(c);
                std::iter::repeat_n(Srgb::new(r, g, b), (n as u64 / keep).max(1) as usize)
            })
            .collect()
    };
    Palette::build(&hist, max_colors, method, samples)
}

fn rgb(c: u32) -> [u8; 3] {
    [(c >> 16) as u8, (c >> 8) as u8, c as u8]
}

fn nearest(palette: &[Oklab], c: Oklab) -> u8 {
    let d = |p: &Oklab| (p.l - c.l).powi(2) + (p.a - c.a).powi(2) + (p.b - c.b).powi(2);
    let mut best = (0, f32::INFINITY);
    for (i, p) in palette.iter().enumerate() {
        let di = d(p);
        if di < best.1 {
            best = (i, di);
        }
    }
    best.0 as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64×32 frame: a left half of 1024 distinct colours, a plain white right half.
    fn gradient() -> Vec<u32> {
        (0..64 * 32)
            .map(|i| {
                let (x, y) = (i % 64, i / 64);
                if x >= 32 {
                    0xFFFF_FFFF
                } else {
                    0xFF00_0000 | ((x * 8) as u32) << 16 | ((y * 8) as u32) << 8 | 0x40
                }
            })
            .collect()
    }

    #[test]
    fn every_dither_keeps_plain_areas_plain_and_stays_close() {
        let px = gradient();
        let place = Place { width: 64, x0: 0, y0: 0 };
        for dither in [Dither::None, Dither::Ordered, Dither::FloydSteinberg] {
            let q = quantize(&px, 16, Quantizer::Wu, place, dither);
            assert!(q.palette.len() <= 16 * 3);
            let white: HashSet<u8> = (0..px.len()).filter(|i| i % 64 >= 32).map(|i| q.indices[i]).collect();
            assert_eq!(white.len(), 1, "{dither:?}: the white half uses {} indices", white.len());
            // Mean error over the gradient, per channel, is within a palette step.
            let err: f64 = (0..px.len())
                .filter(|i| i % 64 < 32)
                .map(|i| {
                    let c = rgb(px[i]);
                    let k = q.indices[i] as usize * 3;
                    (0..3).map(|j| (q.palette[k + j] as f64 - c[j] as f64).abs()).sum::<f64>() / 3.0
                })
                .sum::<f64>()
                / (32.0 * 32.0);
            assert!(err < 20.0, "{dither:?}: mean error {err}");
        }
        // Dithering mixes more palette colours into the gradient than plain mapping does.
        let distinct = |d| {
            let q = quantize(&px, 16, Quantizer::Wu, place, d);
            (0..32).map(|y| q.indices[y * 64 + 5..y * 64 + 9].to_vec()).collect::<HashSet<_>>().len()
        };
        assert!(distinct(Dither::Ordered) >= distinct(Dither::None));
    }

    #[test]
    fn a_global_palette_covers_every_frame() {
        let a = gradient();
        let b: Vec<u32> = a.iter().map(|&p| if p == 0xFFFF_FFFF { CLEAR } else { p ^ 0x0000_3300 }).collect();
        let pal = global_palette(&[a.clone(), b.clone()], 64, Quantizer::Wu);
        assert!(pal.transparent.is_some(), "the second frame has transparency");
        assert!(pal.rgb.len() < 64);
        let q = pal.map(&b, Place { width: 64, x0: 0, y0: 0 }, Dither::None);
        assert_eq!(q.indices[40], pal.transparent.unwrap());
    }
}
