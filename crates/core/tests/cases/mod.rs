//! The named text cases that the benchmarks (`benches/text.rs`), `examples/deform_case.rs`
//! (CPU comparisons, profiles, memory) and the tests share, written once so that the
//! criterion figures and the CPU comparisons time the same inputs.
//!
//! Included with `#[path = "../tests/cases/mod.rs"] mod cases;` (benches, examples) or
//! `mod cases;` (tests). Each includer uses a part of it.
#![allow(dead_code, reason = "each bench, example and test uses a part of the cases")]

use std::path::{Path, PathBuf};

use wakey_core::{KeypointTracks, Outline};

/// Every case [`case`] knows, in the order the docs list them.
pub const NAMES: [&str; 7] = ["hello_robot", "uist", "uist_bend", "uist200", "paragraph200", "paragraph400", "cloud"];

/// Why a case could not be made.
#[derive(Debug)]
pub enum CaseError {
    /// No case of that name.
    Unknown(String),
    /// The case reads data from `../shared` that is not there.
    Missing(PathBuf, std::io::Error),
}

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CaseError::Unknown(n) => write!(f, "unknown case {n}: one of {}", NAMES.join(", ")),
            CaseError::Missing(p, e) => write!(f, "{}: {e}", p.display()),
        }
    }
}

/// The case `name`: its outline and key points (one delay of 100 ms a frame goes with them).
///
/// - `hello_robot`: "Hello\nrobot" in Akronim, 8 frames of the synthetic "limbs" loop;
/// - `uist`, `uist200`: "UIST" in Akronim on the 20-frame puppy sticker (FOMM key points
///   from `../shared`), once or ten times in a row;
/// - `uist_bend`: "UIST" on 20 frames of the "bend" loop (the server bench's drag);
/// - `paragraph200`, `paragraph400`: [`paragraph`] of 200 or 400 characters in Akronim on
///   20 frames of "bend";
/// - `cloud`: [`cloud`] of 200 words on 72 frames ("limbs" three times).
pub fn case(name: &str) -> Result<(Outline, KeypointTracks), CaseError> {
    Ok(match name {
        "hello_robot" => (akronim("Hello\nrobot"), synth("limbs", 8)),
        "uist" => (akronim("UIST"), puppy()?),
        "uist200" => (akronim("UIST"), repeated(&puppy()?, 10)),
        "uist_bend" => (akronim("UIST"), synth("bend", 20)),
        "paragraph200" => (akronim(&paragraph(200)), synth("bend", 20)),
        "paragraph400" => (akronim(&paragraph(400)), synth("bend", 20)),
        "cloud" => (cloud(200), repeated(&synth("limbs", 24), 3)),
        other => return Err(CaseError::Unknown(other.to_string())),
    })
}

/// `text` in the bundled font `font` (with the fallback), default layout.
pub fn layout(font: &str, text: &str) -> Outline {
    let f = wakey_text::bundled::by_name(font).expect("bundled font");
    wakey_text::layout(text, &wakey_text::bundled::with_fallback(f), &wakey_text::LayoutOptions::default())
        .expect("layout")
}

/// `text` in Akronim, the paper's study font.
pub fn akronim(text: &str) -> Outline {
    layout("akronim", text)
}

/// `frames` frames of a `wakey-synth` loop's ground-truth points, evenly picked.
pub fn synth(name: &str, frames: usize) -> KeypointTracks {
    let gif = wakey_synth::family(name).expect("synth family");
    KeypointTracks {
        width: gif.width,
        height: gif.height,
        frames: gif.truth_points(frames),
        confidence: None,
        subject: None,
    }
}

/// Where the puppy sticker's FOMM key points are.
pub fn puppy_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/reference/puppy-sticker.fomm-driving-keypoints.json")
}

/// The puppy sticker's 20 frames of FOMM key points, from `../shared`.
pub fn puppy() -> Result<KeypointTracks, CaseError> {
    let path = puppy_path();
    let text = std::fs::read_to_string(&path).map_err(|e| CaseError::Missing(path, e))?;
    Ok(KeypointTracks::from_json(&text, Some((256, 256))).expect("puppy key points"))
}

/// The tracks played `times` times in a row (without confidences).
pub fn repeated(t: &KeypointTracks, times: usize) -> KeypointTracks {
    let mut r = t.clone();
    r.frames = (0..times).flat_map(|_| t.frames.iter().cloned()).collect();
    r.confidence = None;
    r
}

/// A paragraph of at most `chars` characters (whole words of a text about Wakey).
pub fn paragraph(chars: usize) -> String {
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

/// Appends `word` to `all` moved by (`dx`, `dy`), its glyph clusters offset by `cluster`
/// so that each word keeps its own (as the word cloud stacks its words).
pub fn stack(all: &mut Outline, mut word: Outline, dx: f64, dy: f64, cluster: u32) {
    word.translate(wakey_core::Vec2::new(dx, dy));
    let (np, nparts) = (all.points.len() as u32, all.parts.len() as u32);
    all.layout_box = if all.parts.is_empty() { word.layout_box } else { all.layout_box.union(word.layout_box) };
    all.points.extend(word.points);
    for mut c in word.contours {
        c.part += nparts;
        c.first_point += np;
        all.contours.push(c);
    }
    all.parts.extend(word.parts.into_iter().map(|mut p| {
        p.cluster += cluster;
        p
    }));
}

/// A stacked word cloud of `words` words in the bundled sans font, sizes 18–72 px by a
/// made-up weight, packed in rows 1,600 units wide (each word its own one-line layout, as
/// clouds are).
pub fn cloud(words: usize) -> Outline {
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
        let w = wakey_text::layout(word, &fonts, &opts).expect("layout");
        let b = w.layout_box;
        if x + b.width() > 1600.0 && x > 0.0 {
            x = 0.0;
            y += row_h + 8.0;
            row_h = 0.0;
        }
        stack(&mut all, w, x - b.x0, y - b.y0, 1000 * i as u32);
        x += b.width() + 12.0;
        row_h = row_h.max(b.height());
    }
    all
}
