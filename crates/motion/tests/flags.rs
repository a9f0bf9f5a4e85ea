//! The correction view's guidance, calibrated on synthetic ground truth: the tracker's doubt
//! flags ([`TrackReport::doubts`]) on the 7 families of `wakey-synth`, the 8 truth points
//! tracked from frame 1, scored on every later frame where the point can be seen.
//!
//! A tracked point is **wrong** when it lies more than [`WRONG_PX`] from the truth. Precision:
//! the share of flagged points that are wrong; recall: the share of wrong points flagged.
//! The bar (issue #20): precision ≥ 0.8 at recall ≥ 0.7. The old rule (confidence below 0.5 or
//! a jump) is measured too, for comparison. `cargo test --test flags -- --nocapture` prints
//! the table of docs/motion.md.

use wakey_core::Point;
use wakey_motion::{DecodedGif, Doubt, Frame, TrackReport, Tracker};

/// More than this far from the truth (px, on the 256×256 families) is wrong.
const WRONG_PX: f64 = 3.0;

fn gif_of(s: &wakey_synth::SynthGif) -> DecodedGif {
    DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.iter().map(|f| Frame { rgba: f.rgba.clone(), delay_ms: f.delay_ms }).collect(),
    }
}

#[derive(Default, Clone, Copy)]
struct Count {
    scored: usize,
    wrong: usize,
    flagged: usize,
    hit: usize,
}

impl Count {
    fn add(&mut self, wrong: bool, flagged: bool) {
        self.scored += 1;
        self.wrong += wrong as usize;
        self.flagged += flagged as usize;
        self.hit += (wrong && flagged) as usize;
    }
    fn precision(&self) -> f64 {
        self.hit as f64 / self.flagged.max(1) as f64
    }
    fn recall(&self) -> f64 {
        self.hit as f64 / self.wrong.max(1) as f64
    }
    fn merge(&mut self, o: Count) {
        self.scored += o.scored;
        self.wrong += o.wrong;
        self.flagged += o.flagged;
        self.hit += o.hit;
    }
}

struct Run {
    name: &'static str,
    doubts: Count,
    old: Count,
    reasons: (usize, usize),
}

#[allow(clippy::needless_range_loop, reason = "f and k index four tables at once")]
fn run(name: &'static str) -> Run {
    let s = wakey_synth::family(name).unwrap();
    let init: Vec<Point> = s.truth[0].iter().map(|&(x, y)| Point::new(x, y)).collect();
    let (t, rep): (_, TrackReport) = Tracker::default().track_points(&gif_of(&s), &init).unwrap();
    let conf = t.confidence.as_ref().unwrap();
    assert_eq!(rep.doubts.len(), t.frames.len());
    assert!(rep.doubts[0].iter().all(Option::is_none), "{name}: frame 1 is never doubtful");
    let (mut doubts, mut old, mut reasons) = (Count::default(), Count::default(), (0, 0));
    for f in 1..t.frames.len() {
        for k in 0..init.len() {
            let d = rep.doubts[f][k];
            if !s.visible[f][k] {
                continue;
            }
            match d {
                Some(Doubt::LowConfidence { confidence }) => {
                    assert!(confidence < 0.5 && confidence == conf[f][k], "{name}: the reason carries the confidence");
                    reasons.0 += 1;
                }
                Some(Doubt::Ambiguous { px }) => {
                    assert!(px.is_finite() && px > 0.0, "{name}: ambiguous, {px} px");
                    reasons.1 += 1;
                }
                None => {}
            }
            let (p, q) = (t.frames[f][k], s.truth[f][k]);
            let wrong = (p.x - q.0).hypot(p.y - q.1) > WRONG_PX;
            doubts.add(wrong, d.is_some());
            old.add(wrong, conf[f][k] < 0.5 || rep.jumps[f][k]);
        }
    }
    Run { name, doubts, old, reasons }
}

#[test]
fn doubt_flags_are_mostly_what_is_wrong() {
    let runs: Vec<Run> = wakey_synth::FAMILIES.iter().map(|n| run(n)).collect();
    let (mut all, mut old) = (Count::default(), Count::default());
    println!("| family | scored | wrong (> {WRONG_PX} px) | flagged | of them wrong | low confidence | ambiguous | old rule: flagged, of them wrong |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for r in &runs {
        let d = r.doubts;
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {}, {} |",
            r.name, d.scored, d.wrong, d.flagged, d.hit, r.reasons.0, r.reasons.1, r.old.flagged, r.old.hit
        );
        all.merge(d);
        old.merge(r.old);
    }
    println!(
        "| **all** | {} | {} | {} | {} | | | {}, {} |",
        all.scored, all.wrong, all.flagged, all.hit, old.flagged, old.hit
    );
    println!(
        "\nDoubt flags: precision {:.2}, recall {:.2}. Old rule (confidence < 0.5 or a jump): precision {:.2}, recall {:.2}.",
        all.precision(),
        all.recall(),
        old.precision(),
        old.recall()
    );
    assert!(all.wrong >= 20, "enough wrong points to score ({})", all.wrong);
    assert!(
        all.precision() >= 0.8 && all.recall() >= 0.7,
        "precision {:.2} (bar 0.8), recall {:.2} (bar 0.7)",
        all.precision(),
        all.recall()
    );
    // Smooth translation is tracked well: nothing there is doubtful.
    assert_eq!(runs.iter().find(|r| r.name == "translate").unwrap().doubts.flagged, 0);
}

#[test]
fn doubts_serialise_with_their_reason() {
    let low = serde_json::to_value(Doubt::LowConfidence { confidence: 0.25 }).unwrap();
    assert_eq!(low, serde_json::json!({"reason": "low-confidence", "confidence": 0.25}));
    let amb = serde_json::to_value(Doubt::Ambiguous { px: 6.5 }).unwrap();
    assert_eq!(amb, serde_json::json!({"reason": "ambiguous", "px": 6.5}));
    assert_eq!(Doubt::Ambiguous { px: 1.0 }.reason(), "ambiguous");
}

/// The built-in key points get doubts too, one per point and frame.
#[test]
fn built_in_key_points_have_doubts() {
    let s = wakey_synth::family("limbs").unwrap();
    let (t, rep) = Tracker::default().track_with_report(&gif_of(&s)).unwrap();
    assert_eq!(rep.doubts.len(), t.frames.len());
    assert!(rep.doubts.iter().all(|d| d.len() == t.frames[0].len()));
}
