//! The durable job queue (`POST /api/jobs`, docs/scale.md) and `/api/health` readiness.
//!
//! On the default store (SQLite, always run): a job runs and saves its project once, bad
//! jobs are refused, cancels, a lease that expires is taken over and the late server saves
//! nothing, concurrent claims never share a job, readiness turns 503 when the store fails.
//!
//! On the real services (scripts/services.sh; skipped with a loud notice without them,
//! a failure with WAKEY_TEST_SHARED=1): two replicas' claims never share a job, health is
//! 503 when the database is gone, and two server processes on one PostgreSQL and S3, one
//! of them `kill -9`ed while it runs a job: the other finishes it within lease + 5 s, every
//! job is saved exactly once, and no acknowledged save is lost.

mod common;

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use common::shared::services;
use common::*;
use serde_json::{json, Value};
use wakey_server::store::{Finished, JobState, ProjectFields, StorageUrl, Store};
use wakey_server::{AppState, Config};

async fn delete(app: &App, uri: &str) -> Resp {
    send(app, Request::delete(uri).body(Body::empty()).unwrap()).await
}

/// Polls `GET /api/jobs/{id}` until `done` says so, at most `limit`; returns the last answer
/// and every progress value seen.
async fn wait_job(app: &App, id: i64, limit: Duration, done: impl Fn(&Value) -> bool) -> (Value, Vec<f64>) {
    let t0 = Instant::now();
    let mut seen = Vec::new();
    loop {
        let r = get(app, &format!("/api/jobs/{id}")).await;
        assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
        let v = r.json();
        if std::env::var_os("WAKEY_JOBS_DEBUG").is_some() {
            eprintln!("{:.2} {} {} {}", t0.elapsed().as_secs_f64(), v["state"], v["stage"], v["progress"]);
        }
        seen.push(v["progress"].as_f64().unwrap());
        if done(&v) {
            return (v, seen);
        }
        assert!(t0.elapsed() < limit, "job {id} not there within {limit:?}: {v}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn ended(v: &Value) -> bool {
    matches!(v["state"].as_str(), Some("done" | "failed" | "cancelled"))
}

fn jobs_app(f: impl FnOnce(&mut Config)) -> App {
    app_with(|c| {
        c.job_workers = 1;
        c.job_lease = Duration::from_secs(2);
        f(c);
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_queued_job_runs_and_saves_its_project_once() {
    let app = jobs_app(|_| {});
    app.state.start_jobs();
    let gif = gif_id(&app).await;
    let r =
        post_json(&app, Method::POST, "/api/jobs", &json!({"gif": gif, "title": "queued", "text": {"text": "Jobs"}}))
            .await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", String::from_utf8_lossy(&r.body));
    let job = r.json();
    let id = job["id"].as_i64().unwrap();
    assert_eq!(r.headers["location"], format!("/api/jobs/{id}"));
    assert!(matches!(job["state"].as_str(), Some("queued" | "running")), "{job}");
    let (v, seen) = wait_job(&app, id, Duration::from_secs(120), ended).await;
    assert_eq!(v["state"], "done", "{v}");
    assert_eq!(v["progress"], 100.0);
    assert_eq!(v["attempts"], 1);
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "progress never goes back: {seen:?}");
    let pid = v["project"].as_i64().expect("the project's id");
    let p = get(&app, &format!("/api/projects/{pid}")).await;
    assert_eq!(p.status, StatusCode::OK);
    assert_eq!(p.json()["title"], "queued");
    assert_eq!(p.json()["project"]["text"]["text"], "Jobs");
    assert_eq!(get(&app, "/api/projects").await.json()["projects"].as_array().unwrap().len(), 1);
    // The synchronous route is unchanged beside the queue.
    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": gif, "text": {"text": "Sync"}})).await;
    assert_eq!(r.status, StatusCode::CREATED);
}

/// `"project": id` in a job's body saves over that project (the web app's saves of an open
/// project go through the queue, with progress): same id, new fields, no second project.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_with_a_project_saves_over_it() {
    let app = jobs_app(|_| {});
    app.state.start_jobs();
    let gif = gif_id(&app).await;
    let r =
        post_json(&app, Method::POST, "/api/jobs", &json!({"gif": gif, "title": "one", "text": {"text": "One"}})).await;
    let (v, _) = wait_job(&app, r.json()["id"].as_i64().unwrap(), Duration::from_secs(120), ended).await;
    let pid = v["project"].as_i64().expect("saved");
    let before = get(&app, &format!("/api/projects/{pid}")).await.json();
    let body = json!({"gif": gif, "title": "two", "text": {"text": "Two"}, "project": pid});
    let r = post_json(&app, Method::POST, "/api/jobs", &body).await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", String::from_utf8_lossy(&r.body));
    let (v, seen) = wait_job(&app, r.json()["id"].as_i64().unwrap(), Duration::from_secs(120), ended).await;
    assert_eq!((v["state"].as_str(), v["project"].as_i64()), (Some("done"), Some(pid)), "{v}");
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "progress never goes back: {seen:?}");
    let after = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!((after["title"].as_str(), after["project"]["text"]["text"].as_str()), (Some("two"), Some("Two")));
    assert_eq!(after["created_at"], before["created_at"]);
    assert_eq!(get(&app, "/api/projects").await.json()["projects"].as_array().unwrap().len(), 1);
    // Over a project that is not there: refused at once.
    let body = json!({"gif": gif, "text": {"text": "x"}, "project": pid + 100});
    assert_eq!(post_json(&app, Method::POST, "/api/jobs", &body).await.status, StatusCode::NOT_FOUND);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_jobs_are_refused_or_fail_with_their_reason() {
    let app = jobs_app(|_| {});
    app.state.start_jobs();
    let missing = "0".repeat(64);
    let r = post_json(&app, Method::POST, "/api/jobs", &json!({"gif": missing, "text": {"text": "x"}})).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND, "a job on a GIF that is not there is refused at once");
    let r = post_json(&app, Method::POST, "/api/jobs", &json!({"text": {"text": "x"}})).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(r.json()["message"].as_str().unwrap().contains("gif"), "{}", r.json());
    let req = Request::post("/api/jobs").header("content-type", "application/json").body(Body::from("{")).unwrap();
    assert_eq!(send(&app, req).await.status, StatusCode::BAD_REQUEST);
    assert_eq!(get(&app, "/api/jobs/999").await.status, StatusCode::NOT_FOUND);
    assert_eq!(delete(&app, "/api/jobs/999").await.status, StatusCode::NOT_FOUND);
    assert_eq!(get(&app, "/api/jobs/x").await.status, StatusCode::BAD_REQUEST);
    // Valid JSON that the pipeline refuses: the job fails, with the pipeline's reason.
    let gif = gif_id(&app).await;
    let r = post_json(&app, Method::POST, "/api/jobs", &json!({"gif": gif, "text": {"text": "   "}})).await;
    assert_eq!(r.status, StatusCode::ACCEPTED);
    let (v, _) = wait_job(&app, r.json()["id"].as_i64().unwrap(), Duration::from_secs(60), ended).await;
    assert_eq!(v["state"], "failed", "{v}");
    assert!(v["error"].as_str().unwrap().contains("type some text"), "{v}");
    assert!(v["project"].is_null());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_is_busy_and_a_queued_job_cancelled_never_runs() {
    // No workers here: jobs stay queued.
    let app = jobs_app(|c| {
        c.job_workers = 0;
        c.max_queued_jobs = 2;
    });
    app.state.start_jobs();
    let gif = gif_id(&app).await;
    let body = json!({"gif": gif, "text": {"text": "wait"}});
    let a = post_json(&app, Method::POST, "/api/jobs", &body).await.json()["id"].as_i64().unwrap();
    assert_eq!(post_json(&app, Method::POST, "/api/jobs", &body).await.status, StatusCode::ACCEPTED);
    let full = post_json(&app, Method::POST, "/api/jobs", &body).await;
    assert_eq!(full.status, StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(full.error(), "busy");
    let r = delete(&app, &format!("/api/jobs/{a}")).await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.json()["state"], "cancelled");
    assert_eq!(r.json()["cancel"], true);
    // Cancelling again changes nothing; the queue has room again.
    assert_eq!(delete(&app, &format!("/api/jobs/{a}")).await.json()["state"], "cancelled");
    assert_eq!(post_json(&app, Method::POST, "/api/jobs", &body).await.status, StatusCode::ACCEPTED);
    // A worker that starts now never runs the cancelled job.
    let claimed = app.state.store.jobs().claim_job("test", 60_000).unwrap().unwrap();
    assert_ne!(claimed.id, a);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_job_stops_when_cancelled() {
    let app = jobs_app(|_| {});
    app.state.start_jobs();
    let gif = gif_id(&app).await;
    // A long text, densified: many control points to deform on every frame, so that it runs
    // for several heartbeats.
    let text = "The quick brown fox jumps over the lazy dog. ".repeat(8);
    let body = json!({"gif": gif, "text": {"text": text.trim()}, "settings": {"densify": 0.01}});
    let r = post_json(&app, Method::POST, "/api/jobs", &body).await;
    let id = r.json()["id"].as_i64().unwrap();
    // The pipeline's progress callback reaches the job's row: the deformation's frames.
    let (running, _) = wait_job(&app, id, Duration::from_secs(120), |v| {
        ended(v) || (v["stage"] == "deforming" && v["progress"].as_f64().is_some_and(|p| p >= 30.0))
    })
    .await;
    assert_eq!(running["state"], "running", "{running}");
    let t = Instant::now();
    let r = delete(&app, &format!("/api/jobs/{id}")).await;
    assert_eq!(r.status, StatusCode::OK);
    let (v, _) = wait_job(&app, id, Duration::from_secs(120), ended).await;
    assert_eq!(v["state"], "cancelled", "{v}");
    assert!(v["project"].is_null());
    assert!(get(&app, "/api/projects").await.json()["projects"].as_array().unwrap().is_empty());
    eprintln!("cancelled job stopped {:.1} s after the DELETE", t.elapsed().as_secs_f64());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_expired_lease_is_taken_over_and_the_late_server_saves_nothing() {
    let app = jobs_app(|_| {});
    let gif = gif_id(&app).await;
    let r = post_json(&app, Method::POST, "/api/jobs", &json!({"gif": gif, "text": {"text": "Again"}})).await;
    let id = r.json()["id"].as_i64().unwrap();
    // A server that took the job and died: its lease (0.3 s) is never renewed.
    let q = app.state.store.jobs();
    let dead = q.claim_job("dead", 300).unwrap().expect("the queued job");
    assert_eq!((dead.id, dead.attempts), (id, 1));
    assert!(q.claim_job("other", 60_000).unwrap().is_none(), "a held lease is not taken");
    app.state.start_jobs();
    let (v, _) = wait_job(&app, id, Duration::from_secs(120), ended).await;
    assert_eq!(v["state"], "done", "{v}");
    assert_eq!(v["attempts"], 2);
    assert_ne!(v["worker"], "dead");
    // The first server wakes up late: it may neither renew nor save.
    assert_eq!(q.renew_job(id, "dead", 300, 50.0, "deforming").unwrap(), None);
    let p = ProjectFields { title: "late", gif: &gif, font: "bundled:inter", json: "{}" };
    assert_eq!(q.finish_job(id, "dead", None, p, 1).unwrap(), Finished::Lost);
    assert!(!q.end_job(id, "dead", JobState::Failed, Some("late")).unwrap());
    let projects = get(&app, "/api/projects").await.json();
    assert_eq!(projects["projects"].as_array().unwrap().len(), 1, "saved once: {projects}");
    assert_eq!(get(&app, &format!("/api/jobs/{id}")).await.json()["state"], "done");
}

/// `threads` claimers on each store take every job, each once.
fn claim_all(stores: &[&Store], jobs: usize, threads: usize) {
    for i in 0..jobs {
        stores[0].jobs().enqueue_job(&json!({"n": i}).to_string(), 10_000).unwrap().unwrap();
    }
    let mut got: Vec<i64> = std::thread::scope(|s| {
        let hs: Vec<_> = stores
            .iter()
            .flat_map(|st| (0..threads).map(move |t| (st, t)))
            .map(|(st, t)| {
                s.spawn(move || {
                    let mut mine = Vec::new();
                    while let Some(c) = st.jobs().claim_job(&format!("w{t}"), 60_000).unwrap() {
                        mine.push(c.id);
                    }
                    mine
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    got.sort();
    let n = got.len();
    got.dedup();
    assert_eq!(got.len(), n, "a job was given twice");
    assert_eq!(n, jobs, "every job was taken");
}

/// An ended job keeps its row but drops its request body (as large as an upload): done,
/// failed, cancelled while queued. `len` reads a job's stored request length.
fn ended_jobs_keep_no_request_body(store: &Store, len: impl Fn(i64) -> i64) {
    let q = store.jobs();
    let body = json!({"text": "x".repeat(100_000)}).to_string();
    let failed = q.enqueue_job(&body, 10).unwrap().unwrap();
    let cancelled = q.enqueue_job(&body, 10).unwrap().unwrap();
    let done = q.enqueue_job(&body, 10).unwrap().unwrap();
    let kept = q.enqueue_job(&body, 10).unwrap().unwrap();
    assert_eq!(q.claim_job("w", 60_000).unwrap().unwrap().id, failed);
    assert!(q.end_job(failed, "w", JobState::Failed, Some("boom")).unwrap());
    q.cancel_job(cancelled).unwrap();
    assert_eq!(q.claim_job("w", 60_000).unwrap().unwrap().id, done);
    let p = ProjectFields { title: "t", gif: "g", font: "bundled:inter", json: "{}" };
    assert!(matches!(q.finish_job(done, "w", None, p, 1).unwrap(), Finished::Saved(_)));
    assert_eq!(len(failed), 0);
    assert_eq!(len(cancelled), 0);
    assert_eq!(len(done), 0);
    assert_eq!(len(kept), body.len() as i64, "a queued job keeps its request");
    assert_eq!(q.job(failed).unwrap().unwrap().error.as_deref(), Some("boom"), "the row stays");
}

/// A job that saves over an open project (the web app's saves) replaces that project's
/// fields and keeps its id; over a project deleted meanwhile it saves nothing and fails
/// with a message that says so; a server that lost the job saves over nothing.
fn a_job_saves_over_its_project(store: &Store) {
    let q = store.jobs();
    let first = ProjectFields { title: "first", gif: "g", font: "bundled:inter", json: r#"{"v":1}"# };
    let project = store.create_project(first.title, first.gif, first.font, first.json).unwrap();
    let job = q.enqueue_job("{}", 10).unwrap().unwrap();
    assert_eq!(q.job(job).unwrap().unwrap().stage, None, "a queued job has no stage yet");
    assert_eq!(q.claim_job("w", 60_000).unwrap().unwrap().id, job);
    // Running from its claim on, before its worker reports: the web app's pill shows a stage.
    let running = q.job(job).unwrap().unwrap();
    assert_eq!((running.state, running.stage.as_deref()), (JobState::Running, Some("preparing")));
    let second = ProjectFields { title: "second", gif: "g2", font: "bundled:akronim", json: r#"{"v":2}"# };
    assert_eq!(q.finish_job(job, "other", Some(project.id), second, 5).unwrap(), Finished::Lost);
    assert_eq!(store.project(project.id).unwrap().0.title, "first", "a lost job saves nothing");
    assert_eq!(q.finish_job(job, "w", Some(project.id), second, 5).unwrap(), Finished::Saved(project.id));
    let (row, json) = store.project(project.id).unwrap();
    assert_eq!((row.title.as_str(), row.gif.as_str(), json.as_str()), ("second", "g2", r#"{"v":2}"#));
    assert_eq!(row.created_at, project.created_at);
    let done = q.job(job).unwrap().unwrap();
    assert_eq!((done.state, done.project, done.stage), (JobState::Done, Some(project.id), None));
    assert_eq!(store.projects(10).unwrap().len(), 1, "saved over, not beside");
    // Over a project deleted while the job ran.
    let job = q.enqueue_job("{}", 10).unwrap().unwrap();
    assert_eq!(q.claim_job("w", 60_000).unwrap().unwrap().id, job);
    store.delete_project(project.id).unwrap();
    assert_eq!(q.finish_job(job, "w", Some(project.id), second, 6).unwrap(), Finished::Gone);
    let failed = q.job(job).unwrap().unwrap();
    assert_eq!(failed.state, JobState::Failed);
    assert!(failed.error.as_deref().unwrap_or("").contains("was deleted"), "{:?}", failed.error);
    assert!(store.projects(10).unwrap().is_empty(), "nothing saved");
}

#[test]
fn a_job_saves_over_its_project_on_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    a_job_saves_over_its_project(&Store::open(dir.path()).unwrap());
}

#[test]
fn a_job_saves_over_its_project_on_postgres() {
    let Some(s) = services("a_job_saves_over_its_project_on_postgres") else { return };
    let dir = tempfile::tempdir().unwrap();
    a_job_saves_over_its_project(&Store::open_with(dir.path(), Some(&s.database), Some(&s.storage)).unwrap());
}

#[test]
fn an_ended_job_keeps_no_request_body() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    let db = rusqlite::Connection::open(dir.path().join("wakey.sqlite3")).unwrap();
    ended_jobs_keep_no_request_body(&store, |id| {
        db.query_row("SELECT length(request) FROM jobs WHERE id = ?1", [id], |r| r.get(0)).unwrap()
    });
}

#[test]
fn claims_at_once_never_share_a_job() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    claim_all(&[&store], 40, 4);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_is_ready_on_the_default_store_and_503_when_the_store_fails() {
    let blobs = tempfile::tempdir().unwrap();
    let dir = blobs.path().join("blobs");
    let app = app_with(|c| {
        c.database = None;
        c.storage = Some(StorageUrl::File(dir.clone()));
    });
    let r = get(&app, "/api/health").await;
    assert_eq!(r.status, StatusCode::OK);
    let v = r.json();
    assert_eq!(
        (v["ok"].as_bool(), v["database"].as_str(), v["storage"].as_str()),
        (Some(true), Some("ok"), Some("ok"))
    );
    assert!(v["formats"].as_array().is_some_and(|f| !f.is_empty()), "the app's fields stay: {v}");
    // The store's folder replaced by a file: reads fail (not "not found").
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::write(&dir, b"not a folder").unwrap();
    let r = get(&app, "/api/health").await;
    assert_eq!(r.status, StatusCode::SERVICE_UNAVAILABLE);
    let v = r.json();
    assert_eq!(
        (v["ok"].as_bool(), v["database"].as_str(), v["storage"].as_str()),
        (Some(false), Some("ok"), Some("unavailable"))
    );
}

// ---- on the real services ----

#[test]
fn claims_from_two_replicas_on_postgres_never_share_a_job() {
    let Some(s) = services("claims_from_two_replicas_on_postgres_never_share_a_job") else { return };
    let dir = tempfile::tempdir().unwrap();
    let a = Store::open_with(dir.path(), Some(&s.database), Some(&s.storage)).unwrap();
    let b = Store::open_with(dir.path(), Some(&s.database), Some(&s.storage)).unwrap();
    claim_all(&[&a, &b], 60, 3);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_is_503_when_the_database_is_gone() {
    let Some(s) = services("health_is_503_when_the_database_is_gone") else { return };
    let dir = tempfile::tempdir().unwrap();
    let config = Config {
        data_dir: dir.path().into(),
        database: Some(s.database.clone()),
        storage: Some(s.storage.clone()),
        ..Default::default()
    };
    let state = AppState::new(config).unwrap_or_else(|e| panic!("{}", e.message));
    let app = App { router: wakey_server::router(state.clone()), _dir: dir, state };
    let r = get(&app, "/api/health").await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    let db = s.database.expose().rsplit('/').next().unwrap().to_string();
    admin(format!("DROP DATABASE {db} WITH (FORCE)"));
    let r = get(&app, "/api/health").await;
    assert_eq!(r.status, StatusCode::SERVICE_UNAVAILABLE);
    let v = r.json();
    assert_eq!(
        (v["ok"].as_bool(), v["database"].as_str(), v["storage"].as_str()),
        (Some(false), Some("unavailable"), Some("ok"))
    );
    assert!(!r.body.windows(8).any(|w| w == b"password"), "no detail of the database is served");
}

#[test]
fn an_ended_job_keeps_no_request_body_on_postgres() {
    let Some(s) = services("an_ended_job_keeps_no_request_body_on_postgres") else { return };
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open_with(dir.path(), Some(&s.database), Some(&s.storage)).unwrap();
    let url = s.database.expose().to_string();
    ended_jobs_keep_no_request_body(&store, |id| {
        with_postgres(url.clone(), move |c| {
            Box::pin(async move {
                let row = c.query_one("SELECT length(request)::BIGINT FROM jobs WHERE id = $1", &[&id]).await.unwrap();
                row.get::<_, i64>(0)
            })
        })
    });
}

/// Runs `sql` on the test server's admin database, from a thread of its own.
fn admin(sql: String) {
    let url = std::env::var("WAKEY_TEST_DATABASE_URL").unwrap();
    with_postgres(url, |client| Box::pin(async move { client.batch_execute(&sql).await.unwrap() }));
}

/// Runs `f` with a client of the PostgreSQL database at `url`, on a thread and a runtime of
/// its own (the tests' stores run theirs).
fn with_postgres<T: Send + 'static>(
    url: String,
    f: impl FnOnce(tokio_postgres::Client) -> std::pin::Pin<Box<dyn std::future::Future<Output = T> + Send>>
        + Send
        + 'static,
) -> T {
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        rt.block_on(async {
            let (client, conn) = tokio_postgres::connect(&url, tokio_postgres::NoTls).await.unwrap();
            tokio::spawn(conn);
            f(client).await
        })
    })
    .join()
    .unwrap()
}

// ---- two server processes, one killed ----

const CHILD_ENV: &str = "WAKEY_JOBS_TEST_CHILD";
/// The lease of the failover test's servers.
const LEASE: Duration = Duration::from_secs(2);

/// The server process of `kill9_of_a_replica_running_a_job_loses_nothing`: `wakey serve`'s
/// server (`wakey_server::serve`) on the database and store the environment names.
#[test]
#[ignore = "the server process that kill9_of_a_replica_running_a_job_loses_nothing starts"]
fn jobs_child_server() {
    let Some(spec) = std::env::var_os(CHILD_ENV) else { return };
    let spec: Value = serde_json::from_str(spec.to_str().unwrap()).unwrap();
    let config = Config {
        port: 0,
        data_dir: PathBuf::from(spec["dir"].as_str().unwrap()),
        database: Some(wakey_server::store::DatabaseUrl::parse(spec["database"].as_str().unwrap()).unwrap()),
        storage: Some(StorageUrl::parse(spec["storage"].as_str().unwrap()).unwrap()),
        workers: 1,
        job_workers: 1,
        queue: 16,
        job_lease: LEASE,
        ..Default::default()
    };
    wakey_server::serve(config).unwrap();
}

/// A replica in its own process, on its own data folder.
struct Server {
    proc: child::Server,
    addr: String,
    _dir: tempfile::TempDir,
}

impl Server {
    fn start(database: &str, storage: &str) -> Server {
        let dir = tempfile::tempdir().unwrap();
        let spec = json!({"dir": dir.path(), "database": database, "storage": storage});
        let proc = child::Server::start("jobs_child_server", (CHILD_ENV, spec.to_string().as_ref()));
        Server { addr: proc.addr.clone(), proc, _dir: dir }
    }

    /// Whether `worker` (a job's `worker` field) names this process.
    fn runs(&self, worker: &Value) -> bool {
        worker.as_str().is_some_and(|w| w.contains(&format!("-{}-", self.proc.pid())))
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill").args([sig, &self.proc.pid().to_string()]).status().unwrap().success();
        assert!(ok, "kill {sig}");
    }
}

fn job_state(addr: &str, id: i64) -> Value {
    let (status, v) = http::json(addr, "GET", &format!("/api/jobs/{id}"), &Value::Null).unwrap();
    assert_eq!(status, 200, "{v}");
    v
}

#[test]
fn kill9_of_a_replica_running_a_job_loses_nothing() {
    let Some(s) = services("kill9_of_a_replica_running_a_job_loses_nothing") else { return };
    let (database, storage) = (s.database.expose().to_string(), s.storage.to_string());
    let rounds: usize = std::env::var("WAKEY_FAILOVER_ROUNDS").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    let a0 = Server::start(&database, &storage);
    let (status, body) =
        http::request(&a0.addr, "POST", "/api/uploads?name=b.gif", &sample_gif(), "image/gif").unwrap();
    assert_eq!(status, 201, "{}", String::from_utf8_lossy(&body));
    let gif = serde_json::from_slice::<Value>(&body).unwrap()["id"].as_str().unwrap().to_string();
    let mut a = a0;
    let dbdir = tempfile::tempdir().unwrap();
    let db = Store::open_with(dbdir.path(), Some(&s.database), Some(&s.storage)).unwrap();
    let mut acked: Vec<(i64, String)> = Vec::new();
    let mut jobs: Vec<i64> = Vec::new();
    for round in 0..rounds {
        // Saves acknowledged by the server about to die.
        for i in 0..3 {
            let title = format!("r{round} sync {i}");
            let (st, v) = http::json(
                &a.addr,
                "POST",
                "/api/projects",
                &json!({"gif": gif, "title": title, "text": {"text": "Hi"}}),
            )
            .unwrap();
            assert_eq!(st, 201, "{v}");
            acked.push((v["id"].as_i64().unwrap(), title));
        }
        // Three jobs; the first (a longer text, so that it runs a while) starts on A, the only
        // server yet.
        let mut ids = Vec::new();
        for i in 0..3 {
            let text = if i == 0 { "The quick brown fox jumps over the lazy dog. ".repeat(4) } else { "Moved".into() };
            let body = json!({"gif": gif, "title": format!("r{round} job {i}"), "text": {"text": text.trim()}});
            let (st, v) = http::json(&a.addr, "POST", "/api/jobs", &body).unwrap();
            assert_eq!(st, 202, "{v}");
            ids.push(v["id"].as_i64().unwrap());
        }
        let t0 = Instant::now();
        let first = ids[0];
        while job_state(&a.addr, first)["state"] != "running" {
            assert!(t0.elapsed() < Duration::from_secs(60), "the job never started");
            std::thread::sleep(Duration::from_millis(10));
        }
        // Freeze A (it renews no lease from now on), check in the database that it holds the
        // first job unfinished, then kill it.
        a.signal("-STOP");
        let killed = Instant::now();
        let before = db.jobs().job(first).unwrap().unwrap();
        assert_eq!(before.state, JobState::Running, "{before:?}");
        assert!(a.runs(&json!(before.worker)), "{before:?}");
        a.signal("-KILL");
        a.proc.wait();
        let b = Server::start(&database, &storage);
        // B finishes every job; A's is taken over within the lease plus 5 s.
        let mut done_at = None;
        loop {
            let states: Vec<Value> = ids.iter().map(|&id| job_state(&b.addr, id)).collect();
            if done_at.is_none() && states[0]["state"] == "done" {
                done_at = Some(killed.elapsed());
            }
            if states.iter().all(ended) {
                let all = killed.elapsed();
                assert!(all <= LEASE + Duration::from_secs(5), "every job done only after {all:?}");
                eprintln!("round {round}: all three jobs done {:.2} s after A stopped", all.as_secs_f64());
                for v in &states {
                    assert_eq!(v["state"], "done", "{v}");
                    assert!(b.runs(&v["worker"]) || v["attempts"] == 1, "{v}");
                }
                assert!(states[0]["attempts"].as_i64().unwrap() >= 2, "taken over: {}", states[0]);
                assert!(b.runs(&states[0]["worker"]), "{}", states[0]);
                jobs.extend(states.iter().map(|v| v["project"].as_i64().unwrap()));
                break;
            }
            assert!(killed.elapsed() < Duration::from_secs(120), "jobs unfinished: {states:?}");
            std::thread::sleep(Duration::from_millis(50));
        }
        let took = done_at.unwrap();
        eprintln!(
            "round {round}: the killed server's job finished on the other {:.2} s after A stopped (SIGSTOP, then kill -9)",
            took.as_secs_f64()
        );
        assert!(took <= LEASE + Duration::from_secs(5), "took {took:?}");
        a = b;
    }
    // Every acknowledged save is there, as sent, and every job saved exactly once.
    for (id, title) in &acked {
        let (st, v) = http::json(&a.addr, "GET", &format!("/api/projects/{id}"), &Value::Null).unwrap();
        assert_eq!(st, 200, "acknowledged project {id} lost");
        assert_eq!(v["title"], title.as_str());
    }
    let (_, list) = http::json(&a.addr, "GET", "/api/projects?limit=500", &Value::Null).unwrap();
    let all = list["projects"].as_array().unwrap();
    assert_eq!(all.len(), acked.len() + jobs.len(), "no job saved twice: {list}");
    let mut distinct = jobs.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), jobs.len());
    for round in 0..rounds {
        for i in 0..3 {
            let t = format!("r{round} job {i}");
            assert_eq!(all.iter().filter(|p| p["title"] == t.as_str()).count(), 1, "{t} saved once");
        }
    }
}
