//! Blobs in a local folder: one file per upload, named by its SHA-256.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::{is_hash, Blobs};
use crate::error::{ApiError, ApiResult};

/// Uploaded files in a folder (the data folder's `files/`, or `--storage file:///DIR`).
pub struct LocalFiles {
    dir: PathBuf,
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

impl LocalFiles {
    /// Opens (creating it) the folder, removing temporary files a killed process left.
    pub fn open(dir: &Path) -> ApiResult<LocalFiles> {
        fs::create_dir_all(dir)?;
        remove_temporary_files(dir);
        Ok(LocalFiles { dir: dir.to_path_buf() })
    }

    fn path_of(&self, id: &str) -> ApiResult<PathBuf> {
        if !is_hash(id) {
            return Err(ApiError::not_found("no such upload"));
        }
        Ok(self.dir.join(id))
    }
}

impl Blobs for LocalFiles {
    /// A temporary file, then a rename: never half written.
    fn put(&self, id: &str, bytes: &[u8]) -> ApiResult<()> {
        let path = self.path_of(id)?;
        if path.exists() {
            return Ok(());
        }
        // A name of its own per write: two uploads of the same bytes at once must not write
        // into one temporary file (the first rename would publish the second's half-written
        // bytes).
        static SEQ: AtomicU64 = AtomicU64::new(0);
        let n = SEQ.fetch_add(1, Ordering::Relaxed);
        let tmp = self.dir.join(format!(".{id}.{}.{n}.tmp", std::process::id()));
        let written = (|| {
            let mut f = fs::File::create(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()?;
            fs::rename(&tmp, &path)?;
            // The rename itself survives a power cut only once the folder is synced.
            fs::File::open(&self.dir)?.sync_all()
        })();
        if let Err(e) = written {
            let _ = fs::remove_file(&tmp);
            return Err(e.into());
        }
        Ok(())
    }

    fn get(&self, id: &str) -> ApiResult<Option<Vec<u8>>> {
        match fs::read(self.path_of(id)?) {
            Ok(b) => Ok(Some(b)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e.into()),
        }
    }
}
