//! schemathesis (property-based HTTP testing from openapi.yaml) against a test server: the real
//! router on loopback with the made-up table source, so that its tables cost nothing. Skips with
//! one line without a Python that has schemathesis (fails under `GLORY_REQUIRE_ALL=1`). Bounded:
//! `GLORY_SCHEMATHESIS_MAX_TIME` seconds (60 unless set) and `GLORY_SCHEMATHESIS_MAX_EXAMPLES`
//! examples per operation.

use crate::support::TestServer;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_no_server_error_and_no_schema_violation() {
    let Some(python) = glory_testkit::python(&["schemathesis"]) else {
        return;
    };
    let store = tempfile::tempdir().unwrap();
    // Pictures (GET /v1/render.png) stay small enough to render in milliseconds; larger ones are
    // refused with the documented 422.
    let server = TestServer::start(store.path(), 1e-9, |c| {
        c.compute_budget = 2e9;
        c.workers = 2;
        c.max_queue = 8;
        c.request_timeout_s = 10.0;
        c.render_max_pixels = 20_000;
        c.shutdown_grace_s = 5.0;
    })
    .await;
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/it/schemathesis.sh");
    let max_time = std::env::var("GLORY_SCHEMATHESIS_MAX_TIME").unwrap_or_else(|_| "60".into());
    let base = server.base.clone();
    let status = tokio::task::spawn_blocking(move || {
        std::process::Command::new("bash")
            .arg(script)
            .arg(base)
            .env("GLORY_PYTHON", python)
            .env("GLORY_SCHEMATHESIS_MAX_TIME", max_time)
            .status()
            .expect("bash runs")
    })
    .await
    .unwrap();
    server.stop().await;
    assert!(status.success(), "schemathesis failed: {status}");
}
