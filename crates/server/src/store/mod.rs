//! Storage behind two traits: [`Metadata`] (the uploads table and the projects) and
//! [`Blobs`] (the uploaded files, named by their SHA-256, never by a client-given name).
//!
//! The default is an SQLite database (`wakey.sqlite3`: WAL, every write in a transaction)
//! and a folder (`files/`) in the data folder. With the `scale` feature the server can keep
//! its metadata in PostgreSQL (`--database postgres://…`) and its files in any S3-compatible
//! store (`--storage s3://bucket/prefix`), so that several processes share them
//! (docs/scale.md). Every schema change is a numbered migration, recorded in a
//! `schema_version` table.

mod files;
mod location;
mod objects;
#[cfg(feature = "scale")]
mod postgres;
#[cfg(feature = "scale")]
mod runtime;
#[cfg(feature = "scale")]
mod s3;
mod sqlite;

use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::error::{ApiError, ApiResult};
pub use files::LocalFiles;
pub use location::{choose_database, choose_storage, DatabaseUrl, StorageUrl, DATABASE_ENV, STORAGE_ENV};
pub use objects::{is_key, Objects};
pub use sqlite::SqliteMeta;

/// What an upload is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A driving GIF.
    Gif,
    /// A font file.
    Font,
    /// An SVG drawing to animate instead of text.
    Svg,
}

impl Kind {
    /// The name stored in the database.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Gif => "gif",
            Kind::Font => "font",
            Kind::Svg => "svg",
        }
    }
    /// The kind a stored name stands for.
    pub fn parse(s: &str) -> Option<Kind> {
        match s {
            "gif" => Some(Kind::Gif),
            "font" => Some(Kind::Font),
            "svg" => Some(Kind::Svg),
            _ => None,
        }
    }
}

/// One uploaded file's metadata.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Upload {
    /// SHA-256 of the bytes, lowercase hex: the only name the file has in the blob store.
    pub id: String,
    /// What the file is.
    pub kind: Kind,
    /// The name the client gave, for display only (never a path).
    pub name: String,
    /// Size of the file, in bytes.
    pub bytes: u64,
    /// Width in pixels (a GIF) or user units (an SVG); `None` for a font.
    pub width: Option<u32>,
    /// Height in pixels (a GIF) or user units (an SVG); `None` for a font.
    pub height: Option<u32>,
    /// Frame count of a GIF; for an SVG, its number of paths (parts).
    pub frames: Option<u32>,
    /// Family name of a font.
    pub family: Option<String>,
    /// When it was last uploaded, in ms since the Unix epoch.
    pub created_at: i64,
}

/// A saved project's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectRow {
    /// The project's number, assigned by the database.
    pub id: i64,
    /// Its title.
    pub title: String,
    /// The upload id of its driving GIF.
    pub gif: String,
    /// Its font: `bundled:<name>`, `upload:<sha256>` or `system:<family>`.
    pub font: String,
    /// When it was created, in ms since the Unix epoch.
    pub created_at: i64,
    /// When it was last saved, in ms since the Unix epoch.
    pub updated_at: i64,
}

/// A project's fields as the client saves them.
#[derive(Debug, Clone, Copy)]
pub struct ProjectFields<'a> {
    /// Its title.
    pub title: &'a str,
    /// The upload id of its driving GIF.
    pub gif: &'a str,
    /// Its font reference.
    pub font: &'a str,
    /// The whole project, as JSON.
    pub json: &'a str,
}

/// Where uploads' metadata and projects live: SQLite ([`SqliteMeta`]) or PostgreSQL.
///
/// Every method is one atomic write or one consistent read, so several processes may
/// share one database (PostgreSQL) and each sees what another acknowledged.
pub trait Metadata: Send + Sync {
    /// Records an upload, or refreshes its name and time when its id is known (which moves
    /// it to the top of the history).
    fn record_upload(&self, meta: &Upload) -> ApiResult<()>;
    /// An upload's metadata, if recorded.
    fn upload(&self, id: &str) -> ApiResult<Option<Upload>>;
    /// The `limit` most recent uploads, of one kind or all, newest first.
    fn uploads(&self, kind: Option<Kind>, limit: usize) -> ApiResult<Vec<Upload>>;
    /// Saves a new project at time `t`; returns its id.
    fn create_project(&self, p: ProjectFields<'_>, t: i64) -> ApiResult<i64>;
    /// Replaces a project's fields at time `t`; returns its creation time, or `None` when
    /// there is no such project.
    fn update_project(&self, id: i64, p: ProjectFields<'_>, t: i64) -> ApiResult<Option<i64>>;
    /// Sets a project's title alone at time `t` (its JSON stays as stored); returns its
    /// summary, or `None` when there is no such project.
    fn rename_project(&self, id: i64, title: &str, t: i64) -> ApiResult<Option<ProjectRow>>;
    /// A project's summary and its JSON, if there is one with that id.
    fn project(&self, id: i64) -> ApiResult<Option<(ProjectRow, String)>>;
    /// The `limit` most recently saved projects, newest first.
    fn projects(&self, limit: usize) -> ApiResult<Vec<ProjectRow>>;
    /// Deletes a project; false when there was none with that id.
    fn delete_project(&self, id: i64) -> ApiResult<bool>;
    /// The schema version the database is at (its last applied migration).
    fn schema_version(&self) -> ApiResult<i64>;

    // ---- the job queue (crate::jobs) ----

    /// Queues a job (its request as JSON) unless `max_queued` jobs are queued already;
    /// returns its id, or `None` when the queue is full.
    fn enqueue_job(&self, request: &str, max_queued: usize) -> ApiResult<Option<i64>>;
    /// A job's state, if there is one with that id.
    fn job(&self, id: i64) -> ApiResult<Option<JobRow>>;
    /// Takes the oldest queued job, or a running one whose lease has expired (its server
    /// died), for `owner` until `lease_ms` from now. Never gives one job to two callers
    /// (PostgreSQL: `FOR UPDATE SKIP LOCKED`; SQLite: its write lock).
    fn claim_job(&self, owner: &str, lease_ms: i64) -> ApiResult<Option<Claimed>>;
    /// Extends `owner`'s lease on a running job by `lease_ms` from now and records its
    /// progress; returns whether a cancel was asked, or `None` when `owner` no longer holds
    /// the job (it was taken over).
    fn renew_job(&self, id: i64, owner: &str, lease_ms: i64, progress: f64, stage: &str) -> ApiResult<Option<bool>>;
    /// Saves the job's project and marks the job done, in one transaction, if `owner`
    /// still holds it: as a new project, or over project `over` (a save of an open
    /// project). [`Finished::Lost`] (nothing saved) when `owner` no longer holds the job;
    /// [`Finished::Gone`] (nothing saved, the job failed) when project `over` was deleted
    /// meanwhile. A job that has ended (done, failed or cancelled) keeps its row but not
    /// its request body (up to the upload limit), which nothing reads again.
    fn finish_job(&self, id: i64, owner: &str, over: Option<i64>, p: ProjectFields<'_>, t: i64) -> ApiResult<Finished>;
    /// Ends a running job that `owner` holds as `failed` or `cancelled`; false when it
    /// no longer holds it.
    fn end_job(&self, id: i64, owner: &str, state: JobState, error: Option<&str>) -> ApiResult<bool>;
    /// Asks a job to stop: a queued one is cancelled at once, a running one is marked so
    /// that its worker stops; a finished one is left as it is. The job after, if any.
    fn cancel_job(&self, id: i64) -> ApiResult<Option<JobRow>>;
}

/// How [`Metadata::finish_job`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Finished {
    /// The project is saved under this id, and the job is done.
    Saved(i64),
    /// The caller no longer held the job (another server took it over): nothing saved.
    Lost,
    /// The project the job was to save over was deleted meanwhile: nothing saved, and the
    /// job failed with a message that says so.
    Gone,
}

/// What a job that saves over a deleted project fails with.
pub fn gone_message(project: i64) -> String {
    format!("project {project} was deleted while the job ran: nothing was saved")
}

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobState {
    /// Waiting for a worker.
    Queued,
    /// Taken by a worker, under a lease.
    Running,
    /// Its project is saved.
    Done,
    /// It stopped with an error.
    Failed,
    /// A client cancelled it.
    Cancelled,
}

impl JobState {
    /// The name stored in the database.
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Done => "done",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
        }
    }
    /// The state a stored name stands for.
    pub fn parse(s: &str) -> Option<JobState> {
        [JobState::Queued, JobState::Running, JobState::Done, JobState::Failed, JobState::Cancelled]
            .into_iter()
            .find(|j| j.as_str() == s)
    }
}

/// A job as clients see it (`GET /api/jobs/{id}`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JobRow {
    /// Its number, assigned by the database.
    pub id: i64,
    /// Where it is.
    pub state: JobState,
    /// How far its current run is, 0 to 100.
    pub progress: f64,
    /// What it is doing (`tracking`, `deforming`, `saving`), while it runs.
    pub stage: Option<String>,
    /// Times a worker took it (more than 1 after a takeover).
    pub attempts: i64,
    /// Whether a cancel was asked.
    pub cancel: bool,
    /// The saved project's id, once done.
    pub project: Option<i64>,
    /// Why it failed.
    pub error: Option<String>,
    /// When it was queued, in ms since the Unix epoch.
    pub created_at: i64,
    /// When it last changed, in ms since the Unix epoch.
    pub updated_at: i64,
    /// The server that holds or last held it (host name, process id and a start time).
    pub worker: Option<String>,
}

/// A job a worker has taken.
#[derive(Debug, Clone, PartialEq)]
pub struct Claimed {
    /// Its id.
    pub id: i64,
    /// Its request, as JSON.
    pub request: String,
    /// Times it has been taken, this one included.
    pub attempts: i64,
    /// Whether a cancel was asked (before its last server died).
    pub cancel: bool,
}

/// Where uploaded files live, by content: the key is always the bytes' SHA-256 (checked
/// by [`is_hash`] before a backend sees it), so writing the same key twice writes the same
/// bytes, and a file once written never changes.
pub trait Blobs: Send + Sync {
    /// Stores `bytes` under `id` (their hash), whole or not at all; nothing to do when
    /// the key is already there.
    fn put(&self, id: &str, bytes: &[u8]) -> ApiResult<()>;
    /// The bytes stored under `id`, if any.
    fn get(&self, id: &str) -> ApiResult<Option<Vec<u8>>>;
}

/// A schema change: applied once, in order of `version`, in one transaction with the
/// row that records it in `schema_version`.
#[derive(Debug, Clone, Copy)]
pub struct Migration {
    /// Its number, from 1, without gaps.
    pub version: i64,
    /// The SQL it runs.
    pub sql: &'static str,
}

/// SQLite's migrations (`migrations/sqlite/NNNN_*.sql`).
pub const SQLITE_MIGRATIONS: &[Migration] = &[
    Migration { version: 1, sql: include_str!("migrations/sqlite/0001_init.sql") },
    Migration { version: 2, sql: include_str!("migrations/sqlite/0002_jobs.sql") },
];

/// PostgreSQL's migrations (`migrations/postgres/NNNN_*.sql`).
pub const POSTGRES_MIGRATIONS: &[Migration] = &[
    Migration { version: 1, sql: include_str!("migrations/postgres/0001_init.sql") },
    Migration { version: 2, sql: include_str!("migrations/postgres/0002_jobs.sql") },
];

/// The error for a database that a newer wakey has migrated past what this one knows.
pub(crate) fn too_new(found: i64, known: i64) -> ApiError {
    ApiError::internal(format!(
        "the database is at schema version {found}, and this wakey knows versions up to {known}: run a newer wakey"
    ))
}

/// The time now, in ms since the Unix epoch (0 if the clock is before it).
pub fn now() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_millis() as i64).unwrap_or(0)
}

/// SHA-256 of `bytes` as 64 lowercase hex digits: an upload's id.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Whether `id` is a content hash as this store writes them (64 lowercase hex digits),
/// so that it can never name anything outside the files folder or the key prefix.
pub fn is_hash(id: &str) -> bool {
    id.len() == 64 && id.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// A display name: no control characters, at most 120 characters, never empty.
pub fn clean_name(name: &str) -> String {
    let base = name.rsplit(['/', '\\']).next().unwrap_or("");
    let s: String = base.chars().filter(|c| !c.is_control()).take(120).collect();
    let s = s.trim().to_string();
    if s.is_empty() {
        "upload".into()
    } else {
        s
    }
}

/// The metadata and the files, shared by all handlers.
pub struct Store {
    meta: Box<dyn Metadata>,
    blobs: Box<dyn Blobs>,
    describe: String,
}

impl Store {
    /// Opens or creates the default store in `dir` (`wakey.sqlite3` and `files/`),
    /// removing temporary files a killed process left behind.
    pub fn open(dir: &Path) -> ApiResult<Store> {
        Store::open_with(dir, None, None)
    }

    /// Opens the store the URLs name: PostgreSQL for `database`, S3 or a folder for
    /// `storage`; whichever is `None` is the default one in `dir`. Migrates the database
    /// to the latest schema version, and fails when a service cannot be reached.
    pub fn open_with(dir: &Path, database: Option<&DatabaseUrl>, storage: Option<&StorageUrl>) -> ApiResult<Store> {
        #[cfg(feature = "scale")]
        let rt = if database.is_some() || matches!(storage, Some(StorageUrl::S3 { .. })) {
            Some(runtime::Rt::new()?)
        } else {
            None
        };
        let meta: Box<dyn Metadata> = match database {
            None => Box::new(SqliteMeta::open(&dir.join("wakey.sqlite3"))?),
            #[cfg(feature = "scale")]
            Some(url) => Box::new(postgres::PgMeta::open(url, rt.clone().expect("made above"))?),
            #[cfg(not(feature = "scale"))]
            Some(url) => return Err(no_scale(&url.to_string())),
        };
        let blobs: Box<dyn Blobs> = match storage {
            None => Box::new(LocalFiles::open(&dir.join("files"))?),
            Some(StorageUrl::File(path)) => Box::new(LocalFiles::open(path)?),
            #[cfg(feature = "scale")]
            Some(StorageUrl::S3 { bucket, prefix }) => {
                Box::new(s3::S3Blobs::open(bucket, prefix, rt.clone().expect("made above"))?)
            }
            #[cfg(not(feature = "scale"))]
            Some(s @ StorageUrl::S3 { .. }) => return Err(no_scale(&s.to_string())),
        };
        let describe = format!(
            "{}, {}",
            database.map_or_else(|| format!("sqlite {}", dir.join("wakey.sqlite3").display()), |d| d.to_string()),
            storage.map_or_else(|| format!("files {}", dir.join("files").display()), |s| s.to_string())
        );
        Ok(Store { meta, blobs, describe })
    }

    /// A store over any two backends.
    pub fn from_parts(meta: Box<dyn Metadata>, blobs: Box<dyn Blobs>, describe: impl Into<String>) -> Store {
        Store { meta, blobs, describe: describe.into() }
    }

    /// Where the store is, for a log line: URLs with any password replaced by `***`.
    pub fn describe(&self) -> &str {
        &self.describe
    }

    /// The database's schema version (its last applied migration).
    pub fn schema_version(&self) -> ApiResult<i64> {
        self.meta.schema_version()
    }

    /// Writes the bytes under their hash (whole or not at all) and records or refreshes
    /// the metadata, which moves it to the top of the history. The file is written first,
    /// so metadata that any process can read always names a file that is there.
    pub fn put_upload(&self, bytes: &[u8], mut meta: Upload) -> ApiResult<Upload> {
        let id = sha256_hex(bytes);
        self.blobs.put(&id, bytes)?;
        meta.id = id;
        meta.bytes = bytes.len() as u64;
        meta.created_at = now();
        self.meta.record_upload(&meta)?;
        Ok(meta)
    }

    /// An upload's metadata; 404 when no upload has that id.
    pub fn upload(&self, id: &str) -> ApiResult<Upload> {
        if !is_hash(id) {
            return Err(ApiError::not_found("no such upload"));
        }
        self.meta.upload(id)?.ok_or_else(|| ApiError::not_found(format!("no upload {id}")))
    }

    /// The bytes of a recorded upload of the given kind.
    pub fn upload_bytes(&self, id: &str, kind: Kind) -> ApiResult<(Upload, Vec<u8>)> {
        let meta = self.upload(id)?;
        if meta.kind != kind {
            return Err(ApiError::invalid(format!("upload {id} is a {}, not a {}", meta.kind.as_str(), kind.as_str())));
        }
        let bytes = self.blobs.get(id)?.ok_or_else(|| ApiError::not_found(format!("upload {id} is missing")))?;
        Ok((meta, bytes))
    }

    /// The `limit` most recent uploads, of one kind or all, newest first.
    pub fn uploads(&self, kind: Option<Kind>, limit: usize) -> ApiResult<Vec<Upload>> {
        self.meta.uploads(kind, limit)
    }

    /// Saves a new project (its JSON as given) and returns its summary.
    pub fn create_project(&self, title: &str, gif: &str, font: &str, json: &str) -> ApiResult<ProjectRow> {
        let t = now();
        let id = self.meta.create_project(ProjectFields { title, gif, font, json }, t)?;
        Ok(ProjectRow { id, title: title.into(), gif: gif.into(), font: font.into(), created_at: t, updated_at: t })
    }

    /// Replaces a project's title, inputs and JSON; 404 when there is no such project.
    pub fn update_project(&self, id: i64, title: &str, gif: &str, font: &str, json: &str) -> ApiResult<ProjectRow> {
        let t = now();
        let created_at = self
            .meta
            .update_project(id, ProjectFields { title, gif, font, json }, t)?
            .ok_or_else(|| ApiError::not_found(format!("no project {id}")))?;
        Ok(ProjectRow { id, title: title.into(), gif: gif.into(), font: font.into(), created_at, updated_at: t })
    }

    /// Renames a project without building it again; 404 when there is no such project.
    pub fn rename_project(&self, id: i64, title: &str) -> ApiResult<ProjectRow> {
        self.meta.rename_project(id, title, now())?.ok_or_else(|| ApiError::not_found(format!("no project {id}")))
    }

    /// A new project with `id`'s inputs and JSON as stored (nothing is built again), titled
    /// `title(original)`; 404 when there is no such project.
    pub fn copy_project(&self, id: i64, title: impl FnOnce(&ProjectRow) -> String) -> ApiResult<(ProjectRow, String)> {
        let (row, json) = self.project(id)?;
        let copy = self.create_project(&title(&row), &row.gif, &row.font, &json)?;
        Ok((copy, json))
    }

    /// A project's summary and its JSON; 404 when there is no such project.
    pub fn project(&self, id: i64) -> ApiResult<(ProjectRow, String)> {
        self.meta.project(id)?.ok_or_else(|| ApiError::not_found(format!("no project {id}")))
    }

    /// The `limit` most recently saved projects, newest first.
    pub fn projects(&self, limit: usize) -> ApiResult<Vec<ProjectRow>> {
        self.meta.projects(limit)
    }

    /// The job queue's half of the metadata (crate::jobs).
    pub fn jobs(&self) -> &dyn Metadata {
        self.meta.as_ref()
    }

    /// Readiness: whether the database answers a query and the blob store a read, each
    /// as `Ok` or its error.
    pub fn check(&self) -> (ApiResult<()>, ApiResult<()>) {
        let db = self.meta.schema_version().map(|_| ());
        // A key that is never written (no content hashes to it, in practice): a read that
        // the store must answer with "not there".
        let blobs = self.blobs.get(&"0".repeat(64)).map(|_| ());
        (db, blobs)
    }

    /// Deletes a project; 404 when there is no such project.
    pub fn delete_project(&self, id: i64) -> ApiResult<()> {
        if self.meta.delete_project(id)? {
            Ok(())
        } else {
            Err(ApiError::not_found(format!("no project {id}")))
        }
    }
}

#[cfg(not(feature = "scale"))]
fn no_scale(url: &str) -> ApiError {
    ApiError::internal(format!(
        "{url}: this build of wakey has only SQLite and local files: it was built without the `scale` feature"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_hashes() {
        assert!(is_hash(&sha256_hex(b"x")));
        assert!(!is_hash("../../etc/passwd"));
        assert!(!is_hash(&"A".repeat(64)), "uppercase is not how we write them");
        assert_eq!(clean_name("../../a\u{0}b.gif"), "ab.gif");
        assert_eq!(clean_name("C:\\x\\y.gif"), "y.gif");
        assert_eq!(clean_name("\n"), "upload");
    }

    #[test]
    fn migrations_are_numbered_from_one_without_gaps() {
        for list in [SQLITE_MIGRATIONS, POSTGRES_MIGRATIONS] {
            for (i, m) in list.iter().enumerate() {
                assert_eq!(m.version, i as i64 + 1);
                assert!(!m.sql.trim().is_empty());
            }
        }
    }
}
