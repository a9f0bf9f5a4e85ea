//! Metadata in PostgreSQL (`--database postgres://…`): the same tables as SQLite, so any
//! number of servers can share them. Every write is one statement (atomic on its own), so
//! one connection serves all callers at once (tokio-postgres pipelines their queries), and
//! a lost connection is made again on the next call.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio_postgres::{Client, NoTls, Row};

use super::runtime::Rt;
use super::{
    too_new, Claimed, DatabaseUrl, Finished, JobRow, JobState, Kind, Metadata, ProjectFields, ProjectRow, Upload,
    POSTGRES_MIGRATIONS,
};
use crate::error::{ApiError, ApiResult};

/// The advisory lock that serialises migrations between servers starting at once.
const MIGRATION_LOCK: i64 = 0x77616b6579; // "wakey"

const UPLOAD_COLUMNS: &str = "id, kind, name, bytes, width, height, frames, family, created_at";
const PROJECT_COLUMNS: &str = "id, title, gif, font, created_at, updated_at";
const JOB_COLUMNS: &str =
    "id, state, progress, stage, attempts, cancel, project_id, error, created_at, updated_at, owner";

/// The database's clock, in ms since the Unix epoch: leases are compared on one clock,
/// whatever the servers' clocks say.
const NOW: &str = "(EXTRACT(EPOCH FROM clock_timestamp()) * 1000)::BIGINT";

fn row_to_job(r: &Row) -> JobRow {
    let state: String = r.get(1);
    JobRow {
        id: r.get(0),
        state: JobState::parse(&state).unwrap_or(JobState::Failed),
        progress: r.get(2),
        stage: r.get(3),
        attempts: r.get(4),
        cancel: r.get(5),
        project: r.get(6),
        error: r.get(7),
        created_at: r.get(8),
        updated_at: r.get(9),
        worker: r.get(10),
    }
}

/// Metadata in a PostgreSQL database.
pub struct PgMeta {
    rt: Arc<Rt>,
    config: tokio_postgres::Config,
    /// Shown in errors, without the password.
    shown: String,
    client: Mutex<Option<Arc<Client>>>,
}

/// The database's error, with its detail (PostgreSQL's message) but never the URL.
fn pg_err(shown: &str, e: tokio_postgres::Error) -> ApiError {
    let detail = match e.as_db_error() {
        Some(d) => d.message().to_string(),
        // "error connecting to server" alone does not say why: add the causes.
        None => {
            let mut s = e.to_string();
            let mut cause = std::error::Error::source(&e);
            while let Some(c) = cause {
                s = format!("{s}: {c}");
                cause = c.source();
            }
            s
        }
    };
    ApiError::internal(format!("database {shown}: {detail}"))
}

async fn connect(config: tokio_postgres::Config) -> Result<Client, tokio_postgres::Error> {
    let (client, connection) = config.connect(NoTls).await?;
    tokio::spawn(async move {
        // Ends when the client is dropped or the server goes; the next call reconnects.
        let _ = connection.await;
    });
    Ok(client)
}

enum MigrateError {
    Pg(tokio_postgres::Error),
    TooNew(i64, i64),
}

impl From<tokio_postgres::Error> for MigrateError {
    fn from(e: tokio_postgres::Error) -> Self {
        MigrateError::Pg(e)
    }
}

/// Applies the migrations newer than `schema_version` in one transaction, under an
/// advisory lock so that servers starting together apply each one once.
async fn migrate(client: &mut Client) -> Result<i64, MigrateError> {
    let tx = client.transaction().await?;
    tx.execute("SELECT pg_advisory_xact_lock($1)", &[&MIGRATION_LOCK]).await?;
    tx.batch_execute(
        "CREATE TABLE IF NOT EXISTS schema_version (version BIGINT PRIMARY KEY, applied_at BIGINT NOT NULL)",
    )
    .await?;
    let current: i64 = tx.query_one("SELECT COALESCE(MAX(version), 0)::BIGINT FROM schema_version", &[]).await?.get(0);
    let known = POSTGRES_MIGRATIONS.last().map_or(0, |m| m.version);
    if current > known {
        return Err(MigrateError::TooNew(current, known));
    }
    for m in POSTGRES_MIGRATIONS.iter().filter(|m| m.version > current) {
        tx.batch_execute(m.sql).await?;
        tx.execute("INSERT INTO schema_version (version, applied_at) VALUES ($1, $2)", &[&m.version, &super::now()])
            .await?;
    }
    tx.commit().await?;
    Ok(known.max(current))
}

fn to_u32(v: Option<i64>) -> Option<u32> {
    v.and_then(|v| u32::try_from(v).ok())
}

fn row_to_upload(r: &Row) -> Upload {
    let kind: String = r.get(1);
    Upload {
        id: r.get(0),
        kind: Kind::parse(&kind).unwrap_or(Kind::Gif),
        name: r.get(2),
        bytes: r.get::<_, i64>(3).max(0) as u64,
        width: to_u32(r.get(4)),
        height: to_u32(r.get(5)),
        frames: to_u32(r.get(6)),
        family: r.get(7),
        created_at: r.get(8),
    }
}

fn row_to_project(r: &Row) -> ProjectRow {
    ProjectRow {
        id: r.get(0),
        title: r.get(1),
        gif: r.get(2),
        font: r.get(3),
        created_at: r.get(4),
        updated_at: r.get(5),
    }
}

impl PgMeta {
    /// Connects, and migrates the database to the latest schema version.
    pub(crate) fn open(url: &DatabaseUrl, rt: Arc<Rt>) -> ApiResult<PgMeta> {
        let shown = url.to_string();
        let mut config: tokio_postgres::Config = url
            .expose()
            .parse()
            .map_err(|e: tokio_postgres::Error| ApiError::internal(format!("bad database URL {shown}: {e}")))?;
        if config.get_password().is_none() {
            if let Some(p) = std::env::var_os("PGPASSWORD") {
                config.password(p.as_encoded_bytes());
            }
        }
        if config.get_connect_timeout().is_none() {
            config.connect_timeout(Duration::from_secs(10));
        }
        if config.get_application_name().is_none() {
            config.application_name("wakey");
        }
        let c = config.clone();
        let client = rt
            .block("the database", async move {
                let mut client = connect(c).await?;
                migrate(&mut client).await?;
                Ok::<_, MigrateError>(client)
            })?
            .map_err(|e| match e {
                MigrateError::Pg(e) => pg_err(&shown, e),
                MigrateError::TooNew(found, known) => too_new(found, known),
            })?;
        Ok(PgMeta { rt, config, shown, client: Mutex::new(Some(Arc::new(client))) })
    }

    /// The connection, made again when the last one was lost.
    fn client(&self) -> ApiResult<Arc<Client>> {
        let mut slot = self.client.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(c) = slot.as_ref().filter(|c| !c.is_closed()) {
            return Ok(c.clone());
        }
        *slot = None;
        let config = self.config.clone();
        let c = Arc::new(self.rt.block("the database", connect(config))?.map_err(|e| pg_err(&self.shown, e))?);
        *slot = Some(c.clone());
        Ok(c)
    }

    /// Runs one query on the connection and waits for it.
    fn run<T, Fut>(&self, f: impl FnOnce(Arc<Client>) -> Fut) -> ApiResult<T>
    where
        Fut: std::future::Future<Output = Result<T, tokio_postgres::Error>> + Send + 'static,
        T: Send + 'static,
    {
        let client = self.client()?;
        self.rt.block("the database", f(client))?.map_err(|e| pg_err(&self.shown, e))
    }
}

impl Metadata for PgMeta {
    fn record_upload(&self, meta: &Upload) -> ApiResult<()> {
        let m = meta.clone();
        self.run(move |c| async move {
            let kind = m.kind.as_str();
            let bytes = m.bytes as i64;
            let (w, h, f) = (m.width.map(i64::from), m.height.map(i64::from), m.frames.map(i64::from));
            c.execute(
                "INSERT INTO uploads (id, kind, name, bytes, width, height, frames, family, created_at)
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)
                 ON CONFLICT (id) DO UPDATE SET name = EXCLUDED.name, created_at = EXCLUDED.created_at",
                &[&m.id, &kind, &m.name, &bytes, &w, &h, &f, &m.family, &m.created_at],
            )
            .await
            .map(|_| ())
        })
    }

    fn upload(&self, id: &str) -> ApiResult<Option<Upload>> {
        let id = id.to_string();
        self.run(move |c| async move {
            let sql = format!("SELECT {UPLOAD_COLUMNS} FROM uploads WHERE id = $1");
            Ok(c.query_opt(&sql, &[&id]).await?.as_ref().map(row_to_upload))
        })
    }

    fn uploads(&self, kind: Option<Kind>, limit: usize) -> ApiResult<Vec<Upload>> {
        let kind = kind.map(|k| k.as_str().to_string());
        let limit = limit.min(i64::MAX as usize) as i64;
        self.run(move |c| async move {
            let sql = format!(
                "SELECT {UPLOAD_COLUMNS} FROM uploads WHERE ($1::TEXT IS NULL OR kind = $1)
                 ORDER BY created_at DESC LIMIT $2"
            );
            Ok(c.query(&sql, &[&kind, &limit]).await?.iter().map(row_to_upload).collect())
        })
    }

    fn create_project(&self, p: ProjectFields<'_>, t: i64) -> ApiResult<i64> {
        let v = [p.title, p.gif, p.font, p.json].map(str::to_string);
        self.run(move |c| async move {
            let row = c
                .query_one(
                    "INSERT INTO projects (title, gif, font, json, created_at, updated_at)
                     VALUES ($1, $2, $3, $4, $5, $5) RETURNING id",
                    &[&v[0], &v[1], &v[2], &v[3], &t],
                )
                .await?;
            Ok(row.get(0))
        })
    }

    fn update_project(&self, id: i64, p: ProjectFields<'_>, t: i64) -> ApiResult<Option<i64>> {
        let v = [p.title, p.gif, p.font, p.json].map(str::to_string);
        self.run(move |c| async move {
            let row = c
                .query_opt(
                    "UPDATE projects SET title = $2, gif = $3, font = $4, json = $5, updated_at = $6
                     WHERE id = $1 RETURNING created_at",
                    &[&id, &v[0], &v[1], &v[2], &v[3], &t],
                )
                .await?;
            Ok(row.map(|r| r.get(0)))
        })
    }

    fn rename_project(&self, id: i64, title: &str, t: i64) -> ApiResult<Option<ProjectRow>> {
        let title = title.to_string();
        self.run(move |c| async move {
            let sql =
                format!("UPDATE projects SET title = $2, updated_at = $3 WHERE id = $1 RETURNING {PROJECT_COLUMNS}");
            Ok(c.query_opt(&sql, &[&id, &title, &t]).await?.map(|r| row_to_project(&r)))
        })
    }

    fn project(&self, id: i64) -> ApiResult<Option<(ProjectRow, String)>> {
        self.run(move |c| async move {
            let sql = format!("SELECT {PROJECT_COLUMNS}, json FROM projects WHERE id = $1");
            Ok(c.query_opt(&sql, &[&id]).await?.map(|r| (row_to_project(&r), r.get(6))))
        })
    }

    fn projects(&self, limit: usize) -> ApiResult<Vec<ProjectRow>> {
        let limit = limit.min(i64::MAX as usize) as i64;
        self.run(move |c| async move {
            let sql = format!("SELECT {PROJECT_COLUMNS} FROM projects ORDER BY updated_at DESC, id DESC LIMIT $1");
            Ok(c.query(&sql, &[&limit]).await?.iter().map(row_to_project).collect())
        })
    }

    fn delete_project(&self, id: i64) -> ApiResult<bool> {
        self.run(move |c| async move { Ok(c.execute("DELETE FROM projects WHERE id = $1", &[&id]).await? > 0) })
    }

    fn schema_version(&self) -> ApiResult<i64> {
        self.run(move |c| async move {
            Ok(c.query_one("SELECT COALESCE(MAX(version), 0)::BIGINT FROM schema_version", &[]).await?.get(0))
        })
    }

    fn enqueue_job(&self, request: &str, max_queued: usize) -> ApiResult<Option<i64>> {
        let request = request.to_string();
        let max = max_queued.min(i64::MAX as usize) as i64;
        self.run(move |c| async move {
            let sql = format!(
                "INSERT INTO jobs (request, created_at, updated_at) SELECT $1, {NOW}, {NOW}
                 WHERE (SELECT COUNT(*) FROM jobs WHERE state = 'queued') < $2 RETURNING id"
            );
            Ok(c.query_opt(&sql, &[&request, &max]).await?.map(|r| r.get(0)))
        })
    }

    fn job(&self, id: i64) -> ApiResult<Option<JobRow>> {
        self.run(move |c| async move {
            let sql = format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = $1");
            Ok(c.query_opt(&sql, &[&id]).await?.as_ref().map(row_to_job))
        })
    }

    fn claim_job(&self, owner: &str, lease_ms: i64) -> ApiResult<Option<Claimed>> {
        let owner = owner.to_string();
        self.run(move |c| async move {
            // SKIP LOCKED: servers claiming at once each get a different job, none waits.
            let sql = format!(
                "UPDATE jobs SET state = 'running', owner = $1, lease_until = {NOW} + $2, attempts = attempts + 1,
                     progress = 0, stage = 'preparing', updated_at = {NOW}
                 WHERE id = (SELECT id FROM jobs
                             WHERE state = 'queued' OR (state = 'running' AND lease_until < {NOW})
                             ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED)
                 RETURNING id, request, attempts, cancel"
            );
            Ok(c.query_opt(&sql, &[&owner, &lease_ms]).await?.map(|r| Claimed {
                id: r.get(0),
                request: r.get(1),
                attempts: r.get(2),
                cancel: r.get(3),
            }))
        })
    }

    fn renew_job(&self, id: i64, owner: &str, lease_ms: i64, progress: f64, stage: &str) -> ApiResult<Option<bool>> {
        let (owner, stage) = (owner.to_string(), stage.to_string());
        self.run(move |c| async move {
            let sql = format!(
                "UPDATE jobs SET lease_until = {NOW} + $3, progress = $4, stage = $5, updated_at = {NOW}
                 WHERE id = $1 AND owner = $2 AND state = 'running' RETURNING cancel"
            );
            Ok(c.query_opt(&sql, &[&id, &owner, &lease_ms, &progress, &stage]).await?.map(|r| r.get(0)))
        })
    }

    fn finish_job(&self, id: i64, owner: &str, over: Option<i64>, p: ProjectFields<'_>, t: i64) -> ApiResult<Finished> {
        let owner = owner.to_string();
        let v = [p.title, p.gif, p.font, p.json].map(str::to_string);
        self.run(move |c| async move {
            // One statement, so one transaction: the job row is locked while it is checked,
            // and the project is saved only while this server still holds the job. A
            // server that lost its lease saves nothing, so a job is saved once.
            let saved = match over {
                None => {
                    c.query_opt(
                        "WITH held AS (SELECT id FROM jobs WHERE id = $1 AND owner = $2 AND state = 'running' FOR UPDATE),
                         saved AS (INSERT INTO projects (title, gif, font, json, created_at, updated_at)
                                   SELECT $3, $4, $5, $6, $7, $7 FROM held RETURNING id)
                         UPDATE jobs SET state = 'done', progress = 100, stage = NULL, project_id = saved.id,
                             lease_until = NULL, request = '', updated_at = $7
                         FROM saved WHERE jobs.id = $1 RETURNING saved.id",
                        &[&id, &owner, &v[0], &v[1], &v[2], &v[3], &t],
                    )
                    .await?
                }
                Some(project) => {
                    c.query_opt(
                        "WITH held AS (SELECT id FROM jobs WHERE id = $1 AND owner = $2 AND state = 'running' FOR UPDATE),
                         saved AS (UPDATE projects SET title = $3, gif = $4, font = $5, json = $6, updated_at = $7
                                   WHERE id = $8 AND EXISTS (SELECT 1 FROM held) RETURNING id)
                         UPDATE jobs SET state = 'done', progress = 100, stage = NULL, project_id = saved.id,
                             lease_until = NULL, request = '', updated_at = $7
                         FROM saved WHERE jobs.id = $1 RETURNING saved.id",
                        &[&id, &owner, &v[0], &v[1], &v[2], &v[3], &t, &project],
                    )
                    .await?
                }
            };
            if let Some(r) = saved {
                return Ok(Finished::Saved(r.get(0)));
            }
            let Some(project) = over else { return Ok(Finished::Lost) };
            // Not saved: either the job was lost, or the project is gone (then the job fails).
            let failed = c
                .execute(
                    "UPDATE jobs SET state = 'failed', error = $3, stage = NULL, lease_until = NULL, request = '',
                         updated_at = $4
                     WHERE id = $1 AND owner = $2 AND state = 'running'
                       AND NOT EXISTS (SELECT 1 FROM projects WHERE id = $5)",
                    &[&id, &owner, &super::gone_message(project), &t, &project],
                )
                .await?;
            Ok(if failed > 0 { Finished::Gone } else { Finished::Lost })
        })
    }

    fn end_job(&self, id: i64, owner: &str, state: JobState, error: Option<&str>) -> ApiResult<bool> {
        let (owner, state, error) = (owner.to_string(), state.as_str(), error.map(str::to_string));
        self.run(move |c| async move {
            let sql = format!(
                "UPDATE jobs SET state = $3, error = $4, stage = NULL, lease_until = NULL, updated_at = {NOW}, request = ''
                 WHERE id = $1 AND owner = $2 AND state = 'running'"
            );
            Ok(c.execute(&sql, &[&id, &owner, &state, &error]).await? > 0)
        })
    }

    fn cancel_job(&self, id: i64) -> ApiResult<Option<JobRow>> {
        self.run(move |c| async move {
            let sql = format!(
                "UPDATE jobs SET cancel = TRUE, updated_at = {NOW},
                     state = CASE WHEN state = 'queued' THEN 'cancelled' ELSE state END,
                     request = CASE WHEN state = 'queued' THEN '' ELSE request END
                 WHERE id = $1 AND state IN ('queued', 'running')"
            );
            c.execute(&sql, &[&id]).await?;
            let sql = format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = $1");
            Ok(c.query_opt(&sql, &[&id]).await?.as_ref().map(row_to_job))
        })
    }
}
