//! `wakey eval`: the quality table, with OCR by Tesseract (installed by scripts/setup.sh).

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn wakey() -> Command {
    Command::cargo_bin("wakey").unwrap()
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn animate(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let gif = dir.join("sample.gif");
    if !gif.exists() {
        run_ok(wakey().args(["-q", "sample", "-o"]).arg(&gif));
    }
    let out = dir.join(name);
    run_ok(wakey().args(["-q", "animate", "--text", "Hello", "--gif"]).arg(&gif).arg("-o").arg(&out).args(extra));
    out
}

fn report(project: &Path, ocr: bool) -> Value {
    let mut cmd = wakey();
    cmd.args(["-q", "eval", "--json"]).arg(project);
    if !ocr {
        cmd.arg("--no-ocr");
    }
    serde_json::from_str(&run_ok(&mut cmd)).unwrap()
}

fn invalid_frames(r: &Value) -> usize {
    r["frames"].as_array().unwrap().iter().filter(|f| f["defects"].as_u64().unwrap() > 0).count()
}

fn mean_iou(r: &Value) -> f64 {
    let f = r["frames"].as_array().unwrap();
    f.iter().map(|f| f["shape_iou_mean"].as_f64().unwrap()).sum::<f64>() / f.len() as f64
}

#[test]
fn default_output_is_legible_and_valid_and_a_wild_one_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let good = report(&animate(dir.path(), "good.json", &[]), true);
    let frames = good["frames"].as_array().unwrap();
    assert_eq!(frames.len(), wakey_synth::sample_blob().frames.len());
    assert_eq!(good["rest_ocr"].as_f64(), Some(1.0), "Tesseract should read the rest text exactly");
    let worst_ocr = frames.iter().map(|f| f["ocr"].as_f64().unwrap()).fold(1.0, f64::min);
    assert!(worst_ocr >= 0.8, "{worst_ocr}");
    assert_eq!(invalid_frames(&good), 0);
    assert!(good["motion_ratio"].as_f64().unwrap() > 0.9);

    // Six times the motion, no shape term, no guard: glyphs fold and OCR suffers.
    let wild = report(&animate(dir.path(), "wild.json", &["--amplitude", "6", "--alpha", "0", "--no-guard"]), true);
    assert!(invalid_frames(&wild) > 0);
    assert!(mean_iou(&wild) < mean_iou(&good) - 0.1, "{} vs {}", mean_iou(&wild), mean_iou(&good));
    let ocr_mean = |r: &Value| {
        let f = r["frames"].as_array().unwrap();
        f.iter().map(|f| f["ocr"].as_f64().unwrap()).sum::<f64>() / f.len() as f64
    };
    assert!(ocr_mean(&wild) < ocr_mean(&good), "{} vs {}", ocr_mean(&wild), ocr_mean(&good));
}

#[test]
fn the_table_names_every_measure() {
    let dir = tempfile::tempdir().unwrap();
    let project = animate(dir.path(), "p.json", &[]);
    let table = run_ok(wakey().args(["-q", "eval", "--no-ocr"]).arg(&project));
    for m in ["glyph IoU", "motion kept", "temporal jerk", "loop gap", "invalid frames"] {
        assert!(table.contains(m), "{m} missing:\n{table}");
    }
    let r = report(&project, false);
    assert!(r["frames"][0]["ocr"].is_null());
}

#[test]
fn a_gif_needs_its_text_and_bad_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let gif = animate(dir.path(), "out.gif", &[]);
    let out = wakey().args(["eval"]).arg(&gif).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--text"));
    let r: Value =
        serde_json::from_str(&run_ok(wakey().args(["-q", "eval", "--json", "--text", "Hello"]).arg(&gif))).unwrap();
    assert!(r["frames"].as_array().unwrap().iter().all(|f| f["ocr"].as_f64().unwrap() >= 0.8));

    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"format\": \"something else\"}").unwrap();
    let out = wakey().args(["eval"]).arg(&junk).output().unwrap();
    assert_eq!(out.status.code(), Some(3), "invalid input");
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a Wakey project"));
    let out = wakey().args(["eval", "--tesseract", "/nonexistent/tesseract"]).arg(&gif).args(["--text", "Hi"]).output();
    let out = out.unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("apt install tesseract-ocr"));
}
