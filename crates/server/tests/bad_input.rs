//! The bad-input catalogue of issue #10 over HTTP: every entry is a request with its
//! expected status, JSON error code and a word of its message, and after each one the
//! server still answers `/api/health`. The inputs are built by `wakey_synth::bad` (shared
//! with the CLI's catalogue); the variable and CFF2 fonts are the text crate's fixtures
//! (`crates/text/tests/fixtures`, see its README).

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use serde_json::{json, Value};
use wakey_synth::bad;

mod common;
use common::*;

fn inter() -> Vec<u8> {
    std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../text/fonts/Inter-Bold.ttf")).unwrap()
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("{}/../text/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Checks status, error code and that the message mentions `word` (case-insensitive),
/// then that the server is still up.
async fn expect(app: &App, what: &str, r: Resp, status: StatusCode, code: &str, word: &str) -> Value {
    let body = String::from_utf8_lossy(&r.body).into_owned();
    assert_eq!(r.status, status, "{what}: {body}");
    let v = r.json();
    if status.is_client_error() || status.is_server_error() {
        assert_eq!(r.error(), code, "{what}: {v}");
        let msg = v["message"].as_str().unwrap().to_lowercase();
        assert!(msg.contains(&word.to_lowercase()), "{what}: '{word}' not in \"{msg}\"");
        assert!(!msg.contains("panick"), "{what}: {msg}");
    }
    let h = get(app, "/api/health").await;
    assert_eq!(h.status, StatusCode::OK, "{what}: the server is still up");
    v
}

async fn preview(app: &App, body: &Value) -> Resp {
    post_json(app, Method::POST, "/api/preview", body).await
}

/// A preview request with the key points given as raw JSON text (NaN is not JSON).
async fn preview_with_keypoints(app: &App, gif: &str, keypoints: &str) -> Resp {
    let body = format!("{{\"gif\":\"{gif}\",\"text\":{{\"text\":\"Hi\"}},\"keypoints\":{keypoints}}}");
    let req =
        Request::post("/api/preview").header(header::CONTENT_TYPE, "application/json").body(Body::from(body)).unwrap();
    send(app, req).await
}

fn uploads(v: &Value) -> usize {
    v["uploads"].as_array().map_or(0, Vec::len)
}

#[tokio::test]
async fn broken_and_hostile_gifs() {
    let app = app();
    let health = get(&app, "/api/health").await.json();
    let cases: Vec<(&str, Vec<u8>, StatusCode, &str, &str)> = vec![
        ("truncated", bad::truncated_gif(), StatusCode::UNPROCESSABLE_ENTITY, "invalid", "truncated"),
        ("corrupt LZW", bad::bad_lzw_gif(), StatusCode::UNPROCESSABLE_ENTITY, "invalid", "corrupt"),
        ("unknown block", bad::bad_block_gif(), StatusCode::UNPROCESSABLE_ENTITY, "invalid", "corrupt"),
        ("0 frames", bad::zero_frame_gif(), StatusCode::UNPROCESSABLE_ENTITY, "invalid", "no frames"),
        ("10,000 frames", bad::many_frames_gif(10_000), StatusCode::UNPROCESSABLE_ENTITY, "limit", "frame"),
        (
            "30,000×30,000 screen",
            bad::huge_screen_gif(30_000, 30_000),
            StatusCode::UNPROCESSABLE_ENTITY,
            "limit",
            "limit",
        ),
        ("LZW bomb", bad::bomb_gif(), StatusCode::UNPROCESSABLE_ENTITY, "limit", "limit"),
    ];
    for (what, bytes, status, code, word) in cases {
        let t = std::time::Instant::now();
        let r = upload(&app, "x.gif", bytes).await;
        expect(&app, what, r, status, code, word).await;
        // Refused from the header or the first frames, not after decoding everything.
        assert!(t.elapsed().as_secs_f64() < 20.0, "{what} took {:?}", t.elapsed());
    }
    // The 10,000-frame GIF's message names the limit.
    let r = upload(&app, "x.gif", bad::many_frames_gif(10_000)).await;
    if let Some(max) = health["limits"]["max_frames"].as_u64() {
        assert!(r.json()["message"].as_str().unwrap().contains(&max.to_string()), "{}", r.json());
    }
    // Other files behind a .gif name. The upload is recognised by its contents (as the CLI's
    // input), so a still PNG is the one-frame driving animation it is; the rest are refused.
    for (label, bytes) in bad::not_gifs() {
        let name = format!("{label}.gif");
        let r = upload(&app, &name, bytes);
        if label == "png" {
            let v = expect(&app, label, r.await, StatusCode::CREATED, "", "").await;
            assert_eq!((v["kind"].as_str(), v["frames"].as_u64()), (Some("gif"), Some(1)), "{v}");
            continue;
        }
        let (status, code, word) = if label == "empty" {
            (StatusCode::BAD_REQUEST, "bad_request", "empty")
        } else {
            (StatusCode::UNSUPPORTED_MEDIA_TYPE, "unsupported_type", "neither a driving animation")
        };
        expect(&app, label, r.await, status, code, word).await;
    }
    assert_eq!(uploads(&get(&app, "/api/uploads").await.json()), 1, "nothing refused was stored (the PNG is)");
    let files = std::fs::read_dir(app.state.config.data_dir.join("files")).unwrap().count();
    assert_eq!(files, 1, "and no file was left behind");

    // One frame: a still GIF is valid; it tracks and previews as one frame.
    let r = upload(&app, "still.gif", bad::one_frame_gif()).await;
    let v = expect(&app, "1 frame", r, StatusCode::CREATED, "", "").await;
    assert_eq!(v["frames"], 1);
    let id = v["id"].as_str().unwrap();
    let t = post_json(&app, Method::POST, "/api/track", &json!({"gif": id})).await;
    let t = expect(&app, "1 frame: track", t, StatusCode::OK, "", "").await;
    assert_eq!(t["keypoints"]["keypoints"].as_array().unwrap().len(), 1);
    let p = preview(&app, &json!({"gif": id, "text": {"text": "Hi"}})).await;
    let p = expect(&app, "1 frame: preview", p, StatusCode::OK, "", "").await;
    assert_eq!(p["frames"].as_array().unwrap().len(), 1);
}

#[tokio::test]
async fn broken_and_unusual_fonts() {
    let app = app();
    let gif = gif_id(&app).await;
    let inter = inter();
    for (what, bytes, word) in [
        ("truncated font", bad::truncated_font(&inter), "cut short"),
        ("garbled font", bad::garbled_font(&inter), "invalid font"),
        ("fake font", bad::fake_font(), "invalid font"),
    ] {
        let r = upload(&app, "f.ttf", bytes).await;
        expect(&app, what, r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", word).await;
    }
    assert_eq!(uploads(&get(&app, "/api/uploads?kind=font").await.json()), 0);

    // Variable, CFF2 and collection fonts are accepted and draw the text with their own
    // glyphs (the variable ones at their default instance).
    let shalom = "\u{05E9}\u{05B8}\u{05C1}\u{05DC}\u{05D5}\u{05B9}\u{05DD}"; // shin qamats shin-dot lamed vav holam final-mem
    for (what, bytes, text, glyphs) in [
        ("variable font", fixture("noto-sans-hebrew-wght.ttf"), shalom, 4),
        ("CFF2 font", fixture("cantarell-ascii-cff2.otf"), "Hi Wakey", 7),
        ("collection", bad::collection_from(&inter, 3).unwrap(), "Hi Wakey", 7),
    ] {
        let r = upload(&app, "f.ttf", bytes).await;
        let u = expect(&app, what, r, StatusCode::CREATED, "", "").await;
        assert_eq!(u["kind"], "font", "{what}");
        let family = u["family"].as_str().unwrap().to_string();
        let font = format!("upload:{}", u["id"].as_str().unwrap());
        let r = preview(&app, &json!({"gif": gif, "text": {"text": text}, "font": font})).await;
        let p = expect(&app, what, r, StatusCode::OK, "", "").await;
        assert_eq!(p["font"]["family"], family.as_str(), "{what}");
        let parts = p["outline"]["parts"].as_array().unwrap();
        assert!(parts.len() >= glyphs, "{what}: at least one part per letter ({})", parts.len());
        assert!(p["outline"]["points"].as_u64().unwrap() > 20, "{what}");
        if what == "CFF2 font" {
            let verbs: String =
                p["outline"]["contours"].as_array().unwrap().iter().map(|c| c["verbs"].as_str().unwrap()).collect();
            assert!(verbs.contains('C'), "{what}: cubic segments kept");
            let bundled = preview(&app, &json!({"gif": gif, "text": {"text": text}})).await.json();
            assert_ne!(p["rest"], bundled["rest"], "{what}: its own outlines, not the fallback's");
        }
        // A font that lacks glyphs: the rest comes from the bundled fallbacks, and what no
        // font has is a clear error naming the character.
        let r = preview(&app, &json!({"gif": gif, "text": {"text": format!("{text} xyz")}, "font": font})).await;
        expect(&app, &format!("{what}: missing glyphs"), r, StatusCode::OK, "", "").await;
        let r = preview(&app, &json!({"gif": gif, "text": {"text": format!("{text} \u{65E5}")}, "font": font})).await;
        expect(&app, &format!("{what}: no font has them"), r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "U+65E5")
            .await;
    }
}

#[tokio::test]
async fn hostile_text() {
    let app = app();
    let gif = gif_id(&app).await;
    let max = get(&app, "/api/health").await.json()["limits"]["max_text_chars"].as_u64();
    for (label, text) in bad::texts() {
        let r = preview(&app, &json!({"gif": gif, "text": {"text": text}})).await;
        match label {
            "empty" | "blank" => {
                expect(&app, label, r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "text").await;
            }
            "long-10000" => {
                let v = expect(&app, label, r, StatusCode::UNPROCESSABLE_ENTITY, "limit", "limit").await;
                if let Some(max) = max {
                    assert!(v["message"].as_str().unwrap().contains(&max.to_string()), "{v}");
                }
            }
            // The bundled fonts have no Hebrew, Arabic or emoji: a clear error naming the character.
            "rtl" | "emoji" => {
                expect(&app, label, r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "no font has a glyph for").await;
            }
            // Combining marks shape; control characters are dropped, CR LF starts a line.
            "combining" | "control" => {
                let v = expect(&app, label, r, StatusCode::OK, "", "").await;
                assert!(!v["outline"]["parts"].as_array().unwrap().is_empty());
                if label == "control" {
                    let lines: std::collections::BTreeSet<u64> =
                        v["outline"]["parts"].as_array().unwrap().iter().map(|p| p["line"].as_u64().unwrap()).collect();
                    assert_eq!(lines.len(), 2, "CR LF breaks the line once");
                }
            }
            other => panic!("a new text fixture '{other}': add its expectation here"),
        }
    }
    // Right-to-left text and emoji in a font that has them would shape; with a system
    // font that has Hebrew (DejaVu Sans, if installed) the RTL text draws.
    let r = preview(&app, &json!({"gif": gif, "text": {"text": bad::rtl_text()}, "font": "system:DejaVu Sans"})).await;
    if r.status == StatusCode::OK {
        assert!(!r.json()["outline"]["parts"].as_array().unwrap().is_empty());
    } else {
        // No such system font here, or no Arabic in it: still a clear 422.
        expect(&app, "rtl in DejaVu", r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "").await;
    }
    // Text over the limit on the other endpoints too (saving a project).
    let long = bad::long_text(10_000);
    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": gif, "text": {"text": long}})).await;
    expect(&app, "long text, project", r, StatusCode::UNPROCESSABLE_ENTITY, "limit", "limit").await;
}

#[tokio::test]
async fn bad_key_point_json() {
    let app = app();
    let gif = gif_id(&app).await;
    let tr = post_json(&app, Method::POST, "/api/track", &json!({"gif": gif})).await.json();
    let kp = &tr["keypoints"];
    let (w, h) = (kp["width"].as_u64().unwrap() as u32, kp["height"].as_u64().unwrap() as u32);
    let frames = kp["keypoints"].as_array().unwrap().len();
    // The valid base of the broken variants works.
    let r = preview_with_keypoints(&app, &gif, &bad::keypoints_json(w, h, frames, 10)).await;
    expect(&app, "valid key points", r, StatusCode::OK, "", "").await;

    let r = preview_with_keypoints(&app, &gif, &bad::keypoints_json_nan(w, h, frames, 10)).await;
    expect(&app, "NaN", r, StatusCode::BAD_REQUEST, "bad_request", "json").await;
    let r = preview_with_keypoints(&app, &gif, &bad::keypoints_json_wrong_frames(w, h, frames, 10)).await;
    let v = expect(&app, "wrong frame count", r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "frames").await;
    assert!(v["message"].as_str().unwrap().contains(&frames.to_string()), "names the GIF's count: {v}");
    for (label, json) in bad::keypoints_json_wrong_shapes(w, h, frames) {
        let r = preview_with_keypoints(&app, &gif, &json).await;
        // Syntax that cannot be key points is 400; well-formed JSON of the wrong shape is 422.
        let (status, code, word) = match label {
            "three-coordinates" => (StatusCode::BAD_REQUEST, "bad_request", "keypoints"),
            "ragged" => (StatusCode::UNPROCESSABLE_ENTITY, "invalid", "key points"),
            "flat" | "object" => (StatusCode::UNPROCESSABLE_ENTITY, "invalid", "keypoints"),
            "no-frames" => (StatusCode::UNPROCESSABLE_ENTITY, "invalid", "frames"),
            other => panic!("a new key point fixture '{other}': add its expectation here"),
        };
        expect(&app, label, r, status, code, word).await;
    }
    // Infinite and huge coordinates (JSON numbers, unlike NaN).
    let mut huge: Value = serde_json::from_str(&bad::keypoints_json(w, h, frames, 10)).unwrap();
    huge["keypoints"][0][0][0] = json!(1e308);
    let r = preview_with_keypoints(&app, &gif, &huge.to_string()).await;
    // Accepted or refused, but never a frame with NaN or infinite points (which JSON would
    // carry as null).
    if r.status == StatusCode::OK {
        let v = r.json();
        let all_finite = v["frames"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|f| f.as_array().unwrap())
            .all(|x| x.is_f64() || x.is_i64() || x.is_u64());
        assert!(all_finite, "a point of 1e308 left non-finite output");
    } else {
        expect(&app, "a coordinate of 1e308", r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "").await;
    }
    assert_eq!(get(&app, "/api/health").await.status, StatusCode::OK);
}

#[tokio::test]
async fn a_project_from_a_future_version() {
    let app = app();
    let gif = gif_id(&app).await;
    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": gif, "text": {"text": "Hi"}})).await;
    let created = expect(&app, "a project", r, StatusCode::CREATED, "", "").await;
    let pid = created["id"].as_i64().unwrap();
    // A data folder written by a newer Wakey (then opened by this one): the stored JSON
    // is replaced behind the server's back, as a downgrade would leave it.
    let current = serde_json::to_string(&created["project"]).unwrap();
    let future = bad::future_project_json(Some(&current), 99);
    let db = rusqlite::Connection::open(app.state.config.data_dir.join("wakey.sqlite3")).unwrap();
    db.execute("UPDATE projects SET json = ?1 WHERE id = ?2", rusqlite::params![future, pid]).unwrap();
    drop(db);
    for format in ["gif", "svg", "json"] {
        let r = get(&app, &format!("/api/projects/{pid}/export?format={format}")).await;
        let v =
            expect(&app, "future project export", r, StatusCode::UNPROCESSABLE_ENTITY, "invalid", "newer wakey").await;
        assert!(v["message"].as_str().unwrap().contains("99"), "{v}");
    }
    // Listing and reopening still work (the app shows the project, and saving it again
    // writes this version's file).
    assert_eq!(get(&app, "/api/projects").await.status, StatusCode::OK);
    let got = get(&app, &format!("/api/projects/{pid}")).await;
    assert_eq!(got.status, StatusCode::OK);
    assert_eq!(got.json()["project"]["version"], 99);
    let r = post_json(&app, Method::PUT, &format!("/api/projects/{pid}"), &json!({"gif": gif, "text": {"text": "Hi"}}))
        .await;
    expect(&app, "resave", r, StatusCode::OK, "", "").await;
    let r = get(&app, &format!("/api/projects/{pid}/export?format=json")).await;
    expect(&app, "export after resave", r, StatusCode::OK, "", "").await;
}
