//! What the wasm crate's timing examples share (a folder, so cargo does not take it for an
//! example of its own).

use std::time::Instant;

/// The median wall time of `runs` calls of `f`, in milliseconds.
pub fn median(runs: usize, f: &mut dyn FnMut()) -> f64 {
    let mut ts: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1000.0
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts[runs / 2]
}
