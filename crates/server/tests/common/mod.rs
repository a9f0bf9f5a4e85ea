//! Helpers shared by the API tests: a router on a temporary data folder, requests
//! through `oneshot`, and the bundled sample GIF.
#![allow(dead_code, reason = "each test file uses its own subset")]

use std::sync::Arc;

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use axum::Router;
use http_body_util::BodyExt;
use serde_json::Value;
use tower::ServiceExt;
use wakey_server::{AppState, Config};

pub fn sample_gif() -> Vec<u8> {
    wakey::sample::gif().unwrap()
}

pub struct App {
    pub router: Router,
    pub _dir: tempfile::TempDir,
    pub state: Arc<AppState>,
}

pub fn app_with(f: impl FnOnce(&mut Config)) -> App {
    let dir = tempfile::tempdir().unwrap();
    let mut config = Config { data_dir: dir.path().to_path_buf(), workers: 1, queue: 4, ..Default::default() };
    // WAKEY_TEST_SHARED=1 (scripts/test.sh's second run of tests/api.rs): the same tests on
    // PostgreSQL and S3, a fresh database and key prefix per app.
    if std::env::var_os("WAKEY_TEST_SHARED").is_some_and(|v| v == "1") {
        let s = shared::services("WAKEY_TEST_SHARED").expect("WAKEY_TEST_SHARED=1 needs the services");
        config.database = Some(s.database);
        config.storage = Some(s.storage);
    }
    f(&mut config);
    let state = AppState::new(config).unwrap();
    App { router: wakey_server::router(state.clone()), _dir: dir, state }
}

pub fn app() -> App {
    app_with(|_| {})
}

pub struct Resp {
    pub status: StatusCode,
    pub headers: axum::http::HeaderMap,
    pub body: Vec<u8>,
}

impl Resp {
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.body)))
    }
    /// The error code of a JSON error, checking the error shape.
    pub fn error(&self) -> String {
        let v = self.json();
        assert!(v["message"].as_str().is_some_and(|m| !m.is_empty()), "an error has a message: {v}");
        v["error"].as_str().expect("an error code").to_string()
    }
}

pub async fn send(app: &App, req: Request<Body>) -> Resp {
    let res = app.router.clone().oneshot(req).await.unwrap();
    let status = res.status();
    let headers = res.headers().clone();
    let body = res.into_body().collect().await.unwrap().to_bytes().to_vec();
    Resp { status, headers, body }
}

pub async fn get(app: &App, uri: &str) -> Resp {
    send(app, Request::get(uri).body(Body::empty()).unwrap()).await
}

pub async fn post_json(app: &App, method: Method, uri: &str, body: &Value) -> Resp {
    let req = Request::builder()
        .method(method)
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    send(app, req).await
}

pub async fn upload(app: &App, name: &str, bytes: Vec<u8>) -> Resp {
    let uri = format!("/api/uploads?name={name}");
    send(app, Request::post(uri).body(Body::from(bytes)).unwrap()).await
}

pub async fn gif_id(app: &App) -> String {
    let r = upload(app, "blob.gif", sample_gif()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    r.json()["id"].as_str().unwrap().to_string()
}

/// The services of the scale-out tests (scripts/services.sh): a database of its own per
/// call on the PostgreSQL server `WAKEY_TEST_DATABASE_URL` names, and a key prefix of its own
/// in the bucket of `WAKEY_TEST_STORAGE_URL`.
pub mod shared {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};

    use wakey_server::store::{DatabaseUrl, StorageUrl};

    pub struct Services {
        pub database: DatabaseUrl,
        pub storage: StorageUrl,
    }

    pub fn unique(tag: &str) -> String {
        static N: AtomicU64 = AtomicU64::new(0);
        let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_micros();
        format!("{tag}_{}_{t}_{}", std::process::id(), N.fetch_add(1, Ordering::Relaxed))
    }

    /// Fresh services, or `None` after saying loudly that `test` is skipped.
    pub fn services(test: &str) -> Option<Services> {
        if cfg!(not(feature = "scale")) {
            let _ = writeln!(std::io::stderr(), "\n*** SKIPPED {test}: wakey-server is built without `scale`.\n");
            return None;
        }
        let (Ok(db), Ok(st)) = (std::env::var("WAKEY_TEST_DATABASE_URL"), std::env::var("WAKEY_TEST_STORAGE_URL"))
        else {
            // scripts/test.sh sets WAKEY_TEST_SHARED=1 with the services: missing, they are a failure.
            if std::env::var_os("WAKEY_TEST_SHARED").is_some_and(|v| v == "1") {
                panic!(
                    "{test}: WAKEY_TEST_SHARED=1, but WAKEY_TEST_DATABASE_URL and WAKEY_TEST_STORAGE_URL are not set: \
                     run `eval \"$(scripts/services.sh start)\"` first"
                );
            }
            // Straight to stderr, past the test harness's capture, so that it shows in every run.
            let _ = writeln!(
                std::io::stderr(),
                "\n*** SKIPPED {test}: WAKEY_TEST_DATABASE_URL and WAKEY_TEST_STORAGE_URL are not set.\n\
                 *** Run `eval \"$(scripts/services.sh start)\"` first (scripts/test.sh does).\n"
            );
            return None;
        };
        let name = unique("wakey_t");
        let (admin, created) = (db.clone(), name.clone());
        // CREATE DATABASE from a thread of its own: callers may be inside a runtime already.
        std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
            rt.block_on(async {
                let (client, conn) =
                    tokio_postgres::connect(&admin, tokio_postgres::NoTls).await.expect("the test database");
                tokio::spawn(conn);
                client.batch_execute(&format!("CREATE DATABASE {created}")).await.unwrap();
            });
        })
        .join()
        .unwrap();
        let base = db.rsplit_once('/').expect("a database URL ends in /DATABASE").0;
        let database = DatabaseUrl::parse(&format!("{base}/{name}")).unwrap();
        let StorageUrl::S3 { bucket, prefix } = StorageUrl::parse(&st).unwrap() else {
            panic!("WAKEY_TEST_STORAGE_URL is an s3:// URL")
        };
        let prefix = if prefix.is_empty() { unique("t") } else { format!("{prefix}/{}", unique("t")) };
        Some(Services { database, storage: StorageUrl::S3 { bucket, prefix } })
    }
}

/// A minimal HTTP/1.1 client over `TcpStream` (one request per connection), for tests that
/// talk to a server in another process.
pub mod http {
    use std::io::{Read, Write};
    use std::net::TcpStream;
    use std::time::Duration;

    use serde_json::Value;

    pub fn request(
        addr: &str,
        method: &str,
        path: &str,
        body: &[u8],
        content_type: &str,
    ) -> std::io::Result<(u16, Vec<u8>)> {
        let mut s = TcpStream::connect(addr)?;
        s.set_read_timeout(Some(Duration::from_secs(60)))?;
        write!(
            s,
            "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\r\n",
            body.len()
        )?;
        s.write_all(body)?;
        let mut raw = Vec::new();
        s.read_to_end(&mut raw)?;
        let bad = |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, m.to_string());
        let split = raw.windows(4).position(|w| w == b"\r\n\r\n").ok_or_else(|| bad("no end of headers"))?;
        let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
        let status: u16 =
            head.split_whitespace().nth(1).and_then(|c| c.parse().ok()).ok_or_else(|| bad("no status"))?;
        let mut payload = raw[split + 4..].to_vec();
        if let Some(len) = head.lines().find_map(|l| l.strip_prefix("content-length:")) {
            let len: usize = len.trim().parse().map_err(|_| bad("bad content-length"))?;
            if payload.len() < len {
                return Err(bad("truncated body"));
            }
            payload.truncate(len);
        } else if head.contains("transfer-encoding: chunked") {
            payload = dechunk(&payload).ok_or_else(|| bad("bad chunked body"))?;
        }
        Ok((status, payload))
    }

    fn dechunk(mut b: &[u8]) -> Option<Vec<u8>> {
        let mut out = Vec::new();
        loop {
            let eol = b.windows(2).position(|w| w == b"\r\n")?;
            let size =
                usize::from_str_radix(std::str::from_utf8(&b[..eol]).ok()?.split(';').next()?.trim(), 16).ok()?;
            b = &b[eol + 2..];
            if size == 0 {
                return Some(out);
            }
            out.extend_from_slice(b.get(..size)?);
            b = b.get(size + 2..)?;
        }
    }

    /// A JSON request (no body when `body` is null); the status and the JSON answer (null
    /// when it is not JSON).
    pub fn json(addr: &str, method: &str, path: &str, body: &Value) -> std::io::Result<(u16, Value)> {
        let body = if body.is_null() { Vec::new() } else { body.to_string().into_bytes() };
        let (status, bytes) = request(addr, method, path, &body, "application/json")?;
        Ok((status, serde_json::from_slice(&bytes).unwrap_or(Value::Null)))
    }
}

/// A server in another process, for the tests that kill one with SIGKILL: this test binary run
/// again with only `test` (an `#[ignore]`d test that calls `wakey_server::serve` on what the
/// environment names). Killed with SIGKILL when dropped, so a failing test leaves no server.
pub mod child {
    use std::io::{BufRead, BufReader};
    use std::process::{Child, Command, Stdio};

    pub struct Server {
        child: Child,
        /// `host:port`, as the server printed it.
        pub addr: String,
    }

    impl Server {
        /// Starts `test` with `env` set and waits until the server prints its URL.
        pub fn start(test: &str, env: (&str, &std::ffi::OsStr)) -> Server {
            let mut child = Command::new(std::env::current_exe().unwrap())
                .args(["--exact", test, "--ignored", "--nocapture", "--test-threads=1"])
                .env(env.0, env.1)
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::inherit())
                .spawn()
                .expect("start the server process");
            // `serve` prints its URL as soon as it listens (after the test harness's own
            // words, possibly on the same line).
            let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
            let addr = loop {
                match lines.next() {
                    Some(Ok(line)) => {
                        if let Some(i) = line.find("http://") {
                            break line[i + 7..].trim_end_matches('/').trim().to_string();
                        }
                    }
                    _ => {
                        let _ = child.kill();
                        panic!("the server process ended before printing its address");
                    }
                }
            };
            // Keep draining its stdout so that it never blocks on a full pipe.
            std::thread::spawn(move || for _ in lines {});
            Server { child, addr }
        }

        pub fn pid(&self) -> u32 {
            self.child.id()
        }

        /// Waits for the process to end (after a signal the test sent it).
        pub fn wait(&mut self) {
            let _ = self.child.wait();
        }

        /// `kill -9`: no destructor, no flush, no graceful shutdown.
        pub fn kill9(mut self) {
            self.child.kill().expect("SIGKILL the server");
            self.child.wait().unwrap();
        }
    }

    impl Drop for Server {
        fn drop(&mut self) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
