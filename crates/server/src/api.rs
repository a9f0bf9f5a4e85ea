//! The HTTP API (see `docs/webapp.md`).

use std::sync::Arc;
use std::time::Instant;

use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, JsonRejection};
use axum::extract::{DefaultBodyLimit, Path, Query, State};
use axum::http::{header, HeaderValue, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use serde::Deserialize;
use serde_json::{json, Value};
use tower_http::cors::{AllowOrigin, CorsLayer};
use wakey::core::keypoints::KeypointFile;
use wakey::core::{KeypointTracks, Outline, Verb};
use wakey::motion::{decode_gif, DecodeLimits, DecodedGif, Tracker, TrackerParams};
use wakey::pipeline::{apply_point_offsets, gif_delays};
use wakey::text::{bundled, Font, FontFormat};
use wakey::{export, FontRef, Format, GifRef, Job, Params, PointOffset, Project, StyleSettings, TextSettings};

use crate::error::{ApiError, ApiResult};
use crate::store::{clean_name, Kind, Upload};
use crate::{assets, AppState};

type St = State<Arc<AppState>>;

pub fn router(state: Arc<AppState>) -> Router {
    let limits = &state.config.limits;
    // Room for the upload plus a little, so that the handler sees the overflow and
    // answers with its own JSON error.
    let upload_limit = DefaultBodyLimit::max(limits.max_upload_bytes + 1);
    let json_limit = DefaultBodyLimit::max(limits.max_json_bytes);
    let api = Router::new()
        .route("/api/health", get(health))
        .route("/api/fonts", get(fonts))
        .route("/api/uploads", get(list_uploads).post(upload).layer(upload_limit))
        .route("/api/uploads/{id}", get(upload_file))
        .route("/api/uploads/{id}/frames/{n}", get(upload_frame))
        .route("/api/track", axum::routing::post(track))
        .route("/api/preview", axum::routing::post(preview))
        .route("/api/projects", get(list_projects).post(create_project))
        .route("/api/projects/{id}", get(get_project).put(update_project).delete(delete_project))
        .route("/api/projects/{id}/export", get(export_project))
        .fallback(|| async { ApiError::not_found("no such API endpoint") })
        .layer(json_limit);
    let mut app = Router::new()
        .route("/", get(|| async { assets::asset("") }))
        .route("/{file}", get(|Path(f): Path<String>| async move { assets::asset(&f) }))
        .merge(api)
        .with_state(state.clone());
    let origins: Vec<HeaderValue> =
        state.config.allow_origins.iter().filter_map(|o| HeaderValue::from_str(o.trim_end_matches('/')).ok()).collect();
    if !origins.is_empty() {
        app = app.layer(
            CorsLayer::new()
                .allow_origin(AllowOrigin::list(origins))
                .allow_methods([Method::GET, Method::POST, Method::PUT, Method::DELETE])
                .allow_headers([header::CONTENT_TYPE]),
        );
    }
    app
}

async fn health(State(s): St) -> Json<Value> {
    let l = &s.config.limits;
    Json(json!({
        "ok": true,
        "version": env!("CARGO_PKG_VERSION"),
        "load": s.pool.load(),
        "limits": {
            "max_upload_bytes": l.max_upload_bytes,
            "max_dimension": l.max_dimension,
            "max_frames": l.max_frames,
            "max_total_pixels": l.max_total_pixels,
            "max_text_chars": l.max_text_chars,
        },
        "formats": Format::ALL.iter().map(|f| json!({"name": f.name(), "extension": f.extension(), "mime": f.mime()})).collect::<Vec<_>>(),
    }))
}

async fn fonts(State(s): St) -> ApiResult<Json<Value>> {
    let bundled: Vec<Value> = bundled::NAMES
        .iter()
        .filter_map(|n| bundled::by_name(n).map(|f| json!({"id": format!("bundled:{n}"), "family": f.family_name()})))
        .collect();
    let st = s.clone();
    let uploads = tokio::task::spawn_blocking(move || st.store.uploads(Some(Kind::Font), 50))
        .await
        .map_err(|e| ApiError::internal(e.to_string()))??;
    let uploaded: Vec<Value> = uploads
        .into_iter()
        .map(|u| json!({"id": format!("upload:{}", u.id), "family": u.family, "name": u.name}))
        .collect();
    Ok(Json(json!({"bundled": bundled, "uploaded": uploaded, "system": cfg!(feature = "system-fonts")})))
}

// ---- uploads ----

#[derive(Deserialize)]
struct UploadQuery {
    name: Option<String>,
}

fn decode_limits(s: &AppState) -> DecodeLimits {
    let l = &s.config.limits;
    DecodeLimits {
        max_width: l.max_dimension,
        max_height: l.max_dimension,
        max_frames: l.max_frames,
        max_total_pixels: l.max_total_pixels,
    }
}

async fn upload(
    State(s): St,
    Query(q): Query<UploadQuery>,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Response> {
    let body = body?;
    let limit = s.config.limits.max_upload_bytes;
    if body.len() > limit {
        return Err(ApiError::too_large(format!(
            "the file is {:.1} MB; the limit is {:.1} MB",
            body.len() as f64 / 1048576.0,
            limit as f64 / 1048576.0
        )));
    }
    if body.is_empty() {
        return Err(ApiError::bad_request("the upload is empty"));
    }
    let name = clean_name(q.name.as_deref().unwrap_or(""));
    let st = s.clone();
    let meta = s
        .pool
        .run(move || {
            let mut meta = Upload {
                id: String::new(),
                kind: Kind::Gif,
                name,
                bytes: 0,
                width: None,
                height: None,
                frames: None,
                family: None,
                created_at: 0,
            };
            if body.starts_with(b"GIF87a") || body.starts_with(b"GIF89a") {
                let gif = decode_gif(&body, &decode_limits(&st)).map_err(|e| ApiError::invalid(e.to_string()))?;
                meta.width = Some(gif.width);
                meta.height = Some(gif.height);
                meta.frames = Some(gif.frames.len() as u32);
                let m = st.store.put_upload(&body, meta)?;
                st.gifs.put(m.id.clone(), Arc::new(gif));
                Ok(m)
            } else if FontFormat::sniff(&body).is_some() {
                let font = Font::from_bytes(body.to_vec(), 0).map_err(|e| ApiError::invalid(e.to_string()))?;
                meta.kind = Kind::Font;
                meta.family = Some(font.family_name());
                st.store.put_upload(&body, meta)
            } else {
                Err(ApiError::new(
                    StatusCode::UNSUPPORTED_MEDIA_TYPE,
                    "unsupported_type",
                    "this is neither a GIF nor a font (TTF, OTF, TTC, WOFF, WOFF2)",
                ))
            }
        })
        .await?;
    Ok((StatusCode::CREATED, Json(meta)).into_response())
}

#[derive(Deserialize)]
struct ListQuery {
    kind: Option<String>,
    limit: Option<usize>,
}

async fn list_uploads(State(s): St, Query(q): Query<ListQuery>) -> ApiResult<Json<Value>> {
    let kind = match q.kind.as_deref() {
        None | Some("") => None,
        Some("gif") => Some(Kind::Gif),
        Some("font") => Some(Kind::Font),
        Some(k) => return Err(ApiError::bad_request(format!("unknown kind '{k}': use gif or font"))),
    };
    let limit = q.limit.unwrap_or(20).clamp(1, 200);
    let list = blocking(move || s.store.uploads(kind, limit)).await?;
    Ok(Json(json!({ "uploads": list })))
}

async fn upload_file(State(s): St, Path(id): Path<String>) -> ApiResult<Response> {
    let (meta, bytes) = blocking(move || {
        let meta = s.store.upload(&id)?;
        let kind = meta.kind;
        s.store.upload_bytes(&id, kind)
    })
    .await?;
    let mime = match meta.kind {
        Kind::Gif => "image/gif",
        Kind::Font => "application/octet-stream",
    };
    Ok(binary(bytes, mime, None))
}

/// One composited GIF frame as PNG: the correction view steps through these.
async fn upload_frame(State(s): St, Path((id, n)): Path<(String, usize)>) -> ApiResult<Response> {
    let st = s.clone();
    let png = s
        .pool
        .run(move || {
            let gif = load_gif(&st, &id)?;
            let f = gif.frames.get(n).ok_or_else(|| {
                ApiError::not_found(format!("the GIF has {} frames; there is no frame {n}", gif.frames.len()))
            })?;
            let img = wakey::render::Rgba { width: gif.width, height: gif.height, data: f.rgba.clone() };
            wakey::render::encode_png(&img).map_err(|e| ApiError::internal(e.to_string()))
        })
        .await?;
    let mut r = binary(png, "image/png", None);
    // Content-addressed: a frame of a hash never changes.
    r.headers_mut().insert(header::CACHE_CONTROL, HeaderValue::from_static("private, max-age=86400, immutable"));
    Ok(r)
}

fn load_gif(s: &AppState, id: &str) -> ApiResult<Arc<DecodedGif>> {
    if let Some(g) = s.gifs.get(&id.to_string()) {
        return Ok(g);
    }
    let (_, bytes) = s.store.upload_bytes(id, Kind::Gif)?;
    let gif = Arc::new(decode_gif(&bytes, &decode_limits(s)).map_err(|e| ApiError::invalid(e.to_string()))?);
    s.gifs.put(id.to_string(), gif.clone());
    Ok(gif)
}

// ---- tracking ----

pub(crate) struct Tracked {
    tracks: KeypointTracks,
    jumps: Vec<Vec<bool>>,
}

#[derive(Deserialize)]
struct TrackRequest {
    gif: String,
    #[serde(default = "default_keypoints")]
    keypoints: usize,
    #[serde(default)]
    gif_background: Option<[u8; 3]>,
}

fn default_keypoints() -> usize {
    10
}

fn tracked(s: &AppState, gif_id: &str, count: usize, background: Option<[u8; 3]>) -> ApiResult<Arc<Tracked>> {
    if !(1..=64).contains(&count) {
        return Err(ApiError::invalid(format!("the number of key points must be from 1 to 64, got {count}")));
    }
    let key = (gif_id.to_string(), count, background);
    if let Some(t) = s.tracks.get(&key) {
        return Ok(t);
    }
    let gif = load_gif(s, gif_id)?;
    let tracker = Tracker { params: TrackerParams { count, background } };
    let (tracks, report) = tracker.track_with_report(&gif).map_err(|e| ApiError::invalid(e.to_string()))?;
    let t = Arc::new(Tracked { tracks, jumps: report.jumps });
    s.tracks.put(key, t.clone());
    Ok(t)
}

async fn track(State(s): St, body: Result<Json<TrackRequest>, JsonRejection>) -> ApiResult<Json<Value>> {
    let Json(req) = body?;
    let st = s.clone();
    let t0 = Instant::now();
    let (t, delays) = s
        .pool
        .run(move || {
            let t = tracked(&st, &req.gif, req.keypoints, req.gif_background)?;
            let delays = gif_delays(load_gif(&st, &req.gif)?.as_ref());
            Ok((t, delays))
        })
        .await?;
    let file: Value = serde_json::from_str(&t.tracks.to_json()).map_err(|e| ApiError::internal(e.to_string()))?;
    Ok(Json(json!({
        "keypoints": file,
        "jumps": t.jumps,
        "delays_ms": delays,
        "colors": (0..t.tracks.frames.first().map_or(0, Vec::len)).map(color_hex).collect::<Vec<_>>(),
        "timing_ms": t0.elapsed().as_secs_f64() * 1000.0,
    })))
}

fn color_hex(i: usize) -> String {
    let c = wakey::render::keypoint_color(i);
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

// ---- generation ----

/// What every generating endpoint takes. Only `gif` and `text.text` are required.
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct GenerateRequest {
    gif: String,
    #[serde(default)]
    text: TextSettings,
    /// `bundled:<name>`, `upload:<sha256>` or `system:<family>`.
    #[serde(default = "default_font")]
    font: String,
    #[serde(default)]
    params: Params,
    #[serde(default)]
    style: StyleSettings,
    /// Corrected key points (the key point JSON layout); tracked when absent.
    #[serde(default)]
    keypoints: Option<KeypointFile>,
    /// Glyph control point edits, applied after the optimisation.
    #[serde(default)]
    point_offsets: Vec<PointOffset>,
    #[serde(default)]
    title: Option<String>,
}

fn default_font() -> String {
    "bundled:inter".into()
}

fn resolve_font(s: &AppState, spec: &str) -> ApiResult<Arc<(Vec<Font>, FontRef)>> {
    if let Some(f) = s.fonts.get(&spec.to_string()) {
        return Ok(f);
    }
    let primary = if let Some(name) = spec.strip_prefix("bundled:") {
        bundled::by_name(name).ok_or_else(|| {
            ApiError::invalid(format!("no bundled font '{name}': use one of {}", bundled::NAMES.join(", ")))
        })?
    } else if let Some(id) = spec.strip_prefix("upload:") {
        let (_, bytes) = s.store.upload_bytes(id, Kind::Font)?;
        Font::from_bytes(bytes, 0).map_err(|e| ApiError::invalid(e.to_string()))?
    } else if let Some(family) = spec.strip_prefix("system:") {
        system_font(family)?
    } else {
        return Err(ApiError::invalid(format!(
            "unknown font '{spec}': use bundled:<name>, upload:<id> or system:<family>"
        )));
    };
    let family = primary.family_name();
    let fonts = vec![primary, bundled::sans(), bundled::fallback()];
    let r = Arc::new((fonts, FontRef { family, source: spec.to_string() }));
    s.fonts.put(spec.to_string(), r.clone());
    Ok(r)
}

#[cfg(feature = "system-fonts")]
fn system_font(family: &str) -> ApiResult<Font> {
    wakey::text::system_font(family).map_err(|e| ApiError::invalid(e.to_string()))
}

#[cfg(not(feature = "system-fonts"))]
fn system_font(family: &str) -> ApiResult<Font> {
    Err(ApiError::invalid(format!("'{family}': this server was built without system fonts")))
}

struct Generated {
    job: Job,
    gif: Arc<DecodedGif>,
    fonts: Arc<(Vec<Font>, FontRef)>,
    result: wakey::JobResult,
    shape_ms: f64,
    deform_ms: f64,
}

fn generate(s: &AppState, req: &GenerateRequest) -> ApiResult<Generated> {
    let chars = req.text.text.chars().count();
    if chars == 0 || req.text.text.trim().is_empty() {
        return Err(ApiError::invalid("type some text to animate"));
    }
    if chars > s.config.limits.max_text_chars {
        return Err(ApiError::invalid(format!(
            "the text has {chars} characters; the limit is {}",
            s.config.limits.max_text_chars
        )));
    }
    let job = Job { text: req.text.clone(), params: req.params.clone() };
    job.validate()?;
    let gif = load_gif(s, &req.gif)?;
    let fonts = resolve_font(s, &req.font)?;
    let t0 = Instant::now();
    // Shaping is the same for every slider move: cache it by text settings and font.
    let key = serde_json::to_string(&(&req.text, &req.font)).map_err(|e| ApiError::internal(e.to_string()))?;
    let outline: Arc<Outline> = match s.outlines.get(&key) {
        Some(o) => o,
        None => {
            let o = Arc::new(job.shape(&fonts.0)?);
            s.outlines.put(key, o.clone());
            o
        }
    };
    let shape_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let tracks = match &req.keypoints {
        Some(file) => {
            let json = serde_json::to_string(file).map_err(|e| ApiError::internal(e.to_string()))?;
            let t = KeypointTracks::from_json(&json, Some((gif.width, gif.height)))
                .map_err(|e| ApiError::invalid(e.to_string()))?;
            if t.frames.len() != gif.frames.len() {
                return Err(ApiError::invalid(format!(
                    "the key points have {} frames but the GIF has {}",
                    t.frames.len(),
                    gif.frames.len()
                )));
            }
            t
        }
        None => tracked(s, &req.gif, req.params.keypoints, req.params.gif_background)?.tracks.clone(),
    };
    let t1 = Instant::now();
    let result = job.run_with_tracks(&outline, &tracks, &gif_delays(&gif), None, &mut |_, _, _| {})?;
    let deform_ms = t1.elapsed().as_secs_f64() * 1000.0;
    Ok(Generated { job, gif, fonts, result, shape_ms, deform_ms })
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn flat(points: &[wakey::core::Point]) -> Vec<f64> {
    points.iter().flat_map(|p| [round2(p.x), round2(p.y)]).collect()
}

fn verbs(v: &[Verb]) -> String {
    v.iter()
        .map(|v| match v {
            Verb::Move => 'M',
            Verb::Line => 'L',
            Verb::Quad => 'Q',
            Verb::Cubic => 'C',
            Verb::Close => 'Z',
        })
        .collect()
}

/// The outline's topology once, and each frame's control points as flat `[x, y, …]`
/// arrays (before hand edits, which the browser adds itself), so that the browser
/// draws frames with `Path2D`.
async fn preview(State(s): St, body: Result<Json<GenerateRequest>, JsonRejection>) -> ApiResult<Json<Value>> {
    let Json(req) = body?;
    let t0 = Instant::now();
    let st = s.clone();
    let out = s
        .pool
        .run(move || {
            let g = generate(&st, &req)?;
            let anim = &g.result.animation;
            let o = &anim.outline;
            let b = anim.bounds();
            let tk = &g.result.deformed.text_keypoints;
            Ok(json!({
                "outline": {
                    "points": o.len(),
                    "contours": o.contours.iter().map(|c| json!({
                        "part": c.part, "verbs": verbs(&c.verbs), "first": c.first_point, "count": c.point_count,
                    })).collect::<Vec<_>>(),
                    "parts": o.parts.iter().map(|p| json!({"text": p.text, "line": p.line})).collect::<Vec<_>>(),
                },
                "rest": flat(&o.points),
                "frames": anim.frames.iter().map(|f| flat(f)).collect::<Vec<_>>(),
                "delays_ms": anim.delays_ms,
                "bounds": [round2(b.x0), round2(b.y0), round2(b.x1), round2(b.y1)],
                "text_keypoints": tk.frames.iter().map(|f| flat(f)).collect::<Vec<_>>(),
                "flipped": g.result.deformed.flipped,
                "font": g.fonts.1,
                "gif": {"width": g.gif.width, "height": g.gif.height, "frames": g.gif.frames.len()},
                "timing_ms": {"shape": g.shape_ms, "deform": g.deform_ms},
                "params": g.job.params,
            }))
        })
        .await?;
    let mut out = out;
    out["timing_ms"]["server"] = json!(t0.elapsed().as_secs_f64() * 1000.0);
    Ok(Json(out))
}

// ---- projects ----

fn build_project(s: &AppState, req: &GenerateRequest) -> ApiResult<(String, String)> {
    let g = generate(s, req)?;
    wakey::export::style_of(&req.style)?;
    let upload = s.store.upload(&req.gif)?;
    let mut animation = g.result.animation;
    apply_point_offsets(&mut animation, &req.point_offsets)?;
    let mut project = Project::new(
        g.job.text.clone(),
        g.fonts.1.clone(),
        g.job.params.clone(),
        req.style.clone(),
        GifRef { name: Some(upload.name), width: g.gif.width, height: g.gif.height, frames: g.gif.frames.len() },
        &g.result.tracks,
        animation,
    );
    project.point_offsets = req.point_offsets.clone();
    let title =
        req.title.as_deref().map(clean_title).filter(|t| !t.is_empty()).unwrap_or_else(|| clean_title(&req.text.text));
    Ok((title, project.to_json()))
}

fn clean_title(t: &str) -> String {
    let s: String = t.chars().map(|c| if c.is_control() { ' ' } else { c }).take(80).collect();
    s.trim().to_string()
}

fn project_json(row: &crate::store::ProjectRow, json: &str) -> ApiResult<Value> {
    let project: Value = serde_json::from_str(json).map_err(|e| ApiError::internal(e.to_string()))?;
    let mut v = serde_json::to_value(row).map_err(|e| ApiError::internal(e.to_string()))?;
    let n = project["keypoints"]["keypoints"][0].as_array().map_or(0, Vec::len);
    v["colors"] = json!((0..n).map(color_hex).collect::<Vec<_>>());
    v["project"] = project;
    Ok(v)
}

async fn create_project(State(s): St, body: Result<Json<GenerateRequest>, JsonRejection>) -> ApiResult<Response> {
    let Json(req) = body?;
    let st = s.clone();
    let v = s
        .pool
        .run(move || {
            let (title, json) = build_project(&st, &req)?;
            let row = st.store.create_project(&title, &req.gif, &req.font, &json)?;
            project_json(&row, &json)
        })
        .await?;
    Ok((StatusCode::CREATED, Json(v)).into_response())
}

async fn update_project(
    State(s): St,
    Path(id): Path<i64>,
    body: Result<Json<GenerateRequest>, JsonRejection>,
) -> ApiResult<Json<Value>> {
    let Json(req) = body?;
    let st = s.clone();
    let v = s
        .pool
        .run(move || {
            st.store.project(id)?;
            let (title, json) = build_project(&st, &req)?;
            let row = st.store.update_project(id, &title, &req.gif, &req.font, &json)?;
            project_json(&row, &json)
        })
        .await?;
    Ok(Json(v))
}

async fn list_projects(State(s): St, Query(q): Query<ListQuery>) -> ApiResult<Json<Value>> {
    let limit = q.limit.unwrap_or(50).clamp(1, 500);
    let rows = blocking(move || s.store.projects(limit)).await?;
    Ok(Json(json!({ "projects": rows })))
}

async fn get_project(State(s): St, Path(id): Path<i64>) -> ApiResult<Json<Value>> {
    let (row, json) = blocking(move || s.store.project(id)).await?;
    Ok(Json(project_json(&row, &json)?))
}

async fn delete_project(State(s): St, Path(id): Path<i64>) -> ApiResult<StatusCode> {
    blocking(move || s.store.delete_project(id)).await?;
    Ok(StatusCode::NO_CONTENT)
}

#[derive(Deserialize)]
struct ExportQuery {
    format: Option<String>,
}

async fn export_project(State(s): St, Path(id): Path<i64>, Query(q): Query<ExportQuery>) -> ApiResult<Response> {
    let format = Format::from_name(q.format.as_deref().unwrap_or("gif"))?;
    let st = s.clone();
    let (title, bytes) = s
        .pool
        .run(move || {
            let (row, json) = st.store.project(id)?;
            let project = Project::from_json(&json)?;
            Ok((row.title, export(&project, format)?))
        })
        .await?;
    let file = format!("{}.{}", safe_file_stem(&title), format.extension());
    Ok(binary(bytes, format.mime(), Some(&file)))
}

/// A download name: ASCII letters, digits, `-` and `_` only.
fn safe_file_stem(title: &str) -> String {
    let s: String = title
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '-' })
        .take(40)
        .collect();
    let s = s.trim_matches('-').to_string();
    if s.is_empty() {
        "wakey".into()
    } else {
        s
    }
}

fn binary(bytes: Vec<u8>, mime: &'static str, download: Option<&str>) -> Response {
    let mut r = (StatusCode::OK, bytes).into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static("default-src 'none'; style-src 'unsafe-inline'"),
    );
    if let Some(name) = download {
        if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{name}\"")) {
            h.insert(header::CONTENT_DISPOSITION, v);
        }
    }
    r
}

/// Quick database work, off the async threads but outside the job queue.
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> ApiResult<T> + Send + 'static) -> ApiResult<T> {
    tokio::task::spawn_blocking(f).await.map_err(|e| ApiError::internal(format!("the request failed: {e}")))?
}
