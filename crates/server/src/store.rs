//! Storage: an SQLite database (WAL, every write in a transaction) for metadata and
//! projects, and uploaded files named by their SHA-256, never by a client-given name.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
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
    /// A driving GIF.
    Gif,
    /// A font file.
    Font,
    /// An SVG drawing to animate instead of text.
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

/// The database and the folder of uploaded files, shared by all handlers.
pub struct Store {
    files: PathBuf,
    db: Mutex<Connection>,
}

/// Temporary files are only ever renamed into place, so any left at start-up are from a
/// process that died mid-write (`kill -9`, power cut): never referenced, safe to delete.
fn remove_temporary_files(files: &Path) {
    let Ok(entries) = fs::read_dir(files) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.ends_with(".tmp") {
            let _ = fs::remove_file(e.path());
        }
    }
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
    /// Opens or creates the store in `dir` (`wakey.sqlite3` and `files/`), removing
    /// temporary files a killed process left behind.
    pub fn open(dir: &Path) -> ApiResult<Store> {
        let files = dir.join("files");
        fs::create_dir_all(&files)?;
        remove_temporary_files(&files);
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
            // A name of its own per write: two uploads of the same bytes at once must not
            // write into one temporary file (the first rename would publish the second's
            // half-written bytes).
            static SEQ: AtomicU64 = AtomicU64::new(0);
            let n = SEQ.fetch_add(1, Ordering::Relaxed);
            let tmp = self.files.join(format!(".{id}.{}.{n}.tmp", std::process::id()));
            let written = (|| {
                let mut f = fs::File::create(&tmp)?;
                f.write_all(bytes)?;
                f.sync_all()?;
                fs::rename(&tmp, &path)?;
                // The rename itself survives a power cut only once the folder is synced.
                fs::File::open(&self.files)?.sync_all()
            })();
            if let Err(e) = written {
                let _ = fs::remove_file(&tmp);
                return Err(e.into());
            }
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

    /// An upload's metadata; 404 when no upload has that id.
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

    /// The `limit` most recent uploads, of one kind or all, newest first.
    pub fn uploads(&self, kind: Option<Kind>, limit: usize) -> ApiResult<Vec<Upload>> {
        let conn = self.conn();
        let mut st = conn.prepare(
            "SELECT id, kind, name, bytes, width, height, frames, family, created_at FROM uploads
             WHERE (?1 IS NULL OR kind = ?1) ORDER BY created_at DESC LIMIT ?2",
        )?;
        let rows = st.query_map(params![kind.map(Kind::as_str), limit as i64], Self::row_to_upload)?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// Saves a new project (its JSON as given) and returns its summary.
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

    /// Replaces a project's title, inputs and JSON; 404 when there is no such project.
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

    /// A project's summary and its JSON; 404 when there is no such project.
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

    /// The `limit` most recently saved projects, newest first.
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

    /// Deletes a project; 404 when there is no such project.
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
}
