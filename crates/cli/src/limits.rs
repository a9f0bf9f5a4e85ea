//! The resource-limit flags shared by every command that generates, and the exit codes.

use std::time::{Duration, Instant};

use clap::Args;
use wakey::{LimitExceeded, Limits};

/// What `--help` says about exit codes (also in docs/limits.md), as a literal for `concat!`.
macro_rules! exit_codes {
    () => {
        "\
Exit codes:
  0  done
  1  an I/O or internal error (a file cannot be read or written, ffmpeg is missing, ...)
  2  a usage error (unknown flag, missing argument, a flag value out of range or of the wrong
     type); the message names the flag
  3  invalid input (a corrupt, truncated or wrong-type driving animation or font, a character no font has, bad key point
     or project JSON, a project from a newer Wakey, a --preset sticker that cannot fit its
     platform's byte budget, ...)
  4  a limit was exceeded: --max-width, --max-height, --max-frames, --max-pixels, --max-text,
     --timeout (on animate, keypoints, render, wordcloud and serve), or an input file over 64 MB
     (a project file over 1 GB);
     the message names the limit, the value, the maximum and the flag that raises it"
    };
}

/// Limits on one job; 0 turns a limit off.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Limits (0 = no limit)")]
pub struct LimitArgs {
    /// Widest GIF accepted, in pixels.
    #[arg(long, value_name = "PX", default_value_t = default().max_width.map_or(0, u64::from))]
    pub max_width: u64,
    /// Highest GIF accepted, in pixels.
    #[arg(long, value_name = "PX", default_value_t = default().max_height.map_or(0, u64::from))]
    pub max_height: u64,
    /// Most GIF frames accepted.
    #[arg(long, value_name = "N", default_value_t = default().max_frames.map_or(0, |n| n as u64))]
    pub max_frames: u64,
    /// Most GIF pixels over all frames (width × height × frames; also what the decoder inflates).
    #[arg(long, value_name = "N", default_value_t = default().max_pixels.unwrap_or(0))]
    pub max_pixels: u64,
    /// Most characters of text.
    #[arg(long, value_name = "CHARS", default_value_t = default().max_text_chars.map_or(0, |n| n as u64))]
    pub max_text: u64,
    /// Longest a job may run, in seconds (decimals allowed).
    #[arg(long, value_name = "SECS", allow_negative_numbers = true, default_value_t = default().timeout.map_or(0.0, |d| d.as_secs_f64()))]
    pub timeout: f64,
}

fn default() -> Limits {
    Limits::default()
}

impl LimitArgs {
    /// The library's limits; a flag of 0 turns its limit off.
    pub fn limits(&self) -> anyhow::Result<Limits> {
        let on = |v: u64| (v > 0).then_some(v);
        if !(self.timeout.is_finite() && self.timeout >= 0.0 && self.timeout <= 1e9) {
            return Err(Usage(format!("--timeout must be a number of seconds, 0 or more, not {}", self.timeout)).into());
        }
        Ok(Limits {
            max_width: on(self.max_width).map(|v| v.min(u64::from(u32::MAX)) as u32),
            max_height: on(self.max_height).map(|v| v.min(u64::from(u32::MAX)) as u32),
            max_frames: on(self.max_frames).map(|v| v.min(usize::MAX as u64) as usize),
            max_pixels: on(self.max_pixels),
            max_text_chars: on(self.max_text).map(|v| v.min(usize::MAX as u64) as usize),
            timeout: (self.timeout > 0.0).then(|| Duration::from_secs_f64(self.timeout)),
        })
    }
}

/// The clock of a CLI job: time since it was made.
pub fn start_clock() -> impl Fn() -> Duration {
    let start = Instant::now();
    move || start.elapsed()
}

/// A command-line mistake the parser could not catch (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

/// Input the CLI itself found invalid (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Invalid(pub String);

/// An input file over the CLI's size limit (exit code 4).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct TooLarge(pub String);

pub const EXIT_FAILURE: u8 = 1;
pub const EXIT_USAGE: u8 = 2;
pub const EXIT_INVALID: u8 = 3;
pub const EXIT_LIMIT: u8 = 4;

/// The exit code for an error: the most specific cause anywhere in its chain wins.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    let chain = || e.chain();
    if chain().any(is_limit) {
        return EXIT_LIMIT;
    }
    if chain().any(|c| {
        c.is::<Usage>()
            || c.is::<clap::Error>()
            || c.is::<wakey::ParamError>()
            || matches!(c.downcast_ref::<wakey::Error>(), Some(wakey::Error::Param(_)))
    }) {
        return EXIT_USAGE;
    }
    if chain().any(is_missing_tool) {
        return EXIT_FAILURE;
    }
    if chain().any(is_invalid) {
        return EXIT_INVALID;
    }
    EXIT_FAILURE
}

fn is_limit(c: &(dyn std::error::Error + 'static)) -> bool {
    c.is::<LimitExceeded>()
        || c.is::<TooLarge>()
        || matches!(c.downcast_ref::<wakey::Error>(), Some(wakey::Error::Limit(_)))
        || matches!(
            c.downcast_ref::<wakey::motion::MotionError>(),
            Some(wakey::motion::MotionError::LimitExceeded { .. })
        )
        || matches!(c.downcast_ref::<wakey::text::TextError>(), Some(wakey::text::TextError::TooLong { .. }))
}

/// A video decoder that could not run (ffmpeg missing): not the input's fault (exit 1).
fn is_missing_tool(c: &(dyn std::error::Error + 'static)) -> bool {
    use wakey::motion::MotionError::VideoDecoder;
    matches!(c.downcast_ref::<wakey::motion::MotionError>(), Some(VideoDecoder(_)))
        || matches!(c.downcast_ref::<wakey::Error>(), Some(wakey::Error::Motion(VideoDecoder(_))))
}

fn is_invalid(c: &(dyn std::error::Error + 'static)) -> bool {
    if is_missing_tool(c) {
        return false;
    }
    c.is::<Invalid>()
        || c.is::<wakey::motion::MotionError>()
        || c.is::<wakey::text::TextError>()
        || c.is::<wakey::core::CoreError>()
        || c.is::<wakey::color::ColorError>()
        || c.is::<std::string::FromUtf8Error>()
        || c.is::<serde_json::Error>()
        || matches!(c.downcast_ref::<wakey::render::RenderError>(), Some(wakey::render::RenderError::OverBudget { .. }))
        || matches!(
            c.downcast_ref::<wakey::Error>(),
            Some(wakey::Error::Render(wakey::render::RenderError::OverBudget { .. }))
        )
        || matches!(
            c.downcast_ref::<wakey::Error>(),
            Some(
                wakey::Error::Invalid(_)
                    | wakey::Error::Text(_)
                    | wakey::Error::Motion(_)
                    | wakey::Error::Core(_)
                    | wakey::Error::Color(_)
            )
        )
}
