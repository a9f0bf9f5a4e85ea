//! Measures the deformation's quality on the real GIFs in ../shared (skipped when
//! absent): shape distortion, temporal jerk and motion fidelity, per setting.
//! `cargo test -p wakey-pipeline --release --test deformation_quality -- --ignored --nocapture`
//! prints the table of docs/deformation.md.

use std::path::PathBuf;

use wakey::core::deform::line_offsets;
use wakey::core::geometry::GeometryCheck;
use wakey::core::metrics::{flipped_contours, motion_correlation, motion_ratio, shape_distortion, temporal_jerk};
use wakey::core::{DeformParams, KeypointTracks, Outline};
use wakey::motion::{decode_gif, DecodeLimits};
use wakey::render::quality::shape_iou;
use wakey::Job;

fn driving_dir() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/driving");
    p.exists().then_some(p)
}

struct Case {
    name: String,
    text: &'static str,
    outline: Outline,
    tracks: KeypointTracks,
    delays: Vec<u32>,
}

fn cases(texts: &[&'static str], limit: usize, only: &[&str]) -> Vec<Case> {
    let Some(dir) = driving_dir() else { return Vec::new() };
    let mut names: Vec<_> = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()).map(|e| e.path()).collect();
    names.retain(|p| p.extension().is_some_and(|e| e == "gif"));
    names.sort();
    if !only.is_empty() {
        names.retain(|p| only.iter().any(|o| p.file_stem().is_some_and(|s| s == *o)));
    }
    names.truncate(limit);
    let fonts = [wakey::text::bundled::sans()];
    let mut out = Vec::new();
    for path in &names {
        let gif = decode_gif(&std::fs::read(path).unwrap(), &DecodeLimits::default()).unwrap();
        let tracks = Job::new("x").track(&gif, &wakey::Budget::unlimited()).unwrap().0;
        let delays = wakey::pipeline::gif_delays(&gif);
        for &text in texts {
            let outline = Job::new(text).shape(&fonts, &wakey::Budget::unlimited()).unwrap();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            out.push(Case { name, text, outline, tracks: tracks.clone(), delays: delays.clone() });
        }
    }
    out
}

#[derive(Default, Clone, Copy)]
struct Stats {
    distortion: f64,
    worst_distortion: f64,
    jerk: f64,
    ratio: f64,
    corr: f64,
    ms_per_frame: f64,
    /// Share of (frame, contour) pairs that turned inside out or collapsed.
    flipped: f64,
    /// Share of frames with any geometry defect (crossing, flip, collapse).
    invalid: f64,
    /// Glyph IoU against the rest glyph after the best similarity: mean and worst.
    iou: f64,
    worst_iou: f64,
    /// The largest [`line_offsets`] over every glyph and frame, in line heights.
    line_offset: f64,
}

fn run(case: &Case, params: &DeformParams) -> (Stats, Vec<Vec<wakey::core::Point>>) {
    let mut job = Job::new(case.text);
    job.params.deform = *params;
    let t = std::time::Instant::now();
    let d = job
        .deform(&case.outline, &case.tracks, &case.delays, None, &wakey::Budget::unlimited(), &mut |_, _, _| {})
        .unwrap();
    let ms = t.elapsed().as_secs_f64() * 1e3 / case.delays.len() as f64;
    let a = &d.animation;
    if std::env::var("WAKEY_DEBUG_DEFECTS").is_ok() {
        for (f, fd) in d.defects.iter().enumerate().filter(|(_, fd)| !fd.is_empty()) {
            println!("{} {:?} frame {f}: {fd:?} after {} rounds", case.name, case.text, d.guard_rounds);
        }
    }
    let dist: Vec<f64> = a.frames.iter().map(|f| shape_distortion(&a.outline, f)).collect();
    let stats = Stats {
        distortion: dist.iter().sum::<f64>() / dist.len() as f64,
        worst_distortion: dist.iter().copied().fold(0.0, f64::max),
        jerk: temporal_jerk(&a.frames),
        ratio: motion_ratio(&a.outline.points, &a.frames, &d.aligned),
        corr: motion_correlation(&a.outline.points, &a.frames, &d.aligned),
        ms_per_frame: ms,
        flipped: a.frames.iter().map(|f| flipped_contours(&a.outline, f)).sum::<usize>() as f64
            / (a.frames.len() * a.outline.contours.len()) as f64,
        invalid: {
            let check = GeometryCheck::new(&a.outline);
            a.frames.iter().filter(|f| !check.check(f).is_empty()).count() as f64 / a.frames.len() as f64
        },
        iou: 0.0,
        worst_iou: 1.0,
        line_offset: max_line_offset(&a.outline, &a.frames),
    };
    let ious: Vec<f64> = a.frames.iter().flat_map(|f| shape_iou(&a.outline, f)).collect();
    let stats = Stats {
        iou: ious.iter().sum::<f64>() / ious.len().max(1) as f64,
        worst_iou: ious.iter().copied().fold(1.0, f64::min),
        ..stats
    };
    (stats, a.frames.clone())
}

fn mean(v: &[Stats]) -> Stats {
    let n = v.len() as f64;
    let mut s = Stats { worst_iou: 1.0, ..Stats::default() };
    for x in v {
        s.distortion += x.distortion / n;
        s.worst_distortion = s.worst_distortion.max(x.worst_distortion);
        s.jerk += x.jerk / n;
        s.ratio += x.ratio / n;
        s.corr += x.corr / n;
        s.ms_per_frame += x.ms_per_frame / n;
        s.flipped += x.flipped / n;
        s.invalid += x.invalid / n;
        s.iou += x.iou / n;
        s.worst_iou = s.worst_iou.min(x.worst_iou);
        s.line_offset = s.line_offset.max(x.line_offset);
    }
    s
}

fn settings() -> Vec<(String, DeformParams)> {
    let amp: f64 = std::env::var("WAKEY_AMPLITUDE").map_or(1.0, |a| a.parse().unwrap());
    let mut v = vec![("paper".to_string(), DeformParams::paper().with_solve(|s| s.amplitude = amp))];
    let base = DeformParams::default().with_solve(|s| s.amplitude = amp);
    if let Ok(spec) = std::env::var("WAKEY_SETTINGS") {
        // "densify,couple,smoothness[,alpha];..." e.g. "0.1,0,0;0.05,0,1"
        for s in spec.split(';').filter(|s| !s.is_empty()) {
            let f: Vec<&str> = s.split(',').collect();
            let on = |x: &str| Some(x.parse::<f64>().unwrap()).filter(|&x| x != 0.0);
            let mut p = base;
            p.solve.densify = on(f[0]);
            p.solve.couple_glyphs = f[1] == "1";
            p.solve.smoothness = on(f[2]);
            if let Some(a) = f.get(3) {
                p.solve.alpha = a.parse().unwrap();
            }
            if let Some(a) = f.get(4) {
                p.solve.amplitude = a.parse().unwrap();
            }
            v.push((s.to_string(), p));
        }
    } else {
        v.push(("default, guard off".into(), base.without_guards()));
        v.push((
            "default, geometry guard only".into(),
            base.with_guards(|g| (g.max_distortion, g.max_glyph_scale) = (None, None)),
        ));
        v.push(("default, frames one by one (λ = 0)".into(), base.with_solve(|s| s.smoothness = None)));
        v.push(("default".into(), base));
        v.push((
            "default without the line guard (the default before)".into(),
            base.with_guards(|g| g.line.max_offset = None),
        ));
        v.push(("default + turn clamp (15°)".into(), base.with_guards(|g| g.line.max_turn = Some(15.0))));
    }
    // WAKEY_ROWS="default;paper": only these rows.
    if let Ok(rows) = std::env::var("WAKEY_ROWS") {
        let keep: Vec<&str> = rows.split(';').collect();
        v.retain(|(name, _)| keep.contains(&name.as_str()));
    }
    v
}

#[test]
#[ignore = "measurement; prints a table"]
fn measure() {
    let texts: Vec<&'static str> = match std::env::var("WAKEY_TEXTS") {
        Ok(t) => t.split(',').map(|s| &*Box::leak(s.to_string().into_boxed_str())).collect(),
        Err(_) => vec!["UIST", "wakey", "Hello"],
    };
    let all = cases(&texts, 100, &[]);
    if all.is_empty() {
        return;
    }
    println!("{} cases ({} texts)", all.len(), texts.len());
    println!("| setting | distortion mean | worst | flipped % | invalid frames % | glyph IoU mean | worst | jerk | motion ratio | motion corr | max line offset | ms/frame |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut over_lines = Vec::new();
    for (name, p) in settings() {
        let stats: Vec<Stats> = all.iter().map(|c| run(c, &p).0).collect();
        let m = mean(&stats);
        println!(
            "| {name} | {:.4} | {:.4} | {:.2} | {:.2} | {:.4} | {:.3} | {:.3} | {:.4} | {:.4} | {:.3} | {:.2} |",
            m.distortion,
            m.worst_distortion,
            100.0 * m.flipped,
            100.0 * m.invalid,
            m.iou,
            m.worst_iou,
            m.jerk,
            m.ratio,
            m.corr,
            m.line_offset,
            m.ms_per_frame
        );
        let bound = wakey::core::deform::DEFAULT_MAX_GLYPH_OFFSET;
        let over: Vec<String> = all
            .iter()
            .zip(&stats)
            .filter(|(_, s)| s.line_offset > bound + 1e-3)
            .map(|(c, s)| format!("{}-{} {:.3}", c.name, c.text, s.line_offset))
            .collect();
        over_lines.push(format!("{name}: {} runs over {bound} line heights: {}", over.len(), over.join(", ")));
    }
    for l in over_lines {
        println!("{l}");
    }
}

/// The default temporal smoothing must cut jerk by 30 % against the same settings
/// solved frame by frame, and lose at most 5 % of the motion (mean over cases).
#[test]
fn default_smoothing_cuts_jerk_and_keeps_motion() {
    let dir = driving_dir();
    if dir.is_none() {
        eprintln!("skipped: no driving GIFs");
        return;
    }
    let all = cases(&["UIST", "wakey", "Hello"], 100, &["puppy-sticker", "pig-default", "mgif-train-00049"]);
    assert!(!all.is_empty());
    let smooth = DeformParams::default();
    let per_frame = smooth.with_solve(|s| s.smoothness = None);
    let (mut jerk_ratio, mut motion_ratio_drop) = (0.0, 0.0);
    for c in &all {
        let (a, fa) = run(c, &smooth);
        let (b, fb) = run(c, &per_frame);
        jerk_ratio += a.jerk / b.jerk / all.len() as f64;
        motion_ratio_drop += (1.0 - a.ratio / b.ratio) / all.len() as f64;
        // Frame 1 stays the rest shape in relative mode.
        assert_eq!(fa[0].len(), fb[0].len());
        assert!(fa[0].iter().zip(&fb[0]).all(|(p, q)| (*p - *q).hypot() < 1e-6), "{}", c.name);
    }
    assert!(jerk_ratio <= 0.7, "jerk only down to {:.0} %", 100.0 * jerk_ratio);
    assert!(motion_ratio_drop <= 0.05, "motion down by {:.1} %", 100.0 * motion_ratio_drop);
}

/// The largest [`line_offsets`] over every glyph and frame of `frames`.
fn max_line_offset(outline: &Outline, frames: &[Vec<wakey::core::Point>]) -> f64 {
    frames.iter().flat_map(|f| line_offsets(outline, f)).flatten().fold(0.0, f64::max)
}

/// Issue #16's case: "Hello\nrobot" in Akronim on the walking robot (8 frames of the
/// synthetic `limbs` character, key points tracked as the web app tracks them, as the
/// server's preview benchmark does). The issue saw the second "o" of "robot" drop about
/// 0.3 line heights below its word on frame 4; by default every glyph stays within 0.15
/// line heights of its line (with today's tracker and solve the case stays within 0.08
/// without the line guard too, so `crates/core/tests/line_guard.rs` has the cases that
/// leave it).
#[test]
fn hello_robot_in_akronim_on_the_walking_robot_stays_on_its_lines() {
    let s = wakey_synth::family("limbs").expect("synthetic family");
    let n = s.frames.len();
    let picked: Vec<_> = (0..8).map(|i| &s.frames[i * n / 8]).collect();
    let rgba: Vec<wakey::render::Rgba> =
        picked.iter().map(|f| wakey::render::Rgba { width: s.width, height: s.height, data: f.rgba.clone() }).collect();
    let delays: Vec<u32> = picked.iter().map(|f| f.delay_ms).collect();
    let bytes = wakey::render::encode_gif(&rgba, &delays, &Default::default()).expect("GIF");
    let gif = decode_gif(&bytes, &DecodeLimits::default()).expect("decode");
    let tracks = Job::new("x").track(&gif, &wakey::Budget::unlimited()).expect("track").0;
    let delays = wakey::pipeline::gif_delays(&gif);
    let text = "Hello\nrobot";
    let outline = Job::new(text).shape(&[wakey::text::bundled::akronim()], &wakey::Budget::unlimited()).expect("shape");
    let case = Case { name: "robot".into(), text, outline, tracks, delays };
    let (_, frames) = run(&case, &DeformParams::default());
    let guarded = max_line_offset(&case.outline, &frames);
    let off = DeformParams::default().with_guards(|g| g.line.max_offset = None);
    let (_, frames) = run(&case, &off);
    let unguarded = max_line_offset(&case.outline, &frames);
    eprintln!("worst line offset: {unguarded:.3} line heights without the line guard, {guarded:.3} with it");
    assert!(guarded <= 0.15 + 1e-3, "a glyph is {guarded:.3} line heights off its line");
}
