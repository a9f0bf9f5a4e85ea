//! Cartoon characters drawn by code under known motion.
//!
//! Two uses: the bundled driving GIF of `wakey demo` ([`sample_blob`]), and synthetic ground
//! truth for evaluating the key point tracker ([`family`]): every frame comes with the true
//! image positions of named body points ([`TRUTH_NAMES`]).
//!
//! A character is a [`Pose`] (centre, squash, tilt, bend, limb angles, ...) drawn by [`draw`];
//! a motion is a function from loop time to `Pose`. Everything is deterministic.
//! "Left" and "right" are as seen in the image (viewer's left).
//!
//! ```
//! use wakey_synth::{draw, truth, visible, Pose, TRUTH_NAMES};
//!
//! let pose = Pose::neutral();
//! let rgba = draw(&pose, 256, 256);
//! assert_eq!(rgba.len(), 256 * 256 * 4);
//! // Ground truth: the body centre is drawn in the body colour, not the white background.
//! let (x, y) = truth(&pose)[0];
//! assert_eq!(TRUTH_NAMES[0], "body_centre");
//! let i = (y as usize * 256 + x as usize) * 4;
//! assert_ne!(&rgba[i..i + 3], &[255, 255, 255]);
//! // A corner far from the character stays background.
//! assert_eq!(&rgba[..4], &[255, 255, 255, 255]);
//! assert!(visible(&pose).iter().all(|&v| v)); // standing still, nothing is hidden
//! ```

#![warn(missing_docs)]

pub mod bad;
mod draw;
mod motion;

pub use draw::{draw, truth, visible, Pose, TRUTH_NAMES};
pub use motion::{family, sample_blob, FAMILIES};

/// One frame as straight (non-premultiplied) RGBA8, row by row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SynthFrame {
    /// `width × height × 4` bytes of the owning [`SynthGif`].
    pub rgba: Vec<u8>,
    /// How long the frame shows, in milliseconds.
    pub delay_ms: u32,
}

/// An animation with ground truth: `truth[f][k]` is the pixel position of body point
/// `truth_names[k]` on frame `f`, and `visible[f][k]` says whether it can be seen there
/// (trackers are scored on the points they can see, as in TAP-Vid).
#[derive(Debug, Clone, PartialEq)]
pub struct SynthGif {
    /// Canvas width, in pixels.
    pub width: u32,
    /// Canvas height, in pixels.
    pub height: u32,
    /// The frames in play order.
    pub frames: Vec<SynthFrame>,
    /// Per frame, the `(x, y)` pixel position of each body point, in `truth_names` order.
    pub truth: Vec<Vec<(f64, f64)>>,
    /// Per frame, whether each body point can be seen (not hidden behind the body or off
    /// the canvas).
    pub visible: Vec<Vec<bool>>,
    /// The body points' names ([`TRUTH_NAMES`]).
    pub truth_names: Vec<&'static str>,
}

impl SynthGif {
    /// The ground truth of `count` frames picked evenly from the loop (frame `f * n / count`
    /// of its `n`), as points: key points for tests and benchmarks that skip tracking.
    pub fn truth_points(&self, count: usize) -> Vec<Vec<kurbo::Point>> {
        let n = self.truth.len();
        (0..count).map(|f| self.truth[f * n / count].iter().map(|&(x, y)| kurbo::Point::new(x, y)).collect()).collect()
    }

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
