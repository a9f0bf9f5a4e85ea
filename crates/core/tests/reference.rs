//! Reference deformations: a stored set of expected results, as resvg's reference tests
//! keep expected renderings. Each case is a text set in a bundled font, a deterministic
//! motion (the ground-truth body points of a `wakey-synth` character, or FOMM key points
//! from `../shared` when present) and settings; `tests/reference/<case>.txt` holds every
//! control point of every frame as its displacement from the rest shape, in hundredths of
//! a unit, with the guard's round count and the defects left per frame.
//!
//! A case passes when every coordinate is within [`TOLERANCE`] of the stored one and the
//! defect counts match. To re-bless on purpose (after a change that is meant to change
//! results, with the quality figures re-measured):
//!
//! ```text
//! WAKEY_BLESS=1 cargo test -p wakey-core --release --test reference
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod cases;

use wakey_core::{deform, Contour, DeformParams, Deformed, KeypointTracks, Outline, Part, Point, Rect, Verb};

/// Largest difference allowed per coordinate, in layout units (px at 96 px per em).
const TOLERANCE: f64 = 0.02;
/// Stored coordinates are multiples of this.
const QUANTUM: f64 = 0.01;

#[derive(Clone, Copy)]
enum Motion {
    /// A `wakey-synth` family, every third of its 24 frames.
    Synth(&'static str),
    /// FOMM key points of the puppy sticker (20 frames), read from `../shared`.
    Puppy,
}

struct Case {
    name: &'static str,
    font: &'static str,
    text: &'static str,
    motion: Motion,
    params: DeformParams,
}

const PARAGRAPH: &str = "Kinetic type moves as the character moves, and stays legible.";

fn settings() -> Vec<(&'static str, DeformParams)> {
    let d = DeformParams::default();
    vec![
        ("default", d),
        ("paper", DeformParams::paper()),
        ("noguard", d.without_guards()),
        ("lambda0", d.with_solve(|s| s.smoothness = None)),
        ("coupled", d.with_solve(|s| s.couple_glyphs = true)),
        ("nodistortion", d.with_guards(|g| g.max_distortion = None)),
        ("noscale", d.with_guards(|g| g.max_glyph_scale = None)),
        ("nogap", d.with_guards(|g| g.min_glyph_gap = None)),
        ("nolean", d.with_guards(|g| g.max_glyph_lean = None)),
        ("lineclamp", d.with_guards(|g| (g.line.max_offset, g.line.max_turn) = (Some(0.06), Some(12.0)))),
        ("densify", d.with_solve(|s| s.densify = Some(0.05))),
        ("e15", d.with_solve(|s| s.e = 1.5)),
        ("absolute", d.with_solve(|s| (s.mode, s.amplitude) = (wakey_core::MotionMode::Absolute, 1.5))),
    ]
}

fn cases() -> Vec<Case> {
    let mut cases = Vec::new();
    // Every setting on one word in the paper's study font.
    let names: Vec<&'static str> = settings().iter().map(|s| s.0).collect();
    for (i, (setting, params)) in settings().into_iter().enumerate() {
        let _ = names[i];
        cases.push(Case {
            name: leak(format!("akronim-uist-jump-{setting}")),
            font: "akronim",
            text: "UIST",
            motion: Motion::Synth("jump"),
            params,
        });
    }
    let d = DeformParams::default();
    // Fonts, texts and motions at the defaults.
    for (font, text, tname, motion) in [
        ("inter", "Hello", "hello", "bend"),
        ("inter", "Hello\nrobot", "hellorobot", "squash"),
        ("akronim", "Hello\nrobot", "hellorobot", "limbs"),
        ("akronim", "Hello\nrobot", "hellorobot", "jump"),
        ("noto-sans", "Wakey wakey", "wakey", "rotate"),
        ("noto-sans", PARAGRAPH, "paragraph", "bend"),
        ("inter", PARAGRAPH, "paragraph", "squash"),
        ("akronim", "rn ill ooo", "rnillooo", "scale"),
    ] {
        cases.push(Case {
            name: leak(format!("{font}-{tname}-{motion}-default")),
            font,
            text,
            motion: Motion::Synth(motion),
            params: d,
        });
    }
    cases.push(Case {
        name: "akronim-hellorobot-limbs-paper",
        font: "akronim",
        text: "Hello\nrobot",
        motion: Motion::Synth("limbs"),
        params: DeformParams::paper(),
    });
    cases.push(Case {
        name: "inter-paragraph-squash-noguard",
        font: "inter",
        text: PARAGRAPH,
        motion: Motion::Synth("squash"),
        params: d.without_guards(),
    });
    // Shapes without text (as an SVG's paths) and a word-cloud-like stack of words.
    cases.push(Case {
        name: "shapes-rings-bend-default",
        font: "",
        text: "rings",
        motion: Motion::Synth("bend"),
        params: d,
    });
    cases.push(Case {
        name: "shapes-degenerate-jump-default",
        font: "",
        text: "degenerate",
        motion: Motion::Synth("jump"),
        params: d,
    });
    cases.push(Case {
        name: "cloud-words-squash-default",
        font: "",
        text: "cloud",
        motion: Motion::Synth("squash"),
        params: d,
    });
    for (setting, params) in [("default", d), ("paper", DeformParams::paper())] {
        cases.push(Case {
            name: leak(format!("akronim-uist-puppy-{setting}")),
            font: "akronim",
            text: "UIST",
            motion: Motion::Puppy,
            params,
        });
    }
    cases
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn outline_of(case: &Case) -> Outline {
    match case.font {
        "" => match case.text {
            "rings" => rings(),
            "degenerate" => degenerate(),
            "cloud" => cloud(),
            other => panic!("no shape set {other}"),
        },
        font => cases::layout(font, case.text),
    }
}

/// Three rings with holes and a triangle, as an SVG's paths (no text, so on no line).
fn rings() -> Outline {
    let mut o = Outline { layout_box: Rect::new(0.0, 0.0, 300.0, 120.0), ..Outline::default() };
    for g in 0..3u32 {
        let cx = 50.0 + 100.0 * g as f64;
        for (r, n) in [(40.0, 16usize), (18.0, 10usize)] {
            let first = o.points.len() as u32;
            let mut verbs = vec![Verb::Move];
            for i in 0..n {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                o.points.push(Point::new(cx + r * t.cos(), 60.0 + r * t.sin()));
                if i > 0 {
                    verbs.push(Verb::Line);
                }
            }
            verbs.push(Verb::Close);
            o.contours.push(Contour { part: g, verbs, first_point: first, point_count: n as u32 });
        }
        o.parts.push(Part::default());
    }
    let first = o.points.len() as u32;
    o.points.extend([Point::new(10.0, 110.0), Point::new(290.0, 110.0), Point::new(150.0, 100.0)]);
    o.contours.push(Contour {
        part: 3,
        verbs: vec![Verb::Move, Verb::Line, Verb::Line, Verb::Close],
        first_point: first,
        point_count: 3,
    });
    o.parts.push(Part::default());
    o
}

/// Letters with degenerate contours: a zero-area sliver, a contour of one repeated
/// point, coincident points along a square, and a one-point part.
fn degenerate() -> Outline {
    let mut o = Outline { layout_box: Rect::new(0.0, 0.0, 200.0, 100.0), ..Outline::default() };
    let add = |o: &mut Outline, part: u32, pts: &[Point]| {
        let first = o.points.len() as u32;
        o.points.extend_from_slice(pts);
        let mut verbs = vec![Verb::Move];
        verbs.extend(std::iter::repeat_n(Verb::Line, pts.len() - 1));
        verbs.push(Verb::Close);
        o.contours.push(Contour { part, verbs, first_point: first, point_count: pts.len() as u32 });
    };
    let p = Point::new;
    add(&mut o, 0, &[p(10.0, 20.0), p(40.0, 20.0), p(40.0, 80.0), p(10.0, 80.0)]);
    add(&mut o, 1, &[p(60.0, 20.0), p(90.0, 50.0), p(120.0, 80.0)]);
    add(&mut o, 2, &[p(130.0, 50.0); 4]);
    add(&mut o, 3, &[p(140.0, 20.0), p(140.0, 20.0), p(170.0, 20.0), p(170.0, 80.0), p(170.0, 80.0), p(140.0, 80.0)]);
    add(&mut o, 4, &[p(190.0, 50.0)]);
    for _ in 0..5 {
        o.parts.push(Part { text: "x".into(), ..Part::default() });
    }
    o
}

/// Words of different sizes stacked on one layout line, as the word cloud lays them out.
fn cloud() -> Outline {
    let fonts = wakey_text::bundled::with_fallback(wakey_text::bundled::sans());
    let mut all = Outline::default();
    for (i, (word, size, dx, dy)) in [
        ("wakey", 72.0, 0.0, 0.0),
        ("text", 40.0, 30.0, 80.0),
        ("moves", 52.0, 180.0, 70.0),
        ("gif", 30.0, 260.0, 10.0),
    ]
    .into_iter()
    .enumerate()
    {
        let opts = wakey_text::LayoutOptions { size, ..Default::default() };
        cases::stack(&mut all, wakey_text::layout(word, &fonts, &opts).unwrap(), dx, dy, 100 * i as u32);
    }
    all
}

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/reference")
}

fn tracks_of(motion: Motion) -> Option<(KeypointTracks, Vec<u32>)> {
    match motion {
        Motion::Synth(name) => {
            let gif = wakey_synth::family(name).expect("synth family");
            let frames: Vec<Vec<Point>> =
                gif.truth.iter().step_by(3).map(|f| f.iter().map(|&(x, y)| Point::new(x, y)).collect()).collect();
            let delays = vec![240; frames.len()];
            let tracks =
                KeypointTracks { width: gif.width, height: gif.height, frames, confidence: None, subject: None };
            Some((tracks, delays))
        }
        Motion::Puppy => {
            let path = shared().join("puppy-sticker.fomm-driving-keypoints.json");
            let text = std::fs::read_to_string(&path).ok()?;
            let tracks = KeypointTracks::from_json(&text, Some((256, 256))).expect("puppy key points");
            let delays = vec![100; tracks.frame_count()];
            Some((tracks, delays))
        }
    }
}

/// An FNV-1a hash of the case's input outline and key points, so that a changed input
/// (a font or shaping change elsewhere) is told apart from a changed deformation.
fn input_hash(outline: &Outline, tracks: &KeypointTracks) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100_0000_01b3);
        }
    };
    for p in &outline.points {
        eat(p.x);
        eat(p.y);
    }
    for c in &outline.contours {
        eat(c.part as f64);
        eat(c.point_count as f64);
    }
    for f in &tracks.frames {
        for p in f {
            eat(p.x);
            eat(p.y);
        }
    }
    h
}

/// The stored form: a header line, then per frame its defect count and the quantised
/// displacements x0 y0 x1 y1 ...
fn encode(outline: &Outline, d: &Deformed, hash: u64) -> String {
    let mut s = String::new();
    let rest = &d.animation.outline.points;
    writeln!(
        s,
        "wakey-reference v1 points {} frames {} rounds {} input {hash:016x}",
        rest.len(),
        d.animation.frames.len(),
        d.guard_rounds
    )
    .unwrap();
    let _ = outline;
    for (frame, defects) in d.animation.frames.iter().zip(&d.defects) {
        write!(s, "{}", defects.len()).unwrap();
        for (p, r) in frame.iter().zip(rest) {
            let q = |v: f64| (v / QUANTUM).round() as i64;
            write!(s, " {} {}", q(p.x - r.x), q(p.y - r.y)).unwrap();
        }
        s.push('\n');
    }
    s
}

struct Stored {
    points: usize,
    rounds: usize,
    input: String,
    frames: Vec<(usize, Vec<f64>)>,
}

fn decode(text: &str) -> Stored {
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().expect("header").split_whitespace().collect();
    assert_eq!(&head[..2], ["wakey-reference", "v1"], "not a reference file");
    let field = |name: &str| head[head.iter().position(|w| *w == name).expect(name) + 1];
    let frames = lines
        .map(|l| {
            let mut it = l.split_whitespace();
            let defects = it.next().unwrap().parse().unwrap();
            (defects, it.map(|v| v.parse::<i64>().unwrap() as f64 * QUANTUM).collect())
        })
        .collect();
    Stored {
        points: field("points").parse().unwrap(),
        rounds: field("rounds").parse().unwrap(),
        input: field("input").to_string(),
        frames,
    }
}

#[test]
fn deformations_match_the_reference_set() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference");
    let bless = std::env::var_os("WAKEY_BLESS").is_some();
    let mut failures = Vec::new();
    let mut checked = 0;
    for case in cases() {
        let Some((tracks, delays)) = tracks_of(case.motion) else {
            eprintln!(
                "\n*** SKIPPED reference case {}: {} is missing ***\n",
                case.name,
                shared().join("puppy-sticker.fomm-driving-keypoints.json").display()
            );
            continue;
        };
        let outline = outline_of(&case);
        let hash = input_hash(&outline, &tracks);
        let d = deform(&outline, &tracks, &delays, &case.params, None, &mut |_, _| {})
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let path = dir.join(format!("{}.txt", case.name));
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, encode(&outline, &d, hash)).unwrap();
            eprintln!("blessed {}", path.display());
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|_| panic!("{} is missing: bless it with WAKEY_BLESS=1", path.display()));
        let stored = decode(&text);
        checked += 1;
        if stored.input != format!("{hash:016x}") {
            failures.push(format!("{}: the input changed (font, layout or motion), not the deformation", case.name));
            continue;
        }
        let rest = &d.animation.outline.points;
        if stored.points != rest.len() || stored.frames.len() != d.animation.frames.len() {
            failures.push(format!(
                "{}: {} points × {} frames, stored {} × {}",
                case.name,
                rest.len(),
                d.animation.frames.len(),
                stored.points,
                stored.frames.len()
            ));
            continue;
        }
        let mut worst = (0.0f64, 0usize, 0usize);
        for (f, ((defects, coords), frame)) in stored.frames.iter().zip(&d.animation.frames).enumerate() {
            if *defects != d.defects[f].len() {
                failures.push(format!("{}: frame {f} has {} defects, stored {defects}", case.name, d.defects[f].len()));
            }
            for (j, (p, r)) in frame.iter().zip(rest).enumerate() {
                let err = ((p.x - r.x) - coords[2 * j]).abs().max(((p.y - r.y) - coords[2 * j + 1]).abs());
                if err > worst.0 {
                    worst = (err, f, j);
                }
            }
        }
        if std::env::var_os("WAKEY_REFERENCE_VERBOSE").is_some() {
            eprintln!(
                "{}: worst {:.4} (point {} on frame {}), {} guard rounds",
                case.name, worst.0, worst.2, worst.1, d.guard_rounds
            );
        }
        if worst.0 > TOLERANCE {
            failures.push(format!("{}: point {} on frame {} is {:.3} off", case.name, worst.2, worst.1, worst.0));
        }
        if stored.rounds != d.guard_rounds {
            eprintln!(
                "note: {}: {} guard rounds, stored {} (results within tolerance)",
                case.name, d.guard_rounds, stored.rounds
            );
        }
    }
    assert!(failures.is_empty(), "{} of {checked} reference cases differ:\n{}", failures.len(), failures.join("\n"));
    if !bless {
        assert!(checked >= 20, "only {checked} reference cases ran");
    }
}
