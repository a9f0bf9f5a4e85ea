//! Key point sources: the built-in model-free tracker and key points from a file.
//!
//! The tracker spreads N key points over the character on frame 1 by k-means over
//! its foreground pixels; the Voronoi cell of each centre (dilated a little into the
//! background, so the silhouette edge is part of the template) is that key point's
//! "part". Every frame is matched against **frame 1's** appearance (so nothing
//! drifts) with a truncated colour + foreground difference on an image pyramid:
//! 1. the whole character's affine motion, from the previous frame's, the mask
//!    moments' (centroid + spread: survives any jump, zoom or squash) and the
//!    centroid shift, then refined by coordinate search over rotation, scales and
//!    shears;
//! 2. each part's own affine motion about its key point, starting from the whole
//!    character's (coarse-to-fine translation, linear part refined at ½ resolution);
//! 3. parts that match badly lean on their neighbours; jumps are flagged;
//! 4. the built-in key points are then nudged (confidence-weighted) so that the
//!    inverse-distance blend of their displacements reproduces the frame's
//!    silhouette, since that blend is what moves the text.

//!
//! The stages live in `track/`: `place` (key points and parts on frame 1), `matcher`
//! (pyramids, templates and their search), `run` (one run as context structs), `fit` (the
//! silhouette fit) and `tuning` (every tuning constant, documented).

mod fit;
mod matcher;
mod place;
mod run;
mod tuning;

use wakey_core::{KeypointTracks, Point};

use crate::mask::foreground_mask_rgba;
use crate::{DecodedGif, MotionError};
use place::place_keypoints;

/// Anything that gives key point tracks for a decoded GIF.
pub trait KeypointSource {
    /// The key point tracks of `gif`, in its pixels, with confidences where the source has them.
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError>;
}

/// Parameters of the built-in tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerParams {
    /// Number of key points N, 1..=64 (default 10, as FOMM).
    pub count: usize,
    /// Background colour; estimated from the frame border when `None`.
    pub background: Option<[u8; 3]>,
    /// How far each built-in key point moves from its k-means centre towards its part's
    /// outermost pixel, 0..=1 (default [`DEFAULT_RIM`]). Key points near the rim let the
    /// motion reach the silhouette's extremities (FOMM's sit there too): the motion follows
    /// the character more closely, but legs and ears then pull glyphs apart (docs/motion.md
    /// has both).
    pub rim: f64,
}

/// Default [`TrackerParams::rim`]: a fifth of the way out. On the driving GIFs it follows
/// the silhouette better than the centres (IoU 0.791 against 0.780) and the text read no
/// worse by OCR; further out, legibility fell (docs/motion.md).
pub const DEFAULT_RIM: f64 = 0.2;

impl Default for TrackerParams {
    fn default() -> Self {
        Self { count: 10, background: None, rim: DEFAULT_RIM }
    }
}

/// The built-in model-free tracker.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tracker {
    /// The tracker's settings (number of key points, rim, background).
    pub params: TrackerParams,
}

impl Tracker {
    /// A tracker with these settings.
    pub fn new(params: TrackerParams) -> Self {
        Self { params }
    }
}

/// Key points read elsewhere (a JSON file, the correction view). The frame count must
/// match the GIF's; coordinates are rescaled when the file's size differs.
#[derive(Debug, Clone, PartialEq)]
pub struct FileKeypoints(pub KeypointTracks);

impl KeypointSource for FileKeypoints {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError> {
        let t = &self.0;
        t.validate().map_err(|e| MotionError::KeypointMismatch(e.to_string()))?;
        if t.frames.len() != gif.frames.len() {
            return Err(MotionError::KeypointMismatch(format!(
                "the file has {} frames of key points but the GIF has {} frames",
                t.frames.len(),
                gif.frames.len()
            )));
        }
        if t.width == 0 || t.height == 0 {
            return Err(MotionError::KeypointMismatch(format!("the file's size is {}×{}", t.width, t.height)));
        }
        let sx = f64::from(gif.width) / f64::from(t.width);
        let sy = f64::from(gif.height) / f64::from(t.height);
        let mut out = t.clone();
        out.width = gif.width;
        out.height = gif.height;
        if sx != 1.0 || sy != 1.0 {
            for p in out.frames.iter_mut().flatten() {
                *p = Point::new(p.x * sx, p.y * sy);
            }
            out.subject = t.subject.map(|r| wakey_core::Rect::new(r.x0 * sx, r.y0 * sy, r.x1 * sx, r.y1 * sy));
        }
        Ok(out)
    }
}

/// Per-frame diagnostics of the built-in tracker, next to its [`KeypointTracks`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackReport {
    /// `jumps[f][k]`: between frames f − 1 and f, key point k moved much more than the
    /// whole character's motion explains (frame 0 is never flagged). On the synthetic
    /// families these were mostly false alarms: the guidance is [`TrackReport::doubts`].
    pub jumps: Vec<Vec<bool>>,
    /// `doubts[f][k]`: whether key point k on frame f deserves a look in the correction view,
    /// and why (frame 0 is never doubtful). The one rule for the app's guidance, calibrated on
    /// the synthetic families with known truth (`tests/flags.rs`, docs/motion.md), its bars
    /// raised to what is typical of the whole run, so a real character's usual bending and
    /// changing looks are not flagged on every frame.
    pub doubts: Vec<Vec<Option<Doubt>>>,
    /// The whole character's affine motion per frame, `[a, b, c, d, e, f]`: a frame-1
    /// point (x, y) goes to (a x + b y + e, c x + d y + f).
    pub global: Vec<[f64; 6]>,
}

/// Why a key point is doubtful ([`TrackReport::doubts`]); serialised as
/// `{"reason": "low-confidence", "confidence": 0.42}` or `{"reason": "ambiguous", "px": 6.1}`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum Doubt {
    /// Its part matches frame 1's appearance badly here (confidence below 0.5, and below
    /// what is usual for the run and for this key point): it may be lost.
    LowConfidence {
        /// The key point's confidence on this frame.
        confidence: f32,
    },
    /// Its part fits nearly as well where the whole character's motion would put it, `px`
    /// pixels away: the match is ambiguous (it may have slid along an edge).
    Ambiguous {
        /// The distance to the whole character's prediction, in pixels.
        px: f64,
    },
}

impl Doubt {
    /// The reason as a short name: `low-confidence` or `ambiguous`.
    pub fn reason(&self) -> &'static str {
        match self {
            Doubt::LowConfidence { .. } => "low-confidence",
            Doubt::Ambiguous { .. } => "ambiguous",
        }
    }
}

impl Tracker {
    /// Tracks the built-in key points (see [`initial_keypoints`]) and also returns the
    /// jump and doubt flags.
    pub fn track_with_report(&self, gif: &DecodedGif) -> Result<(KeypointTracks, TrackReport), MotionError> {
        self.run(gif, None, &|| false)
    }

    /// [`Tracker::track_with_report`] that asks `stop()` before each frame and gives up
    /// with [`MotionError::Stopped`] when it says yes (a caller's deadline: this crate
    /// reads no clock, so it runs in WebAssembly too).
    pub fn track_until(
        &self,
        gif: &DecodedGif,
        stop: &dyn Fn() -> bool,
    ) -> Result<(KeypointTracks, TrackReport), MotionError> {
        self.run(gif, None, stop)
    }

    /// Tracks the given frame-1 points instead of the built-in ones (1 to 64 points,
    /// inside the canvas); used for evaluation and by the correction view.
    pub fn track_points(
        &self,
        gif: &DecodedGif,
        initial: &[Point],
    ) -> Result<(KeypointTracks, TrackReport), MotionError> {
        if !(1..=64).contains(&initial.len()) {
            return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {}", initial.len())));
        }
        let inside = |p: &Point| {
            p.x.is_finite()
                && p.y.is_finite()
                && (0.0..f64::from(gif.width)).contains(&p.x)
                && (0.0..f64::from(gif.height)).contains(&p.y)
        };
        if let Some(p) = initial.iter().find(|p| !inside(p)) {
            return Err(MotionError::InvalidParams(format!("the key point ({}, {}) is off the canvas", p.x, p.y)));
        }
        self.run(gif, Some(initial), &|| false)
    }

    fn run(
        &self,
        gif: &DecodedGif,
        given: Option<&[Point]>,
        stop: &dyn Fn() -> bool,
    ) -> Result<(KeypointTracks, TrackReport), MotionError> {
        run::track(gif, &self.params, given, stop)
    }
}

impl KeypointSource for Tracker {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError> {
        self.run(gif, None, &|| false).map(|r| r.0)
    }
}

fn check_rim(rim: f64) -> Result<(), MotionError> {
    if (0.0..=1.0).contains(&rim) {
        Ok(())
    } else {
        Err(MotionError::InvalidParams(format!("the key points' rim share must be 0 to 1, not {rim}")))
    }
}

/// The key points the tracker places on frame 1 (exposed for tests and the UI).
pub fn initial_keypoints(gif: &DecodedGif, params: &TrackerParams) -> Result<Vec<Point>, MotionError> {
    if !(1..=64).contains(&params.count) {
        return Err(MotionError::InvalidParams(format!("key point count must be 1 to 64, not {}", params.count)));
    }
    check_rim(params.rim)?;
    let first = gif.frames.first().ok_or(MotionError::NoFrames)?;
    let mask = foreground_mask_rgba(&first.rgba, gif.width, gif.height, params.background);
    if mask.count() == 0 {
        return Err(MotionError::NoForeground);
    }
    place_keypoints(&mask, params.count, params.rim)
}
