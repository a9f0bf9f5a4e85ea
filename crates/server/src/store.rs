//! Storage: an SQLite database (WAL, every write in a transaction) for metadata and
//! projects, and uploaded files named by their SHA-256, never by a client-given name.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

use rusqlite::{params, Connection, OptionalExtension};
use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::error::{ApiError, ApiResult};

/// What an upload is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Gif,
    Font,
    Svg,
}

impl Kind {
    fn as_str(self) -> &'static str {
        match self {
            Kind::Gif => "gif",
            Kind::Font => "font",
            Kind::Svg => "svg",
        }
    }
    fn parse(s: &str) -> Option<Kind> {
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
    /// SHA-256 of the bytes, lowercase hex: the only name the file has on disk.
    pub id: String,
    pub kind: Kind,
    /// The name the client gave, for display only (never a path).
    pub name: String,
    pub bytes: u64,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub frames: Option<u32>,
    pub family: Option<String>,
    pub created_at: i64,
}

/// A saved project's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectRow {
    pub id: i64,
    pub title: String,
    pub gif: String,
    pub font: String,
    pub created_at: i64,
    pub updated_at: i64,
}

pub struct Store {
    files: PathBuf,
    db: Mutex<Connection>,
}

pub fn now() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_millis() as i64).unwrap_or(0)
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Whether `id` is a content hash as this store writes them (64 lowercase hex digits),
/// so that it can never name anything outside the files folder.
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

impl Store {
    pub fn open(dir: &Path) -> ApiResult<Store> {
        let files = dir.join("files");
        fs::create_dir_all(&files)?;
        let conn = Connection::open(dir.join("wakey.sqlite3"))?;
        // WAL: readers never block the writer, and a killed process loses no committed
        // transaction. FULL sync makes every acknowledged save durable across power loss too.
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "FULL")?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        conn.execute_batch(
            "CREATE TABLE IF NOT EXISTS uploads (
                id TEXT PRIMARY KEY,
                kind TEXT NOT NULL,
                name TEXT NOT NULL,
                bytes INTEGER NOT NULL,
                width INTEGER, height INTEGER, frames INTEGER, family TEXT,
                created_at INTEGER NOT NULL
            );
            CREATE TABLE IF NOT EXISTS projects (
                id INTEGER PRIMARY KEY AUTOINCREMENT,
                title TEXT NOT NULL,
                gif TEXT NOT NULL,
                font TEXT NOT NULL,
                json TEXT NOT NULL,
                created_at INTEGER NOT NULL,
                updated_at INTEGER NOT NULL
            );
            CREATE INDEX IF NOT EXISTS uploads_recent ON uploads (kind, created_at);
            CREATE INDEX IF NOT EXISTS projects_recent ON projects (updated_at);",
        )?;
        Ok(Store { files, db: Mutex::new(conn) })
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        // A panic while holding the lock leaves SQLite consistent (transactions roll back).
        self.db.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn path_of(&self, id: &str) -> ApiResult<PathBuf> {
        if !is_hash(id) {
            return Err(ApiError::not_found("no such upload"));
        }
        Ok(self.files.join(id))
    }

    /// Writes the bytes under their hash (temporary file, then rename: never half
    /// written) and records or refreshes the metadata, which moves it to the top of
    /// the history.
    pub fn put_upload(&self, bytes: &[u8], mut meta: Upload) -> ApiResult<Upload> {
        let id = sha256_hex(bytes);
        let path = self.path_of(&id)?;
        if !path.exists() {
            let tmp = self.files.join(format!(".{id}.{}.tmp", std::process::id()));
            {
                let mut f = fs::File::create(&tmp)?;
                f.write_all(bytes)?;
                f.sync_all()?;
            }
            fs::rename(&tmp, &path)?;
        }
        meta.id = id;
        meta.bytes = bytes.len() as u64;
        meta.created_at = now();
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
        Ok(meta)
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

    pub fn upload(&self, id: &str) -> ApiResult<Upload> {
        if !is_hash(id) {
            return Err(ApiError::not_found("no such upload"));
        }
        self.conn()
            .query_row(
                "SELECT id, kind, name, bytes, width, height, frames, family, created_at FROM uploads WHERE id = ?1",
                [id],
                Self::row_to_upload,
            )
            .optional()?
            .ok_or_else(|| ApiError::not_found(format!("no upload {id}")))
    }

    /// The bytes of a recorded upload of the given kind.
    pub fn upload_bytes(&self, id: &str, kind: Kind) -> ApiResult<(Upload, Vec<u8>)> {
        let meta = self.upload(id)?;
        if meta.kind != kind {
            return Err(ApiError::invalid(format!("upload {id} is a {}, not a {}", meta.kind.as_str(), kind.as_str())));
        }
        let bytes = fs::read(self.path_of(id)?).map_err(|_| ApiError::not_found(format!("upload {id} is missing")))?;
        Ok((meta, bytes))
    }

    pub fn uploads(&self, kind: Option<Kind>, limit: usize) -> ApiResult<Vec<Upload>> {
        let conn = self.conn();
        let mut st = conn.prepare(
            "SELECT id, kind, name, bytes, width, height, frames, family, created_at FROM uploads
             WHERE (?1 IS NULL OR kind = ?1) ORDER BY created_at DESC LIMIT ?2",
        )?;
        let rows = st.query_map(params![kind.map(Kind::as_str), limit as i64], Self::row_to_upload)?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    pub fn create_project(&self, title: &str, gif: &str, font: &str, json: &str) -> ApiResult<ProjectRow> {
        let t = now();
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        tx.execute(
            "INSERT INTO projects (title, gif, font, json, created_at, updated_at) VALUES (?1, ?2, ?3, ?4, ?5, ?5)",
            params![title, gif, font, json, t],
        )?;
        let id = tx.last_insert_rowid();
        tx.commit()?;
        Ok(ProjectRow { id, title: title.into(), gif: gif.into(), font: font.into(), created_at: t, updated_at: t })
    }

    pub fn update_project(&self, id: i64, title: &str, gif: &str, font: &str, json: &str) -> ApiResult<ProjectRow> {
        let t = now();
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let n = tx.execute(
            "UPDATE projects SET title = ?2, gif = ?3, font = ?4, json = ?5, updated_at = ?6 WHERE id = ?1",
            params![id, title, gif, font, json, t],
        )?;
        if n == 0 {
            return Err(ApiError::not_found(format!("no project {id}")));
        }
        let created_at: i64 = tx.query_row("SELECT created_at FROM projects WHERE id = ?1", [id], |r| r.get(0))?;
        tx.commit()?;
        Ok(ProjectRow { id, title: title.into(), gif: gif.into(), font: font.into(), created_at, updated_at: t })
    }

    pub fn project(&self, id: i64) -> ApiResult<(ProjectRow, String)> {
        self.conn()
            .query_row(
                "SELECT id, title, gif, font, created_at, updated_at, json FROM projects WHERE id = ?1",
                [id],
                |r| {
                    Ok((
                        ProjectRow {
                            id: r.get(0)?,
                            title: r.get(1)?,
                            gif: r.get(2)?,
                            font: r.get(3)?,
                            created_at: r.get(4)?,
                            updated_at: r.get(5)?,
                        },
                        r.get(6)?,
                    ))
                },
            )
            .optional()?
            .ok_or_else(|| ApiError::not_found(format!("no project {id}")))
    }

    pub fn projects(&self, limit: usize) -> ApiResult<Vec<ProjectRow>> {
        let conn = self.conn();
        let mut st = conn.prepare(
            "SELECT id, title, gif, font, created_at, updated_at FROM projects ORDER BY updated_at DESC, id DESC LIMIT ?1",
        )?;
        let rows = st.query_map([limit as i64], |r| {
            Ok(ProjectRow {
                id: r.get(0)?,
                title: r.get(1)?,
                gif: r.get(2)?,
                font: r.get(3)?,
                created_at: r.get(4)?,
                updated_at: r.get(5)?,
            })
        })?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    pub fn delete_project(&self, id: i64) -> ApiResult<()> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let n = tx.execute("DELETE FROM projects WHERE id = ?1", [id])?;
        tx.commit()?;
        if n == 0 {
            return Err(ApiError::not_found(format!("no project {id}")));
        }
        Ok(())
    }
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
}
