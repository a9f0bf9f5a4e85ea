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

impl SynthGif {
    /// Moves frame `f` right by `dx(f)` whole pixels (left when negative), filling with the
    /// white background; truth points that leave the canvas become hidden. For characters
    /// that cross the frame's edge.
    pub fn shift_x(&mut self, dx: impl Fn(usize) -> i64) {
        let (w, h) = (self.width as usize, self.height as usize);
        for (f, frame) in self.frames.iter_mut().enumerate() {
            let d = dx(f);
            let src = frame.rgba.clone();
            for y in 0..h {
                for x in 0..w {
                    let sx = x as i64 - d;
                    let px = if (0..w as i64).contains(&sx) {
                        let i = (y * w + sx as usize) * 4;
                        [src[i], src[i + 1], src[i + 2], src[i + 3]]
                    } else {
                        [255; 4]
                    };
                    frame.rgba[(y * w + x) * 4..(y * w + x) * 4 + 4].copy_from_slice(&px);
                }
            }
            for (p, v) in self.truth[f].iter_mut().zip(self.visible[f].iter_mut()) {
                p.0 += d as f64;
                *v = *v && (2.0..w as f64 - 2.0).contains(&p.0);
            }
        }
    }
}
