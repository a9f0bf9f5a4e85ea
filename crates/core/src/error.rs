//! The errors of the core crate: one [`CoreError`] for every check and solve.
//!
//! Checks that have structure (a parameter's range, a count that does not match, a solve
//! that did not stay finite) are typed variants whose fields a caller can read; the rest
//! name what was wrong in words. The messages ([`std::fmt::Display`]) are the same as
//! when every variant was a string, so callers that show or match them see no change.

use thiserror::Error;

/// Errors from the core algorithms. Every one names what was wrong with the input.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CoreError {
    /// Key point tracks that cannot drive the text (empty, ragged, not finite).
    #[error("key point tracks are invalid: {0}")]
    InvalidKeypoints(String),
    /// The key points and the GIF have different numbers of frames.
    #[error("key point tracks are invalid: the key points have {keypoints} frames but the GIF has {gif}")]
    FrameCount {
        /// Frames of key points.
        keypoints: usize,
        /// Frames of the GIF (frame delays given).
        gif: usize,
    },
    /// A frame with another number of key points than the anchors.
    #[error("key point tracks are invalid: {got} key points on a frame, {expected} expected")]
    KeypointCount {
        /// Key points on the frame.
        got: usize,
        /// Key points the alignment was built on.
        expected: usize,
    },
    /// An outline whose topology or points are inconsistent.
    #[error("outline is invalid: {0}")]
    InvalidOutline(String),
    /// A deformation parameter outside its range, in words.
    #[error("parameter out of range: {0}")]
    InvalidParameter(String),
    /// A numeric parameter outside its range.
    #[error("parameter out of range: {name} must be {range}, got {value}")]
    OutOfRange {
        /// The parameter, as the user sets it (`alpha`, `max_glyph_scale`).
        name: &'static str,
        /// The values it may take, in words.
        range: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// The sparse linear solve failed (a singular or non-finite system).
    #[error("the linear solve failed: {0}")]
    Solve(String),
    /// The solve's result is not finite.
    #[error("the linear solve failed: the solution is not finite ({cause})")]
    NotFinite {
        /// What makes it so, in words.
        cause: &'static str,
    },
    /// A project file that does not read back.
    #[error("project file is invalid: {0}")]
    InvalidProject(String),
    /// The caller's stop check said yes (see [`crate::deform::deform_until`]); names the step.
    #[error("stopped during {0}")]
    Stopped(String),
}

#[cfg(test)]
mod tests {
    use super::CoreError;

    #[test]
    fn typed_errors_read_as_the_old_strings() {
        let e = CoreError::OutOfRange { name: "neighbors (K)", range: "from 1 to 32", value: 40.0 };
        assert_eq!(e.to_string(), "parameter out of range: neighbors (K) must be from 1 to 32, got 40");
        let e = CoreError::FrameCount { keypoints: 3, gif: 4 };
        assert_eq!(e.to_string(), "key point tracks are invalid: the key points have 3 frames but the GIF has 4");
        let e = CoreError::NotFinite { cause: "coordinates or α too large" };
        assert_eq!(e.to_string(), "the linear solve failed: the solution is not finite (coordinates or α too large)");
        let e = crate::DeformParams::DEFAULT.with_solve(|s| s.alpha = -1.0).validate().unwrap_err();
        assert_eq!(e, CoreError::OutOfRange { name: "alpha", range: "a number ≥ 0", value: -1.0 });
        assert_eq!(e.to_string(), "parameter out of range: alpha must be a number ≥ 0, got -1");
    }
}
