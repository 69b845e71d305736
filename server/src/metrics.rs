//! Prometheus metrics, served as OpenMetrics text at `GET /metrics`.
//!
//! Requests by route and status with latency histograms, cache hits and misses by tier
//! (`memory`, `store`), tables computed, compute seconds, compute failures, queue depth and
//! running computations, corrupt store entries, tables the store refused, and refusals by
//! reason. [`track`] is the middleware that counts requests; the rest is updated where it
//! happens.

use std::sync::atomic::AtomicU64;
use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;

/// The media type of [`Metrics::render`]'s output.
pub const CONTENT_TYPE: &str = "application/openmetrics-text; version=1.0.0; charset=utf-8";

/// Labels of a request counter.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RequestLabels {
    /// The route template (`/v1/luts/{id}`), or `unmatched`.
    pub route: &'static str,
    pub method: &'static str,
    pub status: u16,
}

/// Labels of a latency histogram.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RouteLabels {
    pub route: &'static str,
}

/// Labels of a cache counter.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct TierLabels {
    /// `memory` or `store`.
    pub tier: &'static str,
}

/// Labels of a refusal counter.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct ReasonLabels {
    /// `over_budget` or `pool_full`.
    pub reason: &'static str,
}

/// Labels of a picture request counter.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct OutcomeLabels {
    /// `cached` (from the memory tier), `not_modified` (304), `rendered`, `computing` (503 while
    /// the table is computed), `refused` (a bad or too large request) or `failed`.
    pub outcome: &'static str,
}

type HistogramFamily<L> = Family<L, Histogram, fn() -> Histogram>;

/// Every metric the service keeps.
pub struct Metrics {
    registry: Registry,
    pub requests: Family<RequestLabels, Counter>,
    pub latency: HistogramFamily<RouteLabels>,
    pub cache_hits: Family<TierLabels, Counter>,
    pub cache_misses: Family<TierLabels, Counter>,
    pub tables_computed: Counter,
    pub compute_seconds: Counter<f64, AtomicU64>,
    pub compute_duration: Histogram,
    pub compute_failures: Counter,
    pub queue_depth: Gauge,
    pub running: Gauge,
    pub store_corrupt: Counter,
    pub store_errors: Counter,
    pub tables_not_stored: Counter,
    pub refusals: Family<ReasonLabels, Counter>,
    pub jobs_followed: Counter,
    pub tables_assembled: Counter,
    pub jobs_taken_over: Counter,
    pub claims_lost: Counter,
    pub jobs_cancelled: Counter,
    pub conditional_create: Gauge,
    pub memory_bytes: Gauge,
    pub render_requests: Family<OutcomeLabels, Counter>,
    pub render_seconds: Counter<f64, AtomicU64>,
    pub render_duration: Histogram,
}

fn latency_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.0005, 2.0, 18))
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

impl Metrics {
    /// All metrics at zero, registered under the `glory_` prefix.
    pub fn new() -> Metrics {
        let mut registry = Registry::with_prefix("glory");
        let requests = Family::<RequestLabels, Counter>::default();
        registry.register(
            "http_requests",
            "HTTP requests by route, method and status",
            requests.clone(),
        );
        let latency: HistogramFamily<RouteLabels> =
            Family::new_with_constructor(latency_histogram as fn() -> Histogram);
        registry.register(
            "http_request_duration_seconds",
            "HTTP request latency by route",
            latency.clone(),
        );
        let cache_hits = Family::<TierLabels, Counter>::default();
        registry.register(
            "cache_hits",
            "Table lookups answered, by tier (memory, store)",
            cache_hits.clone(),
        );
        let cache_misses = Family::<TierLabels, Counter>::default();
        registry.register(
            "cache_misses",
            "Table lookups not answered, by tier (memory, store)",
            cache_misses.clone(),
        );
        let tables_computed = Counter::default();
        registry.register(
            "tables_computed",
            "Tables computed by this process",
            tables_computed.clone(),
        );
        let compute_seconds = Counter::<f64, AtomicU64>::default();
        registry.register(
            "compute_seconds",
            "Seconds spent computing tables",
            compute_seconds.clone(),
        );
        let compute_duration = Histogram::new(exponential_buckets(0.01, 2.0, 18));
        registry.register(
            "compute_duration_seconds",
            "Wall time of one table computation",
            compute_duration.clone(),
        );
        let compute_failures = Counter::default();
        registry.register(
            "compute_failures",
            "Computations that failed",
            compute_failures.clone(),
        );
        let queue_depth = Gauge::default();
        registry.register(
            "compute_queue_depth",
            "Computations waiting for a worker",
            queue_depth.clone(),
        );
        let running = Gauge::default();
        registry.register("compute_running", "Computations running", running.clone());
        let store_corrupt = Counter::default();
        registry.register(
            "store_corrupt_entries",
            "Store entries that failed to decode and were removed",
            store_corrupt.clone(),
        );
        let store_errors = Counter::default();
        registry.register(
            "store_errors",
            "Store operations that failed",
            store_errors.clone(),
        );
        let tables_not_stored = Counter::default();
        registry.register(
            "tables_not_stored",
            "Tables computed here that the store refused: served from memory only",
            tables_not_stored.clone(),
        );
        let refusals = Family::<ReasonLabels, Counter>::default();
        registry.register(
            "refusals",
            "Requests refused before computing, by reason",
            refusals.clone(),
        );
        let jobs_followed = Counter::default();
        registry.register(
            "jobs_followed",
            "Computations this replica followed because another replica held their claim",
            jobs_followed.clone(),
        );
        let tables_assembled = Counter::default();
        registry.register(
            "tables_assembled",
            "Tables split into wavelength chunks that this replica put together",
            tables_assembled.clone(),
        );
        let jobs_taken_over = Counter::default();
        registry.register(
            "jobs_taken_over",
            "Computations this replica took over after their claim's lease expired",
            jobs_taken_over.clone(),
        );
        let claims_lost = Counter::default();
        registry.register(
            "claims_lost",
            "Claims of this replica that another replica took over while it computed",
            claims_lost.clone(),
        );
        let jobs_cancelled = Counter::default();
        registry.register(
            "jobs_cancelled",
            "Computations cancelled here (DELETE, or nobody waiting)",
            jobs_cancelled.clone(),
        );
        let conditional_create = Gauge::default();
        registry.register(
            "store_conditional_create",
            "1 when the store refused a second conditional create of one object at start (claims exclude each other), 0 when it did not or could not be checked",
            conditional_create.clone(),
        );
        let memory_bytes = Gauge::default();
        registry.register(
            "memory_cache_bytes",
            "Bytes held by the in-memory table cache",
            memory_bytes.clone(),
        );
        let render_requests = Family::<OutcomeLabels, Counter>::default();
        registry.register(
            "render_requests",
            "GET /v1/render.png requests by outcome (cached, not_modified, rendered, computing, refused, failed)",
            render_requests.clone(),
        );
        let render_seconds = Counter::<f64, AtomicU64>::default();
        registry.register(
            "render_seconds",
            "Seconds spent rendering and encoding pictures",
            render_seconds.clone(),
        );
        let render_duration = Histogram::new(exponential_buckets(0.001, 2.0, 18));
        registry.register(
            "render_duration_seconds",
            "Wall time of one picture's render and PNG encoding",
            render_duration.clone(),
        );
        Metrics {
            registry,
            requests,
            latency,
            cache_hits,
            cache_misses,
            tables_computed,
            compute_seconds,
            compute_duration,
            compute_failures,
            queue_depth,
            running,
            store_corrupt,
            store_errors,
            tables_not_stored,
            refusals,
            jobs_followed,
            tables_assembled,
            jobs_taken_over,
            claims_lost,
            jobs_cancelled,
            conditional_create,
            memory_bytes,
            render_requests,
            render_seconds,
            render_duration,
        }
    }

    /// Counts a hit in `tier`.
    pub fn hit(&self, tier: &'static str) {
        self.cache_hits.get_or_create(&TierLabels { tier }).inc();
    }

    /// Counts a miss in `tier`.
    pub fn miss(&self, tier: &'static str) {
        self.cache_misses.get_or_create(&TierLabels { tier }).inc();
    }

    /// Counts a refusal.
    pub fn refuse(&self, reason: &'static str) {
        self.refusals.get_or_create(&ReasonLabels { reason }).inc();
    }

    /// Counts a picture request by outcome.
    pub fn render_outcome(&self, outcome: &'static str) {
        self.render_requests
            .get_or_create(&OutcomeLabels { outcome })
            .inc();
    }

    /// The OpenMetrics text of every metric.
    pub fn render(&self) -> String {
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = prometheus_client::encoding::text::encode(&mut s, &self.registry);
        s
    }
}

/// Middleware: counts each request by route template, method and status, and observes its
/// latency.
pub async fn track(State(state): State<crate::AppState>, req: Request, next: Next) -> Response {
    // The labels are the route table's own strings: nothing is allocated per request.
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .and_then(|p| {
            crate::routes::ROUTES
                .iter()
                .map(|(path, _)| *path)
                .find(|path| *path == p.as_str())
        })
        .unwrap_or("unmatched");
    let method = match req.method().as_str() {
        "GET" => "GET",
        "HEAD" => "HEAD",
        "POST" => "POST",
        "PUT" => "PUT",
        "DELETE" => "DELETE",
        "PATCH" => "PATCH",
        "OPTIONS" => "OPTIONS",
        "TRACE" => "TRACE",
        _ => "other",
    };
    let start = Instant::now();
    let resp = next.run(req).await;
    state
        .metrics()
        .count_request(route, method, resp.status().as_u16(), start);
    resp
}

impl Metrics {
    /// Counts one request of `route` and `method` answered with `status`, begun at `start`.
    pub fn count_request(
        &self,
        route: &'static str,
        method: &'static str,
        status: u16,
        start: Instant,
    ) {
        self.requests
            .get_or_create(&RequestLabels {
                route,
                method,
                status,
            })
            .inc();
        self.latency
            .get_or_create(&RouteLabels { route })
            .observe(start.elapsed().as_secs_f64());
    }
}
