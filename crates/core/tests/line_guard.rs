//! The default line guard (issue #16, requirement 5): with the default settings, every glyph
//! of a two-line text stays within [`BOUND`] line heights of its word's line on every frame,
//! measured by [`wakey_core::deform::line_offsets`].

mod cases;

use cases::{layout, synth};
use wakey_core::deform::line_offsets;
use wakey_core::{deform, DeformParams, KeypointTracks, Outline};

/// The bound of requirement 5, in line heights.
const BOUND: f64 = 0.15;
/// The measure fits every glyph again, where the guard keeps its fits exact: rounding.
const SLACK: f64 = 1e-3;

/// The largest line offset over every glyph and frame of `outline` deformed by `tracks`
/// with `params`: (offset, frame, part).
fn worst_offset(outline: &Outline, tracks: &KeypointTracks, params: &DeformParams) -> (f64, usize, usize) {
    let delays = vec![100; tracks.frame_count()];
    let d = deform(outline, tracks, &delays, params, None, &mut |_, _| {}).expect("deform");
    let mut worst = (0.0, 0, 0);
    for (f, frame) in d.animation.frames.iter().enumerate() {
        for (p, o) in line_offsets(&d.animation.outline, frame).into_iter().enumerate() {
            if let Some(o) = o {
                if o > worst.0 {
                    worst = (o, f, p);
                }
            }
        }
    }
    worst
}

/// Two-line texts in three bundled fonts (Akronim's "Hello\nrobot" is the case, on
/// the walking robot: the `limbs` character) on every synthetic motion, 8 frames each: by
/// default every glyph stays within the bound. Without the line guard (the default before)
/// Inter's "Hello\nrobot" left it by up to 0.32 line heights on `scale` and 0.30 on
/// `rotate`; that some case still leaves it is checked too, so the test can fail.
#[test]
fn two_line_texts_stay_on_their_lines() {
    let unguarded = DeformParams::default().with_guards(|g| g.line.max_offset = None);
    let mut failures = Vec::new();
    let mut worst_unguarded: f64 = 0.0;
    for (font, text) in [("akronim", "Hello\nrobot"), ("inter", "Hello\nrobot"), ("noto-sans", "Wakey\nwakey")] {
        let outline = layout(font, text);
        for motion in wakey_synth::FAMILIES {
            let tracks = synth(motion, 8);
            let (off, f, p) = worst_offset(&outline, &tracks, &DeformParams::default());
            let before = worst_offset(&outline, &tracks, &unguarded).0;
            eprintln!(
                "{font} {text:?} on {motion}: glyph {p} {off:.3} line heights off on frame {} ({before:.3} without the line guard)",
                f + 1
            );
            if off > BOUND + SLACK {
                failures.push(format!("{font} {text:?} on {motion}: glyph {p} {off:.3} off on frame {}", f + 1));
            }
            worst_unguarded = worst_unguarded.max(before);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        worst_unguarded > BOUND + 0.1,
        "without the line guard the worst is {worst_unguarded:.3}: no case tests it"
    );
}
