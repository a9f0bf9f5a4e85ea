//! The durable job queue: `POST /api/jobs` queues a generation in the database (SQLite, or
//! PostgreSQL shared by every server), workers in any server take jobs under a lease and
//! renew it while they run, and a job whose server died is taken again by another once its
//! lease expires (docs/scale.md).
//!
//! - A worker takes a job with [`Metadata::claim_job`] (`FOR UPDATE SKIP LOCKED` on
//!   PostgreSQL), only when one of the server's pipeline workers ([`crate::Pool`]) is free.
//! - While the job runs, a heartbeat thread renews the lease and writes the progress (from
//!   the pipeline's progress callback) every [`HEARTBEAT`]; the renewal also tells it when a
//!   client asked to cancel, or when it lost the job.
//! - The project is saved and the job marked done in one transaction, and only while the
//!   worker still holds the job ([`Metadata::finish_job`]): a job is saved once, even when a
//!   slow server and the one that took its job over both finish it.
//! - A cancelled or lost job stops at its next budget check (between frames): the budget's
//!   clock reads as past every time limit ([`clock`]).

use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Value};

use crate::api::GenerateRequest;
use crate::error::{ApiError, ApiResult};
use crate::store::{JobRow, JobState, ProjectFields};
use crate::AppState;

/// How often a running job's lease is renewed and its progress written (at most: a lease
/// shorter than 3 heartbeats is renewed every third of it).
pub const HEARTBEAT: Duration = Duration::from_millis(500);
/// How often an idle worker looks for a job (sooner when this server queued one).
pub const POLL: Duration = Duration::from_millis(250);
/// A job taken this many times without finishing (its servers died each time) fails.
pub const MAX_ATTEMPTS: i64 = 3;

/// One server's side of the queue: who it is, and the jobs it runs.
pub struct Jobs {
    /// This server's name in the `owner` column: unique per process.
    owner: String,
    lease: Duration,
    /// Cancel flags of the jobs running here, so that a cancel sent to this server stops
    /// its job without waiting for the next heartbeat.
    running: Mutex<HashMap<i64, Arc<Running>>>,
    /// Bumped when a job is queued here, to wake the idle workers.
    queued: (Mutex<u64>, Condvar),
    started: AtomicBool,
}

/// What a running job shares with its heartbeat and the pipeline's callbacks.
struct Running {
    stop: AtomicBool,
    /// The progress, 0 to 100, as f64 bits.
    percent: AtomicU64,
    stage: Mutex<&'static str>,
}

impl Running {
    fn set(&self, stage: &'static str, percent: f64) {
        *self.stage.lock().unwrap_or_else(|e| e.into_inner()) = stage;
        self.percent.store(percent.clamp(0.0, 100.0).to_bits(), Ordering::Relaxed);
    }
    fn get(&self) -> (&'static str, f64) {
        (*self.stage.lock().unwrap_or_else(|e| e.into_inner()), f64::from_bits(self.percent.load(Ordering::Relaxed)))
    }
}

thread_local! {
    /// The job this thread is running, if any: what [`clock`] and [`report`] act on.
    static CURRENT: RefCell<Option<Arc<Running>>> = const { RefCell::new(None) };
}

/// A budget clock for pipeline work started at `start`: the time since then, or, on a job
/// that must stop (cancelled, or taken over), a time past any limit, so that the work stops
/// at its next check. Outside a job, just the time.
pub(crate) fn clock(start: Instant) -> impl Fn() -> Duration {
    let job = CURRENT.with(|c| c.borrow().clone());
    move || match &job {
        Some(j) if j.stop.load(Ordering::Relaxed) => Duration::from_secs(u64::MAX / 4),
        _ => start.elapsed(),
    }
}

/// The pipeline's progress callback: on a job, its percentage. Shaping (stage `preparing`)
/// reports no steps; tracking reports its frames (0–30 %, when the job tracks the GIF), the
/// deformation its frames (30–95 %), then saving and 100 %.
pub(crate) fn report(stage: wakey::Progress, done: usize, total: usize) {
    CURRENT.with(|c| {
        if let Some(j) = c.borrow().as_ref() {
            match stage {
                wakey::Progress::Tracking => j.set("tracking", 30.0 * done as f64 / total.max(1) as f64),
                wakey::Progress::Deforming => j.set("deforming", 30.0 + 65.0 * done as f64 / total.max(1) as f64),
                _ => {}
            }
        }
    });
}

impl Jobs {
    pub(crate) fn new(lease: Duration) -> Jobs {
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let owner = format!("{}-{}-{:x}", hostname(), std::process::id(), nanos);
        Jobs {
            owner,
            lease: lease.max(Duration::from_millis(300)),
            running: Mutex::new(HashMap::new()),
            queued: (Mutex::new(0), Condvar::new()),
            started: AtomicBool::new(false),
        }
    }

    fn lease_ms(&self) -> i64 {
        self.lease.as_millis().min(i64::MAX as u128) as i64
    }

    fn wake(&self) {
        let (m, cv) = &self.queued;
        *m.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        cv.notify_all();
    }

    /// Waits up to [`POLL`], or less when a job is queued here.
    fn idle(&self) {
        let (m, cv) = &self.queued;
        let g = m.lock().unwrap_or_else(|e| e.into_inner());
        let seen = *g;
        let _ = cv.wait_timeout_while(g, POLL, |n| *n == seen);
    }
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().chars().filter(|c| c.is_ascii_alphanumeric() || *c == '-').take(40).collect())
        .filter(|s: &String| !s.is_empty())
        .unwrap_or_else(|| "wakey".into())
}

/// Starts `n` job workers for this server (threads of their own), once; later calls do
/// nothing. `wakey serve` calls it; a test that mounts [`crate::router`] calls
/// [`AppState::start_jobs`].
pub(crate) fn start(state: &Arc<AppState>, n: usize) {
    if state.jobs.started.swap(true, Ordering::SeqCst) {
        return;
    }
    for i in 0..n {
        let s = state.clone();
        let _ = std::thread::Builder::new().name(format!("wakey-job-{i}")).spawn(move || worker(s));
    }
}

fn worker(s: Arc<AppState>) {
    // A small runtime of its own to wait for a free pipeline worker.
    let Ok(rt) = tokio::runtime::Builder::new_current_thread().build() else { return };
    loop {
        let Some(slot) = rt.block_on(s.pool.slot()) else { return };
        let claimed = s.store.jobs().claim_job(&s.jobs.owner, s.jobs.lease_ms());
        match claimed {
            Ok(Some(job)) => {
                run(&s, job);
                drop(slot);
            }
            Ok(None) => {
                drop(slot);
                s.jobs.idle();
            }
            Err(e) => {
                drop(slot);
                eprintln!("wakey: jobs: {}", e.message);
                std::thread::sleep(POLL * 4);
            }
        }
    }
}

fn run(s: &Arc<AppState>, job: crate::store::Claimed) {
    let q = s.store.jobs();
    let owner = &s.jobs.owner;
    if job.cancel {
        let _ = q.end_job(job.id, owner, JobState::Cancelled, None);
        return;
    }
    if job.attempts > MAX_ATTEMPTS {
        let msg = format!("taken {} times without finishing (its server stopped each time): given up", MAX_ATTEMPTS);
        let _ = q.end_job(job.id, owner, JobState::Failed, Some(&msg));
        return;
    }
    let running =
        Arc::new(Running { stop: AtomicBool::new(false), percent: AtomicU64::new(0), stage: Mutex::new("preparing") });
    let lost = Arc::new(AtomicBool::new(false));
    s.jobs.running.lock().unwrap_or_else(|e| e.into_inner()).insert(job.id, running.clone());
    let done = Arc::new((Mutex::new(false), Condvar::new()));
    let heartbeat = {
        let (s, running, lost, done) = (s.clone(), running.clone(), lost.clone(), done.clone());
        let id = job.id;
        std::thread::spawn(move || {
            let every = HEARTBEAT.min(s.jobs.lease / 3);
            let (m, cv) = &*done;
            let mut finished = m.lock().unwrap_or_else(|e| e.into_inner());
            loop {
                finished = cv.wait_timeout_while(finished, every, |f| !*f).unwrap_or_else(|e| e.into_inner()).0;
                if *finished {
                    return;
                }
                let (stage, percent) = running.get();
                match s.store.jobs().renew_job(id, &s.jobs.owner, s.jobs.lease_ms(), percent, stage) {
                    Ok(Some(cancel)) => {
                        if cancel {
                            running.stop.store(true, Ordering::Relaxed);
                        }
                    }
                    Ok(None) => {
                        // Taken over (this server was too slow to renew): stop, save nothing.
                        lost.store(true, Ordering::Relaxed);
                        running.stop.store(true, Ordering::Relaxed);
                    }
                    // The database is away for a moment: keep working, and try again.
                    Err(e) => eprintln!("wakey: jobs: job {id}: {}", e.message),
                }
            }
        })
    };
    CURRENT.with(|c| *c.borrow_mut() = Some(running.clone()));
    let result = serde_json::from_str::<GenerateRequest>(&job.request)
        .map_err(|e| ApiError::invalid(format!("the job's request: {e}")))
        .and_then(|req| crate::api::job_project(s, &req));
    CURRENT.with(|c| *c.borrow_mut() = None);
    running.set("saving", 95.0);
    let outcome = match result {
        _ if lost.load(Ordering::Relaxed) => Ok(()),
        _ if running.stop.load(Ordering::Relaxed) => q.end_job(job.id, owner, JobState::Cancelled, None).map(|_| ()),
        Ok(p) => {
            let fields = ProjectFields { title: &p.title, gif: &p.gif, font: &p.font, json: &p.json };
            q.finish_job(job.id, owner, p.over, fields, crate::store::now()).map(|_| ())
        }
        Err(e) => q.end_job(job.id, owner, JobState::Failed, Some(&e.message)).map(|_| ()),
    };
    if let Err(e) = outcome {
        // The lease runs out and another server takes the job again.
        eprintln!("wakey: jobs: job {}: {}", job.id, e.message);
    }
    *done.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
    done.1.notify_all();
    let _ = heartbeat.join();
    s.jobs.running.lock().unwrap_or_else(|e| e.into_inner()).remove(&job.id);
}

/// A generation's project, ready to save.
pub(crate) struct NewProject {
    pub title: String,
    pub gif: String,
    pub font: String,
    pub json: String,
    /// The saved project it replaces, or `None` for a new one.
    pub over: Option<i64>,
}

fn job_json(j: &JobRow) -> Value {
    let mut v = serde_json::to_value(j).unwrap_or_else(|_| json!({}));
    v["progress"] = json!((j.progress * 10.0).round() / 10.0);
    v
}

/// `POST /api/jobs`: a generation's body (as `POST /api/projects`, with `"project": id` to
/// save over that project as `PUT /api/projects/{id}` does), queued; 202 with the job.
pub(crate) async fn create(
    State(s): State<Arc<AppState>>,
    body: Result<Json<Value>, JsonRejection>,
) -> ApiResult<Response> {
    let Json(body) = body?;
    let req: GenerateRequest =
        serde_json::from_value(body.clone()).map_err(|e| ApiError::invalid(format!("the job: {e}")))?;
    let st = s.clone();
    let job = crate::api::blocking(move || {
        // A job naming a GIF or a project that is not there fails now, not later on a worker.
        st.store.upload(req.gif())?;
        if let Some(id) = req.project() {
            st.store.project(id)?;
        }
        let id =
            st.store.jobs().enqueue_job(&body.to_string(), st.config.max_queued_jobs)?.ok_or_else(ApiError::busy)?;
        st.jobs.wake();
        st.store.jobs().job(id)?.ok_or_else(|| ApiError::internal("the queued job is gone"))
    })
    .await?;
    let mut r = (StatusCode::ACCEPTED, Json(job_json(&job))).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/api/jobs/{}", job.id)) {
        r.headers_mut().insert(header::LOCATION, v);
    }
    Ok(r)
}

/// `GET /api/jobs/{id}`: its state, progress, and project once done; any server answers.
pub(crate) async fn get(State(s): State<Arc<AppState>>, Path(id): Path<i64>) -> ApiResult<Json<Value>> {
    let job = crate::api::blocking(move || s.store.jobs().job(id)).await?;
    job.map(|j| Json(job_json(&j))).ok_or_else(|| ApiError::not_found(format!("no job {id}")))
}

/// `DELETE /api/jobs/{id}`: cancels it (a running job stops at its next check); the job after.
pub(crate) async fn cancel(State(s): State<Arc<AppState>>, Path(id): Path<i64>) -> ApiResult<Json<Value>> {
    let st = s.clone();
    let job = crate::api::blocking(move || st.store.jobs().cancel_job(id)).await?;
    let job = job.ok_or_else(|| ApiError::not_found(format!("no job {id}")))?;
    if let Some(r) = s.jobs.running.lock().unwrap_or_else(|e| e.into_inner()).get(&id) {
        r.stop.store(true, Ordering::Relaxed);
    }
    Ok(Json(job_json(&job)))
}
