use thiserror::Error;

/// Everything that can go wrong in the motion stage. Messages are meant for users.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum MotionError {
    /// The bytes are not a GIF at all (the message names the type when recognised).
    #[error("not a GIF file: {0}")]
    NotGif(String),
    /// The GIF is damaged or cut short.
    #[error("the GIF is corrupt or truncated: {0}")]
    Corrupt(String),
    /// The GIF decodes but holds no image.
    #[error("the GIF has no frames")]
    NoFrames,
    /// A [`crate::DecodeLimits`] bound was exceeded.
    #[error("the GIF exceeds the {limit} limit: {value} > {max}")]
    LimitExceeded { limit: &'static str, value: u64, max: u64 },
    /// Bad tracker parameters.
    #[error("invalid tracker parameters: {0}")]
    InvalidParams(String),
    /// A key point file that does not fit the GIF.
    #[error("the key points do not fit the GIF: {0}")]
    KeypointMismatch(String),
    /// A frame index past the end.
    #[error("frame {index} does not exist (the GIF has {count} frames)")]
    FrameOutOfRange { index: usize, count: usize },
    /// Nothing in the reference frame differs from the background.
    #[error("no character found on frame 1: the whole frame looks like background")]
    NoForeground,
    /// The caller's stop check said yes (see [`crate::Tracker::track_until`]).
    #[error("tracking was stopped before frame {frame}")]
    Stopped { frame: usize },
}
