//! The whole default `deform()` on real text in the paper's study font (Akronim), the
//! bars of docs/deformation.md:
//! - "Hello\nrobot", 8 frames of a synthetic character (every third frame of the
//!   `wakey-synth` "limbs" loop): ≤ 5 ms a frame;
//! - "UIST" on the 20-frame puppy sticker (FOMM key points from `../shared`): ≤ 3 ms a
//!   frame, and 200 frames (the loop ten times) ≤ 11× its 20 frames;
//! - a 200-character paragraph over 20 frames: ≤ 40 ms a frame, and 400 characters at
//!   most 2.3× that.
//!
//! Run with `cargo bench -p wakey-core --bench text`; each case times all its frames.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use wakey_core::{deform, DeformParams, KeypointTracks, Outline};

fn akronim(text: &str) -> Outline {
    let fonts = wakey_text::bundled::with_fallback(wakey_text::bundled::akronim());
    wakey_text::layout(text, &fonts, &wakey_text::LayoutOptions::default()).expect("layout")
}

/// `frames` frames of a `wakey-synth` loop's ground-truth points, evenly picked.
fn synth(name: &str, frames: usize) -> KeypointTracks {
    let gif = wakey_synth::family(name).expect("synth family");
    KeypointTracks {
        width: gif.width,
        height: gif.height,
        frames: gif.truth_points(frames),
        confidence: None,
        subject: None,
    }
}

fn puppy() -> Option<KeypointTracks> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/reference/puppy-sticker.fomm-driving-keypoints.json");
    match std::fs::read_to_string(&path) {
        Ok(text) => Some(KeypointTracks::from_json(&text, Some((256, 256))).expect("puppy key points")),
        Err(e) => {
            eprintln!("\n*** MISSING {}: {e}; the puppy benchmarks are SKIPPED ***\n", path.display());
            None
        }
    }
}

/// The tracks played `times` times in a row.
fn repeated(t: &KeypointTracks, times: usize) -> KeypointTracks {
    let mut r = t.clone();
    r.frames = (0..times).flat_map(|_| t.frames.iter().cloned()).collect();
    r.confidence = None;
    r
}

/// A paragraph of `chars` characters (whole words of a pangram-like text).
fn paragraph(chars: usize) -> String {
    let words = "Wakey animates the outlines of text the way a character in a GIF moves, and keeps every \
                 glyph legible while it bends, squashes and jumps along with the motion of the sticker";
    let mut s = String::new();
    for w in words.split(' ').cycle() {
        if s.len() + w.len() + 1 > chars {
            break;
        }
        if !s.is_empty() {
            s.push(' ');
        }
        s.push_str(w);
    }
    s
}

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
    let robot = akronim("Hello\nrobot");
    case(c, "hello_robot_akronim_8f", &robot, &synth("limbs", 8), 10);
    let uist = akronim("UIST");
    if let Some(p) = puppy() {
        case(c, "uist_akronim_puppy_20f", &uist, &p, 10);
        case(c, "uist_akronim_puppy_200f", &uist, &repeated(&p, 10), 10);
    }
    let para = paragraph(200);
    case(c, "paragraph200_akronim_20f", &akronim(&para), &synth("bend", 20), 10);
    let long = paragraph(400);
    case(c, "paragraph400_akronim_20f", &akronim(&long), &synth("bend", 20), 10);
}

criterion_group!(text, benches);
criterion_main!(text);
