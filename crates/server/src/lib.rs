//! Wakey's authoring web app: one process that serves the frontend (embedded from `web/`)
//! and a JSON API over the [`wakey`] facade, with uploads and projects in SQLite and a
//! folder by default, or in PostgreSQL and an S3 store ([`store`], docs/scale.md).
//!
//! Pipeline work runs on blocking threads behind a bounded queue ([`Pool`]); when the
//! queue is full, requests get HTTP 503 `{"error": "busy"}` at once instead of waiting.
//! The API is described in `docs/webapp.md`.
//!
//! `wakey_server::serve(config)` binds the port and runs until stopped (printing
//! "http://127.0.0.1:8080/" first); [`router`] gives the same app to mount or test:
//!
//! ```
//! use tower::ServiceExt;
//!
//! let dir = tempfile::tempdir()?;
//! let state = wakey_server::AppState::new(wakey_server::Config { data_dir: dir.path().into(), ..Default::default() }).unwrap();
//! let app = wakey_server::router(state);
//! let req = axum::http::Request::get("/api/params").header("host", "127.0.0.1").body(axum::body::Body::empty())?;
//! let res = tokio::runtime::Runtime::new()?.block_on(app.oneshot(req))?;
//! assert_eq!(res.status(), 200); // the parameter schema, as JSON
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod api;
mod assets;
pub mod detect;
pub mod error;
pub mod guard;
pub mod jobs;
pub mod store;
pub use api::MAX_SVG_BYTES;

use std::collections::HashMap;
use std::hash::Hash;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use axum::Router;
use tokio::sync::Semaphore;

pub use error::{ApiError, ApiResult};
pub use store::Store;

/// Limits on what clients may send.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Largest upload (GIF or font), in bytes.
    pub max_upload_bytes: usize,
    /// Largest JSON request body, in bytes.
    pub max_json_bytes: usize,
    /// Largest GIF width and height, in pixels.
    pub max_dimension: u32,
    /// Most GIF frames.
    pub max_frames: usize,
    /// Most pixels over all frames of a GIF (width × height × frames).
    pub max_total_pixels: u64,
    /// Most characters of text.
    pub max_text_chars: usize,
    /// Longest a generation (tracking, then deformation) may run; `None`: no limit.
    pub timeout: Option<std::time::Duration>,
}

impl Limits {
    /// The pipeline's [`wakey::Limits`] for these bounds (the CLI applies the same type);
    /// a bound of 0 is off.
    pub fn job(&self) -> wakey::Limits {
        let on = |v: u64| (v > 0).then_some(v);
        wakey::Limits {
            max_width: on(u64::from(self.max_dimension)).map(|_| self.max_dimension),
            max_height: on(u64::from(self.max_dimension)).map(|_| self.max_dimension),
            max_frames: on(self.max_frames as u64).map(|_| self.max_frames),
            max_pixels: on(self.max_total_pixels),
            max_text_chars: on(self.max_text_chars as u64).map(|_| self.max_text_chars),
            timeout: self.timeout,
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_upload_bytes: 20 << 20,
            max_json_bytes: 16 << 20,
            max_dimension: 1024,
            max_frames: 300,
            max_total_pixels: 150_000_000,
            max_text_chars: 500,
            timeout: Some(std::time::Duration::from_secs(120)),
        }
    }
}

/// How to run the server.
#[derive(Debug, Clone)]
pub struct Config {
    /// Address to bind: a host name or an IPv4/IPv6 address (default `127.0.0.1`).
    pub host: String,
    /// 0 picks a free port.
    pub port: u16,
    /// Where the database and uploaded files live (those of them that `database` and
    /// `storage` do not put elsewhere).
    pub data_dir: PathBuf,
    /// PostgreSQL for uploads' metadata and projects; `None`: SQLite in `data_dir`.
    /// Needs the `scale` feature. Its `Debug` hides the password.
    pub database: Option<store::DatabaseUrl>,
    /// S3 or a folder for uploaded files; `None`: `data_dir/files`. S3 needs the `scale`
    /// feature.
    pub storage: Option<store::StorageUrl>,
    /// Pipeline jobs that run at once.
    pub workers: usize,
    /// Pipeline jobs that may wait for a worker; more get "busy".
    pub queue: usize,
    /// Limits on uploads, requests and generations.
    pub limits: Limits,
    /// Origins allowed to call the API from another site (the browser extension's,
    /// e.g. `chrome-extension://<id>`). Empty: same origin only.
    pub allow_origins: Vec<String>,
    /// Host names served besides the bound host, `localhost`, `127.0.0.1` and `[::1]`
    /// (a check against DNS rebinding, see [`guard`]).
    pub allow_hosts: Vec<String>,
    /// FOMM detector weights (safetensors); needs the `fomm` feature.
    pub fomm_weights: Option<PathBuf>,
    /// Workers that take queued jobs (`POST /api/jobs`) from the database; 0: this server
    /// queues and reports jobs but runs none. Each runs a job only when one of the
    /// `workers` is free.
    pub job_workers: usize,
    /// How long a job's lease lasts without renewal: a job whose server died is taken
    /// again by another this long after its last renewal.
    pub job_lease: std::time::Duration,
    /// Jobs that may wait in the database's queue; more get "busy".
    pub max_queued_jobs: usize,
}

impl Default for Config {
    fn default() -> Self {
        let workers = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2).clamp(1, 8);
        Config {
            host: "127.0.0.1".into(),
            port: 8080,
            data_dir: PathBuf::from("wakey-data"),
            database: None,
            storage: None,
            workers,
            queue: 16,
            limits: Limits::default(),
            allow_origins: Vec::new(),
            allow_hosts: Vec::new(),
            fomm_weights: None,
            job_workers: workers,
            job_lease: std::time::Duration::from_secs(30),
            max_queued_jobs: 10_000,
        }
    }
}

/// A bounded queue in front of a fixed number of blocking workers.
pub struct Pool {
    workers: Arc<Semaphore>,
    /// Jobs admitted (running or waiting).
    admitted: AtomicUsize,
    capacity: usize,
}

struct Admission<'a>(&'a AtomicUsize);

/// A worker of the [`Pool`], held by a queued job while it runs ([`Pool::slot`]).
pub struct Slot<'a> {
    _permit: tokio::sync::OwnedSemaphorePermit,
    _admission: Admission<'a>,
}

impl Drop for Admission<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Pool {
    /// A pool of `workers` (at least 1) running jobs and `queue` more waiting.
    pub fn new(workers: usize, queue: usize) -> Pool {
        let workers = workers.max(1);
        Pool { workers: Arc::new(Semaphore::new(workers)), admitted: AtomicUsize::new(0), capacity: workers + queue }
    }

    /// Runs `f` on a blocking thread once a worker is free, or answers "busy" at once
    /// when `workers + queue` jobs are already admitted.
    pub async fn run<T: Send + 'static>(&self, f: impl FnOnce() -> ApiResult<T> + Send + 'static) -> ApiResult<T> {
        if self.admitted.fetch_add(1, Ordering::SeqCst) >= self.capacity {
            self.admitted.fetch_sub(1, Ordering::SeqCst);
            return Err(ApiError::busy());
        }
        let _admission = Admission(&self.admitted);
        let permit = self.workers.clone().acquire_owned().await.map_err(|_| ApiError::busy())?;
        // The permit moves into the thread: a client that hangs up does not free a
        // worker that is still busy.
        tokio::task::spawn_blocking(move || {
            let r = f();
            drop(permit);
            r
        })
        .await
        .map_err(|e| ApiError::internal(format!("the job failed: {e}")))?
    }

    /// Waits for a free worker, for work that is not a request (a queued job); the worker
    /// counts as admitted while the slot is held. `None` when the pool is closed.
    pub async fn slot(&self) -> Option<Slot<'_>> {
        let permit = self.workers.clone().acquire_owned().await.ok()?;
        self.admitted.fetch_add(1, Ordering::SeqCst);
        Some(Slot { _permit: permit, _admission: Admission(&self.admitted) })
    }

    /// Jobs admitted right now.
    pub fn load(&self) -> usize {
        self.admitted.load(Ordering::SeqCst)
    }
}

/// A small cache that forgets everything when full: the working set is one or two
/// animations being edited, and this never grows without bound.
pub(crate) struct Cache<K, V> {
    map: Mutex<HashMap<K, V>>,
    cap: usize,
}

impl<K: Eq + Hash, V: Clone> Cache<K, V> {
    pub fn new(cap: usize) -> Self {
        Cache { map: Mutex::new(HashMap::new()), cap }
    }
    pub fn get(&self, k: &K) -> Option<V> {
        self.map.lock().unwrap_or_else(|e| e.into_inner()).get(k).cloned()
    }
    pub fn put(&self, k: K, v: V) {
        let mut m = self.map.lock().unwrap_or_else(|e| e.into_inner());
        if m.len() >= self.cap {
            m.clear();
        }
        m.insert(k, v);
    }
}

/// GIF, key point count, background override, rim share (as bits: f64 is not `Hash`).
pub(crate) type TrackKey = (String, usize, Option<[u8; 3]>, u64);

/// Everything the handlers share.
pub struct AppState {
    /// The configuration the server started with.
    pub config: Config,
    /// Uploads and projects.
    pub store: Store,
    /// The queue pipeline jobs run through.
    pub pool: Pool,
    pub(crate) gifs: Cache<String, Arc<wakey::motion::DecodedGif>>,
    pub(crate) tracks: Cache<TrackKey, Arc<api::Tracked>>,
    pub(crate) fonts: Cache<String, Arc<(Vec<wakey::text::Font>, wakey::FontRef)>>,
    pub(crate) outlines: Cache<String, Arc<wakey::core::Outline>>,
    /// Word cloud layouts by their words, layout settings and font.
    pub(crate) clouds: Cache<String, Arc<wakey::shapes::wordcloud::Cloud>>,
    /// FOMM's detector, when configured.
    pub(crate) fomm: Option<detect::Fomm>,
    /// FOMM's key points per GIF id.
    pub(crate) fomm_tracks: Cache<String, Arc<api::Tracked>>,
    /// This server's side of the job queue.
    pub(crate) jobs: jobs::Jobs,
    /// The last deformations' per-glyph solvers, so that a preview after a dragged key
    /// point or a guard setting factorises only the frames that changed (bounded: see
    /// `SolverCache::default`).
    pub(crate) solvers: Mutex<wakey::core::SolverCache>,
}

impl AppState {
    /// Opens (or creates) the store (`config.database` and `config.storage`, by default
    /// in `config.data_dir`) and loads the FOMM weights when configured; fails when either
    /// cannot be used.
    pub fn new(config: Config) -> ApiResult<Arc<AppState>> {
        let fomm = config.fomm_weights.as_deref().map(detect::load).transpose()?;
        let store = Store::open_with(&config.data_dir, config.database.as_ref(), config.storage.as_ref())?;
        let pool = Pool::new(config.workers, config.queue);
        let jobs = jobs::Jobs::new(config.job_lease);
        Ok(Arc::new(AppState {
            config,
            store,
            pool,
            gifs: Cache::new(4),
            tracks: Cache::new(32),
            fonts: Cache::new(16),
            outlines: Cache::new(64),
            clouds: Cache::new(16),
            fomm,
            fomm_tracks: Cache::new(8),
            jobs,
            solvers: Default::default(),
        }))
    }

    /// Starts this server's job workers (`config.job_workers` threads that take queued
    /// jobs from the database), once; [`serve`] does. Needs no runtime.
    pub fn start_jobs(self: &Arc<Self>) {
        jobs::start(self, self.config.job_workers);
    }
}

/// The whole app: frontend, API, CORS and body limits.
pub fn router(state: Arc<AppState>) -> Router {
    api::router(state)
}

/// Builds the runtime, binds, prints `http://host:port/` as the first line on stdout
/// and serves until Ctrl+C.
pub fn serve(config: Config) -> std::io::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(config.workers.max(1) + 8)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let addr: SocketAddr = format!("{}:{}", bracket(&config.host), config.port)
            .parse()
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("bad --host: {e}")))?;
        let shared = config.database.is_some() || config.storage.is_some();
        let state = AppState::new(config).map_err(|e| std::io::Error::other(e.message))?;
        if shared {
            // On stderr (stdout's first line is the address); passwords show as ***.
            eprintln!("wakey: store: {}", state.store.describe());
        }
        let listener = tokio::net::TcpListener::bind(addr).await?;
        state.start_jobs();
        let local = listener.local_addr()?;
        let mut out = std::io::stdout();
        writeln!(out, "http://{local}/")?;
        out.flush()?;
        axum::serve(listener, router(state))
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
    })
}

fn bracket(host: &str) -> String {
    if host.contains(':') && !host.starts_with('[') {
        format!("[{host}]")
    } else {
        host.to_string()
    }
}
