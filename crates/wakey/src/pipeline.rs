//! The pipeline: a [`Source`] (text, word cloud, SVG) and a [`Motion`] (tracker, key point
//! file, FOMM) become a [`Project`] in one call, [`generate`].
//!
//! Every front end (the CLI, the server, batch, the wasm build, Python) calls
//! [`generate`] once; [`Job`]'s three stages (shape, track, deform) are there for tools
//! that time or fuzz one stage.

use std::sync::Mutex;

use wakey_core::deform::{deform_cached, SolverCache};
use wakey_core::{Deformed, KeypointTracks, Outline, Point};
use wakey_motion::{DecodedGif, FileKeypoints, KeypointSource, TrackReport, Tracker, TrackerParams};
use wakey_shapes::wordcloud::{self, Cloud};
use wakey_text::Font;

use crate::error::Error;
use crate::limits::Budget;
use crate::project::{FontRef, GifRef, Project};
use crate::settings::{Params, Settings, TextSettings};

/// What is animated.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum Source {
    /// The settings' text, set in `fonts` (primary first, then fallbacks); `font` names
    /// the primary in the project.
    Text {
        /// Primary font and fallbacks.
        fonts: Vec<Font>,
        /// How the project names the font.
        font: FontRef,
    },
    /// An outline at hand: an SVG's paths ([`crate::shapes::svg_outline`]), or text shaped
    /// earlier with [`Job::shape`] (the server caches shapes across slider moves).
    Outline {
        /// The rest outline.
        outline: std::sync::Arc<Outline>,
        /// `svg:<name>`, or the font the text was set in.
        reference: FontRef,
    },
    /// A word cloud ([`wordcloud::build_cloud`]); its placed words become the project's
    /// text. Words move rigidly unless `deform_glyphs`.
    WordCloud {
        /// The laid-out cloud.
        cloud: std::sync::Arc<Cloud>,
        /// The font of the words.
        font: FontRef,
        /// Deform each word's glyphs as text is (else each word moves as one piece).
        deform_glyphs: bool,
    },
}

impl Source {
    /// The settings' text in a bundled font (by name) with the bundled fallbacks.
    pub fn bundled_text(name: &str) -> Result<Source, Error> {
        let font = wakey_text::bundled::by_name(name).ok_or_else(|| {
            Error::Invalid(format!(
                "unknown font '{name}': the bundled fonts are {}",
                wakey_text::bundled::NAMES.join(", ")
            ))
        })?;
        let reference = FontRef::bundled(&name.trim().to_ascii_lowercase(), font.family_name());
        Ok(Source::Text { fonts: wakey_text::bundled::with_fallback(font), font: reference })
    }
}

/// Where the motion comes from.
#[non_exhaustive]
pub enum Motion<'a> {
    /// The built-in model-free tracker (`keypoints`, `keypoint_rim`, `gif_background`).
    Tracker,
    /// Key points at hand: a key point file, or key points corrected by hand. They are
    /// fitted to the GIF (frame count, size) first.
    Keypoints(KeypointTracks),
    /// Text key points by another detector (FOMM's, see [`TextMotion`]): `driving` are the
    /// GIF's key points (detected when `None`).
    Detector {
        /// The detector.
        detector: &'a dyn TextMotion,
        /// The GIF's key points, if at hand (e.g. corrected by hand).
        driving: Option<KeypointTracks>,
    },
}

impl std::fmt::Debug for Motion<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Motion::Tracker => f.write_str("Tracker"),
            Motion::Keypoints(t) => write!(f, "Keypoints({} × {})", t.frame_count(), t.count()),
            Motion::Detector { .. } => f.write_str("Detector"),
        }
    }
}

/// A key point detector that also finds the text's own key points (FOMM's, in
/// `crate::fomm` with the `fomm` feature): the GIF's key points in its pixels, and the
/// text's key points on every frame with their anchors on the rest outline.
pub trait TextMotion {
    /// The GIF's key points in its pixels.
    fn driving(&self, gif: &DecodedGif) -> Result<KeypointTracks, Error>;
    /// Key points of the text on every frame (text units) and their rest anchors.
    fn text_motion(
        &self,
        outline: &Outline,
        gif: &DecodedGif,
        driving: &KeypointTracks,
        settings: &Settings,
    ) -> Result<Option<(KeypointTracks, Vec<Point>)>, Error>;
}

/// Which stage a progress report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Progress {
    /// Tracking key points: the built-in tracker reports its frames (`done` of the GIF's
    /// frames); a detector reports 0 of 1 when it starts and 1 of 1 when done.
    Tracking,
    /// Deforming the outline, frame by frame.
    Deforming,
}

/// How one [`generate`] runs: its budget (limits and deadline) and a progress report.
pub struct RunOptions<'a> {
    /// Limits on the GIF and the text, and the time limit, checked between frames.
    pub budget: Budget<'a>,
    /// `progress(stage, done, total)` on long work.
    pub progress: Option<&'a mut dyn FnMut(Progress, usize, usize)>,
    /// The GIF's file name, kept in the project.
    pub gif_name: Option<String>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions { budget: Budget::new(crate::Limits::default(), None), progress: None, gif_name: None }
    }
}

/// What [`generate`] made: the project (settings, key points, every frame) and what the
/// deformation reports besides.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The project: ready to export, save or render.
    pub project: Project,
    /// The text's key points per frame (text units); empty for a rigid word cloud.
    pub text_keypoints: Vec<Vec<Point>>,
    /// Per frame, the contours that turned inside out or collapsed.
    pub flipped: Vec<Vec<u32>>,
}

/// The whole pipeline in one call: shapes the source, finds the motion, deforms, and
/// returns the project.
///
/// ```
/// use wakey::{generate, Format, Motion, RunOptions, Settings, Source};
///
/// // A driving GIF: here the bundled sample character, drawn by code.
/// let gif = wakey::Limits::default().decode_gif(&wakey::sample::gif()?)?;
/// let mut settings = Settings::default();
/// settings.text.text = "Hi".into();
/// settings.set("alpha", serde_json::json!(3)).unwrap();
/// let g = generate(&Source::bundled_text("inter")?, Motion::Tracker, &settings, &gif, RunOptions::default())?;
/// assert_eq!(g.project.animation.frames.len(), gif.frames.len());
/// let svg = wakey::export(&g.project, Format::Svg)?;
/// assert!(svg.starts_with(b"<svg"));
/// # Ok::<(), wakey::Error>(())
/// ```
pub fn generate(
    source: &Source,
    motion: Motion<'_>,
    settings: &Settings,
    gif: &DecodedGif,
    opts: RunOptions<'_>,
) -> Result<Generated, Error> {
    generate_with(source, motion, settings, gif, opts, None)
}

/// [`generate`] whose deformation takes its per-glyph solvers from `solvers` when an
/// earlier one of the same outline, solve parameters and frame count left them there,
/// and leaves its own there (see [`SolverCache`]): an app's preview after a dragged key
/// point or a guard setting factorises again only the frames that changed. The result
/// agrees with [`generate`]'s to the solve's tolerance. The cache is locked only to lend
/// its entries out and take them back, not while the deformation runs; a deformation
/// that runs meanwhile finds it empty.
pub fn generate_cached(
    source: &Source,
    motion: Motion<'_>,
    settings: &Settings,
    gif: &DecodedGif,
    opts: RunOptions<'_>,
    solvers: &Mutex<SolverCache>,
) -> Result<Generated, Error> {
    generate_with(source, motion, settings, gif, opts, Some(solvers))
}

fn generate_with(
    source: &Source,
    motion: Motion<'_>,
    settings: &Settings,
    gif: &DecodedGif,
    mut opts: RunOptions<'_>,
    solvers: Option<&Mutex<SolverCache>>,
) -> Result<Generated, Error> {
    settings.validate()?;
    let budget = &opts.budget;
    budget.limits.check_gif(gif)?;
    let mut progress = |s: Progress, d: usize, t: usize| {
        if let Some(p) = opts.progress.as_mut() {
            p(s, d, t);
        }
    };
    let mut job = Job { text: settings.text.clone(), params: settings.params.clone() };
    // The rest outline, and how the project names its source.
    let (outline, reference) = match source {
        Source::Text { fonts, font } => (std::sync::Arc::new(job.shape(fonts, budget)?), font.clone()),
        Source::Outline { outline, reference } => (outline.clone(), reference.clone()),
        Source::WordCloud { cloud, font, .. } => {
            let placed: Vec<&str> = cloud.words.iter().map(|w| w.word.as_str()).collect();
            job.text = TextSettings { text: placed.join(" "), ..TextSettings::default() };
            (std::sync::Arc::new(cloud.outline.clone()), font.clone())
        }
    };
    // The GIF's key points (kept in the project) and, for a detector, the text's own.
    let (tracks, text_motion) = match motion {
        Motion::Tracker => (job.track_reporting(gif, budget, &mut |d, t| progress(Progress::Tracking, d, t))?.0, None),
        Motion::Keypoints(t) => (FileKeypoints(t).keypoints(gif)?, None),
        Motion::Detector { detector, driving } => {
            progress(Progress::Tracking, 0, 1);
            let driving = match driving {
                Some(t) => FileKeypoints(t).keypoints(gif)?,
                None => detector.driving(gif)?,
            };
            progress(Progress::Tracking, 1, 1);
            budget.check_time_during("detecting key points")?;
            let tm = detector.text_motion(&outline, gif, &driving, settings)?;
            (driving, tm)
        }
    };
    let delays = gif_delays(gif);
    let settings = Settings { text: job.text.clone(), ..settings.clone() };
    if let Source::WordCloud { cloud, deform_glyphs: false, .. } = source {
        let p = &job.params.deform.solve;
        let animation = wordcloud::animate_anchors(cloud, &tracks, &delays, p.amplitude, p.e)
            .map_err(|e| Error::Invalid(e.to_string()))?;
        let project = Project::new(&settings, reference, GifRef::of(gif, opts.gif_name.take()), &tracks, animation);
        return Ok(Generated { project, text_keypoints: vec![], flipped: vec![] });
    }
    let d = match &text_motion {
        Some((text_tracks, anchors)) => {
            job.deform_with(&outline, text_tracks, &delays, Some(anchors), budget, &mut progress, solvers)?
        }
        None => job.deform_with(&outline, &tracks, &delays, None, budget, &mut progress, solvers)?,
    };
    let Deformed { animation, text_keypoints, flipped, .. } = d;
    let project = Project::new(&settings, reference, GifRef::of(gif, opts.gif_name.take()), &tracks, animation);
    Ok(Generated { project, text_keypoints: text_keypoints.frames, flipped })
}

/// Tracks key points on a GIF with the built-in tracker, within a budget: the front ends'
/// key point views (`wakey keypoints`, the web app's correction view) call this.
pub fn track(gif: &DecodedGif, params: &Params, budget: &Budget<'_>) -> Result<(KeypointTracks, TrackReport), Error> {
    Job { text: TextSettings::default(), params: params.clone() }.track(gif, budget)
}

/// [`track`] that reports its frames as it goes: `progress(done, total)`, `total` being
/// the GIF's frame count (the server's job progress, a CLI's bar).
pub fn track_reporting(
    gif: &DecodedGif,
    params: &Params,
    budget: &Budget<'_>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(KeypointTracks, TrackReport), Error> {
    Job { text: TextSettings::default(), params: params.clone() }.track_reporting(gif, budget, progress)
}

/// Key points from a key point file, checked and fitted to the GIF.
pub fn keypoints_for(file: wakey_core::keypoints::KeypointFile, gif: &DecodedGif) -> Result<KeypointTracks, Error> {
    let t = KeypointTracks::from_file(file, Some((gif.width, gif.height)))?;
    Ok(FileKeypoints(t).keypoints(gif)?)
}

/// The three stages of one job, for tools that run or time one stage alone ([`generate`]
/// runs them all).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Job {
    /// How the text is set.
    pub text: TextSettings,
    /// Tracker and deformation parameters.
    pub params: Params,
}

impl Job {
    /// A job for `text` with the default parameters.
    pub fn new(text: &str) -> Self {
        Job { text: TextSettings { text: text.to_string(), ..Default::default() }, params: Params::default() }
    }

    /// Checks every parameter against the schema, and their combination.
    pub fn validate(&self) -> Result<(), Error> {
        Settings { text: self.text.clone(), params: self.params.clone(), ..Settings::default() }.validate()
    }

    /// Shapes the text with the fonts (primary first, then fallbacks) within a budget: the
    /// text's length is checked against [`crate::Limits::max_text_chars`] first.
    pub fn shape(&self, fonts: &[Font], budget: &Budget<'_>) -> Result<Outline, Error> {
        self.validate()?;
        budget.limits.check_text(&self.text.text)?;
        budget.check_time_during("shaping the text")?;
        Ok(wakey_text::layout_with_max(&self.text.text, fonts, &self.text.layout_options(), None)?)
    }

    /// Tracks key points on the GIF with the built-in tracker; the GIF is checked against
    /// the size limits and the time limit before every frame.
    pub fn track(&self, gif: &DecodedGif, budget: &Budget<'_>) -> Result<(KeypointTracks, TrackReport), Error> {
        self.track_reporting(gif, budget, &mut |_, _| {})
    }

    /// [`Job::track`] that reports `progress(done, total)` before each of the GIF's `total`
    /// frames and once more when done (`total` of `total`).
    pub fn track_reporting(
        &self,
        gif: &DecodedGif,
        budget: &Budget<'_>,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<(KeypointTracks, TrackReport), Error> {
        self.validate()?;
        budget.limits.check_gif(gif)?;
        budget.check_time_during("tracking")?;
        let tracker = Tracker {
            params: TrackerParams {
                count: self.params.keypoints,
                background: self.params.gif_background,
                rim: self.params.keypoint_rim,
            },
        };
        // The tracker asks `stop` once before each frame: that is where its frames are counted.
        let total = gif.frames.len();
        let (done, report) = (std::cell::Cell::new(0), std::cell::RefCell::new(&mut *progress));
        let stop = || {
            (report.borrow_mut())(done.get().min(total), total);
            done.set(done.get() + 1);
            budget.out_of_time()
        };
        let tracked = tracker.track_until(gif, &stop).map_err(|e| budget.stage_error(e))?;
        progress(total, total);
        Ok(tracked)
    }

    /// Aligns the outline to the key points and optimises it on every frame;
    /// `text_anchors` are the text's own rest key points when a detector found them.
    pub fn deform(
        &self,
        outline: &Outline,
        tracks: &KeypointTracks,
        delays_ms: &[u32],
        text_anchors: Option<&[Point]>,
        budget: &Budget<'_>,
        progress: &mut dyn FnMut(Progress, usize, usize),
    ) -> Result<Deformed, Error> {
        self.deform_with(outline, tracks, delays_ms, text_anchors, budget, progress, None)
    }

    /// [`Job::deform`] through a shared [`SolverCache`], as [`generate_cached`] deforms.
    #[allow(clippy::too_many_arguments, reason = "Job::deform's arguments and the cache")]
    pub fn deform_cached(
        &self,
        outline: &Outline,
        tracks: &KeypointTracks,
        delays_ms: &[u32],
        text_anchors: Option<&[Point]>,
        budget: &Budget<'_>,
        progress: &mut dyn FnMut(Progress, usize, usize),
        solvers: &Mutex<SolverCache>,
    ) -> Result<Deformed, Error> {
        self.deform_with(outline, tracks, delays_ms, text_anchors, budget, progress, Some(solvers))
    }

    #[allow(clippy::too_many_arguments, reason = "Job::deform_cached's arguments")]
    fn deform_with(
        &self,
        outline: &Outline,
        tracks: &KeypointTracks,
        delays_ms: &[u32],
        text_anchors: Option<&[Point]>,
        budget: &Budget<'_>,
        progress: &mut dyn FnMut(Progress, usize, usize),
        solvers: Option<&Mutex<SolverCache>>,
    ) -> Result<Deformed, Error> {
        self.validate()?;
        budget.check_time_during("deforming")?;
        let stop = || budget.out_of_time();
        let params = &self.params.deform;
        let mut progress = |d, t| progress(Progress::Deforming, d, t);
        let deformed = match solvers {
            None => wakey_core::deform_until(outline, tracks, delays_ms, params, text_anchors, &mut progress, &stop),
            Some(shared) => {
                // Only take_all and merge run under the lock, so a panic cannot leave it
                // half changed: a poisoned lock's cache is still whole.
                let lock = || shared.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                let mut lent = lock().take_all();
                let d =
                    deform_cached(outline, tracks, delays_ms, params, text_anchors, &mut progress, &stop, &mut lent);
                lock().merge(lent);
                d
            }
        };
        deformed.map_err(|e| budget.stage_error(e))
    }
}

/// Each frame's delay in milliseconds.
pub fn gif_delays(gif: &DecodedGif) -> Vec<u32> {
    gif.frames.iter().map(|f| f.delay_ms).collect()
}

/// Each frame as an image for the encoders (with [`gif_delays`], the animation re-encoded).
pub fn gif_frames(gif: &DecodedGif) -> Vec<wakey_render::Rgba> {
    gif.frames
        .iter()
        .map(|f| wakey_render::Rgba { width: gif.width, height: gif.height, data: f.rgba.clone() })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drag of one key point on one frame, previewed through a shared cache, agrees with
    /// the uncached pipeline, and the second preview takes its solvers from the cache.
    #[test]
    fn a_cached_preview_after_a_drag_agrees_with_generate() {
        let gif = crate::Limits::default().decode_gif(&crate::sample::gif().unwrap()).unwrap();
        let mut settings = Settings::default();
        settings.text.text = "Hi".into();
        let source = Source::bundled_text("inter").unwrap();
        let tracks = track(&gif, &settings.params, &Budget::unlimited()).unwrap().0;
        let solvers = Mutex::new(SolverCache::default());
        let opts = || RunOptions { budget: Budget::unlimited(), ..RunOptions::default() };
        generate_cached(&source, Motion::Keypoints(tracks.clone()), &settings, &gif, opts(), &solvers).unwrap();
        // One guard at a time: two in one expression would deadlock.
        let state = || {
            let c = solvers.lock().unwrap();
            (c.len(), c.hits())
        };
        assert_eq!(state(), (1, 0));
        let mut dragged = tracks;
        let mid = dragged.frame_count() / 2;
        dragged.frames[mid][0].x += 3.0;
        let cached =
            generate_cached(&source, Motion::Keypoints(dragged.clone()), &settings, &gif, opts(), &solvers).unwrap();
        assert_eq!(state(), (1, 1));
        let plain = generate(&source, Motion::Keypoints(dragged), &settings, &gif, opts()).unwrap();
        let (a, b) = (&cached.project.animation.frames, &plain.project.animation.frames);
        assert_eq!(a.len(), b.len());
        let dev = a.iter().flatten().zip(b.iter().flatten()).map(|(p, q)| (*p - *q).hypot()).fold(0.0, f64::max);
        assert!(dev < 1e-3, "the cached preview is {dev} units from generate's");
        assert_eq!(cached.flipped, plain.flipped);
    }
}
