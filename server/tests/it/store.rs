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
    let id = r.headers()["etag"]
        .to_str()
        .unwrap()
        .trim_matches('"')
        .to_string();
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
    let id = r.headers()["etag"]
        .to_str()
        .unwrap()
        .trim_matches('"')
        .to_string();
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
