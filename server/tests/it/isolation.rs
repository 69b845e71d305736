//! Computations kept apart from serving: while a heavy job holds every thread of its rayon pool,
//! a picture from a cached table and a small new table still answer within the request time
//! limit (not 408), because small tables and pictures run in pools of their own, and a small
//! table has worker slots and queue places that heavy jobs cannot take.

use std::sync::Arc;
use std::time::Duration;

use crate::support::{TestServer, large_body};
use glory_format::Table;
use glory_server::source::{ComputeError, CostedKey, FieldError, TableSource, TableSpec};
use glory_tests::SyntheticSource;
use serde_json::json;

/// How long a heavy computation holds every thread of the pool it runs in: longer than the
/// request time limit of the server below.
const HEAVY_HOLD: Duration = Duration::from_secs(8);

/// The synthetic source, except that a heavy computation (estimated over a second) first
/// occupies every thread of the rayon pool it runs in, as a real build does, and a small one
/// needs a thread of its pool for a moment, as a real build does.
struct BusySource(SyntheticSource);

impl TableSource for BusySource {
    fn prepare(&self, spec: &TableSpec) -> Result<CostedKey, FieldError> {
        self.0.prepare(spec)
    }

    fn compute(
        &self,
        prepared: &CostedKey,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<Table, ComputeError> {
        if prepared.estimated_seconds > 1.0 {
            rayon::broadcast(|_| std::thread::sleep(HEAVY_HOLD));
        } else {
            rayon::join(|| (), || ());
        }
        self.0.compute(prepared, progress)
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_heavy_job_leaves_pictures_and_small_tables_prompt() {
    let dir = tempfile::tempdir().unwrap();
    // large_body: 7.2e8 units × 1e-8 s = 7.2 s estimated, a heavy job; the pictures' tables
    // and the small table below are well under a second.
    let source = Arc::new(BusySource(SyntheticSource {
        seconds_per_unit: 1e-8,
        max_sleep: Duration::from_millis(100),
    }));
    let s = TestServer::start_with_source(dir.path(), source, |c| {
        c.inline_seconds = 1.0;
        c.request_timeout_s = 5.0;
        c.workers = 1;
        c.max_queue = 0;
    })
    .await;
    let picture = |sun: u32| {
        s.url(&format!(
            "/v1/render.png?width=32&height=24&fov_deg=20&sun_elevation_deg={sun}"
        ))
    };
    // A picture whose tables (the ring slice, the whole sphere) are then cached.
    assert_eq!(
        s.client.get(picture(10)).send().await.unwrap().status(),
        200
    );
    let computed = s.metric("glory_tables_computed_total").await;
    assert!(computed >= 1.0, "{computed}");

    // The heavy job takes the only general worker and holds its whole pool.
    assert_eq!(s.post(&large_body(), None).await.status(), 202);
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(s.metric("glory_compute_running").await, 1.0);

    // Another picture from the cached table: rendered, not waiting for the heavy pool.
    let r = s.client.get(picture(20)).send().await.unwrap();
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    // A small new table: a reserved worker, the small pool.
    let small = json!({"distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "550",
                       "angles_deg": "170:180:11", "precision": "f32"});
    let r = s.post(&small, None).await;
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    // The heavy job was running all along.
    assert_eq!(s.metric("glory_compute_running").await, 1.0);
    // The picture's tables and the small one; the heavy one is still computing.
    assert_eq!(
        s.metric("glory_tables_computed_total").await,
        computed + 1.0
    );
    s.stop().await; // waits for the heavy job
}

/// The synthetic source, counting the tables it prepares.
struct CountingSource(SyntheticSource, std::sync::atomic::AtomicUsize);

impl TableSource for CountingSource {
    fn prepare(&self, spec: &TableSpec) -> Result<CostedKey, FieldError> {
        self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.0.prepare(spec)
    }

    fn compute(
        &self,
        prepared: &CostedKey,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<Table, ComputeError> {
        self.0.compute(prepared, progress)
    }
}

/// A cached picture asked for again, its parameters in another order, is served before any
/// planning: no table is prepared for it, and the bytes and `ETag` are the first answer's.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_repeated_picture_query_is_served_without_planning() {
    let dir = tempfile::tempdir().unwrap();
    let source = Arc::new(CountingSource(
        SyntheticSource::new(1e-12),
        Default::default(),
    ));
    let s = TestServer::start_with_source(dir.path(), source.clone(), |_| {}).await;
    let get = |q: &str| s.client.get(s.url(&format!("/v1/render.png?{q}"))).send();
    let r = get("width=32&height=24&fov_deg=20&sun_elevation_deg=12")
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let etag = r.headers()["etag"].clone();
    let first = r.bytes().await.unwrap();
    let prepared = source.1.load(std::sync::atomic::Ordering::Relaxed);
    assert!(prepared >= 1);
    for q in [
        "sun_elevation_deg=12&fov_deg=20&height=24&width=32",
        "height=24&width=32&sun_elevation_deg=12&fov_deg=20",
    ] {
        let r = get(q).await.unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(r.headers()["etag"], etag);
        assert_eq!(r.bytes().await.unwrap(), first);
        let r = s
            .client
            .get(s.url(&format!("/v1/render.png?{q}")))
            .header("if-none-match", etag.clone())
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 304);
    }
    assert_eq!(
        source.1.load(std::sync::atomic::Ordering::Relaxed),
        prepared,
        "the repeats prepared no table"
    );
    // Another spelling of the same value is planned, and finds the same picture.
    let r = get("width=32&height=24&fov_deg=20.0&sun_elevation_deg=12")
        .await
        .unwrap();
    assert_eq!(r.headers()["etag"], etag);
    assert!(source.1.load(std::sync::atomic::Ordering::Relaxed) > prepared);
    // A parameter given twice is still refused, naming it.
    let p = crate::support::problem(get("width=32&width=33").await.unwrap(), 400).await;
    assert_eq!(p["pointer"], "/width");
    s.stop().await;
}
