//! Blobs in an S3 bucket (`--storage s3://bucket/prefix`): AWS or any S3-compatible
//! server, through the `object_store` crate. Keys are `PREFIX/SHA256`; a PUT is atomic in
//! S3, so a reader never sees half an upload.

use std::sync::{Arc, Once};
use std::time::Duration;

use object_store::aws::AmazonS3Builder;
use object_store::path::Path as Key;
use object_store::{ClientOptions, GetOptions, ObjectStore, PutOptions, PutPayload, RetryConfig};

use super::runtime::Rt;
use super::{is_hash, Blobs};
use crate::error::{ApiError, ApiResult};

/// Uploaded files in an S3 bucket.
pub struct S3Blobs {
    rt: Arc<Rt>,
    store: Arc<dyn ObjectStore>,
    prefix: String,
    shown: String,
}

fn s3_err(shown: &str, e: object_store::Error) -> ApiError {
    ApiError::internal(format!("storage {shown}: {e}"))
}

/// The endpoint from the environment, as object_store reads it (`AWS_ENDPOINT_URL` or
/// `AWS_ENDPOINT`), to allow plain HTTP for a local server.
fn endpoint_from_env() -> Option<String> {
    ["AWS_ENDPOINT_URL", "AWS_ENDPOINT", "AWS_ENDPOINT_URL_S3"].iter().find_map(|k| std::env::var(k).ok())
}

/// Connects with the credentials, region and endpoint of the environment and checks that
/// the bucket answers; the store and its URL for messages.
pub(crate) fn connect(bucket: &str, prefix: &str, rt: &Rt) -> ApiResult<(Arc<dyn ObjectStore>, String)> {
    static TLS: Once = Once::new();
    TLS.call_once(|| {
        // reqwest is built without a crypto provider of its own; ring is the one. rustls
        // deprecates it for lacking post-quantum key exchange, which only aws-lc-rs (a C
        // library built with cmake) has: a choice for build time, said in docs/scale.md.
        #[allow(deprecated, reason = "ring's provider, chosen for build time (docs/scale.md)")]
        let _ = rustls::crypto::ring::default_provider().install_default();
    });
    let shown = if prefix.is_empty() { format!("s3://{bucket}") } else { format!("s3://{bucket}/{prefix}") };
    let http = endpoint_from_env().is_some_and(|e| e.starts_with("http://"));
    let store: Arc<dyn ObjectStore> = Arc::new(
        AmazonS3Builder::from_env()
            .with_bucket_name(bucket)
            .with_client_options(
                ClientOptions::new()
                    .with_timeout(Duration::from_secs(30))
                    .with_connect_timeout(Duration::from_secs(5))
                    .with_allow_http(http),
            )
            .with_retry(RetryConfig { max_retries: 3, retry_timeout: Duration::from_secs(20), ..Default::default() })
            .build()
            .map_err(|e| s3_err(&shown, e))?,
    );
    // A missing bucket or wrong credentials fail here, at start-up, not at the first upload.
    // A listing, not a HEAD: a HEAD's 404 does not tell a missing bucket from a missing key.
    let probe = key_in(prefix, ".wakey-probe");
    let st = store.clone();
    match rt.block("the object store", async move { st.list_with_delimiter(Some(&probe)).await })? {
        Ok(_) => Ok((store, shown)),
        Err(e) => Err(s3_err(&shown, e)),
    }
}

/// `PREFIX/name`, or `name` without a prefix.
pub(crate) fn key_in(prefix: &str, name: &str) -> Key {
    if prefix.is_empty() {
        Key::from(name)
    } else {
        Key::from(format!("{prefix}/{name}"))
    }
}

/// Writes `bytes` at `key` (atomic in S3).
pub(crate) fn put_at(rt: &Rt, store: &Arc<dyn ObjectStore>, shown: &str, key: Key, bytes: Vec<u8>) -> ApiResult<()> {
    let store = store.clone();
    rt.block(
        "the object store",
        async move { store.put_opts(&key, PutPayload::from(bytes), PutOptions::default()).await },
    )?
    .map(|_| ())
    .map_err(|e| s3_err(shown, e))
}

/// The bytes at `key`, if any.
pub(crate) fn get_at(rt: &Rt, store: &Arc<dyn ObjectStore>, shown: &str, key: Key) -> ApiResult<Option<Vec<u8>>> {
    let store = store.clone();
    rt.block("the object store", async move {
        match store.get_opts(&key, GetOptions::default()).await {
            Ok(r) => r.bytes().await.map(|b| Some(b.to_vec())),
            Err(object_store::Error::NotFound { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    })?
    .map_err(|e| s3_err(shown, e))
}

impl S3Blobs {
    /// Connects with the credentials, region and endpoint of the environment
    /// (`AWS_ACCESS_KEY_ID`, `AWS_SECRET_ACCESS_KEY`, `AWS_REGION`, `AWS_ENDPOINT_URL`) and
    /// checks that the bucket answers.
    pub(crate) fn open(bucket: &str, prefix: &str, rt: Arc<Rt>) -> ApiResult<S3Blobs> {
        let (store, shown) = connect(bucket, prefix, &rt)?;
        Ok(S3Blobs { rt, store, prefix: prefix.to_string(), shown })
    }

    fn key(&self, name: &str) -> Key {
        key_in(&self.prefix, name)
    }

    fn key_of(&self, id: &str) -> ApiResult<Key> {
        if !is_hash(id) {
            return Err(ApiError::not_found("no such upload"));
        }
        Ok(self.key(id))
    }
}

impl Blobs for S3Blobs {
    fn put(&self, id: &str, bytes: &[u8]) -> ApiResult<()> {
        let key = self.key_of(id)?;
        let store = self.store.clone();
        let payload = PutPayload::from(bytes.to_vec());
        self.rt
            .block("the object store", async move {
                match store.get_opts(&key, GetOptions::new().with_head(true)).await {
                    // Content-addressed: the same key holds the same bytes.
                    Ok(_) => Ok(()),
                    Err(object_store::Error::NotFound { .. }) => {
                        store.put_opts(&key, payload, PutOptions::default()).await.map(|_| ())
                    }
                    Err(e) => Err(e),
                }
            })?
            .map_err(|e| s3_err(&self.shown, e))
    }

    fn get(&self, id: &str) -> ApiResult<Option<Vec<u8>>> {
        let key = self.key_of(id)?;
        let store = self.store.clone();
        self.rt
            .block("the object store", async move {
                match store.get_opts(&key, GetOptions::default()).await {
                    Ok(r) => r.bytes().await.map(|b| Some(b.to_vec())),
                    Err(object_store::Error::NotFound { .. }) => Ok(None),
                    Err(e) => Err(e),
                }
            })?
            .map_err(|e| s3_err(&self.shown, e))
    }
}
