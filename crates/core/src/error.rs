//! The errors of the core crate: one [`CoreError`] for every check and solve.
//!
//! Every variant is typed: a caller can read what was wrong (a parameter's range, the counts
//! that do not match, the index of the offending point, contour or frame) from its fields;
//! the input checks group theirs in [`KeypointError`], [`OutlineError`], [`ParameterError`]
//! and [`SolveError`], and a stopped deformation names its [`Stage`]. Indices are 0-based in
//! the fields of the input checks and 1-based for frames and key points in the messages (and
//! in [`Stage`], whose numbers are the ones its message shows). The messages ([`std::fmt::Display`]) are the
//! same as when the variants held strings, so callers that show or match them see no
//! change.

use thiserror::Error;

/// Errors from the core algorithms. Every one names what was wrong with the input.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CoreError {
    /// Key point tracks that cannot drive the text (empty, ragged, not finite).
    #[error("key point tracks are invalid: {0}")]
    InvalidKeypoints(KeypointError),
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
    InvalidOutline(OutlineError),
    /// A parameter of the solver that does not fit its input.
    #[error("parameter out of range: {0}")]
    InvalidParameter(ParameterError),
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
    Solve(SolveError),
    /// The solve's result is not finite.
    #[error("the linear solve failed: the solution is not finite ({cause})")]
    NotFinite {
        /// What makes it so, in words.
        cause: &'static str,
    },
    /// The caller's stop check said yes (see [`crate::deform::deform_until`]) at this stage.
    #[error("stopped during {0}")]
    Stopped(Stage),
}

/// Where a deformation was when its caller's stop check said yes ([`CoreError::Stopped`]).
/// Frame, block and round numbers count from 1, as the message shows them.
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stage {
    /// Aligning a frame's control points to its key points.
    #[error("aligning frame {frame}")]
    Aligning {
        /// The frame.
        frame: usize,
    },
    /// Setting up the joint solve of all frames.
    #[error("the joint solve")]
    JointSolve,
    /// Solving one block (a glyph over all frames) of the joint solve; `again` when the
    /// geometry guard solves it again.
    #[error("{} block {block} of {of}", if *again { "the geometry guard on" } else { "solving" })]
    Block {
        /// The block.
        block: usize,
        /// Blocks in all.
        of: usize,
        /// Solved again for the geometry guard.
        again: bool,
    },
    /// Solving one frame (frames one by one); `again` when the geometry guard solves it again.
    #[error("{} frame {frame}", if *again { "the geometry guard on" } else { "solving" })]
    Frame {
        /// The frame.
        frame: usize,
        /// Solved again for the geometry guard.
        again: bool,
    },
    /// A round of the geometry guard's stiffening.
    #[error("geometry guard round {round}")]
    GuardRound {
        /// The round.
        round: usize,
    },
    /// A guard that corrects each frame (scale, lean, spacing, line), on one frame.
    #[error("{guard} on frame {frame}")]
    Fix {
        /// The guard's name.
        guard: &'static str,
        /// The frame.
        frame: usize,
    },
}

/// What is wrong with key point tracks ([`CoreError::InvalidKeypoints`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum KeypointError {
    /// No frames at all.
    #[error("there are no frames")]
    NoFrames,
    /// Frame 1 has no key points.
    #[error("frame 1 has no key points")]
    NoKeypoints,
    /// A frame with another number of key points than frame 1.
    #[error("frame {} has {got} key points, frame 1 has {expected}", .frame + 1)]
    Ragged {
        /// The frame (0-based).
        frame: usize,
        /// Its key points.
        got: usize,
        /// Frame 1's.
        expected: usize,
    },
    /// A coordinate that is not a finite number.
    #[error("key point {} on frame {} is not a finite number", .point + 1, .frame + 1)]
    NotFinite {
        /// The key point (0-based).
        point: usize,
        /// The frame (0-based).
        frame: usize,
    },
    /// Confidences that are not one per key point and frame.
    #[error("confidence does not have one value per key point and frame")]
    ConfidenceShape,
    /// A confidence outside [0, 1].
    #[error("a confidence is outside [0, 1]")]
    ConfidenceRange,
    /// The key point JSON does not parse.
    #[error("not valid key point JSON: {message}")]
    Json {
        /// The parser's message.
        message: String,
        /// Line of the error (1-based, as the parser counts).
        line: usize,
        /// Column of the error (1-based).
        column: usize,
    },
    /// The file's `frames` field disagrees with its key points.
    #[error("\"frames\" says {declared} but there are {found} frames of key points")]
    FramesField {
        /// What `frames` says.
        declared: usize,
        /// Frames of key points in the file.
        found: usize,
    },
    /// Text key points (a detector's) that do not match the GIF's in number.
    #[error("{given} text key points given for {expected} GIF key points")]
    TextAnchors {
        /// Text key points given.
        given: usize,
        /// GIF key points per frame.
        expected: usize,
    },
    /// An alignment with no key points.
    #[error("no key points to align to")]
    NoAnchors,
}

/// What is wrong with an outline or the control points of a frame
/// ([`CoreError::InvalidOutline`]). Contour and part indices are 0-based, in the messages too.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum OutlineError {
    /// A contour whose verbs need another number of points than it has.
    #[error("contour {contour} has {points} points but its verbs need {needed}")]
    VerbArity {
        /// The contour.
        contour: usize,
        /// Its points.
        points: usize,
        /// What its verbs consume.
        needed: usize,
    },
    /// A contour whose points run past the outline's.
    #[error("contour {contour} runs past the point list")]
    PastPoints {
        /// The contour.
        contour: usize,
    },
    /// A contour naming a part that is not there.
    #[error("contour {contour} names part {part} of {parts}")]
    MissingPart {
        /// The contour.
        contour: usize,
        /// The part it names.
        part: usize,
        /// Parts of the outline.
        parts: usize,
    },
    /// A contour that does not start with a move.
    #[error("contour {contour} does not start with a move")]
    NoMove {
        /// The contour.
        contour: usize,
    },
    /// A stroke with a negative or non-finite width, or a miter limit below 1.
    #[error("part {part} has a stroke width {width} or miter limit {miter_limit}")]
    Stroke {
        /// The part.
        part: usize,
        /// Its stroke width.
        width: f64,
        /// Its miter limit.
        miter_limit: f64,
    },
    /// A control point of the outline that is not finite.
    #[error("a control point is not finite")]
    NotFinite,
    /// A rest control point (the solver's) that is not finite.
    #[error("a rest control point is not finite")]
    RestNotFinite,
    /// More control points than the solver indexes.
    #[error("{count} control points are too many")]
    TooManyPoints {
        /// The control points.
        count: usize,
    },
    /// Rest coordinates so large that their Laplacian is not finite.
    #[error("rest coordinates are too large")]
    RestTooLarge,
    /// A frame with another number of control points than the rest shape.
    #[error("{got} control points on a frame, {expected} on the rest shape")]
    FramePoints {
        /// Points on the frame.
        got: usize,
        /// Points of the rest shape.
        expected: usize,
    },
    /// A control point on a frame that is not finite.
    #[error("a control point on the frame is not finite")]
    FrameNotFinite,
    /// A rest shape with another number of points than the aligner was built on.
    #[error("rest shape does not match the aligner")]
    AlignerMismatch,
}

/// A solver parameter that does not fit its input ([`CoreError::InvalidParameter`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ParameterError {
    /// An amplitude that is not a finite number.
    #[error("amplitude must be a finite number")]
    AmplitudeNotFinite,
    /// K = 0.
    #[error("K must be at least 1")]
    NoNeighbors,
    /// Another number of neighbourhoods than points.
    #[error("{got} neighbourhoods for {points} points")]
    Neighbourhoods {
        /// Neighbourhoods given.
        got: usize,
        /// Points.
        points: usize,
    },
    /// A neighbourhood naming its own point or one that is not there.
    #[error("neighbourhood {point} names itself or a missing point")]
    NeighbourMissing {
        /// The neighbourhood's point (0-based).
        point: usize,
    },
    /// A neighbourhood naming a point twice.
    #[error("neighbourhood {point} names a point twice")]
    NeighbourTwice {
        /// The neighbourhood's point (0-based).
        point: usize,
    },
    /// More neighbourhood entries than the solver indexes.
    #[error("the neighbourhoods are too large")]
    NeighbourhoodsTooLarge,
    /// Another number of stiffness values than points.
    #[error("{got} stiffness values for {points} points")]
    StiffnessCount {
        /// Values given.
        got: usize,
        /// Points.
        points: usize,
    },
    /// Another number of stiffness values than frames × points.
    #[error("{got} stiffness values for {frames} frames of {points} points")]
    FrameStiffnessCount {
        /// Values given.
        got: usize,
        /// Frames.
        frames: usize,
        /// Points per frame.
        points: usize,
    },
    /// A stiffness that is not finite and positive.
    #[error("stiffness must be finite and > 0")]
    Stiffness,
    /// A temporal system with more entries than the solver indexes.
    #[error("the temporal system is too large")]
    TemporalTooLarge,
}

/// How the sparse linear solve failed ([`CoreError::Solve`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SolveError {
    /// The symbolic factorisation (ordering and analysis) failed; the linear algebra
    /// library's message.
    #[error("symbolic factorisation failed: {0}")]
    Symbolic(String),
    /// The factor's pattern misses an entry of the matrix (a bug, reported rather than
    /// a panic).
    #[error("the factor's pattern misses an entry")]
    PatternMissesEntry,
    /// A factorisation with more entries than the solver indexes.
    #[error("the factorisation is too large")]
    TooLarge,
    /// No memory for the factorisation's scratch space.
    #[error("out of memory for the factorisation")]
    OutOfMemory,
    /// The numeric factorisation failed; the linear algebra library's message.
    #[error("Cholesky factorisation failed: {0}")]
    Numeric(String),
    /// A pivot of the factorisation that is not positive: the matrix is not positive
    /// definite.
    #[error("Cholesky factorisation failed: the matrix is not positive definite (pivot {pivot} at {column})")]
    NotPositiveDefinite {
        /// The pivot.
        pivot: f64,
        /// Its column (0-based).
        column: usize,
    },
    /// The temporal system of one frame's factor failed.
    #[error("temporal system, frame {}: {cause}", .frame + 1)]
    TemporalFrame {
        /// The frame (0-based).
        frame: usize,
        /// What failed (part of the message, not an error source, so that a report of
        /// the chain says it once).
        cause: Box<CoreError>,
    },
    /// The joint temporal system failed.
    #[error("temporal system: {0}")]
    Temporal(Box<CoreError>),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_stages_read_as_the_old_words() {
        use super::Stage;
        let said = |s: Stage| CoreError::Stopped(s).to_string();
        assert_eq!(said(Stage::Aligning { frame: 3 }), "stopped during aligning frame 3");
        assert_eq!(said(Stage::JointSolve), "stopped during the joint solve");
        assert_eq!(said(Stage::Block { block: 2, of: 5, again: false }), "stopped during solving block 2 of 5");
        assert_eq!(
            said(Stage::Block { block: 2, of: 5, again: true }),
            "stopped during the geometry guard on block 2 of 5"
        );
        assert_eq!(said(Stage::Frame { frame: 7, again: false }), "stopped during solving frame 7");
        assert_eq!(said(Stage::GuardRound { round: 1 }), "stopped during geometry guard round 1");
        assert_eq!(said(Stage::Fix { guard: "lean guard", frame: 4 }), "stopped during lean guard on frame 4");
    }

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
        // The typed checks, with the messages of their string variants before.
        let cases: [(CoreError, &str); 7] = [
            (
                CoreError::InvalidKeypoints(KeypointError::Ragged { frame: 2, got: 4, expected: 5 }),
                "key point tracks are invalid: frame 3 has 4 key points, frame 1 has 5",
            ),
            (
                CoreError::InvalidKeypoints(KeypointError::NotFinite { point: 0, frame: 1 }),
                "key point tracks are invalid: key point 1 on frame 2 is not a finite number",
            ),
            (
                CoreError::InvalidOutline(OutlineError::VerbArity { contour: 2, points: 3, needed: 4 }),
                "outline is invalid: contour 2 has 3 points but its verbs need 4",
            ),
            (
                CoreError::InvalidParameter(ParameterError::StiffnessCount { got: 3, points: 4 }),
                "parameter out of range: 3 stiffness values for 4 points",
            ),
            (
                CoreError::Solve(SolveError::NotPositiveDefinite { pivot: -1.5, column: 7 }),
                "the linear solve failed: Cholesky factorisation failed: the matrix is not positive definite (pivot -1.5 at 7)",
            ),
            (
                CoreError::Solve(SolveError::TemporalFrame {
                    frame: 0,
                    cause: Box::new(CoreError::Solve(SolveError::TooLarge)),
                }),
                "the linear solve failed: temporal system, frame 1: the linear solve failed: the factorisation is too large",
            ),
            (
                CoreError::InvalidKeypoints(KeypointError::FramesField { declared: 3, found: 2 }),
                "key point tracks are invalid: \"frames\" says 3 but there are 2 frames of key points",
            ),
        ];
        for (e, want) in cases {
            assert_eq!(e.to_string(), want);
        }
    }

    #[test]
    fn checks_return_typed_errors_a_caller_can_read() {
        let tracks = crate::KeypointTracks {
            width: 64,
            height: 64,
            frames: vec![vec![kurbo::Point::ZERO; 3], vec![kurbo::Point::ZERO; 2]],
            ..Default::default()
        };
        assert_eq!(
            tracks.validate(),
            Err(CoreError::InvalidKeypoints(KeypointError::Ragged { frame: 1, got: 2, expected: 3 }))
        );
        let e = crate::KeypointTracks::from_json("{", None).unwrap_err();
        assert!(matches!(e, CoreError::InvalidKeypoints(KeypointError::Json { line: 1, .. })), "{e:?}");
        assert!(e.to_string().starts_with("key point tracks are invalid: not valid key point JSON: "), "{e}");
    }
}
