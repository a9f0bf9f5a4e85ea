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
//! - [`deform`](mod@deform): both steps over every frame, with the parameters;
//! - [`animation`]: frames of deformed control points with their timing;
//! - [`metrics`]: quality measures (temporal jerk, motion fidelity, shape distortion).
//!
//! Text in a bundled font (the `wakey-text` crate), moved by three key points that all step
//! 20 GIF pixels to the right on the second frame:
//!
//! ```
//! use wakey_core::{deform, DeformParams, KeypointTracks, Point};
//!
//! let fonts = [wakey_text::bundled::sans()];
//! let outline = wakey_text::layout("Hi", &fonts, &wakey_text::LayoutOptions::default()).unwrap();
//! let rest = vec![Point::new(10.0, 10.0), Point::new(50.0, 10.0), Point::new(30.0, 40.0)];
//! let moved: Vec<Point> = rest.iter().map(|p| Point::new(p.x + 20.0, p.y)).collect();
//! let tracks = KeypointTracks { width: 64, height: 64, frames: vec![rest, moved], ..Default::default() };
//! let d = deform(&outline, &tracks, &[100, 100], &DeformParams::default(), None, &mut |_, _| {}).unwrap();
//! let (first, second) = (&d.animation.frames[0], &d.animation.frames[1]);
//! let off_rest = first.iter().zip(&outline.points).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
//! assert!(off_rest < 1e-9, "frame 1 is the rest shape");
//! let dx: Vec<f64> = first.iter().zip(second).map(|(a, b)| b.x - a.x).collect();
//! // A pure translation: every control point moves right by the same amount.
//! assert!(dx.iter().all(|&x| x > 1.0 && (x - dx[0]).abs() < 1e-6), "{:?}", &dx[..4]);
//! ```

#![warn(missing_docs)]

pub mod align;
pub mod animation;
pub mod deform;
pub mod error;
pub mod geometry;
mod guard;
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
pub use deform::{
    deform, deform_cached, deform_until, DeformParams, Deformed, GuardParams, LineGuard, SolveParams, SolverCache,
};
pub use error::{CoreError, Stage};
pub use keypoints::KeypointTracks;
pub use outline::{Contour, FillRule, LineCap, LineJoin, Outline, Part, Stroke, Verb};
