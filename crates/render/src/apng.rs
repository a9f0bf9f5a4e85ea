use png::{BlendOp, DisposeOp};

use crate::{check_frames, RenderError, Rgba};

/// A pixel rectangle `(x, y, w, h)`.
pub(crate) type PixelRect = (u32, u32, u32, u32);

/// Encodes a lossless animated PNG (RGBA8, straight alpha) that loops forever. Every frame is
/// kept with its own delay in milliseconds (0 becomes 100 ms, as players treat 0 as "as fast
/// as possible" but the animation model, like GIF players, means "unspecified").
///
/// After the first frame only the rectangle that changed is stored; it replaces that region
/// (`BlendOp::Source`, `DisposeOp::None`), so the result is pixel-exact with any alpha.
pub fn encode_apng(frames: &[Rgba], delays_ms: &[u32]) -> Result<Vec<u8>, RenderError> {
    encode_apng_loops(frames, delays_ms, 0)
}

/// [`encode_apng`] played `loops` times (0 = forever, the acTL `num_plays`).
pub fn encode_apng_loops(frames: &[Rgba], delays_ms: &[u32], loops: u32) -> Result<Vec<u8>, RenderError> {
    let (w, h) = check_frames(frames, delays_ms)?;
    let err = |e: png::EncodingError| RenderError::Png(e.to_string());
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_animated(frames.len() as u32, loops).map_err(err)?;
    let mut writer = enc.write_header().map_err(err)?;
    for (i, f) in frames.iter().enumerate() {
        let (num, den) = delay_fraction(delays_ms[i]);
        writer.set_frame_delay(num, den).map_err(err)?;
        writer.set_blend_op(BlendOp::Source).map_err(err)?;
        writer.set_dispose_op(DisposeOp::None).map_err(err)?;
        // The first frame must cover the whole image (it is also the default image).
        let r = match i {
            0 => (0, 0, w, h),
            _ => changed_rect(&frames[i - 1], f).unwrap_or((0, 0, 1, 1)),
        };
        // Position 0 first, so that the new size is always in bounds.
        writer.reset_frame_position().map_err(err)?;
        writer.set_frame_dimension(r.2, r.3).map_err(err)?;
        writer.set_frame_position(r.0, r.1).map_err(err)?;
        writer.write_image_data(&crop(f, r)).map_err(err)?;
    }
    writer.finish().map_err(err)?;
    Ok(out)
}

/// Milliseconds as an APNG delay fraction: exact up to 65.535 s, then centiseconds.
fn delay_fraction(ms: u32) -> (u16, u16) {
    match ms {
        0 => (100, 1000),
        1..=65_535 => (ms as u16, 1000),
        _ => ((ms / 10).min(u16::MAX as u32) as u16, 100),
    }
}

/// The bounding box of pixels that differ between two same-sized images, `None` if equal.
pub(crate) fn changed_rect(a: &Rgba, b: &Rgba) -> Option<PixelRect> {
    let w = a.width as usize;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (y, (ra, rb)) in a.data.chunks_exact(w * 4).zip(b.data.chunks_exact(w * 4)).enumerate() {
        if ra == rb {
            continue;
        }
        let diff = |x: &usize| ra[x * 4..x * 4 + 4] != rb[x * 4..x * 4 + 4];
        let first = (0..w).find(diff).unwrap_or(0);
        let last = (first..w).rev().find(diff).unwrap_or(first);
        x0 = x0.min(first);
        x1 = x1.max(last + 1);
        y0 = y0.min(y);
        y1 = y + 1;
    }
    (x1 > x0).then(|| (x0 as u32, y0 as u32, (x1 - x0) as u32, (y1 - y0) as u32))
}

/// The RGBA bytes of rectangle `r` of `img`.
pub(crate) fn crop(img: &Rgba, r: PixelRect) -> Vec<u8> {
    let (x, y, w, h) = (r.0 as usize, r.1 as usize, r.2 as usize, r.3 as usize);
    let stride = img.width as usize * 4;
    let mut out = Vec::with_capacity(w * h * 4);
    for row in img.data.chunks_exact(stride).skip(y).take(h) {
        out.extend_from_slice(&row[x * 4..(x + w) * 4]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_are_exact_fractions() {
        assert_eq!(delay_fraction(80), (80, 1000));
        assert_eq!(delay_fraction(0), (100, 1000));
        assert_eq!(delay_fraction(70_000), (7000, 100));
        assert_eq!(delay_fraction(u32::MAX), (u16::MAX, 100));
    }

    #[test]
    fn changed_rect_is_tight() {
        let a = Rgba::new(5, 4);
        let mut b = a.clone();
        assert_eq!(changed_rect(&a, &b), None);
        b.data[(5 + 3) * 4] = 9; // (3, 1)
        b.data[(3 * 5 + 1) * 4 + 3] = 9; // (1, 3)
        assert_eq!(changed_rect(&a, &b), Some((1, 1, 3, 3)));
        assert_eq!(crop(&b, (3, 1, 1, 1)), vec![9, 0, 0, 0]);
    }
}
