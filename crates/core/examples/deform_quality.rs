//! Quality of the default `deform()` over a grid of cases (bundled fonts × texts × the
//! `wakey-synth` motions, and the puppy sticker's FOMM key points when `../shared` has
//! them), for comparing two builds of the deformation: per case and on average, temporal
//! jerk, motion kept against the alignment, mean and worst glyph distortion, flipped
//! contours and defects left, guard rounds and time.
//!
//! `cargo build --workspace --release --example deform_quality`, then
//! `target/release/examples/deform_quality [--cases]` (`--cases` prints every case).
use std::path::Path;
use std::time::Instant;

use wakey_core::metrics::{motion_correlation, motion_ratio, shape_distortion, temporal_jerk};
use wakey_core::{deform, DeformParams, KeypointTracks, Outline, Point};

fn layout(font: &str, text: &str) -> Outline {
    let f = wakey_text::bundled::by_name(font).expect("bundled font");
    wakey_text::layout(text, &wakey_text::bundled::with_fallback(f), &wakey_text::LayoutOptions::default())
        .expect("layout")
}

/// Every third frame of a `wakey-synth` loop's ground-truth points.
fn synth(name: &str) -> KeypointTracks {
    let gif = wakey_synth::family(name).expect("synth family");
    let frames = gif.truth.iter().step_by(3).map(|f| f.iter().map(|&(x, y)| Point::new(x, y)).collect()).collect();
    KeypointTracks { width: gif.width, height: gif.height, frames, confidence: None, subject: None }
}

fn puppy() -> Option<KeypointTracks> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/reference/puppy-sticker.fomm-driving-keypoints.json");
    let text = std::fs::read_to_string(path).ok()?;
    KeypointTracks::from_json(&text, Some((256, 256))).ok()
}

fn main() {
    let verbose = std::env::args().any(|a| a == "--cases");
    let mut cases: Vec<(String, Outline, KeypointTracks)> = Vec::new();
    let texts = [("akronim", "UIST"), ("akronim", "Hello\nrobot"), ("inter", "wakey"), ("noto-sans", "Hello")];
    for (font, text) in texts {
        for motion in wakey_synth::FAMILIES {
            cases.push((format!("{font} {text:?} {motion}"), layout(font, text), synth(motion)));
        }
        if let Some(p) = puppy() {
            cases.push((format!("{font} {text:?} puppy"), layout(font, text), p));
        }
    }
    let params = DeformParams::default();
    let (mut jerk, mut kept, mut corr, mut mean_d, mut worst_d) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
    let (mut flipped, mut defects, mut rounds) = (0usize, 0usize, 0usize);
    let mut ms = 0.0;
    for (name, outline, tracks) in &cases {
        let delays = vec![100; tracks.frame_count()];
        let t = Instant::now();
        let d = match deform(outline, tracks, &delays, &params, None, &mut |_, _| {}) {
            Ok(d) => d,
            Err(e) => {
                eprintln!("{name}: {e}");
                std::process::exit(2);
            }
        };
        ms += t.elapsed().as_secs_f64() * 1e3;
        let rest = &d.animation.outline.points;
        let frames = &d.animation.frames;
        let dist: Vec<f64> = frames.iter().map(|f| shape_distortion(&d.animation.outline, f)).collect();
        let j = temporal_jerk(frames);
        let k = motion_ratio(rest, frames, &d.aligned);
        let c = motion_correlation(rest, frames, &d.aligned);
        let md = dist.iter().sum::<f64>() / dist.len() as f64;
        let wd = dist.iter().copied().fold(0.0, f64::max);
        let fl: usize = d.flipped.iter().map(Vec::len).sum();
        let df: usize = d.defects.iter().map(Vec::len).sum();
        if verbose {
            println!(
                "{name}: jerk {j:.4}, motion kept {k:.4}, correlation {c:.4}, distortion mean {md:.4} worst {wd:.4}, \
                 {fl} flipped, {df} defects, {} guard rounds",
                d.guard_rounds
            );
        }
        (jerk, kept, corr, mean_d, worst_d) = (jerk + j, kept + k, corr + c, mean_d + md, worst_d + wd);
        (flipped, defects, rounds) = (flipped + fl, defects + df, rounds + d.guard_rounds);
    }
    let n = cases.len() as f64;
    println!(
        "{} cases: mean jerk {:.4}, mean motion kept {:.4}, mean correlation {:.4}, mean distortion {:.4}, \
         mean worst-frame distortion {:.4}, {flipped} flipped contours, {defects} defects left, {rounds} guard rounds, \
         {ms:.0} ms in all",
        cases.len(),
        jerk / n,
        kept / n,
        corr / n,
        mean_d / n,
        worst_d / n
    );
}
