//! The HTTP client of a glory server (server/README.md, openapi.yaml): tables by parameters
//! (`POST /v1/luts`, following `202 Accepted` through `GET /v1/jobs/{job}`) or by id
//! (`GET /v1/luts/{id}`). A job's id is its table's, and any replica behind a load balancer
//! answers for it, so the polls need no affinity to the replica that took the POST.
//!
//! Nothing the server sends is trusted: every table is decoded (SHA-256 checksum, structure,
//! stored id = hash of the stored key) and must be the table asked for, and an `ETag`, when
//! present, must name it.
//!
//! **Retries.** A `503` (the server's pool is full, or its store is down), a `408` (its time limit
//! ran out; the computation goes on, and asking again joins it), a `502`/`504` from a
//! proxy in front of it, a `429`, and a connection that cannot be made or breaks before the
//! answer is read are tried again, up to [`ServerOptions::max_tries`] exchanges in all. The wait
//! before retry *k* is the server's `Retry-After` (delta-seconds) when it sent one, else an
//! exponential backoff `min(backoff_max, backoff_base · 2^(k−1))`; either is stretched by a
//! random factor (jitter) so that clients refused together do not come back together. A
//! `Retry-After` longer than [`ServerOptions::max_retry_after`] ends the tries at once. Other
//! answers are final: a problem (RFC 9457) becomes [`RemoteError::Problem`], whose one-line
//! message names the field at fault.
//!
//! **Timeouts.** [`ServerOptions::connect_timeout`] for the connection, and
//! [`ServerOptions::request_timeout`] for one whole exchange (connect, send, wait, receive); a
//! job is polled for at most [`ServerOptions::job_timeout`].
//!
//! Blocking, on purpose: the renderer and the CLI are synchronous (see client/README.md for the
//! choice of `ureq`).

use std::time::{Duration, Instant};

use glory_format::{Table, TableId, TableKey};
use ureq::http::{HeaderMap, StatusCode};

use crate::cache::verify;

/// The table file's media type (openapi.yaml).
pub const LUT_MEDIA_TYPE: &str = "application/vnd.glory.lut";
/// The media type of error bodies.
pub const PROBLEM_MEDIA_TYPE: &str = "application/problem+json";

/// How patient the client is.
#[derive(Debug, Clone)]
pub struct ServerOptions {
    /// Time to set up a connection.
    pub connect_timeout: Duration,
    /// Time for one whole exchange, from connecting to the last byte of the answer. Keep it above
    /// the server's request time limit (30 s by default), which bounds a POST that computes inline.
    pub request_timeout: Duration,
    /// Exchanges per request, first try included.
    pub max_tries: u32,
    /// First backoff wait.
    pub backoff_base: Duration,
    /// Longest backoff wait.
    pub backoff_max: Duration,
    /// Longest `Retry-After` the client waits; a longer one ends the tries.
    pub max_retry_after: Duration,
    /// Longest time to follow one job.
    pub job_timeout: Duration,
    /// Largest table accepted, bytes.
    pub max_table_bytes: u64,
}

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            connect_timeout: Duration::from_secs(5),
            request_timeout: Duration::from_secs(120),
            max_tries: 5,
            backoff_base: Duration::from_millis(250),
            backoff_max: Duration::from_secs(30),
            max_retry_after: Duration::from_secs(120),
            job_timeout: Duration::from_secs(4 * 3600),
            max_table_bytes: 512 << 20,
        }
    }
}

/// What the client is doing, for a progress display.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The server is computing the table: fraction done (0–1) and its estimate of the time left.
    Job {
        state: String,
        fraction: f64,
        eta_seconds: f64,
    },
    /// An exchange failed in a way worth another try; waiting `wait` before try `next_try`.
    Retrying {
        next_try: u32,
        wait: Duration,
        reason: String,
    },
}

/// Why a table could not be had from the server. Each displays as one line.
#[derive(Debug, Clone)]
pub enum RemoteError {
    /// The server URL is unusable.
    BadUrl { url: String, reason: String },
    /// No connection, after every try.
    Unreachable {
        url: String,
        reason: String,
        tries: u32,
    },
    /// An exchange took longer than allowed.
    Timeout { url: String, reason: String },
    /// The server stayed busy (503, 502, 504, 429) through every try.
    Busy {
        url: String,
        status: u16,
        tries: u32,
        retry_after_s: Option<u64>,
    },
    /// The server refused the request with a problem document.
    Problem {
        url: String,
        status: u16,
        title: String,
        detail: Option<String>,
        pointer: Option<String>,
        allowed: Option<String>,
    },
    /// An answer that does not follow the API.
    Protocol { url: String, reason: String },
    /// A table that is corrupt or not the one asked for.
    BadTable { url: String, reason: String },
    /// The server's computation failed.
    JobFailed { url: String, reason: String },
    /// The job did not finish within [`ServerOptions::job_timeout`].
    JobTimeout { url: String, after: Duration },
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

impl std::fmt::Display for RemoteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RemoteError::BadUrl { url, reason } => write!(f, "server URL {url:?}: {reason}"),
            RemoteError::Unreachable { url, reason, tries } => write!(
                f,
                "cannot reach the server at {url} ({tries} tries): {}",
                one_line(reason)
            ),
            RemoteError::Timeout { url, reason } => {
                write!(f, "{url}: no answer in time ({})", one_line(reason))
            }
            RemoteError::Busy {
                url,
                status,
                tries,
                retry_after_s,
            } => {
                write!(
                    f,
                    "{url}: the server is busy ({status}) after {tries} tries"
                )?;
                if let Some(s) = retry_after_s {
                    write!(f, "; it asks to retry after {s} s")?;
                }
                Ok(())
            }
            RemoteError::Problem {
                url,
                status,
                title,
                detail,
                pointer,
                allowed,
            } => {
                write!(f, "{url}: {status} {}", one_line(title))?;
                if let Some(d) = detail {
                    write!(f, ": {}", one_line(d))?;
                }
                if let Some(p) = pointer.as_deref().filter(|p| !p.is_empty()) {
                    write!(f, " [field {p}]")?;
                }
                if let Some(a) = allowed {
                    write!(f, " (allowed: {})", one_line(a))?;
                }
                Ok(())
            }
            RemoteError::Protocol { url, reason } => {
                write!(f, "{url}: unexpected answer: {}", one_line(reason))
            }
            RemoteError::BadTable { url, reason } => {
                write!(f, "{url}: bad table: {}", one_line(reason))
            }
            RemoteError::JobFailed { url, reason } => {
                write!(f, "{url}: the computation failed: {}", one_line(reason))
            }
            RemoteError::JobTimeout { url, after } => write!(
                f,
                "{url}: the computation did not finish within {} s",
                after.as_secs()
            ),
        }
    }
}

impl std::error::Error for RemoteError {}

/// A verified table from the server, with the file's bytes.
#[derive(Debug, Clone)]
pub struct Fetched {
    pub table: Table,
    pub bytes: Vec<u8>,
}

/// A glory server.
#[derive(Debug, Clone)]
pub struct Server {
    base: String,
    origin: String,
    agent: ureq::Agent,
    opts: ServerOptions,
}

/// One exchange's answer.
struct Answer {
    url: String,
    status: StatusCode,
    headers: HeaderMap,
    body: Vec<u8>,
}

/// What went wrong in one exchange, and whether another try may help.
enum Failed {
    /// A connection that could not be made or broke.
    Retry(String),
    Final(Box<RemoteError>),
}

impl Server {
    /// A server at `url` (`http://host:port`, optionally with a path prefix). `https://` needs the
    /// crate's `tls` feature.
    pub fn new(url: &str, opts: ServerOptions) -> Result<Server, RemoteError> {
        let bad = |reason: &str| RemoteError::BadUrl {
            url: url.to_string(),
            reason: reason.to_string(),
        };
        let trimmed = url.trim().trim_end_matches('/');
        let rest = if let Some(r) = trimmed.strip_prefix("http://") {
            r
        } else if let Some(r) = trimmed.strip_prefix("https://") {
            if !cfg!(feature = "tls") {
                return Err(bad(
                    "https needs glory built with the `tls` feature; use http:// or rebuild",
                ));
            }
            r
        } else {
            return Err(bad("expected http://HOST[:PORT]"));
        };
        let host_end = rest.find('/').unwrap_or(rest.len());
        let host = &rest[..host_end];
        if host.is_empty() || host.contains(['?', '#', '@', ' ']) {
            return Err(bad("expected http://HOST[:PORT]"));
        }
        if rest[host_end..].contains(['?', '#']) {
            return Err(bad("the URL may have a path prefix, not a query"));
        }
        let origin = trimmed[..trimmed.len() - rest.len() + host_end].to_string();
        let config = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_connect(Some(opts.connect_timeout))
            .timeout_per_call(Some(opts.request_timeout))
            .user_agent(concat!("glory/", env!("CARGO_PKG_VERSION")))
            .build();
        Ok(Server {
            base: trimmed.to_string(),
            origin,
            agent: ureq::Agent::new_with_config(config),
            opts,
        })
    }

    /// The server's base URL.
    pub fn url(&self) -> &str {
        &self.base
    }

    /// The options in force.
    pub fn options(&self) -> &ServerOptions {
        &self.opts
    }

    /// The table of `key` (whose id is `id`, as [`glory_request::prepare`] computes it): `POST
    /// /v1/luts` with the key's canonical fields, then, when the server answers `202`, the job
    /// polled at its estimated time left and the table fetched by id.
    pub fn fetch_key(
        &self,
        key: &TableKey,
        id: &TableId,
        progress: &(dyn Fn(Event) + Sync),
    ) -> Result<Fetched, RemoteError> {
        // The expanded key, not the user's spelling (`glory_request::key_body`).
        let body = glory_request::key_body(key);
        self.post_then_follow(
            &body,
            LUT_MEDIA_TYPE,
            Some(id.as_str()),
            progress,
            |a| self.table_from(a, id),
            |_, table| self.get_table(table, id, progress),
        )
    }

    /// `POST /v1/luts` with `body`, accepting `accept`: a `200` goes to `ready`; a `202`'s job
    /// (computing `id`, or else the id its URL names) is followed, and when it is done its id and
    /// the URL of its result go to `done`. Every replica on one store answers for every job (its
    /// id is the table's), so a poll through a load balancer finds it; a job that vanishes all
    /// the same (a server whose store is down restarted) is posted again, which rejoins or
    /// restarts the computation, a bounded number of times.
    fn post_then_follow<T>(
        &self,
        body: &serde_json::Value,
        accept: &str,
        id: Option<&str>,
        progress: &(dyn Fn(Event) + Sync),
        ready: impl Fn(&Answer) -> Result<T, RemoteError>,
        done: impl Fn(&str, &str) -> Result<T, RemoteError>,
    ) -> Result<T, RemoteError> {
        let body = serde_json::to_vec(body).map_err(|e| RemoteError::Protocol {
            url: self.base.clone(),
            reason: e.to_string(),
        })?;
        let url = format!("{}/v1/luts", self.base);
        let started = Instant::now();
        for _ in 0..self.opts.max_tries.max(1) {
            let a = self.exchange(&url, progress, |agent| {
                agent
                    .post(&url)
                    .header("accept", accept)
                    .content_type("application/json")
                    .send(&body[..])
            })?;
            match a.status.as_u16() {
                200 => return ready(&a),
                202 => {
                    let job = job_url(&a)?;
                    let job_id = match id {
                        Some(id) => id.to_string(),
                        None => job.rsplit('/').next().unwrap_or_default().to_string(),
                    };
                    if let Some(at) = self.follow_until_done(&job, &job_id, started, progress)? {
                        return done(&job_id, &at);
                    }
                }
                _ => return Err(unexpected(&a)),
            }
        }
        Err(RemoteError::Protocol {
            url,
            reason: "the job kept disappearing before it finished".into(),
        })
    }

    /// The table `id`: `GET /v1/luts/{id}`.
    pub fn fetch_id(
        &self,
        id: &TableId,
        progress: &(dyn Fn(Event) + Sync),
    ) -> Result<Fetched, RemoteError> {
        let url = format!("{}/v1/luts/{id}", self.base);
        self.get_table(&url, id, progress)
    }

    fn get_table(
        &self,
        url: &str,
        id: &TableId,
        progress: &(dyn Fn(Event) + Sync),
    ) -> Result<Fetched, RemoteError> {
        let a = self.exchange(url, progress, |agent| {
            agent.get(url).header("accept", LUT_MEDIA_TYPE).call()
        })?;
        if a.status != StatusCode::OK {
            return Err(unexpected(&a));
        }
        self.table_from(&a, id)
    }

    /// A table family's manifest (`glory-family/1`, its grids and its members' table ids, as
    /// JSON): `POST /v1/luts` with the family request `body` (openapi.yaml, `LutFamilyRequest`;
    /// [`glory_request::family::FamilySpec::from_body`] and
    /// [`glory_request::family::prepare_family`] check one as the server does), then,
    /// when the server answers `202`, its job followed and the manifest fetched by the family's
    /// id. The members are tables: [`Server::fetch_id`] of each id.
    pub fn fetch_family(
        &self,
        body: &serde_json::Value,
        progress: &(dyn Fn(Event) + Sync),
    ) -> Result<Vec<u8>, RemoteError> {
        self.post_then_follow(
            body,
            "application/json",
            None,
            progress,
            |a| manifest_from(a, None),
            |id, at| {
                let m = self.exchange(at, progress, |agent| {
                    agent.get(at).header("accept", "application/json").call()
                })?;
                if m.status != StatusCode::OK {
                    return Err(unexpected(&m));
                }
                manifest_from(&m, Some(id))
            },
        )
    }

    /// Polls `job` (the computation of `id`) until it is done (`Some`: the URL of its result),
    /// failed or cancelled (an error), or gone (`None`: post again).
    fn follow_until_done(
        &self,
        job: &str,
        id: &str,
        started: Instant,
        progress: &(dyn Fn(Event) + Sync),
    ) -> Result<Option<String>, RemoteError> {
        let url = self.resolve(job);
        loop {
            let a = self.exchange(&url, progress, |agent| {
                agent.get(&url).header("accept", "application/json").call()
            })?;
            match a.status.as_u16() {
                200 => {}
                404 => return Ok(None),
                _ => return Err(unexpected(&a)),
            }
            let v: serde_json::Value =
                serde_json::from_slice(&a.body).map_err(|e| RemoteError::Protocol {
                    url: url.clone(),
                    reason: format!("the job record is not JSON: {e}"),
                })?;
            let state = v["state"].as_str().unwrap_or("").to_string();
            let fraction = v["fraction"].as_f64().unwrap_or(0.0).clamp(0.0, 1.0);
            let eta = v["eta_seconds"]
                .as_f64()
                .filter(|e| e.is_finite() && *e >= 0.0)
                .unwrap_or(1.0);
            if v["id"].as_str() != Some(id) {
                return Err(RemoteError::Protocol {
                    url,
                    reason: format!("the job computes table {}, not {id}", v["id"]),
                });
            }
            progress(Event::Job {
                state: state.clone(),
                fraction,
                eta_seconds: eta,
            });
            match state.as_str() {
                "done" => {
                    let table = v["table"]
                        .as_str()
                        .map(|t| self.resolve(t))
                        .unwrap_or_else(|| format!("{}/v1/luts/{id}", self.base));
                    return Ok(Some(table));
                }
                "failed" | "cancelled" => {
                    return Err(RemoteError::JobFailed {
                        url,
                        reason: format!(
                            "{state}: {}",
                            v["error"].as_str().unwrap_or("no reason given")
                        ),
                    });
                }
                "queued" | "running" => {}
                other => {
                    return Err(RemoteError::Protocol {
                        url,
                        reason: format!("unknown job state {other:?}"),
                    });
                }
            }
            if started.elapsed() > self.opts.job_timeout {
                return Err(RemoteError::JobTimeout {
                    url,
                    after: self.opts.job_timeout,
                });
            }
            // Come back when the server expects to be done, but at least every few seconds
            // (estimates can be pessimistic) and not more often than ten times a second.
            std::thread::sleep(Duration::from_secs_f64(eta.clamp(0.1, 5.0)));
        }
    }

    /// A server path (`/v1/…`) as a URL; a full URL stays as it is.
    fn resolve(&self, path: &str) -> String {
        if path.starts_with("http://") || path.starts_with("https://") {
            path.to_string()
        } else if path.starts_with('/') {
            format!("{}{path}", self.origin)
        } else {
            format!("{}/{path}", self.base)
        }
    }

    /// The verified table in an answer.
    fn table_from(&self, a: &Answer, id: &TableId) -> Result<Fetched, RemoteError> {
        let bad = |reason: String| RemoteError::BadTable {
            url: a.url.clone(),
            reason,
        };
        let ct = header(&a.headers, "content-type").unwrap_or_default();
        if !ct.starts_with(LUT_MEDIA_TYPE) {
            return Err(RemoteError::Protocol {
                url: a.url.clone(),
                reason: format!("content type {ct:?}, expected {LUT_MEDIA_TYPE}"),
            });
        }
        if let Some(etag) = header(&a.headers, "etag") {
            let tag = etag.trim_start_matches("W/").trim_matches('"');
            if tag != id.as_str() {
                return Err(bad(format!("its ETag {etag} does not name table {id}")));
            }
        }
        let table = verify(id, &a.body).map_err(|reason| {
            bad(format!(
                "{reason} (the server may run another engine than this client's {})",
                glory_optics::ENGINE_VERSION
            ))
        })?;
        Ok(Fetched {
            table,
            bytes: a.body.clone(),
        })
    }

    /// One request, with retries: `send` makes the request on the agent.
    fn exchange(
        &self,
        url: &str,
        progress: &(dyn Fn(Event) + Sync),
        send: impl Fn(&ureq::Agent) -> Result<ureq::http::Response<ureq::Body>, ureq::Error>,
    ) -> Result<Answer, RemoteError> {
        let tries = self.opts.max_tries.max(1);
        let mut k = 1;
        loop {
            let (reason, status, retry_after_s) = match self.once(url, &send) {
                Ok(a) if matches!(a.status.as_u16(), 408 | 429 | 502 | 503 | 504) => {
                    let summary = problem_summary(&a.body)
                        .unwrap_or_else(|| a.status.canonical_reason().unwrap_or("").into());
                    let retry_after = header(&a.headers, "retry-after")
                        .and_then(|v| v.trim().parse::<u64>().ok());
                    (
                        format!("{} {summary}", a.status.as_u16()),
                        Some(a.status.as_u16()),
                        retry_after,
                    )
                }
                Ok(a) => return Ok(a),
                Err(Failed::Final(e)) => return Err(*e),
                Err(Failed::Retry(reason)) => (reason, None, None),
            };
            let give_up = |tries| match status {
                Some(status) => RemoteError::Busy {
                    url: url.to_string(),
                    status,
                    tries,
                    retry_after_s,
                },
                None => RemoteError::Unreachable {
                    url: url.to_string(),
                    reason: reason.clone(),
                    tries,
                },
            };
            if k >= tries {
                return Err(give_up(k));
            }
            let wait = match retry_after_s {
                Some(s) if Duration::from_secs(s) > self.opts.max_retry_after => {
                    return Err(give_up(k));
                }
                // At least what the server asked, and up to a fifth more.
                Some(s) => Duration::from_secs(s).mul_f64(1.0 + 0.2 * fastrand::f64()),
                None => backoff(&self.opts, k),
            };
            progress(Event::Retrying {
                next_try: k + 1,
                wait,
                reason,
            });
            std::thread::sleep(wait);
            k += 1;
        }
    }

    /// One exchange, the body read in full.
    fn once(
        &self,
        url: &str,
        send: &impl Fn(&ureq::Agent) -> Result<ureq::http::Response<ureq::Body>, ureq::Error>,
    ) -> Result<Answer, Failed> {
        let classify = |e: ureq::Error| -> Failed {
            use ureq::Error as E;
            let reason = e.to_string();
            match e {
                E::Timeout(ureq::Timeout::Connect) => Failed::Retry(format!(
                    "no connection within {:?}",
                    self.opts.connect_timeout
                )),
                E::Timeout(t) => Failed::Final(Box::new(RemoteError::Timeout {
                    url: url.to_string(),
                    reason: format!(
                        "{t:?} timeout; one exchange may take {:?}",
                        self.opts.request_timeout
                    ),
                })),
                E::Io(_) | E::ConnectionFailed | E::Protocol(_) => Failed::Retry(reason),
                E::HostNotFound => Failed::Final(Box::new(RemoteError::Unreachable {
                    url: url.to_string(),
                    reason: "host not found".into(),
                    tries: 1,
                })),
                E::BadUri(r) => Failed::Final(Box::new(RemoteError::BadUrl {
                    url: url.to_string(),
                    reason: r,
                })),
                E::BodyExceedsLimit(n) => Failed::Final(Box::new(RemoteError::Protocol {
                    url: url.to_string(),
                    reason: format!("the answer is larger than {n} bytes"),
                })),
                other => Failed::Final(Box::new(RemoteError::Protocol {
                    url: url.to_string(),
                    reason: other.to_string(),
                })),
            }
        };
        let mut resp = send(&self.agent).map_err(classify)?;
        let status = resp.status();
        let headers = resp.headers().clone();
        let body = resp
            .body_mut()
            .with_config()
            .limit(self.opts.max_table_bytes)
            .read_to_vec()
            .map_err(classify)?;
        Ok(Answer {
            url: url.to_string(),
            status,
            headers,
            body,
        })
    }
}

/// The manifest in an answer: JSON of format `glory-family/1`, of family `id` when it is known.
fn manifest_from(a: &Answer, id: Option<&str>) -> Result<Vec<u8>, RemoteError> {
    let bad = |reason: String| RemoteError::Protocol {
        url: a.url.clone(),
        reason,
    };
    let v: serde_json::Value = serde_json::from_slice(&a.body)
        .map_err(|e| bad(format!("the family manifest is not JSON: {e}")))?;
    if v["format"].as_str() != Some("glory-family/1") {
        return Err(bad(format!(
            "format {}, expected a glory-family/1 manifest",
            v["format"]
        )));
    }
    if let Some(id) = id
        && v["id"].as_str() != Some(id)
    {
        return Err(bad(format!(
            "the manifest is of family {}, not {id}",
            v["id"]
        )));
    }
    Ok(a.body.clone())
}

/// The exponential backoff before retry `k` (1-based), with "equal jitter": half fixed, half
/// random, so that the wait grows with `k` yet clients do not retry in step.
pub fn backoff(opts: &ServerOptions, k: u32) -> Duration {
    let full = opts
        .backoff_base
        .saturating_mul(1u32 << (k.saturating_sub(1)).min(20))
        .min(opts.backoff_max);
    full.mul_f64(0.5 + 0.5 * fastrand::f64())
}

fn header(h: &HeaderMap, name: &str) -> Option<String> {
    h.get(name).and_then(|v| v.to_str().ok()).map(str::to_owned)
}

fn job_url(a: &Answer) -> Result<String, RemoteError> {
    let from_body = serde_json::from_slice::<serde_json::Value>(&a.body)
        .ok()
        .and_then(|v| v["job"].as_str().map(str::to_owned));
    from_body
        .or_else(|| header(&a.headers, "location"))
        .ok_or_else(|| RemoteError::Protocol {
            url: a.url.clone(),
            reason: "202 without a job URL".into(),
        })
}

/// `title: detail` of a problem body.
fn problem_summary(body: &[u8]) -> Option<String> {
    let v: serde_json::Value = serde_json::from_slice(body).ok()?;
    let title = v["title"].as_str()?;
    Some(match v["detail"].as_str() {
        Some(d) => format!("{title}: {d}"),
        None => title.to_string(),
    })
}

/// A final answer that is not the one expected: the server's problem when it sent one.
fn unexpected(a: &Answer) -> RemoteError {
    let status = a.status.as_u16();
    let ct = header(&a.headers, "content-type").unwrap_or_default();
    if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&a.body)
        && (ct.starts_with(PROBLEM_MEDIA_TYPE) || v["title"].is_string())
    {
        let s = |k: &str| v[k].as_str().map(str::to_owned);
        return RemoteError::Problem {
            url: a.url.clone(),
            status,
            title: s("title")
                .unwrap_or_else(|| a.status.canonical_reason().unwrap_or("error").to_string()),
            detail: s("detail"),
            pointer: s("pointer"),
            allowed: s("allowed"),
        };
    }
    RemoteError::Protocol {
        url: a.url.clone(),
        reason: format!(
            "status {status}{}",
            std::str::from_utf8(&a.body)
                .ok()
                .filter(|t| !t.trim().is_empty())
                .map(|t| format!(": {}", t.chars().take(200).collect::<String>()))
                .unwrap_or_default()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_are_checked_and_split_into_base_and_origin() {
        let s = Server::new("http://127.0.0.1:8080/", ServerOptions::default()).unwrap();
        assert_eq!(s.url(), "http://127.0.0.1:8080");
        assert_eq!(s.resolve("/v1/jobs/x"), "http://127.0.0.1:8080/v1/jobs/x");
        let p = Server::new("http://h:1/glory", ServerOptions::default()).unwrap();
        assert_eq!(p.origin, "http://h:1");
        assert_eq!(p.resolve("/v1/luts/a"), "http://h:1/v1/luts/a");
        for bad in ["", "localhost:8080", "ftp://h", "http://", "http://h/?q=1"] {
            assert!(
                matches!(
                    Server::new(bad, ServerOptions::default()),
                    Err(RemoteError::BadUrl { .. })
                ),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn backoff_grows_is_capped_and_jittered() {
        let o = ServerOptions {
            backoff_base: Duration::from_millis(100),
            backoff_max: Duration::from_millis(1000),
            ..Default::default()
        };
        for k in 1..12 {
            let full = (100u64 << (k - 1)).min(1000);
            for _ in 0..20 {
                let w = backoff(&o, k).as_secs_f64() * 1000.0;
                assert!(
                    w >= full as f64 * 0.5 - 1e-9 && w <= full as f64 + 1e-9,
                    "{k}: {w}"
                );
            }
        }
        let waits: Vec<_> = (0..20).map(|_| backoff(&o, 3)).collect();
        assert!(waits.iter().any(|w| *w != waits[0]), "no jitter");
    }

    #[test]
    fn problems_read_as_one_line_naming_the_field() {
        let e = RemoteError::Problem {
            url: "http://h/v1/luts".into(),
            status: 422,
            title: "A request field is missing or out of range".into(),
            detail: Some("distribution: reff_um\nmust be positive".into()),
            pointer: Some("/distribution".into()),
            allowed: Some("gamma:…".into()),
        };
        let s = e.to_string();
        assert_eq!(s.lines().count(), 1);
        assert!(
            s.contains("[field /distribution]") && s.contains("422"),
            "{s}"
        );
    }
}
