//! FOMM's relative and absolute modes (`normalize_kp` of `demo.py`), on key points in
//! the detector's [-1,1] coordinates.

use crate::FommError;

/// Key points of one image as the detector gives them: `value[k]` = (x, y) in [-1,1],
/// and a 2×2 Jacobian per key point (row-major, `[[a, b], [c, d]]`) when estimated.
#[derive(Debug, Clone, PartialEq)]
pub struct Keypoints {
    /// Positions `(x, y)` in [-1, 1], one per key point.
    pub value: Vec<[f64; 2]>,
    /// One Jacobian per key point, when the detector estimates them.
    pub jacobian: Option<Vec<[[f64; 2]; 2]>>,
}

/// The switches of `normalize_kp`. All off is FOMM's absolute mode (the driving key
/// points as they are); `relative()` is the demo's `--relative --adapt_scale`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NormalizeOptions {
    /// Scale the motion by √(area(source hull) / area(initial driving hull)).
    pub adapt_movement_scale: bool,
    /// `source + (driving − driving_initial)·scale` instead of `driving`.
    pub use_relative_movement: bool,
    /// `J_driving · J_initial⁻¹ · J_source` (only with relative movement).
    pub use_relative_jacobian: bool,
}

impl NormalizeOptions {
    /// FOMM's relative mode with Jacobians (the demo's default with `--relative`).
    pub fn relative() -> Self {
        NormalizeOptions { adapt_movement_scale: true, use_relative_movement: true, use_relative_jacobian: true }
    }

    /// Relative movement without Jacobians: the points alone, as the paper used them.
    pub fn relative_points() -> Self {
        NormalizeOptions { adapt_movement_scale: true, use_relative_movement: true, use_relative_jacobian: false }
    }

    /// Absolute mode: the driving key points as detected.
    pub fn absolute() -> Self {
        NormalizeOptions::default()
    }
}

/// `normalize_kp(kp_source, kp_driving, kp_driving_initial, ...)` of FOMM's `demo.py`.
pub fn normalize_kp(
    source: &Keypoints,
    driving: &Keypoints,
    driving_initial: &Keypoints,
    opts: NormalizeOptions,
) -> Result<Keypoints, FommError> {
    let n = driving.value.len();
    if source.value.len() != n || driving_initial.value.len() != n {
        return Err(FommError::Input(format!(
            "key point counts differ: source {}, driving {n}, initial driving {}",
            source.value.len(),
            driving_initial.value.len()
        )));
    }
    let scale =
        if opts.adapt_movement_scale { adapt_movement_scale(&source.value, &driving_initial.value)? } else { 1.0 };
    let mut out = driving.clone();
    if opts.use_relative_movement {
        out.value = (0..n)
            .map(|k| {
                let d = driving.value[k];
                let i = driving_initial.value[k];
                let s = source.value[k];
                [(d[0] - i[0]) * scale + s[0], (d[1] - i[1]) * scale + s[1]]
            })
            .collect();
        if opts.use_relative_jacobian {
            let (Some(jd), Some(ji), Some(js)) = (&driving.jacobian, &driving_initial.jacobian, &source.jacobian)
            else {
                return Err(FommError::Input("relative Jacobians need a detector that estimates Jacobians".into()));
            };
            out.jacobian = Some(
                (0..n)
                    .map(|k| {
                        let inv = inverse2(ji[k]).ok_or_else(|| {
                            FommError::Input(format!("the initial Jacobian of key point {} is singular", k + 1))
                        })?;
                        Ok(mul2(mul2(jd[k], inv), js[k]))
                    })
                    .collect::<Result<_, FommError>>()?,
            );
        }
    }
    Ok(out)
}

/// √(area(hull(source)) / area(hull(driving initial))), FOMM's `adapt_movement_scale`.
pub fn adapt_movement_scale(source: &[[f64; 2]], driving_initial: &[[f64; 2]]) -> Result<f64, FommError> {
    let a = convex_hull_area(source);
    let b = convex_hull_area(driving_initial);
    // scipy's ConvexHull raises on degenerate input; a clear error is the equivalent.
    if !(a > 1e-12 && b > 1e-12) {
        return Err(FommError::Input(
            "the key points are collinear, so the movement scale (from their convex hull areas) is undefined".into(),
        ));
    }
    Ok(a.sqrt() / b.sqrt())
}

/// Area of the convex hull of 2-D points (scipy's `ConvexHull(...).volume` in 2-D).
pub fn convex_hull_area(points: &[[f64; 2]]) -> f64 {
    let mut p: Vec<[f64; 2]> = points.iter().copied().filter(|q| q[0].is_finite() && q[1].is_finite()).collect();
    if p.len() < 3 {
        return 0.0;
    }
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    // Andrew's monotone chain.
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    let n = hull.len();
    (0..n).map(|i| cross([0.0, 0.0], hull[i], hull[(i + 1) % n])).sum::<f64>().abs() / 2.0
}

fn mul2(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [a[0][0] * b[0][0] + a[0][1] * b[1][0], a[0][0] * b[0][1] + a[0][1] * b[1][1]],
        [a[1][0] * b[0][0] + a[1][1] * b[1][0], a[1][0] * b[0][1] + a[1][1] * b[1][1]],
    ]
}

fn inverse2(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let scale = m.iter().flatten().fold(0f64, |a, v| a.max(v.abs()));
    if !det.is_finite() || det.abs() <= 1e-12 * scale * scale || scale == 0.0 {
        return None;
    }
    Some([[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kp(value: Vec<[f64; 2]>, j: Option<Vec<[[f64; 2]; 2]>>) -> Keypoints {
        Keypoints { value, jacobian: j }
    }

    #[test]
    fn hull_area_ignores_interior_points() {
        let sq = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0], [0.5, 1.5], [2.0, 1.0]];
        assert!((convex_hull_area(&sq) - 4.0).abs() < 1e-12);
        let tri = [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]];
        assert!((convex_hull_area(&tri) - 6.0).abs() < 1e-12);
        assert_eq!(convex_hull_area(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), 0.0);
    }

    #[test]
    fn relative_mode_moves_the_source_by_the_scaled_driving_motion() {
        let source = kp(vec![[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]], None);
        // The driving character is twice the source's size: motion is halved.
        let init = kp(vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], None);
        let drv = kp(vec![[0.2, 0.0], [1.0, 0.4], [0.0, 1.0]], None);
        let out = normalize_kp(&source, &drv, &init, NormalizeOptions::relative_points()).unwrap();
        let want = [[0.1, 0.0], [0.5, 0.2], [0.0, 0.5]];
        for (o, w) in out.value.iter().zip(want) {
            assert!((o[0] - w[0]).abs() < 1e-12 && (o[1] - w[1]).abs() < 1e-12, "{o:?} vs {w:?}");
        }
        // Absolute mode gives the driving points back.
        let abs = normalize_kp(&source, &drv, &init, NormalizeOptions::absolute()).unwrap();
        assert_eq!(abs.value, drv.value);
        // Without adapting the scale, the motion is the driving one.
        let plain = NormalizeOptions { adapt_movement_scale: false, ..NormalizeOptions::relative_points() };
        let out = normalize_kp(&source, &drv, &init, plain).unwrap();
        assert!((out.value[0][0] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn relative_jacobian_is_driving_times_inverse_initial_times_source() {
        let rot = |t: f64| [[t.cos(), -t.sin()], [t.sin(), t.cos()]];
        let pts = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let source = kp(pts.clone(), Some(vec![[[2.0, 0.0], [0.0, 1.0]]; 3]));
        let init = kp(pts.clone(), Some(vec![rot(0.3); 3]));
        let drv = kp(pts.clone(), Some(vec![rot(0.5); 3]));
        let out = normalize_kp(&source, &drv, &init, NormalizeOptions::relative()).unwrap();
        // rot(0.5)·rot(−0.3)·S = rot(0.2)·S
        let want = mul2(rot(0.2), [[2.0, 0.0], [0.0, 1.0]]);
        let got = out.jacobian.unwrap()[0];
        for r in 0..2 {
            for c in 0..2 {
                assert!((got[r][c] - want[r][c]).abs() < 1e-12);
            }
        }
        // A singular initial Jacobian is an error, not a NaN.
        let bad = kp(pts.clone(), Some(vec![[[1.0, 2.0], [2.0, 4.0]]; 3]));
        assert!(normalize_kp(&source, &drv, &bad, NormalizeOptions::relative()).is_err());
        // So are collinear key points with an adapted scale.
        let line = kp(vec![[0.0, 0.0], [0.5, 0.5], [1.0, 1.0]], None);
        assert!(normalize_kp(&line, &drv, &init, NormalizeOptions::relative_points()).is_err());
    }
}
