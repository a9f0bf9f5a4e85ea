use thiserror::Error;

/// Everything that can go wrong while rendering or encoding. Each variant says what was wrong.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum RenderError {
    /// An encoder got an empty frame list.
    #[error("nothing to encode: no frames")]
    NoFrames,
    /// A frame index past the end of the animation.
    #[error("frame {index} is out of range (the animation has {count} frames)")]
    FrameOutOfRange {
        /// The index asked for (from 0).
        index: usize,
        /// Frames the animation has.
        count: usize,
    },
    /// A frame's size differs from the first frame's.
    #[error("frame {index} is {got_w}x{got_h} but the first frame is {want_w}x{want_h}")]
    SizeMismatch {
        /// The frame (from 0).
        index: usize,
        /// Its width, in pixels.
        got_w: u32,
        /// Its height, in pixels.
        got_h: u32,
        /// The first frame's width, in pixels.
        want_w: u32,
        /// The first frame's height, in pixels.
        want_h: u32,
    },
    /// An RGBA buffer whose length is not `width × height × 4`.
    #[error("an image of {width}x{height} has {got} bytes, expected {want}")]
    BadBuffer {
        /// The image's width, in pixels.
        width: u32,
        /// The image's height, in pixels.
        height: u32,
        /// The buffer's length, in bytes.
        got: usize,
        /// `width × height × 4`.
        want: usize,
    },
    /// The frame and delay lists differ in length.
    #[error("{frames} frames but {delays} delays")]
    DelayCount {
        /// Frames given.
        frames: usize,
        /// Delays given.
        delays: usize,
    },
    /// A canvas side is 0 or above 16384 pixels.
    #[error("canvas size {width}x{height} is empty or too large")]
    BadCanvas {
        /// The requested width, in pixels.
        width: u32,
        /// The requested height, in pixels.
        height: u32,
    },
    /// The animation's outline or frames are inconsistent (point counts, non-finite points).
    #[error("the animation is invalid: {0}")]
    InvalidAnimation(String),
    /// The GIF encoder failed.
    #[error("GIF encoding failed: {0}")]
    Gif(String),
    /// The PNG or APNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// The WebP encoder failed.
    #[error("WebP encoding failed: {0}")]
    Webp(String),
    /// Preparing or encoding a video failed.
    #[error("video encoding failed: {0}")]
    Video(String),
    /// A [`crate::timing`] setting is out of range (trim, speed, fps, loops).
    #[error("invalid timing: {0}")]
    InvalidTiming(String),
    /// The driving GIF cannot be composed with the text (an empty image, no frames).
    #[error("cannot compose with the GIF: {0}")]
    Compose(String),
    /// An unknown [`crate::preset`] name, or an output a preset cannot measure.
    #[error("{0}")]
    InvalidPreset(String),
    /// No setting a preset tried made the file small enough.
    #[error(
        "the {preset} sticker cannot be made small enough: the smallest try was {smallest} bytes, \
         {over} bytes over the budget of {budget} (tried {tried}); use shorter text or a shorter animation"
    )]
    OverBudget {
        /// The preset's name.
        preset: &'static str,
        /// Size of the smallest output tried, in bytes.
        smallest: u64,
        /// The preset's size limit, in bytes.
        budget: u64,
        /// `smallest - budget`, in bytes.
        over: u64,
        /// The settings tried, for the message.
        tried: String,
    },
    /// Writing a zip archive (PNG frames, sprites, dotLottie) or a .tgs gzip failed.
    #[error("writing the zip failed: {0}")]
    Zip(String),
}
