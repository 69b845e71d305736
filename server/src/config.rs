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

    /// Bearer token required by the computing routes (POST /v1/luts); GETs stay public. Unset or
    /// empty: no token is checked. Prefer the environment variable (a flag shows in `ps`).
    #[arg(long, env = "GLORY_AUTH_TOKEN", hide_env_values = true)]
    pub auth_token: Option<String>,

    /// Log format.
    #[arg(long, env = "GLORY_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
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
