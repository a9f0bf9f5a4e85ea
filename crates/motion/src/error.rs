use thiserror::Error;

use crate::Format;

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
    /// A [`crate::DecodeLimits`] bound was exceeded (`limit` names it: `width`, `height`,
    /// `frame count`, `frame size`, `total pixels` or `decoded pixels`).
    #[error("the animation exceeds the {limit} limit: {value} > {max}")]
    LimitExceeded {
        /// Which bound.
        limit: &'static str,
        /// What the input has.
        value: u64,
        /// The bound's value.
        max: u64,
    },
    /// [`crate::decode_animation`] was given none of the formats it reads.
    #[error("not an animation Wakey reads (GIF, APNG, WebP, MP4, MOV, WebM): {0}")]
    UnknownFormat(String),
    /// A PNG, WebP or video input is damaged or cut short.
    #[error("the {format} is corrupt or truncated: {detail}")]
    CorruptInput {
        /// The input's container.
        format: Format,
        /// What is wrong, for the message.
        detail: String,
    },
    /// A PNG, WebP or video input decodes but holds no image.
    #[error("the {0} has no frames")]
    NoFramesIn(Format),
    /// A video was given to [`crate::decode_animation`], which decodes only images.
    #[error("{0} video needs a video decoder (ffmpeg); this build or call has none")]
    NeedsVideoDecoder(Format),
    /// The video decoder could not run or failed (the message says why and what to do).
    #[error("{0}")]
    VideoDecoder(String),
    /// Bad tracker parameters.
    #[error("invalid tracker parameters: {0}")]
    InvalidParams(String),
    /// A key point file that does not fit the GIF.
    #[error("the key points do not fit the GIF: {0}")]
    KeypointMismatch(String),
    /// A frame index past the end.
    #[error("frame {index} does not exist (the GIF has {count} frames)")]
    FrameOutOfRange {
        /// The index asked for (from 0).
        index: usize,
        /// Frames the GIF has.
        count: usize,
    },
    /// Nothing in the reference frame differs from the background.
    #[error("no character found on frame 1: the whole frame looks like background")]
    NoForeground,
    /// The caller's stop check said yes (see [`crate::Tracker::track_until`]).
    #[error("tracking was stopped before frame {frame}")]
    Stopped {
        /// The frame tracking would have done next, counted from 1.
        frame: usize,
    },
}
