//! Driving inputs beyond GIF through the `wakey` binary: the sample as APNG, animated WebP
//! and MP4 drives `keypoints` and `animate` like the GIF; truncated, garbage and hostile files
//! fail with a readable message, a non-zero exit code, no panic and no output written.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn wakey() -> Command {
    let mut c = Command::cargo_bin("wakey").unwrap();
    c.arg("-q");
    c
}

/// The bundled sample (24 frames of 80 ms) as GIF, APNG and WebP, encoded by wakey-render.
fn sample_in(dir: &Path) -> [(&'static str, PathBuf); 3] {
    let (frames, delays) = wakey::sample::frames();
    let put = |name: &str, bytes: Vec<u8>| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    [
        ("gif", put("s.gif", wakey::render::encode_gif(&frames, &delays, &Default::default()).unwrap())),
        ("apng", put("s.apng", wakey::render::encode_apng_loops(&frames, &delays, 0).unwrap())),
        ("webp", put("s.webp", wakey::render::encode_webp_loops(&frames, &delays, 0).unwrap())),
    ]
}

/// `wakey keypoints` on an input: the key points of every frame.
fn keypoints(input: &Path) -> Vec<Vec<[f64; 2]>> {
    let out = wakey().args(["keypoints", "-o", "-", "--gif"]).arg(input).output().unwrap();
    assert!(out.status.success(), "{}: {}", input.display(), String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    serde_json::from_value(v["keypoints"].clone()).unwrap()
}

fn worst_gap(a: &[Vec<[f64; 2]>], b: &[Vec<[f64; 2]>]) -> f64 {
    assert_eq!(a.len(), b.len(), "frame counts");
    a.iter().flatten().zip(b.iter().flatten()).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(0.0, f64::max)
}

#[test]
fn apng_and_webp_drive_like_the_gif() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = sample_in(dir.path());
    let gif = keypoints(&inputs[0].1);
    assert_eq!(gif.len(), 24);
    for (name, path) in &inputs[1..] {
        let gap = worst_gap(&gif, &keypoints(path));
        assert!(gap <= 1.0, "{name}: key points {gap} px from the GIF's");
        // And through the whole pipeline, with a name that says nothing of the format.
        let renamed = dir.path().join(format!("driving-{name}.bin"));
        std::fs::copy(path, &renamed).unwrap();
        let out = dir.path().join(format!("{name}.json"));
        let o = wakey()
            .args(["animate", "--text", "Hi", "--size", "40", "--gif"])
            .arg(&renamed)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let p: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        assert_eq!(p["animation"]["frames"].as_array().unwrap().len(), 24, "{name}");
        assert!(p["animation"]["delays_ms"].as_array().unwrap().iter().all(|d| d == 80), "{name}");
    }
}

fn have(tool: &str) -> bool {
    std::process::Command::new(tool).arg("-version").output().is_ok_and(|o| o.status.success())
}

#[test]
fn an_mp4_drives_through_ffmpeg_and_a_missing_ffmpeg_says_so() {
    if !(have("ffmpeg") && have("ffprobe")) {
        eprintln!("SKIPPED LOUDLY: ffmpeg or ffprobe is missing (scripts/setup.sh installs them)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let inputs = sample_in(dir.path());
    let mp4 = dir.path().join("s.mp4");
    let st = std::process::Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-i"])
        .arg(&inputs[0].1)
        .args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "12"])
        .arg(&mp4)
        .status()
        .unwrap();
    assert!(st.success());
    let gif = keypoints(&inputs[0].1);
    let video = keypoints(&mp4);
    assert_eq!(video.len(), gif.len(), "every frame of the video");
    // H.264's chroma subsampling and ringing move the tracker's points a little; issue #19's
    // bar is 2 px. With the continuous silhouette fit (23 Dec 2026) the mean was 1.74 px (3.5
    // px with the grid-search fit), and is 1.95 px since the limb-end core is also tried
    // turned by 1.5 rad; single points can still be far off where the waving arm is matched
    // with low confidence (docs/motion.md has the figures).
    let gaps: Vec<f64> =
        gif.iter().flatten().zip(video.iter().flatten()).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).collect();
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    assert!(mean <= 2.0, "MP4 key points {mean} px from the GIF's on average (bar: 2 px)");
    let out = dir.path().join("v.tgs");
    let o = wakey().args(["animate", "--text", "Hi", "--gif"]).arg(&mp4).arg("-o").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Without ffmpeg: exit 1 (a missing tool, not bad input), the install hint, nothing written.
    let out = dir.path().join("none.gif");
    let o = wakey()
        .env("WAKEY_FFMPEG", "/nonexistent/ffmpeg")
        .args(["animate", "--text", "Hi", "--gif"])
        .arg(&mp4)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("needs ffmpeg") && err.contains("install"), "{err}");
    assert!(!out.exists());
}

#[test]
fn truncated_garbage_and_hostile_inputs_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = sample_in(dir.path());
    let apng = std::fs::read(&inputs[1].1).unwrap();
    let webp = std::fs::read(&inputs[2].1).unwrap();
    // WebPs whose header claims a 9000 × 9000 canvas (over the 4096 px limit) and a
    // 100000 × 100000 one (over WebP's own 16384; image-webp refuses it). VP8X holds
    // width - 1 and height - 1 in 24 bits each.
    assert_eq!(&webp[12..16], b"VP8X", "an animated WebP starts with VP8X");
    let claim = |side: u32| {
        let mut w = webp.clone();
        let b = (side - 1).to_le_bytes();
        w[24..27].copy_from_slice(&b[..3]);
        w[27..30].copy_from_slice(&b[..3]);
        w
    };
    let mut garbage = b"RIFF\x10\x00\x00\x00WEBP".to_vec();
    garbage.extend((0..4000u32).map(|i| (i * 7919 % 251) as u8));
    let mut fake_mp4 = b"\x00\x00\x00\x18ftypisom".to_vec();
    fake_mp4.extend((0..4000u32).map(|i| (i * 31 % 253) as u8));
    let cases: Vec<(&str, Vec<u8>, i32, &str)> = vec![
        ("cut.apng", apng[..apng.len() / 2].to_vec(), 3, "PNG is corrupt or truncated"),
        ("cut.webp", webp[..webp.len() / 2].to_vec(), 3, "WebP is corrupt or truncated"),
        ("head.webp", webp[..20].to_vec(), 3, "WebP"),
        ("garbage.webp", garbage, 3, "WebP"),
        ("noise.apng", (0..5000u32).map(|i| (i * 13 % 256) as u8).collect(), 3, "not an animation Wakey reads"),
        ("big.webp", claim(9000), 4, "--max-width"),
        ("huge.webp", claim(100_000), 3, "too large"),
        ("fake.mp4", fake_mp4, if have("ffprobe") { 3 } else { 1 }, "MP4"),
    ];
    for (name, bytes, code, want) in cases {
        let input = dir.path().join(name);
        std::fs::write(&input, bytes).unwrap();
        let out = dir.path().join(format!("{name}.gif"));
        let o = wakey().args(["animate", "--text", "Hi", "--gif"]).arg(&input).arg("-o").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert_eq!(o.status.code(), Some(code), "{name}: {err}");
        assert!(err.starts_with("error: ") && err.contains(name) && err.contains(want), "{name}: {err}");
        assert!(!out.exists(), "{name}: an output was written");
    }
}
