//! Motion: decode the driving GIF, find the character, and track key points on it.
//!
//! The pipeline is [`decode_gif`] → [`foreground_mask`] → a [`KeypointSource`]
//! (the built-in model-free [`Tracker`], or [`FileKeypoints`] read elsewhere).
//! Everything here is pure computation on byte slices: no file I/O, so the crate
//! builds for wasm32.

mod decode;
mod error;
pub mod eval;
mod mask;
mod track;

pub use decode::{decode_gif, DecodeLimits, DecodedGif, Frame};
pub use error::MotionError;
pub use mask::{estimate_background, foreground_mask, foreground_mask_rgba, Mask};
pub use track::{initial_keypoints, FileKeypoints, KeypointSource, TrackReport, Tracker, TrackerParams, DEFAULT_RIM};
pub use wakey_core::KeypointTracks;
