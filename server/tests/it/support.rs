//! Test harness: the real router on 127.0.0.1:0 with the synthetic source, a reqwest client,
//! and helpers to read /metrics.

#![allow(dead_code)]

use std::path::Path;
use std::sync::Arc;

use glory_server::{AppState, Config};
use glory_tests::SyntheticSource;
use serde_json::{Value, json};

/// A running server.
pub struct TestServer {
    pub base: String,
    pub client: reqwest::Client,
    pub state: AppState,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<std::io::Result<()>>>,
}

/// The contract's example body: 41 wavelengths × 601 angles.
pub fn small_body() -> Value {
    json!({
        "distribution": "gamma:reff_um=10,veff=0.1",
        "wavelengths_nm": "380:780:41",
        "angles_deg": "150:180:601",
        "index": "water",
        "temperature_c": 10,
        "tolerance": 1e-3,
        "precision": "f32"
    })
}

/// 401 wavelengths × 1801 angles: 30 times the cost of [`small_body`].
pub fn large_body() -> Value {
    json!({
        "distribution": "gamma:reff_um=10,veff=0.1",
        "wavelengths_nm": "380:780:401",
        "angles_deg": "0:180:1801",
        "precision": "f32"
    })
}

/// Cost units of a body's grids under the synthetic source.
pub fn cost(nw: usize, na: usize) -> f64 {
    (nw * na) as f64 * SyntheticSource::RADII_X_TERMS
}

/// The table id a response's `ETag` names (the tag without its quotes).
pub fn etag_id(resp: &reqwest::Response) -> String {
    resp.headers()["etag"]
        .to_str()
        .unwrap()
        .trim_matches('"')
        .to_string()
}

/// `POST {base}/v1/luts` with `body` as JSON, through `http`.
pub async fn post_json(http: &reqwest::Client, base: &str, body: &Value) -> reqwest::Response {
    http.post(format!("{base}/v1/luts"))
        .json(body)
        .send()
        .await
        .unwrap()
}

impl TestServer {
    /// Starts a server on `store` with the synthetic source at `seconds_per_unit`, after
    /// `tweak` has adjusted the configuration.
    pub async fn start(
        store: &Path,
        seconds_per_unit: f64,
        tweak: impl FnOnce(&mut Config),
    ) -> TestServer {
        let source = Arc::new(SyntheticSource::new(seconds_per_unit));
        Self::start_with_source(store, source, tweak).await
    }

    /// Starts a server on `store` with `source` (e.g. the real `LutSource`), after `tweak` has
    /// adjusted the configuration.
    pub async fn start_with_source(
        store: &Path,
        source: Arc<dyn glory_server::TableSource>,
        tweak: impl FnOnce(&mut Config),
    ) -> TestServer {
        let mut config = Config::for_store(store.to_str().unwrap());
        config.shutdown_grace_s = 10.0;
        tweak(&mut config);
        let state = AppState::new(config, source).expect("store opens");
        Self::serve(state).await
    }

    /// Starts a server on a store opened already (e.g. a backend wrapped to fail its writes).
    pub async fn start_with_store(
        store: glory_server::Store,
        source: Arc<dyn glory_server::TableSource>,
        tweak: impl FnOnce(&mut Config),
    ) -> TestServer {
        let mut config = Config::for_store(store.describe());
        config.shutdown_grace_s = 10.0;
        tweak(&mut config);
        Self::serve(AppState::with_store(config, source, store)).await
    }

    async fn serve(state: AppState) -> TestServer {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(glory_server::serve_on(
            listener,
            state.clone(),
            async move {
                let _ = rx.await;
            },
        ));
        TestServer {
            base: format!("http://{addr}"),
            client: reqwest::Client::builder()
                .pool_max_idle_per_host(64)
                .build()
                .unwrap(),
            state,
            stop: Some(tx),
            task: Some(task),
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// POSTs `body` to /v1/luts with an optional Accept header.
    pub async fn post(&self, body: &Value, accept: Option<&str>) -> reqwest::Response {
        let mut r = self.client.post(self.url("/v1/luts")).json(body);
        if let Some(a) = accept {
            r = r.header("accept", a);
        }
        r.send().await.unwrap()
    }

    /// The /metrics text.
    pub async fn metrics(&self) -> String {
        self.client
            .get(self.url("/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap()
    }

    /// One sample from /metrics, e.g. `glory_cache_hits_total{tier="store"}`; 0 when absent.
    pub async fn metric(&self, sample: &str) -> f64 {
        metric(&self.metrics().await, sample)
    }

    /// Stops accepting, drains, and waits for the server to end.
    pub async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.task.take() {
            t.await.unwrap().unwrap();
        }
    }
}

/// One sample from metrics text; 0 when absent.
pub fn metric(text: &str, sample: &str) -> f64 {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .find_map(|l| {
            let (name, value) = l.rsplit_once(' ')?;
            (name == sample)
                .then(|| value.parse::<f64>().ok())
                .flatten()
        })
        .unwrap_or(0.0)
}

/// Asserts that `resp` is a problem with `status`, and returns its body.
pub async fn problem(resp: reqwest::Response, status: u16) -> Value {
    assert_eq!(resp.status().as_u16(), status, "status");
    let ct = resp
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    assert_eq!(ct, "application/problem+json");
    let body: Value = resp.json().await.unwrap();
    assert_eq!(body["status"], status);
    assert!(
        body["type"].is_string() && body["title"].is_string(),
        "{body}"
    );
    body
}
