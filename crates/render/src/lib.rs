//! Rendering and encoding: outlines to pixels, and animations to files (as bytes; no I/O).
//!
//! - [`Canvas`]: one pixel grid and transform for every frame of an animation;
//! - [`render_frame`]: anti-aliased nonzero fill of each part, straight RGBA8 out;
//! - [`encode_gif`], [`encode_png`], [`encode_svg`] / [`svg_frame`], [`contact_sheet`];
//! - [`draw_keypoints`] and [`keypoint_color`] for debugging motion tracks.
//!
//! Nothing here touches the file system, so the crate builds for wasm32.

mod canvas;
mod error;
mod gif_enc;
mod raster;
mod svg;

pub use canvas::{Background, Canvas, Rgba, Style};
pub use error::RenderError;
pub use gif_enc::{encode_gif, GifOptions, Quantizer};
pub use raster::{
    contact_sheet, draw_keypoints, encode_png, keypoint_color, render_all, render_frame,
    LOW_CONFIDENCE,
};
pub use svg::{encode_svg, svg_frame};

use wakey_core::Animation;

/// Checks what rendering indexes into, so malformed input gives an error instead of a panic.
pub(crate) fn check_animation(anim: &Animation) -> Result<(), RenderError> {
    anim.outline
        .validate()
        .map_err(|e| RenderError::InvalidAnimation(e.to_string()))?;
    let m = anim.outline.points.len();
    if let Some((f, p)) = anim.frames.iter().enumerate().find(|(_, p)| p.len() != m) {
        return Err(RenderError::InvalidAnimation(format!(
            "frame {f} has {} points, the outline {m}",
            p.len()
        )));
    }
    if anim
        .frames
        .iter()
        .flatten()
        .any(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(RenderError::InvalidAnimation(
            "a frame has a non-finite point".into(),
        ));
    }
    Ok(())
}

/// Frame delays in ms as players see them: missing delays and 0 become 100 ms, as
/// browsers treat 0-delay GIF frames.
pub(crate) fn effective_delays(anim: &Animation) -> Vec<u32> {
    (0..anim.frames.len())
        .map(|i| match anim.delays_ms.get(i) {
            Some(&d) if d > 0 => d,
            _ => 100,
        })
        .collect()
}
