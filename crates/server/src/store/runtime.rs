//! The PostgreSQL and S3 clients are async; the store's callers are blocking threads
//! (the handlers' `spawn_blocking` and the job pool). A small runtime of the store's own
//! runs the clients, and [`Rt::block`] waits for one result on the calling thread, so it
//! works from any thread, inside another runtime's blocking pool or outside any runtime.

use std::future::Future;
use std::sync::Arc;
use std::time::Duration;

use crate::error::{ApiError, ApiResult};

/// Longest one storage call may take before its caller gets an error.
pub(crate) const CALL_TIMEOUT: Duration = Duration::from_secs(60);

pub(crate) struct Rt(Option<tokio::runtime::Runtime>);

impl Rt {
    pub(crate) fn new() -> ApiResult<Arc<Rt>> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("wakey-store")
            .enable_all()
            .build()?;
        Ok(Arc::new(Rt(Some(rt))))
    }

    /// Runs `f` on the store's runtime and waits for it, at most [`CALL_TIMEOUT`].
    pub(crate) fn block<F>(&self, what: &str, f: F) -> ApiResult<F::Output>
    where
        F: Future + Send + 'static,
        F::Output: Send + 'static,
    {
        let rt = self.0.as_ref().ok_or_else(|| ApiError::internal("the storage runtime stopped"))?;
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        rt.spawn(async move {
            let _ = tx.send(tokio::time::timeout(CALL_TIMEOUT, f).await);
        });
        match rx.recv() {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(_)) => Err(ApiError::internal(format!("{what} did not answer within {} s", CALL_TIMEOUT.as_secs()))),
            Err(_) => Err(ApiError::internal("the storage runtime stopped")),
        }
    }
}

impl Drop for Rt {
    /// Dropping a runtime blocks, which panics inside another runtime (a test's, or the
    /// server's while it shuts down): let its threads go in the background instead.
    fn drop(&mut self) {
        if let Some(rt) = self.0.take() {
            rt.shutdown_background();
        }
    }
}
