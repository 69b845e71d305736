//! The persistent tier: tables in an object store shared by every replica.
//!
//! A local directory by default (a path or `file://` URL; nothing to set up), or an S3-compatible
//! bucket (`s3://bucket/prefix`). Entries live at `<prefix>/luts/<id>.glorylut`; they are
//! immutable and content-addressed, so whatever any replica wrote serves every replica and two
//! replicas writing the same id write the same bytes.
//!
//! **Writes are atomic.** An S3 PUT is all-or-nothing. `object_store`'s `LocalFileSystem::put`
//! (0.12, `local.rs`, `put_opts`) writes the bytes to a staging file `<path>#<n>` in the same
//! directory and then `rename`s it over `<path>`, which POSIX makes atomic; staging names are
//! skipped by its listings. A reader therefore sees the whole entry or none. (There is no fsync,
//! so after a power loss an entry may be torn: the checksum catches that, see below.)
//!
//! **Staging files left by a crash are removed.** A process killed between writing a staging file
//! and renaming it leaves `<id>.glorylut#<n>` behind (or a claim's, a manifest's or a plan's
//! staging file in `jobs/`, `families/`, `chunkplans/`), which nothing would ever read or remove.
//! [`Store::open`] removes those not written to for [`STAGING_MIN_AGE`] (a write in progress,
//! perhaps by another process sharing the directory, touches its file all the time), and
//! [`Store::remove_stale_staging`] is run again once that age has passed, for what a crash just
//! before the start left.
//!
//! **Reads are verified.** This module hands back bytes; [`crate::AppState::lookup`] decodes
//! them, and an entry that fails to decode (checksum mismatch, truncation, wrong id) is logged,
//! deleted and treated as a miss, so it is recomputed.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bytes::Bytes;
use glory_format::TableId;
use object_store::aws::AmazonS3Builder;
use object_store::local::LocalFileSystem;
use object_store::path::Path;
use object_store::{
    BackoffConfig, ClientOptions, ObjectMeta, ObjectStore, PutMode, PutOptions, PutPayload,
    RetryConfig,
};

/// Why the store could not be opened or used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("store URL {url:?}: {reason}")]
    BadUrl { url: String, reason: String },
    #[error("cannot create store directory {path}: {source}")]
    CreateDir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("store: {0}")]
    Backend(#[from] object_store::Error),
}

/// How long a staging file must have gone unwritten before it is taken for a crash's leftover.
pub const STAGING_MIN_AGE: Duration = Duration::from_secs(60);

/// Bytes of the probe write `/readyz` makes after a failed write: the size of a typical table
/// (41 wavelengths × 601 angles in f32 is about 56 KB), since a nearly full disk takes a few
/// bytes and refuses a table.
pub const PROBE_WRITE_BYTES: usize = 64 << 10;

/// The table store.
#[derive(Clone)]
pub struct Store {
    inner: Arc<dyn ObjectStore>,
    /// Prefix of every key, e.g. `tables/luts`.
    luts: Path,
    /// The directory of a local store (where staging files may be left), `None` for S3.
    local_dir: Option<PathBuf>,
    description: String,
    /// The error of the last write, until a write succeeds: `/readyz` reports it (a full disk
    /// fails writes while reads and the probe still work).
    write_error: Arc<Mutex<Option<String>>>,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.description)
    }
}

/// The environment variables, in order, that name an S3 endpoint.
pub const S3_ENDPOINT_VARS: [&str; 3] = ["GLORY_S3_ENDPOINT", "AWS_ENDPOINT_URL", "AWS_ENDPOINT"];

/// Retries of one S3 request. object_store's default (10 retries within 3 minutes) would hold
/// every lookup for minutes while the store is down; the service would rather answer from memory
/// or compute locally, so a request gives up after two quick retries.
fn s3_retry() -> RetryConfig {
    RetryConfig {
        backoff: BackoffConfig {
            init_backoff: Duration::from_millis(50),
            max_backoff: Duration::from_millis(500),
            base: 2.0,
        },
        max_retries: 2,
        retry_timeout: Duration::from_secs(5),
    }
}

/// Time limits of one S3 request: connecting (a dead host must not hang a lookup), and the whole
/// request (a table of tens of megabytes over a slow link still fits).
fn s3_client_options() -> ClientOptions {
    ClientOptions::new()
        .with_connect_timeout(Duration::from_secs(2))
        .with_timeout(Duration::from_secs(120))
}

impl Store {
    /// Opens the store at `url`: a directory path (created if missing), `file:///abs/path`, or
    /// `s3://bucket/prefix`.
    pub fn open(url: &str) -> Result<Store, StoreError> {
        let bad = |reason: &str| StoreError::BadUrl {
            url: url.to_string(),
            reason: reason.to_string(),
        };
        if let Some(rest) = url.strip_prefix("s3://") {
            let (bucket, prefix) = rest.split_once('/').unwrap_or((rest, ""));
            if bucket.is_empty() {
                return Err(bad("needs a bucket: s3://bucket/prefix"));
            }
            let mut b = AmazonS3Builder::from_env()
                .with_bucket_name(bucket)
                .with_retry(s3_retry())
                .with_client_options(s3_client_options());
            if let Some(endpoint) = S3_ENDPOINT_VARS
                .iter()
                .find_map(|v| std::env::var(v).ok().filter(|s| !s.is_empty()))
            {
                if endpoint.starts_with("http://") {
                    b = b.with_allow_http(true);
                }
                b = b.with_endpoint(endpoint);
            }
            let s3 = b.build()?;
            let luts = Path::parse(prefix.trim_matches('/'))
                .map_err(|e| bad(&e.to_string()))?
                .child("luts");
            return Ok(Store {
                inner: Arc::new(s3),
                luts,
                local_dir: None,
                description: format!("s3://{bucket}/{}", prefix.trim_matches('/')),
                write_error: Arc::default(),
            });
        }
        let dir = match url.strip_prefix("file://") {
            Some(p) if p.starts_with('/') => PathBuf::from(p),
            Some(_) => return Err(bad("a file:// URL needs an absolute path: file:///dir")),
            None if url.contains("://") => {
                return Err(bad(
                    "expected a directory, file:///dir or s3://bucket/prefix",
                ));
            }
            None => PathBuf::from(url),
        };
        if dir.as_os_str().is_empty() {
            return Err(bad("empty path"));
        }
        std::fs::create_dir_all(&dir).map_err(|source| StoreError::CreateDir {
            path: dir.clone(),
            source,
        })?;
        let fs = LocalFileSystem::new_with_prefix(&dir)?;
        let store = Store {
            inner: Arc::new(fs),
            luts: Path::from("luts"),
            local_dir: Some(dir.clone()),
            description: format!("file://{}", dir.display()),
            write_error: Arc::default(),
        };
        store.remove_stale_staging();
        Ok(store)
    }

    /// A store on any object_store backend, with entries under `<prefix>/luts/`; `description`
    /// names it in logs and on `/readyz`. (Tests wrap a backend to make its writes fail.)
    pub fn from_object_store(
        inner: Arc<dyn ObjectStore>,
        prefix: &str,
        description: impl Into<String>,
    ) -> Result<Store, StoreError> {
        let luts = Path::parse(prefix.trim_matches('/'))
            .map_err(|e| StoreError::BadUrl {
                url: prefix.to_string(),
                reason: e.to_string(),
            })?
            .child("luts");
        Ok(Store {
            inner,
            luts,
            local_dir: None,
            description: description.into(),
            write_error: Arc::default(),
        })
    }

    /// Removes the staging files of a local store (`<name>#<digits>`, object_store's names) under
    /// `luts/`, `probe/`, `families/`, `chunkplans/` and `jobs/<id>/` that have not been written to for [`STAGING_MIN_AGE`]; returns how
    /// many. Each is logged. Nothing to do for S3, whose writes leave nothing behind.
    pub fn remove_stale_staging(&self) -> usize {
        match &self.local_dir {
            Some(dir) => remove_staging(dir, STAGING_MIN_AGE),
            None => 0,
        }
    }

    /// Where the store is, for logs.
    pub fn describe(&self) -> &str {
        &self.description
    }

    /// The key of table `id`: `<prefix>/luts/<id>.glorylut`. Safe because a [`TableId`] is
    /// 64 hex digits and nothing else.
    pub fn key(&self, id: &TableId) -> Path {
        self.luts.child(format!("{id}.glorylut"))
    }

    /// The stored bytes of `id`, or `None` when there is no such entry.
    pub async fn get(&self, id: &TableId) -> Result<Option<Bytes>, StoreError> {
        match self.inner.get(&self.key(id)).await {
            Ok(r) => Ok(Some(r.bytes().await?)),
            Err(object_store::Error::NotFound { .. }) => Ok(None),
            Err(e) => Err(e.into()),
        }
    }

    /// Whether `id` is stored, without reading it.
    pub async fn exists(&self, id: &TableId) -> Result<bool, StoreError> {
        match self.inner.head(&self.key(id)).await {
            Ok(_) => Ok(true),
            Err(object_store::Error::NotFound { .. }) => Ok(false),
            Err(e) => Err(e.into()),
        }
    }

    /// Stores `bytes` as `id`, atomically (see the module docs).
    /// Records the outcome for [`Store::last_write_error`].
    pub async fn put(&self, id: &TableId, bytes: Bytes) -> Result<(), StoreError> {
        self.put_recorded(&self.key(id), bytes).await
    }

    async fn put_recorded(&self, key: &Path, bytes: Bytes) -> Result<(), StoreError> {
        let r = self.inner.put(key, PutPayload::from_bytes(bytes)).await;
        let mut last = self.write_error.lock().unwrap_or_else(|e| e.into_inner());
        match r {
            Ok(_) => {
                *last = None;
                Ok(())
            }
            Err(e) => {
                let e = StoreError::from(e);
                *last = Some(error_chain(&e));
                Err(e)
            }
        }
    }

    /// Checks that the store takes writes again: writes [`PROBE_WRITE_BYTES`] at
    /// `<prefix>/probe/write` (outside `luts/`), which clears [`Store::last_write_error`] when
    /// it succeeds. `/readyz` calls it only while the last write had failed.
    pub async fn check_write(&self) -> Result<(), StoreError> {
        let key = self.probe_dir();
        self.put_recorded(&key.child("write"), probe_bytes()).await
    }

    /// `<prefix>/probe`: the sibling of `<prefix>/luts`.
    fn probe_dir(&self) -> Path {
        self.sibling("probe")
    }

    /// `<prefix>/<name>`, beside `<prefix>/luts`.
    fn sibling(&self, name: &str) -> Path {
        let parts: Vec<_> = self.luts.parts().collect();
        let parent = &parts[..parts.len().saturating_sub(1)];
        Path::from_iter(parent.iter().cloned()).child(name)
    }

    /// `<prefix>/jobs/<id>`: the folder of table `id`'s job objects (its claims, see `claims.rs`).
    pub fn job_dir(&self, id: &TableId) -> Path {
        self.sibling("jobs").child(id.as_str())
    }

    /// `<prefix>/families/<id>.json`: a table family's manifest (`families.rs`), beside the
    /// tables, so that a listing of `luts/` holds tables only.
    pub fn family_key(&self, id: &TableId) -> Path {
        self.sibling("families").child(format!("{id}.json"))
    }

    /// `<prefix>/chunkplans`: the plans of tables split into wavelength chunks (`chunks.rs`).
    pub fn chunk_plans(&self) -> Path {
        self.sibling("chunkplans")
    }

    /// The objects directly under `dir`.
    pub async fn list(&self, dir: &Path) -> Result<Vec<ObjectMeta>, StoreError> {
        Ok(self.inner.list_with_delimiter(Some(dir)).await?.objects)
    }

    /// The first `n` tables stored after `after` (all when `None`), in id order, each with the
    /// length of its file. Listing walks every entry after `after` (object_store does not promise
    /// an order, so the smallest ids are kept as it goes: memory stays within `n`); nothing is
    /// read. Names under `luts/` that are not `<id>.glorylut` are skipped.
    pub async fn ids_after(
        &self,
        after: Option<&TableId>,
        n: usize,
    ) -> Result<Vec<(TableId, u64)>, StoreError> {
        use futures::TryStreamExt;
        let mut stream = match after {
            Some(a) => self.inner.list_with_offset(Some(&self.luts), &self.key(a)),
            None => self.inner.list(Some(&self.luts)),
        };
        let depth = self.luts.parts().count() + 1;
        let mut kept = std::collections::BTreeMap::new();
        while let Some(meta) = stream.try_next().await? {
            if meta.location.parts().count() != depth {
                continue;
            }
            let Some(id) = meta
                .location
                .filename()
                .and_then(|f| f.strip_suffix(".glorylut"))
                .and_then(|h| TableId::parse(h).ok())
            else {
                continue;
            };
            if after.is_some_and(|a| &id <= a) {
                continue;
            }
            kept.insert(id, meta.size);
            if kept.len() > n {
                kept.pop_last();
            }
        }
        Ok(kept.into_iter().collect())
    }

    /// Creates `key` holding `bytes` unless it exists: the store's atomic conditional create
    /// (`PutMode::Create`: `If-None-Match: *` on S3, a hard link on a local directory). `false`
    /// when it existed; of any number of racing creates, exactly one returns `true` on a store
    /// that honours it ([`Store::conditional_create_honoured`]).
    pub async fn create(&self, key: &Path, bytes: Bytes) -> Result<bool, StoreError> {
        let opts = PutOptions {
            mode: PutMode::Create,
            ..PutOptions::default()
        };
        match self
            .inner
            .put_opts(key, PutPayload::from_bytes(bytes), opts)
            .await
        {
            Ok(_) => Ok(true),
            Err(object_store::Error::AlreadyExists { .. }) => Ok(false),
            Err(e) => Err(e.into()),
        }
    }

    /// Writes `key` (atomically, replacing what was there).
    pub async fn overwrite(&self, key: &Path, bytes: Bytes) -> Result<(), StoreError> {
        self.inner
            .put(key, PutPayload::from_bytes(bytes))
            .await
            .map(|_| ())
            .map_err(Into::into)
    }

    /// The bytes at `key`, `None` when absent.
    pub async fn read(&self, key: &Path) -> Result<Option<Bytes>, StoreError> {
        match self.inner.get(key).await {
            Ok(r) => Ok(Some(r.bytes().await?)),
            Err(object_store::Error::NotFound { .. }) => Ok(None),
            Err(e) => Err(e.into()),
        }
    }

    /// Removes `key`; removing what is not there is not an error.
    pub async fn remove(&self, key: &Path) -> Result<(), StoreError> {
        match self.inner.delete(key).await {
            Ok(()) | Err(object_store::Error::NotFound { .. }) => Ok(()),
            Err(e) => Err(e.into()),
        }
    }

    /// Whether the store honours [`Store::create`]: creates a fresh probe object twice under
    /// `<prefix>/probe/`, and the second must be refused. `false` when the backend does not
    /// implement conditional writes or lets the second one through; then claims cannot exclude
    /// each other and two replicas may compute the same table (the bytes are the same, so nothing
    /// wrong is served; see deploy/README.md).
    pub async fn conditional_create_honoured(&self) -> Result<bool, StoreError> {
        let key = self
            .probe_dir()
            .child(format!("create-{}", uuid::Uuid::new_v4()));
        let first = match self.create(&key, Bytes::from_static(b"1")).await {
            Ok(c) => c,
            Err(StoreError::Backend(object_store::Error::NotImplemented)) => return Ok(false),
            Err(e) => return Err(e),
        };
        let second = self.create(&key, Bytes::from_static(b"2")).await;
        let _ = self.remove(&key).await;
        Ok(first && !second?)
    }

    /// The error of the last write when it failed and no write has succeeded since.
    pub fn last_write_error(&self) -> Option<String> {
        self.write_error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Removes `id`; removing what is not there is not an error.
    pub async fn delete(&self, id: &TableId) -> Result<(), StoreError> {
        match self.inner.delete(&self.key(id)).await {
            Ok(()) | Err(object_store::Error::NotFound { .. }) => Ok(()),
            Err(e) => Err(e.into()),
        }
    }

    /// Checks that the store answers: a HEAD of a key that never exists must say "not found".
    pub async fn check(&self) -> Result<(), StoreError> {
        match self.inner.head(&self.luts.child("readyz-probe")).await {
            Ok(_) | Err(object_store::Error::NotFound { .. }) => Ok(()),
            Err(e) => Err(e.into()),
        }
    }
}

/// The probe write's bytes: pseudo-random, so that a compressing filesystem cannot store them in
/// less room than a table (whose body is compressed already).
fn probe_bytes() -> Bytes {
    static BYTES: std::sync::OnceLock<Bytes> = std::sync::OnceLock::new();
    BYTES
        .get_or_init(|| {
            // xorshift64: any fixed, incompressible-looking sequence will do.
            let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
            let mut v = Vec::with_capacity(PROBE_WRITE_BYTES);
            while v.len() < PROBE_WRITE_BYTES {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                v.extend_from_slice(&x.to_le_bytes());
            }
            v.truncate(PROBE_WRITE_BYTES);
            Bytes::from(v)
        })
        .clone()
}

/// Whether `name` is one of object_store's staging names: `<name>#<digits>`.
fn is_staging_name(name: &str) -> bool {
    name.rsplit_once('#').is_some_and(|(base, n)| {
        !base.is_empty() && !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit())
    })
}

/// Removes the staging files under `dir/luts` and `dir/probe` unmodified for `min_age`.
fn remove_staging(dir: &std::path::Path, min_age: Duration) -> usize {
    // The folders a replica writes into: the tables, the write probe, the families' manifests,
    // the chunk plans, and each table's job folder under `jobs/`.
    let mut folders: Vec<PathBuf> = ["luts", "probe", "families", "chunkplans"]
        .iter()
        .map(|sub| dir.join(sub))
        .collect();
    if let Ok(jobs) = std::fs::read_dir(dir.join("jobs")) {
        folders.extend(
            jobs.filter_map(Result::ok)
                .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
                .map(|e| e.path()),
        );
    }
    let mut removed = 0;
    for folder in folders {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.filter_map(Result::ok) {
            if !entry.file_name().to_str().is_some_and(is_staging_name) {
                continue;
            }
            let stale = entry
                .metadata()
                .ok()
                .filter(|m| m.is_file())
                .and_then(|m| m.modified().ok())
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age >= min_age);
            if !stale {
                continue;
            }
            match std::fs::remove_file(entry.path()) {
                Ok(()) => {
                    removed += 1;
                    tracing::warn!(file = %entry.path().display(), "removed a staging file left by an interrupted write");
                }
                Err(e) => {
                    tracing::error!(file = %entry.path().display(), error = %e, "could not remove a staging file");
                }
            }
        }
    }
    removed
}

/// `e` and its sources, `: `-separated, so that the root cause (`No space left on device`,
/// `Connection refused`) shows in logs and on `/readyz`.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        let m = c.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        src = c.source();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a/b");
        let s = Store::open(p.to_str().unwrap()).unwrap();
        assert!(p.is_dir());
        let id = TableId::parse(&"0".repeat(64)).unwrap();
        assert_eq!(
            s.key(&id).as_ref(),
            format!("luts/{}.glorylut", "0".repeat(64))
        );
        let url = format!("file://{}", dir.path().join("c").display());
        assert!(Store::open(&url).is_ok());
        assert!(Store::open("file://relative").is_err());
        assert!(Store::open("gs://bucket").is_err());
        assert!(Store::open("s3:///prefix").is_err());
        assert!(Store::open("").is_err());
    }

    #[test]
    fn staging_names_and_their_removal() {
        assert!(is_staging_name(&format!("{}.glorylut#1", "a".repeat(64))));
        assert!(is_staging_name("write#12"));
        for name in ["x.glorylut", "x.glorylut#", "x#1a", "#1", "x.glorylut#-1"] {
            assert!(!is_staging_name(name), "{name}");
        }
        let dir = tempfile::tempdir().unwrap();
        let luts = dir.path().join("luts");
        std::fs::create_dir_all(&luts).unwrap();
        std::fs::write(luts.join("a.glorylut#1"), b"partial").unwrap();
        std::fs::write(luts.join("a.glorylut"), b"whole").unwrap();
        // Written just now: a write in progress for all a sweep can tell.
        assert_eq!(remove_staging(dir.path(), STAGING_MIN_AGE), 0);
        assert_eq!(remove_staging(dir.path(), Duration::ZERO), 1);
        assert!(!luts.join("a.glorylut#1").exists());
        assert!(luts.join("a.glorylut").exists());
        assert_eq!(probe_bytes().len(), PROBE_WRITE_BYTES);
    }

    #[tokio::test]
    async fn put_get_delete() {
        let dir = tempfile::tempdir().unwrap();
        let s = Store::open(dir.path().to_str().unwrap()).unwrap();
        let id = TableId::parse(&"ab".repeat(32)).unwrap();
        assert_eq!(s.get(&id).await.unwrap(), None);
        assert!(!s.exists(&id).await.unwrap());
        s.put(&id, Bytes::from_static(b"hello")).await.unwrap();
        assert_eq!(
            s.get(&id).await.unwrap().unwrap(),
            Bytes::from_static(b"hello")
        );
        assert!(s.exists(&id).await.unwrap());
        s.check().await.unwrap();
        s.delete(&id).await.unwrap();
        s.delete(&id).await.unwrap();
        assert_eq!(s.get(&id).await.unwrap(), None);
    }
}
