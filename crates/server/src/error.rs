//! JSON errors: `{"error": code, "message": human text}` with the right status.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;

/// An API error: answered as `status` with the JSON body `{"error": code, "message": message}`.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// The HTTP status of the response.
    pub status: StatusCode,
    /// A short machine-readable code (`bad_request`, `invalid`, `not_found`, `busy`, ...).
    pub code: &'static str,
    /// What went wrong, for people.
    pub message: String,
}

impl ApiError {
    /// An error with any status and code.
    pub fn new(status: StatusCode, code: &'static str, message: impl Into<String>) -> Self {
        ApiError { status, code, message: message.into() }
    }
    /// 400 `bad_request`: the request cannot be read (bad JSON, a bad path parameter).
    pub fn bad_request(message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, "bad_request", message)
    }
    /// 422 `invalid`: the request is well-formed but its content is refused.
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid", message)
    }
    /// 404 `not_found`: no such upload, project or route.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not_found", message)
    }
    /// 413 `too_large`: the body is over the route's limit.
    pub fn too_large(message: impl Into<String>) -> Self {
        Self::new(StatusCode::PAYLOAD_TOO_LARGE, "too_large", message)
    }
    /// 500 `internal`: the server failed (database, storage, a crashed job).
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", message)
    }
    /// 503 `busy` (with `Retry-After: 1`): the job queue is full.
    pub fn busy() -> Self {
        Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "busy",
            "the server is busy with other generations; try again in a moment",
        )
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": self.code, "message": self.message });
        let mut r = (self.status, Json(body)).into_response();
        if self.status == StatusCode::SERVICE_UNAVAILABLE {
            r.headers_mut().insert("retry-after", axum::http::HeaderValue::from_static("1"));
        }
        r
    }
}

impl From<wakey::Error> for ApiError {
    fn from(e: wakey::Error) -> Self {
        match e {
            wakey::Error::Limit(l) => l.into(),
            wakey::Error::Param(p) => p.into(),
            other => ApiError::invalid(other.to_string()),
        }
    }
}

/// A parameter out of range or of the wrong type: 422 with code `invalid_param`, and the
/// parameter's name in `param`.
impl From<wakey::ParamError> for ApiError {
    fn from(e: wakey::ParamError) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid_param", e.to_string())
    }
}

/// A limit is refused like invalid input (422), with its own code so that clients can tell
/// "too big for this server" from "broken".
impl From<wakey::LimitExceeded> for ApiError {
    fn from(e: wakey::LimitExceeded) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, "limit", e.to_string())
    }
}

impl From<rusqlite::Error> for ApiError {
    fn from(e: rusqlite::Error) -> Self {
        ApiError::internal(format!("database error: {e}"))
    }
}

impl From<std::io::Error> for ApiError {
    fn from(e: std::io::Error) -> Self {
        ApiError::internal(format!("storage error: {e}"))
    }
}

impl From<axum::extract::rejection::JsonRejection> for ApiError {
    fn from(e: axum::extract::rejection::JsonRejection) -> Self {
        let status = e.status();
        if status == StatusCode::PAYLOAD_TOO_LARGE {
            return ApiError::too_large("the request body is too large");
        }
        if status == StatusCode::UNSUPPORTED_MEDIA_TYPE {
            return ApiError::new(status, "unsupported_type", "send JSON with Content-Type: application/json");
        }
        if status == StatusCode::UNPROCESSABLE_ENTITY {
            return ApiError::invalid(e.body_text());
        }
        ApiError::bad_request(e.body_text())
    }
}

impl From<axum::extract::rejection::BytesRejection> for ApiError {
    fn from(e: axum::extract::rejection::BytesRejection) -> Self {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            return ApiError::too_large("the upload is larger than the server's limit");
        }
        ApiError::bad_request(e.body_text())
    }
}

/// A handler's result: a value or an [`ApiError`] response.
pub type ApiResult<T> = Result<T, ApiError>;
