//! The FOMM detector through the API (`cargo test -p wakey-server --features fomm`), with
//! the tiny fixture weights in /work/shared (skipped with a note when they are absent).
#![cfg(feature = "fomm")]

use axum::body::Body;
use axum::http::{header, Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::{json, Value};
use tower::ServiceExt;
use wakey_server::{AppState, Config};

mod common;
use common::sample_gif;

const WEIGHTS: &str = "../../../shared/data/fomm/fomm-kp-detector-tiny.safetensors";

async fn call(router: &axum::Router, req: Request<Body>) -> (StatusCode, Value) {
    let res = router.clone().oneshot(req).await.unwrap();
    let status = res.status();
    let body = res.into_body().collect().await.unwrap().to_bytes();
    (status, serde_json::from_slice(&body).unwrap_or(Value::Null))
}

fn post(uri: &str, body: &Value) -> Request<Body> {
    Request::post(uri).header(header::CONTENT_TYPE, "application/json").body(Body::from(body.to_string())).unwrap()
}

#[tokio::test]
async fn fomm_tracks_and_drives_text_with_its_own_key_points() {
    let weights = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(WEIGHTS);
    if !weights.exists() {
        eprintln!("skipped: no fixture weights at {}", weights.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let config =
        Config { data_dir: dir.path().to_path_buf(), workers: 1, fomm_weights: Some(weights), ..Default::default() };
    let router = wakey_server::router(AppState::new(config).unwrap());
    let (_, h) = call(&router, Request::get("/api/health").body(Body::empty()).unwrap()).await;
    assert_eq!(h["detectors"], json!(["tracker", "fomm"]));
    let (st, u) = call(&router, Request::post("/api/uploads?name=b.gif").body(Body::from(sample_gif())).unwrap()).await;
    assert_eq!(st, StatusCode::CREATED);
    let gif = u["id"].as_str().unwrap();

    let (st, t) = call(&router, post("/api/track", &json!({"gif": gif, "detector": "fomm"}))).await;
    assert_eq!(st, StatusCode::OK, "{t}");
    let frames = t["keypoints"]["keypoints"].as_array().unwrap();
    assert_eq!(frames.len(), 24);
    let n = frames[0].as_array().unwrap().len();
    assert!(n > 0);
    for f in frames {
        for p in f.as_array().unwrap() {
            let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            assert!((0.0..=256.0).contains(&x) && (0.0..=256.0).contains(&y), "in GIF pixels: {p}");
        }
    }
    let (_, tr) = call(&router, post("/api/track", &json!({"gif": gif}))).await;
    assert_ne!(tr["keypoints"], t["keypoints"], "the tracker and FOMM differ");

    let job =
        |detector: &str| json!({"gif": gif, "text": {"text": "Hi"}, "detector": detector, "params": {"smoothness": 0}});
    let (st, pf) = call(&router, post("/api/preview", &job("fomm"))).await;
    assert_eq!(st, StatusCode::OK, "{pf}");
    let (_, pt) = call(&router, post("/api/preview", &job("tracker"))).await;
    assert_eq!(pf["frames"].as_array().unwrap().len(), 24);
    assert_eq!(pf["text_keypoints"][0].as_array().unwrap().len(), 2 * n, "the text has FOMM's key points");
    assert_ne!(pf["frames"], pt["frames"], "FOMM's key points drive a different animation");
    // Corrected key points are used as the driving ones.
    let mut kp = t["keypoints"].clone();
    for f in kp["keypoints"].as_array_mut().unwrap().iter_mut().skip(12) {
        f[0][0] = json!(f[0][0].as_f64().unwrap() * 0.5);
    }
    let mut edited = job("fomm");
    edited["keypoints"] = kp;
    let (st, pe) = call(&router, post("/api/preview", &edited)).await;
    assert_eq!(st, StatusCode::OK, "{pe}");
    assert_ne!(pe["frames"][20], pf["frames"][20]);
    let (st, p) = call(&router, post("/api/projects", &job("fomm"))).await;
    assert_eq!(st, StatusCode::CREATED, "{p}");
}
