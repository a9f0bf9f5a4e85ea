//! Foreground segmentation: alpha, or distance to the border's background colour,
//! cleaned by morphology and connected components.

use wakey_core::Rect;

use crate::{DecodedGif, MotionError};

/// A binary image, row-major, `true` = character.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    pub width: u32,
    pub height: u32,
    pub data: Vec<bool>,
}

impl Mask {
    /// Centroid and per-axis standard deviations of the set pixels (at least 0.5 px).
    pub fn moments(&self) -> Option<(f64, f64, f64, f64)> {
        let w = self.width as usize;
        let (mut sx, mut sy, mut sxx, mut syy, mut n) = (0.0, 0.0, 0.0, 0.0, 0usize);
        for (i, _) in self.data.iter().enumerate().filter(|(_, &b)| b) {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            sx += x;
            sy += y;
            sxx += x * x;
            syy += y * y;
            n += 1;
        }
        if n == 0 {
            return None;
        }
        let k = n as f64;
        let (mx, my) = (sx / k, sy / k);
        Some((mx, my, (sxx / k - mx * mx).max(0.25).sqrt(), (syy / k - my * my).max(0.25).sqrt()))
    }

    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, data: vec![false; width as usize * height as usize] }
    }

    /// `false` outside the image.
    pub fn get(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return false;
        }
        self.data[y as usize * self.width as usize + x as usize]
    }

    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }

    /// Bounding box of the set pixels (pixel edges: a single pixel at (3, 4) gives
    /// 3..4 × 4..5), or `None` when empty.
    pub fn bounds(&self) -> Option<Rect> {
        let w = self.width as usize;
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for (i, _) in self.data.iter().enumerate().filter(|(_, &b)| b) {
            let (x, y) = (i % w, i / w);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
        }
        (x0 != usize::MAX).then(|| Rect::new(x0 as f64, y0 as f64, x1 as f64, y1 as f64))
    }

    /// Intersection over union; two empty masks count as identical (1.0).
    pub fn iou(&self, other: &Mask) -> f64 {
        let (mut i, mut u) = (0usize, 0usize);
        for (&a, &b) in self.data.iter().zip(&other.data) {
            i += usize::from(a && b);
            u += usize::from(a || b);
        }
        if u == 0 {
            1.0
        } else {
            i as f64 / u as f64
        }
    }

    /// Morphological dilation by a (2r+1)² square (separable).
    pub fn dilate(&self, r: usize) -> Mask {
        self.square_filter(r, true)
    }

    /// Morphological erosion by a (2r+1)² square; outside the image counts as unset.
    pub fn erode(&self, r: usize) -> Mask {
        self.square_filter(r, false)
    }

    /// Opening: removes specks and hairlines thinner than 2r+1.
    pub fn open(&self, r: usize) -> Mask {
        self.erode(r).dilate(r)
    }

    /// Closing: fills gaps and pinholes narrower than 2r+1.
    pub fn close(&self, r: usize) -> Mask {
        // Pad so that closing does not erode shapes touching the border.
        let p = r as u32;
        let mut padded = Mask::new(self.width + 2 * p, self.height + 2 * p);
        for y in 0..self.height {
            for x in 0..self.width {
                padded.data[((y + p) * padded.width + x + p) as usize] = self.data[(y * self.width + x) as usize];
            }
        }
        let c = padded.dilate(r).erode_keep_border(r);
        let mut out = Mask::new(self.width, self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                out.data[(y * self.width + x) as usize] = c.data[((y + p) * c.width + x + p) as usize];
            }
        }
        out
    }

    fn erode_keep_border(&self, r: usize) -> Mask {
        // Erosion where outside counts as set, so padding does not bite.
        let inv = Mask { width: self.width, height: self.height, data: self.data.iter().map(|b| !b).collect() };
        let d = inv.dilate(r);
        Mask { width: self.width, height: self.height, data: d.data.iter().map(|b| !b).collect() }
    }

    fn square_filter(&self, r: usize, dilate: bool) -> Mask {
        if r == 0 {
            return self.clone();
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let full = (2 * r + 1) as u32;
        let keep = |n: u32| if dilate { n > 0 } else { n == full };
        // Running count of set pixels in the window: along rows, then down columns
        // (row by row, with one counter per column, to stay cache-friendly).
        let mut tmp = vec![false; w * h];
        for y in 0..h {
            let row = &self.data[y * w..(y + 1) * w];
            let mut n: u32 = row[..r.min(w)].iter().map(|&b| u32::from(b)).sum();
            for x in 0..w {
                if x + r < w {
                    n += u32::from(row[x + r]);
                }
                if x > r {
                    n -= u32::from(row[x - r - 1]);
                }
                tmp[y * w + x] = keep(n);
            }
        }
        let mut out = vec![false; w * h];
        let mut cols = vec![0u32; w];
        for y in 0..r.min(h) {
            for (c, &b) in cols.iter_mut().zip(&tmp[y * w..(y + 1) * w]) {
                *c += u32::from(b);
            }
        }
        for y in 0..h {
            if y + r < h {
                for (c, &b) in cols.iter_mut().zip(&tmp[(y + r) * w..(y + r + 1) * w]) {
                    *c += u32::from(b);
                }
            }
            if y > r {
                for (c, &b) in cols.iter_mut().zip(&tmp[(y - r - 1) * w..(y - r) * w]) {
                    *c -= u32::from(b);
                }
            }
            for (o, &c) in out[y * w..(y + 1) * w].iter_mut().zip(&cols) {
                *o = keep(c);
            }
        }
        Mask { width: self.width, height: self.height, data: out }
    }

    /// 4-connected component labels (0 = unset, 1.. = component) and each component's
    /// size, indexed by label − 1.
    pub fn components(&self) -> (Vec<u32>, Vec<usize>) {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut labels = vec![0u32; w * h];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        for start in 0..w * h {
            if !self.data[start] || labels[start] != 0 {
                continue;
            }
            let label = sizes.len() as u32 + 1;
            let mut size = 0;
            labels[start] = label;
            stack.push(start);
            while let Some(i) = stack.pop() {
                size += 1;
                let (x, y) = (i % w, i / w);
                let mut visit = |j: usize| {
                    if self.data[j] && labels[j] == 0 {
                        labels[j] = label;
                        stack.push(j);
                    }
                };
                if x > 0 {
                    visit(i - 1);
                }
                if x + 1 < w {
                    visit(i + 1);
                }
                if y > 0 {
                    visit(i - w);
                }
                if y + 1 < h {
                    visit(i + w);
                }
            }
            sizes.push(size);
        }
        (labels, sizes)
    }

    /// Keeps components of at least `min_fraction` of the largest one's size.
    pub fn keep_large_components(&self, min_fraction: f64) -> Mask {
        let (labels, sizes) = self.components();
        let Some(&largest) = sizes.iter().max() else {
            return self.clone();
        };
        let min = (largest as f64 * min_fraction).ceil() as usize;
        let data = labels.iter().map(|&l| l > 0 && sizes[l as usize - 1] >= min).collect();
        Mask { width: self.width, height: self.height, data }
    }

    /// Fills holes (unset regions not connected to the image border) smaller than
    /// `max_area` pixels, e.g. white eyes of a character on white.
    pub fn fill_holes(&self, max_area: usize) -> Mask {
        let inv = Mask { width: self.width, height: self.height, data: self.data.iter().map(|b| !b).collect() };
        let (labels, sizes) = inv.components();
        let (w, h) = (self.width as usize, self.height as usize);
        let mut touches = vec![false; sizes.len()];
        for i in 0..w * h {
            let (x, y) = (i % w, i / w);
            if (x == 0 || y == 0 || x + 1 == w || y + 1 == h) && labels[i] > 0 {
                touches[labels[i] as usize - 1] = true;
            }
        }
        let data = self
            .data
            .iter()
            .zip(&labels)
            .map(|(&b, &l)| b || (l > 0 && !touches[l as usize - 1] && sizes[l as usize - 1] <= max_area))
            .collect();
        Mask { width: self.width, height: self.height, data }
    }
}

/// The background colour: per-channel median of the opaque border pixels (white when
/// the border is all transparent).
pub fn estimate_background(rgba: &[u8], width: u32, height: u32) -> [u8; 3] {
    let (w, h) = (width as usize, height as usize);
    let mut ch: [Vec<u8>; 3] = Default::default();
    let mut push = |x: usize, y: usize| {
        let i = (y * w + x) * 4;
        if let Some(p) = rgba.get(i..i + 4) {
            if p[3] >= 128 {
                for c in 0..3 {
                    ch[c].push(p[c]);
                }
            }
        }
    };
    for x in 0..w {
        push(x, 0);
        if h > 1 {
            push(x, h - 1);
        }
    }
    for y in 1..h.saturating_sub(1) {
        push(0, y);
        if w > 1 {
            push(w - 1, y);
        }
    }
    let mut out = [255u8; 3];
    for c in 0..3 {
        if !ch[c].is_empty() {
            ch[c].sort_unstable();
            out[c] = ch[c][ch[c].len() / 2];
        }
    }
    out
}

/// Colour distance above which a pixel is foreground: max channel difference. A
/// mid-way anti-aliased edge pixel against a dark outline is well above it; JPEG-ish
/// noise and dithering of a flat background stay below.
const THRESHOLD: i32 = 48;

/// Foreground of one RGBA canvas. Pixels with alpha < 128 are background when the
/// image has any transparency; otherwise a pixel is foreground when it is far from
/// `background` (default: [`estimate_background`]). The raw mask is closed (gaps in
/// outlines, anti-aliasing), components smaller than 5% of the largest (specks,
/// dithering, noise) are dropped and enclosed holes filled.
pub fn foreground_mask_rgba(rgba: &[u8], width: u32, height: u32, background: Option<[u8; 3]>) -> Mask {
    let n = width as usize * height as usize;
    let mut mask = Mask::new(width, height);
    if rgba.len() < n * 4 || n == 0 {
        return mask;
    }
    let transparent = rgba.chunks_exact(4).take(n).any(|p| p[3] < 128);
    let bg = background.unwrap_or_else(|| estimate_background(rgba, width, height));
    for (m, p) in mask.data.iter_mut().zip(rgba.chunks_exact(4)) {
        *m = if p[3] < 128 {
            false
        } else if transparent && background.is_none() {
            true
        } else {
            let d = (0..3).map(|c| (i32::from(p[c]) - i32::from(bg[c])).abs()).max().unwrap_or(0);
            d > THRESHOLD
        };
    }
    // Enclosed background is the character's own colour: cartoon characters are often
    // white on white, drawn by their outline only.
    // No opening: it would erase the 1-px outlines many characters are drawn with;
    // specks and dithering go with the small components instead.
    let base = mask.close(2).keep_large_components(0.05);
    // Outlines often have small gaps (an open mouth, a leg): also fill what a
    // coarser closing encloses, without keeping that closing's bridges.
    let coarse = base.close(5);
    let enclosed = coarse.fill_holes(usize::MAX);
    let data = base.data.iter().zip(&enclosed.data).zip(&coarse.data).map(|((&b, &e), &c)| b || (e && !c)).collect();
    Mask { width, height, data }.fill_holes(usize::MAX)
}

/// Foreground of frame `frame` (0-based) of a decoded GIF; see [`foreground_mask_rgba`].
pub fn foreground_mask(gif: &DecodedGif, frame: usize, background: Option<[u8; 3]>) -> Result<Mask, MotionError> {
    let f = gif.frames.get(frame).ok_or(MotionError::FrameOutOfRange { index: frame, count: gif.frames.len() })?;
    Ok(foreground_mask_rgba(&f.rgba, gif.width, gif.height, background))
}
