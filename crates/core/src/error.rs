//! The errors of the core crate: one [`CoreError`] for every check and solve.

use thiserror::Error;

/// Errors from the core algorithms. Every one names what was wrong with the input.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CoreError {
    /// Key point tracks that cannot drive the text (empty, ragged, not finite).
    #[error("key point tracks are invalid: {0}")]
    InvalidKeypoints(String),
    /// An outline whose topology or points are inconsistent.
    #[error("outline is invalid: {0}")]
    InvalidOutline(String),
    /// A deformation parameter outside its range.
    #[error("parameter out of range: {0}")]
    InvalidParameter(String),
    /// The sparse linear solve failed (a singular or non-finite system).
    #[error("the linear solve failed: {0}")]
    Solve(String),
    /// A project file that does not read back.
    #[error("project file is invalid: {0}")]
    InvalidProject(String),
    /// The caller's stop check said yes (see [`crate::deform::deform_until`]); names the step.
    #[error("stopped during {0}")]
    Stopped(String),
}
