//! Wakey's core: the geometry of text outlines, the motion model and the deformation.
//!
//! Everything here is pure computation with no I/O, so it runs alike in the CLI, the
//! server and WebAssembly. The pipeline stages live in their own modules:
//!
//! - [`outline`]: control points plus the path commands that join them;
//! - [`keypoints`]: motion key point tracks from a driving GIF;
//! - [`align`]: inverse-distance-weighted transfer of key point motion to control points;
//! - [`neighbors`]: neighbourhoods on the rest shape (K nearest, or along contours within glyphs);
//! - [`laplacian`]: the per-frame Laplacian-coordinate position optimisation;
//! - [`deform`]: both steps over every frame, with the parameters;
//! - [`animation`]: frames of deformed control points with their timing;
//! - [`metrics`]: quality measures (temporal jerk, motion fidelity, shape distortion).

pub mod align;
pub mod animation;
pub mod deform;
pub mod error;
pub mod geometry;
pub mod keypoints;
pub mod laplacian;
pub mod metrics;
pub mod neighbors;
pub mod outline;
#[cfg(test)]
mod test_rng;

pub use kurbo::{Point, Rect, Vec2};

pub use align::MotionMode;
pub use animation::Animation;
pub use deform::{deform, deform_until, DeformParams, Deformed};
pub use error::CoreError;
pub use keypoints::KeypointTracks;
pub use outline::{Contour, FillRule, LineCap, LineJoin, Outline, Part, Stroke, Verb};
