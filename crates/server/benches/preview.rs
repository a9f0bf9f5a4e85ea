//! The server's preview path (issue #16's server bars), through the router as the web app
//! calls it, after a first request has tracked the GIF and shaped the text (both cached):
//! - "Hello\nrobot" in Akronim over 8 frames of a walking character (the synthetic `limbs`
//!   loop): the full preview (all frames solved together, guards on) and a draft (λ = 0,
//!   frames one by one, what the app asks for while a slider is dragged);
//! - "UIST" in Akronim over 20 frames (the synthetic `bend` loop): the re-solve after one key
//!   point was dragged on one frame (the corrected key points sent with the request).
//!
//! Each iteration moves α (or the dragged point) a little, so no answer is a repeat of the
//! last. Run with `scripts/bench.sh server` or
//! `cargo bench --workspace --exclude wakey-python --bench preview`.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{header, Method, Request};
use axum::Router;
use criterion::{criterion_group, criterion_main, Criterion};
use http_body_util::BodyExt;
use serde_json::{json, Value};
use tokio::runtime::Runtime;
use tower::ServiceExt;
use wakey_server::{AppState, Config};

/// `frames` frames of a synthetic loop, evenly picked, as GIF bytes.
fn gif(family: &str, frames: usize) -> Vec<u8> {
    let s = wakey_synth::family(family).expect("synthetic family");
    let n = s.frames.len();
    let picked: Vec<_> = (0..frames).map(|i| &s.frames[i * n / frames]).collect();
    let rgba: Vec<wakey::render::Rgba> =
        picked.iter().map(|f| wakey::render::Rgba { width: s.width, height: s.height, data: f.rgba.clone() }).collect();
    let delays: Vec<u32> = picked.iter().map(|f| f.delay_ms).collect();
    wakey::render::encode_gif(&rgba, &delays, &Default::default()).expect("GIF")
}

struct Server {
    router: Router,
    rt: Runtime,
    _dir: tempfile::TempDir,
    _state: Arc<AppState>,
}

impl Server {
    fn new() -> Server {
        let dir = tempfile::tempdir().expect("temp dir");
        let config = Config { data_dir: dir.path().to_path_buf(), workers: 1, ..Default::default() };
        let state = AppState::new(config).expect("server state");
        Server {
            router: wakey_server::router(state.clone()),
            rt: Runtime::new().expect("runtime"),
            _dir: dir,
            _state: state,
        }
    }

    fn call(&self, req: Request<Body>) -> Value {
        self.rt.block_on(async {
            let res = self.router.clone().oneshot(req).await.expect("response");
            let status = res.status();
            let body = res.into_body().collect().await.expect("body").to_bytes();
            assert!(status.is_success(), "{status}: {}", String::from_utf8_lossy(&body));
            serde_json::from_slice(&body).expect("JSON")
        })
    }

    fn upload(&self, name: &str, bytes: Vec<u8>) -> String {
        let req = Request::post(format!("/api/uploads?name={name}"))
            .header(header::HOST, "127.0.0.1")
            .body(Body::from(bytes))
            .expect("request");
        self.call(req)["id"].as_str().expect("upload id").to_string()
    }

    fn post(&self, uri: &str, body: &Value) -> Value {
        let req = Request::builder()
            .method(Method::POST)
            .uri(uri)
            .header(header::HOST, "127.0.0.1")
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(body.to_string()))
            .expect("request");
        self.call(req)
    }
}

fn bench(c: &mut Criterion) {
    let s = Server::new();
    let mut g = c.benchmark_group("server");
    g.sample_size(20);

    let robot = s.upload("robot.gif", gif("limbs", 8));
    let body = |alpha: f64, smoothness: Option<f64>| {
        let mut settings = json!({ "alpha": alpha });
        if let Some(l) = smoothness {
            settings["smoothness"] = json!(l);
        }
        json!({ "gif": robot, "text": { "text": "Hello\nrobot" }, "font": "bundled:akronim", "settings": settings })
    };
    let first = s.post("/api/preview", &body(2.0, None));
    eprintln!(
        "Hello robot: {} control points, {} frames",
        first["outline"]["points"],
        first["frames"].as_array().map_or(0, Vec::len)
    );
    let mut i = 0u32;
    let mut next_alpha = || {
        i += 1;
        2.0 + f64::from(i % 7) * 0.05
    };
    g.bench_function("preview_full_hello_robot_akronim_8f", |b| {
        b.iter(|| s.post("/api/preview", &body(next_alpha(), None)));
    });
    g.bench_function("preview_draft_hello_robot_akronim_8f", |b| {
        b.iter(|| s.post("/api/preview", &body(next_alpha(), Some(0.0))));
    });

    // The re-solve after a key point drag: the app sends the corrected tracks.
    let word = s.upload("bend.gif", gif("bend", 20));
    let tracked = s.post("/api/track", &json!({ "gif": word }));
    let keypoints = tracked["keypoints"].clone();
    let edit_body = |dx: f64| {
        let mut kp = keypoints.clone();
        // Frame 10, key point 0 moved by dx pixels (the layout of the key point JSON).
        let p = &mut kp["keypoints"][10][0];
        let x = p[0].as_f64().expect("x");
        p[0] = json!(x + dx);
        json!({ "gif": word, "text": { "text": "UIST" }, "font": "bundled:akronim", "keypoints": kp })
    };
    s.post("/api/preview", &edit_body(0.0));
    let mut k = 0u32;
    g.bench_function("keypoint_edit_uist_akronim_20f", |b| {
        b.iter(|| {
            k += 1;
            s.post("/api/preview", &edit_body(1.0 + f64::from(k % 5)))
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
