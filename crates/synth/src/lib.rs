//! Cartoon characters drawn by code under known motion.
//!
//! Two uses: the bundled driving GIF of `wakey demo` ([`sample_blob`]), and synthetic ground
//! truth for evaluating the key point tracker ([`family`]): every frame comes with the true
//! image positions of named body points ([`TRUTH_NAMES`]).
//!
//! A character is a [`Pose`] (centre, squash, tilt, bend, limb angles, ...) drawn by [`draw`];
//! a motion is a function from loop time to `Pose`. Everything is deterministic.
//! "Left" and "right" are as seen in the image (viewer's left).

pub mod bad;
mod draw;
mod motion;

pub use draw::{draw, truth, visible, Pose, TRUTH_NAMES};
pub use motion::{family, sample_blob, FAMILIES};

/// One frame as straight (non-premultiplied) RGBA8, row by row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SynthFrame {
    pub rgba: Vec<u8>,
    pub delay_ms: u32,
}

/// An animation with ground truth: `truth[f][k]` is the pixel position of body point
/// `truth_names[k]` on frame `f`, and `visible[f][k]` says whether it can be seen there
/// (trackers are scored on the points they can see, as in TAP-Vid).
#[derive(Debug, Clone, PartialEq)]
pub struct SynthGif {
    pub width: u32,
    pub height: u32,
    pub frames: Vec<SynthFrame>,
    pub truth: Vec<Vec<(f64, f64)>>,
    pub visible: Vec<Vec<bool>>,
    pub truth_names: Vec<&'static str>,
}
