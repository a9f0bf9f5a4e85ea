//! The errors of the facade: one [`enum@Error`] for every stage, and [`LimitExceeded`] for a
//! bound of [`crate::Limits`].

use std::fmt;

use thiserror::Error;

/// Anything that can go wrong in a job, with a message a user can act on.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// The deformation (alignment, optimisation, key points).
    #[error(transparent)]
    Core(#[from] wakey_core::CoreError),
    /// Fonts and shaping.
    #[error(transparent)]
    Text(#[from] wakey_text::TextError),
    /// GIF decoding and tracking.
    #[error(transparent)]
    Motion(#[from] wakey_motion::MotionError),
    /// Drawing and encoding.
    #[error(transparent)]
    Render(#[from] wakey_render::RenderError),
    /// A colour that is not CSS.
    #[error(transparent)]
    Color(#[from] crate::color::ColorError),
    /// A [`crate::Limits`] bound (size, frames, pixels, text length, time) was exceeded.
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
    /// A parameter was refused (the schema's check), naming it, the value and what it takes.
    #[error(transparent)]
    Param(#[from] crate::settings::ParamError),
    /// Input that is not usable: a damaged project, a mismatched key point file, ...
    #[error("{0}")]
    Invalid(String),
}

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

/// A job went past one of its [`Limits`](crate::Limits): which, by how much, and how to raise it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct LimitExceeded {
    /// Which bound.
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
                write!(f, "the text has {}, more than the limit of {}", l.amount(self.value), self.max)?;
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
