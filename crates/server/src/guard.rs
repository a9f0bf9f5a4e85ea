//! Request checks in front of every route, and one error shape behind them.
//!
//! - **Host** (DNS rebinding): a page on `evil.example` whose name is made to resolve to
//!   127.0.0.1 reaches this server with `Host: evil.example`. Only the bound host,
//!   `localhost`, `127.0.0.1`, `[::1]` and configured names are served. Bound to an
//!   unspecified address (`0.0.0.0`, `::`), any IP literal is accepted too (a rebinding
//!   page always sends a name, never an address).
//! - **Origin** (cross-site writes): a browser sends `Origin` with every cross-origin POST,
//!   including "simple" ones that skip the CORS preflight (a form or `fetch` with
//!   `text/plain` could otherwise upload files). Writes from an origin that is neither this
//!   server nor an allowed one (`--allow-origin`) are refused; reads stay unreadable to
//!   such pages because no CORS header is given to them.
//! - **Length**: a declared `Content-Length` over the route's limit gets 413 at once.
//! - Every error is JSON: axum's own rejections (a bad path parameter, a wrong method)
//!   come as plain text, and are rewritten as `{"error", "message"}` here.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::error::ApiError;
use crate::AppState;

/// The middleware in front of every route: checks Host, Origin and Content-Length as above,
/// rewrites axum's plain-text rejections as JSON errors, and adds
/// `X-Content-Type-Options: nosniff` to every response.
pub async fn guard(State(s): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    let mut res = check(&s, req, next).await;
    res.headers_mut().insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    res
}

async fn check(s: &AppState, req: Request, next: Next) -> Response {
    let host = req
        .uri()
        .authority()
        .map(|a| a.as_str().to_string())
        .or_else(|| req.headers().get(header::HOST).map(|h| String::from_utf8_lossy(h.as_bytes()).into_owned()));
    // No Host at all is an HTTP/1.0 client, never a browser: nothing to rebind.
    if let Some(h) = &host {
        if !host_allowed(&s.config.host, &s.config.allow_hosts, h) {
            return ApiError::new(
                StatusCode::FORBIDDEN,
                "forbidden_host",
                format!(
                    "this server answers to localhost, 127.0.0.1 and [::1]{}; not to '{}' (use --allow-host to add a name)",
                    if s.config.allow_hosts.is_empty() { String::new() } else { format!(", {}", s.config.allow_hosts.join(", ")) },
                    h.chars().filter(|c| !c.is_control()).take(100).collect::<String>()
                ),
            )
            .into_response();
        }
    }
    let unsafe_method = !matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS);
    if unsafe_method {
        if let Some(origin) = req.headers().get(header::ORIGIN) {
            let origin = String::from_utf8_lossy(origin.as_bytes()).into_owned();
            if !origin_allowed(&s.config.allow_origins, host.as_deref(), &origin) {
                return ApiError::new(
                    StatusCode::FORBIDDEN,
                    "forbidden_origin",
                    "requests that change data must come from this app or an allowed origin (--allow-origin)",
                )
                .into_response();
            }
        }
    }
    // A declared length over the limit is refused before a byte of the body is read (the
    // body limits behind still stop chunked bodies that have no declared length).
    let l = &s.config.limits;
    let limit = if req.uri().path() == "/api/uploads" { l.max_upload_bytes } else { l.max_json_bytes };
    let declared = req.headers().get(header::CONTENT_LENGTH).and_then(|v| v.to_str().ok()?.trim().parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        return ApiError::too_large(format!(
            "the request body is {:.1} MB; the limit is {:.1} MB",
            declared.unwrap_or(0) as f64 / 1048576.0,
            limit as f64 / 1048576.0
        ))
        .into_response();
    }
    let res = next.run(req).await;
    if (res.status().is_client_error() || res.status().is_server_error()) && !is_json(&res) {
        return as_json(res).await;
    }
    res
}

/// The host part of a `Host` value: `name`, `name:port`, `[v6]` or `[v6]:port`; lowercase.
fn host_name(value: &str) -> String {
    let v = value.trim();
    let name = if v.starts_with('[') {
        match v.find(']') {
            Some(end) => &v[..=end],
            None => v,
        }
    } else {
        v.rsplit_once(':').map_or(v, |(n, port)| if port.bytes().all(|b| b.is_ascii_digit()) { n } else { v })
    };
    name.trim_end_matches('.').to_ascii_lowercase()
}

fn unbracket(s: &str) -> &str {
    s.strip_prefix('[').and_then(|s| s.strip_suffix(']')).unwrap_or(s)
}

/// Whether a `Host` header value names this server.
pub fn host_allowed(bound: &str, extra: &[String], value: &str) -> bool {
    let name = host_name(value);
    if name.is_empty() {
        return false;
    }
    let bound = unbracket(bound).to_ascii_lowercase();
    let plain = unbracket(&name);
    if ["localhost", "127.0.0.1", "::1"].contains(&plain) || plain == bound {
        return true;
    }
    if extra.iter().any(|e| unbracket(&host_name(e)) == plain) {
        return true;
    }
    let unspecified = bound.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_unspecified());
    unspecified && plain.parse::<std::net::IpAddr>().is_ok()
}

/// Whether a write with this `Origin` may go ahead: this server's own pages (same host and
/// port as `Host`) or an allowed origin. `null` (sandboxed frames, files) never is.
pub fn origin_allowed(allowed: &[String], host: Option<&str>, origin: &str) -> bool {
    let origin = origin.trim().trim_end_matches('/');
    if allowed.iter().any(|a| a.trim_end_matches('/') == origin) {
        return true;
    }
    match (origin.strip_prefix("http://"), host) {
        (Some(rest), Some(h)) => rest.eq_ignore_ascii_case(h.trim()),
        _ => false,
    }
}

fn is_json(res: &Response) -> bool {
    res.headers().get(header::CONTENT_TYPE).is_some_and(|v| v.as_bytes().starts_with(b"application/json"))
}

async fn as_json(res: Response) -> Response {
    let status = res.status();
    let (parts, body) = res.into_parts();
    // Rejection texts are short; anything else is cut.
    let text = axum::body::to_bytes(body, 64 << 10).await.map(|b| String::from_utf8_lossy(&b).into_owned());
    let text = text.unwrap_or_default();
    let message = if text.trim().is_empty() {
        status.canonical_reason().unwrap_or("error").to_string()
    } else {
        text.trim().to_string()
    };
    let code = match status {
        StatusCode::BAD_REQUEST => "bad_request",
        StatusCode::NOT_FOUND => "not_found",
        StatusCode::METHOD_NOT_ALLOWED => "method_not_allowed",
        StatusCode::PAYLOAD_TOO_LARGE => "too_large",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported_type",
        StatusCode::UNPROCESSABLE_ENTITY => "invalid",
        s if s.is_server_error() => "internal",
        _ => "error",
    };
    let mut out = ApiError::new(status, code, message).into_response();
    // Keep what the inner layers set (Allow on 405, CORS, nosniff), but not the old body's type and length.
    for (k, v) in parts.headers.iter() {
        if k != header::CONTENT_TYPE && k != header::CONTENT_LENGTH {
            out.headers_mut().append(k.clone(), v.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts() {
        let none: Vec<String> = vec![];
        for ok in ["localhost", "localhost:8080", "127.0.0.1:1", "[::1]:8080", "[::1]", "LOCALHOST.", "127.0.0.1"] {
            assert!(host_allowed("127.0.0.1", &none, ok), "{ok}");
        }
        for bad in ["evil.example", "evil.example:8080", "localhost.evil.example", "127.0.0.1.nip.io", "", ":8080"] {
            assert!(!host_allowed("127.0.0.1", &none, bad), "{bad}");
        }
        assert!(host_allowed("wakey.lan", &none, "wakey.lan:80"), "the bound name");
        assert!(host_allowed("127.0.0.1", &["Studio.lan".into()], "studio.lan:8080"), "configured");
        assert!(!host_allowed("127.0.0.1", &none, "192.168.1.4"), "loopback only");
        assert!(host_allowed("0.0.0.0", &none, "192.168.1.4:8080"), "all interfaces: any address");
        assert!(!host_allowed("0.0.0.0", &none, "evil.example"), "but still no foreign names");
    }

    #[test]
    fn origins() {
        let ext = vec!["chrome-extension://abc".to_string()];
        assert!(origin_allowed(&ext, Some("127.0.0.1:8080"), "chrome-extension://abc"));
        assert!(origin_allowed(&ext, Some("127.0.0.1:8080"), "http://127.0.0.1:8080"));
        assert!(!origin_allowed(&ext, Some("127.0.0.1:8080"), "http://127.0.0.1:9999"));
        assert!(!origin_allowed(&ext, Some("127.0.0.1:8080"), "chrome-extension://other"));
        assert!(!origin_allowed(&ext, Some("127.0.0.1:8080"), "null"));
        assert!(!origin_allowed(&ext, None, "http://127.0.0.1:8080"));
        assert!(!origin_allowed(&[], Some("127.0.0.1:8080"), "https://evil.example"));
    }
}
