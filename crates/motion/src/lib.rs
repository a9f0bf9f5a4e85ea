//! Motion: decode the driving GIF, find the character, and track key points on it.
//!
//! The pipeline is [`decode_animation`] (GIF, APNG, WebP; video with a [`VideoDecoder`])
//! → [`foreground_mask`] → a [`KeypointSource`]
//! (the built-in model-free [`Tracker`], or [`FileKeypoints`] read elsewhere).
//! Everything here is pure computation on byte slices: no file I/O, so the crate
//! builds for wasm32. The one exception is the `ffmpeg` feature's [`FfmpegDecoder`], a
//! [`VideoDecoder`] that runs the `ffmpeg` program, kept in its own module.
//!
//! ```
//! use wakey_motion::{decode_animation, foreground_mask, DecodeLimits, KeypointSource, Tracker, TrackerParams};
//!
//! // A 64×64 dark disc circling on white: centred at (38, 34) on frame 0, (32, 38) on frame 1.
//! let bytes = wakey_synth::bad::small_gif(4);
//! let gif = decode_animation(&bytes, &DecodeLimits::default())?;
//! assert_eq!((gif.width, gif.height, gif.frames.len()), (64, 64, 4));
//!
//! // The character against the background colour read from the frame's border.
//! let (cx, cy, _, _) = foreground_mask(&gif, 0, None)?.moments().expect("a character");
//! assert!((cx - 38.0).abs() < 1.0 && (cy - 34.0).abs() < 1.0);
//!
//! // Key points on it, tracked through every frame: from frame 0 to 1 they move with the
//! // disc, 6 px left and 4 px down.
//! let tracks = Tracker::new(TrackerParams { count: 4, ..TrackerParams::default() }).keypoints(&gif)?;
//! assert_eq!(tracks.frames.len(), 4);
//! let mean = |f: usize| {
//!     let pts = &tracks.frames[f];
//!     let n = pts.len() as f64;
//!     (pts.iter().map(|p| p.x).sum::<f64>() / n, pts.iter().map(|p| p.y).sum::<f64>() / n)
//! };
//! let ((x0, y0), (x1, y1)) = (mean(0), mean(1));
//! assert!((x1 - x0 + 6.0).abs() < 1.0 && (y1 - y0 - 4.0).abs() < 1.0);
//! # Ok::<(), wakey_motion::MotionError>(())
//! ```

#![warn(missing_docs)]

mod decode;
mod error;
pub mod eval;
#[cfg(feature = "ffmpeg")]
mod ffmpeg;
mod mask;
mod track;

pub use decode::video;
pub use decode::{
    decode_animation, decode_animation_with, decode_gif, DecodeLimits, DecodedGif, Format, Frame, VideoDecoder,
};
pub use error::MotionError;
#[cfg(feature = "ffmpeg")]
pub use ffmpeg::{FfmpegDecoder, INSTALL_HINT as FFMPEG_INSTALL_HINT};
pub use mask::{estimate_background, foreground_mask, foreground_mask_rgba, Mask};
pub use track::{
    initial_keypoints, Doubt, FileKeypoints, KeypointSource, TrackReport, Tracker, TrackerParams, DEFAULT_RIM,
};
pub use wakey_core::KeypointTracks;
