//! The bad-input catalogue (issue #10), through the `wakey` binary as a user runs it.
//!
//! Every entry asserts the exit code (see `wakey --help`: 3 invalid input, 4 a limit), a
//! message that names the problem, no panic, and that no output (nor a temporary file)
//! is left behind. Entries where the right behaviour is to succeed (one frame, combining
//! marks, right-to-left text, control characters, variable and CFF2 fonts, collections)
//! assert that it does and that the result is sane.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use wakey_synth::bad;

const INVALID: i32 = 3;
const LIMIT: i32 = 4;

fn wakey() -> Command {
    let mut c = Command::cargo_bin("wakey").unwrap();
    c.arg("-q");
    c
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../text/tests/fixtures").join(name)
}

fn bundled(name: &str) -> Vec<u8> {
    std::fs::read(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../text/fonts").join(name)).unwrap()
}

/// A scratch folder holding the inputs; outputs go to its `out/` subfolder.
struct Scratch {
    dir: tempfile::TempDir,
}

impl Scratch {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("out")).unwrap();
        Scratch { dir }
    }
    fn put(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }
    fn out(&self, name: &str) -> PathBuf {
        self.dir.path().join("out").join(name)
    }
    fn outputs(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(self.dir.path().join("out"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
    fn sample(&self) -> PathBuf {
        self.put("small.gif", bad::small_gif(6))
    }
}

/// Runs `cmd`, expects exit `code` and no output files, returns stderr.
fn fails(s: &Scratch, cmd: &mut Command, code: i32) -> String {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(s.outputs(), Vec::<String>::new(), "something was written: {err}");
    err
}

fn succeeds(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(out.status.success(), "stderr: {err}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `wakey animate` on `gif` with `text` (extra args after) into `out/o.json`.
fn animate(s: &Scratch, gif: &Path, text: &str, extra: &[&str]) -> Command {
    let mut c = wakey();
    c.args(["animate", "--size", "32", "--text", text, "--gif"]).arg(gif).arg("-o").arg(s.out("o.json")).args(extra);
    c
}

/// The project `animate` wrote: frames and control points per frame.
fn project(s: &Scratch) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(s.out("o.json")).unwrap()).unwrap()
}

fn point_count(p: &serde_json::Value) -> usize {
    p["animation"]["frames"][0].as_array().unwrap().len()
}

// ---------------------------------------------------------------- GIFs

#[test]
fn truncated_gif() {
    let s = Scratch::new();
    let g = s.put("cut.gif", bad::truncated_gif());
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), INVALID);
    assert!(err.contains("cut.gif") && err.contains("corrupt or truncated"), "{err}");
    assert!(err.contains("after 1 complete frames") || err.contains("ends early"), "{err}");
}

#[test]
fn corrupt_gif_bad_lzw_and_bad_block() {
    let s = Scratch::new();
    let g = s.put("lzw.gif", bad::bad_lzw_gif());
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), INVALID);
    assert!(err.contains("lzw.gif") && err.contains("corrupt"), "{err}");
    let g = s.put("block.gif", bad::bad_block_gif());
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), INVALID);
    assert!(err.contains("block.gif") && err.contains("after 2 complete frames"), "{err}");
}

#[test]
fn gif_with_no_frames() {
    let s = Scratch::new();
    let g = s.put("none.gif", bad::zero_frame_gif());
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), INVALID);
    assert!(err.contains("none.gif") && err.contains("no frames"), "{err}");
}

#[test]
fn gif_with_one_frame_gives_a_still() {
    let s = Scratch::new();
    let g = s.put("still.gif", bad::one_frame_gif());
    succeeds(&mut animate(&s, &g, "Hi", &[]));
    let p = project(&s);
    assert_eq!(p["animation"]["frames"].as_array().unwrap().len(), 1);
    assert!(point_count(&p) > 10);
    // The one frame is the rest shape: the text stands still, unharmed.
    let rest = &p["animation"]["outline"]["points"];
    let f0 = &p["animation"]["frames"][0];
    let (a, b) = (&rest[0], &f0[0]);
    let d = (a["x"].as_f64().unwrap() - b["x"].as_f64().unwrap()).abs();
    assert!(d < 1e-6, "first point moved by {d}: {a} vs {b}");
}

#[test]
fn gif_with_10000_frames_hits_the_frame_limit() {
    let s = Scratch::new();
    let g = s.put("many.gif", bad::many_frames_gif(10_000));
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), LIMIT);
    assert!(err.contains("2000 frames") && err.contains("--max-frames"), "{err}");
    // With the limit off the GIF decodes; this one has no character to track.
    let err = fails(
        &s,
        wakey().args(["keypoints", "--max-frames", "0", "--gif"]).arg(&g).arg("-o").arg(s.out("k.json")),
        INVALID,
    );
    assert!(err.contains("no character found"), "{err}");
}

#[test]
fn huge_logical_screen() {
    let s = Scratch::new();
    let g = s.put("huge.gif", bad::huge_screen_gif(30_000, 30_000));
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), LIMIT);
    assert!(err.contains("30000 px wide") && err.contains("4096 px") && err.contains("--max-width"), "{err}");
    // Raising the width alone is not enough: the pixel limit stops it before any allocation.
    let err = fails(&s, &mut animate(&s, &g, "Hi", &["--max-width", "0", "--max-height", "0"]), LIMIT);
    assert!(err.contains("--max-pixels"), "{err}");
}

#[test]
fn lzw_bomb() {
    let s = Scratch::new();
    let bytes = bad::bomb_gif();
    assert!(bytes.len() < 400_000);
    let g = s.put("bomb.gif", bytes);
    let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), LIMIT);
    assert!(err.contains("pixel limit of 200000000") && err.contains("--max-pixels"), "{err}");
    let err = fails(&s, &mut animate(&s, &g, "Hi", &["--max-pixels", "30000000"]), LIMIT);
    assert!(err.contains("30000000"), "{err}");
}

#[test]
fn other_files_behind_a_gif_name() {
    // The driving input is recognised by its contents, so a PNG named .gif is read as the
    // (still) PNG it is; the others are none of the formats read.
    let s = Scratch::new();
    for (kind, bytes) in bad::not_gifs() {
        let g = s.put(&format!("{kind}.gif"), bytes);
        if kind == "png" {
            let out = animate(&s, &g, "Hi", &[]).output().unwrap();
            assert!(out.status.success(), "a still PNG drives one frame: {}", String::from_utf8_lossy(&out.stderr));
            assert_eq!(project(&s)["animation"]["frames"].as_array().unwrap().len(), 1);
            std::fs::remove_file(s.out("o.json")).unwrap();
            continue;
        }
        let err = fails(&s, &mut animate(&s, &g, "Hi", &[]), INVALID);
        assert!(err.contains(&format!("{kind}.gif")) && err.contains("not an animation Wakey reads"), "{kind}: {err}");
        let named = match kind {
            "jpeg" => "JPEG",
            "empty" => "empty",
            _ => "match none of them",
        };
        assert!(err.contains(named), "{kind}: {err}");
    }
}

// ---------------------------------------------------------------- fonts

#[test]
fn corrupt_fonts() {
    let s = Scratch::new();
    let g = s.sample();
    let inter = bundled("Inter-Bold.ttf");
    for (name, bytes) in [
        ("cut.ttf", bad::truncated_font(&inter)),
        ("garbled.ttf", bad::garbled_font(&inter)),
        ("fake.ttf", bad::fake_font()),
    ] {
        let f = s.put(name, bytes);
        let err = fails(&s, animate(&s, &g, "Hi", &[]).arg("--font").arg(&f), INVALID);
        assert!(err.contains(name), "{name}: {err}");
        assert!(err.contains("font"), "{name}: {err}");
    }
}

#[test]
fn a_font_that_lacks_glyphs() {
    let s = Scratch::new();
    let g = s.sample();
    // Hebrew: neither Akronim nor the bundled fallbacks have it.
    let err = fails(&s, &mut animate(&s, &g, "Hi \u{05E9}", &["--font-family", "akronim"]), INVALID);
    assert!(err.contains("U+05E9") && err.contains("Akronim"), "{err}");
}

#[test]
fn a_variable_font_renders_its_default_instance() {
    let s = Scratch::new();
    let g = s.sample();
    let f = fixture("noto-sans-hebrew-wght.ttf");
    succeeds(animate(&s, &g, "\u{05E9}\u{05DC}\u{05D5}\u{05DD}", &[]).arg("--font").arg(&f));
    let p = project(&s);
    assert_eq!(p["animation"]["frames"].as_array().unwrap().len(), 6);
    assert!(point_count(&p) > 20);
    assert_eq!(p["font"]["family"].as_str(), Some("Noto Sans Hebrew Thin"));
}

#[test]
fn a_cff2_font() {
    let s = Scratch::new();
    let g = s.sample();
    let f = fixture("cantarell-ascii-cff2.otf");
    let out = Command::cargo_bin("wakey")
        .unwrap()
        .args(["animate", "--size", "32", "--text", "Hi", "--gif"])
        .arg(&g)
        .arg("--font")
        .arg(&f)
        .arg("-o")
        .arg(s.out("o.json"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    // CFF2 outlines are cubic; the project keeps them as such.
    assert!(out.status.success(), "{err}");
    let p = project(&s);
    let contours = p["animation"]["outline"]["contours"].to_string().to_lowercase();
    assert!(point_count(&p) > 10);
    assert!(contours.contains("cubic"), "{}", &contours[..contours.len().min(300)]);
}

#[test]
fn font_collections_first_face_and_hash_index() {
    let s = Scratch::new();
    let g = s.sample();
    let ttc = s.put("inter.ttc", bad::collection_from(&bundled("Inter-Bold.ttf"), 2).unwrap());
    succeeds(animate(&s, &g, "Hi", &[]).arg("--font").arg(&ttc));
    let first = point_count(&project(&s));
    std::fs::remove_file(s.out("o.json")).unwrap();
    succeeds(animate(&s, &g, "Hi", &[]).arg("--font").arg(format!("{}#1", ttc.display())));
    // Both faces share Inter's tables: the same outline.
    assert_eq!(point_count(&project(&s)), first);
    std::fs::remove_file(s.out("o.json")).unwrap();
    // A real two-face collection (Regular and Bold subsets): face 1 differs from face 0.
    let real = fixture("cantarell-ascii.ttc");
    succeeds(animate(&s, &g, "Hi", &[]).arg("--font").arg(format!("{}#1", real.display())));
    std::fs::remove_file(s.out("o.json")).unwrap();
    let err = fails(&s, animate(&s, &g, "Hi", &[]).arg("--font").arg(format!("{}#5", ttc.display())), INVALID);
    assert!(err.contains("face index 5") && err.contains("2 faces"), "{err}");
}

// ---------------------------------------------------------------- text

#[test]
fn empty_and_blank_text() {
    let s = Scratch::new();
    let g = s.sample();
    for t in [bad::empty_text(), bad::blank_text()] {
        let err = fails(&s, &mut animate(&s, &g, &t, &[]), INVALID);
        assert!(err.contains("empty"), "{t:?}: {err}");
    }
}

#[test]
fn text_of_10000_characters() {
    let s = Scratch::new();
    let g = s.sample();
    let long = bad::long_text(10_000);
    let err = fails(&s, &mut animate(&s, &g, &long, &[]), LIMIT);
    assert!(err.contains("10000 characters") && err.contains("2000") && err.contains("--max-text"), "{err}");
    let err = fails(&s, &mut animate(&s, &g, &long, &["--max-text", "500"]), LIMIT);
    assert!(err.contains("limit of 500"), "{err}");
}

#[test]
fn combining_marks_and_right_to_left_text() {
    let s = Scratch::new();
    let g = s.sample();
    succeeds(&mut animate(&s, &g, &bad::combining_text(), &[]));
    let p = project(&s);
    assert!(point_count(&p) > 100);
    std::fs::remove_file(s.out("o.json")).unwrap();
    // Hebrew with points, in a font that has them.
    let f = fixture("noto-sans-hebrew-wght.ttf");
    succeeds(animate(&s, &g, "\u{05E9}\u{05B8}\u{05DC}\u{05D5}\u{05B9}\u{05DD}", &[]).arg("--font").arg(&f));
    let p = project(&s);
    // Shaped right to left: the first letter (shin) is the rightmost glyph.
    let parts = p["animation"]["outline"]["parts"].as_array().unwrap();
    let shin = parts.iter().position(|q| q["text"].as_str().is_some_and(|t| t.starts_with('\u{05E9}'))).unwrap();
    assert!(shin >= parts.len() - 2, "shin is part {shin} of {}", parts.len());
}

#[test]
fn emoji_without_a_glyph_is_a_clear_error() {
    let s = Scratch::new();
    let g = s.sample();
    let err = fails(&s, &mut animate(&s, &g, &bad::emoji_text(), &[]), INVALID);
    assert!(err.contains("U+1F600") && err.contains("Inter"), "{err}");
}

#[test]
fn control_characters_are_dropped() {
    let s = Scratch::new();
    let g = s.sample();
    // NUL cannot be in a command line; the library tests have it.
    let text = bad::control_text().replace('\0', "");
    succeeds(&mut animate(&s, &g, &text, &[]));
    let p = project(&s);
    let parts = p["animation"]["outline"]["parts"].as_array().unwrap();
    let drawn: String = parts.iter().filter_map(|q| q["text"].as_str()).collect();
    assert!(drawn.chars().all(|c| !c.is_control()), "{drawn:?}");
    for c in ['A', 'b', 'c', 'k'] {
        assert!(drawn.contains(c), "{c} missing from {drawn:?}");
    }
    // Two lines: CR LF is one line break.
    assert!(parts.iter().any(|q| q["line"] == 1) && parts.iter().all(|q| q["line"].as_u64() <= Some(1)));
}

// ---------------------------------------------------------------- key point JSON

#[test]
fn keypoint_json_with_nan() {
    let s = Scratch::new();
    let g = s.sample();
    let kp = s.put("nan.json", bad::keypoints_json_nan(64, 64, 6, 4));
    let err = fails(&s, animate(&s, &g, "Hi", &[]).arg("--keypoints-file").arg(&kp), INVALID);
    assert!(err.contains("nan.json") && err.contains("NaN"), "{err}");
}

#[test]
fn keypoint_json_with_the_wrong_number_of_frames() {
    let s = Scratch::new();
    let g = s.sample();
    let kp = s.put("long.json", bad::keypoints_json_wrong_frames(64, 64, 6, 4));
    let err = fails(&s, animate(&s, &g, "Hi", &[]).arg("--keypoints-file").arg(&kp), INVALID);
    assert!(err.contains("long.json") && err.contains("9 frames") && err.contains("6 frames"), "{err}");
    // The valid file of the right length works.
    let kp = s.put("ok.json", bad::keypoints_json(64, 64, 6, 4));
    succeeds(animate(&s, &g, "Hi", &[]).arg("--keypoints-file").arg(&kp));
}

#[test]
fn keypoint_json_of_the_wrong_shape() {
    let s = Scratch::new();
    let g = s.sample();
    for (label, json) in bad::keypoints_json_wrong_shapes(64, 64, 6) {
        let kp = s.put(&format!("{label}.json"), json);
        let err = fails(&s, animate(&s, &g, "Hi", &[]).arg("--keypoints-file").arg(&kp), INVALID);
        assert!(err.contains(&format!("{label}.json")) && err.contains("key point"), "{label}: {err}");
    }
}

// ---------------------------------------------------------------- project JSON

#[test]
fn project_from_a_future_version() {
    let s = Scratch::new();
    let g = s.sample();
    succeeds(&mut animate(&s, &g, "Hi", &[]));
    let real = std::fs::read_to_string(s.out("o.json")).unwrap();
    std::fs::remove_file(s.out("o.json")).unwrap();
    let fut = s.put("future.json", bad::future_project_json(Some(&real), 7));
    let err = fails(&s, wakey().arg("render").arg(&fut).arg("-o").arg(s.out("o.gif")), INVALID);
    assert!(err.contains("future.json") && err.contains("newer Wakey") && err.contains("version 7"), "{err}");
    // The same file at the current version renders.
    let now = s.put("now.json", &real);
    succeeds(wakey().arg("render").arg(&now).arg("-o").arg(s.out("o.gif")));
}

/// Project files are the CLI's own output and may be far larger than other inputs (a
/// deformed 200-word cloud is 200 MB): `render` and `eval` read them up to 1 GB, where other
/// inputs stop at 64 MB.
#[test]
fn project_files_are_read_up_to_their_own_limit() {
    let s = Scratch::new();
    let g = s.sample();
    succeeds(&mut animate(&s, &g, "Hi", &[]));
    let mut real = std::fs::read(s.out("o.json")).unwrap();
    std::fs::remove_file(s.out("o.json")).unwrap();
    // The same project padded past 64 MB with the whitespace JSON allows at its end.
    real.resize(65 * 1024 * 1024, b' ');
    let big = s.put("big.json", &real);
    drop(real);
    succeeds(wakey().arg("eval").arg(&big).arg("--no-ocr").arg("-q"));
    succeeds(wakey().arg("render").arg(&big).arg("-o").arg(s.out("o.gif")));
    std::fs::remove_file(s.out("o.gif")).unwrap();
    std::fs::remove_file(&big).unwrap();
    // Past 1 GB (a sparse file: nothing is read), a limit error that names it.
    let huge = s.dir.path().join("huge.json");
    std::fs::File::create(&huge).unwrap().set_len(1024 * 1024 * 1024 + 1).unwrap();
    for cmd in ["render", "eval"] {
        let mut c = wakey();
        c.arg(cmd).arg(&huge);
        if cmd == "render" {
            c.arg("-o").arg(s.out("o.gif"));
        }
        let err = fails(&s, &mut c, LIMIT);
        assert!(err.contains("huge.json") && err.contains("1024 MB"), "{cmd}: {err}");
    }
    // Other inputs keep their 64 MB: a key point file of 65 MB (sparse) is refused.
    let kp = s.dir.path().join("kp.json");
    std::fs::File::create(&kp).unwrap().set_len(65 * 1024 * 1024).unwrap();
    let err = fails(&s, &mut animate(&s, &g, "Hi", &["--keypoints-file", kp.to_str().unwrap()]), LIMIT);
    assert!(err.contains("kp.json") && err.contains("64 MB"), "{err}");
}

// ---------------------------------------------------------------- time

#[test]
fn a_job_past_its_time_limit_stops_cleanly() {
    let s = Scratch::new();
    let g = s.put("long.gif", bad::small_gif(600));
    let err = fails(&s, &mut animate(&s, &g, "Hi", &["--timeout", "0.001"]), LIMIT);
    assert!(err.contains("time limit of 0.001 s") && err.contains("--timeout"), "{err}");
    let err = fails(
        &s,
        wakey().args(["keypoints", "--timeout", "0.001", "--gif"]).arg(&g).arg("-o").arg(s.out("k.json")),
        LIMIT,
    );
    assert!(err.contains("--timeout"), "{err}");
}

#[test]
fn help_documents_limits_and_exit_codes() {
    let out = Command::cargo_bin("wakey").unwrap().arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Exit codes:") && text.contains("4  a limit was exceeded"), "{text}");
    for cmd in ["animate", "keypoints", "render", "wordcloud", "serve"] {
        let out = Command::cargo_bin("wakey").unwrap().args([cmd, "--help"]).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let sides: &[&str] = if cmd == "serve" { &["--max-dimension"] } else { &["--max-width", "--max-height"] };
        for flag in sides.iter().chain(&["--max-frames", "--max-pixels", "--max-text", "--timeout"]) {
            assert!(text.contains(flag), "{cmd} --help lacks {flag}");
        }
        assert!(text.contains("Limits (0 = no limit"), "{cmd}: {text}");
    }
    // A usage error is clap's code 2.
    let out = Command::cargo_bin("wakey").unwrap().args(["animate", "--max-frames", "lots"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn batch_rows_take_limits_as_columns() {
    let s = Scratch::new();
    s.put("many.gif", bad::many_frames_gif(50));
    s.sample();
    let csv = "gif,text,output,max-frames\nmany.gif,Hi,out/many.gif,20\nsmall.gif,Hi,out/ok.json,20\n";
    let jobs = s.put("jobs.csv", csv);
    let out = wakey().arg("batch").arg(&jobs).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.status.success());
    assert!(
        err.contains("out/many.gif") && err.contains("limit of 20 frames") && err.contains("--max-frames"),
        "{err}"
    );
    // The row within its limit is written; the other left nothing behind.
    assert_eq!(s.outputs(), vec!["ok.json".to_string()]);
}

// ---------------------------------------------------------------- pipes

#[test]
#[cfg(unix)]
fn a_closed_pipe_ends_quietly() {
    // `wakey eval x.json | head -3`: the reader goes away while wakey still prints.
    use std::os::unix::process::ExitStatusExt;
    let s = Scratch::new();
    succeeds(&mut animate(&s, &s.sample(), "Hi", &[]));
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("wakey"))
        .args(["-q", "eval", "--no-ocr"])
        .arg(s.out("o.json"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(out.status.success() || out.status.signal() == Some(libc_sigpipe()), "{:?}: {err}", out.status);
}

#[cfg(unix)]
fn libc_sigpipe() -> i32 {
    13 // SIGPIPE on Linux and the BSDs
}
