//! End-to-end runs of the pipeline on real GIFs from ../shared (skipped when absent).

use std::path::PathBuf;

use wakey::core::{KeypointTracks, Outline};
use wakey::motion::{decode_gif, DecodeLimits};
use wakey::text::Font;
use wakey::{export, Budget, Format, Job, Motion, Project, RunOptions, Settings, Source};

/// The whole pipeline for a job, unlimited.
fn run(
    job: &Job,
    gif: &wakey::motion::DecodedGif,
    fonts: &[Font],
    kp: Option<KeypointTracks>,
) -> Result<Project, wakey::Error> {
    let settings = Settings { text: job.text.clone(), params: job.params.clone(), ..Settings::default() };
    let source = Source::Text { fonts: fonts.to_vec(), font: wakey::FontRef::bundled("inter", "Inter".into()) };
    let motion = kp.map_or(Motion::Tracker, Motion::Keypoints);
    let opts = RunOptions { budget: Budget::unlimited(), ..RunOptions::default() };
    Ok(wakey::generate(&source, motion, &settings, gif, opts)?.project)
}

fn shared(rel: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared").join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipped: {} is not there", p.display());
        None
    }
}

fn max_shift(a: &[wakey::core::Point], b: &[wakey::core::Point]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (*p - *q).hypot()).fold(0.0, f64::max)
}

#[test]
fn puppy_uist_has_every_frame_moving_from_the_rest_shape() {
    let Some(path) = shared("data/driving/puppy-sticker.gif") else { return };
    let gif = decode_gif(&std::fs::read(path).unwrap(), &DecodeLimits::default()).unwrap();
    assert_eq!(gif.frames.len(), 20);
    let job = Job::new("UIST");
    let fonts = [wakey::text::bundled::sans()];
    let result = run(&job, &gif, &fonts, None).unwrap();
    let anim = &result.animation;
    assert_eq!(anim.frame_count(), 20);
    assert_eq!(anim.delays_ms.len(), 20);
    // Frame 1 is the rest shape.
    assert!(max_shift(&anim.frames[0], &anim.outline.points) < 1e-6);
    // The frames move, and not all alike.
    let shifts: Vec<f64> = anim.frames.iter().map(|f| max_shift(f, &anim.outline.points)).collect();
    assert!(shifts.iter().skip(1).any(|&s| s > 2.0), "the text hardly moves: {shifts:?}");
    let distinct = anim.frames.windows(2).filter(|w| max_shift(&w[0], &w[1]) > 0.5).count();
    assert!(distinct >= 10, "only {distinct} frames differ from the one before");
}

#[test]
fn fomm_reference_keypoints_drive_the_pipeline() {
    let (Some(gif_path), Some(kp_path)) =
        (shared("data/driving/puppy-sticker.gif"), shared("data/reference/puppy-sticker.fomm-driving-keypoints.json"))
    else {
        return;
    };
    let gif = decode_gif(&std::fs::read(gif_path).unwrap(), &DecodeLimits::default()).unwrap();
    let tracks = KeypointTracks::from_json(&std::fs::read_to_string(kp_path).unwrap(), Some((256, 256))).unwrap();
    assert_eq!(tracks.count(), 10);
    let job = Job::new("UIST");
    let result = run(&job, &gif, &[wakey::text::bundled::sans()], Some(tracks)).unwrap();
    assert_eq!(result.animation.frame_count(), 20);
    assert!(result.animation.frames.iter().any(|f| max_shift(f, &result.animation.outline.points) > 2.0));
}

#[test]
fn alpha_zero_gives_the_alignment_exactly() {
    let Some(path) = shared("data/driving/pig-default.gif") else { return };
    let gif = decode_gif(&std::fs::read(path).unwrap(), &DecodeLimits::default()).unwrap();
    let mut job = Job::new("idea");
    job.params.deform.solve.alpha = 0.0;
    // The guards raise α where a frame folds or a glyph distorts too much; without them
    // α = 0 leaves nothing but the alignment.
    job.params.deform.guards = None;
    let fonts = [wakey::text::bundled::sans()];
    let outline = job.shape(&fonts, &Budget::unlimited()).unwrap();
    let tracks = job.track(&gif, &Budget::unlimited()).unwrap().0;
    let d =
        job.deform(&outline, &tracks, &wakey::gif_delays(&gif), None, &Budget::unlimited(), &mut |_, _, _| {}).unwrap();
    assert_eq!(d.animation.frames, d.aligned);
}

#[test]
fn project_round_trips_and_renders_every_format() {
    let Some(path) = shared("data/driving/pig-default.gif") else { return };
    let gif = decode_gif(&std::fs::read(path).unwrap(), &DecodeLimits::default()).unwrap();
    let job = Job::new("Hi\nthere");
    let r = run(&job, &gif, &[wakey::text::bundled::sans()], None).unwrap();
    let lines: std::collections::BTreeSet<u32> = r.animation.outline.parts.iter().map(|p| p.line).collect();
    assert_eq!(lines.len(), 2);
    let project = r.clone();
    let back = Project::from_json(&project.to_json()).unwrap();
    assert_eq!(back.animation.frames.len(), r.animation.frames.len());
    assert_eq!(back.tracks().unwrap().count(), 10);
    for f in Format::ALL {
        let bytes = export(&back, f).unwrap();
        assert!(bytes.len() > 100, "{f:?} output is tiny");
    }
    let gif_out = decode_gif(&export(&back, Format::Gif).unwrap(), &DecodeLimits::default()).unwrap();
    assert_eq!(gif_out.frames.len(), gif.frames.len());
}

#[test]
fn a_project_from_a_future_version_is_refused() {
    let text = r#"{"format":"wakey-project","version":99}"#;
    let err = Project::from_json(text).unwrap_err().to_string();
    assert!(err.contains("newer"), "{err}");
    assert!(Project::from_json("{}").is_err());
    assert!(Project::from_json("not json").is_err());
}

#[test]
fn keypoints_with_the_wrong_frame_count_are_refused() {
    let Some(path) = shared("data/driving/pig-default.gif") else { return };
    let gif = decode_gif(&std::fs::read(path).unwrap(), &DecodeLimits::default()).unwrap();
    let tracks = KeypointTracks::from_json(r#"{"keypoints": [[[1,2],[3,4]]]}"#, Some((256, 256))).unwrap();
    let err = run(&Job::new("x"), &gif, &[wakey::text::bundled::sans()], Some(tracks));
    assert!(err.is_err());
    let _ = Outline::default();
}

#[test]
fn every_driving_gif_animates() {
    let Some(dir) = shared("data/driving") else { return };
    let mut names: Vec<_> = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()).map(|e| e.path()).collect();
    names.sort();
    assert!(names.len() >= 20);
    let fonts = [wakey::text::bundled::sans()];
    for path in names.iter().filter(|p| p.extension().is_some_and(|e| e == "gif")) {
        let gif = decode_gif(&std::fs::read(path).unwrap(), &DecodeLimits::default()).unwrap();
        let r = run(&Job::new("Hello"), &gif, &fonts, None).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(r.animation.frame_count(), gif.frames.len(), "{}", path.display());
        assert!(r.animation.frames.iter().flatten().all(|p| p.x.is_finite() && p.y.is_finite()), "{}", path.display());
    }
}

/// Tracking reports its frames as it goes (the server's job percentage and the CLI's bar),
/// in order, ending at all of them; `generate` passes them on as `Progress::Tracking`.
#[test]
fn tracking_reports_every_frame_in_order() {
    let gif = decode_gif(&wakey::sample::gif().unwrap(), &DecodeLimits::default()).unwrap();
    let n = gif.frames.len();
    let mut seen = Vec::new();
    let budget = Budget::unlimited();
    let (tracks, _) =
        wakey::track_reporting(&gif, &Settings::default().params, &budget, &mut |d, t| seen.push((d, t))).unwrap();
    assert_eq!(tracks.frame_count(), n);
    assert!(seen.iter().all(|&(_, t)| t == n), "{seen:?}");
    assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "in order: {seen:?}");
    assert_eq!(seen.last(), Some(&(n, n)));
    assert!(seen.len() >= n, "a report per frame: {} of {n}", seen.len());
    let mut stages = Vec::new();
    let mut progress = |s: wakey::Progress, d: usize, t: usize| stages.push((s, d, t));
    let opts = RunOptions { progress: Some(&mut progress), ..RunOptions::default() };
    let source = Source::Text {
        fonts: vec![wakey::text::bundled::sans()],
        font: wakey::FontRef::bundled("inter", "Inter".into()),
    };
    let mut settings = Settings::default();
    settings.text.text = "Hi".into();
    wakey::generate(&source, Motion::Tracker, &settings, &gif, opts).unwrap();
    let tracking: Vec<_> = stages.iter().filter(|s| s.0 == wakey::Progress::Tracking).collect();
    assert!(tracking.len() >= n && tracking.last().is_some_and(|s| (s.1, s.2) == (n, n)), "{tracking:?}");
}
