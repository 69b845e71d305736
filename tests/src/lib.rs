//! # glory-tests: cross-crate tests and what they share
//!
//! The integration tests in `tests/it/` drive the table client against a real `glory-server` on
//! loopback. This library is their support, shared with the server's and the CLI's tests: a real
//! server on its own runtime thread ([`TestServer`]), cheap tables, and the made-up table source
//! the HTTP tests use ([`synthetic_source`]), which is test support and not part of the service.

pub mod synthetic_source;

use std::path::Path;
use std::sync::Arc;

use glory_request::{StrOr, TableSpec};
use glory_server::{AppState, Config};

pub use synthetic_source::SyntheticSource;

/// A real server (the exact builder) on 127.0.0.1, on its own runtime thread.
pub struct TestServer {
    pub url: String,
    _store: tempfile::TempDir,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl TestServer {
    /// Starts a server with the exact builder on a temporary store, after `tweak` has adjusted
    /// the configuration.
    pub fn start(tweak: impl FnOnce(&mut Config)) -> TestServer {
        let store = tempfile::tempdir().unwrap();
        let mut config = Config::for_store(store.path().to_str().unwrap());
        config.shutdown_grace_s = 5.0;
        tweak(&mut config);
        let state = AppState::new(config, Arc::new(glory_server::lut_source::LutSource)).unwrap();
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let url = format!("http://{}", listener.local_addr().unwrap());
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::from_std(listener).unwrap();
                glory_server::serve_on(listener, state, async move {
                    let _ = rx.await;
                })
                .await
                .unwrap();
            });
        });
        TestServer {
            url,
            _store: store,
            stop: Some(tx),
            thread: Some(thread),
        }
    }

    /// One sample of /metrics, e.g. `glory_tables_computed_total`; 0 when absent.
    pub fn metric(&self, sample: &str) -> f64 {
        let text = ureq::get(format!("{}/metrics", self.url))
            .call()
            .unwrap()
            .body_mut()
            .read_to_string()
            .unwrap();
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .find_map(|l| {
                let (name, value) = l.rsplit_once(' ')?;
                (name == sample).then(|| value.parse().ok()).flatten()
            })
            .unwrap_or(0.0)
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A cheap table: 1 µm water droplets, `wavelengths`, five angles near the glory.
pub fn mono_spec(wavelengths: &str) -> TableSpec {
    TableSpec {
        distribution: StrOr::Str("mono:r_um=1".into()),
        wavelengths_nm: StrOr::Str(wavelengths.into()),
        angles_deg: StrOr::Str("170:180:5".into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: None,
        precision: None,
    }
}

/// The table of `s` built here, encoded as the server encodes it.
pub fn local(s: &TableSpec) -> (glory_format::TableId, Vec<u8>) {
    let p = glory_request::prepare(s).unwrap();
    let t = glory_request::build(&p, &|_| {}).unwrap();
    let bytes = glory_format::encode(&t, &Default::default()).unwrap();
    (p.id, bytes)
}

/// Every file name in `dir`.
pub fn file_names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}
