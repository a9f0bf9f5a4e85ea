//! All frames solved together, with a temporal smoothness term.
//!
//! The per-frame objective of the parent module is summed over frames and joined by
//! `λ Σ_t Σ_j ‖C'_{t−1,j} − 2 C'_{t,j} + C'_{t+1,j}‖²` (second differences; indices
//! wrap when the animation loops). With e = 2 and the weights frozen at each frame's
//! alignment this is still linear least squares, now over F × M unknowns: block
//! diagonal in space, banded (cyclic when looping) in time. Its normal matrix is
//! assembled once per run and factorised with a sparse Cholesky (AMD ordering).
//!
//! Why second differences: they penalise acceleration, so steady motion (a constant
//! drift, a slow sway) passes untouched while frame-to-frame wobble from the tracker
//! is damped. For the data term alone the filter's gain is `1 / (1 + λ (2 − 2 cos ω)²)`:
//! at the default λ = 0.06 a motion with a period of 20 frames keeps 99.9 % of its
//! amplitude, 10 frames 99 %, 6 frames 94 %, 4 frames 81 %, and frame-to-frame
//! alternation (2 frames, tracker jitter) 51 %. For e ≠ 2, λ is scaled by each point's
//! mean motion weight, so that it keeps this meaning.
//!
//! A pinned first frame is fixed to its per-frame solution (the rest shape in
//! relative mode) and eliminated from the unknowns. For e ≠ 2 the glyph and motion
//! weights of each frame are taken from its per-frame IRLS solution, so the joint solve
//! minimises the objective's quadratic model there (a majoriser for e ≤ 2).

use faer::sparse::Triplet;
use kurbo::Point;

use super::{LaplacianSolver, NormalSystem, IRLS_FLOOR};
use crate::CoreError;

/// How frames are tied together in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemporalParams {
    /// λ, the weight of the second differences; 0 solves frames one by one.
    pub smoothness: f64,
    /// Second differences wrap from the last frame to the first.
    pub looping: bool,
    /// Keep the first frame at its own per-frame solution.
    pub pin_first: bool,
}

/// The joint system's pattern and symbolic factor, with where each assembly triplet
/// lands in its values.
pub(super) struct TemporalSystem {
    /// (frames, pinned frames, looping, triplet count): what the pattern depends on.
    key: (usize, usize, bool, usize),
    slots: Vec<u32>,
    system: NormalSystem,
}

impl TemporalSystem {
    fn new(
        key: (usize, usize, bool, usize),
        unknowns: usize,
        triplets: &[Triplet<usize, usize, f64>],
    ) -> Result<Self, CoreError> {
        // (column, row) with row ≤ column, as the triplets are pushed.
        let mut entries: Vec<(usize, usize)> = triplets.iter().map(|t| (t.col, t.row)).collect();
        entries.sort_unstable();
        entries.dedup();
        if entries.len() > u32::MAX as usize {
            return Err(CoreError::InvalidParameter("the temporal system is too large".into()));
        }
        let system = NormalSystem::with_pattern(unknowns, &entries)?;
        let slots = triplets.iter().map(|t| system.position(t.row, t.col)).collect();
        Ok(TemporalSystem { key, slots, system })
    }
}

impl LaplacianSolver {
    /// Optimises every frame of `aligned` (C^f per frame) together; returns C'^f per
    /// frame. With λ = 0, α = 0 or fewer than 3 frames this is
    /// [`solve_frame`](Self::solve_frame) on each frame, exactly.
    pub fn solve_sequence(&mut self, aligned: &[Vec<Point>], t: &TemporalParams) -> Result<Vec<Vec<Point>>, CoreError> {
        self.solve_sequence_stiffened(aligned, t, None)
    }

    /// [`solve_sequence`](Self::solve_sequence) with α multiplied per frame and point
    /// by `stiffness[f * M + j]` (see [`set_stiffness`](Self::set_stiffness)).
    pub fn solve_sequence_stiffened(
        &mut self,
        aligned: &[Vec<Point>],
        t: &TemporalParams,
        stiffness: Option<&[f64]>,
    ) -> Result<Vec<Vec<Point>>, CoreError> {
        let result = self.solve_sequence_inner(aligned, t, stiffness);
        self.set_stiffness(None)?;
        result
    }

    fn solve_sequence_inner(
        &mut self,
        aligned: &[Vec<Point>],
        t: &TemporalParams,
        stiffness: Option<&[f64]>,
    ) -> Result<Vec<Vec<Point>>, CoreError> {
        if !(t.smoothness.is_finite() && t.smoothness >= 0.0) {
            return Err(CoreError::InvalidParameter(format!("smoothness must be a number ≥ 0, got {}", t.smoothness)));
        }
        let frames = aligned.len();
        let n = self.len();
        if let Some(s) = stiffness {
            if s.len() != frames * n {
                return Err(CoreError::InvalidParameter(format!(
                    "{} stiffness values for {frames} frames of {n} points",
                    s.len()
                )));
            }
        }
        let stiff_of = |f: usize| stiffness.map(|s| &s[f * n..(f + 1) * n]);
        let joint = !(t.smoothness == 0.0 || self.params.alpha == 0.0 || frames < 3 || n == 0);
        let e = self.params.exponent;
        // Per-frame solutions: the answer without smoothing, the pinned frame, and the
        // IRLS weights for e ≠ 2. At e = 2 the other frames need none.
        let mut per_frame = Vec::with_capacity(frames);
        for (f, a) in aligned.iter().enumerate() {
            if !joint || e != 2.0 || (f == 0 && t.pin_first) {
                self.set_stiffness(stiff_of(f))?;
                per_frame.push(self.solve_frame(a)?);
            } else {
                self.check_frame(a)?;
                per_frame.push(a.clone());
            }
        }
        if !joint {
            return Ok(per_frame);
        }
        let lambda = t.smoothness;
        let alpha = self.params.alpha;
        let first = usize::from(t.pin_first);
        let unknowns = (frames - first) * n;
        let var = |f: usize, j: usize| (f >= first).then(|| (f - first) * n + j);

        let per_row: usize = (0..n).map(|j| (self.neighbors(j).len() + 1).pow(2)).sum();
        let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(frames * (per_row + 7 * n));
        let mut rhs = vec![0.0; 2 * unknowns];
        let push = |r: usize, c: usize, v: f64, triplets: &mut Vec<Triplet<usize, usize, f64>>| {
            triplets.push(Triplet::new(r.min(c), r.max(c), v));
        };
        let mut w = Vec::new();
        // Per frame and point, the IRLS weights at the per-frame solution (1 at e = 2).
        let mut glyph_w = vec![1.0; frames * n];
        let mut motion_w = vec![1.0; frames * n];
        if e != 2.0 {
            let floor = IRLS_FLOOR * self.scale;
            for f in 0..frames {
                self.weights_into(&aligned[f], &mut w);
                let lap = self.apply(&w, &per_frame[f]);
                for j in 0..n {
                    let r = (lap[j] - self.rest_lap[j]).hypot().max(floor) / self.scale;
                    glyph_w[f * n + j] = r.powf(e - 2.0);
                    let d = (per_frame[f][j] - aligned[f][j]).hypot().max(floor) / self.scale;
                    motion_w[f * n + j] = d.powf(e - 2.0);
                }
            }
        }
        // λ is relative to each point's data weight (its mean over frames), so that it
        // means the same for every e.
        let time_w: Vec<f64> =
            (0..n).map(|j| lambda * (0..frames).map(|f| motion_w[f * n + j]).sum::<f64>() / frames as f64).collect();
        for f in first..frames {
            let a = &aligned[f];
            self.weights_into(a, &mut w);
            let (glyph_w, motion_w) = (&glyph_w[f * n..(f + 1) * n], &motion_w[f * n..(f + 1) * n]);
            let base = (f - first) * n;
            for j in 0..n {
                let m = motion_w[j];
                push(base + j, base + j, m, &mut triplets);
                rhs[base + j] += m * a[j].x;
                rhs[unknowns + base + j] += m * a[j].y;
                let range = self.nbr_ptr[j]..self.nbr_ptr[j + 1];
                if range.is_empty() {
                    continue;
                }
                let g = alpha * stiff_of(f).map_or(1.0, |s| s[j]) * glyph_w[j];
                let nb = &self.nbr_idx[range.clone()];
                let wj = &w[range];
                let coef = |p: usize| if p == 0 { -1.0 } else { wj[p - 1] };
                let slot = |p: usize| base + if p == 0 { j } else { nb[p - 1] as usize };
                let l0 = self.rest_lap[j];
                for p in 0..=nb.len() {
                    let gc = g * coef(p);
                    for q in p..=nb.len() {
                        push(slot(p), slot(q), gc * coef(q), &mut triplets);
                    }
                    rhs[slot(p)] += gc * l0.x;
                    rhs[unknowns + slot(p)] += gc * l0.y;
                }
            }
        }
        // Second differences centred on frame c: frames (c − 1, c, c + 1).
        let centres: Vec<[usize; 3]> = if t.looping {
            (0..frames).map(|c| [(c + frames - 1) % frames, c, (c + 1) % frames]).collect()
        } else {
            (1..frames - 1).map(|c| [c - 1, c, c + 1]).collect()
        };
        const D: [f64; 3] = [1.0, -2.0, 1.0];
        for fs in &centres {
            for j in 0..n {
                for p in 0..3 {
                    let Some(vp) = var(fs[p], j) else {
                        continue;
                    };
                    for q in 0..3 {
                        let coeff = time_w[j] * D[p] * D[q];
                        match var(fs[q], j) {
                            // Each unordered pair once (upper triangle), diagonal included.
                            Some(vq) if q >= p => push(vp, vq, coeff, &mut triplets),
                            Some(_) => {}
                            None => {
                                // The pinned frame's known position moves to the right side.
                                let known = per_frame[fs[q]][j];
                                rhs[vp] -= coeff * known.x;
                                rhs[unknowns + vp] -= coeff * known.y;
                            }
                        }
                    }
                }
            }
        }
        // The pattern depends only on the structure (frames, pinning, looping and the
        // neighbourhoods, fixed per solver), and `triplets` come in the same order each
        // time: build it and its symbolic factor once, then only scatter the values.
        let key = (frames, first, t.looping, triplets.len());
        if self.temporal.as_ref().is_none_or(|c| c.key != key) {
            self.temporal = Some(TemporalSystem::new(key, unknowns, &triplets)?);
        }
        let cache = self.temporal.as_mut().expect("just built");
        let system = &mut cache.system;
        system.values.fill(0.0);
        for (tr, &slot) in triplets.iter().zip(&cache.slots) {
            system.values[slot as usize] += tr.val;
        }
        drop(triplets);
        system.rhs.copy_from_slice(&rhs);
        system.factor_and_solve().map_err(|e| CoreError::Solve(format!("temporal system: {e}")))?;
        let rhs = &system.rhs;
        let mut out = per_frame;
        for (f, frame) in out.iter_mut().enumerate().skip(first) {
            let base = (f - first) * n;
            for (j, p) in frame.iter_mut().enumerate() {
                *p = Point::new(rhs[base + j], rhs[unknowns + base + j]);
            }
        }
        if out.iter().flatten().any(|p| !p.is_finite()) {
            return Err(CoreError::Solve("the solution is not finite (coordinates, α or λ too large)".into()));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laplacian::LaplacianParams;
    use crate::metrics::temporal_jerk;
    use crate::test_rng::Rng;
    use kurbo::Vec2;

    fn rest() -> Vec<Point> {
        let mut pts = Vec::new();
        for c in 0..3 {
            for i in 0..12 {
                let t = std::f64::consts::TAU * i as f64 / 12.0;
                pts.push(Point::new(30.0 * c as f64 + 8.0 * t.cos(), 12.0 * t.sin()));
            }
        }
        pts
    }

    /// A smooth swaying warp plus per-frame noise, as a jittery tracker gives; frame 0
    /// is the rest shape (relative mode).
    fn noisy_track(rest: &[Point], frames: usize, noise: f64, seed: u64) -> Vec<Vec<Point>> {
        let mut rng = Rng(seed);
        (0..frames)
            .map(|f| {
                let ph = std::f64::consts::TAU * f as f64 / frames as f64;
                let jitter =
                    if f == 0 { Vec2::ZERO } else { Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * noise };
                rest.iter()
                    .map(|p| {
                        let sway = Vec2::new(
                            6.0 * ph.sin() * (p.y / 12.0),
                            3.0 * (ph + p.x / 20.0).sin() - 3.0 * (p.x / 20.0).sin(),
                        );
                        *p + sway + jitter * (1.0 + p.x / 60.0)
                    })
                    .collect()
            })
            .collect()
    }

    fn solver(rest: &[Point], e: f64) -> LaplacianSolver {
        LaplacianSolver::new(rest, LaplacianParams { alpha: 2.0, exponent: e, neighbors: 3 }).unwrap()
    }

    fn tp(smoothness: f64, looping: bool, pin_first: bool) -> TemporalParams {
        TemporalParams { smoothness, looping, pin_first }
    }

    #[test]
    fn zero_smoothness_is_the_per_frame_method_exactly() {
        let rest = rest();
        let track = noisy_track(&rest, 9, 2.0, 1);
        for e in [2.0, 1.5] {
            let mut s = solver(&rest, e);
            let per: Vec<Vec<Point>> = track.iter().map(|a| s.solve_frame(a).unwrap()).collect();
            for (looping, pin) in [(false, false), (true, true)] {
                assert_eq!(s.solve_sequence(&track, &tp(0.0, looping, pin)).unwrap(), per);
            }
        }
    }

    #[test]
    fn tiny_smoothness_approaches_the_per_frame_method() {
        // Checks the joint assembly against the per-frame systems.
        let rest = rest();
        let track = noisy_track(&rest, 7, 2.0, 2);
        let mut s = solver(&rest, 2.0);
        let per: Vec<Vec<Point>> = track.iter().map(|a| s.solve_frame(a).unwrap()).collect();
        for (looping, pin) in [(false, false), (true, false), (false, true), (true, true)] {
            let joint = s.solve_sequence(&track, &tp(1e-9, looping, pin)).unwrap();
            let err =
                joint.iter().flatten().zip(per.iter().flatten()).map(|(a, b)| (*a - *b).hypot()).fold(0.0, f64::max);
            assert!(err < 1e-6, "looping {looping}, pin {pin}: {err}");
        }
    }

    /// The joint objective with the frames' frozen weights.
    fn joint_energy(s: &LaplacianSolver, track: &[Vec<Point>], c: &[Vec<Point>], lambda: f64, looping: bool) -> f64 {
        let mut total: f64 = track.iter().zip(c).map(|(a, x)| s.energy(a, x).unwrap().total(2.0)).sum();
        let f = c.len();
        let centres: Vec<usize> = if looping { (0..f).collect() } else { (1..f - 1).collect() };
        for t in centres {
            let (p, q) = ((t + f - 1) % f, (t + 1) % f);
            for ((a, b), d) in c[p].iter().zip(&c[t]).zip(&c[q]) {
                total += lambda * (a.to_vec2() - 2.0 * b.to_vec2() + d.to_vec2()).hypot2();
            }
        }
        total
    }

    #[test]
    fn the_joint_solution_is_a_minimum_and_pins_frame_one() {
        let rest = rest();
        let track = noisy_track(&rest, 8, 2.0, 3);
        let mut s = solver(&rest, 2.0);
        for looping in [false, true] {
            let lambda = 3.0;
            let out = s.solve_sequence(&track, &tp(lambda, looping, false)).unwrap();
            let f0 = joint_energy(&s, &track, &out, lambda, looping);
            let mut rng = Rng(4);
            for _ in 0..300 {
                let (f, j) = ((rng.next_f64() * 8.0) as usize, (rng.next_f64() * rest.len() as f64) as usize);
                let mut c = out.clone();
                c[f][j] += Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * 0.01;
                let f1 = joint_energy(&s, &track, &c, lambda, looping);
                assert!(f1 >= f0 - 1e-9 * f0, "looping {looping}: nudge at ({f}, {j}) lowers {f0} to {f1}");
            }
            let pinned = s.solve_sequence(&track, &tp(lambda, looping, true)).unwrap();
            let first = s.solve_frame(&track[0]).unwrap();
            assert_eq!(pinned[0], first);
            assert!(pinned[0].iter().zip(&rest).all(|(a, b)| (*a - *b).hypot() < 1e-9));
        }
    }

    #[test]
    fn jerk_falls_as_smoothness_rises() {
        let rest = rest();
        let track = noisy_track(&rest, 20, 3.0, 5);
        for e in [2.0, 1.5] {
            let mut s = solver(&rest, e);
            let mut prev = f64::INFINITY;
            let mut jerks = Vec::new();
            for lambda in [0.0, 0.1, 1.0, 10.0, 100.0] {
                let out = s.solve_sequence(&track, &tp(lambda, true, true)).unwrap();
                let j = temporal_jerk(&out);
                assert!(j < prev, "e = {e}, λ = {lambda}: jerk {prev} → {j}");
                prev = j;
                jerks.push(j);
            }
            assert!(jerks[2] < 0.5 * jerks[0], "e = {e}: {jerks:?}");
        }
    }

    #[test]
    fn bad_smoothness_is_refused() {
        let rest = rest();
        let track = noisy_track(&rest, 4, 1.0, 6);
        let mut s = solver(&rest, 2.0);
        for l in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(s.solve_sequence(&track, &tp(l, false, false)).is_err());
        }
        let short = &track[..2];
        assert!(s.solve_sequence(short, &tp(1.0, true, true)).is_ok());
        assert!(s.solve_sequence(&[], &tp(1.0, true, true)).unwrap().is_empty());
    }
}
