//! How much of the correction view's guidance each driving GIF gets: the built-in 10 key
//! points tracked with the defaults, and for the old rule (confidence below 0.5 or a jump) and
//! the tracker's doubt flags (`TrackReport::doubts`), the trajectories with at least one
//! flagged frame and the share of flagged points (docs/motion.md).
//!
//! cargo build --workspace --release --example doubts && target/release/examples/doubts [GIF_DIR]

use std::path::{Path, PathBuf};

use wakey_motion::{decode_gif, DecodeLimits, Tracker};

fn main() {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/driving"));
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "gif"))
        .collect();
    paths.sort();
    println!(
        "| GIF | frames | old rule: trajectories, points | doubts: trajectories, points | low confidence | ambiguous |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    let (mut old_t, mut new_t, mut n_t) = (0, 0, 0);
    for p in paths {
        let gif = match decode_gif(&std::fs::read(&p).expect("read"), &DecodeLimits::default()) {
            Ok(g) => g,
            Err(e) => {
                eprintln!("{}: {e}", p.display());
                continue;
            }
        };
        let (t, rep) = Tracker::default().track_with_report(&gif).expect("track");
        let conf = t.confidence.as_ref().expect("confidence");
        let (nf, nk) = (t.frames.len(), t.frames[0].len());
        let old = |f: usize, k: usize| conf[f][k] < 0.5 || rep.jumps[f][k];
        let new = |f: usize, k: usize| rep.doubts[f][k].is_some();
        let trajectories =
            |flag: &dyn Fn(usize, usize) -> bool| (0..nk).filter(|&k| (0..nf).any(|f| flag(f, k))).count();
        let points = |flag: &dyn Fn(usize, usize) -> bool| {
            (0..nf).flat_map(|f| (0..nk).map(move |k| (f, k))).filter(|&(f, k)| flag(f, k)).count()
        };
        let reason = |r: &str| rep.doubts.iter().flatten().flatten().filter(|d| d.reason() == r).count();
        let share = |n: usize| 100.0 * n as f64 / (nf * nk) as f64;
        let (to, tn) = (trajectories(&old), trajectories(&new));
        println!(
            "| {} | {nf} | {to} of {nk}, {:.1} % | {tn} of {nk}, {:.1} % | {} | {} |",
            p.file_stem().unwrap().to_string_lossy(),
            share(points(&old)),
            share(points(&new)),
            reason("low-confidence"),
            reason("ambiguous"),
        );
        old_t += to;
        new_t += tn;
        n_t += nk;
    }
    println!("| **all** | | {old_t} of {n_t} | {new_t} of {n_t} | | |");
}
