//! Alignment: key point motion carried to control points by inverse-distance weights.
//!
//! ```text
//! C_j^f = C_j^0 + Σ_i w_i(C_j) (X_i^f − X_i^1)
//! w_i(C_j) = ‖C_j^0 − X_i^1‖^(−e) / Σ_k ‖C_j^0 − X_k^1‖^(−e)
//! ```
//!
//! Key points live in GIF pixels and control points in text units, so a [`LayoutMap`]
//! first puts the character's box onto the text's box. Displacements are scaled into
//! text units too (the original tool added 256-px displacements to canvas pixels).

use kurbo::{Point, Rect, Vec2};

use crate::error::{KeypointError, OutlineError, ParameterError};
use crate::{CoreError, KeypointTracks};

/// How GIF key points become text key points (the paper's §3.1); `"relative"` or
/// `"absolute"` in project files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionMode {
    /// `X_text^f = X_text^1 + s (X_gif^f − X_gif^1)`: frame 1 is the rest shape and
    /// motion is scaled uniformly, so directions are kept.
    #[default]
    Relative,
    /// `X_text^f = M(X_gif^f)`: the GIF's key points mapped straight onto the text box.
    /// With separately detected text key points, frame 1 is deformed too.
    Absolute,
}

/// Maps GIF pixels onto the text's box: `p ↦ offset + (sx p.x, sy p.y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutMap {
    /// Scale from GIF pixels to text units, per axis.
    pub scale: Vec2,
    /// Where the GIF's origin lands in text units.
    pub offset: Vec2,
}

impl LayoutMap {
    /// Stretches `reference` (the character's box in the GIF) onto `text_box`.
    pub fn fit(reference: Rect, text_box: Rect) -> Self {
        let sx = text_box.width() / reference.width().max(1e-9);
        let sy = text_box.height() / reference.height().max(1e-9);
        // A one-line word is wide and flat; give degenerate axes the other's scale.
        let (sx, sy) = match (text_box.width() > 1e-9, text_box.height() > 1e-9) {
            (true, true) => (sx, sy),
            (true, false) => (sx, sx),
            (false, true) => (sy, sy),
            (false, false) => (1.0, 1.0),
        };
        let scale = Vec2::new(sx, sy);
        let offset = Vec2::new(text_box.x0 - reference.x0 * sx, text_box.y0 - reference.y0 * sy);
        LayoutMap { scale, offset }
    }

    /// The text-space position of GIF point `p`.
    pub fn map_point(&self, p: Point) -> Point {
        Point::new(self.offset.x + p.x * self.scale.x, self.offset.y + p.y * self.scale.y)
    }

    /// The uniform scale for displacements in relative mode: the smaller axis scale,
    /// so that motion never outgrows the text's smaller dimension.
    pub fn motion_scale(&self) -> f64 {
        self.scale.x.min(self.scale.y)
    }
}

/// Key points in text units: the anchors `X^1` the weights are built on, and `X^f` per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TextKeypoints {
    /// `X^1`: the key points on the reference frame, in text units.
    pub anchors: Vec<Point>,
    /// `X^f`: `frames[f][i]`, key point i on frame f, in text units.
    pub frames: Vec<Vec<Point>>,
}

/// Turns GIF key point tracks into text key points.
///
/// `text_anchors` are key points found on the text itself (the paper's "source key
/// points"), in text units; without them the mapped frame-1 GIF key points serve.
/// `amplitude` scales every displacement (1 = as in the GIF).
pub fn text_keypoints(
    tracks: &KeypointTracks,
    map: &LayoutMap,
    mode: MotionMode,
    amplitude: f64,
    text_anchors: Option<&[Point]>,
) -> Result<TextKeypoints, CoreError> {
    tracks.validate()?;
    if !amplitude.is_finite() {
        return Err(CoreError::InvalidParameter(ParameterError::AmplitudeNotFinite));
    }
    let first = &tracks.frames[0];
    let anchors: Vec<Point> = match text_anchors {
        Some(a) if a.len() == first.len() => a.to_vec(),
        Some(a) => {
            return Err(CoreError::InvalidKeypoints(KeypointError::TextAnchors {
                given: a.len(),
                expected: first.len(),
            }))
        }
        None => first.iter().map(|&p| map.map_point(p)).collect(),
    };
    let s = map.motion_scale();
    let frames = tracks
        .frames
        .iter()
        .map(|kps| {
            kps.iter()
                .enumerate()
                .map(|(i, &p)| match mode {
                    MotionMode::Relative => anchors[i] + (p - first[i]) * (s * amplitude),
                    MotionMode::Absolute => anchors[i] + (map.map_point(p) - anchors[i]) * amplitude,
                })
                .collect()
        })
        .collect();
    Ok(TextKeypoints { anchors, frames })
}

/// Inverse-distance weights of every control point against every key point, computed
/// once on the rest shape and reused for every frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Aligner {
    /// Row-major M×N weights; each row sums to 1.
    weights: Vec<f64>,
    anchors: Vec<Point>,
}

impl Aligner {
    /// `rest` is C⁰, `anchors` is X¹ (text units), `exponent` is e (> 0; larger is more local).
    pub fn new(rest: &[Point], anchors: &[Point], exponent: f64) -> Result<Self, CoreError> {
        if anchors.is_empty() {
            return Err(CoreError::InvalidKeypoints(KeypointError::NoAnchors));
        }
        if !(exponent.is_finite() && exponent > 0.0) {
            return Err(CoreError::OutOfRange { name: "e", range: "a positive number", value: exponent });
        }
        let n = anchors.len();
        let mut weights = vec![0.0; rest.len() * n];
        for (j, c) in rest.iter().enumerate() {
            let row = &mut weights[j * n..(j + 1) * n];
            // A control point on a key point follows it exactly.
            if let Some(i) = anchors.iter().position(|x| (*x - *c).hypot2() < 1e-18) {
                row[i] = 1.0;
                continue;
            }
            // Work relative to the nearest distance so large exponents cannot underflow.
            let d_min = anchors.iter().map(|x| (*x - *c).hypot()).fold(f64::INFINITY, f64::min);
            let mut sum = 0.0;
            for (w, x) in row.iter_mut().zip(anchors) {
                *w = ((*x - *c).hypot() / d_min).powf(-exponent);
                sum += *w;
            }
            row.iter_mut().for_each(|w| *w /= sum);
        }
        Ok(Aligner { weights, anchors: anchors.to_vec() })
    }

    /// The weight row of control point j.
    pub fn weights(&self, j: usize) -> &[f64] {
        let n = self.anchors.len();
        &self.weights[j * n..(j + 1) * n]
    }

    /// C^f for key points `frame` (X^f): each rest point moves by its blend of the
    /// key points' displacements from their anchors.
    pub fn apply(&self, rest: &[Point], frame: &[Point]) -> Result<Vec<Point>, CoreError> {
        let n = self.anchors.len();
        if frame.len() != n {
            return Err(CoreError::KeypointCount { got: frame.len(), expected: n });
        }
        if rest.len() * n != self.weights.len() {
            return Err(CoreError::InvalidOutline(OutlineError::AlignerMismatch));
        }
        let disp: Vec<Vec2> = frame.iter().zip(&self.anchors).map(|(x, a)| *x - *a).collect();
        Ok(rest
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let row = &self.weights[j * n..(j + 1) * n];
                let mut d = Vec2::ZERO;
                for (w, v) in row.iter().zip(&disp) {
                    d += *v * *w;
                }
                *c + d
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn weights_match_hand_computation() {
        // Control point at the origin, key points at distance 1 and 2, e = 2:
        // raw weights 1 and 1/4, normalised 0.8 and 0.2.
        let rest = pts(&[(0.0, 0.0)]);
        let anchors = pts(&[(1.0, 0.0), (0.0, 2.0)]);
        let a = Aligner::new(&rest, &anchors, 2.0).unwrap();
        let w = a.weights(0);
        assert!((w[0] - 0.8).abs() < 1e-12 && (w[1] - 0.2).abs() < 1e-12, "{w:?}");
        // Move key point 1 by (10, 0) and key point 2 by (0, 5): 0.8·(10,0) + 0.2·(0,5).
        let out = a.apply(&rest, &pts(&[(11.0, 0.0), (0.0, 7.0)])).unwrap();
        assert!((out[0].x - 8.0).abs() < 1e-12 && (out[0].y - 1.0).abs() < 1e-12, "{out:?}");
    }

    #[test]
    fn exponent_controls_locality() {
        let rest = pts(&[(0.0, 0.0)]);
        let anchors = pts(&[(1.0, 0.0), (3.0, 0.0)]);
        let w1 = Aligner::new(&rest, &anchors, 1.0).unwrap().weights(0)[0];
        let w4 = Aligner::new(&rest, &anchors, 4.0).unwrap().weights(0)[0];
        assert!((w1 - 0.75).abs() < 1e-12);
        assert!((w4 - 81.0 / 82.0).abs() < 1e-12);
    }

    #[test]
    fn translating_all_keypoints_translates_every_control_point() {
        let rest = pts(&[(0.0, 0.0), (5.0, 1.0), (-3.0, 7.5), (10.0, 10.0)]);
        let anchors = pts(&[(1.0, 1.0), (8.0, 2.0), (4.0, 9.0)]);
        let a = Aligner::new(&rest, &anchors, 2.0).unwrap();
        let d = Vec2::new(3.25, -1.5);
        let moved: Vec<Point> = anchors.iter().map(|p| *p + d).collect();
        let out = a.apply(&rest, &moved).unwrap();
        for (o, r) in out.iter().zip(&rest) {
            assert!(((*o - *r) - d).hypot() < 1e-12);
        }
    }

    #[test]
    fn control_point_on_a_keypoint_follows_it() {
        let rest = pts(&[(1.0, 1.0)]);
        let anchors = pts(&[(1.0, 1.0), (5.0, 5.0)]);
        let a = Aligner::new(&rest, &anchors, 2.0).unwrap();
        let out = a.apply(&rest, &pts(&[(2.0, 3.0), (5.0, 5.0)])).unwrap();
        assert_eq!(out[0], Point::new(2.0, 3.0));
    }

    #[test]
    fn relative_mode_scales_displacements_uniformly() {
        let tracks = KeypointTracks {
            width: 256,
            height: 256,
            frames: vec![pts(&[(100.0, 100.0), (150.0, 150.0)]), pts(&[(110.0, 100.0), (150.0, 160.0)])],
            confidence: None,
            subject: Some(Rect::new(100.0, 100.0, 200.0, 200.0)),
        };
        // Text box 400 wide and 100 high: sx = 4, sy = 1, motion scale 1.
        let map = LayoutMap::fit(tracks.subject.unwrap(), Rect::new(0.0, 0.0, 400.0, 100.0));
        assert_eq!(map.map_point(Point::new(150.0, 150.0)), Point::new(200.0, 50.0));
        let tk = text_keypoints(&tracks, &map, MotionMode::Relative, 1.0, None).unwrap();
        assert_eq!(tk.anchors[0], Point::new(0.0, 0.0));
        assert_eq!(tk.frames[1][0], Point::new(10.0, 0.0));
        assert_eq!(tk.frames[1][1], Point::new(200.0, 60.0));
        let abs = text_keypoints(&tracks, &map, MotionMode::Absolute, 1.0, None).unwrap();
        assert_eq!(abs.frames[1][0], Point::new(40.0, 0.0));
        let half = text_keypoints(&tracks, &map, MotionMode::Relative, 0.5, None).unwrap();
        assert_eq!(half.frames[1][0], Point::new(5.0, 0.0));
    }

    #[test]
    fn bad_parameters_are_errors() {
        let rest = pts(&[(0.0, 0.0)]);
        assert!(Aligner::new(&rest, &[], 2.0).is_err());
        assert!(Aligner::new(&rest, &pts(&[(1.0, 0.0)]), 0.0).is_err());
        assert!(Aligner::new(&rest, &pts(&[(1.0, 0.0)]), f64::NAN).is_err());
    }
}
