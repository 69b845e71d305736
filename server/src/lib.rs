//! # glory-server
//!
//! The HTTP service: turns requests into tables, keeps what it computed so that no table is
//! computed twice by any replica, and serves them.
//!
//! What goes in: JSON requests (`POST /v1/luts`) and table ids (`GET /v1/luts/{id}`). What comes
//! out: `.glorylut` files (format/SPEC.md), their JSON inspect view, job records, metrics and
//! RFC 9457 problems.
//!
//! **Architecture invariant:** the server holds no physics. Everything about turning a body into
//! a key, estimating cost and computing a table goes through [`TableSource`]; the binary supplies
//! the real one.
//!
//! A request for a table goes: [`TableSource::prepare`] → id → memory tier ([`cache`]) → a
//! computation already running ([`jobs`]) → persistent tier ([`store`]) → cost check against the
//! budget → a computation on the bounded pool, shared by every identical request.
//!
//! Modules: [`config`] (flags and environment), [`conn`] (connections: the accept loop, the
//! header-read timeout, the head limits, the early answer of kept pictures), [`memfile`]
//! (bodies the kernel sends without a copy), [`auth`] (the optional bearer token),
//! [`problem`] (error bodies), [`store`], [`cache`], [`jobs`] (computations and their jobs),
//! [`claims`] (which replica computes a table, and the job records in the store), [`chunks`]
//! (big tables split into wavelength chunks over the replicas), [`families`] (table families:
//! one request, members shared with single tables), [`metrics`], [`routes`] (one file
//! per group of routes), [`source`] (the trait the builder implements).

pub mod admission;
pub mod auth;
pub mod cache;
pub mod chunks;
pub mod claims;
pub mod config;
pub mod conn;
pub mod families;
pub mod interest;
pub mod jobs;
pub mod lut_source;
pub mod memfile;
pub mod metrics;
pub mod pools;
pub mod problem;
pub mod routes;
pub mod source;
pub mod store;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use axum::Router;
use axum::http::{HeaderName, Request};
use glory_format::{DecodeLimits, TableId, decode_with_limits};
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};

pub use cache::{CachedPicture, CachedTable, MemoryCache};
pub use config::{Config, LogFormat};
pub use jobs::Jobs;
pub use metrics::Metrics;
pub use problem::Problem;
pub use source::{ComputeError, CostedKey, FieldError, TableSource};
pub use store::{Store, StoreError};

/// Everything a handler needs; cheap to clone.
#[derive(Clone)]
pub struct AppState(Arc<Inner>);

struct Inner {
    config: Config,
    source: Arc<dyn TableSource>,
    cache: MemoryCache,
    store: Store,
    jobs: Jobs,
    metrics: Arc<Metrics>,
    admission: admission::Admission,
    pools: pools::Pools,
    /// Table families being built, and the latest built (`families.rs`).
    families: families::Families,
    /// Pictures rendered at once (`GET /v1/render.png`): `--workers`.
    render_permits: Arc<tokio::sync::Semaphore>,
    shutting_down: AtomicBool,
}

impl AppState {
    /// Opens the store named by `config` and sets up empty caches and pool.
    pub fn new(config: Config, source: Arc<dyn TableSource>) -> Result<AppState, StoreError> {
        let store = Store::open(&config.store)?;
        Ok(AppState::with_store(config, source, store))
    }

    /// The same on a store opened already (`config.store` is then only a name).
    pub fn with_store(config: Config, source: Arc<dyn TableSource>, store: Store) -> AppState {
        let budget = usize::try_from(config.memory_budget_bytes).unwrap_or(usize::MAX);
        AppState(Arc::new(Inner {
            cache: MemoryCache::new(budget),
            jobs: Jobs::new(
                config.workers,
                config.max_queue,
                config.lease(),
                config.job_grace(),
                replica_name(&config),
            ),
            store,
            source,
            metrics: Arc::new(Metrics::new()),
            admission: admission::Admission::new(),
            pools: pools::Pools::new(&config),
            families: families::Families::default(),
            render_permits: Arc::new(tokio::sync::Semaphore::new(config.workers.max(1))),
            shutting_down: AtomicBool::new(false),
            config,
        }))
    }

    pub fn config(&self) -> &Config {
        &self.0.config
    }
    pub fn source(&self) -> Arc<dyn TableSource> {
        self.0.source.clone()
    }
    pub fn cache(&self) -> &MemoryCache {
        &self.0.cache
    }
    pub fn store(&self) -> &Store {
        &self.0.store
    }
    pub fn jobs(&self) -> &Jobs {
        &self.0.jobs
    }
    pub fn metrics(&self) -> &Arc<Metrics> {
        &self.0.metrics
    }
    pub fn admission(&self) -> &admission::Admission {
        &self.0.admission
    }
    pub fn pools(&self) -> &pools::Pools {
        &self.0.pools
    }
    pub fn families(&self) -> &families::Families {
        &self.0.families
    }

    /// The permits of the picture renderer (one per picture rendering now).
    pub fn render_permits(&self) -> Arc<tokio::sync::Semaphore> {
        self.0.render_permits.clone()
    }

    /// True once shutdown has begun (`/readyz` then answers 503).
    pub fn shutting_down(&self) -> bool {
        self.0.shutting_down.load(Ordering::Relaxed)
    }

    /// Keeps `entry` in the memory tier.
    pub fn remember(&self, entry: Arc<CachedTable>) {
        self.0.cache.insert(entry);
        self.0
            .metrics
            .memory_bytes
            .set(self.0.cache.used_bytes() as i64);
    }

    /// Keeps a rendered picture in the memory tier.
    pub fn remember_picture(&self, picture: Arc<cache::CachedPicture>) {
        self.0.cache.insert_picture(picture);
        self.0
            .metrics
            .memory_bytes
            .set(self.0.cache.used_bytes() as i64);
    }

    /// The table `id` from the memory tier, else from the store (verified, and then kept in
    /// memory). A store entry that does not decode, or decodes to another id, is logged,
    /// deleted and reported as a miss. `Err` only when the store cannot be read.
    pub async fn lookup(&self, id: &TableId) -> Result<Option<Arc<CachedTable>>, StoreError> {
        let m = &self.0.metrics;
        if let Some(e) = self.0.cache.get(id) {
            m.hit("memory");
            return Ok(Some(e));
        }
        m.miss("memory");
        self.lookup_store(id).await
    }

    /// The store half of [`AppState::lookup`]: reads, verifies, and keeps a good entry in memory.
    pub async fn lookup_store(&self, id: &TableId) -> Result<Option<Arc<CachedTable>>, StoreError> {
        let m = &self.0.metrics;
        let bytes = match self.0.store.get(id).await {
            Ok(Some(b)) => b,
            Ok(None) => {
                m.miss("store");
                return Ok(None);
            }
            Err(e) => {
                m.store_errors.inc();
                tracing::error!(table = %id, error = %e, "store read failed");
                return Err(e);
            }
        };
        let want = id.clone();
        let b2 = bytes.clone();
        let decoded = tokio::task::spawn_blocking(move || {
            decode_with_limits(&b2, &DecodeLimits::default())
                .map_err(|e| e.to_string())
                .and_then(|t| {
                    if t.id == want {
                        Ok(t)
                    } else {
                        Err(format!("the entry holds table {}", t.id))
                    }
                })
        })
        .await
        .unwrap_or_else(|e| Err(format!("decoder panicked: {e}")));
        match decoded {
            Ok(table) => {
                m.hit("store");
                let entry = Arc::new(CachedTable {
                    id: id.clone(),
                    bytes,
                    table,
                    stored: true,
                });
                self.remember(entry.clone());
                Ok(Some(entry))
            }
            Err(reason) => {
                m.store_corrupt.inc();
                m.miss("store");
                tracing::error!(table = %id, key = %self.0.store.key(id), %reason, "corrupt store entry; removing it");
                if let Err(e) = self.0.store.delete(id).await {
                    m.store_errors.inc();
                    tracing::error!(table = %id, error = %e, "could not remove the corrupt entry");
                }
                Ok(None)
            }
        }
    }
}

/// This process's name in the job records it writes: the host (`HOSTNAME`, a pod's name in
/// Kubernetes), the listening address and a random suffix (a restarted replica is another owner).
fn replica_name(config: &Config) -> String {
    let host = std::env::var("HOSTNAME").unwrap_or_default();
    let suffix = uuid::Uuid::new_v4().simple().to_string();
    format!("{host}/{}/{}", config.listen, &suffix[..8])
}

/// The router with every route and middleware: what [`serve`] runs and tests drive.
pub fn app(state: AppState) -> Router {
    let x_request_id = HeaderName::from_static("x-request-id");
    let timeout = state.config().request_timeout();
    let body_limit = state.config().body_limit_bytes;
    let router = routes::router(state.clone())
        // Who is asking (the admission policy's caller), and the bearer token of the methods
        // that are not GET, HEAD or OPTIONS (before any body is read).
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            admission::identify,
        ))
        .layer(axum::extract::DefaultBodyLimit::max(body_limit))
        // Innermost first: the time limit, a panic net, problems for every error, metrics,
        // then the request id in a span around it all.
        .layer(tower_http::timeout::TimeoutLayer::with_status_code(
            axum::http::StatusCode::REQUEST_TIMEOUT,
            timeout,
        ))
        .layer(tower_http::catch_panic::CatchPanicLayer::new())
        .layer(axum::middleware::from_fn(conn::limit_head))
        .layer(axum::middleware::from_fn(problem::normalize))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            metrics::track,
        ))
        // gzip or zstd for the JSON views, the metrics and the documents, as `Accept-Encoding`
        // asks; not for tables (zstd inside already) nor pictures (PNG).
        .layer(compression())
        .layer(PropagateRequestIdLayer::new(x_request_id.clone()))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request<_>| {
                    let id = req
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("");
                    tracing::info_span!("request", request_id = %id, method = %req.method(), path = %req.uri().path())
                })
                .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
        )
        .layer(SetRequestIdLayer::new(x_request_id, MakeRequestUuid));
    match cors(state.config()) {
        Some(layer) => router.layer(layer),
        None => router,
    }
}

/// Compresses textual bodies of at least 256 bytes.
fn compression()
-> tower_http::compression::CompressionLayer<impl tower_http::compression::predicate::Predicate> {
    use tower_http::compression::predicate::{Predicate, SizeAbove};
    let textual = |_: axum::http::StatusCode,
                   _: axum::http::Version,
                   h: &axum::http::HeaderMap,
                   _: &axum::http::Extensions| {
        h.get(axum::http::header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|ct| {
                ct.starts_with("application/json")
                    || ct.starts_with("application/problem+json")
                    || ct.starts_with("application/openmetrics-text")
                    || ct.starts_with("application/yaml")
                    || ct.starts_with("text/")
            })
    };
    tower_http::compression::CompressionLayer::new()
        .gzip(true)
        .zstd(true)
        .no_br()
        .no_deflate()
        .compress_when(SizeAbove::new(256).and(textual))
}

/// The CORS layer `--cors-origins` asks for, if any.
fn cors(config: &Config) -> Option<tower_http::cors::CorsLayer> {
    use axum::http::{HeaderValue, Method, header};
    use tower_http::cors::{AllowOrigin, CorsLayer};
    let origins = config.cors_origins.as_deref()?.trim();
    if origins.is_empty() {
        return None;
    }
    let allow = if origins == "*" {
        AllowOrigin::any()
    } else {
        AllowOrigin::list(
            origins
                .split(',')
                .filter_map(|o| HeaderValue::from_str(o.trim()).ok()),
        )
    };
    Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::HEAD, Method::POST, Method::OPTIONS])
            .allow_headers([
                header::AUTHORIZATION,
                header::CONTENT_TYPE,
                header::ACCEPT,
                header::IF_NONE_MATCH,
                header::RANGE,
            ])
            .expose_headers([
                header::ETAG,
                header::LOCATION,
                header::RETRY_AFTER,
                header::CONTENT_RANGE,
                header::ACCEPT_RANGES,
                HeaderName::from_static(routes::luts::GLORY_STORED),
                HeaderName::from_static("x-request-id"),
            ])
            .max_age(std::time::Duration::from_secs(3600)),
    )
}

/// Serves `state` on `listener` until `shutdown` resolves, then waits up to the configured grace
/// for running computations to finish and be stored.
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    state: AppState,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let st = state.clone();
    let shutdown = async move {
        shutdown.await;
        st.0.shutting_down.store(true, Ordering::Relaxed);
        tracing::info!("shutting down: no new connections");
    };
    let st = state.clone();
    tokio::spawn(async move { check_conditional_create(&st).await });
    let scout = tokio::spawn(chunks::scout(state.clone()));
    // What a crash just before this start left is not yet old enough for `Store::open`'s sweep.
    let store = state.store().clone();
    let sweep = tokio::spawn(async move {
        tokio::time::sleep(store::STAGING_MIN_AGE).await;
        let _ = tokio::task::spawn_blocking(move || store.remove_stale_staging()).await;
    });
    conn::serve(
        listener,
        app(state.clone()),
        state.clone(),
        state.config().header_read_timeout(),
        shutdown,
    )
    .await;
    sweep.abort();
    scout.abort();
    let grace = state.config().shutdown_grace();
    let left = state.jobs().drain(grace).await;
    if left > 0 {
        tracing::warn!(left, "shutdown grace over; abandoning computations");
    }
    Ok(())
}

/// Binds the configured address and serves until Ctrl-C or SIGTERM.
pub async fn serve(config: Config, source: Arc<dyn TableSource>) -> Result<(), String> {
    let state = AppState::new(config, source).map_err(|e| e.to_string())?;
    let listen = state.config().listen;
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .map_err(|e| format!("cannot listen on {listen}: {e}"))?;
    let addr = listener.local_addr().map_err(|e| e.to_string())?;
    tracing::info!(%addr, store = state.store().describe(), workers = state.jobs().workers(), "glory-server listening");
    serve_on(listener, state, shutdown_signal())
        .await
        .map_err(|e| e.to_string())
}

/// Checks, once at start, that the store honours conditional creates (claims rely on them), and
/// says so in the log and in `glory_store_conditional_create`.
async fn check_conditional_create(state: &AppState) {
    match state.store().conditional_create_honoured().await {
        Ok(true) => {
            state.metrics().conditional_create.set(1);
            tracing::info!(
                "the store honours conditional creates: one replica computes each table"
            );
        }
        Ok(false) => tracing::warn!(
            "the store does not honour conditional creates (If-None-Match): claims cannot exclude each other, and replicas may compute the same table at once (the same bytes)"
        ),
        Err(e) => {
            tracing::warn!(error = %store::error_chain(&e), "cannot check the store's conditional creates now")
        }
    }
}

/// What `main` calls: sets up logging and the runtime, serves, and returns the exit code (1 with
/// a one-line message on stderr when the service cannot start).
pub fn run(config: Config, source: Arc<dyn TableSource>) -> std::process::ExitCode {
    init_logging(config.log_format);
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("glory-server: cannot start the runtime: {e}");
            return std::process::ExitCode::from(1);
        }
    };
    let result = rt.block_on(serve(config, source));
    // `serve` already waited the grace; blocking computations still running are abandoned.
    rt.shutdown_timeout(std::time::Duration::from_secs(1));
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glory-server: {e}");
            std::process::ExitCode::from(1)
        }
    }
}

fn init_logging(format: LogFormat) {
    let filter =
        tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into());
    let b = tracing_subscriber::fmt().with_env_filter(filter);
    let _ = match format {
        LogFormat::Json => b.json().with_current_span(true).try_init(),
        LogFormat::Text => b.try_init(),
    };
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! { _ = ctrl_c => {}, _ = term => {} }
}
