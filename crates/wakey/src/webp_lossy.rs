//! Lossy animated WebP: libwebp (through the `webp` crate, C code, so behind the `lossy-webp`
//! feature and not in the wasm build) encodes each frame as a still VP8 image with a
//! losslessly compressed alpha plane; `wakey_render::encode_webp_custom` writes the animation
//! container around them, exactly as for the lossless frames.

use wakey_render::{RenderError, Rgba};

/// Encodes frames as a lossy animated WebP at `quality` (0–100) that plays `loops` times.
#[cfg(feature = "lossy-webp")]
pub fn encode(frames: &[Rgba], delays_ms: &[u32], quality: f32, loops: u32) -> Result<Vec<u8>, RenderError> {
    if !(quality.is_finite() && (0.0..=100.0).contains(&quality)) {
        return Err(RenderError::Webp(format!("quality must be from 0 to 100, got {quality}")));
    }
    let mut config =
        webp::WebPConfig::new().map_err(|_| RenderError::Webp("libwebp rejected its default configuration".into()))?;
    config.lossless = 0;
    config.quality = quality;
    // Alpha losslessly compressed at full quality: clean anti-aliased edges.
    config.alpha_compression = 1;
    config.alpha_quality = 100;
    config.method = 4;
    let still = |rgba: &[u8], w: u32, h: u32| -> Result<Vec<u8>, RenderError> {
        if rgba.len() != w as usize * h as usize * 4 {
            return Err(RenderError::Webp("a frame has the wrong number of bytes".into()));
        }
        let mem = webp::Encoder::from_rgba(rgba, w, h)
            .encode_advanced(&config)
            .map_err(|e| RenderError::Webp(format!("libwebp failed: {e:?}")))?;
        Ok(mem.to_vec())
    };
    wakey_render::encode_webp_custom(frames, delays_ms, loops, &still)
}

/// Without the `lossy-webp` feature: a clear error.
#[cfg(not(feature = "lossy-webp"))]
pub fn encode(_frames: &[Rgba], _delays_ms: &[u32], _quality: f32, _loops: u32) -> Result<Vec<u8>, RenderError> {
    Err(RenderError::Webp(
        "lossy WebP is not in this build (enable the wakey feature \"lossy-webp\"); leave out --quality for lossless WebP"
            .into(),
    ))
}
