//! Resource limits of one job: GIF size, frames, pixels, text length and time.
//!
//! One [`Limits`] value is shared by the CLI (`--max-*` flags, `--timeout`), the server
//! (`wakey serve` takes the same flags) and the browser build. Each bound is an `Option`:
//! `None` turns it off. The defaults are far above anything a desktop user makes by
//! accident (a 4096 × 4096 GIF, 2,000 frames, 200 million pixels in all, 2,000
//! characters, 10 minutes a job) and still stop decompression bombs and runaway jobs.
//!
//! Time is measured by the caller: a [`Budget`] holds the limits and, optionally, a clock
//! (`&dyn Fn() -> Duration`, the time since the job started). The pure code only asks the
//! budget "stop?" between frames, so it reads no clock itself and runs in WebAssembly,
//! where `std::time::Instant::now` panics.
//!
//! ```
//! use std::time::{Duration, Instant};
//! use wakey::{Budget, Limits};
//!
//! let limits = Limits { max_frames: Some(500), timeout: Some(Duration::from_secs(60)), ..Limits::default() };
//! let start = Instant::now();
//! let clock = move || start.elapsed();
//! let budget = Budget::new(limits, Some(&clock));
//! assert!(budget.check_time().is_ok());
//! let e = limits.check_text(&"a".repeat(3000)).unwrap_err();
//! assert_eq!((e.value, e.max), (3000, 2000));
//! assert!(e.to_string().contains("--max-text"));
//! ```

use std::fmt;

use crate::error::Error;
use std::time::Duration;

use wakey_motion::{DecodeLimits, DecodedGif, MotionError, VideoDecoder};

pub use crate::error::{Limit, LimitExceeded};

/// Bounds on one job. `None` turns a bound off; see the module docs for the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest GIF width, in pixels.
    pub max_width: Option<u32>,
    /// Largest GIF height, in pixels.
    pub max_height: Option<u32>,
    /// Most GIF frames.
    pub max_frames: Option<usize>,
    /// Most pixels over all frames: width × height × frames of the composited GIF, and
    /// also the pixels of all frames as stored (a frame may be larger than the screen).
    pub max_pixels: Option<u64>,
    /// Most characters of text (Unicode scalar values, control characters included).
    pub max_text_chars: Option<usize>,
    /// Longest a job may run: decoding, tracking, deformation and encoding together.
    pub timeout: Option<Duration>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_width: Some(4096),
            max_height: Some(4096),
            max_frames: Some(2000),
            max_pixels: Some(200_000_000),
            max_text_chars: Some(wakey_text::MAX_CHARS),
            timeout: Some(Duration::from_secs(600)),
        }
    }
}

impl Limits {
    /// Every bound off.
    pub fn none() -> Self {
        Limits {
            max_width: None,
            max_height: None,
            max_frames: None,
            max_pixels: None,
            max_text_chars: None,
            timeout: None,
        }
    }

    /// The decoder's bounds (an off bound becomes the type's maximum).
    pub fn decode_limits(&self) -> DecodeLimits {
        DecodeLimits {
            max_width: self.max_width.unwrap_or(u32::MAX),
            max_height: self.max_height.unwrap_or(u32::MAX),
            max_frames: self.max_frames.unwrap_or(usize::MAX),
            max_total_pixels: self.max_pixels.unwrap_or(u64::MAX),
        }
    }

    /// Decodes a GIF within these limits; a bound that stops it gives [`LimitExceeded`]
    /// (inside [`Error::Limit`]), other problems [`Error::Motion`].
    pub fn decode_gif(&self, bytes: &[u8]) -> Result<DecodedGif, Error> {
        wakey_motion::decode_gif(bytes, &self.decode_limits()).map_err(|e| self.motion_error(e, None))
    }

    /// Decodes any driving input within these limits, told apart by its first bytes, never
    /// by a file name: GIF, APNG (and still PNG), animated (and still) WebP; MP4, MOV, WebM
    /// and MKV through the `ffmpeg` program with the `video` feature (without it, a video
    /// gives an error saying this build has no video decoder). Bounds and errors as
    /// [`Limits::decode_gif`]; a missing ffmpeg is an error that says how to install it.
    pub fn decode_animation(&self, bytes: &[u8]) -> Result<DecodedGif, Error> {
        #[cfg(feature = "video")]
        let video = wakey_motion::FfmpegDecoder::default();
        #[cfg(feature = "video")]
        let video: Option<&dyn VideoDecoder> = Some(&video);
        #[cfg(not(feature = "video"))]
        let video: Option<&dyn VideoDecoder> = None;
        self.decode_animation_with(bytes, video)
    }

    /// [`Limits::decode_animation`] with video decoded by `video` (none: video is refused).
    pub fn decode_animation_with(&self, bytes: &[u8], video: Option<&dyn VideoDecoder>) -> Result<DecodedGif, Error> {
        wakey_motion::decode_animation_with(bytes, &self.decode_limits(), video).map_err(|e| self.motion_error(e, None))
    }

    /// Checks a GIF decoded elsewhere (e.g. a cached one) against these limits.
    pub fn check_gif(&self, gif: &DecodedGif) -> Result<(), LimitExceeded> {
        let (w, h, n) = (u64::from(gif.width), u64::from(gif.height), gif.frames.len() as u64);
        check(Limit::Width, w, self.max_width.map(u64::from))?;
        check(Limit::Height, h, self.max_height.map(u64::from))?;
        check(Limit::Frames, n, self.max_frames.map(|m| m as u64))?;
        check(Limit::Pixels, w * h * n, self.max_pixels)
    }

    /// Checks the text's length, before any shaping.
    pub fn check_text(&self, text: &str) -> Result<(), LimitExceeded> {
        // Counting stops one past the limit: a huge text costs no more than a short one.
        let max = self.max_text_chars.map(|m| m as u64);
        let counted = match max {
            Some(m) => text.chars().take(m.saturating_add(1).min(usize::MAX as u64) as usize).count(),
            None => return Ok(()),
        } as u64;
        if max.is_some_and(|m| counted > m) {
            return Err(LimitExceeded {
                limit: Limit::TextChars,
                value: text.chars().count() as u64,
                max: max.unwrap_or(0),
                during: None,
            });
        }
        Ok(())
    }

    /// Turns the decoder's and tracker's own limit and stop errors into [`LimitExceeded`].
    pub(crate) fn motion_error(&self, e: MotionError, elapsed: Option<Duration>) -> Error {
        match e {
            MotionError::LimitExceeded { limit, value, max } => {
                let (limit, during) = match limit {
                    "width" => (Limit::Width, None),
                    "height" => (Limit::Height, None),
                    "frame count" => (Limit::Frames, None),
                    "frame size" => (Limit::Pixels, Some("one frame is larger than the largest allowed screen".into())),
                    "decoded pixels" => (Limit::Pixels, Some("counting every frame's stored pixels".into())),
                    _ => (Limit::Pixels, None),
                };
                LimitExceeded { limit, value, max, during }.into()
            }
            MotionError::Stopped { frame } => self.time_error(elapsed, format!("tracking frame {frame}")).into(),
            other => other.into(),
        }
    }

    fn time_error(&self, elapsed: Option<Duration>, during: String) -> LimitExceeded {
        LimitExceeded {
            limit: Limit::Time,
            value: elapsed.map_or(0, |d| d.as_millis() as u64),
            max: self.timeout.map_or(0, |d| d.as_millis() as u64),
            during: Some(during),
        }
    }
}

fn check(limit: Limit, value: u64, max: Option<u64>) -> Result<(), LimitExceeded> {
    match max {
        Some(m) if value > m => Err(LimitExceeded { limit, value, max: m, during: None }),
        _ => Ok(()),
    }
}

/// [`Limits`] plus the caller's clock: what a running job checks.
///
/// The clock returns the time since the job started. Without one (or without a
/// [`Limits::timeout`]) the job has no time limit.
#[derive(Clone, Copy)]
pub struct Budget<'a> {
    /// The bounds in force.
    pub limits: Limits,
    clock: Option<&'a dyn Fn() -> Duration>,
}

impl fmt::Debug for Budget<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Budget").field("limits", &self.limits).field("clock", &self.clock.is_some()).finish()
    }
}

impl<'a> Budget<'a> {
    /// Limits and, optionally, a clock: the time since the job started.
    pub fn new(limits: Limits, clock: Option<&'a dyn Fn() -> Duration>) -> Self {
        Budget { limits, clock }
    }

    /// No limits at all.
    pub fn unlimited() -> Budget<'static> {
        Budget { limits: Limits::none(), clock: None }
    }

    /// Time since the job started, if there is a clock.
    pub fn elapsed(&self) -> Option<Duration> {
        self.clock.map(|c| c())
    }

    /// Whether the job is past its time limit: the "stop?" the pure code asks.
    pub fn out_of_time(&self) -> bool {
        match (self.limits.timeout, self.clock) {
            (Some(t), Some(c)) => c() > t,
            _ => false,
        }
    }

    /// [`LimitExceeded`] for [`Limit::Time`] when the job is past its time limit.
    pub fn check_time(&self) -> Result<(), LimitExceeded> {
        self.check_time_during("between stages")
    }

    /// [`Budget::check_time`] naming what was about to start.
    pub fn check_time_during(&self, during: &str) -> Result<(), LimitExceeded> {
        if self.out_of_time() {
            Err(self.limits.time_error(self.elapsed(), during.to_string()))
        } else {
            Ok(())
        }
    }

    /// Explains an error of a stage that was given [`Budget::out_of_time`] as its stop
    /// check (e.g. [`wakey_motion::Tracker::track_until`]): a stop becomes a
    /// [`Limit::Time`] error, the decoder's bounds become [`LimitExceeded`].
    pub fn stage_error(&self, e: impl Into<Error>) -> Error {
        match e.into() {
            Error::Motion(m) => self.limits.motion_error(m, self.elapsed()),
            Error::Core(wakey_core::CoreError::Stopped(during)) => {
                self.limits.time_error(self.elapsed(), during.to_string()).into()
            }
            other => other,
        }
    }
}
