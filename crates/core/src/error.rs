use thiserror::Error;

/// Errors from the core algorithms. Every one names what was wrong with the input.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CoreError {
    #[error("key point tracks are invalid: {0}")]
    InvalidKeypoints(String),
    #[error("outline is invalid: {0}")]
    InvalidOutline(String),
    #[error("parameter out of range: {0}")]
    InvalidParameter(String),
    #[error("the linear solve failed: {0}")]
    Solve(String),
    #[error("project file is invalid: {0}")]
    InvalidProject(String),
    /// The caller's stop check said yes (see [`crate::deform::deform_until`]); names the step.
    #[error("stopped during {0}")]
    Stopped(String),
}
