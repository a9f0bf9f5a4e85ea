//! Fuzz targets for Wakey as plain functions on bytes.
//!
//! Each function takes arbitrary bytes, runs one real library path end to end (the one the
//! CLI and the server use) and must never panic: bad input ends in an `Err` that is dropped.
//! cargo-fuzz (`fuzz/fuzz_targets/*.rs`) calls them, and so do the replay tests
//! (`tests/replay.rs`), which run every seed and every kept crash under `cargo test`.
//!
//! Limits are small on purpose so that one input runs in well under a second: the fuzzer
//! looks for panics and hangs, not for the cost of big inputs (that is what the limits are
//! for, and they are tested elsewhere).
//!
//! A target returns nothing; it panics only when a library path breaks one of its
//! promises (a decoded frame that is not a full canvas, an outline that fails
//! `validate`, a non-finite point), so "it returned" is the test:
//!
//! ```
//! use wakey_harness::{gif_track, svg, TARGETS};
//!
//! assert_eq!(TARGETS.map(|(name, _)| name), ["gif_track", "font_shape", "json", "svg"]);
//! // Bytes that are no GIF, font, JSON or SVG end in an `Err` inside, not a panic.
//! for (_, target) in TARGETS {
//!     target(b"\x01\xff not any input format");
//! }
//! // Real inputs run the whole path: decode, track and deform; parse an SVG path.
//! gif_track(&wakey_synth::bad::small_gif(4));
//! svg(br#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"><path d="M0 0H10V10Z"/></svg>"#);
//! ```

#![warn(missing_docs)]

use std::sync::{Once, OnceLock};

use wakey::core::{Contour, KeypointTracks, Outline, Part, Point, Rect, Verb};
use wakey::motion::{decode_gif, DecodeLimits, DecodedGif, Frame, KeypointSource, Tracker, TrackerParams};
use wakey::render::{render_frame, Canvas};
use wakey::shapes::{svg_outline, SvgOptions};
use wakey::text::Font;
use wakey::{gif_delays, Budget, Limits};
use wakey::{Format, Job, Project};

/// A fuzz target: bytes in, nothing out, never a panic.
pub type Target = fn(&[u8]);

/// The fuzz targets by name, as `fuzz/fuzz_targets/<name>.rs` and `fuzz/seeds/<name>/`.
pub const TARGETS: [(&str, Target); 4] =
    [("gif_track", gif_track), ("font_shape", font_shape), ("json", json), ("svg", svg)];

/// Limits for the GIF target: small screens and few frames keep the tracker cheap.
pub const GIF_LIMITS: DecodeLimits =
    DecodeLimits { max_width: 256, max_height: 256, max_frames: 16, max_total_pixels: 256 * 256 * 8 };

/// GIF bytes → [`decode_gif`] with [`GIF_LIMITS`] → the default model-free [`Tracker`] with a
/// few key points, then the deformation of a tiny outline by the tracks.
pub fn gif_track(data: &[u8]) {
    let Ok(gif) = decode_gif(data, &GIF_LIMITS) else { return };
    assert_decoded(&gif);
    let count = 1 + data.len() % 4;
    let tracker = Tracker::new(TrackerParams { count, ..TrackerParams::default() });
    let Ok(tracks) = tracker.keypoints(&gif) else { return };
    assert!(tracks.frames.len() == gif.frames.len(), "one set of key points per frame");
    let _ = tracks.validate();
    let job = Job::new("A");
    let _ = job.deform(tiny_outline(), &tracks, &gif_delays(&gif), None, &Budget::unlimited(), &mut |_, _, _| {});
}

fn assert_decoded(gif: &DecodedGif) {
    let n = gif.width as usize * gif.height as usize * 4;
    assert!(gif.frames.iter().all(|f| f.rgba.len() == n), "every frame is a full canvas");
}

/// Panics in dependencies that only debug builds have (overflow checks), are harmless in
/// release builds and are fixed upstream but not in the version we use. The text crate
/// catches them anyway; the hook below keeps them from aborting the fuzzer (which would stop
/// at the same one again and again) and from failing the replay test. Anything else still
/// panics loudly.
///
/// - rustybuzz 0.20 `hb/set_digest.rs`: a GSUB/GPOS coverage range whose end is below its
///   start underflows `b - a` (release wraps, which only makes the digest match everything).
///   Fixed in harfrust, rustybuzz's successor: <https://github.com/harfbuzz/harfrust/pull/26>.
pub const KNOWN_UPSTREAM_PANICS: &[(&str, &str)] = &[("rustybuzz", "/src/hb/set_digest.rs")];

fn tolerate_known_upstream_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let known = info.location().is_some_and(|l| {
                KNOWN_UPSTREAM_PANICS.iter().any(|(krate, file)| l.file().contains(krate) && l.file().ends_with(file))
            });
            if !known {
                previous(info);
            }
        }));
    });
}

/// Input layout of [`font_shape`]: `[flags, n, n bytes of text (lossy UTF-8), font bytes...]`.
/// Flag bits add right-to-left text, combining marks, emoji, a second line, letter spacing,
/// the bundled fallback font, and pick the alignment.
pub fn font_shape(data: &[u8]) {
    tolerate_known_upstream_panics();
    let (flags, text_len) = match data {
        [f, n, ..] => (*f, *n as usize),
        _ => return,
    };
    let rest = &data[2..];
    let (picked, font_bytes) = rest.split_at(text_len.min(rest.len()));
    let Ok(font) = Font::from_bytes(font_bytes.to_vec(), 0) else { return };
    let _ = (font.family_name(), font.full_name(), font.units_per_em(), font.has_char('A'));
    let mut text = String::from("Wakey fi ");
    text.push_str(&String::from_utf8_lossy(picked));
    if flags & 1 != 0 {
        text.push_str(" שלום مرحبا");
    }
    if flags & 2 != 0 {
        text.push_str(" e\u{301}a\u{308}\u{323} n\u{303}");
    }
    if flags & 4 != 0 {
        text.push_str(" 😀👍🏽👨‍👩‍👧");
    }
    if flags & 8 != 0 {
        text.push_str("\nline\ttwo\r");
    }
    let mut job = Job::new(&text);
    job.text.size = 24.0;
    if flags & 16 != 0 {
        job.text.letter_spacing = 3.0;
    }
    job.text.align = match (flags >> 6) & 3 {
        0 => wakey::Align::Left,
        1 => wakey::Align::Right,
        _ => wakey::Align::Center,
    };
    let fonts = if flags & 32 != 0 { wakey::text::bundled::with_fallback(font) } else { vec![font] };
    if let Ok(outline) = job.shape(&fonts, &Budget::new(Limits::default(), None)) {
        assert!(outline.validate().is_ok(), "the shaper built a broken outline");
        assert!(outline.points.iter().all(|p| p.x.is_finite() && p.y.is_finite()), "non-finite glyph point");
    }
}

/// The first byte picks the parser: even → key point track JSON (as `--keypoints-file`),
/// driving a tiny outline; odd → a project file (as `wakey render`), rendered and re-run.
pub fn json(data: &[u8]) {
    let Some((&which, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    if which % 2 == 0 {
        keypoint_json(text);
    } else {
        project_json(text);
    }
}

fn keypoint_json(text: &str) {
    const W: u32 = 32;
    const H: u32 = 24;
    let Ok(tracks) = KeypointTracks::from_json(text, Some((W, H))) else { return };
    if tracks.frames.len() > 64 {
        return;
    }
    // A blank GIF of as many frames, as the CLI would have decoded.
    let frame = Frame { rgba: vec![0; (W * H * 4) as usize], delay_ms: 80 };
    let gif = DecodedGif { width: W, height: H, frames: vec![frame; tracks.frames.len()] };
    let Ok(tracks) = wakey::motion::FileKeypoints(tracks).keypoints(&gif) else { return };
    let job = Job::new("A");
    let _ = job.deform(tiny_outline(), &tracks, &gif_delays(&gif), None, &Budget::unlimited(), &mut |_, _, _| {});
}

fn project_json(text: &str) {
    let Ok(project) = Project::from_json(text) else { return };
    let anim = &project.animation;
    // `wakey render`: draw a frame (on a small canvas) and write the SVG.
    if let (Ok(style), Ok(canvas)) =
        (wakey::export::style_of(&project.style), wakey::export::canvas_of(anim, &project.style))
    {
        let small = Canvas::fixed(canvas.width.min(64), canvas.height.min(64), anim, 2.0);
        let _ = render_frame(anim, 0, &style, &small);
    }
    if anim.outline.len() <= 2_000 && anim.frames.len() <= 64 {
        let _ = wakey::export(&project, Format::Svg);
    }
    // The web app's edit: re-run the deformation with the project's own key points.
    let Ok(tracks) = project.tracks() else { return };
    if anim.outline.len() > 500 || tracks.frames.len() > 32 {
        return;
    }
    let job = Job { text: project.text.clone(), params: project.params.clone() };
    let delays = vec![80; tracks.frames.len()];
    let _ = job.deform(&anim.outline, &tracks, &delays, None, &Budget::unlimited(), &mut |_, _, _| {});
}

/// SVG bytes → [`svg_outline`] (the path of `wakey animate --svg`), with a point cap.
pub fn svg(data: &[u8]) {
    let opts = SvgOptions { max_points: 5_000, ..SvgOptions::default() };
    let Ok(shape) = svg_outline(data, &opts) else { return };
    let outline = &shape.outline;
    assert!(outline.validate().is_ok(), "the SVG reader built a broken outline");
    assert!(outline.points.iter().all(|p| p.x.is_finite() && p.y.is_finite()), "non-finite SVG point");
}

/// A square and a triangle: enough for the deformation to have two parts and neighbours.
fn tiny_outline() -> &'static Outline {
    static OUTLINE: OnceLock<Outline> = OnceLock::new();
    OUTLINE.get_or_init(|| {
        let pts = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0), (14.0, 10.0), (24.0, 10.0), (19.0, 0.0)];
        let closed = |n: usize| {
            let mut v = vec![Verb::Move];
            v.extend(std::iter::repeat_n(Verb::Line, n - 1));
            v.push(Verb::Close);
            v
        };
        Outline {
            points: pts.iter().map(|&(x, y)| Point::new(x, y)).collect(),
            contours: vec![
                Contour { part: 0, verbs: closed(4), first_point: 0, point_count: 4 },
                Contour { part: 1, verbs: closed(3), first_point: 4, point_count: 3 },
            ],
            parts: vec![
                Part { text: "A".into(), ..Default::default() },
                Part { text: "B".into(), ..Default::default() },
            ],
            layout_box: Rect::new(0.0, 0.0, 24.0, 10.0),
        }
    })
}
