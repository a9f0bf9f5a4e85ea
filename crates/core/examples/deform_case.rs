//! Runs one default `deform()` case of the text benchmark and prints its time, guard
//! rounds and defects left; for `/usr/bin/time -v` (memory) and profilers.
//!
//! `cargo build --workspace --release --example deform_case`, then
//! `target/release/examples/deform_case hello_robot|uist|uist_bend|uist200|paragraph200|paragraph400|cloud [runs] [edit|edit-uncached]`
//! (the cases of `tests/cases/mod.rs`, which the `text` benchmark times too; cloud: 200
//! words stacked in rows, sans, 72 frames). With `edit`, each run first moves key
//! point 0 of the middle frame by 1–5 units (as a drag in the web app does) and deforms
//! through a [`SolverCache`] that one deformation of the unedited tracks filled; at the end
//! it prints the largest distance between the last cached result and an uncached one.
//! `edit-uncached` runs the same edits without the cache.
use std::time::Instant;

use wakey_core::deform::{deform_cached, SolverCache};
use wakey_core::{deform, DeformParams};

#[path = "../tests/cases/mod.rs"]
mod cases;

fn fail(message: &str) -> ! {
    eprintln!("deform_case: {message}");
    std::process::exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("hello_robot", |s| s.as_str());
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let (outline, tracks) = cases::case(name).unwrap_or_else(|e| fail(&e.to_string()));
    let delays = vec![100; tracks.frame_count()];
    let params = DeformParams::default();
    let edit = args.get(3).map(|s| s.as_str());
    if let Some(e) = edit.filter(|e| !matches!(*e, "edit" | "edit-uncached")) {
        fail(&format!("unknown mode {e}: edit or edit-uncached"));
    }
    let mut cache = SolverCache::default();
    let mut tracks = tracks;
    let (mid, orig) = (tracks.frame_count() / 2, tracks.frames[tracks.frame_count() / 2][0]);
    if edit == Some("edit") {
        deform_cached(&outline, &tracks, &delays, &params, None, &mut |_, _| {}, &|| false, &mut cache)
            .unwrap_or_else(|e| fail(&e.to_string()));
    }
    let mut last = None;
    for run in 0..runs {
        if edit.is_some() {
            tracks.frames[mid][0] = orig + wakey_core::Vec2::new(1.0 + (run % 5) as f64, 0.0);
        }
        let t = Instant::now();
        let d = match edit {
            Some("edit") => {
                deform_cached(&outline, &tracks, &delays, &params, None, &mut |_, _| {}, &|| false, &mut cache)
            }
            _ => deform(&outline, &tracks, &delays, &params, None, &mut |_, _| {}),
        }
        .unwrap_or_else(|e| fail(&e.to_string()));
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let defects: usize = d.defects.iter().map(Vec::len).sum();
        println!(
            "{name}: {} points, {} frames: {ms:.1} ms ({:.2} ms a frame), {} guard rounds, {defects} defects left",
            outline.len(),
            tracks.frame_count(),
            ms / tracks.frame_count() as f64,
            d.guard_rounds
        );
        last = Some(d);
    }
    if let (Some("edit"), Some(d)) = (edit, last) {
        let fresh =
            deform(&outline, &tracks, &delays, &params, None, &mut |_, _| {}).unwrap_or_else(|e| fail(&e.to_string()));
        let dev = d
            .animation
            .frames
            .iter()
            .flatten()
            .zip(fresh.animation.frames.iter().flatten())
            .map(|(a, b)| (*a - *b).hypot())
            .fold(0.0, f64::max);
        println!(
            "cached against uncached: largest distance {dev:.2e} units, defects {} and {}",
            d.defects.iter().map(Vec::len).sum::<usize>(),
            fresh.defects.iter().map(Vec::len).sum::<usize>()
        );
    }
}
