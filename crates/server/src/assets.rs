//! The frontend, compiled into the binary so that it is self-contained. A fixed list of
//! names: no request path ever reaches the file system.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

const INDEX: &str = include_str!("../../../web/index.html");
const APP_JS: &str = include_str!("../../../web/app.js");
const VIEWS_JS: &str = include_str!("../../../web/views.js");
const ENGINE_WORKER_JS: &str = include_str!("../../../web/engine-worker.js");
const STYLE: &str = include_str!("../../../web/style.css");
const ICON: &str = include_str!("../../../web/icon.svg");

/// Only our own scripts and styles; images from us, blobs (previews) and data URLs.
/// 'wasm-unsafe-eval' lets the app compile the preview engine (WebAssembly), nothing else.
const CSP: &str =
    "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; style-src 'self'; img-src 'self' blob: data:; \
                   font-src 'self' blob: data:; connect-src 'self'; object-src 'none'; base-uri 'none'; \
                   frame-ancestors 'none'";

pub fn asset(name: &str) -> Response {
    let (body, mime) = match name {
        "" | "index.html" => (INDEX, "text/html; charset=utf-8"),
        "app.js" => (APP_JS, "text/javascript; charset=utf-8"),
        "views.js" => (VIEWS_JS, "text/javascript; charset=utf-8"),
        // Its own CSP (this one) lets it compile the wasm engine.
        "engine-worker.js" => (ENGINE_WORKER_JS, "text/javascript; charset=utf-8"),
        "style.css" => (STYLE, "text/css; charset=utf-8"),
        "icon.svg" => (ICON, "image/svg+xml"),
        _ => return crate::ApiError::not_found("no such page").into_response(),
    };
    let mut r = (StatusCode::OK, body).into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(CSP));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    r
}

/// The files of the WebAssembly build (`scripts/build-wasm.sh`, its `web/` folder) the app
/// loads to compute previews itself. A fixed list: no request path reaches the file system.
const ENGINE_FILES: [(&str, &str); 2] =
    [("wakey_wasm.js", "text/javascript; charset=utf-8"), ("wakey_wasm_bg.wasm", "application/wasm")];

/// Where the WebAssembly build is: `$WAKEY_WASM_DIR` if set, else `wasm-pkg/web` in the
/// binary's folder or its parent (`target/debug/wakey` finds `target/wasm-pkg/web`).
/// `None` when it is in neither: the app then previews through `/api/preview`.
pub fn engine_dir() -> Option<std::path::PathBuf> {
    if let Some(d) = std::env::var_os("WAKEY_WASM_DIR") {
        return Some(std::path::PathBuf::from(d));
    }
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    [dir.join("wasm-pkg/web"), dir.parent()?.join("wasm-pkg/web")]
        .into_iter()
        .find(|d| ENGINE_FILES.iter().all(|(f, _)| d.join(f).is_file()))
}

/// `GET /engine/<file>`: the wasm engine's glue or module, read from [`engine_dir`] on each
/// request (a rebuilt engine is served at once); 404 when there is none.
pub fn engine(name: &str) -> Response {
    let Some(&(file, mime)) = ENGINE_FILES.iter().find(|(f, _)| *f == name) else {
        return crate::ApiError::not_found("no such engine file").into_response();
    };
    let Some(bytes) = engine_dir().and_then(|d| std::fs::read(d.join(file)).ok()) else {
        return crate::ApiError::not_found("this server has no WebAssembly engine (scripts/build-wasm.sh builds it)")
            .into_response();
    };
    let mut r = (StatusCode::OK, bytes).into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(CSP));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    r
}
