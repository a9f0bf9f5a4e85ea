//! Project files written before the deformation parameters were nested (issue #16) still
//! load, to the same parameters, and re-render the same animation.
//!
//! `data/project-v1-flat.json` was written by `wakey animate` at bb237a2, before the change:
//! `wakey sample -o blob.gif && wakey -q animate --gif blob.gif --text Hi --densify 0.25
//! --max-glyph-turn 12 --min-glyph-gap 0.02 --max-distortion 0 -o old.json` (minified with
//! Python's `json`, which keeps every number). It stores the parameters flat, with 0 = off.

use serde_json::Value;
use wakey::motion::{decode_gif, DecodeLimits};
use wakey::{Budget, Motion, Project, RunOptions, Settings, Source};

const OLD: &str = include_str!("data/project-v1-flat.json");

fn numbers_equal(a: &Value, b: &Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

#[test]
fn an_old_flat_project_loads_to_the_same_parameters() {
    let raw: Value = serde_json::from_str(OLD).unwrap();
    let project = Project::from_json(OLD).unwrap();
    let settings = project.settings();
    settings.validate().unwrap();
    let flat = raw["params"].as_object().unwrap();
    assert_eq!(flat.len(), 19, "the fixture's flat parameters");
    for (name, value) in flat {
        let got = settings.get(name).unwrap_or_else(|| panic!("{name} is not a parameter"));
        assert!(numbers_equal(&got, value), "{name}: the file has {value}, it loads as {got}");
    }
    // Not the defaults: the file's own values came through, 0 as off.
    assert_ne!(settings.params, Settings::default().params);
    let d = settings.params.deform;
    assert_eq!((d.solve.densify, d.solve.smoothness), (Some(0.25), Some(0.06)));
    let g = d.guards.expect("the guard is on");
    assert_eq!((g.max_distortion, g.line.max_turn, g.min_glyph_gap), (None, Some(12.0), Some(0.02)));
    // Saved again, the parameters are written as before (the web app and the server's
    // stored projects read them by their flat names).
    let again = serde_json::to_value(&project).unwrap();
    let again = again["params"].as_object().unwrap();
    assert_eq!(again.len(), flat.len());
    for (name, value) in flat {
        assert!(numbers_equal(&again[name], value), "{name}: saved as {}, was {value}", again[name]);
    }
    assert_eq!(Project::from_json(&project.to_json()).unwrap(), project);
}

#[test]
fn an_old_flat_project_re_renders_identically() {
    let project = Project::from_json(OLD).unwrap();
    let gif = decode_gif(&wakey::sample::gif().unwrap(), &DecodeLimits::default()).unwrap();
    assert_eq!((gif.width, gif.height, gif.frames.len()), (project.gif.width, project.gif.height, project.gif.frames));
    let source = Source::Text { fonts: vec![wakey::text::bundled::sans()], font: project.font.clone() };
    let opts = RunOptions { budget: Budget::unlimited(), ..RunOptions::default() };
    // Driven by the key points the file stores (not tracked again: the tracker has changed
    // since the file was written, and this test is about the parameters).
    let tracks = project.tracks().unwrap();
    let made = wakey::generate(&source, Motion::Keypoints(tracks), &project.settings(), &gif, opts).unwrap().project;
    assert_eq!(made.params, project.params);
    let (a, b) = (&made.animation, &project.animation);
    assert_eq!(a.outline, b.outline);
    assert_eq!(a.delays_ms, b.delays_ms);
    assert_eq!(a.frames.len(), b.frames.len());
    // The same solve on the same parameters: the stored key points are rounded to a
    // thousandth of a pixel, so the frames may differ by a little (2e-4 units on 23 Dec 2026), far below a pixel
    // (a parameter read wrongly moves them by whole units).
    let worst =
        a.frames.iter().flatten().zip(b.frames.iter().flatten()).map(|(p, q)| (*p - *q).hypot()).fold(0.0, f64::max);
    println!("largest distance to the stored frames: {worst} units");
    assert!(worst < 1e-3, "the re-rendered frames moved by up to {worst} units");
    // And the frames do move, so the comparison says something.
    assert!(b.frames.iter().any(|f| f.iter().zip(&b.outline.points).any(|(p, q)| (*p - *q).hypot() > 1.0)));
}
