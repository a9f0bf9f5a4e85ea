//! The command-line conventions: `-` for stdin and stdout, exit 2 naming the flag for every
//! usage or value error, completions, the man page, `--version`, `--json` and `formats`.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn wakey() -> Command {
    Command::cargo_bin("wakey").unwrap()
}

fn sample(dir: &Path) -> PathBuf {
    let p = dir.join("blob.gif");
    wakey().args(["sample", "-o"]).arg(&p).assert().success();
    p
}

#[test]
fn a_gif_in_on_stdin_and_out_on_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let gif = std::fs::read(sample(dir.path())).unwrap();
    let out = wakey()
        .args(["animate", "-q", "--gif", "-", "-o", "-", "--format", "gif", "--text", "Hi", "--size", "40"])
        .write_stdin(gif.clone())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let decoded = wakey::motion::decode_gif(&out.stdout, &Default::default()).unwrap();
    let input = wakey::motion::decode_gif(&gif, &Default::default()).unwrap();
    assert_eq!(decoded.frames.len(), input.frames.len());
    assert!(!dir.path().join("-").exists(), "no file named '-'");
    // A project through a pipe: render - reads it from stdin.
    let project = wakey()
        .args(["animate", "-q", "--gif", "-", "-o", "-", "--format", "json", "--text", "Hi", "--size", "40"])
        .write_stdin(gif)
        .output()
        .unwrap();
    assert!(project.status.success());
    let svg = wakey().args(["render", "-", "-o", "-", "--format", "svg"]).write_stdin(project.stdout).output().unwrap();
    assert!(svg.status.success(), "{}", String::from_utf8_lossy(&svg.stderr));
    assert!(svg.stdout.starts_with(b"<svg") || svg.stdout.starts_with(b"<?xml"));
    // Key points to stdout.
    let kp =
        wakey().args(["keypoints", "-q", "--gif"]).arg(dir.path().join("blob.gif")).args(["-o", "-"]).output().unwrap();
    assert!(kp.status.success());
    let v: serde_json::Value = serde_json::from_slice(&kp.stdout).unwrap();
    assert_eq!(v["keypoints"][0].as_array().unwrap().len(), 10);
}

#[test]
fn every_wrong_flag_or_value_exits_2_and_names_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let out = dir.path().join("o.gif");
    let g = gif.to_str().unwrap();
    let o = out.to_str().unwrap();
    let animate = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> =
            ["animate", "--gif", g, "--text", "Hi", "-o", o].iter().map(|s| s.to_string()).collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (animate(&["--alpha", "-1"]), "--alpha"),
        (animate(&["--alpha", "lots"]), "--alpha"),
        (animate(&["--e", "0"]), "--e"),
        (animate(&["--neighbors", "0"]), "--neighbors"),
        (animate(&["--neighbors", "2.5"]), "--neighbors"),
        (animate(&["--keypoints", "100"]), "--keypoints"),
        (animate(&["--keypoint-rim", "1.5"]), "--keypoint-rim"),
        (animate(&["--mode", "sideways"]), "--mode"),
        (animate(&["--align", "justify"]), "--align"),
        (animate(&["--size", "2"]), "--size"),
        (animate(&["--line-height", "9"]), "--line-height"),
        (animate(&["--letter-spacing", "NaN"]), "--letter-spacing"),
        (animate(&["--densify", "0.001"]), "--densify"),
        (animate(&["--smoothness", "-0.5"]), "--smoothness"),
        (animate(&["--looping", "maybe"]), "--looping"),
        (animate(&["--max-glyph-lean", "95"]), "--max-glyph-lean"),
        (animate(&["--max-glyph-scale", "0.5"]), "--max-glyph-scale"),
        (animate(&["--min-glyph-gap", "2"]), "--min-glyph-gap"),
        (animate(&["--color", "nope"]), "--color"),
        (animate(&["--background", "#12"]), "--background"),
        (animate(&["--gif-background", "bluish"]), "--gif-background"),
        (animate(&["--margin", "-3"]), "--margin"),
        (animate(&["--timeout", "-1"]), "--timeout"),
        (animate(&["--format", "bmp"]), "--format"),
        (animate(&["--no-such-flag"]), "--no-such-flag"),
        (animate(&["--couple-glyphs=3"]), "--couple-glyphs"),
        (
            vec![
                "animate".into(),
                "--gif".into(),
                g.into(),
                "--text".into(),
                "Hi".into(),
                "-o".into(),
                dir.path().join("o.bmp").to_string_lossy().into(),
            ],
            "-o",
        ),
        (
            vec!["animate".into(), "--gif".into(), g.into(), "--text".into(), "Hi".into(), "-o".into(), "-".into()],
            "--format",
        ),
        (
            vec!["keypoints".into(), "--gif".into(), g.into(), "-o".into(), o.into(), "--keypoints".into(), "0".into()],
            "--keypoints",
        ),
        (vec!["render".into(), "x.json".into(), "-o".into(), o.into(), "--color".into(), "nope".into()], "--color"),
        (vec!["completions".into(), "tcsh".into()], "tcsh"),
    ];
    for (args, flag) in cases {
        let r = wakey().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: the message does not name {flag}: {err}");
        assert!(!err.contains("cannot set the text in the font"), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote an output");
    }
}

#[test]
fn completions_man_version_formats_and_json() {
    for shell in ["bash", "zsh", "fish"] {
        let out = wakey().args(["completions", shell]).output().unwrap();
        assert!(out.status.success());
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(s.contains("max-glyph-lean") && s.contains("animate"), "{shell}");
    }
    let man = wakey().arg("man").output().unwrap();
    assert!(man.status.success());
    assert!(
        String::from_utf8_lossy(&man.stdout).starts_with(".ie") || String::from_utf8_lossy(&man.stdout).contains(".TH")
    );
    let v = wakey().arg("--version").output().unwrap();
    let v = String::from_utf8_lossy(&v.stdout);
    // Every optional feature once, in order, each on or off; this test build has the defaults.
    let line = v.lines().find_map(|l| l.strip_prefix("features: ")).unwrap_or_else(|| panic!("no features: {v}"));
    let features: Vec<(&str, &str)> = line.split(", ").map(|f| f.split_once(' ').unwrap()).collect();
    let names: Vec<&str> = features.iter().map(|f| f.0).collect();
    assert_eq!(names, ["fomm", "lossy-webp", "scale", "serve", "system-fonts", "video"], "{v}");
    assert!(features.iter().all(|f| f.1 == "on" || f.1 == "off"), "{v}");
    for on in ["lossy-webp", "scale", "serve", "system-fonts", "video"] {
        assert!(features.contains(&(on, "on")), "{on} is a default feature: {v}");
    }
    let f = wakey().arg("formats").output().unwrap();
    let f = String::from_utf8_lossy(&f.stdout);
    for name in ["gif", "svg-css", "mp4", "webm", "lottie", "sprites"] {
        assert!(f.lines().any(|l| l.starts_with(name)), "{name} missing: {f}");
    }
    let j: serde_json::Value =
        serde_json::from_slice(&wakey().args(["formats", "--json"]).output().unwrap().stdout).unwrap();
    assert!(j["formats"].as_array().unwrap().iter().all(|f| !f["keeps"].as_str().unwrap().is_empty()));
    let j: serde_json::Value =
        serde_json::from_slice(&wakey().args(["fonts", "--json"]).output().unwrap().stdout).unwrap();
    assert_eq!(j["bundled"][0]["source"], "bundled:inter");
    assert!(j["bundled"].as_array().unwrap().iter().all(|f| f["license"] == "OFL-1.1"), "{j}");
    // The full licence texts, one per bundled font, as the OFL asks to ship them.
    let l = wakey().args(["fonts", "--licenses"]).output().unwrap();
    assert!(l.status.success());
    let l = String::from_utf8_lossy(&l.stdout);
    assert_eq!(l.matches("SIL OPEN FONT LICENSE Version 1.1").count(), wakey::text::bundled::NAMES.len(), "{l}");
    for family in ["Inter", "Akronim", "Noto Sans"] {
        assert!(l.contains(&format!("==== {family}")), "{family} missing");
    }
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let out = dir.path().join("o.svg");
    let a = wakey()
        .args(["animate", "-q", "--json", "--gif"])
        .arg(&gif)
        .args(["--text", "Hi", "--alpha", "3", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(a.status.success());
    let j: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert_eq!((j["format"].as_str(), j["settings"]["alpha"].as_f64()), (Some("svg"), Some(3.0)));
    let k = wakey()
        .args(["keypoints", "-q", "--json", "--gif"])
        .arg(&gif)
        .args(["--keypoints", "6", "-o"])
        .arg(dir.path().join("k.json"))
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&k.stdout).unwrap();
    assert_eq!(j["keypoints"], 6);
}

#[test]
fn the_extension_list_names_each_extension_once() {
    let r = wakey().args(["animate", "--gif", "x.gif", "--text", "Hi", "-o", "out.bmp"]).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(err.matches(".svg,").count() + err.matches(".svg ").count(), 1, "{err}");
    assert!(err.contains(".mp4") && err.contains(".webm"), "{err}");
}
