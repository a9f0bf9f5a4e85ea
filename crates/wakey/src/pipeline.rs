//! One generation job: GIF + text + parameters → animation.

use serde::{Deserialize, Serialize};
use thiserror::Error;
use wakey_core::{deform, Animation, DeformParams, KeypointTracks, Outline, Point};
use wakey_motion::{DecodedGif, KeypointSource, Tracker, TrackerParams};

use crate::limits::Budget;
use wakey_text::{Align, Font, LayoutOptions};

/// Anything that can go wrong in a job, with a message a user can act on.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Core(#[from] wakey_core::CoreError),
    #[error(transparent)]
    Text(#[from] wakey_text::TextError),
    #[error(transparent)]
    Motion(#[from] wakey_motion::MotionError),
    #[error(transparent)]
    Render(#[from] wakey_render::RenderError),
    #[error(transparent)]
    Color(#[from] crate::color::ColorError),
    /// A [`crate::Limits`] bound (size, frames, pixels, text length, time) was exceeded.
    #[error(transparent)]
    Limit(#[from] crate::limits::LimitExceeded),
    #[error("{0}")]
    Invalid(String),
}

/// How the text is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TextSettings {
    pub text: String,
    /// Font size in pixels per em.
    pub size: f64,
    pub align: TextAlign,
    /// Extra pixels between characters.
    pub letter_spacing: f64,
    /// Line height as a multiple of the size.
    pub line_height: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TextAlign {
    Left,
    #[default]
    Center,
    Right,
}

impl Default for TextSettings {
    fn default() -> Self {
        TextSettings { text: String::new(), size: 96.0, align: TextAlign::Center, letter_spacing: 0.0, line_height: 1.2 }
    }
}

impl TextSettings {
    pub fn layout_options(&self) -> LayoutOptions {
        LayoutOptions {
            size: self.size,
            line_height: self.line_height,
            align: match self.align {
                TextAlign::Left => Align::Left,
                TextAlign::Center => Align::Center,
                TextAlign::Right => Align::Right,
            },
            letter_spacing: self.letter_spacing,
        }
    }
}

/// Every parameter of a job, with the paper's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Params {
    /// Number of motion key points (N) the tracker places.
    pub keypoints: usize,
    #[serde(flatten)]
    pub deform: DeformParams,
    /// Background colour of the GIF for segmentation, when the automatic guess fails.
    pub gif_background: Option<[u8; 3]>,
    /// How far the tracker's key points sit towards the character's rim, 0..=1
    /// (`TrackerParams::rim`).
    pub keypoint_rim: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            keypoints: 10,
            deform: DeformParams::default(),
            gif_background: None,
            keypoint_rim: wakey_motion::DEFAULT_RIM,
        }
    }
}

/// Which stage a progress report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    Tracking,
    Deforming,
}

/// A generation job.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Job {
    pub text: TextSettings,
    pub params: Params,
}

/// What a job produced.
#[derive(Debug, Clone)]
pub struct JobResult {
    pub animation: Animation,
    pub outline: Outline,
    pub tracks: KeypointTracks,
    pub deformed: wakey_core::Deformed,
}

impl Job {
    pub fn new(text: &str) -> Self {
        Job { text: TextSettings { text: text.to_string(), ..Default::default() }, params: Params::default() }
    }

    pub fn validate(&self) -> Result<(), Error> {
        let t = &self.text;
        if !(t.size.is_finite() && (4.0..=1000.0).contains(&t.size)) {
            return Err(Error::Invalid(format!("size must be from 4 to 1000 px, got {}", t.size)));
        }
        if !(t.line_height.is_finite() && (0.5..=5.0).contains(&t.line_height)) {
            return Err(Error::Invalid(format!("line height must be from 0.5 to 5, got {}", t.line_height)));
        }
        if !(t.letter_spacing.is_finite() && t.letter_spacing.abs() <= 1000.0) {
            return Err(Error::Invalid(format!("letter spacing must be within ±1000 px, got {}", t.letter_spacing)));
        }
        if !(1..=64).contains(&self.params.keypoints) {
            return Err(Error::Invalid(format!(
                "the number of key points must be from 1 to 64, got {}",
                self.params.keypoints
            )));
        }
        if !(0.0..=1.0).contains(&self.params.keypoint_rim) {
            return Err(Error::Invalid(format!(
                "the key points' rim share must be from 0 to 1, got {}",
                self.params.keypoint_rim
            )));
        }
        self.params.deform.validate()?;
        Ok(())
    }

    /// Shapes the text with the fonts (primary first, then fallbacks).
    pub fn shape(&self, fonts: &[Font]) -> Result<Outline, Error> {
        self.validate()?;
        Ok(wakey_text::layout(&self.text.text, fonts, &self.text.layout_options())?)
    }

    /// Tracks key points on the GIF with the built-in tracker.
    pub fn track(&self, gif: &DecodedGif) -> Result<KeypointTracks, Error> {
        self.track_within(gif, &Budget::unlimited())
    }

    /// [`Job::shape`] within a budget: the text's length is checked against
    /// [`crate::Limits::max_text_chars`] before any shaping (instead of the text crate's
    /// fixed [`wakey_text::MAX_CHARS`]).
    pub fn shape_within(&self, fonts: &[Font], budget: &Budget) -> Result<Outline, Error> {
        self.validate()?;
        budget.limits.check_text(&self.text.text)?;
        budget.check_time_during("shaping the text")?;
        Ok(wakey_text::layout_with_max(&self.text.text, fonts, &self.text.layout_options(), None)?)
    }

    /// [`Job::track`] within a budget: the GIF is checked against the size limits and the
    /// time limit is checked before every frame.
    pub fn track_within(&self, gif: &DecodedGif, budget: &Budget) -> Result<KeypointTracks, Error> {
        budget.limits.check_gif(gif)?;
        budget.check_time_during("tracking")?;
        let tracker = Tracker {
            params: TrackerParams {
                count: self.params.keypoints,
                background: self.params.gif_background,
                rim: self.params.keypoint_rim,
            },
        };
        let stop = || budget.out_of_time();
        tracker.track_until(gif, &stop).map(|r| r.0).map_err(|e| budget.stage_error(e))
    }

    /// Runs the whole job. `keypoints` replaces the tracker (a key point file, or
    /// corrected key points); `progress(stage, done, total)` reports on long work.
    pub fn run(
        &self,
        gif: &DecodedGif,
        fonts: &[Font],
        keypoints: Option<KeypointTracks>,
        progress: &mut dyn FnMut(Progress, usize, usize),
    ) -> Result<JobResult, Error> {
        let outline = self.shape(fonts)?;
        let tracks = match keypoints {
            Some(t) => wakey_motion::FileKeypoints(t).keypoints(gif)?,
            None => {
                progress(Progress::Tracking, 0, 1);
                let t = self.track(gif)?;
                progress(Progress::Tracking, 1, 1);
                t
            }
        };
        self.run_with_tracks(&outline, &tracks, &gif_delays(gif), None, progress)
    }

    /// [`Job::run`] within a budget: [`crate::Limits`] on the GIF and the text, and the
    /// time limit checked between frames of tracking and deformation.
    pub fn run_within(
        &self,
        gif: &DecodedGif,
        fonts: &[Font],
        keypoints: Option<KeypointTracks>,
        budget: &Budget,
        progress: &mut dyn FnMut(Progress, usize, usize),
    ) -> Result<JobResult, Error> {
        budget.limits.check_gif(gif)?;
        let outline = self.shape_within(fonts, budget)?;
        let tracks = match keypoints {
            Some(t) => wakey_motion::FileKeypoints(t).keypoints(gif)?,
            None => {
                progress(Progress::Tracking, 0, 1);
                let t = self.track_within(gif, budget)?;
                progress(Progress::Tracking, 1, 1);
                t
            }
        };
        self.run_with_tracks_within(&outline, &tracks, &gif_delays(gif), None, budget, progress)
    }

    /// [`Job::run_with_tracks`] within a budget: the time limit is checked between frames.
    pub fn run_with_tracks_within(
        &self,
        outline: &Outline,
        tracks: &KeypointTracks,
        delays_ms: &[u32],
        text_anchors: Option<&[Point]>,
        budget: &Budget,
        progress: &mut dyn FnMut(Progress, usize, usize),
    ) -> Result<JobResult, Error> {
        self.validate()?;
        budget.check_time_during("deforming")?;
        let stop = || budget.out_of_time();
        let deformed = wakey_core::deform_until(
            outline,
            tracks,
            delays_ms,
            &self.params.deform,
            text_anchors,
            &mut |d, t| progress(Progress::Deforming, d, t),
            &stop,
        )
        .map_err(|e| budget.stage_error(e))?;
        Ok(JobResult {
            animation: deformed.animation.clone(),
            outline: outline.clone(),
            tracks: tracks.clone(),
            deformed,
        })
    }

    /// The deformation alone, for when outline and tracks are at hand (edits in the
    /// web app re-run only this).
    pub fn run_with_tracks(
        &self,
        outline: &Outline,
        tracks: &KeypointTracks,
        delays_ms: &[u32],
        text_anchors: Option<&[Point]>,
        progress: &mut dyn FnMut(Progress, usize, usize),
    ) -> Result<JobResult, Error> {
        self.validate()?;
        let deformed = deform(outline, tracks, delays_ms, &self.params.deform, text_anchors, &mut |d, t| {
            progress(Progress::Deforming, d, t)
        })?;
        Ok(JobResult {
            animation: deformed.animation.clone(),
            outline: outline.clone(),
            tracks: tracks.clone(),
            deformed,
        })
    }
}

/// Each frame's delay in milliseconds.
pub fn gif_delays(gif: &DecodedGif) -> Vec<u32> {
    gif.frames.iter().map(|f| f.delay_ms).collect()
}

/// Checks hand edits against an animation: frame and point in range, finite offsets.
pub fn check_point_offsets(anim: &Animation, offsets: &[crate::project::PointOffset]) -> Result<(), Error> {
    let m = anim.outline.len();
    for o in offsets {
        if o.frame >= anim.frames.len() {
            return Err(Error::Invalid(format!(
                "a control point edit is on frame {} but the animation has {} frames",
                o.frame,
                anim.frames.len()
            )));
        }
        if o.point >= m {
            return Err(Error::Invalid(format!(
                "a control point edit moves point {} but the outline has {m} points (the text or densification changed?)",
                o.point
            )));
        }
        if !(o.dx.is_finite() && o.dy.is_finite() && o.dx.abs() <= 1e5 && o.dy.abs() <= 1e5) {
            return Err(Error::Invalid("a control point edit is not a finite offset within ±100000".into()));
        }
    }
    Ok(())
}

/// Adds hand edits of glyph control points after the optimisation. All or nothing: on
/// an error the animation is unchanged.
pub fn apply_point_offsets(anim: &mut Animation, offsets: &[crate::project::PointOffset]) -> Result<(), Error> {
    check_point_offsets(anim, offsets)?;
    for o in offsets {
        let p = &mut anim.frames[o.frame][o.point];
        p.x += o.dx;
        p.y += o.dy;
    }
    Ok(())
}
