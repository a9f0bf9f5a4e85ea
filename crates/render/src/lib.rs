//! Rendering and encoding: outlines to pixels, and animations to files (as bytes; no I/O).
//!
//! - [`Canvas`]: one pixel grid and transform for every frame of an animation;
//! - [`render_frame`]: anti-aliased nonzero fill of each part, straight RGBA8 out;
//! - [`encode_gif`], [`encode_apng`], [`encode_webp`], [`encode_png`], [`contact_sheet`];
//! - [`encode_svg`] (SMIL), [`encode_svg_css`] (CSS animations), [`svg_frame`];
//! - [`encode_lottie`]: Lottie JSON shape layers, [`encode_dotlottie`] (zipped) and
//!   [`encode_tgs`] (gzipped, Telegram); [`VectorOptions`] to interpolate vector outputs;
//! - [`encode_png_zip`] (PNG frames), [`sprite_sheet`] / [`encode_sprites_zip`] (sheet + atlas);
//! - [`compose`]: the driving GIF beside or behind the text; [`timing`]: trim, speed, fps, loops;
//! - [`prepare_video`]: frames for an MP4/WebM [`VideoEncoder`] (the encoder itself is the caller's);
//! - [`draw_keypoints`] and [`keypoint_color`] for debugging motion tracks.
//!
//! Nothing here touches the file system, so the crate builds for wasm32.
//!
//! ```
//! use wakey_core::{Animation, Contour, Outline, Part, Point, Rect, Verb};
//! use wakey_render::{encode_gif, encode_svg, render_all, Canvas, GifOptions, Style};
//!
//! // A 10×10 square that steps 10 units right on the second frame.
//! let square = |x: f64| [(x, 0.0), (x + 10.0, 0.0), (x + 10.0, 10.0), (x, 10.0)].map(|(x, y)| Point::new(x, y));
//! let outline = Outline {
//!     points: square(0.0).to_vec(),
//!     contours: vec![Contour {
//!         part: 0,
//!         verbs: vec![Verb::Move, Verb::Line, Verb::Line, Verb::Line, Verb::Close],
//!         first_point: 0,
//!         point_count: 4,
//!     }],
//!     parts: vec![Part { text: "■".into(), ..Default::default() }],
//!     layout_box: Rect::new(0.0, 0.0, 10.0, 10.0),
//! };
//! let anim = Animation { outline, frames: vec![square(0.0).to_vec(), square(10.0).to_vec()], delays_ms: vec![100, 100] };
//!
//! // One canvas for both frames, 1 px per unit: 20×10. Black on white by default.
//! let canvas = Canvas::fit(&anim, 0.0, 1.0);
//! assert_eq!((canvas.width, canvas.height), (20, 10));
//! let frames = render_all(&anim, &Style::default(), &canvas)?;
//! assert_eq!(frames[0].pixel(5, 5), [0, 0, 0, 255]);
//! assert_eq!(frames[0].pixel(15, 5), [255, 255, 255, 255]);
//! assert_eq!(frames[1].pixel(15, 5), [0, 0, 0, 255]);
//!
//! let gif = encode_gif(&frames, &anim.delays_ms, &GifOptions::default())?;
//! assert!(gif.starts_with(b"GIF89a"));
//! let svg = encode_svg(&anim, &Style::default(), &canvas, "square")?;
//! assert!(svg.starts_with("<svg") && svg.contains("<title>square</title>"));
//! # Ok::<(), wakey_render::RenderError>(())
//! ```

#![warn(missing_docs)]

mod apng;
mod canvas;
mod compose;
mod error;
mod frames;
mod gif_enc;
mod lottie;
pub mod preset;
pub mod quality;
mod raster;
mod svg;
pub mod timing;
mod vector;
mod video;
mod webp;

pub use apng::{encode_apng, encode_apng_loops};
pub use canvas::{Background, Canvas, Rgba, Style};
pub use compose::{compose, compose_all, resize, Side};
pub use error::RenderError;
pub use frames::{encode_png_zip, encode_png_zip_loops, encode_sprites_zip, sprite_sheet, SpriteSheet};
pub use gif_enc::{encode_gif, Dither, GifOptions, PaletteMode, Quantizer};
pub use lottie::{encode_dotlottie, encode_dotlottie_with, encode_lottie, encode_lottie_with, encode_tgs};
pub use raster::{contact_sheet, draw_keypoints, encode_png, keypoint_color, render_all, render_frame, LOW_CONFIDENCE};
pub use svg::{encode_svg, encode_svg_css, encode_svg_css_with, encode_svg_with, svg_frame};
pub use vector::VectorOptions;
pub use video::{constant_rate, prepare_video, VideoCodec, VideoEncoder, VideoInput};
pub use webp::{encode_webp, encode_webp_custom, encode_webp_loops, StillEncoder};

use wakey_core::Animation;

/// Checks a frame sequence for the raster encoders: at least one frame, one delay per frame,
/// every buffer well-formed and the size of the first. Returns that size.
pub(crate) fn check_frames(frames: &[Rgba], delays_ms: &[u32]) -> Result<(u32, u32), RenderError> {
    let first = frames.first().ok_or(RenderError::NoFrames)?;
    if delays_ms.len() != frames.len() {
        return Err(RenderError::DelayCount { frames: frames.len(), delays: delays_ms.len() });
    }
    let (w, h) = (first.width, first.height);
    if w == 0 || h == 0 || w > canvas::MAX_SIDE || h > canvas::MAX_SIDE {
        return Err(RenderError::BadCanvas { width: w, height: h });
    }
    for (index, f) in frames.iter().enumerate() {
        f.check()?;
        if (f.width, f.height) != (w, h) {
            return Err(RenderError::SizeMismatch { index, got_w: f.width, got_h: f.height, want_w: w, want_h: h });
        }
    }
    Ok((w, h))
}

/// [`check_animation`] for encoders of a whole animation, which need at least one frame.
pub(crate) fn check_animated(anim: &Animation) -> Result<(), RenderError> {
    check_animation(anim)?;
    if anim.frames.is_empty() {
        return Err(RenderError::NoFrames);
    }
    Ok(())
}

/// Checks what rendering indexes into, so malformed input gives an error instead of a panic.
pub(crate) fn check_animation(anim: &Animation) -> Result<(), RenderError> {
    anim.outline.validate().map_err(|e| RenderError::InvalidAnimation(e.to_string()))?;
    let m = anim.outline.points.len();
    if let Some((f, p)) = anim.frames.iter().enumerate().find(|(_, p)| p.len() != m) {
        return Err(RenderError::InvalidAnimation(format!("frame {f} has {} points, the outline {m}", p.len())));
    }
    if anim.frames.iter().flatten().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
        return Err(RenderError::InvalidAnimation("a frame has a non-finite point".into()));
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
