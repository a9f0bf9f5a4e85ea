//! Composition with the driving GIF: its frames beside, above, below or behind the text, in
//! step frame by frame (the paper's vlog opening).

use crate::canvas::MAX_SIDE;
use crate::{RenderError, Rgba};

/// Where the GIF goes relative to the text (`"left"`, ..., `"behind"` in JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Left of the text, scaled to the text canvas's height.
    Left,
    /// Right of the text, scaled to the text canvas's height.
    Right,
    /// Above the text, scaled to the text canvas's width.
    Top,
    /// Below the text, scaled to the text canvas's width.
    Bottom,
    /// Under the text, scaled to fit inside the text canvas and centred.
    Behind,
}

impl Side {
    /// Every side, in the order help texts list them.
    pub const ALL: [Side; 5] = [Side::Left, Side::Right, Side::Top, Side::Bottom, Side::Behind];

    /// The lower-case name options take: `left`, `right`, `top`, `bottom`, `behind`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Top => "top",
            Side::Bottom => "bottom",
            Side::Behind => "behind",
        }
    }

    /// The side of a [`name`](Self::name) (case and surrounding space ignored), or `None`.
    pub fn from_name(s: &str) -> Option<Side> {
        Side::ALL.into_iter().find(|k| k.name().eq_ignore_ascii_case(s.trim()))
    }
}

/// One composed frame. `text` should have a transparent background: `background` (straight
/// RGBA, may be transparent) fills the whole result, then the scaled GIF frame and the text
/// are drawn over it, the text last. `gap` pixels separate GIF and text beside each other.
pub fn compose(text: &Rgba, gif: &Rgba, side: Side, gap: u32, background: [u8; 4]) -> Result<Rgba, RenderError> {
    text.check()?;
    gif.check()?;
    if gif.width == 0 || gif.height == 0 || text.width == 0 || text.height == 0 {
        return Err(RenderError::Compose("an image is empty".into()));
    }
    let (tw, th) = (text.width as u64, text.height as u64);
    let (gw, gh) = (gif.width as u64, gif.height as u64);
    let round_div = |a: u64, b: u64| ((2 * a + b) / (2 * b)).max(1);
    // (scaled GIF size, GIF origin, text origin, canvas size)
    let (sw, sh, go, to, cw, ch) = match side {
        Side::Left | Side::Right => {
            let sw = round_div(gw * th, gh);
            let (go, to) =
                if side == Side::Left { ((0, 0), (sw + gap as u64, 0)) } else { ((tw + gap as u64, 0), (0, 0)) };
            (sw, th, go, to, sw + gap as u64 + tw, th)
        }
        Side::Top | Side::Bottom => {
            let sh = round_div(gh * tw, gw);
            let (go, to) =
                if side == Side::Top { ((0, 0), (0, sh + gap as u64)) } else { ((0, th + gap as u64), (0, 0)) };
            (tw, sh, go, to, tw, sh + gap as u64 + th)
        }
        Side::Behind => {
            // Contain: the whole character stays visible.
            let (sw, sh) = if gw * th <= gh * tw { (round_div(gw * th, gh), th) } else { (tw, round_div(gh * tw, gw)) };
            (sw, sh, ((tw - sw.min(tw)) / 2, (th - sh.min(th)) / 2), (0, 0), tw, th)
        }
    };
    if cw > MAX_SIDE as u64 || ch > MAX_SIDE as u64 {
        return Err(RenderError::BadCanvas {
            width: cw.min(u32::MAX as u64) as u32,
            height: ch.min(u32::MAX as u64) as u32,
        });
    }
    let scaled = resize(gif, sw as u32, sh as u32);
    let mut out = Rgba { width: cw as u32, height: ch as u32, data: background.repeat((cw * ch) as usize) };
    over(&mut out, &scaled, go.0 as u32, go.1 as u32);
    over(&mut out, text, to.0 as u32, to.1 as u32);
    Ok(out)
}

/// Composes frame i of the text with frame i of the GIF (cycling the GIF when it is shorter).
pub fn compose_all(
    text: &[Rgba],
    gif: &[Rgba],
    side: Side,
    gap: u32,
    background: [u8; 4],
) -> Result<Vec<Rgba>, RenderError> {
    if gif.is_empty() {
        return Err(RenderError::Compose("the GIF has no frames".into()));
    }
    text.iter().enumerate().map(|(i, t)| compose(t, &gif[i % gif.len()], side, gap, background)).collect()
}

/// Straight-alpha "over" of `src` onto `dst` at (x, y), clipped to `dst`.
fn over(dst: &mut Rgba, src: &Rgba, x: u32, y: u32) {
    for sy in 0..src.height {
        let dy = y + sy;
        if dy >= dst.height {
            break;
        }
        for sx in 0..src.width {
            let dx = x + sx;
            if dx >= dst.width {
                break;
            }
            let s = (sy as usize * src.width as usize + sx as usize) * 4;
            let d = (dy as usize * dst.width as usize + dx as usize) * 4;
            let sa = src.data[s + 3] as u32;
            if sa == 0 {
                continue;
            }
            if sa == 255 {
                dst.data[d..d + 4].copy_from_slice(&src.data[s..s + 4]);
                continue;
            }
            let da = dst.data[d + 3] as u32;
            // out_a = sa + da (1 - sa), colours weighted by their alpha (all in 0..=255 units).
            let oa = sa * 255 + da * (255 - sa);
            for k in 0..3 {
                let c = src.data[s + k] as u32 * sa * 255 + dst.data[d + k] as u32 * da * (255 - sa);
                dst.data[d + k] = ((c + oa / 2) / oa) as u8;
            }
            dst.data[d + 3] = ((oa + 127) / 255) as u8;
        }
    }
}

/// Resamples an image to `w`×`h` with a separable triangle filter whose support widens when
/// shrinking (so it averages, not aliases), in premultiplied alpha.
pub fn resize(img: &Rgba, w: u32, h: u32) -> Rgba {
    if (w, h) == (img.width, img.height) {
        return img.clone();
    }
    let pm: Vec<f32> = img
        .data
        .chunks_exact(4)
        .flat_map(|p| {
            let a = p[3] as f32 / 255.0;
            [p[0] as f32 * a, p[1] as f32 * a, p[2] as f32 * a, p[3] as f32]
        })
        .collect();
    let (sw, sh) = (img.width as usize, img.height as usize);
    let horiz = weights(sw, w as usize);
    let mut tmp = vec![0f32; w as usize * sh * 4];
    for y in 0..sh {
        for (x, (start, ws)) in horiz.iter().enumerate() {
            let o = (y * w as usize + x) * 4;
            for (k, &wt) in ws.iter().enumerate() {
                let i = (y * sw + start + k) * 4;
                for c in 0..4 {
                    tmp[o + c] += pm[i + c] * wt;
                }
            }
        }
    }
    let vert = weights(sh, h as usize);
    let mut out = vec![0u8; w as usize * h as usize * 4];
    for (y, (start, ws)) in vert.iter().enumerate() {
        for x in 0..w as usize {
            let mut acc = [0f32; 4];
            for (k, &wt) in ws.iter().enumerate() {
                let i = ((start + k) * w as usize + x) * 4;
                for c in 0..4 {
                    acc[c] += tmp[i + c] * wt;
                }
            }
            let o = (y * w as usize + x) * 4;
            let a = acc[3].clamp(0.0, 255.0);
            out[o + 3] = a.round() as u8;
            if a > 0.0 {
                for c in 0..3 {
                    out[o + c] = (acc[c] * 255.0 / a).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
    Rgba { width: w, height: h, data: out }
}

/// For each output sample, the first source index and normalised weights.
fn weights(src: usize, dst: usize) -> Vec<(usize, Vec<f32>)> {
    let scale = dst as f64 / src as f64;
    let support = if scale < 1.0 { 1.0 / scale } else { 1.0 };
    (0..dst)
        .map(|i| {
            let centre = (i as f64 + 0.5) / scale - 0.5;
            let lo = ((centre - support).floor() as isize + 1).max(0) as usize;
            let hi = ((centre + support).ceil() as isize - 1).clamp(0, src as isize - 1) as usize;
            let lo = lo.min(hi);
            let mut ws: Vec<f32> =
                (lo..=hi).map(|j| (1.0 - ((j as f64 - centre).abs() / support)).max(0.0) as f32).collect();
            let sum: f32 = ws.iter().sum();
            if sum > 0.0 {
                ws.iter_mut().for_each(|v| *v /= sum);
            } else {
                // The centre lies between samples beyond the support: take the nearest.
                ws = vec![0.0; hi - lo + 1];
                let near = (centre.round().clamp(lo as f64, hi as f64) as usize) - lo;
                ws[near] = 1.0;
            }
            (lo, ws)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(w: u32, h: u32, c: [u8; 4]) -> Rgba {
        Rgba { width: w, height: h, data: c.repeat((w * h) as usize) }
    }

    #[test]
    fn beside_scales_to_the_text_height() {
        let text = solid(200, 100, [0, 0, 0, 0]);
        let gif = solid(50, 50, [255, 0, 0, 255]);
        let bg = [255, 255, 255, 255];
        let l = compose(&text, &gif, Side::Left, 8, bg).unwrap();
        assert_eq!((l.width, l.height), (100 + 8 + 200, 100));
        assert_eq!(l.pixel(50, 50), [255, 0, 0, 255]);
        assert_eq!(l.pixel(104, 50), bg, "the gap");
        assert_eq!(l.pixel(300, 50), bg, "transparent text shows the background");
        let r = compose(&text, &gif, Side::Right, 8, bg).unwrap();
        assert_eq!(r.pixel(250, 50), [255, 0, 0, 255]);
        assert_eq!(r.pixel(10, 50), bg);
        let t = compose(&text, &gif, Side::Top, 0, bg).unwrap();
        assert_eq!((t.width, t.height), (200, 300));
        let b = compose(&text, &gif, Side::Bottom, 4, bg).unwrap();
        assert_eq!(b.pixel(100, 290), [255, 0, 0, 255]);
        assert_eq!(b.pixel(100, 50), bg);
    }

    #[test]
    fn behind_keeps_the_text_on_top() {
        let mut text = solid(200, 100, [0, 0, 0, 0]);
        // One opaque blue and one half-transparent blue pixel in the middle.
        let i = ((50 * 200 + 100) * 4) as usize;
        text.data[i..i + 4].copy_from_slice(&[0, 0, 255, 255]);
        text.data[i + 4..i + 8].copy_from_slice(&[0, 0, 255, 128]);
        let gif = solid(10, 10, [255, 0, 0, 255]);
        let out = compose(&text, &gif, Side::Behind, 0, [0, 0, 0, 0]).unwrap();
        assert_eq!((out.width, out.height), (200, 100));
        assert_eq!(out.pixel(100, 50), [0, 0, 255, 255]);
        let half = out.pixel(101, 50);
        assert!(half[3] == 255 && (126..=130).contains(&half[0]) && (126..=130).contains(&half[2]), "{half:?}");
        assert_eq!(out.pixel(60, 10), [255, 0, 0, 255], "the GIF, contained and centred");
        assert_eq!(out.pixel(10, 10), [0, 0, 0, 0], "outside the GIF, the transparent background");
    }

    #[test]
    fn resize_averages_and_keeps_flat_colours() {
        let img = solid(7, 5, [10, 200, 30, 255]);
        for (w, h) in [(3, 2), (20, 13), (1, 1)] {
            let r = resize(&img, w, h);
            assert_eq!((r.width, r.height), (w, h));
            assert!(r.data.chunks_exact(4).all(|p| p == [10, 200, 30, 255]));
        }
        // A checkerboard shrunk by 2 becomes its mean grey.
        let mut cb = solid(8, 8, [0, 0, 0, 255]);
        for y in 0..8 {
            for x in 0..8 {
                if (x + y) % 2 == 0 {
                    let i = (y * 8 + x) * 4;
                    cb.data[i..i + 3].copy_from_slice(&[255, 255, 255]);
                }
            }
        }
        let r = resize(&cb, 4, 4);
        assert!(r.data.chunks_exact(4).all(|p| (100..=155).contains(&p[0])), "{:?}", &r.data[..16]);
    }

    #[test]
    fn bad_input_is_an_error() {
        let text = solid(20, 10, [0; 4]);
        assert!(compose(&text, &Rgba { width: 0, height: 0, data: vec![] }, Side::Left, 0, [0; 4]).is_err());
        assert!(compose(&text, &Rgba { width: 2, height: 2, data: vec![0; 3] }, Side::Left, 0, [0; 4]).is_err());
        let tall = solid(1, 16_384, [0; 4]);
        assert!(compose(&tall, &solid(16_000, 1, [0; 4]), Side::Top, 0, [0; 4]).is_err());
        assert!(compose_all(&[text], &[], Side::Left, 0, [0; 4]).is_err());
        assert_eq!(Side::from_name(" Behind"), Some(Side::Behind));
        assert_eq!(Side::from_name("under"), None);
    }
}
