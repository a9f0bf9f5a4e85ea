//! Runs one default `deform()` case of the text benchmark and prints its time, guard
//! rounds and defects left; for `/usr/bin/time -v` (memory) and profilers.
//!
//! `cargo build --workspace --release --example deform_case`, then
//! `target/release/examples/deform_case hello_robot|uist|uist_bend|uist200|paragraph200|paragraph400|cloud [runs] [edit|edit-uncached]`
//! (cloud: 200 words stacked in rows, sans, 72 frames). With `edit`, each run first moves key
//! point 0 of the middle frame by 1–5 units (as a drag in the web app does) and deforms
//! through a [`SolverCache`] that one deformation of the unedited tracks filled; at the end
//! it prints the largest distance between the last cached result and an uncached one.
//! `edit-uncached` runs the same edits without the cache.
use std::path::Path;
use std::time::Instant;

use wakey_core::deform::{deform_cached, SolverCache};
use wakey_core::{deform, DeformParams, KeypointTracks, Outline};

fn akronim(text: &str) -> Outline {
    let fonts = wakey_text::bundled::with_fallback(wakey_text::bundled::akronim());
    wakey_text::layout(text, &fonts, &wakey_text::LayoutOptions::default()).expect("layout")
}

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

fn puppy(times: usize) -> KeypointTracks {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/reference/puppy-sticker.fomm-driving-keypoints.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| fail(&format!("{}: {e}", path.display())));
    let t = KeypointTracks::from_json(&text, Some((256, 256))).unwrap_or_else(|e| fail(&e.to_string()));
    let mut r = t.clone();
    r.frames = (0..times).flat_map(|_| t.frames.iter().cloned()).collect();
    r.confidence = None;
    r
}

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

/// A stacked word cloud of `words` words in the bundled sans font, sizes 18–72 px by a
/// made-up weight, packed in rows (each word its own one-line layout, as clouds are).
fn cloud(words: usize) -> Outline {
    let fonts = wakey_text::bundled::with_fallback(wakey_text::bundled::sans());
    let list = [
        "wakey", "text", "moves", "gif", "sticker", "glyph", "motion", "bend", "jump", "squash", "legible", "outline",
        "robot", "puppy", "kinetic", "type", "cloud", "word", "frame", "loop",
    ];
    let mut all = Outline::default();
    let (mut x, mut y, mut row_h) = (0.0, 0.0, 0.0f64);
    for i in 0..words {
        let word = list[i % list.len()];
        let size = 18.0 + 54.0 * (((i * 7919) % 101) as f64 / 100.0).powi(2);
        let opts = wakey_text::LayoutOptions { size, ..Default::default() };
        let mut w = wakey_text::layout(word, &fonts, &opts).expect("layout");
        let b = w.layout_box;
        if x + b.width() > 1600.0 && x > 0.0 {
            x = 0.0;
            y += row_h + 8.0;
            row_h = 0.0;
        }
        w.translate(wakey_core::Vec2::new(x - b.x0, y - b.y0));
        x += b.width() + 12.0;
        row_h = row_h.max(b.height());
        let (np, nparts) = (all.points.len() as u32, all.parts.len() as u32);
        all.points.extend(w.points);
        for mut c in w.contours {
            c.part += nparts;
            c.first_point += np;
            all.contours.push(c);
        }
        all.parts.extend(w.parts.into_iter().map(|mut p| {
            p.cluster += 1000 * i as u32;
            p
        }));
        all.layout_box = if i == 0 { w.layout_box } else { all.layout_box.union(w.layout_box) };
    }
    all
}

fn fail(message: &str) -> ! {
    eprintln!("deform_case: {message}");
    std::process::exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("hello_robot", |s| s.as_str());
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let (outline, tracks) = match name {
        "hello_robot" => (akronim("Hello\nrobot"), synth("limbs", 8)),
        "uist" => (akronim("UIST"), puppy(1)),
        "uist200" => (akronim("UIST"), puppy(10)),
        // The server bench's drag: "UIST" on the 20-frame "bend" loop.
        "uist_bend" => (akronim("UIST"), synth("bend", 20)),
        "paragraph200" => (akronim(&paragraph(200)), synth("bend", 20)),
        "paragraph400" => (akronim(&paragraph(400)), synth("bend", 20)),
        // 200 words on 72 frames (the "limbs" loop three times).
        "cloud" => {
            let mut t = synth("limbs", 24);
            t.frames = (0..3).flat_map(|_| t.frames.clone()).collect();
            (cloud(200), t)
        }
        other => fail(&format!(
            "unknown case {other}: hello_robot, uist, uist_bend, uist200, paragraph200, paragraph400 or cloud"
        )),
    };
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
