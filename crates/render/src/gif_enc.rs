use std::borrow::Cow;
use std::collections::HashMap;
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

/// GIF encoding options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GifOptions {
    /// Colour that partly transparent pixels are composited over (GIF has 1-bit alpha).
    /// Pick the colour of the page the GIF will sit on. RGBA for symmetry with
    /// [`Background`]; the alpha is ignored.
    pub matte: [u8; 4],
    /// Pixels with alpha below this are fully transparent; 128 means "below 50 %".
    pub alpha_threshold: u8,
    pub quantizer: Quantizer,
    /// Colours per frame palette, transparent entry included: 2..=256.
    pub max_colors: u16,
    /// Encode only the rectangle that changed since the previous frame (much smaller files).
    pub optimize: bool,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            matte: [255, 255, 255, 255],
            alpha_threshold: 128,
            quantizer: Quantizer::Wu,
            max_colors: 256,
            optimize: true,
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
        GifOptions {
            matte,
            ..GifOptions::default()
        }
    }
}

/// A pixel after alpha thresholding: 0 is transparent, else `0xFF_RRGGBB`.
const CLEAR: u32 = 0;

/// Encodes an animated GIF that loops forever. Every frame is kept with its own delay
/// (rounded to centiseconds, at least 2 cs, since browsers slow down shorter delays).
/// Each frame gets its own palette: exact when it has few colours, else quantised.
pub fn encode_gif(
    frames: &[Rgba],
    delays_ms: &[u32],
    opts: &GifOptions,
) -> Result<Vec<u8>, RenderError> {
    // The shared check's side limit (16384) is within GIF's 16-bit sizes.
    let (w, h) = crate::check_frames(frames, delays_ms)?;
    let targets: Vec<Vec<u32>> = frames.iter().map(|f| flatten(f, opts)).collect();
    let plan = plan_rects(&targets, w as usize, h as usize, opts.optimize);

    let err = |e: gif::EncodingError| RenderError::Gif(e.to_string());
    let mut out = Vec::new();
    {
        let mut enc = Encoder::new(&mut out, w as u16, h as u16, &[]).map_err(err)?;
        enc.set_repeat(Repeat::Infinite).map_err(err)?;
        let max_colors = opts.max_colors.clamp(2, 256) as usize;
        for (i, t) in targets.iter().enumerate() {
            let (r, dispose) = plan[i];
            let mut pixels = Vec::with_capacity(r.area());
            for y in r.y0..r.y1 {
                pixels.extend_from_slice(&t[y * w as usize + r.x0..y * w as usize + r.x1]);
            }
            let q = quantize(&pixels, max_colors, opts.quantizer);
            let frame = Frame {
                delay: (delays_ms[i].saturating_add(5) / 10).clamp(2, u16::MAX as u32) as u16,
                dispose,
                transparent: q.transparent,
                left: r.x0 as u16,
                top: r.y0 as u16,
                width: (r.x1 - r.x0) as u16,
                height: (r.y1 - r.y0) as u16,
                palette: Some(q.palette),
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
        R {
            x0: self.x0.min(o.x0),
            y0: self.y0.min(o.y0),
            x1: self.x1.max(o.x1),
            y1: self.y1.max(o.y1),
        }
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
        let last = (first..within.x1)
            .rev()
            .find(|&x| pred(row + x))
            .unwrap_or(first);
        out = union(
            out,
            Some(R {
                x0: first,
                y0: y,
                x1: last + 1,
                y1: y + 1,
            }),
        );
    }
    out
}

/// Chooses each frame's rectangle and disposal so that the displayed picture equals every
/// target frame. Drawing a transparent index leaves the old pixel showing, so where a pixel
/// turns transparent the previous frame is disposed to background (cleared) and grown to cover
/// that pixel; the next frame then redraws whatever of itself lies in the cleared area.
fn plan_rects(
    targets: &[Vec<u32>],
    w: usize,
    h: usize,
    optimize: bool,
) -> Vec<(R, DisposalMethod)> {
    let full = R {
        x0: 0,
        y0: 0,
        x1: w,
        y1: h,
    };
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
        plan[i].0 = r.unwrap_or(R {
            x0: 0,
            y0: 0,
            x1: 1,
            y1: 1,
        });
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

fn quantize(pixels: &[u32], max_colors: usize, method: Quantizer) -> Quantized {
    // Unique colours with their counts, and each pixel as an index into them (u32::MAX for
    // transparent). Runs are common, so the last colour short-cuts the hash map.
    let mut ids: ColorMap<u32> = ColorMap::default();
    let mut uniques: Vec<u32> = Vec::new();
    let mut counts: Vec<u32> = Vec::new();
    let mut pixel_ids = Vec::with_capacity(pixels.len());
    let mut last = (CLEAR, u32::MAX);
    let mut has_clear = false;
    for &p in pixels {
        if p != last.0 {
            let id = if p == CLEAR {
                u32::MAX
            } else {
                *ids.entry(p).or_insert_with(|| {
                    uniques.push(p);
                    counts.push(0);
                    uniques.len() as u32 - 1
                })
            };
            last = (p, id);
        }
        if last.1 == u32::MAX {
            has_clear = true;
        } else {
            counts[last.1 as usize] += 1;
        }
        pixel_ids.push(last.1);
    }
    let budget = max_colors - usize::from(has_clear);

    // Palette colours, and the palette index of each unique colour.
    let (colors, unique_to_palette): (Vec<[u8; 3]>, Vec<u8>) = if uniques.len() <= budget {
        let colors = uniques.iter().map(|&c| rgb(c)).collect();
        (colors, (0..uniques.len()).map(|i| i as u8).collect())
    } else {
        let srgb: Vec<Srgb<u8>> = uniques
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
            Quantizer::Wu => PaletteCounts::new(lab.clone(), counts)
                .ok()
                .and_then(|pc| WuF32x3::run_palette_counts(&pc, BinnerF32x3::oklab_from_srgb8()))
                .map(|wu| wu.palette(size).into_vec())
                .unwrap_or_default(),
            Quantizer::Kmeans => {
                let samples: Vec<Srgb<u8>> = pixel_ids
                    .iter()
                    .filter(|&&id| id != u32::MAX)
                    .map(|&id| srgb[id as usize])
                    .collect();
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
        let palette_lab = if palette_lab.is_empty() {
            vec![lab[0]]
        } else {
            palette_lab
        };
        let palette = oklab_to_srgb8(&palette_lab)
            .iter()
            .map(|c| [c.red, c.green, c.blue])
            .collect();
        let map = lab.iter().map(|&u| nearest(&palette_lab, u)).collect();
        (palette, map)
    };

    let transparent = has_clear.then_some(colors.len() as u8);
    let t = transparent.unwrap_or(0);
    let indices = pixel_ids
        .iter()
        .map(|&id| {
            if id == u32::MAX {
                t
            } else {
                unique_to_palette[id as usize]
            }
        })
        .collect();
    let mut palette: Vec<u8> = colors.iter().flatten().copied().collect();
    if has_clear || palette.is_empty() {
        palette.extend_from_slice(&[0, 0, 0]);
    }
    Quantized {
        palette,
        indices,
        transparent,
    }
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
