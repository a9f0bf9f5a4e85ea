//! File input and output for the CLI: bounded reads and atomic writes.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{bail, Context, Result};

use crate::limits::TooLarge;

/// Inputs larger than this are refused before they are read.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Reads a file the user named, refusing huge files and saying which file failed.
pub fn read_input(path: &Path, what: &str) -> Result<Vec<u8>> {
    let meta = fs::metadata(path).with_context(|| format!("cannot read the {what} '{}'", path.display()))?;
    if meta.is_dir() {
        bail!("the {what} '{}' is a folder, not a file", path.display());
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(TooLarge(format!(
            "the {what} '{}' is {} MB; the limit for input files is {} MB",
            path.display(),
            meta.len() / (1024 * 1024),
            MAX_INPUT_BYTES / (1024 * 1024)
        ))
        .into());
    }
    fs::read(path).with_context(|| format!("cannot read the {what} '{}'", path.display()))
}

/// Writes through a temporary file in the same folder and renames it into place, so a
/// failure never leaves a half-written output behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!("the folder '{}' for the output does not exist", dir.display());
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("output");
    // Unique per process and call: `wakey batch` writes from several threads.
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let seq = SEQ.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}-{seq}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write '{}'", path.display()));
    }
    Ok(path.to_path_buf())
}
