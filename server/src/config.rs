//! The service's configuration: command-line flags, each with an environment variable.
//!
//! `main.rs` flattens [`Config`] into its own arguments; tests build one with
//! [`Config::for_store`]. Every field is documented in server/README.md.

use std::net::SocketAddr;
use std::time::Duration;

/// How the service is configured. Flags win over environment variables, which win over
/// defaults.
#[derive(clap::Parser, Debug, Clone)]
#[command(name = "glory-server")]
pub struct Config {
    /// Address to listen on.
    #[arg(long, env = "GLORY_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,

    /// Where tables are stored: a directory path, a file:// URL, or s3://bucket/prefix (with the
    /// usual AWS_* variables; GLORY_S3_ENDPOINT or AWS_ENDPOINT_URL for S3-compatible servers).
    #[arg(long, env = "GLORY_STORE", default_value = "./glory-store")]
    pub store: String,

    /// Bytes of tables kept in memory (encoded bytes plus the decoded arrays).
    #[arg(long, env = "GLORY_MEMORY_BUDGET_BYTES", default_value_t = 512 << 20)]
    pub memory_budget_bytes: u64,

    /// Largest accepted cost of one table, in cost units (radii × wavelengths × terms × angles).
    #[arg(long, env = "GLORY_COMPUTE_BUDGET", default_value_t = 1e16)]
    pub compute_budget: f64,

    /// Largest accepted estimated compute time of one table, seconds.
    #[arg(long, env = "GLORY_COMPUTE_BUDGET_SECONDS", default_value_t = 3600.0)]
    pub compute_budget_seconds: f64,

    /// Tables computed at once.
    #[arg(long, env = "GLORY_WORKERS", default_value_t = default_workers())]
    pub workers: usize,

    /// Computations that may wait for a worker; more are refused with 503.
    #[arg(long, env = "GLORY_MAX_QUEUE", default_value_t = 16)]
    pub max_queue: usize,

    /// Tables estimated to take at most this many seconds are computed while the POST waits;
    /// longer ones answer 202 with a job.
    #[arg(long, env = "GLORY_INLINE_SECONDS", default_value_t = 2.0)]
    pub inline_seconds: f64,

    /// Largest picture `GET /v1/render.png` renders, in pixels (width × height); larger ones are
    /// refused with 422.
    #[arg(long, env = "GLORY_RENDER_MAX_PIXELS", default_value_t = 4_000_000)]
    pub render_max_pixels: usize,

    /// Time limit of one request, seconds (a computation it started goes on).
    #[arg(long, env = "GLORY_REQUEST_TIMEOUT_S", default_value_t = 30.0)]
    pub request_timeout_s: f64,

    /// Seconds a connection may take to send a whole request head (request line and headers),
    /// idle kept-alive connections included; then it is closed.
    #[arg(long, env = "GLORY_HEADER_READ_TIMEOUT_S", default_value_t = 10.0)]
    pub header_read_timeout_s: f64,

    /// Largest accepted request body, bytes.
    #[arg(long, env = "GLORY_BODY_LIMIT_BYTES", default_value_t = 64 << 10)]
    pub body_limit_bytes: usize,

    /// Seconds that shutdown waits for running computations to finish and be stored.
    #[arg(long, env = "GLORY_SHUTDOWN_GRACE_S", default_value_t = 30.0)]
    pub shutdown_grace_s: f64,

    /// Seconds a replica's claim on a table it computes holds without renewal (renewed every
    /// third of it); when its owner dies, another replica takes the computation over this long
    /// after the last renewal. Keep it well above the store's latency and the replicas' clock skew.
    #[arg(long, env = "GLORY_LEASE_S", default_value_t = 15.0)]
    pub lease_s: f64,

    /// Seconds a job may go with nobody waiting for it or asking about it (polls, retried
    /// pictures) before it is cancelled.
    #[arg(long, env = "GLORY_JOB_GRACE_S", default_value_t = 60.0)]
    pub job_grace_s: f64,

    /// Tables estimated to take longer than this many seconds are split into wavelength chunks
    /// that every replica with a free worker helps compute.
    #[arg(long, env = "GLORY_CHUNK_S", default_value_t = 120.0)]
    pub chunk_s: f64,

    /// Wavelengths per chunk of a split table.
    #[arg(long, env = "GLORY_CHUNK_WAVELENGTHS", default_value_t = 4)]
    pub chunk_wavelengths: usize,

    /// Bearer token required by every route that starts a computation beyond what
    /// `--anonymous` allows (POST /v1/luts; GET /v1/render.png of a table not cached). Unset or
    /// empty: no token is checked. Prefer the environment variable (a flag shows in `ps`).
    #[arg(long, env = "GLORY_AUTH_TOKEN", hide_env_values = true)]
    pub auth_token: Option<String>,

    /// What a request without the bearer token may compute when a token is configured:
    /// `compute` (anything, within its client's budget), `preview` (computations estimated at
    /// most `--preview-seconds`, and what is cached), `cached` (only what is cached: tables in
    /// the memory tier or the store, and pictures from them). Default: `preview` with a token,
    /// `compute` without one (then every client is anonymous).
    #[arg(long, env = "GLORY_ANONYMOUS", value_enum)]
    pub anonymous: Option<AnonymousMode>,

    /// Public mode: a request without the bearer token (every request, when no token is set)
    /// starts no table computation at all; it gets cached tables and pictures, and approximate
    /// previews (`GET /v1/preview.png`). A refusal is 401 with a token configured, else 403.
    #[arg(long, env = "GLORY_PUBLIC", default_value_t = false)]
    pub public: bool,

    /// Largest estimated compute time, seconds, of a computation that a client without the
    /// token may start in `preview` mode (a small table), and of a picture's approximate preview
    /// (`GET /v1/preview.png`, for everyone).
    #[arg(long, env = "GLORY_PREVIEW_SECONDS", default_value_t = 2.0)]
    pub preview_seconds: f64,

    /// Estimated compute-seconds that one anonymous client (by address) may start per
    /// `--budget-window-s`: a token bucket, full at start, refilled evenly over the window;
    /// past it, 429 with `Retry-After`.
    #[arg(long, env = "GLORY_CLIENT_BUDGET_SECONDS", default_value_t = 3600.0)]
    pub client_budget_seconds: f64,

    /// The same budget for requests that carry the bearer token (all of them together).
    #[arg(long, env = "GLORY_TOKEN_BUDGET_SECONDS", default_value_t = 86400.0)]
    pub token_budget_seconds: f64,

    /// The window over which a client's budget refills, seconds.
    #[arg(long, env = "GLORY_BUDGET_WINDOW_S", default_value_t = 3600.0)]
    pub budget_window_s: f64,

    /// Key anonymous clients by the last address in `X-Forwarded-For` (set by a trusted proxy in
    /// front) rather than by the connection's peer address.
    #[arg(long, env = "GLORY_TRUST_FORWARDED_FOR", default_value_t = false)]
    pub trust_forwarded_for: bool,

    /// Threads of the rayon pool that builds heavy tables (estimated longer than
    /// `--inline-seconds`). Its threads run at a lower CPU priority (`--compute-nice`).
    #[arg(long, env = "GLORY_COMPUTE_THREADS", default_value_t = default_workers())]
    pub compute_threads: usize,

    /// Threads of the rayon pool that builds small tables (estimated at most
    /// `--inline-seconds`): a heavy job never runs on them.
    #[arg(long, env = "GLORY_SMALL_THREADS", default_value_t = default_workers())]
    pub small_threads: usize,

    /// Threads of the rayon pool that renders pictures.
    #[arg(long, env = "GLORY_RENDER_THREADS", default_value_t = default_workers())]
    pub render_threads: usize,

    /// Worker slots kept for small tables, beyond `--workers`: a heavy job cannot take them,
    /// and the queue keeps as many places for small tables.
    #[arg(long, env = "GLORY_RESERVED_WORKERS", default_value_t = 1)]
    pub reserved_workers: usize,

    /// Nice value (0 to 19) of the heavy pool's threads, so that serving and small tables go
    /// first on a busy machine. 0 leaves them as they are.
    #[arg(long, env = "GLORY_COMPUTE_NICE", default_value_t = 10)]
    pub compute_nice: i32,

    /// Bytes that running computations may hold at once, by their estimated peak: a
    /// computation waits in the queue until its estimate fits, and one larger than the whole
    /// budget is refused (422). Default: `--memory-budget-bytes`.
    #[arg(long, env = "GLORY_COMPUTE_MEMORY_BUDGET_BYTES")]
    pub compute_memory_budget_bytes: Option<u64>,

    /// Origins whose browser clients may call this service (CORS): `*` for any, or a
    /// comma-separated list such as `https://a.example,https://b.example`. Unset: no CORS
    /// headers are sent, and browsers keep pages of other origins out.
    #[arg(long, env = "GLORY_CORS_ORIGINS")]
    pub cors_origins: Option<String>,

    /// Log format.
    #[arg(long, env = "GLORY_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
}

/// What a request without the bearer token may compute (`--anonymous`).
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnonymousMode {
    /// Anything, within the client's budget.
    Compute,
    /// Computations estimated at most `--preview-seconds`, and whatever is cached.
    Preview,
    /// Only what is cached.
    Cached,
}

/// How log lines are written.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Config {
    /// The defaults (and environment), with the store at `store`: what tests start from.
    pub fn for_store(store: &str) -> Config {
        <Config as clap::Parser>::parse_from(["glory-server", "--store", store])
    }

    /// The configured bearer token, when one is set and not empty.
    pub fn token(&self) -> Option<&str> {
        self.auth_token.as_deref().filter(|t| !t.is_empty())
    }

    /// What a request without the token may compute: `--anonymous`, else `preview` with a
    /// token and `compute` without.
    pub fn anonymous_mode(&self) -> AnonymousMode {
        self.anonymous.unwrap_or(if self.token().is_some() {
            AnonymousMode::Preview
        } else {
            AnonymousMode::Compute
        })
    }

    /// Bytes that running computations may hold at once.
    pub fn compute_memory_budget(&self) -> u64 {
        self.compute_memory_budget_bytes
            .unwrap_or(self.memory_budget_bytes)
    }

    /// [`Config::request_timeout_s`] as a duration (at least 1 ms; non-finite means a day).
    pub fn request_timeout(&self) -> Duration {
        secs(self.request_timeout_s)
    }

    /// [`Config::header_read_timeout_s`] as a duration.
    pub fn header_read_timeout(&self) -> Duration {
        secs(self.header_read_timeout_s)
    }

    /// [`Config::lease_s`] as a duration.
    pub fn lease(&self) -> Duration {
        secs(self.lease_s)
    }

    /// [`Config::job_grace_s`] as a duration.
    pub fn job_grace(&self) -> Duration {
        secs(self.job_grace_s)
    }

    /// [`Config::shutdown_grace_s`] as a duration.
    pub fn shutdown_grace(&self) -> Duration {
        secs(self.shutdown_grace_s)
    }
}

fn secs(s: f64) -> Duration {
    if s.is_finite() {
        Duration::from_secs_f64(s.clamp(0.001, 86_400.0))
    } else {
        Duration::from_secs(86_400)
    }
}
