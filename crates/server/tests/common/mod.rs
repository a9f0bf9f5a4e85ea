//! Helpers shared by the API tests: a router on a temporary data folder, requests
//! through `oneshot`, and the bundled sample GIF.
#![allow(dead_code, reason = "each test file uses its own subset")]

use std::sync::Arc;

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use axum::Router;
use http_body_util::BodyExt;
use serde_json::Value;
use tower::ServiceExt;
use wakey_server::{AppState, Config};

pub fn sample_gif() -> Vec<u8> {
    let s = wakey_synth::sample_blob();
    let frames: Vec<wakey::render::Rgba> = s
        .frames
        .iter()
        .map(|f| wakey::render::Rgba { width: s.width, height: s.height, data: f.rgba.clone() })
        .collect();
    let delays: Vec<u32> = s.frames.iter().map(|f| f.delay_ms).collect();
    wakey::render::encode_gif(&frames, &delays, &Default::default()).unwrap()
}

pub struct App {
    pub router: Router,
    pub _dir: tempfile::TempDir,
    pub state: Arc<AppState>,
}

pub fn app_with(f: impl FnOnce(&mut Config)) -> App {
    let dir = tempfile::tempdir().unwrap();
    let mut config = Config { data_dir: dir.path().to_path_buf(), workers: 1, queue: 4, ..Default::default() };
    f(&mut config);
    let state = AppState::new(config).unwrap();
    App { router: wakey_server::router(state.clone()), _dir: dir, state }
}

pub fn app() -> App {
    app_with(|_| {})
}

pub struct Resp {
    pub status: StatusCode,
    pub headers: axum::http::HeaderMap,
    pub body: Vec<u8>,
}

impl Resp {
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.body)))
    }
    /// The error code of a JSON error, checking the error shape.
    pub fn error(&self) -> String {
        let v = self.json();
        assert!(v["message"].as_str().is_some_and(|m| !m.is_empty()), "an error has a message: {v}");
        v["error"].as_str().expect("an error code").to_string()
    }
}

pub async fn send(app: &App, req: Request<Body>) -> Resp {
    let res = app.router.clone().oneshot(req).await.unwrap();
    let status = res.status();
    let headers = res.headers().clone();
    let body = res.into_body().collect().await.unwrap().to_bytes().to_vec();
    Resp { status, headers, body }
}

pub async fn get(app: &App, uri: &str) -> Resp {
    send(app, Request::get(uri).body(Body::empty()).unwrap()).await
}

pub async fn post_json(app: &App, method: Method, uri: &str, body: &Value) -> Resp {
    let req = Request::builder()
        .method(method)
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    send(app, req).await
}

pub async fn upload(app: &App, name: &str, bytes: Vec<u8>) -> Resp {
    let uri = format!("/api/uploads?name={name}");
    send(app, Request::post(uri).body(Body::from(bytes)).unwrap()).await
}

pub async fn gif_id(app: &App) -> String {
    let r = upload(app, "blob.gif", sample_gif()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    r.json()["id"].as_str().unwrap().to_string()
}
