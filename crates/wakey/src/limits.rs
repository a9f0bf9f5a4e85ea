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
use std::time::Duration;

use wakey_motion::{DecodeLimits, DecodedGif, MotionError};

/// Which bound a [`LimitExceeded`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Limit {
    /// GIF width in pixels.
    Width,
    /// GIF height in pixels.
    Height,
    /// Number of GIF frames.
    Frames,
    /// Pixels over all frames (width × height × frames, and the pixels the decoder
    /// inflates, which an LZW bomb makes far larger than the file).
    Pixels,
    /// Characters (Unicode scalar values) of text.
    TextChars,
    /// Wall-clock time of one job, in milliseconds.
    Time,
}

impl Limit {
    /// The CLI flag (also on `wakey serve`) that sets this limit.
    pub fn flag(self) -> &'static str {
        match self {
            Limit::Width => "--max-width",
            Limit::Height => "--max-height",
            Limit::Frames => "--max-frames",
            Limit::Pixels => "--max-pixels",
            Limit::TextChars => "--max-text",
            Limit::Time => "--timeout",
        }
    }

    /// A short name for messages and JSON errors: `width`, `frames`, `time`, ...
    pub fn name(self) -> &'static str {
        match self {
            Limit::Width => "width",
            Limit::Height => "height",
            Limit::Frames => "frames",
            Limit::Pixels => "pixels",
            Limit::TextChars => "text length",
            Limit::Time => "time",
        }
    }

    fn amount(self, v: u64) -> String {
        match self {
            Limit::Width | Limit::Height => format!("{v} px"),
            Limit::Frames => format!("{v} frames"),
            Limit::Pixels => format!("{v} pixels"),
            Limit::TextChars => format!("{v} characters"),
            Limit::Time => {
                // Milliseconds as seconds, without trailing zeros: 0.05 s, 2 s, 1.25 s.
                let t = format!("{:.3}", v as f64 / 1000.0);
                format!("{} s", t.trim_end_matches('0').trim_end_matches('.'))
            }
        }
    }
}

/// A job went past one of its [`Limits`]: which, by how much, and how to raise it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct LimitExceeded {
    pub limit: Limit,
    /// What the input needed (for [`Limit::Time`], the milliseconds spent so far).
    pub value: u64,
    /// The limit in force (for [`Limit::Time`], in milliseconds).
    pub max: u64,
    /// What was being done, e.g. "frame 12 of the GIF" or "tracking frame 40".
    pub during: Option<String>,
}

impl fmt::Display for LimitExceeded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = self.limit;
        match l {
            Limit::Time => write!(f, "the job ran past the time limit of {}", l.amount(self.max))?,
            Limit::Pixels => {
                write!(
                    f,
                    "the GIF decodes to more than the pixel limit of {} (at least {}",
                    l.amount(self.max),
                    self.value
                )?;
                match &self.during {
                    Some(d) => write!(f, ", {d}); raise it with {} (0 = no limit)", l.flag())?,
                    None => write!(f, "); raise it with {} (0 = no limit)", l.flag())?,
                }
                return Ok(());
            }
            Limit::TextChars => {
                write!(f, "the text has {}, more than the limit of {}", l.amount(self.value), self.max)?
            }
            Limit::Frames => write!(f, "the GIF has more than the limit of {}", l.amount(self.max))?,
            Limit::Width | Limit::Height => write!(
                f,
                "the GIF is {} {}, more than the limit of {}",
                l.amount(self.value),
                if l == Limit::Width { "wide" } else { "high" },
                l.amount(self.max)
            )?,
        }
        if let Some(d) = &self.during {
            write!(f, " ({d})")?;
        }
        write!(f, "; raise it with {} (0 = no limit)", l.flag())
    }
}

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
    /// (inside [`crate::Error::Limit`]), other problems [`crate::Error::Motion`].
    pub fn decode_gif(&self, bytes: &[u8]) -> Result<DecodedGif, crate::Error> {
        wakey_motion::decode_gif(bytes, &self.decode_limits()).map_err(|e| self.motion_error(e, None))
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
    pub(crate) fn motion_error(&self, e: MotionError, elapsed: Option<Duration>) -> crate::Error {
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
    pub limits: Limits,
    clock: Option<&'a dyn Fn() -> Duration>,
}

impl fmt::Debug for Budget<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Budget").field("limits", &self.limits).field("clock", &self.clock.is_some()).finish()
    }
}

impl<'a> Budget<'a> {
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
    pub fn stage_error(&self, e: impl Into<crate::Error>) -> crate::Error {
        match e.into() {
            crate::Error::Motion(m) => self.limits.motion_error(m, self.elapsed()),
            crate::Error::Core(wakey_core::CoreError::Stopped(during)) => {
                self.limits.time_error(self.elapsed(), during).into()
            }
            other => other,
        }
    }
}
