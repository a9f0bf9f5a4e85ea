use kurbo::{Affine, Rect, Vec2};
use wakey_core::{Animation, Point};

use crate::RenderError;

/// The largest canvas side we allocate; larger requests are errors, not out-of-memory aborts.
pub(crate) const MAX_SIDE: u32 = 16_384;

/// An image as straight (non-premultiplied) RGBA8, row by row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgba {
    /// Width, in pixels.
    pub width: u32,
    /// Height, in pixels.
    pub height: u32,
    /// `width × height × 4` bytes, row by row.
    pub data: Vec<u8>,
}

impl Rgba {
    /// A fully transparent image.
    pub fn new(width: u32, height: u32) -> Rgba {
        Rgba { width, height, data: vec![0; width as usize * height as usize * 4] }
    }

    /// Wraps a buffer, checking its length.
    pub fn from_raw(width: u32, height: u32, data: Vec<u8>) -> Result<Rgba, RenderError> {
        let want = width as usize * height as usize * 4;
        if data.len() != want {
            return Err(RenderError::BadBuffer { width, height, got: data.len(), want });
        }
        Ok(Rgba { width, height, data })
    }

    /// The pixel at (x, y); panics outside the image, like slice indexing.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [self.data[i], self.data[i + 1], self.data[i + 2], self.data[i + 3]]
    }

    pub(crate) fn check(&self) -> Result<(), RenderError> {
        let want = self.width as usize * self.height as usize * 4;
        if self.data.len() != want {
            return Err(RenderError::BadBuffer { width: self.width, height: self.height, got: self.data.len(), want });
        }
        Ok(())
    }
}

/// What lies behind the text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Background {
    /// Nothing: pixels the text does not cover have alpha 0.
    Transparent,
    /// A straight RGBA colour under the whole frame.
    Color([u8; 4]),
}

/// How to paint: the default fill colour of parts without their own, and the background.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    /// Straight RGBA fill of parts that have no colour of their own.
    pub color: [u8; 4],
    /// What the frame is filled with before the parts are drawn.
    pub background: Background,
}

impl Default for Style {
    /// Black text on white.
    fn default() -> Self {
        Style { color: [0, 0, 0, 255], background: Background::Color([255, 255, 255, 255]) }
    }
}

/// A pixel grid shared by all frames, and the map from outline units to its pixels:
/// `pixel = unit * scale + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Canvas {
    /// Width, in pixels.
    pub width: u32,
    /// Height, in pixels.
    pub height: u32,
    /// Pixels per outline unit.
    pub scale: f64,
    /// Pixel position of the outline's origin.
    pub offset: Vec2,
}

impl Canvas {
    /// The smallest integer canvas holding every frame's control polygon (hence every curve)
    /// at `scale` pixels per unit, plus `margin_px` on each side. The content is centred in
    /// the rounding slack. An empty animation gives a `2·margin` square (at least 1×1).
    pub fn fit(anim: &Animation, margin_px: f64, scale: f64) -> Canvas {
        let b = content_bounds(anim);
        let scale = if scale.is_finite() && scale > 0.0 { scale } else { 1.0 };
        let margin = if margin_px.is_finite() { margin_px.max(0.0) } else { 0.0 };
        let side = |len: f64| ((len * scale + 2.0 * margin).ceil() as u32).clamp(1, MAX_SIDE);
        let (width, height) = (side(b.width()), side(b.height()));
        let offset = Vec2::new(
            (width as f64 - b.width() * scale) / 2.0 - b.x0 * scale,
            (height as f64 - b.height() * scale) / 2.0 - b.y0 * scale,
        );
        Canvas { width, height, scale, offset }
    }

    /// A canvas of exactly `width`×`height` (clamped to 1..=16384) with every frame scaled to
    /// fit inside `margin_px` and centred.
    pub fn fixed(width: u32, height: u32, anim: &Animation, margin_px: f64) -> Canvas {
        let (width, height) = (width.clamp(1, MAX_SIDE), height.clamp(1, MAX_SIDE));
        let b = content_bounds(anim);
        let margin = if margin_px.is_finite() { margin_px.max(0.0) } else { 0.0 };
        let avail_w = (width as f64 - 2.0 * margin).max(1.0);
        let avail_h = (height as f64 - 2.0 * margin).max(1.0);
        let sx = if b.width() > 0.0 { avail_w / b.width() } else { f64::INFINITY };
        let sy = if b.height() > 0.0 { avail_h / b.height() } else { f64::INFINITY };
        let scale = match sx.min(sy) {
            s if s.is_finite() => s,
            _ => 1.0,
        };
        let offset = Vec2::new(
            (width as f64 - b.width() * scale) / 2.0 - b.x0 * scale,
            (height as f64 - b.height() * scale) / 2.0 - b.y0 * scale,
        );
        Canvas { width, height, scale, offset }
    }

    /// The map from outline units to pixels.
    pub fn transform(&self) -> Affine {
        Affine::new([self.scale, 0.0, 0.0, self.scale, self.offset.x, self.offset.y])
    }

    /// Where a point in outline units lands, in pixels.
    pub fn to_pixel(&self, p: Point) -> Point {
        Point::new(p.x * self.scale + self.offset.x, p.y * self.scale + self.offset.y)
    }
}

/// How far part `part`'s stroke reaches beyond its path, on any frame: half its width, times
/// √2 with square caps (a cap's corner), and at a miter join the miter's length, `1/sin(θ/2)`
/// half-widths for a corner of angle θ, on the sharpest corner of any frame whose miter is
/// within the miter limit (past it the corner is bevelled, within half a width). Corners are
/// taken at on-curve points, between their neighbours in the control polygon (a Bézier
/// curve leaves its end point towards its control point). 0 without a stroke.
fn stroke_reach(anim: &Animation, part: usize) -> f64 {
    use wakey_core::{LineCap, LineJoin, Verb};
    let Some(st) = anim.outline.parts.get(part).and_then(|p| p.stroke).filter(|s| s.width > 0.0) else {
        return 0.0;
    };
    let mut factor: f64 = if st.cap == LineCap::Square { std::f64::consts::SQRT_2 } else { 1.0 };
    if st.join == LineJoin::Miter && st.miter_limit > factor {
        let limit = st.miter_limit;
        for c in anim.outline.contours.iter().filter(|c| c.part as usize == part) {
            // On-curve points (offsets in the contour) and whether it closes.
            let mut on = Vec::new();
            let mut i = 0usize;
            let mut closed = false;
            for v in &c.verbs {
                match v {
                    Verb::Move | Verb::Line => {
                        on.push(i);
                        i += 1;
                    }
                    Verb::Quad => {
                        i += 2;
                        on.push(i - 1);
                    }
                    Verb::Cubic => {
                        i += 3;
                        on.push(i - 1);
                    }
                    Verb::Close => closed = true,
                }
            }
            let (first, n) = (c.first_point as usize, (c.point_count as usize).min(i));
            for pts in std::iter::once(&anim.outline.points).chain(&anim.frames) {
                let Some(cp) = pts.get(first..first + n) else { continue };
                // A closed contour whose last point repeats the first: the corner is there once.
                let m = if closed && n > 1 && (cp[n - 1] - cp[0]).hypot() < 1e-9 { n - 1 } else { n };
                for &k in on.iter().filter(|&&k| k < m) {
                    let (prev, next) = match (k, closed) {
                        (0, false) => continue,
                        (k, false) if k + 1 >= m => continue,
                        (k, _) => (cp[(k + m - 1) % m], cp[(k + 1) % m]),
                    };
                    let (a, b) = (prev - cp[k], next - cp[k]);
                    let (la, lb) = (a.hypot(), b.hypot());
                    if la < 1e-9 || lb < 1e-9 {
                        continue;
                    }
                    // sin(θ/2) from cos θ, θ the angle between the two edges at the corner.
                    let cos = (a.dot(b) / (la * lb)).clamp(-1.0, 1.0);
                    let half_sin = ((1.0 - cos) / 2.0).sqrt();
                    if half_sin > 0.0 {
                        let miter = 1.0 / half_sin;
                        if miter <= limit {
                            factor = factor.max(miter);
                        }
                    }
                }
            }
        }
    }
    st.width / 2.0 * factor
}

/// `Animation::bounds` made safe: non-finite boxes (from bad input) collapse to zero.
fn content_bounds(anim: &Animation) -> Rect {
    // Strokes reach beyond the path: half their width, and farther at miter joins and
    // square caps (`stroke_reach`).
    let pad =
        (0..anim.outline.parts.len()).map(|i| stroke_reach(anim, i)).filter(|w| w.is_finite()).fold(0.0, f64::max);
    let b = anim.bounds().inflate(pad, pad);
    if [b.x0, b.y0, b.x1, b.y1].iter().all(|v| v.is_finite()) {
        b
    } else {
        Rect::ZERO
    }
}
