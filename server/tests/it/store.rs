//! The persistent tier: shared across restarts, corruption detected and repaired, atomic writes.

use std::sync::Arc;

use crate::support::{TestServer, problem, small_body};
use bytes::Bytes;
use glory_format::{EncodeOptions, Precision, TableId, decode, encode, synthetic};
use glory_server::Store;

const ZERO_DELAY: f64 = 1e-12;

fn entry_path(dir: &std::path::Path, id: &str) -> std::path::PathBuf {
    dir.join("luts").join(format!("{id}.glorylut"))
}

fn no_staging_files(dir: &std::path::Path) {
    for e in std::fs::read_dir(dir.join("luts")).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(
            name.ends_with(".glorylut") && !name.contains('#'),
            "unexpected file {name} under luts/"
        );
    }
}

#[tokio::test]
async fn a_restarted_server_serves_from_the_store_without_computing() {
    let dir = tempfile::tempdir().unwrap();
    let a = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = a.post(&small_body(), None).await;
    assert_eq!(r.status(), 200);
    let id = crate::support::etag_id(&r);
    let bytes = r.bytes().await.unwrap();
    assert_eq!(a.metric("glory_tables_computed_total").await, 1.0);
    a.stop().await;
    assert_eq!(std::fs::read(entry_path(dir.path(), &id)).unwrap(), bytes);
    no_staging_files(dir.path());

    let b = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = b.post(&small_body(), None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), bytes);
    let r = b
        .client
        .get(b.url(&format!("/v1/luts/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.bytes().await.unwrap(), bytes);
    let m = b.metrics().await;
    assert_eq!(
        crate::support::metric(&m, "glory_tables_computed_total"),
        0.0,
        "{m}"
    );
    assert_eq!(
        crate::support::metric(&m, "glory_cache_hits_total{tier=\"store\"}"),
        1.0,
        "{m}"
    );
    assert_eq!(
        crate::support::metric(&m, "glory_cache_hits_total{tier=\"memory\"}"),
        1.0,
        "{m}"
    );
    b.stop().await;
}

#[tokio::test]
async fn a_corrupt_entry_is_detected_removed_and_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let a = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = a.post(&small_body(), None).await;
    let id = crate::support::etag_id(&r);
    let good = r.bytes().await.unwrap();
    a.stop().await;

    // Flip one byte in the middle of the body.
    let path = entry_path(dir.path(), &id);
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();

    let b = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    // A GET finds it corrupt: removed, and 404 (GET never computes).
    let r = b
        .client
        .get(b.url(&format!("/v1/luts/{id}")))
        .send()
        .await
        .unwrap();
    problem(r, 404).await;
    assert!(!path.exists(), "the corrupt entry was removed");
    assert_eq!(b.metric("glory_store_corrupt_entries_total").await, 1.0);

    // A POST recomputes and stores it again.
    let r = b.post(&small_body(), None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), good);
    assert_eq!(b.metric("glory_tables_computed_total").await, 1.0);
    assert_eq!(std::fs::read(&path).unwrap(), good);
    b.stop().await;

    // Truncation is caught the same way, on the POST path too.
    std::fs::write(&path, &good[..good.len() - 7]).unwrap();
    let c = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = c.post(&small_body(), None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), good);
    let m = c.metrics().await;
    assert_eq!(
        crate::support::metric(&m, "glory_store_corrupt_entries_total"),
        1.0
    );
    assert_eq!(
        crate::support::metric(&m, "glory_tables_computed_total"),
        1.0
    );
    c.stop().await;
    assert_eq!(std::fs::read(&path).unwrap(), good);
    no_staging_files(dir.path());
}

#[tokio::test]
async fn an_entry_holding_another_table_is_corrupt() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path().to_str().unwrap()).unwrap();
    let other = synthetic::table(3, 4, Precision::F32);
    let bytes = encode(&other, &EncodeOptions::default()).unwrap();
    let id = TableId::parse(&"1".repeat(64)).unwrap();
    store.put(&id, Bytes::from(bytes)).await.unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = s
        .client
        .get(s.url(&format!("/v1/luts/{id}")))
        .send()
        .await
        .unwrap();
    problem(r, 404).await;
    assert_eq!(s.metric("glory_store_corrupt_entries_total").await, 1.0);
    assert!(!entry_path(dir.path(), id.as_str()).exists());
    s.stop().await;
}

#[tokio::test]
async fn readers_never_see_a_partial_entry() {
    let dir = tempfile::tempdir().unwrap();
    let store = Arc::new(Store::open(dir.path().to_str().unwrap()).unwrap());
    // A table of a few hundred kB, written over and over while readers read.
    let table = synthetic::table(64, 1801, Precision::F64);
    let bytes = Bytes::from(encode(&table, &EncodeOptions::default()).unwrap());
    let id = table.id.clone();
    let path = entry_path(dir.path(), id.as_str());
    // Once an entry exists, overwriting it replaces it whole: a reader sees old or new bytes,
    // never a missing, short or mixed file.
    store.put(&id, bytes.clone()).await.unwrap();
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let (bytes, path, done) = (bytes.clone(), path.clone(), done.clone());
        tokio::task::spawn_blocking(move || {
            let mut reads = 0;
            while !done.load(std::sync::atomic::Ordering::Relaxed) && reads < 1_000_000 {
                let b = std::fs::read(&path).expect("the entry is always there");
                assert_eq!(b.len(), bytes.len(), "a partial entry was visible");
                assert!(b == bytes);
                reads += 1;
            }
            reads
        })
    };
    for _ in 0..40 {
        store.put(&id, bytes.clone()).await.unwrap();
    }
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let reads = reader.await.unwrap();
    assert!(reads > 0);
    assert!(decode(&std::fs::read(&path).unwrap()).is_ok());
    no_staging_files(dir.path());
}

/// A crash between writing a staging file and renaming it leaves `<id>.glorylut#<n>` behind; the
/// next start removes what no write in progress could still own.
#[tokio::test]
async fn staging_files_left_by_an_interrupted_write_are_removed_at_start() {
    let dir = tempfile::tempdir().unwrap();
    let luts = dir.path().join("luts");
    let probe = dir.path().join("probe");
    std::fs::create_dir_all(&luts).unwrap();
    std::fs::create_dir_all(&probe).unwrap();
    let id = "ab".repeat(32);
    let hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    let plant = |path: std::path::PathBuf, old: bool| {
        std::fs::write(&path, b"half a table").unwrap();
        if old {
            std::fs::File::options()
                .write(true)
                .open(&path)
                .unwrap()
                .set_modified(hour_ago)
                .unwrap();
        }
        path
    };
    let left = plant(luts.join(format!("{id}.glorylut#1")), true);
    let left_probe = plant(probe.join("write#3"), true);
    // A claim's and a manifest's staging files.
    let job = dir.path().join("jobs").join(&id);
    std::fs::create_dir_all(&job).unwrap();
    std::fs::create_dir_all(dir.path().join("families")).unwrap();
    let left_claim = plant(job.join("g0000000001.json#4"), true);
    let left_family = plant(
        dir.path().join("families").join(format!("{id}.json#5")),
        true,
    );
    // Written a moment ago: perhaps another process's write in progress.
    let fresh = plant(luts.join(format!("{id}.glorylut#2")), false);
    // Not a staging name (object_store's are `#` and digits only).
    let other = plant(luts.join(format!("{id}.glorylut#x")), true);

    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    assert!(!left.exists(), "the crash's staging file is gone");
    assert!(!left_probe.exists(), "the probe's staging file is gone");
    assert!(!left_claim.exists(), "the claim's staging file is gone");
    assert!(!left_family.exists(), "the manifest's staging file is gone");
    assert!(fresh.exists(), "a recent one is kept");
    assert!(other.exists());
    // The store works as before.
    assert_eq!(s.post(&small_body(), None).await.status(), 200);
    s.stop().await;
}

/// `If-None-Match` is answered from a verified entry: a corrupt one is removed, and the answer is
/// 404, not 304.
#[tokio::test]
async fn if_none_match_on_a_corrupt_entry_is_404_and_removes_it() {
    let dir = tempfile::tempdir().unwrap();
    let a = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = a.post(&small_body(), None).await;
    let id = crate::support::etag_id(&r);
    a.stop().await;
    let path = entry_path(dir.path(), &id);
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();

    let b = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let conditional = |json: bool| {
        let mut r = b
            .client
            .get(b.url(&format!("/v1/luts/{id}")))
            .header("if-none-match", format!("\"{id}\""));
        if json {
            r = r.header("accept", "application/json");
        }
        r
    };
    problem(conditional(false).send().await.unwrap(), 404).await;
    assert!(!path.exists(), "the corrupt entry was removed");
    assert_eq!(b.metric("glory_store_corrupt_entries_total").await, 1.0);
    // Computed again, it is current.
    assert_eq!(b.post(&small_body(), None).await.status(), 200);
    let r = conditional(false).send().await.unwrap();
    assert_eq!(r.status(), 304);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), format!("\"{id}\""));
    b.stop().await;
}

/// A backend with room for `room` bytes per write, as a nearly full disk: a few bytes fit, a table
/// does not. Everything but writes goes to memory.
#[derive(Debug)]
struct NearlyFull {
    inner: object_store::memory::InMemory,
    room: std::sync::atomic::AtomicUsize,
}

impl std::fmt::Display for NearlyFull {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("NearlyFull")
    }
}

#[async_trait::async_trait]
impl object_store::ObjectStore for NearlyFull {
    async fn put_opts(
        &self,
        location: &object_store::path::Path,
        payload: object_store::PutPayload,
        opts: object_store::PutOptions,
    ) -> object_store::Result<object_store::PutResult> {
        if payload.content_length() > self.room.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(object_store::Error::Generic {
                store: "NearlyFull",
                source: Box::new(std::io::Error::new(
                    std::io::ErrorKind::StorageFull,
                    "No space left on device",
                )),
            });
        }
        self.inner.put_opts(location, payload, opts).await
    }

    async fn put_multipart_opts(
        &self,
        location: &object_store::path::Path,
        opts: object_store::PutMultipartOptions,
    ) -> object_store::Result<Box<dyn object_store::MultipartUpload>> {
        self.inner.put_multipart_opts(location, opts).await
    }

    async fn get_opts(
        &self,
        location: &object_store::path::Path,
        options: object_store::GetOptions,
    ) -> object_store::Result<object_store::GetResult> {
        self.inner.get_opts(location, options).await
    }

    async fn delete(&self, location: &object_store::path::Path) -> object_store::Result<()> {
        self.inner.delete(location).await
    }

    fn list(
        &self,
        prefix: Option<&object_store::path::Path>,
    ) -> futures::stream::BoxStream<'static, object_store::Result<object_store::ObjectMeta>> {
        self.inner.list(prefix)
    }

    async fn list_with_delimiter(
        &self,
        prefix: Option<&object_store::path::Path>,
    ) -> object_store::Result<object_store::ListResult> {
        self.inner.list_with_delimiter(prefix).await
    }

    async fn copy(
        &self,
        from: &object_store::path::Path,
        to: &object_store::path::Path,
    ) -> object_store::Result<()> {
        self.inner.copy(from, to).await
    }

    async fn copy_if_not_exists(
        &self,
        from: &object_store::path::Path,
        to: &object_store::path::Path,
    ) -> object_store::Result<()> {
        self.inner.copy_if_not_exists(from, to).await
    }
}

/// On a nearly full disk a few bytes still fit while a table does not: `/readyz` must not call
/// the store ready on the strength of a tiny probe, and a POST whose table could not be stored
/// says so (`Glory-Stored: false`, counted, logged).
#[tokio::test]
async fn a_store_with_room_for_small_writes_only_stays_degraded_and_posts_say_not_stored() {
    use std::sync::atomic::Ordering::Relaxed;
    let backend = Arc::new(NearlyFull {
        inner: object_store::memory::InMemory::new(),
        room: 1024.into(),
    });
    let store =
        Store::from_object_store(backend.clone(), "tables", "nearly-full://tables").unwrap();
    let source = Arc::new(glory_tests::SyntheticSource::new(ZERO_DELAY));
    let s = TestServer::start_with_store(store, source, |_| {}).await;
    let readyz = || async {
        let r = s.client.get(s.url("/readyz")).send().await.unwrap();
        assert_eq!(r.status(), 200);
        r.text().await.unwrap()
    };
    assert_eq!(readyz().await, "ready\n");

    let r = s.post(&small_body(), None).await;
    assert_eq!(r.status(), 200, "computed and served from memory");
    assert_eq!(r.headers()["glory-stored"], "false");
    let id = crate::support::etag_id(&r);
    let bytes = r.bytes().await.unwrap();
    assert!(bytes.len() > 1024, "a table is larger than the room left");
    // Served from memory, still saying so.
    let r = s
        .client
        .get(s.url(&format!("/v1/luts/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["glory-stored"], "false");
    assert_eq!(s.metric("glory_tables_not_stored_total").await, 1.0);

    // A probe the size of a table fails where the table did: degraded, with the cause.
    let ready = readyz().await;
    assert!(
        ready.starts_with("degraded: store nearly-full://tables refuses writes")
            && ready.contains("No space left on device"),
        "{ready}"
    );
    // Room for 32 KiB is still less than a typical table.
    backend.room.store(32 << 10, Relaxed);
    assert!(readyz().await.starts_with("degraded: "));

    // Room again: ready, and the next table is stored.
    backend.room.store(usize::MAX, Relaxed);
    assert_eq!(readyz().await, "ready\n");
    let mut other = small_body();
    other["tolerance"] = serde_json::json!(1e-2);
    let r = s.post(&other, None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["glory-stored"], "true");
    assert_eq!(s.metric("glory_tables_not_stored_total").await, 1.0);
    s.stop().await;
}
