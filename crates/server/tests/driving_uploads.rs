//! Driving animations beyond GIF through the upload API (issue #19): APNG and animated WebP
//! are stored as they are, a video (MP4, WebM) through ffmpeg as the APNG of its frames, and a
//! corrupt one of each is refused with nothing stored.

mod common;

use axum::http::{header, Method, StatusCode};
use common::*;
use serde_json::{json, Value};

/// The bundled sample's frames as APNG and as lossless WebP.
fn sample_as(format: &str) -> Vec<u8> {
    let gif = wakey::Limits::default().decode_gif(&sample_gif()).unwrap();
    let (frames, delays) = (wakey::gif_frames(&gif), wakey::gif_delays(&gif));
    match format {
        "apng" => wakey::render::encode_apng(&frames, &delays).unwrap(),
        "webp" => wakey::render::encode_webp(&frames, &delays).unwrap(),
        _ => unreachable!(),
    }
}

async fn uploaded(app: &App, name: &str, bytes: Vec<u8>) -> Value {
    let r = upload(app, name, bytes).await;
    assert_eq!(r.status, StatusCode::CREATED, "{name}: {}", String::from_utf8_lossy(&r.body));
    r.json()
}

/// The tracked key points, per frame.
async fn track(app: &App, id: &str) -> Vec<Vec<[f64; 2]>> {
    let r = post_json(app, Method::POST, "/api/track", &json!({"gif": id})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let v = r.json();
    v["keypoints"]["keypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_array().unwrap().iter().map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]).collect())
        .collect()
}

/// The mean distance between `a`'s and `b`'s key points over every frame, each of `a`'s
/// matched to `b`'s nearest on frame 1 (a decoder's few changed pixels can swap the order in
/// which two alike limb ends are placed; the points are the same).
fn mean_gap(a: &[Vec<[f64; 2]>], b: &[Vec<[f64; 2]>]) -> f64 {
    assert_eq!((a.len(), a[0].len()), (b.len(), b[0].len()), "the same frames and key points");
    let d = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
    let order: Vec<usize> = a[0]
        .iter()
        .map(|&p| (0..b[0].len()).min_by(|&i, &j| d(p, b[0][i]).total_cmp(&d(p, b[0][j]))).unwrap())
        .collect();
    let gaps: Vec<f64> =
        a.iter().zip(b).flat_map(|(fa, fb)| fa.iter().zip(&order).map(|(&p, &k)| d(p, fb[k]))).collect();
    gaps.iter().sum::<f64>() / gaps.len() as f64
}

#[tokio::test]
async fn apng_and_webp_uploads_drive_like_the_gif() {
    let app = app();
    let gif = uploaded(&app, "s.gif", sample_gif()).await;
    let gif_points = track(&app, gif["id"].as_str().unwrap()).await;
    let first_frame = get(&app, &format!("/api/uploads/{}/frames/0", gif["id"].as_str().unwrap())).await.body;
    for (format, mime) in [("apng", "image/png"), ("webp", "image/webp")] {
        let bytes = sample_as(format);
        let u = uploaded(&app, &format!("s.{format}"), bytes.clone()).await;
        let id = u["id"].as_str().unwrap();
        assert_eq!(u["kind"], "gif", "{format}: a driving animation");
        assert_eq!(u["warnings"], json!([]), "{format}: stored as it is");
        assert_eq!((&u["width"], &u["height"], &u["frames"]), (&gif["width"], &gif["height"], &gif["frames"]));
        // Stored and served as uploaded, with its own type (browsers show both animated).
        let file = get(&app, &format!("/api/uploads/{id}")).await;
        assert_eq!(file.body, bytes, "{format}");
        assert_eq!(file.headers[header::CONTENT_TYPE], mime, "{format}");
        // Lossless: the same frames as the GIF, so the same key points.
        assert_eq!(get(&app, &format!("/api/uploads/{id}/frames/0")).await.body, first_frame, "{format}");
        let points = track(&app, id).await;
        assert!(mean_gap(&points, &gif_points) < 1e-9, "{format}: the GIF's key points");
        // A whole job from it.
        let r = post_json(&app, Method::POST, "/api/preview", &json!({"gif": id, "text": {"text": "Hi"}})).await;
        assert_eq!(r.status, StatusCode::OK, "{format}: {}", String::from_utf8_lossy(&r.body));
    }
    // Cut in half or mangled: a clear 422 or 415, and nothing new stored.
    let before = get(&app, "/api/uploads").await.json()["uploads"].as_array().unwrap().len();
    for (name, bytes) in [
        ("cut.apng", sample_as("apng")[..3000].to_vec()),
        ("cut.webp", sample_as("webp")[..3000].to_vec()),
        ("head.webp", sample_as("webp")[..20].to_vec()),
        ("fake.png", [b"\x89PNG\r\n\x1a\n".as_slice(), &[7; 200]].concat()),
    ] {
        let r = upload(&app, name, bytes).await;
        assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{name}: {}", String::from_utf8_lossy(&r.body));
        let message = r.json()["message"].as_str().unwrap().to_string();
        assert!(message.contains("PNG") || message.contains("WebP"), "{name}: {message}");
    }
    assert_eq!(get(&app, "/api/uploads").await.json()["uploads"].as_array().unwrap().len(), before);
    // Over the frame limit, whatever the format.
    let small = app_with(|c| c.limits.max_frames = 3);
    let r = upload(&small, "long.webp", sample_as("webp")).await;
    assert_eq!((r.status, r.error().as_str()), (StatusCode::UNPROCESSABLE_ENTITY, "limit"));
}

fn have(tool: &str) -> bool {
    std::process::Command::new(tool).arg("-version").output().is_ok_and(|o| o.status.success())
}

/// The sample through ffmpeg: H.264 MP4 as GIPHY serves it, and VP9 WebM.
fn sample_video(dir: &std::path::Path, name: &str, codec: &[&str]) -> Vec<u8> {
    let gif = dir.join("s.gif");
    std::fs::write(&gif, sample_gif()).unwrap();
    let out = dir.join(name);
    let st = std::process::Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-i"])
        .arg(&gif)
        .args(codec)
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "ffmpeg made {name}");
    std::fs::read(out).unwrap()
}

#[tokio::test]
async fn a_video_upload_is_stored_as_the_apng_of_its_frames() {
    if !(have("ffmpeg") && have("ffprobe")) {
        eprintln!("SKIPPED LOUDLY: ffmpeg or ffprobe is missing (scripts/setup.sh installs them)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let app = app();
    let gif = uploaded(&app, "s.gif", sample_gif()).await;
    let gif_points = track(&app, gif["id"].as_str().unwrap()).await;
    let mp4 = sample_video(dir.path(), "s.mp4", &["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "12"]);
    let webm = sample_video(dir.path(), "s.webm", &["-c:v", "libvpx-vp9", "-pix_fmt", "yuva420p", "-b:v", "1M"]);
    // Issue #19's bar is 2 px for MP4; VP9 at this bit rate gave 1.76 px (2026-12-23).
    for (name, bytes, bar) in [("s.mp4", mp4.clone(), 2.0), ("s.webm", webm, 2.5)] {
        let u = uploaded(&app, name, bytes).await;
        let id = u["id"].as_str().unwrap();
        assert_eq!(u["kind"], "gif");
        assert_eq!(u["name"], name, "the name the user gave");
        assert_eq!((&u["width"], &u["height"], &u["frames"]), (&gif["width"], &gif["height"], &gif["frames"]));
        let warning = u["warnings"][0].as_str().unwrap_or_default();
        assert!(warning.contains("converted to an animated PNG"), "{name}: {}", u["warnings"]);
        // What is stored is an APNG that decodes without ffmpeg, frame for frame.
        let file = get(&app, &format!("/api/uploads/{id}")).await;
        assert_eq!(file.headers[header::CONTENT_TYPE], "image/png");
        let apng = wakey::Limits::default().decode_animation_with(&file.body, None).unwrap();
        assert_eq!(apng.frames.len() as u64, gif["frames"].as_u64().unwrap());
        let frame = get(&app, &format!("/api/uploads/{id}/frames/3")).await;
        assert_eq!(frame.status, StatusCode::OK);
        // Key points close to the GIF's (issue #19: MP4 within 2 px on average).
        let gap = mean_gap(&track(&app, id).await, &gif_points);
        assert!(gap <= bar, "{name}: key points {gap:.2} px from the GIF's on average (bar {bar} px)");
    }
    // A video cut short: 422, nothing stored.
    let before = get(&app, "/api/uploads").await.json()["uploads"].as_array().unwrap().len();
    let r = upload(&app, "cut.mp4", mp4[..mp4.len() / 3].to_vec()).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", String::from_utf8_lossy(&r.body));
    assert!(r.json()["message"].as_str().unwrap().contains("MP4"), "{}", r.json());
    // Without ffmpeg (the only test in this file that changes the environment): 415 with
    // its own code and the install hint, nothing stored.
    std::env::set_var("WAKEY_FFMPEG", "/nonexistent/ffmpeg");
    let r = upload(&app, "again.mp4", [mp4.as_slice(), b"x"].concat()).await;
    std::env::remove_var("WAKEY_FFMPEG");
    assert_eq!(r.status, StatusCode::UNSUPPORTED_MEDIA_TYPE, "{}", String::from_utf8_lossy(&r.body));
    assert_eq!(r.error(), "no_video_decoder");
    assert!(r.json()["message"].as_str().unwrap().contains("install"), "{}", r.json());
    assert_eq!(get(&app, "/api/uploads").await.json()["uploads"].as_array().unwrap().len(), before);
}
