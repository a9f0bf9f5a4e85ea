//! Word clouds and SVG uploads through the API (docs/webapp.md), good and bad input.

use axum::http::{header, Method, StatusCode};
use serde_json::{json, Value};

mod common;
use common::*;

const SVG: &str = r##"<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="120" height="80" viewBox="0 0 120 80">
  <rect x="10" y="10" width="50" height="50" fill="#e63946"/>
  <path d="M70 70 L100 20 L110 70" fill="none" stroke="#1d3557" stroke-width="6"/>
  <linearGradient id="g"><stop offset="0" stop-color="red"/><stop offset="1" stop-color="blue"/></linearGradient>
  <circle cx="90" cy="40" r="10" fill="url(#g)"/>
</svg>"##;

fn cloud_job(gif: &str, source: Value) -> Value {
    json!({"gif": gif, "source": source})
}

#[tokio::test]
async fn word_cloud_previews_saves_and_exports() {
    let app = app();
    let gif = gif_id(&app).await;
    let words = "wakey wakey wakey wakey rise rise rise shine shine morning coffee coffee";
    for deform in [false, true] {
        let job = cloud_job(
            &gif,
            json!({"kind": "wordcloud", "words": words, "palette": "ocean", "aspect": "1:1", "deform_glyphs": deform}),
        );
        let r = post_json(&app, Method::POST, "/api/preview", &job).await;
        assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
        let p = r.json();
        let parts = p["outline"]["parts"].as_array().unwrap();
        // One part per glyph of the five distinct words, each coloured from the palette.
        let letters: usize = ["wakey", "rise", "shine", "morning", "coffee"].iter().map(|w| w.len()).sum();
        assert_eq!(parts.len(), letters, "{deform}");
        assert!(parts.iter().all(|p| p["fill"].as_str().is_some_and(|f| f.starts_with("rgba("))));
        let frames = p["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 24);
        assert_ne!(frames[0], frames[12], "the cloud moves (deform_glyphs = {deform})");
        let b = p["bounds"].as_array().unwrap();
        let (w, h) = (b[2].as_f64().unwrap() - b[0].as_f64().unwrap(), b[3].as_f64().unwrap() - b[1].as_f64().unwrap());
        assert!(w / h > 0.4 && w / h < 2.5, "a 1:1 cloud is roughly square: {w} x {h}");
    }
    let job = cloud_job(&gif, json!({"kind": "wordcloud", "words": "sun,5\nmoon,2\nstars,1", "csv": true}));
    let r = post_json(&app, Method::POST, "/api/projects", &job).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let v = r.json();
    assert_eq!(v["title"], "sun moon stars");
    let id = v["id"].as_i64().unwrap();
    let r = get(&app, &format!("/api/projects/{id}/export?format=gif")).await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(r.body.starts_with(b"GIF89a"));
    let r = get(&app, &format!("/api/projects/{id}/export?format=svg")).await;
    assert!(String::from_utf8_lossy(&r.body).contains("<svg"));
}

#[tokio::test]
async fn word_cloud_bad_input_is_refused_clearly() {
    let app = app();
    let gif = gif_id(&app).await;
    let cases = [
        (json!({"kind": "wordcloud", "words": ""}), "no words"),
        (json!({"kind": "wordcloud", "words": "the and of 42"}), "no words"),
        (json!({"kind": "wordcloud", "words": "a,b,c\nx", "csv": true}), ""),
        (json!({"kind": "wordcloud", "words": "hello world", "palette": "nope"}), "palette"),
        (json!({"kind": "wordcloud", "words": "hello world", "aspect": "0:3"}), ""),
        (json!({"kind": "wordcloud", "words": "hello world", "top": 0}), "top"),
        (json!({"kind": "wordcloud", "words": "x ".repeat(60_000)}), "limit"),
    ];
    for (source, needle) in cases {
        let r = post_json(&app, Method::POST, "/api/preview", &cloud_job(&gif, source.clone())).await;
        assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{source}: {}", String::from_utf8_lossy(&r.body));
        assert_eq!(r.error(), "invalid");
        assert!(r.json()["message"].as_str().unwrap().contains(needle), "{source}: {}", r.json());
    }
    let r = post_json(&app, Method::POST, "/api/preview", &cloud_job(&gif, json!({"kind": "sphere"}))).await;
    assert_eq!(r.status.as_u16() / 100, 4, "an unknown source kind is a client error");
}

#[tokio::test]
async fn svg_upload_previews_with_fills_and_strokes() {
    let app = app();
    let gif = gif_id(&app).await;
    let r = upload(&app, "shape.svg", SVG.as_bytes().to_vec()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let u = r.json();
    assert_eq!(u["kind"], "svg");
    assert_eq!(u["frames"], 3, "three visible paths");
    assert!(!u["warnings"].as_array().unwrap().is_empty(), "the gradient is flattened with a warning: {u}");
    let id = u["id"].as_str().unwrap().to_string();
    let listed = get(&app, "/api/uploads?kind=svg").await.json();
    assert_eq!(listed["uploads"][0]["id"], id.as_str());
    let r = get(&app, &format!("/api/uploads/{id}")).await;
    assert_eq!(r.headers[header::CONTENT_TYPE], "image/svg+xml");

    let job = json!({"gif": gif, "source": {"kind": "svg", "svg": id}});
    let r = post_json(&app, Method::POST, "/api/preview", &job).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let p = r.json();
    let parts = p["outline"]["parts"].as_array().unwrap();
    assert_eq!(parts.len(), 3);
    assert_eq!(parts[0]["filled"], true);
    assert!(parts[0]["stroke"].is_null());
    assert_eq!(parts[1]["filled"], false, "fill=none is kept");
    assert_eq!(parts[1]["stroke"]["width"].as_f64().map(|w| w > 0.0), Some(true), "{}", parts[1]);
    assert_eq!(p["font"]["source"], "svg:shape.svg");
    let frames = p["frames"].as_array().unwrap();
    assert_ne!(frames[0], frames[12]);

    let r = post_json(&app, Method::POST, "/api/projects", &job).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let pid = r.json()["id"].as_i64().unwrap();
    let r = get(&app, &format!("/api/projects/{pid}/export?format=svg")).await;
    let svg = String::from_utf8_lossy(&r.body);
    assert!(svg.contains("stroke"), "the stroke reaches the export");
}

#[tokio::test]
async fn bad_svgs_are_refused_clearly() {
    let app = app();
    let gif = gif_id(&app).await;
    let no_paths =
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"><text x="1" y="5">hi</text></svg>"#;
    let r = upload(&app, "empty.svg", no_paths.as_bytes().to_vec()).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", String::from_utf8_lossy(&r.body));
    assert_eq!(r.error(), "invalid");
    let broken = r#"<svg xmlns="http://www.w3.org/2000/svg"><rect width="5" height="5"#;
    let r = upload(&app, "broken.svg", broken.as_bytes().to_vec()).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    let r = upload(&app, "notes.txt", b"just some notes, not a drawing".to_vec()).await;
    assert_eq!(r.status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    assert_eq!(r.error(), "unsupported_type");
    let mut big = String::from(r#"<svg xmlns="http://www.w3.org/2000/svg"><!--"#);
    big.push_str(&"x".repeat(wakey_server::MAX_SVG_BYTES));
    big.push_str(r#"--><rect width="5" height="5"/></svg>"#);
    let r = upload(&app, "big.svg", big.into_bytes()).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(r.json()["message"].as_str().unwrap().contains("limit"), "{}", r.json());
    // Nothing refused was stored.
    assert!(get(&app, "/api/uploads?kind=svg").await.json()["uploads"].as_array().unwrap().is_empty());
    // A GIF id is no SVG, and an unknown id is not found.
    let r = post_json(&app, Method::POST, "/api/preview", &json!({"gif": gif, "source": {"kind": "svg", "svg": gif}}))
        .await;
    assert_eq!(r.status.as_u16() / 100, 4, "{}", String::from_utf8_lossy(&r.body));
    let r = post_json(
        &app,
        Method::POST,
        "/api/preview",
        &json!({"gif": gif, "source": {"kind": "svg", "svg": "0".repeat(64)}}),
    )
    .await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn fomm_without_weights_is_refused_clearly() {
    let app = app();
    let gif = gif_id(&app).await;
    let h = get(&app, "/api/health").await.json();
    assert_eq!(h["detectors"], json!(["tracker"]), "no FOMM without --fomm-weights");
    let r = post_json(&app, Method::POST, "/api/track", &json!({"gif": gif, "detector": "fomm"})).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(r.json()["message"].as_str().unwrap().contains("--fomm-weights"), "{}", r.json());
    let r =
        post_json(&app, Method::POST, "/api/preview", &json!({"gif": gif, "text": {"text": "Hi"}, "detector": "fomm"}))
            .await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(r.error(), "invalid");
    let r = post_json(
        &app,
        Method::POST,
        "/api/preview",
        &json!({"gif": gif, "text": {"text": "Hi"}, "detector": "magic"}),
    )
    .await;
    assert_eq!(r.status.as_u16() / 100, 4);
}

#[cfg(not(feature = "fomm"))]
#[test]
fn fomm_weights_need_the_feature() {
    use wakey_server::{AppState, Config};
    let dir = tempfile::tempdir().unwrap();
    let config = Config {
        data_dir: dir.path().to_path_buf(),
        fomm_weights: Some("kp.safetensors".into()),
        ..Default::default()
    };
    let e = AppState::new(config).err().expect("refused without the feature");
    assert!(e.message.contains("--features fomm"), "{}", e.message);
}
