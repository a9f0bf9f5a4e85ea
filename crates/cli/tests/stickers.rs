//! Stickers from the command line: `.tgs` by its extension, `--preset` for each platform and
//! `--interpolate`, each output read back by a decoder that is not ours (flate2 and serde_json
//! for `.tgs`, image-webp, png, ffprobe) against the platform's rules restated here.

use std::io::Read;
use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn wakey() -> Command {
    Command::cargo_bin("wakey").unwrap()
}

/// The bundled sample: 24 frames of 80 ms (1.92 s).
fn sample(dir: &Path) -> PathBuf {
    let p = dir.join("blob.gif");
    wakey().args(["sample", "-q", "-o"]).arg(&p).assert().success();
    p
}

fn animate(gif: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    wakey()
        .args(["animate", "-q", "--text", "Hi", "--size", "64", "--gif"])
        .arg(gif)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A `.tgs` gunzipped and parsed.
fn tgs(path: &Path) -> (serde_json::Value, String) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..2], [0x1f, 0x8b], "gzip magic");
    let mut json = String::new();
    flate2::read::GzDecoder::new(&bytes[..]).read_to_string(&mut json).unwrap();
    (serde_json::from_str(&json).unwrap(), json)
}

/// Telegram's animated sticker rules (telegram.org/stickers): 512×512, at most 3 s, 60 fps,
/// at most 64 KB, no solid layers; returns the playing time in ms.
fn assert_telegram(path: &Path) -> f64 {
    let (d, json) = tgs(path);
    let bytes = std::fs::metadata(path).unwrap().len();
    assert!(bytes <= 64_000, "{bytes} bytes");
    assert_eq!(
        (d["w"].as_u64(), d["h"].as_u64(), d["fr"].as_f64(), d["tgs"].as_u64()),
        (Some(512), Some(512), Some(60.0), Some(1))
    );
    let ms = (d["op"].as_f64().unwrap() - d["ip"].as_f64().unwrap()) * 1000.0 / 60.0;
    assert!(ms > 0.0 && ms <= 3000.0, "{ms} ms");
    let layers = d["layers"].as_array().unwrap();
    assert!(!layers.is_empty() && layers.iter().all(|l| l["ty"] == 4), "shape layers only, no solids");
    assert_eq!(json.matches("\"ty\":").count(), json.matches("{\"ty\":").count(), "\"ty\" first in every object");
    ms
}

#[test]
fn tgs_by_its_extension_is_gzipped_lottie_within_telegrams_limits() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let out = dir.path().join("hi.tgs");
    ok(&animate(&gif, &out, &[]));
    let ms = assert_telegram(&out);
    assert!((ms - 1920.0).abs() < 1.0, "the sample's 1.92 s, got {ms} ms");
    // --format tgs with another name, and to standard output.
    let o = animate(&gif, Path::new("-"), &["--format", "tgs"]);
    ok(&o);
    assert_eq!(&o.stdout[..2], [0x1f, 0x8b]);
}

#[test]
fn the_telegram_preset_cuts_the_length_and_meets_every_rule() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let out = dir.path().join("slow.tgs");
    // Half speed: 3.84 s, at most 1.5× Telegram's 3 s, so sped up to fit rather than trimmed.
    let o = animate(&gif, &out, &["--preset", "telegram", "--speed", "0.5", "--json"]);
    ok(&o);
    let ms = assert_telegram(&out);
    assert!(ms > 2900.0, "the whole loop sped up to about 3 s, got {ms} ms");
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["format"], "tgs");
    assert_eq!(summary["preset"]["name"], "telegram");
    assert_eq!(summary["preset"]["bytes"].as_u64(), Some(std::fs::metadata(&out).unwrap().len()));
    assert_eq!(summary["preset"]["max_bytes"], 64_000);
    // With --interpolate the keyframes are linear, not holds.
    let smooth = dir.path().join("smooth.tgs");
    ok(&animate(&gif, &smooth, &["--preset", "telegram", "--interpolate"]));
    assert_telegram(&smooth);
    let (d, json) = tgs(&smooth);
    assert!(json.contains("\"a\":1") && !json.contains("\"h\":1"), "linear keyframes");
    assert!(d["layers"].as_array().unwrap().len() >= 2);
}

#[test]
fn the_whatsapp_and_discord_presets_meet_their_rules() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    // WhatsApp (github.com/WhatsApp/stickers): animated WebP, 512×512, under 500 KB, at most
    // 10 s, every frame at least 8 ms.
    let webp = dir.path().join("wa.webp");
    ok(&animate(&gif, &webp, &["--preset", "whatsapp"]));
    let bytes = std::fs::read(&webp).unwrap();
    assert!(bytes.len() <= 500_000);
    let mut d = image_webp::WebPDecoder::new(std::io::Cursor::new(&bytes[..])).unwrap();
    assert_eq!(d.dimensions(), (512, 512));
    assert!(d.is_animated() && d.has_alpha());
    let mut buf = vec![0; d.output_buffer_size().unwrap()];
    let mut total = 0;
    for _ in 0..d.num_frames() {
        let delay = d.read_frame(&mut buf).unwrap();
        assert!(delay >= 8, "{delay} ms");
        total += delay;
    }
    assert!(total <= 10_000 && d.num_frames() > 1);
    // Transparent around the text: the first pixel's alpha is 0.
    assert_eq!(buf[3], 0, "the sticker is on transparency");

    // Discord (Discord Stickers FAQ): APNG, 320×320, at most 512 KB.
    let apng = dir.path().join("dc.apng");
    ok(&animate(&gif, &apng, &["--preset", "discord"]));
    let bytes = std::fs::read(&apng).unwrap();
    assert!(bytes.len() <= 512_000);
    let r = png::Decoder::new(std::io::Cursor::new(&bytes[..])).read_info().unwrap();
    assert_eq!((r.info().width, r.info().height), (320, 320));
    assert!(r.info().animation_control.is_some_and(|a| a.num_frames > 1), "animated");
}

fn have(tool: &str) -> bool {
    std::process::Command::new(tool).arg("-version").output().is_ok_and(|o| o.status.success())
}

#[test]
fn the_telegram_video_preset_meets_its_rules_as_ffprobe_reads_them() {
    if !(have("ffmpeg") && have("ffprobe")) {
        eprintln!("SKIPPED LOUDLY: ffmpeg or ffprobe is missing (scripts/setup.sh installs them)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let out = dir.path().join("v.webm");
    ok(&animate(&gif, &out, &["--preset", "telegram-video"]));
    assert!(std::fs::metadata(&out).unwrap().len() <= 256_000);
    let p = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-show_streams", "-show_format", "-of", "json"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(p.status.success());
    let j: serde_json::Value = serde_json::from_slice(&p.stdout).unwrap();
    let streams = j["streams"].as_array().unwrap();
    assert_eq!(streams.len(), 1, "one video stream, no audio");
    let v = &streams[0];
    assert_eq!(v["codec_name"], "vp9");
    assert_eq!((v["width"].as_u64(), v["height"].as_u64()), (Some(512), Some(512)));
    let rate: Vec<f64> = v["r_frame_rate"].as_str().unwrap().split('/').map(|x| x.parse().unwrap()).collect();
    // The sample's own 80 ms frames: 12.5 fps, at most Telegram's 30.
    assert!((rate[0] / rate[1] - 12.5).abs() < 1e-9, "{rate:?}");
    let dur: f64 = j["format"]["duration"].as_str().unwrap().parse().unwrap();
    assert!(dur <= 3.0 + 1e-3, "{dur} s");
}

#[test]
fn preset_and_interpolate_misuse_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let cases: [(&str, &[&str], &str); 6] = [
        ("x.gif", &["--preset", "telegram"], "--preset telegram writes tgs (.tgs)"),
        ("x.png", &["--preset", "discord"], "name the output x.apng"),
        ("x.tgs", &["--preset", "whatsapp", "--format", "tgs"], "--preset whatsapp writes webp"),
        ("x.tgs", &["--preset", "snapchat"], "one of telegram, telegram-video, whatsapp, discord"),
        ("x.webp", &["--preset", "whatsapp", "--quality", "60"], "--quality: expected none with the whatsapp preset"),
        ("x.gif", &["--interpolate"], "--interpolate: expected false for gif: it is for the vector outputs"),
    ];
    for (name, args, want) in cases {
        let out = dir.path().join(name);
        let o = animate(&gif, &out, args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {name}");
    }
    // The WebP preset with --interpolate: a raster output.
    let o = animate(&gif, &dir.path().join("y.webp"), &["--preset", "whatsapp", "--interpolate"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_sticker_that_cannot_fit_says_by_how_much_exits_3_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let line = "The quick brown fox jumps over the lazy dog again and again";
    let out = dir.path().join("long.tgs");
    let text = [line; 3].join("\\n");
    let o = wakey()
        .args(["animate", "-q", "--size", "40", "--preset", "telegram", "--text", text.as_str(), "--gif"])
        .arg(&gif)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("cannot be made small enough") && err.contains("over the budget of 64000"), "{err}");
    // "the smallest try was S bytes, O bytes over": O = S - 64000.
    let num = |after: &str| -> u64 {
        let rest = &err[err.find(after).unwrap() + after.len()..];
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    assert_eq!(num("the smallest try was ") - 64_000, num(" bytes, "));
    assert!(!out.exists());
}

#[test]
fn interpolate_reaches_svg_and_lottie_from_animate_and_render() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let svg = dir.path().join("s.svg");
    ok(&animate(&gif, &svg, &["--interpolate"]));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("calcMode=\"linear\"") && !text.contains("calcMode=\"discrete\""));
    let project = dir.path().join("p.json");
    ok(&animate(&gif, &project, &[]));
    let lottie = dir.path().join("s.lottie.json");
    let o = wakey().args(["render", "-q"]).arg(&project).arg("-o").arg(&lottie).arg("--interpolate").output().unwrap();
    ok(&o);
    let d: serde_json::Value = serde_json::from_slice(&std::fs::read(&lottie).unwrap()).unwrap();
    assert_eq!(d["fr"].as_f64(), Some(60.0), "interpolated Lottie plays at 60 fps");
    let plain = dir.path().join("plain.lottie.json");
    ok(&wakey().args(["render", "-q"]).arg(&project).arg("-o").arg(&plain).output().unwrap());
    let d: serde_json::Value = serde_json::from_slice(&std::fs::read(&plain).unwrap()).unwrap();
    assert_eq!(d["fr"].as_f64(), Some(25.0), "held frames: the 80 ms frames' own rate");
    // render --preset from the saved project.
    let st = dir.path().join("p.tgs");
    ok(&wakey()
        .args(["render", "-q"])
        .arg(&project)
        .arg("-o")
        .arg(&st)
        .args(["--preset", "telegram"])
        .output()
        .unwrap());
    assert_telegram(&st);
}

#[test]
fn batch_rows_take_preset_and_interpolate_columns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sample(d);
    let csv = "gif,text,output,preset,interpolate\nblob.gif,Hi,a.tgs,telegram,true\nblob.gif,Yo,b.svg,,true\n";
    std::fs::write(d.join("jobs.csv"), csv).unwrap();
    let o = wakey().arg("batch").arg(d.join("jobs.csv")).output().unwrap();
    ok(&o);
    assert_telegram(&d.join("a.tgs"));
    assert!(std::fs::read_to_string(d.join("b.svg")).unwrap().contains("calcMode=\"linear\""));
}

#[test]
fn help_names_the_presets_and_shows_examples() {
    let o = wakey().args(["animate", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&o.stdout);
    for want in [
        "--preset <PRESET>",
        "--interpolate",
        "telegram-video",
        "whatsapp",
        "discord",
        "--preset telegram -o hi.tgs",
        "--interpolate -o smooth.svg",
        "-o hi.tgs",
        ".tgs (Telegram sticker)",
    ] {
        assert!(h.contains(want), "animate --help lacks '{want}'");
    }
    let o = wakey().args(["render", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(h.contains("--preset discord -o hello.apng") && h.contains("--interpolate"), "{h}");
}
