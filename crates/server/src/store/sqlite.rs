//! Metadata in SQLite: WAL, FULL sync, every write in a transaction.

use std::path::Path;
use std::sync::Mutex;

use rusqlite::{params, Connection, OptionalExtension, TransactionBehavior};

use super::{
    too_new, Claimed, Finished, JobRow, JobState, Kind, Metadata, ProjectFields, ProjectRow, Upload, SQLITE_MIGRATIONS,
};
use crate::error::ApiResult;

/// The default metadata store: one SQLite file (the data folder's `wakey.sqlite3`).
pub struct SqliteMeta {
    db: Mutex<Connection>,
}

/// Applies the migrations newer than the database's `schema_version`, all in one
/// transaction that holds the write lock (so two processes opening one file at once apply
/// each migration once). Returns the version the database is at.
fn migrate(conn: &mut Connection) -> ApiResult<i64> {
    let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
    tx.execute_batch(
        "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, applied_at INTEGER NOT NULL)",
    )?;
    let current: i64 = tx.query_row("SELECT COALESCE(MAX(version), 0) FROM schema_version", [], |r| r.get(0))?;
    let known = SQLITE_MIGRATIONS.last().map_or(0, |m| m.version);
    if current > known {
        return Err(too_new(current, known));
    }
    for m in SQLITE_MIGRATIONS.iter().filter(|m| m.version > current) {
        tx.execute_batch(m.sql)?;
        tx.execute(
            "INSERT INTO schema_version (version, applied_at) VALUES (?1, ?2)",
            params![m.version, super::now()],
        )?;
    }
    tx.commit()?;
    Ok(known.max(current))
}

const UPLOAD_COLUMNS: &str = "id, kind, name, bytes, width, height, frames, family, created_at";
const JOB_COLUMNS: &str =
    "id, state, progress, stage, attempts, cancel, project_id, error, created_at, updated_at, owner";

fn row_to_job(r: &rusqlite::Row<'_>) -> rusqlite::Result<JobRow> {
    let state: String = r.get(1)?;
    Ok(JobRow {
        id: r.get(0)?,
        state: JobState::parse(&state).unwrap_or(JobState::Failed),
        progress: r.get(2)?,
        stage: r.get(3)?,
        attempts: r.get(4)?,
        cancel: r.get(5)?,
        project: r.get(6)?,
        error: r.get(7)?,
        created_at: r.get(8)?,
        updated_at: r.get(9)?,
        worker: r.get(10)?,
    })
}

impl SqliteMeta {
    /// Opens or creates the database file and migrates it to the latest schema.
    pub fn open(path: &Path) -> ApiResult<SqliteMeta> {
        let mut conn = Connection::open(path)?;
        // WAL: readers never block the writer, and a killed process loses no committed
        // transaction. FULL sync makes every acknowledged save durable across power loss too.
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "FULL")?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        migrate(&mut conn)?;
        Ok(SqliteMeta { db: Mutex::new(conn) })
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        // A panic while holding the lock leaves SQLite consistent (transactions roll back).
        self.db.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn row_to_upload(r: &rusqlite::Row<'_>) -> rusqlite::Result<Upload> {
        let kind: String = r.get(1)?;
        Ok(Upload {
            id: r.get(0)?,
            kind: Kind::parse(&kind).unwrap_or(Kind::Gif),
            name: r.get(2)?,
            bytes: r.get::<_, i64>(3)? as u64,
            width: r.get(4)?,
            height: r.get(5)?,
            frames: r.get(6)?,
            family: r.get(7)?,
            created_at: r.get(8)?,
        })
    }

    fn row_to_project(r: &rusqlite::Row<'_>) -> rusqlite::Result<ProjectRow> {
        Ok(ProjectRow {
            id: r.get(0)?,
            title: r.get(1)?,
            gif: r.get(2)?,
            font: r.get(3)?,
            created_at: r.get(4)?,
            updated_at: r.get(5)?,
        })
    }
}

impl Metadata for SqliteMeta {
    fn record_upload(&self, meta: &Upload) -> ApiResult<()> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        tx.execute(
            "INSERT INTO uploads (id, kind, name, bytes, width, height, frames, family, created_at)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)
             ON CONFLICT(id) DO UPDATE SET name = excluded.name, created_at = excluded.created_at",
            params![
                meta.id,
                meta.kind.as_str(),
                meta.name,
                meta.bytes as i64,
                meta.width,
                meta.height,
                meta.frames,
                meta.family,
                meta.created_at
            ],
        )?;
        tx.commit()?;
        Ok(())
    }

    fn upload(&self, id: &str) -> ApiResult<Option<Upload>> {
        Ok(self
            .conn()
            .query_row(&format!("SELECT {UPLOAD_COLUMNS} FROM uploads WHERE id = ?1"), [id], Self::row_to_upload)
            .optional()?)
    }

    fn uploads(&self, kind: Option<Kind>, limit: usize) -> ApiResult<Vec<Upload>> {
        let conn = self.conn();
        let mut st = conn.prepare(&format!(
            "SELECT {UPLOAD_COLUMNS} FROM uploads WHERE (?1 IS NULL OR kind = ?1) ORDER BY created_at DESC LIMIT ?2"
        ))?;
        let rows = st.query_map(params![kind.map(Kind::as_str), limit as i64], Self::row_to_upload)?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    fn create_project(&self, p: ProjectFields<'_>, t: i64) -> ApiResult<i64> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        tx.execute(
            "INSERT INTO projects (title, gif, font, json, created_at, updated_at) VALUES (?1, ?2, ?3, ?4, ?5, ?5)",
            params![p.title, p.gif, p.font, p.json, t],
        )?;
        let id = tx.last_insert_rowid();
        tx.commit()?;
        Ok(id)
    }

    fn update_project(&self, id: i64, p: ProjectFields<'_>, t: i64) -> ApiResult<Option<i64>> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let n = tx.execute(
            "UPDATE projects SET title = ?2, gif = ?3, font = ?4, json = ?5, updated_at = ?6 WHERE id = ?1",
            params![id, p.title, p.gif, p.font, p.json, t],
        )?;
        if n == 0 {
            return Ok(None);
        }
        let created_at: i64 = tx.query_row("SELECT created_at FROM projects WHERE id = ?1", [id], |r| r.get(0))?;
        tx.commit()?;
        Ok(Some(created_at))
    }

    fn rename_project(&self, id: i64, title: &str, t: i64) -> ApiResult<Option<ProjectRow>> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let n = tx.execute("UPDATE projects SET title = ?2, updated_at = ?3 WHERE id = ?1", params![id, title, t])?;
        if n == 0 {
            return Ok(None);
        }
        let row = tx.query_row(
            "SELECT id, title, gif, font, created_at, updated_at FROM projects WHERE id = ?1",
            [id],
            Self::row_to_project,
        )?;
        tx.commit()?;
        Ok(Some(row))
    }

    fn project(&self, id: i64) -> ApiResult<Option<(ProjectRow, String)>> {
        Ok(self
            .conn()
            .query_row(
                "SELECT id, title, gif, font, created_at, updated_at, json FROM projects WHERE id = ?1",
                [id],
                |r| Ok((Self::row_to_project(r)?, r.get(6)?)),
            )
            .optional()?)
    }

    fn projects(&self, limit: usize) -> ApiResult<Vec<ProjectRow>> {
        let conn = self.conn();
        let mut st = conn.prepare(
            "SELECT id, title, gif, font, created_at, updated_at FROM projects ORDER BY updated_at DESC, id DESC LIMIT ?1",
        )?;
        let rows = st.query_map([limit as i64], Self::row_to_project)?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    fn delete_project(&self, id: i64) -> ApiResult<bool> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let n = tx.execute("DELETE FROM projects WHERE id = ?1", [id])?;
        tx.commit()?;
        Ok(n > 0)
    }

    fn schema_version(&self) -> ApiResult<i64> {
        Ok(self.conn().query_row("SELECT COALESCE(MAX(version), 0) FROM schema_version", [], |r| r.get(0))?)
    }

    fn enqueue_job(&self, request: &str, max_queued: usize) -> ApiResult<Option<i64>> {
        let t = super::now();
        let max = max_queued.min(i64::MAX as usize) as i64;
        Ok(self
            .conn()
            .query_row(
                "INSERT INTO jobs (request, created_at, updated_at)
                 SELECT ?1, ?2, ?2 WHERE (SELECT COUNT(*) FROM jobs WHERE state = 'queued') < ?3 RETURNING id",
                params![request, t, max],
                |r| r.get(0),
            )
            .optional()?)
    }

    fn job(&self, id: i64) -> ApiResult<Option<JobRow>> {
        Ok(self
            .conn()
            .query_row(&format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = ?1"), [id], row_to_job)
            .optional()?)
    }

    fn claim_job(&self, owner: &str, lease_ms: i64) -> ApiResult<Option<Claimed>> {
        let t = super::now();
        // One statement: atomic under SQLite's write lock, between threads and processes.
        Ok(self
            .conn()
            .query_row(
                "UPDATE jobs SET state = 'running', owner = ?1, lease_until = ?2 + ?3, attempts = attempts + 1,
                     progress = 0, stage = 'preparing', updated_at = ?2
                 WHERE id = (SELECT id FROM jobs
                             WHERE state = 'queued' OR (state = 'running' AND lease_until < ?2)
                             ORDER BY id LIMIT 1)
                 RETURNING id, request, attempts, cancel",
                params![owner, t, lease_ms],
                |r| Ok(Claimed { id: r.get(0)?, request: r.get(1)?, attempts: r.get(2)?, cancel: r.get(3)? }),
            )
            .optional()?)
    }

    fn renew_job(&self, id: i64, owner: &str, lease_ms: i64, progress: f64, stage: &str) -> ApiResult<Option<bool>> {
        let t = super::now();
        Ok(self
            .conn()
            .query_row(
                "UPDATE jobs SET lease_until = ?3 + ?4, progress = ?5, stage = ?6, updated_at = ?3
                 WHERE id = ?1 AND owner = ?2 AND state = 'running' RETURNING cancel",
                params![id, owner, t, lease_ms, progress, stage],
                |r| r.get(0),
            )
            .optional()?)
    }

    fn finish_job(&self, id: i64, owner: &str, over: Option<i64>, p: ProjectFields<'_>, t: i64) -> ApiResult<Finished> {
        let mut conn = self.conn();
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let held: Option<i64> = tx
            .query_row(
                "SELECT 1 FROM jobs WHERE id = ?1 AND owner = ?2 AND state = 'running'",
                params![id, owner],
                |r| r.get(0),
            )
            .optional()?;
        if held.is_none() {
            return Ok(Finished::Lost);
        }
        let project = match over {
            None => {
                tx.execute(
                    "INSERT INTO projects (title, gif, font, json, created_at, updated_at) VALUES (?1, ?2, ?3, ?4, ?5, ?5)",
                    params![p.title, p.gif, p.font, p.json, t],
                )?;
                tx.last_insert_rowid()
            }
            Some(project) => {
                let n = tx.execute(
                    "UPDATE projects SET title = ?2, gif = ?3, font = ?4, json = ?5, updated_at = ?6 WHERE id = ?1",
                    params![project, p.title, p.gif, p.font, p.json, t],
                )?;
                if n == 0 {
                    tx.execute(
                        "UPDATE jobs SET state = 'failed', error = ?2, stage = NULL, lease_until = NULL, request = '',
                             updated_at = ?3 WHERE id = ?1",
                        params![id, super::gone_message(project), t],
                    )?;
                    tx.commit()?;
                    return Ok(Finished::Gone);
                }
                project
            }
        };
        tx.execute(
            "UPDATE jobs SET state = 'done', progress = 100, stage = NULL, project_id = ?2, lease_until = NULL,
                 request = '', updated_at = ?3 WHERE id = ?1",
            params![id, project, t],
        )?;
        tx.commit()?;
        Ok(Finished::Saved(project))
    }

    fn end_job(&self, id: i64, owner: &str, state: JobState, error: Option<&str>) -> ApiResult<bool> {
        let n = self.conn().execute(
            "UPDATE jobs SET state = ?3, error = ?4, stage = NULL, lease_until = NULL, updated_at = ?5, request = ''
             WHERE id = ?1 AND owner = ?2 AND state = 'running'",
            params![id, owner, state.as_str(), error, super::now()],
        )?;
        Ok(n > 0)
    }

    fn cancel_job(&self, id: i64) -> ApiResult<Option<JobRow>> {
        {
            let conn = self.conn();
            conn.execute(
                "UPDATE jobs SET cancel = 1, updated_at = ?2,
                     state = CASE WHEN state = 'queued' THEN 'cancelled' ELSE state END,
                     request = CASE WHEN state = 'queued' THEN '' ELSE request END
                 WHERE id = ?1 AND state IN ('queued', 'running')",
                params![id, super::now()],
            )?;
        }
        self.job(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::{sha256_hex, Store};
    use std::fs;

    fn gif_meta() -> Upload {
        Upload {
            id: String::new(),
            kind: Kind::Gif,
            name: "x.gif".into(),
            bytes: 0,
            width: None,
            height: None,
            frames: None,
            family: None,
            created_at: 0,
        }
    }

    #[test]
    fn leftovers_of_a_killed_write_go_at_start_up() {
        let dir = tempfile::tempdir().unwrap();
        let files = dir.path().join("files");
        fs::create_dir_all(&files).unwrap();
        let stale = files.join(format!(".{}.123.0.tmp", sha256_hex(b"half")));
        fs::write(&stale, b"ha").unwrap();
        let store = Store::open(dir.path()).unwrap();
        assert!(!stale.exists());
        let m = store.put_upload(b"whole", gif_meta()).unwrap();
        assert_eq!(fs::read(files.join(&m.id)).unwrap(), b"whole");
    }

    #[test]
    fn the_same_bytes_uploaded_at_once_all_succeed() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let bytes = vec![7u8; 1 << 20];
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..8).map(|_| s.spawn(|| store.put_upload(&bytes, gif_meta()))).collect();
            for h in hs {
                h.join().unwrap().unwrap();
            }
        });
        let id = sha256_hex(&bytes);
        assert_eq!(fs::read(dir.path().join("files").join(&id)).unwrap(), bytes);
        let left: Vec<_> = fs::read_dir(dir.path().join("files")).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary file is left");
    }

    #[test]
    fn a_database_from_before_versioned_migrations_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("wakey.sqlite3");
        {
            // The tables as wakey made them before schema_version existed, with a project.
            let conn = Connection::open(&path).unwrap();
            conn.execute_batch(SQLITE_MIGRATIONS[0].sql).unwrap();
            conn.execute(
                "INSERT INTO projects (title, gif, font, json, created_at, updated_at) VALUES ('old', 'g', 'f', '{}', 1, 1)",
                [],
            )
            .unwrap();
        }
        let meta = SqliteMeta::open(&path).unwrap();
        assert_eq!(meta.schema_version().unwrap(), SQLITE_MIGRATIONS.len() as i64);
        assert_eq!(meta.projects(10).unwrap()[0].title, "old");
        drop(meta);
        // Opening again applies nothing twice.
        let meta = SqliteMeta::open(&path).unwrap();
        let n: i64 = meta.conn().query_row("SELECT COUNT(*) FROM schema_version", [], |r| r.get(0)).unwrap();
        assert_eq!(n, SQLITE_MIGRATIONS.len() as i64);
    }

    #[test]
    fn a_database_newer_than_this_wakey_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("wakey.sqlite3");
        drop(SqliteMeta::open(&path).unwrap());
        Connection::open(&path).unwrap().execute("INSERT INTO schema_version VALUES (999, 0)", []).unwrap();
        let e = SqliteMeta::open(&path).err().expect("refused");
        assert!(e.message.contains("schema version 999"), "{}", e.message);
    }
}
