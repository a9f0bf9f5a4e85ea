//! Every endpoint, good and bad input, through the router with `oneshot` (no sockets).

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use serde_json::{json, Value};
use wakey_server::{AppState, Config, Limits};

mod common;
use common::*;

#[tokio::test]
async fn serves_the_app_with_a_strict_policy() {
    let app = app();
    let r = get(&app, "/").await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(String::from_utf8_lossy(&r.body).contains("<title>Wakey"));
    let csp = r.headers[header::CONTENT_SECURITY_POLICY].to_str().unwrap();
    assert!(csp.contains("script-src 'self'"));
    for f in ["app.js", "views.js", "style.css", "icon.svg"] {
        let r = get(&app, &format!("/{f}")).await;
        assert_eq!(r.status, StatusCode::OK, "{f}");
        assert!(!r.body.is_empty());
    }
    for bad in ["/../Cargo.toml", "/%2e%2e%2fCargo.toml", "/lib.rs", "/api/nothing"] {
        let r = get(&app, bad).await;
        assert_eq!(r.status, StatusCode::NOT_FOUND, "{bad}");
        assert_eq!(r.error(), "not_found");
    }
}

#[tokio::test]
async fn health_and_fonts() {
    let app = app();
    let h = get(&app, "/api/health").await.json();
    assert_eq!(h["ok"], true);
    // Every format, and MP4 and WebM where ffmpeg runs (scripts/setup.sh installs it).
    let names: Vec<&str> = h["formats"].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap()).collect();
    let video = wakey::ffmpeg::Ffmpeg::default().available();
    assert_eq!(names.len(), wakey::Format::ALL.len() + if video { 2 } else { 0 }, "{names:?}");
    if !video {
        eprintln!("NOTE: ffmpeg is not installed: the MP4/WebM export is not offered and not tested here");
    }
    // The driving inputs: GIF, APNG and WebP always, videos where ffmpeg runs.
    let inputs: Vec<&str> = h["inputs"].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap()).collect();
    let expected: &[&str] =
        if video { &["GIF", "APNG", "WebP", "MP4", "MOV", "WebM"] } else { &["GIF", "APNG", "WebP"] };
    assert_eq!(inputs, expected);
    assert!(h["inputs"].as_array().unwrap().iter().all(|f| f["mime"].is_string() && f["extensions"][0].is_string()));
    let f = get(&app, "/api/fonts").await.json();
    assert!(f["bundled"].as_array().unwrap().iter().any(|b| b["id"] == "bundled:inter"));
}

#[tokio::test]
async fn uploads_are_stored_by_hash_and_listed() {
    let app = app();
    let bytes = sample_gif();
    let r = upload(&app, "..%2F..%2Fevil%0A.gif", bytes.clone()).await;
    assert_eq!(r.status, StatusCode::CREATED);
    let u = r.json();
    let id = u["id"].as_str().unwrap();
    assert_eq!(id, wakey_server::store::sha256_hex(&bytes));
    assert_eq!(u["name"], "evil.gif", "path and control characters are dropped from the display name");
    assert_eq!(u["kind"], "gif");
    assert!(u["frames"].as_u64().unwrap() > 1);
    // On disk under the hash only (in the data folder when the storage is the default).
    if app.state.config.storage.is_none() {
        let files: Vec<String> = std::fs::read_dir(app.state.config.data_dir.join("files"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(files, vec![id.to_string()]);
    }
    // The same bytes again: one entry, moved to the top.
    upload(&app, "again.gif", bytes.clone()).await;
    let list = get(&app, "/api/uploads?kind=gif").await.json();
    assert_eq!(list["uploads"].as_array().unwrap().len(), 1);
    assert_eq!(list["uploads"][0]["name"], "again.gif");
    let file = get(&app, &format!("/api/uploads/{id}")).await;
    assert_eq!(file.status, StatusCode::OK);
    assert_eq!(file.body, bytes);
    assert_eq!(file.headers[header::X_CONTENT_TYPE_OPTIONS], "nosniff");
    let frame = get(&app, &format!("/api/uploads/{id}/frames/0")).await;
    assert_eq!(frame.status, StatusCode::OK);
    assert_eq!(&frame.body[1..4], b"PNG");
    assert_eq!(get(&app, &format!("/api/uploads/{id}/frames/9999")).await.error(), "not_found");
    assert_eq!(get(&app, "/api/uploads?kind=exe").await.error(), "bad_request");
}

#[tokio::test]
async fn bad_uploads_get_clear_errors() {
    let app = app_with(|c| c.limits = Limits { max_upload_bytes: 256 << 10, max_frames: 3, ..Limits::default() });
    let r = upload(&app, "x.gif", b"not a gif at all".to_vec()).await;
    assert_eq!(r.status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    assert_eq!(r.error(), "unsupported_type");
    let r = upload(&app, "x.gif", vec![]).await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST);
    let r = upload(&app, "big.gif", vec![b'G'; 257 << 10]).await;
    assert_eq!(r.status, StatusCode::PAYLOAD_TOO_LARGE);
    assert_eq!(r.error(), "too_large");
    // Truncated GIF.
    let mut g = sample_gif();
    g.truncate(g.len() / 2);
    let r = upload(&app, "cut.gif", g).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", String::from_utf8_lossy(&r.body));
    // More frames than the limit.
    let r = upload(&app, "long.gif", sample_gif()).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(r.json()["message"].as_str().unwrap().contains("frame"), "{}", r.json());
    // A corrupt font.
    let mut font = b"wOF2".to_vec();
    font.extend_from_slice(&[0; 100]);
    let r = upload(&app, "f.woff2", font).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    // Nothing was stored.
    assert!(get(&app, "/api/uploads").await.json()["uploads"].as_array().unwrap().is_empty());
}

#[tokio::test]
async fn file_access_is_by_known_hash_only() {
    let app = app();
    std::fs::write(app.state.config.data_dir.join("secret.txt"), "secret").unwrap();
    for bad in [
        "/api/uploads/..%2Fsecret.txt",
        "/api/uploads/..%2F..%2Fetc%2Fpasswd",
        "/api/uploads/wakey.sqlite3",
        &format!("/api/uploads/{}", "0".repeat(64)),
        &format!("/api/uploads/{}", "A".repeat(64)),
    ] {
        let r = get(&app, bad).await;
        assert_eq!(r.status, StatusCode::NOT_FOUND, "{bad}");
        assert!(!String::from_utf8_lossy(&r.body).contains("secret"));
    }
    let r = post_json(&app, Method::POST, "/api/track", &json!({"gif": "../secret.txt"})).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
    let r = post_json(
        &app,
        Method::POST,
        "/api/preview",
        &json!({"gif": "x", "text": {"text": "Hi"}, "font": "upload:../../etc/passwd"}),
    )
    .await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn tracking_reports_confidence_and_jumps() {
    let app = app();
    let id = gif_id(&app).await;
    let r = post_json(&app, Method::POST, "/api/track", &json!({"gif": id, "keypoints": 6})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let v = r.json();
    let frames = v["keypoints"]["keypoints"].as_array().unwrap();
    assert!(frames.len() > 1);
    assert_eq!(frames[0].as_array().unwrap().len(), 6);
    assert_eq!(v["jumps"].as_array().unwrap().len(), frames.len());
    // The doubt flags: per frame and key point, null or a reason.
    let doubts = v["doubts"].as_array().unwrap();
    assert_eq!(doubts.len(), frames.len());
    for d in doubts.iter().flat_map(|row| row.as_array().unwrap()) {
        assert!(d.is_null() || ["low-confidence", "ambiguous"].contains(&d["reason"].as_str().unwrap()), "{d}");
    }
    assert_eq!(v["colors"].as_array().unwrap().len(), 6);
    let c = wakey::render::keypoint_color(1);
    assert_eq!(v["colors"][1], format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]), "as wakey_render::keypoint_color");
    assert_eq!(v["delays_ms"].as_array().unwrap().len(), frames.len());
    let r = post_json(&app, Method::POST, "/api/track", &json!({"gif": id, "keypoints": 0})).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    let r = post_json(&app, Method::POST, "/api/track", &json!({"nothing": 1})).await;
    assert!(r.status.is_client_error());
    assert!(!r.error().is_empty());
    let req =
        Request::post("/api/track").header(header::CONTENT_TYPE, "application/json").body(Body::from("{")).unwrap();
    let r = send(&app, req).await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST);
    assert_eq!(r.error(), "bad_request");
}

#[tokio::test]
async fn key_points_towards_the_rim_are_tracked_apart_and_checked() {
    let app = app();
    let id = gif_id(&app).await;
    // Frame 1's key points, and how far they spread about their own centre.
    let spread = |v: &Value| {
        let pts: Vec<(f64, f64)> = v["keypoints"]["keypoints"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect();
        let (cx, cy) = pts.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
        let (cx, cy) = (cx / pts.len() as f64, cy / pts.len() as f64);
        pts.iter().map(|p| (p.0 - cx).hypot(p.1 - cy)).sum::<f64>() / pts.len() as f64
    };
    let at = |rim: f64| json!({"gif": id, "keypoints": 8, "keypoint_rim": rim});
    let centre = post_json(&app, Method::POST, "/api/track", &at(0.0)).await.json();
    let rim = post_json(&app, Method::POST, "/api/track", &at(1.0)).await.json();
    // Not the cached centre placement: a rim share is part of the cache key.
    assert!(spread(&rim) > spread(&centre) + 3.0, "{} vs {}", spread(&rim), spread(&centre));
    let r = post_json(&app, Method::POST, "/api/track", &at(1.5)).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(r.error(), "invalid_param"); // a parameter error (docs/webapp.md)
    assert!(r.json()["message"].as_str().unwrap().contains("rim"), "{}", r.json());
    // The generate path reads it from the parameters.
    let r = post_json(
        &app,
        Method::POST,
        "/api/preview",
        &json!({"gif": id, "text": {"text": "Hi"}, "params": {"keypoint_rim": 2.0}}),
    )
    .await;
    assert!(r.status.is_client_error(), "{}", r.status);
}

/// `POST /api/outline` gives the engine's rest outline, as a preview with `?engine=1` does,
/// without tracking or deforming; none for a word cloud moved rigidly; the body's errors
/// are a preview's.
#[tokio::test]
async fn the_engine_outline_comes_without_a_preview() {
    let app = app();
    let id = gif_id(&app).await;
    let req = json!({"gif": id, "text": {"text": "Hi there"}, "font": "bundled:akronim"});
    let r = post_json(&app, Method::POST, "/api/outline", &req).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let o = r.json();
    let p = post_json(&app, Method::POST, "/api/preview?engine=1", &req).await.json();
    assert!(o["outline"]["points"].as_array().is_some_and(|a| a.len() > 100), "{}", o["outline"]);
    assert_eq!(o["outline"], p["engine"]["outline"]);
    let cloud = json!({"gif": id, "source": {"kind": "wordcloud", "words": "one two two three"}});
    let r = post_json(&app, Method::POST, "/api/outline", &cloud).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    assert!(r.json()["outline"].is_null());
    let r = post_json(&app, Method::POST, "/api/outline", &json!({"gif": id, "text": {"text": "  "}})).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    let r = post_json(&app, Method::POST, "/api/outline", &json!({"gif": id, "font": "bundled:nope"})).await;
    assert!(r.status.is_client_error(), "{}", r.status);
}

#[tokio::test]
async fn preview_follows_edited_keypoints() {
    let app = app();
    let id = gif_id(&app).await;
    let req = json!({"gif": id, "text": {"text": "Hi"}});
    let r = post_json(&app, Method::POST, "/api/preview", &req).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let p = r.json();
    let m = p["outline"]["points"].as_u64().unwrap() as usize;
    let frames = p["frames"].as_array().unwrap();
    assert_eq!(frames[0].as_array().unwrap().len(), 2 * m);
    assert_eq!(p["rest"].as_array().unwrap().len(), 2 * m);
    let verbs: String =
        p["outline"]["contours"].as_array().unwrap().iter().map(|c| c["verbs"].as_str().unwrap()).collect();
    assert!(verbs.starts_with('M') && verbs.contains('Z'));
    // Move every key point of the last frame: that frame, and only in a way that
    // depends on it, changes.
    let tr = post_json(&app, Method::POST, "/api/track", &json!({"gif": id})).await.json();
    let mut kp = tr["keypoints"].clone();
    let last = kp["keypoints"].as_array().unwrap().len() - 1;
    for p in kp["keypoints"][last].as_array_mut().unwrap() {
        p[0] = json!(p[0].as_f64().unwrap() + 15.0);
    }
    let edited = post_json(
        &app,
        Method::POST,
        "/api/preview",
        &json!({"gif": id, "text": {"text": "Hi"}, "keypoints": kp, "params": {"smoothness": 0.0}}),
    )
    .await
    .json();
    let plain = post_json(
        &app,
        Method::POST,
        "/api/preview",
        &json!({"gif": id, "text": {"text": "Hi"}, "params": {"smoothness": 0.0}}),
    )
    .await
    .json();
    let x = |v: &Value, f: usize| v["frames"][f][0].as_f64().unwrap();
    assert!(x(&edited, last) > x(&plain, last) + 1.0, "the edit moved the text right on that frame");
    assert!((x(&edited, 0) - x(&plain, 0)).abs() < 1e-6, "frames solved one by one: frame 0 unchanged");
}

#[tokio::test]
async fn preview_rejects_bad_input() {
    let app = app_with(|c| c.limits.max_text_chars = 20);
    let id = gif_id(&app).await;
    let cases = [
        (json!({"gif": id, "text": {"text": ""}}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": id, "text": {"text": "x".repeat(21)}}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": id, "text": {"text": "Hi", "size": -3}}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": id, "text": {"text": "Hi"}, "params": {"alpha": -1}}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": id, "text": {"text": "Hi"}, "font": "bundled:comic-sans"}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": id, "text": {"text": "Hi"}, "font": "file:/etc/passwd"}), StatusCode::UNPROCESSABLE_ENTITY),
        (
            json!({"gif": id, "text": {"text": "Hi"}, "keypoints": {"keypoints": [[[1, 2]]]}}),
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (json!({"gif": id, "text": {"text": "Hi"}, "keypoints": {"keypoints": []}}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": id, "text": {"text": "Hi"}, "params": {"mode": "sideways"}}), StatusCode::UNPROCESSABLE_ENTITY),
        (json!({"gif": "0".repeat(64), "text": {"text": "Hi"}}), StatusCode::NOT_FOUND),
    ];
    for (body, status) in cases {
        let r = post_json(&app, Method::POST, "/api/preview", &body).await;
        assert_eq!(r.status, status, "{body}: {}", String::from_utf8_lossy(&r.body));
        r.error();
    }
}

#[tokio::test]
async fn projects_save_reopen_update_export_delete() {
    let app = app();
    let id = gif_id(&app).await;
    let body = json!({
        "gif": id, "text": {"text": "<b>Hi</b>"}, "title": "<script>x</script>",
        "point_offsets": [{"frame": 1, "point": 0, "dx": 5.0, "dy": 0.0}],
    });
    let r = post_json(&app, Method::POST, "/api/projects", &body).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let created = r.json();
    let pid = created["id"].as_i64().unwrap();
    assert_eq!(created["project"]["format"], "wakey-project");
    assert_eq!(created["project"]["point_offsets"][0]["dx"], 5.0);
    let list = get(&app, "/api/projects").await.json();
    assert_eq!(list["projects"][0]["id"], pid);
    let got = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!(got["title"], "<script>x</script>", "stored as given; the app shows it as text");
    assert_eq!(got["gif"], id.as_str());
    assert_eq!(got["colors"].as_array().unwrap().len(), 10);
    // The offset is in the stored frames: compare with a preview (no offsets).
    let prev =
        post_json(&app, Method::POST, "/api/preview", &json!({"gif": id, "text": {"text": "<b>Hi</b>"}})).await.json();
    let p0 = &got["project"]["animation"]["frames"][1][0];
    let stored = p0["x"].as_f64().or_else(|| p0[0].as_f64()).unwrap();
    let base = prev["frames"][1][0].as_f64().unwrap();
    assert!((stored - base - 5.0).abs() < 0.02, "{stored} vs {base}");

    let upd = post_json(
        &app,
        Method::PUT,
        &format!("/api/projects/{pid}"),
        &json!({"gif": id, "text": {"text": "Yo"}, "params": {"alpha": 4.0}}),
    )
    .await;
    assert_eq!(upd.status, StatusCode::OK, "{}", String::from_utf8_lossy(&upd.body));
    let got = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!(got["project"]["text"]["text"], "Yo");
    assert_eq!(got["title"], "Yo", "the title defaults to the text");
    assert_eq!(got["project"]["params"]["alpha"], 4.0);

    for f in wakey::Format::ALL {
        let r = get(&app, &format!("/api/projects/{pid}/export?format={}", f.name())).await;
        assert_eq!(r.status, StatusCode::OK, "{}", f.name());
        assert_eq!(r.headers[header::CONTENT_TYPE], f.mime());
        let cd = r.headers[header::CONTENT_DISPOSITION].to_str().unwrap();
        assert!(cd.contains(&format!(".{}\"", f.extension())), "{cd}");
        assert!(r.body.len() > 50);
    }
    // MP4 through ffmpeg, with the output settings of the schema (twice the speed).
    if wakey::ffmpeg::Ffmpeg::default().available() {
        let r = get(&app, &format!("/api/projects/{pid}/export?format=mp4&speed=2")).await;
        assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
        assert_eq!(r.headers[header::CONTENT_TYPE], "video/mp4");
        assert_eq!(&r.body[4..8], b"ftyp", "an MP4 file");
    }
    let r = get(&app, &format!("/api/projects/{pid}/export?format=gif&speed=fast")).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "a bad output value names the parameter");
    assert!(String::from_utf8_lossy(&r.body).contains("speed"));
    let r = get(&app, &format!("/api/projects/{pid}/export?format=gif&alpha=3")).await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST, "only output parameters");
    let gif = get(&app, &format!("/api/projects/{pid}/export?format=gif")).await;
    let decoded = wakey::motion::decode_gif(&gif.body, &Default::default()).unwrap();
    assert_eq!(decoded.frames.len(), got["project"]["animation"]["frames"].as_array().unwrap().len());
    // Text is escaped in SVG output.
    post_json(&app, Method::PUT, &format!("/api/projects/{pid}"), &json!({"gif": id, "text": {"text": "<&>"}})).await;
    let svg = String::from_utf8(get(&app, &format!("/api/projects/{pid}/export?format=svg")).await.body).unwrap();
    assert!(!svg.contains("<&>") && svg.contains("&lt;&amp;&gt;"), "{}", &svg[..300.min(svg.len())]);

    let r = get(&app, &format!("/api/projects/{pid}/export?format=bmp")).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    let r = send(&app, Request::delete(format!("/api/projects/{pid}")).body(Body::empty()).unwrap()).await;
    assert_eq!(r.status, StatusCode::NO_CONTENT);
    assert_eq!(get(&app, &format!("/api/projects/{pid}")).await.status, StatusCode::NOT_FOUND);
    assert_eq!(get(&app, "/api/projects/abc").await.status, StatusCode::BAD_REQUEST);
}

/// Rename and copy change the title only: the stored project is kept as it is, not built
/// again from its request (a marker put into the stored JSON survives both).
#[tokio::test]
async fn projects_rename_and_copy_without_building_again() {
    let app = app();
    let id = gif_id(&app).await;
    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": id, "text": {"text": "Hi"}})).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let pid = r.json()["id"].as_i64().unwrap();
    let (row, json) = app.state.store.project(pid).unwrap();
    let mut marked: Value = serde_json::from_str(&json).unwrap();
    marked["marker"] = json!("kept as stored");
    app.state.store.update_project(pid, &row.title, &row.gif, &row.font, &marked.to_string()).unwrap();

    let r = post_json(&app, Method::PATCH, &format!("/api/projects/{pid}"), &json!({"title": " New\ntitle "})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let renamed = r.json();
    assert_eq!(renamed["title"], "New title", "control characters become spaces, trimmed");
    assert_eq!(renamed["id"], pid);
    assert_eq!(renamed["project"]["marker"], "kept as stored");
    assert_eq!(renamed["colors"].as_array().unwrap().len(), 10);
    let got = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!(got["title"], "New title");
    assert_eq!(got["project"], marked);

    let c = post_json(&app, Method::POST, &format!("/api/projects/{pid}/copy"), &json!({})).await;
    assert_eq!(c.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&c.body));
    let copy = c.json();
    assert_ne!(copy["id"], pid);
    assert_eq!(copy["title"], "New title (copy)");
    assert_eq!(copy["gif"], id.as_str());
    assert_eq!(copy["project"], marked);
    let c2 =
        post_json(&app, Method::POST, &format!("/api/projects/{pid}/copy"), &json!({"title": "x".repeat(200)})).await;
    assert_eq!(c2.json()["title"].as_str().unwrap().len(), 80, "titles are cut at 80 characters");
    let list = get(&app, "/api/projects").await.json();
    assert_eq!(list["projects"].as_array().unwrap().len(), 3);

    // Bad requests: no title, an empty one, unknown fields, no such project.
    for body in [json!({}), json!({"title": "  "}), json!({"title": "a", "text": "b"}), json!({"title": 3})] {
        let r = post_json(&app, Method::PATCH, &format!("/api/projects/{pid}"), &body).await;
        assert!(r.status.is_client_error(), "{body}: {}", r.status);
    }
    let r = post_json(&app, Method::PATCH, "/api/projects/424242", &json!({"title": "a"})).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
    let r = post_json(&app, Method::POST, "/api/projects/424242/copy", &json!({})).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
    assert_eq!(get(&app, &format!("/api/projects/{pid}")).await.json()["title"], "New title", "nothing changed");
}

#[tokio::test]
async fn bad_project_edits_are_refused() {
    let app = app();
    let id = gif_id(&app).await;
    for offsets in [
        json!([{"frame": 9999, "point": 0, "dx": 1, "dy": 1}]),
        json!([{"frame": 0, "point": 999999, "dx": 1, "dy": 1}]),
    ] {
        let r = post_json(
            &app,
            Method::POST,
            "/api/projects",
            &json!({"gif": id, "text": {"text": "Hi"}, "point_offsets": offsets}),
        )
        .await;
        assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", String::from_utf8_lossy(&r.body));
    }
    let r = post_json(
        &app,
        Method::POST,
        "/api/projects",
        &json!({"gif": id, "text": {"text": "Hi"}, "style": {"color": "nope"}}),
    )
    .await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    let r = post_json(&app, Method::PUT, "/api/projects/424242", &json!({"gif": id, "text": {"text": "Hi"}})).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
    // Doubt flags that do not fit the key points (one frame, or not a flag).
    for doubts in [json!([[null]]), json!([[{"reason": "nope"}]])] {
        let r = post_json(
            &app,
            Method::POST,
            "/api/projects",
            &json!({"gif": id, "text": {"text": "Hi"}, "doubts": doubts}),
        )
        .await;
        assert!(r.status.is_client_error(), "{}: {}", r.status, String::from_utf8_lossy(&r.body));
    }
    assert!(get(&app, "/api/projects").await.json()["projects"].as_array().unwrap().is_empty());
}

/// A saved project keeps the tracker's doubt flags: its own when the save tracked the GIF,
/// else those sent with it (as the app's later saves send them back).
#[tokio::test]
async fn a_project_keeps_the_trackers_doubt_flags() {
    let app = app();
    let id = gif_id(&app).await;
    let tr = post_json(&app, Method::POST, "/api/track", &json!({"gif": id})).await.json();
    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": id, "text": {"text": "Hi"}})).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let p = r.json();
    assert_eq!(p["project"]["doubts"], tr["doubts"], "the tracker's own");
    assert!(
        tr["doubts"].as_array().unwrap().iter().flat_map(|row| row.as_array().unwrap()).any(|d| !d.is_null()),
        "the sample has doubts"
    );
    // Sent back with corrected key points: kept as sent.
    let mut doubts = tr["doubts"].clone();
    doubts[0][0] = json!({"reason": "ambiguous", "px": 7.5});
    let body = json!({"gif": id, "text": {"text": "Hi"}, "keypoints": tr["keypoints"], "doubts": doubts});
    let pid = p["id"].as_i64().unwrap();
    let r = post_json(&app, Method::PUT, &format!("/api/projects/{pid}"), &body).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let again = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!(again["project"]["doubts"], doubts);
    // Key points given without flags: none kept.
    let body = json!({"gif": id, "text": {"text": "Hi"}, "keypoints": tr["keypoints"]});
    let r = post_json(&app, Method::POST, "/api/projects", &body).await;
    assert!(r.json()["project"].get("doubts").is_none(), "{}", r.json()["project"]["doubts"]);
}

#[tokio::test]
async fn oversized_json_is_refused() {
    let app = app_with(|c| c.limits.max_json_bytes = 1000);
    let r =
        post_json(&app, Method::POST, "/api/preview", &json!({"gif": "x", "text": {"text": "a".repeat(2000)}})).await;
    assert_eq!(r.status, StatusCode::PAYLOAD_TOO_LARGE);
    assert_eq!(r.error(), "too_large");
}

#[tokio::test]
async fn cors_only_for_the_configured_origin() {
    let ext = "chrome-extension://abcdefghijklmnopabcdefghijklmnop";
    let cors = app_with(|c| c.allow_origins = vec![ext.into()]);
    let pre = |origin: &str| {
        Request::builder()
            .method(Method::OPTIONS)
            .uri("/api/preview")
            .header(header::ORIGIN, origin)
            .header(header::ACCESS_CONTROL_REQUEST_METHOD, "POST")
            .body(Body::empty())
            .unwrap()
    };
    let ok = send(&cors, pre(ext)).await;
    assert_eq!(ok.headers.get(header::ACCESS_CONTROL_ALLOW_ORIGIN).unwrap(), ext);
    let evil = send(&cors, pre("https://evil.example")).await;
    assert!(evil.headers.get(header::ACCESS_CONTROL_ALLOW_ORIGIN).is_none());
    // Without configuration, no CORS at all.
    let plain = app();
    let r = send(&plain, Request::get("/api/health").header(header::ORIGIN, ext).body(Body::empty()).unwrap()).await;
    assert!(r.headers.get(header::ACCESS_CONTROL_ALLOW_ORIGIN).is_none());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_busy() {
    let app = app_with(|c| {
        c.workers = 1;
        c.queue = 0;
    });
    let id = gif_id(&app).await;
    // Occupy the only worker with a job that waits on a channel.
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let state = app.state.clone();
    let hold = tokio::spawn(async move {
        state
            .pool
            .run(move || {
                rx.recv().ok();
                Ok(())
            })
            .await
    });
    while app.state.pool.load() == 0 {
        tokio::task::yield_now().await;
    }
    let r = post_json(&app, Method::POST, "/api/preview", &json!({"gif": id, "text": {"text": "Hi"}})).await;
    assert_eq!(r.status, StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(r.error(), "busy");
    assert!(r.headers.contains_key(header::RETRY_AFTER));
    tx.send(()).unwrap();
    hold.await.unwrap().unwrap();
    let r = post_json(&app, Method::POST, "/api/preview", &json!({"gif": id, "text": {"text": "Hi"}})).await;
    assert_eq!(r.status, StatusCode::OK, "free again");
}

#[tokio::test]
async fn data_survives_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let config = Config { data_dir: dir.path().to_path_buf(), workers: 1, ..Default::default() };
    let pid;
    {
        let state = AppState::new(config.clone()).unwrap();
        let app = App { router: wakey_server::router(state.clone()), _dir: tempfile::tempdir().unwrap(), state };
        let id = gif_id(&app).await;
        pid = post_json(&app, Method::POST, "/api/projects", &json!({"gif": id, "text": {"text": "Hi"}})).await.json()
            ["id"]
            .as_i64()
            .unwrap();
    }
    let state = AppState::new(config).unwrap();
    let app = App { router: wakey_server::router(state.clone()), _dir: tempfile::tempdir().unwrap(), state };
    let got = get(&app, &format!("/api/projects/{pid}")).await;
    assert_eq!(got.status, StatusCode::OK);
    assert_eq!(get(&app, "/api/uploads").await.json()["uploads"].as_array().unwrap().len(), 1);
}
