//! `wakey serve`: the authoring web app and its API in one process.

#[cfg(feature = "serve")]
use std::path::PathBuf;

use crate::args::ServeArgs;
#[cfg(feature = "serve")]
use anyhow::Context;
use anyhow::Result;

#[cfg(feature = "serve")]
fn timeout(secs: f64) -> Result<Option<std::time::Duration>> {
    if !(secs.is_finite() && (0.0..=1e9).contains(&secs)) {
        return Err(
            crate::limits::Usage(format!("--timeout must be a number of seconds, 0 or more, not {secs}")).into()
        );
    }
    Ok((secs > 0.0).then(|| std::time::Duration::from_secs_f64(secs)))
}

#[cfg(feature = "serve")]
fn default_data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("wakey");
    }
    match std::env::var_os("HOME") {
        Some(h) => PathBuf::from(h).join(".local/share/wakey"),
        None => PathBuf::from("wakey-data"),
    }
}

/// Without the `serve` feature the command is still listed, and says what is missing.
#[cfg(not(feature = "serve"))]
pub fn serve(_: ServeArgs) -> Result<()> {
    Err(crate::limits::Usage(
        "this build of wakey has no server: it was built without the `serve` feature (see `wakey --version`)".into(),
    )
    .into())
}

/// `--job-lease SECS`: a positive, finite number of seconds.
#[cfg(feature = "serve")]
fn lease(secs: f64) -> Result<std::time::Duration> {
    if !(secs.is_finite() && (1.0..=86_400.0).contains(&secs)) {
        return Err(crate::limits::Usage(format!("--job-lease must be from 1 to 86400 seconds, got {secs}")).into());
    }
    Ok(std::time::Duration::from_secs_f64(secs))
}

#[cfg(feature = "serve")]
pub fn serve(a: ServeArgs) -> Result<()> {
    let defaults = wakey_server::Config::default();
    let data_dir = a.data_dir.unwrap_or_else(default_data_dir);
    std::fs::create_dir_all(&data_dir)
        .with_context(|| format!("cannot create the data folder {}", data_dir.display()))?;
    let env = |k: &str| std::env::var(k).ok();
    let database = wakey_server::store::choose_database(
        a.database.as_deref(),
        a.database_file.as_deref(),
        env(wakey_server::store::DATABASE_ENV).as_deref(),
    )
    .map_err(crate::limits::Usage)?;
    let storage =
        wakey_server::store::choose_storage(a.storage.as_deref(), env(wakey_server::store::STORAGE_ENV).as_deref())
            .map_err(crate::limits::Usage)?;
    let workers = a.workers.unwrap_or(defaults.workers).max(1);
    let config = wakey_server::Config {
        host: a.host,
        port: a.port,
        data_dir,
        database,
        storage,
        workers,
        queue: a.queue,
        limits: wakey_server::Limits {
            max_upload_bytes: a.max_upload_mb.max(1) << 20,
            max_dimension: a.max_dimension,
            max_frames: a.max_frames,
            max_total_pixels: a.max_megapixels.map_or(a.max_pixels, |m| m.saturating_mul(1_000_000)),
            max_text_chars: a.max_text,
            timeout: timeout(a.timeout)?,
            ..defaults.limits
        },
        allow_origins: a.allow_origin,
        allow_hosts: a.allow_host,
        fomm_weights: a.fomm_weights,
        job_workers: a.job_workers.unwrap_or(workers),
        job_lease: lease(a.job_lease)?,
        max_queued_jobs: a.max_queued_jobs,
    };
    wakey_server::serve(config).context("the server stopped")
}
