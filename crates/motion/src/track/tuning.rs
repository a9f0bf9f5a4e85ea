//! The tracker's tuning, in one place. Every number was set on the synthetic families of
//! `wakey-synth` and the driving GIFs (docs/motion.md); the reference test
//! (`tests/reference.rs`) catches any change to what they produce.

// ---- Features and cost ----

/// Pyramid levels: full, ½, ¼ resolution.
pub(super) const LEVELS: usize = 3;
/// Truncation of the per-sample difference (sum of |Δ| over R, G, B, mask·255).
pub(super) const TRUNC: f32 = 800.0;
/// Weight of the foreground channel relative to colour.
pub(super) const MASK_WEIGHT: f32 = 1.0;
/// Samples per part at full resolution (more are thinned out for speed).
pub(super) const MAX_SAMPLES: usize = 700;
/// Cost × 16 of a template sample that falls outside the frame (see `Level::unseen_outside`):
/// 150, less than a fifth of a full mismatch, so a part may follow the character past the
/// edge, but enough that sliding a template off the frame does not pay.
pub(super) const UNSEEN_Q: u32 = 150 * 16;
/// Cost of a key point landing off the character (in truncated-difference units).
pub(super) const OUTSIDE_PENALTY: f32 = 40.0;

const _: () = assert!(LEVELS <= 3 && MASK_WEIGHT == 1.0, "features must stay multiples of 1/16 below 256");
// ... and the sums of up to MAX_SAMPLES truncated costs below 2^24 / 16, exact in f32.
const _: () = assert!(MAX_SAMPLES * 800 * 16 < 1 << 24 && TRUNC == 800.0);

// ---- The coarse-to-fine search ----

/// Radius of the shift search on each level below the coarsest (around the doubled shift
/// from the level above), and of the full-resolution re-check of the starts.
pub(super) const FINE_RADIUS: i32 = 2;
/// A start re-checked at full resolution replaces the coarse-to-fine result only when it
/// costs this much less: that result's linear part was refined, the start's was not.
pub(super) const START_MARGIN: f32 = 0.95;
/// Radius of the shift search around each candidate linear part of the refinement.
pub(super) const REFINE_RADIUS: i32 = 1;
/// A refinement step is taken only when it lowers the cost by more than this.
pub(super) const REFINE_GAIN: f32 = 1e-3;
/// The refinement stops once its step has halved below this.
pub(super) const REFINE_MIN_STEP: f64 = 0.01;

/// How one kind of template is searched for: the radius of the exhaustive shift search at
/// the coarsest level, the pull towards the predicted displacement (per squared pixel), and
/// how its linear part is refined at ½ resolution.
#[derive(Clone, Copy)]
pub(super) struct SearchTuning {
    pub(super) radius: i32,
    pub(super) pull: f32,
    pub(super) refine: Refine,
}

/// Coordinate search over the linear part: pulled towards a target with strength
/// `lambda` (per squared entry), starting with `step` (radians of turn, share of scale or
/// shear) and at most `rounds` rounds.
#[derive(Clone, Copy)]
pub(super) struct Refine {
    pub(super) lambda: f32,
    pub(super) step: f64,
    pub(super) rounds: usize,
}

/// The whole character, pulled towards the previous frame's motion: wide, and free to turn,
/// scale and shear.
pub(super) const WHOLE: SearchTuning =
    SearchTuning { radius: 10, pull: 0.3, refine: Refine { lambda: 2.0, step: 0.12, rounds: 6 } };
/// Each part, starting from where the whole character's motion carries it and held close
/// to that motion's linear part.
pub(super) const PART: SearchTuning =
    SearchTuning { radius: 6, pull: 0.3, refine: Refine { lambda: 6.0, step: 0.08, rounds: 3 } };
/// A part's core (a limb's end) when the part matched badly: wider, nearly rigid.
pub(super) const CORE: SearchTuning =
    SearchTuning { radius: 14, pull: PART.pull, refine: Refine { lambda: 1.0, step: 0.15, rounds: 4 } };
/// The turns (radians) a core is also tried at: a limb swings about its joint. A waving
/// hand turns by a quarter turn and more (the bundled sample's, frames 9 to 14): from 1.2 rad
/// the refinement's few steps reach it in some decodings and not in others (issue #19), so
/// 1.5 rad is tried too.
pub(super) const CORE_TURNS: [f64; 6] = [-1.5, -1.2, -0.6, 0.6, 1.2, 1.5];

// ---- Confidence ----

/// A part's confidence is `1 − cost / (CONFIDENCE_SCALE · background cost)`, clamped to
/// 0..=1: 0 when it matches no better than 60 % of the cost of plain background.
pub(super) const CONFIDENCE_SCALE: f32 = 0.6;
/// Below this confidence a part counts as lost: its core is searched for, and it leans on
/// its confident neighbours.
pub(super) const LOW_CONFIDENCE: f32 = 0.5;
/// How much more confident a part's core must be than the whole part for the core's
/// wider search to win: real characters change their looks, and a small gain is noise.
pub(super) const CORE_MARGIN: f32 = 0.2;
/// The share of a core's samples that must lie inside the frame for its match to count.
pub(super) const CORE_IN_VIEW: f64 = 0.75;

// ---- Key points and parts ----

/// k-means runs on at most about this many of the character's pixels (thinned evenly).
pub(super) const KMEANS_SAMPLES: usize = 6000;
/// Rounds of k-means at most ...
pub(super) const KMEANS_ROUNDS: usize = 30;
/// ... stopping once no centre moves more than this squared distance (px²).
pub(super) const KMEANS_SETTLED: f64 = 0.01;

/// Pixels the frame-1 silhouette is grown by to make the parts, so that the silhouette's
/// edge is part of every template.
pub(super) const PART_DILATE: usize = 3;
/// A core's radius is this share of the distance to the nearest other key point ...
pub(super) const CORE_RADIUS_SHARE: f64 = 0.6;
/// ... within these bounds (px).
pub(super) const CORE_RADIUS_MIN: f64 = 6.0;
pub(super) const CORE_RADIUS_MAX: f64 = 40.0;
/// The share of a core's pixels off the silhouette that marks a limb's end (a hand's core
/// is about a quarter rim; cores of the built-in k-means key points rarely reach a fifth).
pub(super) const CORE_RIM: f64 = 0.22;

// ---- Jumps ----

/// A key point jumps when, between two frames, it moves this share of the character's size
/// more than the whole character's motion explains ...
pub(super) const JUMP_SHARE: f64 = 0.12;
/// ... and at least this many pixels.
pub(super) const JUMP_MIN_PX: f64 = 6.0;

// ---- Doubtful key points (the correction view's guidance) ----

// Calibrated on the synthetic families (tests/flags.rs: the 8 truth points tracked, "wrong"
// = more than 3 px from the truth): a key point whose match fits only a little better than
// the place the whole character's motion predicts, while lying well away from it, has often
// slid along an edge (the top of a round head turning); the jump flags were mostly false
// alarms there and are not part of the guidance.

/// A key point is doubtful as ambiguous when it lies more than this share of the character's
/// size from where the whole character's motion puts it ...
pub(super) const DOUBT_SHARE: f64 = 0.04;
/// ... and its part fits there worse by less than `DOUBT_GAIN + DOUBT_SLOPE × (that
/// distance / size)`, in units of its cost against plain background.
pub(super) const DOUBT_GAIN: f64 = 0.15;
pub(super) const DOUBT_SLOPE: f64 = 1.0;

// Set on the 23 driving GIFs (`examples/doubts`), where the bars above flagged 44 % of all
// points; they leave the synthetic families' flags as they were (their confidences are
// typically 0.9, their parts close to the whole character's motion).

/// The run's median confidence that counts as typical: below it, the low-confidence bar is
/// lowered in proportion ...
pub(super) const DOUBT_CONF_TYPICAL: f64 = 0.9;
/// ... and a key point must also lie this far below its own median confidence.
pub(super) const DOUBT_CONF_DROP: f64 = 0.05;
/// An ambiguous key point also lies this many times further from the whole character's
/// motion than the run's median key point does.
pub(super) const DOUBT_SHARE_OF_TYPICAL: f64 = 3.0;
