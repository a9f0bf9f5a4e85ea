//! Named files in the blob store's place, for `wakey batch --storage` (docs/scale.md): the
//! outputs under the names the job list gives them, and the batch's resume state. Unlike
//! uploads these are not content-addressed, so a key is a relative path, checked here.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

#[cfg(feature = "scale")]
use std::sync::Arc;

use super::StorageUrl;
use crate::error::{ApiError, ApiResult};

/// A folder (`file:///DIR`) or an S3 bucket and prefix (`s3://BUCKET/PREFIX`).
pub struct Objects {
    inner: Inner,
    shown: String,
}

enum Inner {
    Files(PathBuf),
    #[cfg(feature = "scale")]
    S3 {
        rt: Arc<super::runtime::Rt>,
        store: Arc<dyn object_store::ObjectStore>,
        prefix: String,
    },
}

/// Whether `key` is a relative path of plain parts (no empty, `.` or `..` part, no
/// backslash or control character), so that it stays inside the folder or the prefix.
pub fn is_key(key: &str) -> bool {
    !key.is_empty()
        && key.len() <= 1024
        && !key.chars().any(|c| c.is_control() || c == '\\')
        && key.split('/').all(|p| !p.is_empty() && p != "." && p != "..")
}

impl Objects {
    /// Opens the store the URL names; an S3 bucket is checked at once.
    pub fn open(url: &StorageUrl) -> ApiResult<Objects> {
        let shown = url.to_string();
        match url {
            StorageUrl::File(dir) => {
                std::fs::create_dir_all(dir)?;
                Ok(Objects { inner: Inner::Files(dir.clone()), shown })
            }
            #[cfg(feature = "scale")]
            StorageUrl::S3 { bucket, prefix } => {
                let rt = super::runtime::Rt::new()?;
                let (store, shown) = super::s3::connect(bucket, prefix, &rt)?;
                Ok(Objects { inner: Inner::S3 { rt, store, prefix: prefix.clone() }, shown })
            }
            #[cfg(not(feature = "scale"))]
            StorageUrl::S3 { .. } => Err(super::no_scale(&shown)),
        }
    }

    /// The URL, for messages.
    pub fn describe(&self) -> &str {
        &self.shown
    }

    fn check(&self, key: &str) -> ApiResult<()> {
        if is_key(key) {
            Ok(())
        } else {
            Err(ApiError::invalid(format!("'{key}' is not a relative path of plain parts (no '..', no empty part)")))
        }
    }

    /// Writes `bytes` at `key`, whole or not at all (a folder: a temporary file, synced and
    /// renamed; S3: one PUT).
    pub fn put(&self, key: &str, bytes: &[u8]) -> ApiResult<()> {
        self.check(key)?;
        match &self.inner {
            Inner::Files(dir) => {
                let path = dir.join(key);
                let parent = path.parent().unwrap_or(dir);
                std::fs::create_dir_all(parent)?;
                static SEQ: AtomicU64 = AtomicU64::new(0);
                let n = SEQ.fetch_add(1, Ordering::Relaxed);
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                let tmp = parent.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
                let written = (|| {
                    let mut f = std::fs::File::create(&tmp)?;
                    f.write_all(bytes)?;
                    f.sync_all()?;
                    std::fs::rename(&tmp, &path)
                })();
                if let Err(e) = written {
                    let _ = std::fs::remove_file(&tmp);
                    return Err(e.into());
                }
                Ok(())
            }
            #[cfg(feature = "scale")]
            Inner::S3 { rt, store, prefix } => {
                super::s3::put_at(rt, store, &self.shown, super::s3::key_in(prefix, key), bytes.to_vec())
            }
        }
    }

    /// The bytes at `key`, if there are any.
    pub fn get(&self, key: &str) -> ApiResult<Option<Vec<u8>>> {
        self.check(key)?;
        match &self.inner {
            Inner::Files(dir) => match std::fs::read(dir.join(key)) {
                Ok(b) => Ok(Some(b)),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
                Err(e) => Err(e.into()),
            },
            #[cfg(feature = "scale")]
            Inner::S3 { rt, store, prefix } => {
                super::s3::get_at(rt, store, &self.shown, super::s3::key_in(prefix, key))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_stay_inside() {
        assert!(is_key("out/a.gif"));
        for bad in ["", "/abs", "a//b", "../x", "a/./b", "a\\b", "a\nb", "a/"] {
            assert!(!is_key(bad), "{bad:?}");
        }
    }

    #[test]
    fn a_folder_store_writes_and_reads_by_key() {
        let dir = tempfile::tempdir().unwrap();
        let o = Objects::open(&StorageUrl::File(dir.path().join("out"))).unwrap();
        assert_eq!(o.get("a/b.gif").unwrap(), None);
        o.put("a/b.gif", b"GIF").unwrap();
        assert_eq!(o.get("a/b.gif").unwrap().as_deref(), Some(&b"GIF"[..]));
        assert!(o.put("../x", b"no").is_err());
        assert!(!dir.path().join("x").exists());
    }
}
