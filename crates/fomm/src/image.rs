//! Frames to the detector's input: transparent pixels over white, resampled to the
//! network's square size, RGB in [0,1], CHW.

/// Resamples an RGBA image (straight alpha) to `size × size` RGB in 0..=1, CHW planes,
/// composited over white. A separable tent filter whose support grows with the
/// reduction factor: bilinear when enlarging, area-like (anti-aliased) when shrinking,
/// close to the `skimage.transform.resize` FOMM's demo used.
pub fn rgba_to_input(rgba: &[u8], width: u32, height: u32, size: usize) -> Vec<f32> {
    let (w, h) = (width as usize, height as usize);
    debug_assert_eq!(rgba.len(), w * h * 4);
    // Over white: c' = a c + (1 − a).
    let mut rgb = vec![0f32; w * h * 3];
    for (i, p) in rgba.chunks_exact(4).enumerate() {
        let a = f32::from(p[3]) / 255.0;
        for c in 0..3 {
            rgb[c * w * h + i] = a * (f32::from(p[c]) / 255.0) + (1.0 - a);
        }
    }
    let xs = filter_taps(w, size);
    let ys = filter_taps(h, size);
    let mut out = vec![0f32; 3 * size * size];
    let mut row = vec![0f32; size * h];
    for c in 0..3 {
        let plane = &rgb[c * w * h..(c + 1) * w * h];
        // Horizontal pass: (h, w) → (h, size).
        for y in 0..h {
            let src = &plane[y * w..(y + 1) * w];
            for (x, taps) in xs.iter().enumerate() {
                row[y * size + x] = taps.iter().map(|&(i, wt)| src[i] * wt).sum();
            }
        }
        // Vertical pass: (h, size) → (size, size).
        for (y, taps) in ys.iter().enumerate() {
            for x in 0..size {
                out[c * size * size + y * size + x] = taps.iter().map(|&(i, wt)| row[i * size + x] * wt).sum();
            }
        }
    }
    out
}

/// For each of `dst` output samples, the source indices and normalised weights.
fn filter_taps(src: usize, dst: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = src as f64 / dst as f64;
    let radius = scale.max(1.0);
    (0..dst)
        .map(|o| {
            let centre = (o as f64 + 0.5) * scale - 0.5;
            let lo = (centre - radius).floor().max(0.0) as usize;
            let hi = ((centre + radius).ceil() as usize).min(src - 1);
            let mut taps: Vec<(usize, f32)> = (lo..=hi)
                .filter_map(|i| {
                    let wt = 1.0 - (i as f64 - centre).abs() / radius;
                    (wt > 0.0).then_some((i, wt as f32))
                })
                .collect();
            if taps.is_empty() {
                // The centre clamps onto the edge sample.
                taps.push((centre.round().clamp(0.0, (src - 1) as f64) as usize, 1.0));
            }
            let sum: f32 = taps.iter().map(|t| t.1).sum();
            taps.iter_mut().for_each(|t| t.1 /= sum);
            taps
        })
        .collect()
}

/// A key point in [-1,1] to pixels of a `width × height` image that was resampled to
/// `size × size` for the network. FOMM's grids put −1 and 1 on the centres of the first
/// and last pixel (align_corners), so in continuous coordinates (pixel i covers
/// [i, i+1]) the network's pixel is `(v+1)/2·(size−1) + ½`, scaled back to the image.
pub fn normalized_to_pixels(v: [f64; 2], width: u32, height: u32, size: usize) -> [f64; 2] {
    let n = size as f64;
    let u = |v: f64| (v + 1.0) / 2.0 * (n - 1.0) + 0.5;
    [u(v[0]) * f64::from(width) / n, u(v[1]) * f64::from(height) / n]
}

/// The inverse of [`normalized_to_pixels`].
pub fn pixels_to_normalized(p: [f64; 2], width: u32, height: u32, size: usize) -> [f64; 2] {
    let n = size as f64;
    let v = |u: f64| (u - 0.5) / (n - 1.0) * 2.0 - 1.0;
    [v(p[0] * n / f64::from(width)), v(p[1] * n / f64::from(height))]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transparent_is_white_and_flat_colour_survives_resampling() {
        let (w, h) = (37u32, 19u32);
        let mut rgba = vec![0u8; (w * h * 4) as usize];
        for p in rgba.chunks_exact_mut(4) {
            p.copy_from_slice(&[255, 0, 51, 255]);
        }
        // A transparent column.
        for y in 0..h {
            let i = ((y * w) * 4) as usize;
            rgba[i + 3] = 0;
        }
        let out = rgba_to_input(&rgba, w, h, 64);
        let s = 64 * 64;
        // Far from the transparent column the colour is exact.
        assert!((out[10 * 64 + 40] - 1.0).abs() < 1e-6);
        assert!((out[s + 10 * 64 + 40]).abs() < 1e-6);
        assert!((out[2 * s + 10 * 64 + 40] - 0.2).abs() < 1e-6);
        // At the left edge the white shows through.
        assert!(out[s + 10 * 64] > 0.3, "{}", out[s + 10 * 64]);
    }

    #[test]
    fn downsampling_averages_stripes() {
        // 1-px black/white stripes shrunk 4× must come out mid-grey, not aliased.
        let (w, h) = (256u32, 256u32);
        let mut rgba = vec![255u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in (0..w).step_by(2) {
                let i = ((y * w + x) * 4) as usize;
                rgba[i..i + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
        let out = rgba_to_input(&rgba, w, h, 64);
        for v in &out[..64 * 64] {
            assert!((v - 0.5).abs() < 0.05, "{v}");
        }
    }

    #[test]
    fn pixel_mapping_spans_the_image() {
        // The centre is the centre; the extremes are the outer pixels' centres.
        assert_eq!(normalized_to_pixels([0.0, 0.0], 200, 100, 256), [100.0, 50.0]);
        let [x, y] = normalized_to_pixels([-1.0, 1.0], 256, 256, 256);
        assert_eq!((x, y), (0.5, 255.5));
        let back = pixels_to_normalized(normalized_to_pixels([0.3, -0.7], 321, 123, 256), 321, 123, 256);
        assert!((back[0] - 0.3).abs() < 1e-12 && (back[1] + 0.7).abs() < 1e-12);
    }
}
