//! Who may start a computation: one policy for every route that can start one.
//!
//! `POST /v1/luts` and `GET /v1/render.png` (a picture whose table is not cached) both reach
//! [`crate::routes::luts::obtain`], which asks [`Admission::admit`] before it starts anything.
//! Nothing else starts a computation. A lookup that finds its table (memory, store, or a
//! computation already running, which it joins) is never refused here: serving what exists is
//! free.
//!
//! 1. **Who.** The [`Caller`] of every request is set by [`identify`]: *authorised* when the
//!    bearer token is configured and given (or when none is configured: then everyone is an
//!    anonymous client of equal standing), keyed by its address otherwise (the connection's
//!    peer, or the last `X-Forwarded-For` hop with `--trust-forwarded-for`).
//! 2. **What anonymous callers may start** with a token configured (`--anonymous`): `compute`
//!    (anything within the budget), `preview` (computations estimated at most
//!    `--preview-seconds`), `cached` (nothing). A refusal is 401 with `WWW-Authenticate`.
//! 3. **How much.** Every client has a token bucket of estimated compute-seconds,
//!    `--client-budget-seconds` (the token's holders together: `--token-budget-seconds`) per
//!    `--budget-window-s`, full at start and refilled evenly. Starting a computation takes its
//!    estimate out; past the budget the answer is 429 with `Retry-After` (the seconds until the
//!    bucket holds the estimate again) and a problem with `estimate`, `limit`, `unit`.
//! 4. **Memory.** A computation whose estimated peak memory is larger than the whole compute
//!    memory budget is refused (422, `unit: bytes`); others wait in the queue until their peak
//!    fits beside the running ones ([`crate::pools`]).

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::Mutex;
use std::time::Instant;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{HeaderMap, StatusCode};
use axum::middleware::Next;
use axum::response::Response;

use crate::AppState;
use crate::auth;
use crate::config::{AnonymousMode, Config};
use crate::problem::{Problem, kinds};
use crate::source::CostedKey;

/// Problem type of a client past its compute budget (429).
pub const RATE_LIMITED: &str = "urn:glory:problem:rate-limited";

/// Problem type of a computation refused in public mode without a token configured (403).
pub const PUBLIC_MODE: &str = "urn:glory:problem:public-mode";

/// Most client buckets kept; beyond it the fullest (those that would refill to the budget
/// anyway) are forgotten first.
pub const MAX_CLIENTS: usize = 100_000;

/// Who sent a request, as the policy sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Caller {
    /// Whether the request may do what the token allows (always true without a token).
    pub authorised: bool,
    /// The key of its budget: `token` for the token's holders, else `ip:<address>`.
    pub key: String,
}

impl Caller {
    /// A caller with no address known (a request that did not come through the accept loop).
    pub fn unknown() -> Caller {
        Caller {
            authorised: false,
            key: "ip:unknown".into(),
        }
    }
}

/// Middleware: sets the request's [`Caller`] (read by the routes that can start computations),
/// and answers 401 to a method other than GET, HEAD, OPTIONS without the token when one is
/// configured, before any body is read.
pub async fn identify(State(state): State<AppState>, mut req: Request, next: Next) -> Response {
    let config = state.config();
    let peer = req
        .extensions()
        .get::<ConnectInfo<SocketAddr>>()
        .map(|c| c.0.ip());
    let token = auth::given_token(req.headers());
    let caller = caller_of(config, token, peer, req.headers());
    if let Some(want) = config.token() {
        if !auth::is_public(req.method()) && !caller.authorised {
            return auth::refuse(req.uri().path(), token, want);
        }
    }
    req.extensions_mut().insert(caller);
    next.run(req).await
}

/// The caller of a request that gave `token` (if any), from `peer`, with these headers.
pub fn caller_of(
    config: &Config,
    token: Option<&str>,
    peer: Option<IpAddr>,
    headers: &HeaderMap,
) -> Caller {
    let authorised = match (config.token(), token) {
        (None, _) => true,
        (Some(want), Some(t)) => auth::constant_time_eq(t.as_bytes(), want.as_bytes()),
        (Some(_), None) => false,
    };
    if authorised && config.token().is_some() {
        return Caller {
            authorised,
            key: "token".into(),
        };
    }
    let forwarded = config
        .trust_forwarded_for
        .then(|| forwarded_for(headers))
        .flatten();
    let addr = forwarded.or(peer);
    Caller {
        authorised,
        key: addr.map_or_else(|| "ip:unknown".into(), |a| format!("ip:{a}")),
    }
}

/// The last address of `X-Forwarded-For` (the one the trusted proxy in front appended).
fn forwarded_for(headers: &HeaderMap) -> Option<IpAddr> {
    headers
        .get_all("x-forwarded-for")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .filter_map(|s| s.trim().parse::<IpAddr>().ok())
        .next_back()
}

/// A token bucket of compute-seconds.
#[derive(Debug, Clone, Copy)]
struct Bucket {
    level: f64,
    at: Instant,
}

/// The per-client budgets.
pub struct Admission {
    buckets: Mutex<HashMap<String, Bucket>>,
}

/// What [`Admission::admit`] took: given back with [`Admission::refund`] when the computation
/// was not started after all (it was joined, or found cached).
#[derive(Debug, Clone)]
pub struct Charge {
    key: String,
    seconds: f64,
}

impl Default for Admission {
    fn default() -> Self {
        Self::new()
    }
}

impl Admission {
    /// No client has spent anything.
    pub fn new() -> Admission {
        Admission {
            buckets: Mutex::new(HashMap::new()),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Bucket>> {
        self.buckets.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// May `caller` start the computation `prepared`, whose peak memory is estimated at
    /// `peak_bytes`? On yes, its estimate is taken from the caller's budget.
    #[allow(clippy::result_large_err)] // the problem is the answer; it is built once.
    pub fn admit(
        &self,
        config: &Config,
        caller: &Caller,
        prepared: &CostedKey,
        peak_bytes: f64,
    ) -> Result<Charge, Problem> {
        self.admit_cost(
            config,
            caller,
            &format!("the table {}", prepared.id),
            prepared.estimated_seconds,
            peak_bytes,
        )
    }

    /// [`Admission::admit`] for `what` (e.g. "the family <id>", in messages), estimated at
    /// `seconds` with a peak of `peak_bytes`: a table family is admitted as one request.
    #[allow(clippy::result_large_err)] // the problem is the answer; it is built once.
    pub fn admit_cost(
        &self,
        config: &Config,
        caller: &Caller,
        what: &str,
        seconds: f64,
        peak_bytes: f64,
    ) -> Result<Charge, Problem> {
        let seconds = finite_nonneg(seconds);
        if config.public && !(caller.authorised && config.token().is_some()) {
            let detail = format!(
                "{what} is not cached; this server is in public mode and serves cached \
                 tables and pictures, and approximate previews (GET /v1/preview.png), only"
            );
            return Err(if config.token().is_some() {
                needs_token(detail)
            } else {
                Problem::new(
                    StatusCode::FORBIDDEN,
                    PUBLIC_MODE,
                    "This server computes no tables",
                )
                .detail(detail)
            });
        }
        if !caller.authorised {
            match config.anonymous_mode() {
                AnonymousMode::Compute => {}
                AnonymousMode::Preview if seconds <= config.preview_seconds => {}
                AnonymousMode::Preview => {
                    return Err(needs_token(format!(
                        "{what} is not cached and is estimated at {} s; without a bearer \
                         token this server computes only tables estimated at most {} s",
                        glory_request::estimate(seconds),
                        glory_request::short(config.preview_seconds)
                    ))
                    .estimate(seconds, config.preview_seconds, "seconds"));
                }
                AnonymousMode::Cached => {
                    return Err(needs_token(format!(
                        "{what} is not cached; without a bearer token this server serves \
                         cached tables and pictures only"
                    )));
                }
            }
        }
        let budget = config.compute_memory_budget() as f64;
        if peak_bytes > budget {
            return Err(Problem::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                kinds::OVER_BUDGET,
                "The table would need more memory than this server computes with",
            )
            .detail(format!(
                "estimated peak {} bytes, limit {} bytes; ask for fewer wavelengths or angles",
                glory_request::estimate(peak_bytes),
                glory_request::short(budget)
            ))
            .pointer("")
            .estimate(peak_bytes, budget, "bytes"));
        }
        self.charge(config, caller, seconds, what)
    }

    /// Takes `seconds` of estimated computation (`what`, named in a refusal) from `caller`'s
    /// budget, or refuses with 429: the per-client half of [`Admission::admit`], and all that an
    /// approximate preview asks.
    #[allow(clippy::result_large_err)] // the problem is the answer; it is built once.
    pub fn charge(
        &self,
        config: &Config,
        caller: &Caller,
        seconds: f64,
        what: &str,
    ) -> Result<Charge, Problem> {
        let seconds = finite_nonneg(seconds);
        let capacity = if caller.key == "token" {
            config.token_budget_seconds
        } else {
            config.client_budget_seconds
        };
        let capacity = finite_nonneg(capacity);
        let window = finite_nonneg(config.budget_window_s).max(1e-3);
        let rate = capacity / window;
        let now = Instant::now();
        let mut buckets = self.lock();
        if buckets.len() >= MAX_CLIENTS && !buckets.contains_key(&caller.key) {
            // Forget the buckets that are full by now: they hold nothing worth keeping.
            buckets
                .retain(|_, b| b.level + rate * now.duration_since(b.at).as_secs_f64() < capacity);
        }
        let b = buckets.entry(caller.key.clone()).or_insert(Bucket {
            level: capacity,
            at: now,
        });
        let level = (b.level + rate * now.duration_since(b.at).as_secs_f64()).min(capacity);
        if level + 1e-9 < seconds {
            let wait = if seconds > capacity || rate <= 0.0 {
                window
            } else {
                (seconds - level) / rate
            };
            b.level = level;
            b.at = now;
            return Err(Problem::new(
                StatusCode::TOO_MANY_REQUESTS,
                RATE_LIMITED,
                "This client has spent its compute budget for now",
            )
            .detail(format!(
                "{what} is estimated at {} s of computation; this client may start {} s \
                 per {} s and has {} s left; retry after {} s",
                glory_request::estimate(seconds),
                glory_request::short(capacity),
                glory_request::short(window),
                glory_request::short(level.max(0.0).floor()),
                wait.ceil()
            ))
            .retry_after((wait.ceil() as u64).clamp(1, 86_400))
            .estimate(seconds, capacity, "seconds"));
        }
        b.level = level - seconds;
        b.at = now;
        Ok(Charge {
            key: caller.key.clone(),
            seconds,
        })
    }

    /// Gives back what `charge` took.
    pub fn refund(&self, charge: Charge) {
        if let Some(b) = self.lock().get_mut(&charge.key) {
            b.level += charge.seconds;
        }
    }

    /// Gives back what `charge` took but `spent` did not use (a family charged its most, which
    /// built fewer members).
    pub fn refund_unspent(&self, charge: &Charge, spent: f64) {
        let back = (charge.seconds - finite_nonneg(spent)).max(0.0);
        if let Some(b) = self.lock().get_mut(&charge.key) {
            b.level += back;
        }
    }

    /// Compute-seconds `key` may still start now (for tests and logs), or `None` when it has
    /// spent nothing.
    pub fn left(&self, config: &Config, key: &str) -> Option<f64> {
        let capacity = if key == "token" {
            config.token_budget_seconds
        } else {
            config.client_budget_seconds
        };
        let rate = capacity / config.budget_window_s.max(1e-3);
        self.lock()
            .get(key)
            .map(|b| (b.level + rate * b.at.elapsed().as_secs_f64()).min(capacity))
    }
}

fn needs_token(detail: String) -> Problem {
    Problem::new(
        StatusCode::UNAUTHORIZED,
        auth::UNAUTHORIZED,
        "A bearer token is required",
    )
    .detail(detail)
}

fn finite_nonneg(x: f64) -> f64 {
    if x.is_finite() { x.max(0.0) } else { f64::MAX }
}

trait Estimate {
    fn estimate(self, estimate: f64, limit: f64, unit: &str) -> Self;
}

impl Estimate for Problem {
    fn estimate(mut self, estimate: f64, limit: f64, unit: &str) -> Problem {
        self.estimate = Some(estimate);
        self.limit = Some(limit);
        self.unit = Some(unit.into());
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glory_format::synthetic;

    fn key(seconds: f64) -> CostedKey {
        let t = synthetic::table(2, 3, glory_format::Precision::F32);
        CostedKey {
            key: t.key.clone(),
            id: t.id.clone(),
            estimated_seconds: seconds,
            cost_units: 1.0,
        }
    }

    fn anon(ip: &str) -> Caller {
        Caller {
            authorised: true,
            key: format!("ip:{ip}"),
        }
    }

    #[test]
    fn a_client_spends_its_budget_and_others_keep_theirs() {
        let mut c = Config::for_store("/tmp/unused");
        c.client_budget_seconds = 100.0;
        c.budget_window_s = 3600.0;
        let a = Admission::new();
        assert!(a.admit(&c, &anon("1.2.3.4"), &key(60.0), 0.0).is_ok());
        let p = a.admit(&c, &anon("1.2.3.4"), &key(60.0), 0.0).unwrap_err();
        assert_eq!(p.status, 429);
        // 20 s missing at 100 s per hour: 720 s.
        let retry = p.retry_after.unwrap();
        assert!((719..=721).contains(&retry), "{retry}");
        assert!(a.admit(&c, &anon("5.6.7.8"), &key(60.0), 0.0).is_ok());
        // A refund gives the seconds back.
        let ch = a.admit(&c, &anon("9.9.9.9"), &key(100.0), 0.0).unwrap();
        a.refund(ch);
        assert!(a.admit(&c, &anon("9.9.9.9"), &key(100.0), 0.0).is_ok());
    }

    #[test]
    fn anonymous_modes() {
        let mut c = Config::for_store("/tmp/unused");
        c.auth_token = Some("t".into());
        let nobody = Caller {
            authorised: false,
            key: "ip:1.1.1.1".into(),
        };
        let a = Admission::new();
        assert_eq!(c.anonymous_mode(), AnonymousMode::Preview);
        assert!(a.admit(&c, &nobody, &key(1.0), 0.0).is_ok());
        assert_eq!(
            a.admit(&c, &nobody, &key(10.0), 0.0).unwrap_err().status,
            401
        );
        c.anonymous = Some(AnonymousMode::Cached);
        assert_eq!(
            a.admit(&c, &nobody, &key(0.0), 0.0).unwrap_err().status,
            401
        );
        c.anonymous = Some(AnonymousMode::Compute);
        assert!(a.admit(&c, &nobody, &key(10.0), 0.0).is_ok());
    }

    #[test]
    fn memory_over_the_whole_budget_is_refused() {
        let mut c = Config::for_store("/tmp/unused");
        c.compute_memory_budget_bytes = Some(1000);
        let p = Admission::new()
            .admit(&c, &anon("1.1.1.1"), &key(1.0), 2000.0)
            .unwrap_err();
        assert_eq!((p.status, p.unit.as_deref()), (422, Some("bytes")));
    }

    #[test]
    fn callers() {
        let mut c = Config::for_store("/tmp/unused");
        let mut h = HeaderMap::new();
        h.insert("x-forwarded-for", "10.0.0.1, 192.0.2.7".parse().unwrap());
        let peer = Some("127.0.0.1".parse().unwrap());
        assert_eq!(caller_of(&c, None, peer, &h).key, "ip:127.0.0.1");
        c.trust_forwarded_for = true;
        assert_eq!(caller_of(&c, None, peer, &h).key, "ip:192.0.2.7");
        c.auth_token = Some("secret".into());
        let t = caller_of(&c, Some("secret"), peer, &h);
        assert!(t.authorised && t.key == "token");
        assert!(!caller_of(&c, Some("wrong"), peer, &h).authorised);
    }
}
