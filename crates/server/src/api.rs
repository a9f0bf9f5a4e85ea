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
use wakey::motion::{DecodedGif, Format as AnimationFormat};
use wakey::shapes::wordcloud::{self, CloudParams};
use wakey::shapes::{svg_outline, SvgOptions};
use wakey::text::{bundled, Font, FontFormat};
use wakey::{
    apply_point_offsets, gif_delays, gif_frames, FontRef, Format, Job, Motion, Params, PointOffset, Project,
    RunOptions, Settings, StyleSettings, TextSettings,
};

use crate::detect::{self, Detector};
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
        .route("/api/params", get(params))
        .route("/api/uploads", get(list_uploads).post(upload).layer(upload_limit))
        .route("/api/uploads/{id}", get(upload_file))
        .route("/api/uploads/{id}/frames/{n}", get(upload_frame))
        .route("/api/track", axum::routing::post(track))
        .route("/api/preview", axum::routing::post(preview))
        .route("/api/outline", axum::routing::post(outline))
        .route("/api/projects", get(list_projects).post(create_project))
        .route("/api/projects/{id}", get(get_project).put(update_project).patch(rename_project).delete(delete_project))
        .route("/api/projects/{id}/copy", axum::routing::post(copy_project))
        .route("/api/projects/{id}/export", get(export_project))
        .route("/api/jobs", axum::routing::post(crate::jobs::create))
        .route("/api/jobs/{id}", get(crate::jobs::get).delete(crate::jobs::cancel))
        .fallback(|| async { ApiError::not_found("no such API endpoint") })
        .layer(json_limit);
    let mut app = Router::new()
        .route("/", get(|| async { assets::asset("") }))
        .route("/{file}", get(|Path(f): Path<String>| async move { assets::asset(&f) }))
        .route("/engine/{file}", get(|Path(f): Path<String>| async move { assets::engine(&f) }))
        .merge(api)
        .with_state(state.clone());
    let origins: Vec<HeaderValue> =
        state.config.allow_origins.iter().filter_map(|o| HeaderValue::from_str(o.trim_end_matches('/')).ok()).collect();
    if !origins.is_empty() {
        app = app.layer(
            CorsLayer::new()
                .allow_origin(AllowOrigin::list(origins))
                .allow_methods([Method::GET, Method::POST, Method::PUT, Method::PATCH, Method::DELETE])
                .allow_headers([header::CONTENT_TYPE]),
        );
    }
    // Outermost: the Host and Origin checks run first, and every error leaves as JSON.
    app.layer(axum::middleware::from_fn_with_state(state.clone(), crate::guard::guard))
}

/// How long the readiness check waits for the database and the store.
const HEALTH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(5);

/// Readiness for a load balancer: 200 when the database answers a query and the blob store
/// a read (within [`HEALTH_TIMEOUT`]), else 503 with `ok: false` and which one failed.
async fn health(State(s): St) -> Response {
    let l = &s.config.limits;
    let st = s.clone();
    let check = tokio::time::timeout(HEALTH_TIMEOUT, tokio::task::spawn_blocking(move || st.store.check())).await;
    let late = format!("did not answer within {} s", HEALTH_TIMEOUT.as_secs());
    let (database, storage) = match check {
        Ok(Ok((db, blobs))) => (db.map_err(|e| e.message), blobs.map_err(|e| e.message)),
        Ok(Err(e)) => (Err(e.to_string()), Err(e.to_string())),
        Err(_) => (Err(late.clone()), Err(late)),
    };
    let ready = database.is_ok() && storage.is_ok();
    for (what, r) in [("database", &database), ("storage", &storage)] {
        if let Err(e) = r {
            // The detail goes to the log only (it may name internal hosts), never a password.
            eprintln!("wakey: health: the {what} is not ready: {e}");
        }
    }
    let state = |r: &Result<(), String>| if r.is_ok() { "ok" } else { "unavailable" };
    let body = Json(json!({
        "ok": ready,
        "database": state(&database),
        "storage": state(&storage),
        "version": env!("CARGO_PKG_VERSION"),
        "load": s.pool.load(),
        "limits": {
            "max_upload_bytes": l.max_upload_bytes,
            "max_dimension": l.max_dimension,
            "max_frames": l.max_frames,
            "max_total_pixels": l.max_total_pixels,
            "max_text_chars": l.max_text_chars,
        },
        // The key point detectors a job may ask for (`detector`); fomm only with --fomm-weights.
        "detectors": if s.fomm.is_some() { vec!["tracker", "fomm"] } else { vec!["tracker"] },
        // What the export offers: every format, MP4 and WebM only where ffmpeg runs.
        "formats": export_formats().iter().map(|f| json!({"name": f.name(), "extension": f.extension(), "mime": f.mime()})).collect::<Vec<_>>(),
        // What an upload may drive the text with; videos only where they can be decoded.
        "inputs": driving_inputs().iter().map(|(name, extensions, mime)| json!({"name": name, "extensions": extensions, "mime": mime})).collect::<Vec<_>>(),
    }));
    let code = if ready { StatusCode::OK } else { StatusCode::SERVICE_UNAVAILABLE };
    (code, body).into_response()
}

/// Whether the ffmpeg program runs here (asked once per process).
fn ffmpeg_runs() -> bool {
    static VIDEO: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *VIDEO.get_or_init(|| wakey::ffmpeg::Ffmpeg::default().available())
}

/// The formats `GET /api/projects/{id}/export` writes here: [`Format::ALL`], then MP4 and
/// WebM when the ffmpeg program runs.
fn export_formats() -> Vec<Format> {
    let video = ffmpeg_runs();
    Format::ALL.into_iter().chain(Format::VIDEO.into_iter().filter(|_| video)).collect()
}

/// The driving inputs an upload takes here (name, file extensions, MIME type): GIF, APNG and
/// WebP always; MP4, MOV and WebM when this build decodes video and ffmpeg runs.
fn driving_inputs() -> Vec<(&'static str, &'static [&'static str], &'static str)> {
    let still: [(&'static str, &'static [&'static str], &'static str); 3] =
        [("GIF", &["gif"], "image/gif"), ("APNG", &["apng", "png"], "image/apng"), ("WebP", &["webp"], "image/webp")];
    let video: [(&'static str, &'static [&'static str], &'static str); 3] = [
        ("MP4", &["mp4", "m4v"], "video/mp4"),
        ("MOV", &["mov"], "video/quicktime"),
        ("WebM", &["webm", "mkv"], "video/webm"),
    ];
    let decodes_video = cfg!(feature = "video") && ffmpeg_runs();
    still.into_iter().chain(video.into_iter().filter(|_| decodes_video)).collect()
}

/// The parameter schema (`wakey::settings::PARAMS`): name, type, default, range, off value,
/// help and slider of every parameter. The web app builds its sliders and defaults from it.
async fn params() -> Json<Value> {
    Json(wakey::settings::schema_json())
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
    let (meta, warnings) = s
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
            if let Some(format) = AnimationFormat::detect(&body) {
                // GIF, APNG, WebP as they are; a video (through ffmpeg) stored as the APNG of
                // its decoded frames, so that every later decode (and the browser's) needs no
                // video decoder and sees exactly these frames.
                let gif = st.config.limits.job().decode_animation(&body).map_err(video_error)?;
                let (stored, warnings) = if format.is_video() {
                    let apng = animation_apng(&gif)?;
                    (apng, vec![format!("the {format} video was converted to an animated PNG of its {} frames", gif.frames.len())])
                } else {
                    (body.to_vec(), vec![])
                };
                meta.width = Some(gif.width);
                meta.height = Some(gif.height);
                meta.frames = Some(gif.frames.len() as u32);
                let m = st.store.put_upload(&stored, meta)?;
                st.gifs.put(m.id.clone(), Arc::new(gif));
                Ok((m, warnings))
            } else if FontFormat::sniff(&body).is_some() {
                // Font::from_bytes also refuses a file cut short (wakey-text's table check).
                let font = Font::from_bytes(body.to_vec(), 0).map_err(|e| ApiError::invalid(e.to_string()))?;
                meta.kind = Kind::Font;
                meta.family = Some(font.family_name());
                Ok((st.store.put_upload(&body, meta)?, vec![]))
            } else if looks_like_svg(&body) {
                // Converted once here so that a broken SVG is refused at once, with its reason.
                let shape = svg_outline(&body, &svg_options()).map_err(|e| ApiError::invalid(e.to_string()))?;
                meta.kind = Kind::Svg;
                meta.width = Some(shape.size.0.round().clamp(0.0, u32::MAX as f64) as u32);
                meta.height = Some(shape.size.1.round().clamp(0.0, u32::MAX as f64) as u32);
                meta.frames = Some(shape.outline.parts.len() as u32);
                let m = st.store.put_upload(&body, meta)?;
                st.outlines.put(format!("svg:{}", m.id), Arc::new(shape.outline));
                Ok((m, shape.warnings))
            } else {
                Err(ApiError::new(
                    StatusCode::UNSUPPORTED_MEDIA_TYPE,
                    "unsupported_type",
                    "this is neither a driving animation (GIF, APNG, WebP, MP4, MOV, WebM), an SVG nor a font (TTF, OTF, TTC, WOFF, WOFF2)",
                ))
            }
        })
        .await?;
    let mut v = serde_json::to_value(&meta).map_err(|e| ApiError::internal(e.to_string()))?;
    v["warnings"] = json!(warnings);
    Ok((StatusCode::CREATED, Json(v)).into_response())
}

/// A driving animation's frames as a lossless APNG (pixel for pixel what was decoded).
fn animation_apng(gif: &DecodedGif) -> ApiResult<Vec<u8>> {
    wakey::render::encode_apng(&gif_frames(gif), &gif_delays(gif)).map_err(|e| ApiError::internal(e.to_string()))
}

/// A video this server cannot decode (no ffmpeg, or a build without video) is not the
/// client's fault in the way a corrupt file is: 415 with its own code and the reason.
fn video_error(e: wakey::Error) -> ApiError {
    use wakey::motion::MotionError;
    match &e {
        wakey::Error::Motion(MotionError::VideoDecoder(_) | MotionError::NeedsVideoDecoder(_)) => ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "no_video_decoder",
            format!("this server cannot read videos: {e}"),
        ),
        _ => ApiError::from(e),
    }
}

/// The MIME type of a stored driving animation, from its first bytes.
fn animation_mime(bytes: &[u8]) -> &'static str {
    match AnimationFormat::detect(bytes) {
        Some(AnimationFormat::Png) => "image/png",
        Some(AnimationFormat::WebP) => "image/webp",
        _ => "image/gif",
    }
}

/// Largest SVG upload: every control point is solved on every frame, so far below the GIF limit.
pub const MAX_SVG_BYTES: usize = 2 * 1024 * 1024;

fn svg_options() -> SvgOptions {
    SvgOptions { max_bytes: MAX_SVG_BYTES, ..SvgOptions::default() }
}

/// An XML document whose first element is `<svg` (after any BOM, prolog, comments and doctype).
fn looks_like_svg(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    let text = String::from_utf8_lossy(head);
    let t = text.trim_start_matches('\u{feff}').trim_start();
    t.starts_with('<') && t.contains("<svg")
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
        Some("svg") => Some(Kind::Svg),
        Some(k) => return Err(ApiError::bad_request(format!("unknown kind '{k}': use gif, svg or font"))),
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
        Kind::Gif => animation_mime(&bytes),
        Kind::Font => "application/octet-stream",
        Kind::Svg => "image/svg+xml",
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
    let gif = Arc::new(s.config.limits.job().decode_animation(&bytes).map_err(ApiError::from)?);
    s.gifs.put(id.to_string(), gif.clone());
    Ok(gif)
}

// ---- tracking ----

pub(crate) struct Tracked {
    tracks: KeypointTracks,
    jumps: Vec<Vec<bool>>,
    /// The tracker's doubt flags with their reasons (the correction view's guidance).
    doubts: Doubts,
}

/// The tracker's doubt flags, per frame and key point.
type Doubts = Vec<Vec<Option<wakey::motion::Doubt>>>;

#[derive(Deserialize)]
struct TrackRequest {
    gif: String,
    #[serde(default = "default_keypoints")]
    keypoints: usize,
    #[serde(default)]
    gif_background: Option<[u8; 3]>,
    /// How far the key points sit towards the character's rim (`TrackerParams::rim`).
    #[serde(default = "default_rim")]
    keypoint_rim: f64,
    #[serde(default)]
    detector: Detector,
}

fn default_keypoints() -> usize {
    10
}

fn default_rim() -> f64 {
    wakey::motion::DEFAULT_RIM
}

/// FOMM's key points of a GIF (its model fixes how many).
fn fomm_tracked(s: &AppState, gif_id: &str) -> ApiResult<Arc<Tracked>> {
    let f = s.fomm.as_ref().ok_or_else(detect::not_configured)?;
    if let Some(t) = s.fomm_tracks.get(&gif_id.to_string()) {
        return Ok(t);
    }
    let gif = load_gif(s, gif_id)?;
    let tracks = wakey::TextMotion::driving(f, &gif)?;
    let jumps = vec![vec![false; tracks.frames.first().map_or(0, Vec::len)]; tracks.frames.len()];
    let doubts = vec![vec![None; tracks.frames.first().map_or(0, Vec::len)]; tracks.frames.len()];
    let t = Arc::new(Tracked { tracks, jumps, doubts });
    s.fomm_tracks.put(gif_id.to_string(), t.clone());
    Ok(t)
}

fn tracked_by(s: &AppState, d: Detector, gif_id: &str, params: &Params) -> ApiResult<Arc<Tracked>> {
    match d {
        Detector::Tracker => tracked(s, gif_id, params),
        Detector::Fomm => fomm_tracked(s, gif_id),
    }
}

fn tracked(s: &AppState, gif_id: &str, params: &Params) -> ApiResult<Arc<Tracked>> {
    let (count, background, rim) = (params.keypoints, params.gif_background, params.keypoint_rim);
    let key = (gif_id.to_string(), count, background, rim.to_bits());
    if let Some(t) = s.tracks.get(&key) {
        return Ok(t);
    }
    let gif = load_gif(s, gif_id)?;
    // The per-job time limit, checked between frames (a stopped track is not cached).
    let start = Instant::now();
    let clock = crate::jobs::clock(start);
    let budget = wakey::Budget::new(s.config.limits.job(), Some(&clock));
    let (tracks, report) = wakey::track_reporting(&gif, params, &budget, &mut |d, t| {
        crate::jobs::report(wakey::Progress::Tracking, d, t);
    })?;
    let t = Arc::new(Tracked { tracks, jumps: report.jumps, doubts: report.doubts });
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
            let mut settings = Settings::default();
            settings.set("keypoints", json!(req.keypoints))?;
            settings.set("keypoint_rim", json!(req.keypoint_rim))?;
            settings.set("gif_background", json!(req.gif_background))?;
            let t = tracked_by(&st, req.detector, &req.gif, &settings.params)?;
            let delays = gif_delays(load_gif(&st, &req.gif)?.as_ref());
            Ok((t, delays))
        })
        .await?;
    let file = serde_json::to_value(t.tracks.to_file()).map_err(|e| ApiError::internal(e.to_string()))?;
    Ok(Json(json!({
        "keypoints": file,
        "jumps": t.jumps,
        "doubts": t.doubts,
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
    /// Parameters by their schema names (`{"alpha": 4, "max_glyph_lean": 10}`, see
    /// `GET /api/params`), applied over `text`, `params` and `style`.
    #[serde(default)]
    settings: Option<Value>,
    /// Corrected key points (the key point JSON layout); tracked when absent.
    #[serde(default)]
    keypoints: Option<KeypointFile>,
    /// Glyph control point edits, applied after the optimisation.
    #[serde(default)]
    point_offsets: Vec<PointOffset>,
    #[serde(default)]
    title: Option<String>,
    /// What is animated: the text (default), a word cloud or an uploaded SVG.
    #[serde(default)]
    source: Source,
    /// Where the key points come from. With `fomm` the shape's own key points are detected
    /// on its rendered rest state (as `wakey animate --detector fomm`).
    #[serde(default)]
    detector: Detector,
    /// The tracker's doubt flags for `keypoints` (as `/api/track` gave them), kept with a
    /// saved project so that reopening it shows them; a generation that tracks the GIF
    /// itself keeps its own.
    #[serde(default)]
    doubts: Option<Doubts>,
    /// Jobs only (`POST /api/jobs`): the saved project to save over (the web app's save of
    /// an open project); a new project when absent.
    #[serde(default)]
    project: Option<i64>,
}

/// The shape a job animates. `text` uses the request's `text`; the others ignore it.
#[derive(Debug, Clone, Default, Deserialize, serde::Serialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub(crate) enum Source {
    #[default]
    Text,
    Wordcloud(CloudSource),
    Svg {
        /// The upload id of the SVG.
        svg: String,
    },
}

/// A word cloud: `words` is text whose words are counted, or `word,weight` lines when `csv`.
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
#[serde(default)]
pub(crate) struct CloudSource {
    words: String,
    csv: bool,
    top: usize,
    palette: String,
    aspect: String,
    /// Deform each word's glyphs (the text pipeline) rather than move words rigidly.
    deform_glyphs: bool,
    seed: u64,
    min_size: f64,
    max_size: f64,
    density: f64,
}

impl Default for CloudSource {
    fn default() -> Self {
        CloudSource {
            words: String::new(),
            csv: false,
            top: 60,
            palette: "vivid".into(),
            aspect: "16:9".into(),
            deform_glyphs: false,
            seed: 1,
            min_size: 18.0,
            max_size: 96.0,
            density: 0.5,
        }
    }
}

/// Largest word list or text a word cloud takes.
const MAX_WORDS_BYTES: usize = 100_000;

fn cloud_colors(spec: &str) -> ApiResult<Vec<[u8; 4]>> {
    if let Some(p) = wordcloud::palette(spec) {
        return Ok(p);
    }
    let names: Vec<&str> = wordcloud::PALETTES.iter().map(|p| p.0).collect();
    spec.split(',')
        .map(|c| {
            wakey::color::parse_color(c.trim()).map_err(|_| {
                ApiError::invalid(format!(
                    "'{spec}' is neither a palette ({}) nor a list of CSS colours",
                    names.join(", ")
                ))
            })
        })
        .collect()
}

fn build_cloud(s: &AppState, c: &CloudSource, font: &str) -> ApiResult<Arc<wordcloud::Cloud>> {
    let key = serde_json::to_string(&(c, font)).map_err(|e| ApiError::internal(e.to_string()))?;
    if let Some(cl) = s.clouds.get(&key) {
        return Ok(cl);
    }
    if c.words.len() > MAX_WORDS_BYTES {
        return Err(ApiError::invalid(format!(
            "the word list is {} KB; the limit is {} KB",
            c.words.len().div_ceil(1024),
            MAX_WORDS_BYTES / 1024
        )));
    }
    let words = if c.csv {
        wordcloud::parse_weights_csv(&c.words).map_err(|e| ApiError::invalid(e.to_string()))?
    } else {
        if !(1..=wordcloud::MAX_WORDS).contains(&c.top) {
            return Err(ApiError::invalid(format!("top must be from 1 to {}, got {}", wordcloud::MAX_WORDS, c.top)));
        }
        wordcloud::count_words(&c.words, c.top)
    };
    if words.is_empty() {
        return Err(ApiError::invalid("there are no words to lay out (stop words and numbers are left out)"));
    }
    let params = CloudParams {
        min_size: c.min_size,
        max_size: c.max_size,
        aspect: wordcloud::parse_aspect(&c.aspect).map_err(|e| ApiError::invalid(e.to_string()))?,
        density: c.density,
        seed: c.seed,
        colors: cloud_colors(&c.palette)?,
        ..CloudParams::default()
    };
    let fonts = resolve_font(s, font)?;
    let cloud =
        Arc::new(wordcloud::build_cloud(&words, &fonts.0, &params).map_err(|e| ApiError::invalid(e.to_string()))?);
    s.clouds.put(key, cloud.clone());
    Ok(cloud)
}

fn svg_shape(s: &AppState, id: &str) -> ApiResult<Arc<Outline>> {
    let key = format!("svg:{id}");
    if let Some(o) = s.outlines.get(&key) {
        return Ok(o);
    }
    let (_, bytes) = s.store.upload_bytes(id, Kind::Svg)?;
    let shape = svg_outline(&bytes, &svg_options()).map_err(|e| ApiError::invalid(e.to_string()))?;
    let o = Arc::new(shape.outline);
    s.outlines.put(key, o.clone());
    Ok(o)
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
    gif: Arc<DecodedGif>,
    g: wakey::Generated,
    /// The rest outline deformed (before densification), when the browser can deform it
    /// again itself: text, SVG and glyph-deformed word clouds driven by key points.
    rest: Option<Arc<Outline>>,
    /// The tracker's doubt flags, when the generation tracked the GIF itself.
    doubts: Option<Doubts>,
    shape_ms: f64,
    deform_ms: f64,
}

fn check_text(s: &AppState, text: &str) -> ApiResult<()> {
    if text.trim().is_empty() {
        return Err(ApiError::invalid("type some text to animate"));
    }
    s.config.limits.job().check_text(text).map_err(ApiError::from)
}

/// The request's settings: `text`, `params` and `style`, then the flat `settings` on top.
fn settings_of(req: &GenerateRequest) -> ApiResult<Settings> {
    let mut settings = Settings {
        text: req.text.clone(),
        params: req.params.clone(),
        style: req.style.clone(),
        output: Default::default(),
    };
    if let Some(flat) = &req.settings {
        settings.update(flat)?;
    }
    if !matches!(req.source, Source::Text) {
        settings.text = TextSettings::default();
    }
    settings.validate()?;
    Ok(settings)
}

/// What a request animates, shaped (cached by text settings and font), within `budget`.
fn source_of(
    s: &AppState,
    req: &GenerateRequest,
    settings: &Settings,
    fonts: &(Vec<Font>, FontRef),
    budget: &wakey::Budget<'_>,
) -> ApiResult<wakey::Source> {
    Ok(match &req.source {
        Source::Text => {
            // Shaping is the same for every slider move: cache it by text settings and font.
            let key =
                serde_json::to_string(&(&settings.text, &req.font)).map_err(|e| ApiError::internal(e.to_string()))?;
            let outline = match s.outlines.get(&key) {
                Some(o) => o,
                None => {
                    let job = Job { text: settings.text.clone(), params: settings.params.clone() };
                    let o = Arc::new(job.shape(&fonts.0, budget)?);
                    s.outlines.put(key, o.clone());
                    o
                }
            };
            wakey::Source::Outline { outline, reference: fonts.1.clone() }
        }
        Source::Wordcloud(c) => wakey::Source::WordCloud {
            cloud: build_cloud(s, c, &req.font)?,
            font: fonts.1.clone(),
            deform_glyphs: c.deform_glyphs,
        },
        Source::Svg { svg } => {
            let upload = s.store.upload(svg)?;
            wakey::Source::Outline { outline: svg_shape(s, svg)?, reference: FontRef::svg(&upload.name) }
        }
    })
}

/// The rest outline the app's WebAssembly engine deforms again for new parameters (before
/// densification), where it can: not with a detector, nor a word cloud moved rigidly.
fn engine_outline(source: &wakey::Source, detector: Detector) -> Option<Arc<Outline>> {
    match (source, detector) {
        (_, Detector::Fomm) => None,
        (wakey::Source::Outline { outline, .. }, _) => Some(outline.clone()),
        (wakey::Source::WordCloud { cloud, deform_glyphs: true, .. }, _) => Some(Arc::new(cloud.outline.clone())),
        _ => None,
    }
}

fn generate(s: &AppState, req: &GenerateRequest, gif_name: Option<String>) -> ApiResult<Generated> {
    let settings = settings_of(req)?;
    if matches!(req.source, Source::Text) {
        check_text(s, &settings.text.text)?;
    }
    if req.detector == Detector::Fomm && s.fomm.is_none() {
        return Err(detect::not_configured());
    }
    let gif = load_gif(s, &req.gif)?;
    let fonts = resolve_font(s, &req.font)?;
    let t0 = Instant::now();
    // The per-job time limit for the deformation (tracking has its own, in `tracked`).
    let clock = crate::jobs::clock(t0);
    let budget = wakey::Budget::new(s.config.limits.job(), Some(&clock));
    let source = source_of(s, req, &settings, &fonts, &budget)?;
    let shape_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let rest = engine_outline(&source, req.detector);
    let corrected = match &req.keypoints {
        Some(file) => Some(wakey::pipeline::keypoints_for(file.clone(), &gif)?),
        None => None,
    };
    // The tracker's flags, when this generation tracked the GIF.
    let mut doubts = None;
    let motion = match (req.detector, &s.fomm, corrected) {
        (Detector::Fomm, Some(f), driving) => {
            let driving = match driving {
                Some(t) => t,
                None => fomm_tracked(s, &req.gif)?.tracks.clone(),
            };
            Motion::Detector { detector: f, driving: Some(driving) }
        }
        (_, _, Some(t)) => Motion::Keypoints(t),
        (_, _, None) => {
            let t = tracked(s, &req.gif, &settings.params)?;
            doubts = Some(t.doubts.clone());
            Motion::Keypoints(t.tracks.clone())
        }
    };
    let t1 = Instant::now();
    let g = wakey::pipeline::generate_cached(
        &source,
        motion,
        &settings,
        &gif,
        RunOptions { budget, progress: Some(&mut crate::jobs::report), gif_name },
        &s.solvers,
    )?;
    Ok(Generated { gif, g, rest, doubts, shape_ms, deform_ms: t1.elapsed().as_secs_f64() * 1000.0 })
}

fn rgba_css(c: [u8; 4]) -> String {
    format!("rgba({},{},{},{})", c[0], c[1], c[2], round2(c[3] as f64 / 255.0))
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn flat(points: &[wakey::core::Point]) -> Vec<f64> {
    points.iter().flat_map(|p| [round2(p.x), round2(p.y)]).collect()
}

fn verbs(v: &[Verb]) -> String {
    v.iter().map(|v| v.letter()).collect()
}

/// The outline's topology once, and each frame's control points as flat `[x, y, …]`
/// arrays (before hand edits, which the browser adds itself), so that the browser
/// draws frames with `Path2D`.
/// With `?engine=1`, also `engine.outline`: the rest outline (before densification) that the
/// app's WebAssembly engine deforms again for new parameters, absent where it cannot.
async fn preview(
    State(s): St,
    Query(q): Query<PreviewQuery>,
    body: Result<Json<GenerateRequest>, JsonRejection>,
) -> ApiResult<Json<Value>> {
    let Json(req) = body?;
    let t0 = Instant::now();
    let st = s.clone();
    let out = s
        .pool
        .run(move || {
            let g = generate(&st, &req, None)?;
            let anim = &g.g.project.animation;
            let o = &anim.outline;
            let b = anim.bounds();
            Ok(json!({
                "outline": {
                    "points": o.len(),
                    "contours": o.contours.iter().map(|c| json!({
                        "part": c.part, "verbs": verbs(&c.verbs), "first": c.first_point, "count": c.point_count,
                    })).collect::<Vec<_>>(),
                    "parts": o.parts.iter().map(|p| json!({
                        "text": p.text, "line": p.line,
                        "fill": p.fill.map(rgba_css), "filled": p.filled,
                        "fill_rule": if matches!(p.fill_rule, wakey::core::FillRule::EvenOdd) { "evenodd" } else { "nonzero" },
                        "stroke": p.stroke.as_ref().map(|s| json!({"color": s.color.map(rgba_css), "width": s.width, "join": s.join, "cap": s.cap})),
                    })).collect::<Vec<_>>(),
                },
                "rest": flat(&o.points),
                "frames": anim.frames.iter().map(|f| flat(f)).collect::<Vec<_>>(),
                "delays_ms": anim.delays_ms,
                "bounds": [round2(b.x0), round2(b.y0), round2(b.x1), round2(b.y1)],
                "text_keypoints": g.g.text_keypoints.iter().map(|f| flat(f)).collect::<Vec<_>>(),
                "flipped": g.g.flipped,
                "font": g.g.project.font,
                "gif": {"width": g.gif.width, "height": g.gif.height, "frames": g.gif.frames.len()},
                "timing_ms": {"shape": g.shape_ms, "deform": g.deform_ms},
                "params": g.g.project.params,
                "engine": match (&g.rest, q.engine) {
                    (Some(rest), Some(1)) => json!({"outline": rest.as_ref()}),
                    _ => Value::Null,
                },
            }))
        })
        .await?;
    let mut out = out;
    out["timing_ms"]["server"] = json!(t0.elapsed().as_secs_f64() * 1000.0);
    Ok(Json(out))
}

#[derive(Deserialize)]
struct PreviewQuery {
    engine: Option<u8>,
}

/// `POST /api/outline`: the rest outline the app's engine deforms (`{"outline": …}`, `null`
/// where the engine cannot take this source), from a preview's body, without tracking or
/// deforming: after a project made by a job the app takes its engine outline from here, so
/// the first edit is computed in the browser and the pipeline is not run again for it.
async fn outline(State(s): St, body: Result<Json<GenerateRequest>, JsonRejection>) -> ApiResult<Json<Value>> {
    let Json(req) = body?;
    let st = s.clone();
    s.pool
        .run(move || {
            let settings = settings_of(&req)?;
            if matches!(req.source, Source::Text) {
                check_text(&st, &settings.text.text)?;
            }
            let fonts = resolve_font(&st, &req.font)?;
            let clock = crate::jobs::clock(Instant::now());
            let budget = wakey::Budget::new(st.config.limits.job(), Some(&clock));
            let source = source_of(&st, &req, &settings, &fonts, &budget)?;
            Ok(Json(json!({ "outline": engine_outline(&source, req.detector).as_deref() })))
        })
        .await
}

// ---- projects ----

fn build_project(s: &AppState, req: &GenerateRequest) -> ApiResult<(String, String)> {
    let upload = s.store.upload(&req.gif)?;
    let g = generate(s, req, Some(upload.name))?;
    let mut project = g.g.project;
    apply_point_offsets(&mut project.animation, &req.point_offsets)?;
    project.point_offsets = req.point_offsets.clone();
    let title = req
        .title
        .as_deref()
        .map(clean_title)
        .filter(|t| !t.is_empty())
        .unwrap_or_else(|| clean_title(&project.text.text));
    let doubts = match (&req.doubts, g.doubts) {
        (Some(d), _) => Some(check_doubts(d, &project.keypoints)?.clone()),
        (None, d) => d,
    };
    let mut json = project.to_json();
    // What the app reopens a project with beside the project file, which ignores them: a
    // word cloud's or an SVG's source, and the tracker's doubt flags.
    let source = !matches!(req.source, Source::Text);
    if source || doubts.is_some() {
        let mut v: Value = serde_json::from_str(&json).map_err(|e| ApiError::internal(e.to_string()))?;
        if source {
            v["source"] = serde_json::to_value(&req.source).map_err(|e| ApiError::internal(e.to_string()))?;
        }
        if let Some(d) = doubts {
            v["doubts"] = serde_json::to_value(d).map_err(|e| ApiError::internal(e.to_string()))?;
        }
        json = v.to_string();
    }
    Ok((title, json))
}

/// Doubt flags sent with a save: one row per frame of the key points, one entry per point.
fn check_doubts<'a>(d: &'a Doubts, kp: &KeypointFile) -> ApiResult<&'a Doubts> {
    let (frames, points) = (kp.keypoints.len(), kp.keypoints.first().map_or(0, Vec::len));
    if d.len() != frames || d.iter().any(|row| row.len() != points) {
        return Err(ApiError::invalid(format!(
            "doubts: one row of {points} per frame of the key points ({frames} frames), not {} rows",
            d.len()
        )));
    }
    Ok(d)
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

/// `PATCH /api/projects/{id}` and `POST /api/projects/{id}/copy`: a new title only.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TitleRequest {
    title: Option<String>,
}

/// A title from a rename or copy request: control characters become spaces, at most 80
/// characters, not empty.
fn title_of(req: &TitleRequest) -> ApiResult<Option<String>> {
    match req.title.as_deref().map(clean_title) {
        Some(t) if t.is_empty() => Err(ApiError::invalid("title: empty")),
        t => Ok(t),
    }
}

/// Renames a project; nothing is built again (the stored animation stays).
async fn rename_project(
    State(s): St,
    Path(id): Path<i64>,
    body: Result<Json<TitleRequest>, JsonRejection>,
) -> ApiResult<Json<Value>> {
    let Json(req) = body?;
    let title = title_of(&req)?.ok_or_else(|| ApiError::invalid("title: missing"))?;
    let v = blocking(move || {
        let row = s.store.rename_project(id, &title)?;
        let (_, json) = s.store.project(id)?;
        project_json(&row, &json)
    })
    .await?;
    Ok(Json(v))
}

/// Saves a copy of a project as stored, titled as asked or "… (copy)"; nothing is built
/// again.
async fn copy_project(
    State(s): St,
    Path(id): Path<i64>,
    body: Result<Json<TitleRequest>, JsonRejection>,
) -> ApiResult<Response> {
    let Json(req) = body?;
    let title = title_of(&req)?;
    let v = blocking(move || {
        // The stored project is read once, for its title and its copy.
        let (row, json) = s
            .store
            .copy_project(id, |original| title.unwrap_or_else(|| clean_title(&format!("{} (copy)", original.title))))?;
        project_json(&row, &json)
    })
    .await?;
    Ok((StatusCode::CREATED, Json(v)).into_response())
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

/// `GET /api/projects/{id}/export?format=gif&speed=2&loop=1&preset=telegram`: `format` and
/// any parameter of the schema's `Output` group (`wakey::PARAMS`), by the names the CLI's
/// flags have (`ping_pong` or `ping-pong`); values as on the command line (`none` for off).
/// MP4 and WebM go through ffmpeg where the server has it. Composition with the GIF is not
/// offered here: the server keeps no GIF with the project.
async fn export_project(
    State(s): St,
    Path(id): Path<i64>,
    Query(q): Query<Vec<(String, String)>>,
) -> ApiResult<Response> {
    let mut format_name = None;
    let mut settings = Settings::default();
    for (name, value) in &q {
        if name == "format" {
            format_name = Some(value.clone());
            continue;
        }
        match wakey::settings::param(name) {
            Some(p) if p.group == wakey::settings::Group::Output => settings.set_str(name, value)?,
            _ => {
                return Err(ApiError::bad_request(format!(
                    "unknown export option '{name}': give format and the output parameters of GET /api/params (group output)"
                )))
            }
        }
    }
    let out = settings.output;
    let format = match (format_name, out.preset) {
        (None, Some(preset)) => wakey::export::preset_format(preset),
        (name, _) => out.format(Format::from_name(name.as_deref().unwrap_or("gif"))?)?,
    };
    let st = s.clone();
    let (title, bytes) = s
        .pool
        .run(move || {
            let (row, json) = st.store.project(id)?;
            let project = Project::from_json(&json)?;
            Ok((row.title, wakey::export_output(&project, format, &out, None)?.bytes))
        })
        .await?;
    let file = format!("{}.{}", safe_file_stem(&title), format.extension());
    let mut r = binary(bytes, format.mime(), Some(&file));
    if let Some(v) = utf8_file_name(&title, format.extension()) {
        r.headers_mut().insert(header::CONTENT_DISPOSITION, v);
    }
    Ok(r)
}

/// `attachment` with the ASCII name and, for titles beyond it, the title itself as an
/// RFC 5987 `filename*` (percent-encoded UTF-8: no quote, CR or LF can reach the header).
fn utf8_file_name(title: &str, ext: &str) -> Option<HeaderValue> {
    let stem: String = title.chars().filter(|c| !c.is_control() && !"/\\\"".contains(*c)).take(60).collect();
    let stem = stem.trim();
    if stem.is_empty() || stem.is_ascii() {
        return None;
    }
    let enc: String = format!("{stem}.{ext}")
        .bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect();
    let v = format!("attachment; filename=\"{}.{ext}\"; filename*=UTF-8''{enc}", safe_file_stem(title));
    HeaderValue::from_str(&v).ok()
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

// ---- queued jobs (crate::jobs) ----

impl GenerateRequest {
    /// The upload id of the driving GIF.
    pub(crate) fn gif(&self) -> &str {
        &self.gif
    }

    /// The project a job saves over, if any.
    pub(crate) fn project(&self) -> Option<i64> {
        self.project
    }
}

/// A queued job's work: the project `POST /api/projects` would save, not saved yet (the
/// job queue saves it in one transaction with the job's end).
pub(crate) fn job_project(s: &AppState, req: &GenerateRequest) -> ApiResult<crate::jobs::NewProject> {
    let (title, json) = build_project(s, req)?;
    Ok(crate::jobs::NewProject { title, gif: req.gif.clone(), font: req.font.clone(), json, over: req.project })
}

/// Quick database work, off the async threads but outside the job queue.
pub(crate) async fn blocking<T: Send + 'static>(f: impl FnOnce() -> ApiResult<T> + Send + 'static) -> ApiResult<T> {
    tokio::task::spawn_blocking(f).await.map_err(|e| ApiError::internal(format!("the request failed: {e}")))?
}
