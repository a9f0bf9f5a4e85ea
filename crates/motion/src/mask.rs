//! Foreground segmentation: alpha, or distance to the border's background colour,
//! cleaned by morphology and connected components.

use wakey_core::Rect;

use crate::{DecodedGif, MotionError};

/// A binary image, row-major, `true` = character.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    /// Width, in pixels.
    pub width: u32,
    /// Height, in pixels.
    pub height: u32,
    /// `width × height` flags, row by row.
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

    /// An all-background mask of `width × height`.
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

    /// Number of character pixels.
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
        Bits::from_mask(self).dilate(r, false).to_mask()
    }

    /// Morphological erosion by a (2r+1)² square; outside the image counts as unset.
    pub fn erode(&self, r: usize) -> Mask {
        // Erosion is the complement's dilation, with outside set in the complement.
        Bits::from_mask(self).not().dilate(r, true).not().to_mask()
    }

    /// Opening: removes specks and hairlines thinner than 2r+1.
    pub fn open(&self, r: usize) -> Mask {
        self.erode(r).dilate(r)
    }

    /// Closing: fills gaps and pinholes narrower than 2r+1.
    pub fn close(&self, r: usize) -> Mask {
        Bits::from_mask(self).close(r).to_mask()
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
        Bits::from_mask(self).keep_large_components(min_fraction).to_mask()
    }

    /// Fills holes (unset regions not connected to the image border) smaller than
    /// `max_area` pixels, e.g. white eyes of a character on white.
    pub fn fill_holes(&self, max_area: usize) -> Mask {
        Bits::from_mask(self).fill_holes(max_area).to_mask()
    }
}

/// A binary image as rows of bits (pixel x of a row is bit x % 64 of word x / 64;
/// bits past the width are always zero): morphology and labelling then work on 64
/// pixels at a time, or on runs of pixels.
#[derive(Clone)]
struct Bits {
    w: usize,
    h: usize,
    /// Words per row.
    words: usize,
    data: Vec<u64>,
}

/// A horizontal run of set pixels `x0..x1` on row `y`.
#[derive(Clone, Copy)]
struct Run {
    y: usize,
    x0: usize,
    x1: usize,
}

impl Bits {
    fn new(w: usize, h: usize) -> Bits {
        let words = w.div_ceil(64);
        Bits { w, h, words, data: vec![0; words * h] }
    }

    fn from_mask(mask: &Mask) -> Bits {
        let (w, h) = (mask.width as usize, mask.height as usize);
        let mut b = Bits::new(w, h);
        for (y, row) in mask.data.chunks_exact(w.max(1)).take(h).enumerate() {
            let out = &mut b.data[y * b.words..(y + 1) * b.words];
            for (x, _) in row.iter().enumerate().filter(|(_, &v)| v) {
                out[x / 64] |= 1 << (x % 64);
            }
        }
        b
    }

    fn to_mask(&self) -> Mask {
        let mut m = Mask::new(self.w as u32, self.h as u32);
        for (y, row) in m.data.chunks_exact_mut(self.w.max(1)).take(self.h).enumerate() {
            let bits = &self.data[y * self.words..(y + 1) * self.words];
            for (x, v) in row.iter_mut().enumerate() {
                *v = bits[x / 64] >> (x % 64) & 1 == 1;
            }
        }
        m
    }

    /// Mask of the valid bits of a row's last word.
    fn tail(&self) -> u64 {
        match self.w % 64 {
            0 => !0,
            b => (1u64 << b) - 1,
        }
    }

    fn not(mut self) -> Bits {
        let tail = self.tail();
        for row in self.data.chunks_exact_mut(self.words.max(1)) {
            for v in row.iter_mut() {
                *v = !*v;
            }
            if let Some(last) = row.last_mut() {
                *last &= tail;
            }
        }
        self
    }

    /// The pixels `pad..w − pad` × `pad..h − pad`.
    fn crop(&self, pad: usize) -> Bits {
        let mut out = Bits::new(self.w - 2 * pad, self.h - 2 * pad);
        for y in 0..out.h {
            let src = &self.data[(y + pad) * self.words..(y + pad + 1) * self.words];
            let dst = &mut out.data[y * out.words..(y + 1) * out.words];
            shift_down(src, dst, pad, 0);
        }
        let tail = out.tail();
        for row in out.data.chunks_exact_mut(out.words.max(1)) {
            if let Some(last) = row.last_mut() {
                *last &= tail;
            }
        }
        out
    }

    /// Dilation by a (2r+1)² square; pixels outside the image count as `outside`.
    fn dilate(&self, r: usize, outside: bool) -> Bits {
        if r == 0 || self.w == 0 || self.h == 0 {
            return self.clone();
        }
        let fill = if outside { !0u64 } else { 0 };
        let (nw, tail) = (self.words, self.tail());
        // Along rows: OR of the row shifted by −r..=r.
        let mut tmp = vec![0u64; self.data.len()];
        let mut src = vec![0u64; nw];
        let mut shifted = vec![0u64; nw];
        for (row, out) in self.data.chunks_exact(nw).zip(tmp.chunks_exact_mut(nw)) {
            src.copy_from_slice(row);
            // The bits past the width are outside the image too.
            src[nw - 1] |= fill & !tail;
            out.copy_from_slice(&src);
            for s in 1..=r {
                shift_down(&src, &mut shifted, s, fill);
                out.iter_mut().zip(&shifted).for_each(|(o, v)| *o |= v);
                shift_up(&src, &mut shifted, s, fill);
                out.iter_mut().zip(&shifted).for_each(|(o, v)| *o |= v);
            }
            out[nw - 1] &= tail;
        }
        // Down columns: OR of the rows y − r..=y + r.
        let mut out = Bits { w: self.w, h: self.h, words: nw, data: vec![0; self.data.len()] };
        let full = if outside { tail } else { 0 };
        for y in 0..self.h {
            let dst = &mut out.data[y * nw..(y + 1) * nw];
            if outside && (y < r || y + r >= self.h) {
                dst.fill(!0);
                dst[nw - 1] = full;
                continue;
            }
            for t in y.saturating_sub(r)..(y + r + 1).min(self.h) {
                dst.iter_mut().zip(&tmp[t * nw..(t + 1) * nw]).for_each(|(o, v)| *o |= v);
            }
        }
        out
    }

    /// Closing by a (2r+1)² square that does not erode shapes touching the border:
    /// dilate on a padded canvas, then erode with outside counted as set.
    fn close(&self, r: usize) -> Bits {
        if r == 0 {
            return self.clone();
        }
        let padded = self.pad(r);
        padded.dilate(r, false).not().dilate(r, false).not().crop(r)
    }

    /// The image with `pad` unset pixels added on every side.
    fn pad(&self, pad: usize) -> Bits {
        let mut out = Bits::new(self.w + 2 * pad, self.h + 2 * pad);
        for y in 0..self.h {
            let src = &self.data[y * self.words..(y + 1) * self.words];
            let dst = &mut out.data[(y + pad) * out.words..(y + pad + 1) * out.words];
            shift_up_into(src, dst, pad);
        }
        out
    }

    /// The runs of set pixels, row by row, left to right.
    fn runs(&self) -> Vec<Run> {
        let mut runs = Vec::new();
        for y in 0..self.h {
            let row = &self.data[y * self.words..(y + 1) * self.words];
            let mut x = 0;
            while x < self.w {
                let (wi, b) = (x / 64, x % 64);
                let v = row[wi] >> b;
                if v == 0 {
                    x = (wi + 1) * 64;
                    continue;
                }
                let x0 = x + v.trailing_zeros() as usize;
                // Find the end of the run: the first unset bit from x0.
                let mut x1 = x0;
                loop {
                    let (wi, b) = (x1 / 64, x1 % 64);
                    if wi >= self.words {
                        break;
                    }
                    let ones = (!(row[wi] >> b)).trailing_zeros() as usize;
                    let ones = ones.min(64 - b);
                    x1 += ones;
                    if b + ones < 64 {
                        break;
                    }
                }
                let x1 = x1.min(self.w);
                runs.push(Run { y, x0, x1 });
                x = x1;
            }
        }
        runs
    }

    /// 4-connected components of the runs: each run's root index (union-find over
    /// runs that overlap on consecutive rows).
    fn run_roots(runs: &[Run]) -> Vec<usize> {
        let mut parent: Vec<usize> = (0..runs.len()).collect();
        fn find(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        // `prev` is the first run of the previous row, `cur` of this row.
        let (mut prev, mut cur) = (0, 0);
        for i in 0..runs.len() {
            if i > 0 && runs[i].y != runs[i - 1].y {
                prev = if runs[i].y == runs[i - 1].y + 1 { cur } else { i };
                cur = i;
            }
            // Runs of the previous row that end before this run starts cannot touch
            // the later runs of this row either.
            while prev < cur && runs[prev].x1 <= runs[i].x0 {
                prev += 1;
            }
            let mut j = prev;
            while j < cur && runs[j].x0 < runs[i].x1 {
                if runs[j].x1 > runs[i].x0 {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    if a != b {
                        parent[a.max(b)] = a.min(b);
                    }
                }
                j += 1;
            }
        }
        (0..runs.len()).map(|i| find(&mut parent, i)).collect()
    }

    fn set_run(&mut self, r: &Run) {
        let row = &mut self.data[r.y * self.words..(r.y + 1) * self.words];
        for x in r.x0..r.x1 {
            row[x / 64] |= 1 << (x % 64);
        }
    }

    /// See [`Mask::keep_large_components`].
    fn keep_large_components(&self, min_fraction: f64) -> Bits {
        let runs = self.runs();
        let roots = Bits::run_roots(&runs);
        let mut sizes = vec![0usize; runs.len()];
        for (r, &root) in runs.iter().zip(&roots) {
            sizes[root] += r.x1 - r.x0;
        }
        let Some(&largest) = sizes.iter().max() else {
            return self.clone();
        };
        let min = (largest as f64 * min_fraction).ceil() as usize;
        let mut out = Bits::new(self.w, self.h);
        for (r, &root) in runs.iter().zip(&roots) {
            if sizes[root] >= min {
                out.set_run(r);
            }
        }
        out
    }

    /// See [`Mask::fill_holes`].
    fn fill_holes(&self, max_area: usize) -> Bits {
        let runs = self.clone().not().runs();
        let roots = Bits::run_roots(&runs);
        let mut sizes = vec![0usize; runs.len()];
        let mut touches = vec![false; runs.len()];
        for (r, &root) in runs.iter().zip(&roots) {
            sizes[root] += r.x1 - r.x0;
            touches[root] |= r.y == 0 || r.y + 1 == self.h || r.x0 == 0 || r.x1 == self.w;
        }
        let mut out = self.clone();
        for (r, &root) in runs.iter().zip(&roots) {
            if !touches[root] && sizes[root] <= max_area {
                out.set_run(r);
            }
        }
        out
    }
}

/// `dst[x] = src[x + s]` over a row of words; bits past the end read as `fill`.
fn shift_down(src: &[u64], dst: &mut [u64], s: usize, fill: u64) {
    let (q, b) = (s / 64, s % 64);
    let get = |j: usize| src.get(j).copied().unwrap_or(fill);
    for (i, d) in dst.iter_mut().enumerate() {
        *d = if b == 0 { get(i + q) } else { (get(i + q) >> b) | (get(i + q + 1) << (64 - b)) };
    }
}

/// `dst[x] = src[x − s]` over a row of words; bits before the start read as `fill`.
fn shift_up(src: &[u64], dst: &mut [u64], s: usize, fill: u64) {
    let (q, b) = (s / 64, s % 64);
    let get = |j: usize| if j < q { fill } else { src.get(j - q).copied().unwrap_or(fill) };
    for (i, d) in dst.iter_mut().enumerate() {
        *d = if b == 0 {
            get(i)
        } else {
            let lo = if i == 0 { fill } else { get(i - 1) };
            (get(i) << b) | (lo >> (64 - b))
        };
    }
}

/// [`shift_up`] with zero fill into a longer row (`dst` may have more words).
fn shift_up_into(src: &[u64], dst: &mut [u64], s: usize) {
    let (q, b) = (s / 64, s % 64);
    for (i, &v) in src.iter().enumerate() {
        if let Some(d) = dst.get_mut(i + q) {
            *d |= v << b;
        }
        if b > 0 {
            if let Some(d) = dst.get_mut(i + q + 1) {
                *d |= v >> (64 - b);
            }
        }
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
    if rgba.len() < n * 4 || n == 0 {
        return Mask::new(width, height);
    }
    let transparent = rgba.chunks_exact(4).take(n).any(|p| p[3] < 128);
    let bg = background.unwrap_or_else(|| estimate_background(rgba, width, height));
    let (w, h) = (width as usize, height as usize);
    let mut raw = Bits::new(w, h);
    for (y, row) in rgba[..n * 4].chunks_exact(w * 4).enumerate() {
        let out = &mut raw.data[y * raw.words..(y + 1) * raw.words];
        for (x, p) in row.chunks_exact(4).enumerate() {
            let set = if p[3] < 128 {
                false
            } else if transparent && background.is_none() {
                true
            } else {
                let d = (0..3).map(|c| (i32::from(p[c]) - i32::from(bg[c])).abs()).max().unwrap_or(0);
                d > THRESHOLD
            };
            out[x / 64] |= u64::from(set) << (x % 64);
        }
    }
    // Enclosed background is the character's own colour: cartoon characters are often
    // white on white, drawn by their outline only.
    // No opening: it would erase the 1-px outlines many characters are drawn with;
    // specks and dithering go with the small components instead.
    let base = raw.close(2).keep_large_components(0.05);
    // Outlines often have small gaps (an open mouth, a leg): also fill what a
    // coarser closing encloses, without keeping that closing's bridges.
    let coarse = base.close(5);
    let enclosed = coarse.fill_holes(usize::MAX);
    let mut merged = base;
    for ((m, &e), &c) in merged.data.iter_mut().zip(&enclosed.data).zip(&coarse.data) {
        *m |= e & !c;
    }
    merged.fill_holes(usize::MAX).to_mask()
}

/// Foreground of frame `frame` (0-based) of a decoded GIF; see [`foreground_mask_rgba`].
pub fn foreground_mask(gif: &DecodedGif, frame: usize, background: Option<[u8; 3]>) -> Result<Mask, MotionError> {
    let f = gif.frames.get(frame).ok_or(MotionError::FrameOutOfRange { index: frame, count: gif.frames.len() })?;
    Ok(foreground_mask_rgba(&f.rgba, gif.width, gif.height, background))
}

#[cfg(test)]
mod tests {
    //! The bit-packed morphology and run labelling against direct per-pixel versions.
    use super::*;

    fn random_mask(w: u32, h: u32, seed: u32, density: u32) -> Mask {
        let mut s = seed.max(1);
        let mut m = Mask::new(w, h);
        for v in &mut m.data {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            *v = s % 100 < density;
        }
        m
    }

    /// Square-window filter; pixels outside the image count as `outside`.
    fn naive_filter(m: &Mask, r: usize, dilate: bool, outside: bool) -> Mask {
        let mut out = Mask::new(m.width, m.height);
        let r = r as i64;
        for y in 0..i64::from(m.height) {
            for x in 0..i64::from(m.width) {
                let mut any = false;
                let mut all = true;
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (u, v) = (x + dx, y + dy);
                        let inside = u >= 0 && v >= 0 && u < i64::from(m.width) && v < i64::from(m.height);
                        let b = if inside { m.get(u, v) } else { outside };
                        any |= b;
                        all &= b;
                    }
                }
                out.data[(y * i64::from(m.width) + x) as usize] = if dilate { any } else { all };
            }
        }
        out
    }

    fn naive_close(m: &Mask, r: usize) -> Mask {
        let p = r as u32;
        let mut padded = Mask::new(m.width + 2 * p, m.height + 2 * p);
        for y in 0..m.height {
            for x in 0..m.width {
                padded.data[((y + p) * padded.width + x + p) as usize] = m.data[(y * m.width + x) as usize];
            }
        }
        let c = naive_filter(&naive_filter(&padded, r, true, false), r, false, true);
        let mut out = Mask::new(m.width, m.height);
        for y in 0..m.height {
            for x in 0..m.width {
                out.data[(y * m.width + x) as usize] = c.data[((y + p) * c.width + x + p) as usize];
            }
        }
        out
    }

    fn naive_keep_large(m: &Mask, frac: f64) -> Mask {
        let (labels, sizes) = m.components();
        let Some(&largest) = sizes.iter().max() else { return m.clone() };
        let min = (largest as f64 * frac).ceil() as usize;
        Mask { data: labels.iter().map(|&l| l > 0 && sizes[l as usize - 1] >= min).collect(), ..m.clone() }
    }

    fn naive_fill_holes(m: &Mask, max_area: usize) -> Mask {
        let inv = Mask { data: m.data.iter().map(|b| !b).collect(), ..m.clone() };
        let (labels, sizes) = inv.components();
        let (w, h) = (m.width as usize, m.height as usize);
        let mut touches = vec![false; sizes.len()];
        for (i, &l) in labels.iter().enumerate() {
            let (x, y) = (i % w, i / w);
            if (x == 0 || y == 0 || x + 1 == w || y + 1 == h) && l > 0 {
                touches[l as usize - 1] = true;
            }
        }
        let data = m
            .data
            .iter()
            .zip(&labels)
            .map(|(&b, &l)| b || (l > 0 && !touches[l as usize - 1] && sizes[l as usize - 1] <= max_area))
            .collect();
        Mask { data, ..m.clone() }
    }

    #[test]
    fn bit_morphology_and_labelling_match_the_per_pixel_definitions() {
        let sizes = [(1, 1), (1, 7), (7, 1), (63, 5), (64, 9), (65, 8), (130, 12), (20, 20)];
        for (i, &(w, h)) in sizes.iter().enumerate() {
            for density in [10, 45, 70, 95] {
                let m = random_mask(w, h, 17 + i as u32 * 101 + density, density);
                for r in [1, 2, 5] {
                    assert_eq!(m.dilate(r), naive_filter(&m, r, true, false), "dilate {w}×{h} r{r}");
                    assert_eq!(m.erode(r), naive_filter(&m, r, false, false), "erode {w}×{h} r{r}");
                    assert_eq!(m.close(r), naive_close(&m, r), "close {w}×{h} r{r}");
                }
                assert_eq!(m.dilate(0), m);
                // Windows wider than a 64-bit word.
                if w == 130 {
                    assert_eq!(m.dilate(70), naive_filter(&m, 70, true, false), "dilate {w}×{h} r70");
                    assert_eq!(m.erode(65), naive_filter(&m, 65, false, false), "erode {w}×{h} r65");
                }
                for frac in [0.0, 0.05, 0.5, 1.0] {
                    assert_eq!(m.keep_large_components(frac), naive_keep_large(&m, frac), "keep {w}×{h}");
                }
                for area in [0, 3, usize::MAX] {
                    assert_eq!(m.fill_holes(area), naive_fill_holes(&m, area), "fill {w}×{h}");
                }
            }
        }
    }
}
