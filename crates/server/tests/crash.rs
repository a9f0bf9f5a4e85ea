//! Crash safety: a real server in its own process saves projects and uploads under load
//! from several client threads and is killed with SIGKILL (`kill -9`) mid-load, a few times.
//! After each restart on the same data folder, every save the server acknowledged must be
//! there with the content that was sent, the database must pass `PRAGMA integrity_check`,
//! and the server must serve normally.
//!
//! The server process is this test binary run again (`current_exe`) for the one test
//! `crash_child_server`, which serves only when the environment variable names a data folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::{json, Value};

mod common;

use common::{child, http};

const CHILD_DIR_ENV: &str = "WAKEY_CRASH_TEST_DATA_DIR";
const CLIENTS: usize = 4;
const ROUNDS: usize = 4;
/// Short texts make quick saves (few control points); the title makes each save unique.
const SHORT: [&str; 4] = ["Hi", "Yo", "ok", "Ah"];

/// The server process of `kill9_keeps_every_acknowledged_save`; does nothing on its own.
#[test]
#[ignore = "the server process that kill9_keeps_every_acknowledged_save starts and kills"]
fn crash_child_server() {
    let Some(dir) = std::env::var_os(CHILD_DIR_ENV) else { return };
    let config = wakey_server::Config {
        port: 0,
        data_dir: PathBuf::from(dir),
        workers: 2,
        // Deep enough that the test's clients never get "busy".
        queue: 64,
        ..Default::default()
    };
    wakey_server::serve(config).unwrap();
}

/// The server process of `kill9_keeps_every_acknowledged_save`, on `dir`.
fn start_server(dir: &Path) -> child::Server {
    child::Server::start("crash_child_server", (CHILD_DIR_ENV, dir.as_os_str()))
}

/// What a client sent in one save.
#[derive(Debug, Clone, PartialEq)]
struct Content {
    title: String,
    text: String,
}

/// One project as a client knows it: the last acknowledged content, and the content of a
/// save that was in flight when the server died (it may or may not have been applied).
#[derive(Debug, Clone)]
struct Expected {
    acked: Content,
    in_flight: Option<Content>,
}

/// Everything one client thread has had acknowledged, kept across rounds.
#[derive(Debug, Default)]
struct Client {
    projects: BTreeMap<i64, Expected>,
    /// Acknowledged SVG uploads: id (the SHA-256) and the bytes sent.
    uploads: BTreeMap<String, Vec<u8>>,
    acked_saves: usize,
    acked_uploads: usize,
}

fn tiny_svg(client: usize, seq: usize) -> Vec<u8> {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"40\" height=\"40\">\
         <rect x=\"{}\" y=\"{}\" width=\"20\" height=\"10\"/></svg>",
        client,
        seq % 1000
    )
    .into_bytes()
}

/// Saves as fast as it can until `stop` or the server dies: mostly project updates, some
/// creates, an SVG upload now and then. A request that gets no answer ends the round for
/// this client; any answer but a success (or "busy") fails the test.
fn client_loop(addr: &str, gif: &str, me: usize, round: usize, c: &mut Client, stop: &AtomicBool, acks: &AtomicUsize) {
    let mut seq = 0usize;
    while !stop.load(Ordering::Relaxed) {
        seq += 1;
        let content = Content { title: format!("c{me} r{round} s{seq}"), text: SHORT[seq % SHORT.len()].into() };
        let body = json!({"gif": gif, "title": content.title, "text": {"text": content.text, "size": 48}});
        let ids: Vec<i64> = c.projects.keys().copied().collect();
        let action = seq % 6;
        if action == 2 {
            let svg = tiny_svg(me, round * 10_000 + seq);
            match http::request(addr, "POST", "/api/uploads?name=s.svg", &svg, "image/svg+xml") {
                Ok((201, b)) => {
                    let v: Value = serde_json::from_slice(&b).unwrap();
                    c.uploads.insert(v["id"].as_str().unwrap().to_string(), svg);
                    c.acked_uploads += 1;
                    acks.fetch_add(1, Ordering::Relaxed);
                }
                Ok((503, _)) => {}
                Ok((st, b)) => panic!("upload answered {st}: {}", String::from_utf8_lossy(&b)),
                Err(_) => return,
            }
        } else if ids.is_empty() || action == 0 || action == 4 {
            match http::json(addr, "POST", "/api/projects", &body) {
                Ok((201, v)) => {
                    let id = v["id"].as_i64().unwrap();
                    c.projects.insert(id, Expected { acked: content, in_flight: None });
                    c.acked_saves += 1;
                    acks.fetch_add(1, Ordering::Relaxed);
                }
                Ok((503, _)) => {}
                Ok((st, v)) => panic!("create answered {st}: {v}"),
                // An unacknowledged create may exist after the restart; nothing to expect.
                Err(_) => return,
            }
        } else {
            let id = ids[seq % ids.len()];
            match http::json(addr, "PUT", &format!("/api/projects/{id}"), &body) {
                Ok((200, v)) => {
                    assert_eq!(v["id"].as_i64(), Some(id));
                    let e = c.projects.get_mut(&id).unwrap();
                    e.acked = content;
                    e.in_flight = None;
                    c.acked_saves += 1;
                    acks.fetch_add(1, Ordering::Relaxed);
                }
                Ok((503, _)) => {}
                Ok((st, v)) => panic!("update of {id} answered {st}: {v}"),
                Err(_) => {
                    c.projects.get_mut(&id).unwrap().in_flight = Some(content);
                    return;
                }
            }
        }
    }
}

fn integrity_check(dir: &Path) {
    let conn =
        rusqlite::Connection::open_with_flags(dir.join("wakey.sqlite3"), rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .expect("open the database");
    let rows: Vec<String> = conn
        .prepare("PRAGMA integrity_check")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(rows, vec!["ok".to_string()], "PRAGMA integrity_check");
}

/// Every acknowledged save is there and intact; settles in-flight saves to what was stored.
fn verify(addr: &str, dir: &Path, clients: &mut [Client], gif_frames: u64) {
    integrity_check(dir);
    let (st, list) = http::json(addr, "GET", "/api/projects?limit=500", &Value::Null).unwrap();
    assert_eq!(st, 200);
    let listed: Vec<i64> = list["projects"].as_array().unwrap().iter().map(|p| p["id"].as_i64().unwrap()).collect();
    for c in clients.iter_mut() {
        for (id, e) in c.projects.iter_mut() {
            assert!(listed.contains(id), "project {id} is listed");
            let (st, v) = http::json(addr, "GET", &format!("/api/projects/{id}"), &Value::Null).unwrap();
            assert_eq!(st, 200, "acknowledged project {id} is there: {v}");
            let got = Content {
                title: v["title"].as_str().unwrap().to_string(),
                text: v["project"]["text"]["text"].as_str().unwrap().to_string(),
            };
            assert!(
                got == e.acked || e.in_flight.as_ref() == Some(&got),
                "project {id}: stored {got:?}, acknowledged {:?} (in flight {:?})",
                e.acked,
                e.in_flight
            );
            // Intact: the whole project reads back, with every frame.
            let project = wakey::Project::from_json(&v["project"].to_string()).expect("the stored project reads back");
            assert_eq!(project.animation.frames.len() as u64, gif_frames, "project {id} has every frame");
            e.acked = got;
            e.in_flight = None;
        }
        for (id, bytes) in &c.uploads {
            let (st, got) = http::request(addr, "GET", &format!("/api/uploads/{id}"), b"", "text/plain").unwrap();
            assert_eq!(st, 200, "acknowledged upload {id} is there");
            assert_eq!(&got, bytes, "upload {id} is intact");
        }
    }
    // No half-written upload under a final name, and no leftovers.
    for e in std::fs::read_dir(dir.join("files")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        // Temporary files a killed write left behind are removed at start-up.
        assert!(wakey_server::store::is_hash(&name), "unexpected file {name}");
        let bytes = std::fs::read(dir.join("files").join(&name)).unwrap();
        assert_eq!(wakey_server::store::sha256_hex(&bytes), name, "file {name} holds the bytes of its name");
    }
}

#[test]
fn kill9_keeps_every_acknowledged_save() {
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let gif_bytes = common::sample_gif();
    let mut server = start_server(dir.path());
    let (st, up) = http::request(&server.addr, "POST", "/api/uploads?name=blob.gif", &gif_bytes, "image/gif").unwrap();
    assert_eq!(st, 201, "{}", String::from_utf8_lossy(&up));
    let up: Value = serde_json::from_slice(&up).unwrap();
    let gif = up["id"].as_str().unwrap().to_string();
    let gif_frames = up["frames"].as_u64().unwrap();
    let mut clients: Vec<Client> = (0..CLIENTS).map(|_| Client::default()).collect();

    for round in 0..ROUNDS {
        // Track the GIF once (it is cached) so that the load is saves, not one long tracking job.
        let (st, p) =
            http::json(&server.addr, "POST", "/api/preview", &json!({"gif": gif, "text": {"text": "warm"}})).unwrap();
        assert_eq!(st, 200, "{p}");
        let warm = started.elapsed().as_secs_f64();
        let stop = Arc::new(AtomicBool::new(false));
        let acks = Arc::new(AtomicUsize::new(0));
        let before: usize = clients.iter().map(|c| c.acked_saves).sum();
        let handles: Vec<_> = std::mem::take(&mut clients)
            .into_iter()
            .enumerate()
            .map(|(me, mut c)| {
                let (addr, gif, stop, acks) = (server.addr.clone(), gif.clone(), stop.clone(), acks.clone());
                std::thread::spawn(move || {
                    client_loop(&addr, &gif, me, round, &mut c, &stop, &acks);
                    c
                })
            })
            .collect();
        // Kill at a different point of the load each round, with saves in flight.
        let target = 12 + 8 * round;
        let t = Instant::now();
        while acks.load(Ordering::Relaxed) < target && t.elapsed() < Duration::from_secs(4) {
            std::thread::sleep(Duration::from_millis(5));
        }
        server.kill9();
        stop.store(true, Ordering::Relaxed);
        clients = handles.into_iter().map(|h| h.join().expect("a client thread failed")).collect();
        let acked: usize = clients.iter().map(|c| c.acked_saves).sum::<usize>() - before;
        let n = acks.load(Ordering::Relaxed);
        assert!(n >= 3 && acked > 0, "round {round}: only {n} saves were acknowledged before the kill");
        eprintln!(
            "round {round}: warm at {warm:.1} s, killed after {n} acknowledged saves and uploads at {:.1} s",
            started.elapsed().as_secs_f64()
        );

        server = start_server(dir.path());
        verify(&server.addr, dir.path(), &mut clients, gif_frames);
        // The GIF uploaded before any kill is still there, byte for byte.
        let (st, got) = http::request(&server.addr, "GET", &format!("/api/uploads/{gif}"), b"", "text/plain").unwrap();
        assert_eq!((st, got == gif_bytes), (200, true));
    }

    // And it serves normally: health, a preview, a new save that reads back, an export.
    let a = server.addr.clone();
    let (st, h) = http::json(&a, "GET", "/api/health", &Value::Null).unwrap();
    assert_eq!((st, h["ok"].as_bool()), (200, Some(true)));
    let (st, p) = http::json(&a, "POST", "/api/preview", &json!({"gif": gif, "text": {"text": "after"}})).unwrap();
    assert_eq!(st, 200, "{p}");
    assert_eq!(p["frames"].as_array().unwrap().len() as u64, gif_frames);
    let (st, v) =
        http::json(&a, "POST", "/api/projects", &json!({"gif": gif, "title": "last", "text": {"text": "last"}}))
            .unwrap();
    assert_eq!(st, 201, "{v}");
    let id = v["id"].as_i64().unwrap();
    let (st, v) = http::json(&a, "GET", &format!("/api/projects/{id}"), &Value::Null).unwrap();
    assert_eq!((st, v["title"].as_str()), (200, Some("last")));
    let (st, g) =
        http::request(&a, "GET", &format!("/api/projects/{id}/export?format=gif"), b"", "text/plain").unwrap();
    assert!(st == 200 && g.starts_with(b"GIF89a"), "export answered {st}");
    server.kill9();

    let saves: usize = clients.iter().map(|c| c.acked_saves).sum();
    let uploads: usize = clients.iter().map(|c| c.acked_uploads).sum();
    let projects: usize = clients.iter().map(|c| c.projects.len()).sum();
    eprintln!(
        "crash test: {ROUNDS} kills, {saves} acknowledged saves over {projects} projects, {uploads} uploads, all intact, {:.1} s",
        started.elapsed().as_secs_f64()
    );
}
