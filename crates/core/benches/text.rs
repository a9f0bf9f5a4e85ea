//! The whole default `deform()` on real text in the paper's study font (Akronim), the
//! bars of docs/deformation.md:
//! - "Hello\nrobot", 8 frames of a synthetic character (every third frame of the
//!   `wakey-synth` "limbs" loop): ≤ 5 ms a frame;
//! - "UIST" on the 20-frame puppy sticker (FOMM key points from `../shared`): ≤ 3 ms a
//!   frame, and 200 frames (the loop ten times) ≤ 11× its 20 frames;
//! - a 200-character paragraph over 20 frames: ≤ 40 ms a frame, and 400 characters at
//!   most 2.3× that.
//!
//! Run with `cargo bench -p wakey-core --bench text`; each case times all its frames. The
//! cases are `tests/cases/mod.rs`'s, which `examples/deform_case.rs` runs too.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use wakey_core::{deform, DeformParams, KeypointTracks, Outline};

#[path = "../tests/cases/mod.rs"]
mod cases;

fn case(c: &mut Criterion, name: &str, outline: &Outline, tracks: &KeypointTracks, samples: usize) {
    let params = DeformParams::default();
    let delays = vec![100; tracks.frame_count()];
    let mut g = c.benchmark_group("text");
    g.sample_size(samples);
    // Whole runs take from milliseconds to seconds: one run per iteration, not 55 runs for 10 samples.
    g.sampling_mode(SamplingMode::Flat);
    eprintln!("{name}: {} control points, {} frames", outline.len(), tracks.frame_count());
    g.bench_function(name, |b| {
        b.iter(|| deform(black_box(outline), tracks, &delays, &params, None, &mut |_, _| {}).unwrap());
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    for (name, bench) in [
        ("hello_robot", "hello_robot_akronim_8f"),
        ("uist", "uist_akronim_puppy_20f"),
        ("uist200", "uist_akronim_puppy_200f"),
        ("paragraph200", "paragraph200_akronim_20f"),
        ("paragraph400", "paragraph400_akronim_20f"),
    ] {
        match cases::case(name) {
            Ok((outline, tracks)) => case(c, bench, &outline, &tracks, 10),
            Err(e) => eprintln!("\n*** MISSING DATA for {bench}: {e}; this benchmark is SKIPPED ***\n"),
        }
    }
}

criterion_group!(text, benches);
criterion_main!(text);
