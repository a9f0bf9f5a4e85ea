//! The server on PostgreSQL and an S3 store (docs/scale.md), against real services:
//! `scripts/services.sh start` runs a throw-away PostgreSQL cluster and an S3-compatible
//! server on loopback, and prints `WAKEY_TEST_DATABASE_URL` and `WAKEY_TEST_STORAGE_URL`
//! (scripts/test.sh sets them, so CI never skips). Without them the service tests print
//! SKIPPED and pass; the rest (URLs, redaction, the SQLite schema, `file://`) always run.
//!
//! Each test gets a database of its own (`CREATE DATABASE`) and a key prefix of its own,
//! so tests run in parallel and again on the same services.

mod common;

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use common::shared::{services, Services};
use common::*;
use serde_json::json;
use wakey_server::store::{DatabaseUrl, StorageUrl, Store};
use wakey_server::{AppState, Config};

/// The schema version PostgreSQL databases are migrated to.
const PG_VERSION: i64 = wakey_server::store::POSTGRES_MIGRATIONS.len() as i64;

/// A server (an `AppState` and its router) on the given services.
fn replica(s: &Services) -> App {
    let dir = tempfile::tempdir().unwrap();
    let config = Config {
        data_dir: dir.path().to_path_buf(),
        database: Some(s.database.clone()),
        storage: Some(s.storage.clone()),
        workers: 1,
        queue: 4,
        ..Default::default()
    };
    let state = AppState::new(config).unwrap_or_else(|e| panic!("{}", e.message));
    App { router: wakey_server::router(state.clone()), _dir: dir, state }
}

async fn delete(app: &App, uri: &str) -> Resp {
    send(app, Request::delete(uri).body(Body::empty()).unwrap()).await
}

#[tokio::test]
async fn uploads_and_projects_on_postgres_and_s3() {
    let Some(s) = services("uploads_and_projects_on_postgres_and_s3") else { return };
    let app = replica(&s);
    assert_eq!(app.state.store.schema_version().unwrap(), PG_VERSION);
    assert!(!app.state.store.describe().contains(&std::env::var("WAKEY_TEST_DATABASE_URL").unwrap()));

    let bytes = sample_gif();
    let r = upload(&app, "..%2Fdog.gif", bytes.clone()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let id = r.json()["id"].as_str().unwrap().to_string();
    assert_eq!(id, wakey_server::store::sha256_hex(&bytes), "content-addressed");
    assert_eq!(r.json()["name"], "dog.gif");
    // Nothing in the data folder: the bytes are in S3, the row in PostgreSQL.
    assert!(!app.state.config.data_dir.join("files").exists());
    assert!(!app.state.config.data_dir.join("wakey.sqlite3").exists());
    let again = upload(&app, "again.gif", bytes.clone()).await;
    assert_eq!(again.status, StatusCode::CREATED);
    let list = get(&app, "/api/uploads?kind=gif").await.json();
    assert_eq!(list["uploads"].as_array().unwrap().len(), 1, "{list}");
    assert_eq!(list["uploads"][0]["name"], "again.gif");
    let file = get(&app, &format!("/api/uploads/{id}")).await;
    assert_eq!(file.status, StatusCode::OK);
    assert_eq!(file.body, bytes);
    let frame = get(&app, &format!("/api/uploads/{id}/frames/0")).await;
    assert_eq!(&frame.body[1..4], b"PNG");
    assert_eq!(get(&app, &format!("/api/uploads/{}", "0".repeat(64))).await.error(), "not_found");

    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": id, "text": {"text": "Hi"}})).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&r.body));
    let pid = r.json()["id"].as_i64().unwrap();
    let got = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!(got["project"]["text"]["text"], "Hi");
    let upd =
        post_json(&app, Method::PUT, &format!("/api/projects/{pid}"), &json!({"gif": id, "text": {"text": "Yo"}}))
            .await;
    assert_eq!(upd.status, StatusCode::OK, "{}", String::from_utf8_lossy(&upd.body));
    let got = get(&app, &format!("/api/projects/{pid}")).await.json();
    assert_eq!(got["title"], "Yo");
    assert!(got["updated_at"].as_i64() >= got["created_at"].as_i64());
    let gif = get(&app, &format!("/api/projects/{pid}/export?format=gif")).await;
    assert_eq!(gif.status, StatusCode::OK);
    assert!(wakey::motion::decode_gif(&gif.body, &Default::default()).is_ok());
    let list = get(&app, "/api/projects").await.json();
    assert_eq!(list["projects"][0]["id"], pid);
    // Rename and copy keep the stored animation as it is.
    let r = post_json(&app, Method::PATCH, &format!("/api/projects/{pid}"), &json!({"title": "Renamed"})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", String::from_utf8_lossy(&r.body));
    assert_eq!(r.json()["title"], "Renamed");
    assert_eq!(r.json()["project"], got["project"]);
    let c = post_json(&app, Method::POST, &format!("/api/projects/{pid}/copy"), &json!({})).await;
    assert_eq!(c.status, StatusCode::CREATED, "{}", String::from_utf8_lossy(&c.body));
    assert_eq!(c.json()["title"], "Renamed (copy)");
    assert_eq!(c.json()["project"], got["project"]);
    assert_eq!(delete(&app, &format!("/api/projects/{}", c.json()["id"])).await.status, StatusCode::NO_CONTENT);
    let r = post_json(&app, Method::PATCH, "/api/projects/999999", &json!({"title": "x"})).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
    let upd = post_json(&app, Method::PUT, "/api/projects/999999", &json!({"gif": id, "text": {"text": "x"}})).await;
    assert_eq!(upd.status, StatusCode::NOT_FOUND);
    assert_eq!(delete(&app, &format!("/api/projects/{pid}")).await.status, StatusCode::NO_CONTENT);
    assert_eq!(get(&app, &format!("/api/projects/{pid}")).await.status, StatusCode::NOT_FOUND);
    assert_eq!(delete(&app, &format!("/api/projects/{pid}")).await.status, StatusCode::NOT_FOUND);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_servers_on_one_database_and_store_see_each_others_saves() {
    let Some(s) = services("two_servers_on_one_database_and_store_see_each_others_saves") else { return };
    let (a, b) = (replica(&s), replica(&s));
    // An upload through A is listed and served by B (its bytes from the shared store).
    let bytes = sample_gif();
    let id = gif_id(&a).await;
    let listed = get(&b, "/api/uploads").await.json();
    assert_eq!(listed["uploads"][0]["id"], id.as_str(), "{listed}");
    assert_eq!(get(&b, &format!("/api/uploads/{id}")).await.body, bytes);
    // A project saved by A (acknowledged: 201) is read by B, edited by B, read back by A.
    let r = post_json(&a, Method::POST, "/api/projects", &json!({"gif": id, "text": {"text": "from A"}})).await;
    assert_eq!(r.status, StatusCode::CREATED);
    let pid = r.json()["id"].as_i64().unwrap();
    let on_b = get(&b, &format!("/api/projects/{pid}")).await;
    assert_eq!(on_b.status, StatusCode::OK);
    assert_eq!(on_b.json()["project"]["text"]["text"], "from A");
    let r =
        post_json(&b, Method::PUT, &format!("/api/projects/{pid}"), &json!({"gif": id, "text": {"text": "from B"}}))
            .await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(get(&a, &format!("/api/projects/{pid}")).await.json()["project"]["text"]["text"], "from B");
    // Saves from both at once: every acknowledged one is there, with ids of its own.
    let mut tasks = Vec::new();
    for (i, app) in [&a, &b].into_iter().cycle().take(10).enumerate() {
        let (router, id) = (app.router.clone(), id.clone());
        tasks.push(tokio::spawn(async move {
            let body = json!({"gif": id, "text": {"text": format!("n{i}")}});
            let req = Request::post("/api/projects")
                .header("content-type", "application/json")
                .body(Body::from(body.to_string()))
                .unwrap();
            let res = tower::ServiceExt::oneshot(router, req).await.unwrap();
            assert_eq!(res.status(), StatusCode::CREATED);
            let body = http_body_util::BodyExt::collect(res.into_body()).await.unwrap().to_bytes();
            serde_json::from_slice::<serde_json::Value>(&body).unwrap()["id"].as_i64().unwrap()
        }));
    }
    let mut ids = Vec::new();
    for t in tasks {
        ids.push(t.await.unwrap());
    }
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 10, "distinct ids");
    for pid in &ids {
        assert_eq!(get(&a, &format!("/api/projects/{pid}")).await.status, StatusCode::OK);
        assert_eq!(get(&b, &format!("/api/projects/{pid}")).await.status, StatusCode::OK);
    }
    assert_eq!(get(&b, "/api/projects").await.json()["projects"].as_array().unwrap().len(), 11);
    // A delete on A is seen by B.
    assert_eq!(delete(&a, &format!("/api/projects/{pid}")).await.status, StatusCode::NO_CONTENT);
    assert_eq!(get(&b, &format!("/api/projects/{pid}")).await.status, StatusCode::NOT_FOUND);
}

/// Runs `sql` on the test server's admin database, from a thread of its own.
fn admin_sql(sql: String) {
    let admin = std::env::var("WAKEY_TEST_DATABASE_URL").unwrap();
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        rt.block_on(async {
            let (client, conn) = tokio_postgres::connect(&admin, tokio_postgres::NoTls).await.unwrap();
            tokio::spawn(conn);
            client.batch_execute(&sql).await.unwrap();
        });
    })
    .join()
    .unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lost_database_connection_is_made_again() {
    let Some(s) = services("a_lost_database_connection_is_made_again") else { return };
    let app = replica(&s);
    let id = gif_id(&app).await;
    let r = post_json(&app, Method::POST, "/api/projects", &json!({"gif": id, "text": {"text": "kept"}})).await;
    let pid = r.json()["id"].as_i64().unwrap();
    // What a database restart or a failover does to the server's connection.
    let db = s.database.expose().rsplit('/').next().unwrap().to_string();
    admin_sql(format!(
        "SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = '{db}' AND pid <> pg_backend_pid()"
    ));
    // The connection task sees the end at once (here the first request already succeeds);
    // under load, give it a moment. Without a new connection every request would fail.
    let mut got = get(&app, &format!("/api/projects/{pid}")).await;
    for _ in 0..20 {
        if got.status == StatusCode::OK {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        got = get(&app, &format!("/api/projects/{pid}")).await;
    }
    assert_eq!(got.status, StatusCode::OK, "{}", String::from_utf8_lossy(&got.body));
    assert_eq!(got.json()["project"]["text"]["text"], "kept");
}

#[test]
fn servers_starting_together_migrate_once() {
    let Some(s) = services("servers_starting_together_migrate_once") else { return };
    let s = Arc::new(s);
    let dir = tempfile::tempdir().unwrap();
    let opened: Vec<Store> = std::thread::scope(|scope| {
        let hs: Vec<_> =
            (0..4).map(|_| scope.spawn(|| Store::open_with(dir.path(), Some(&s.database), Some(&s.storage)))).collect();
        hs.into_iter().map(|h| h.join().unwrap().unwrap_or_else(|e| panic!("{}", e.message))).collect()
    });
    for st in &opened {
        assert_eq!(st.schema_version().unwrap(), PG_VERSION);
    }
    drop(opened);
    // And once more, later: nothing to apply.
    let st = Store::open_with(dir.path(), Some(&s.database), Some(&s.storage)).unwrap();
    assert_eq!(st.schema_version().unwrap(), PG_VERSION);
    assert!(st.projects(10).unwrap().is_empty());
}

#[test]
fn a_wrong_password_is_a_clear_error_that_never_shows_it() {
    let Some(s) = services("a_wrong_password_is_a_clear_error_that_never_shows_it") else { return };
    let url = s.database.expose().to_string();
    let (head, host) = url.rsplit_once('@').unwrap();
    let user = head.split_once("://").unwrap().1.split(':').next().unwrap();
    let wrong = DatabaseUrl::parse(&format!("postgres://{user}:NotThePassword42@{host}")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let e = Store::open_with(dir.path(), Some(&wrong), None).err().expect("refused");
    assert!(e.message.contains("password authentication failed"), "{}", e.message);
    assert!(!e.message.contains("NotThePassword42"), "{}", e.message);
    assert!(e.message.contains(":***@"), "names the database it tried: {}", e.message);
}

#[test]
fn a_missing_bucket_fails_at_start_up() {
    let Some(s) = services("a_missing_bucket_fails_at_start_up") else { return };
    let dir = tempfile::tempdir().unwrap();
    let none = StorageUrl::parse("s3://wakey-no-such-bucket/x").unwrap();
    let e = Store::open_with(dir.path(), Some(&s.database), Some(&none)).err().expect("refused");
    assert!(e.message.contains("s3://wakey-no-such-bucket/x"), "{}", e.message);
}

// --- No services needed -------------------------------------------------------------

#[test]
fn an_unreachable_database_is_a_clear_error_without_the_password() {
    let dir = tempfile::tempdir().unwrap();
    // Port 1 on loopback: nothing listens, the connection is refused at once.
    let url = DatabaseUrl::parse("postgres://wakey:hunter2@127.0.0.1:1/wakey").unwrap();
    let config = Config { data_dir: dir.path().into(), database: Some(url), ..Default::default() };
    assert!(!format!("{config:?}").contains("hunter2"), "Config's Debug hides the password");
    let e = AppState::new(config).err().expect("refused");
    assert!(e.message.contains("postgres://wakey:***@127.0.0.1:1/wakey"), "{}", e.message);
    assert!(!e.message.contains("hunter2"), "{}", e.message);
}

#[tokio::test]
async fn the_default_store_is_sqlite_and_files_in_the_data_folder_with_a_schema_version() {
    let app = app();
    assert_eq!(app.state.store.schema_version().unwrap(), wakey_server::store::SQLITE_MIGRATIONS.len() as i64);
    let id = gif_id(&app).await;
    assert!(app.state.config.data_dir.join("files").join(&id).is_file());
    assert!(app.state.config.data_dir.join("wakey.sqlite3").is_file());
}

#[tokio::test]
async fn file_storage_puts_uploads_in_the_folder_it_names() {
    let files = tempfile::tempdir().unwrap();
    let url = StorageUrl::parse(&format!("file://{}", files.path().display())).unwrap();
    let app = app_with(|c| c.storage = Some(url.clone()));
    let id = gif_id(&app).await;
    assert!(files.path().join(&id).is_file());
    assert!(!app.state.config.data_dir.join("files").join(&id).exists());
    assert_eq!(get(&app, &format!("/api/uploads/{id}")).await.body, sample_gif());
    // A second server on the same folder and another SQLite file sees the bytes, not the row.
    let other = app_with(|c| c.storage = Some(url));
    assert_eq!(get(&other, &format!("/api/uploads/{id}")).await.status, StatusCode::NOT_FOUND);
}
