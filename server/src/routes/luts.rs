//! `POST /v1/luts` (get or compute a table, or a table family: `families.rs`) and
//! `GET|HEAD /v1/luts/{id}` (a stored table, or a family's manifest).
//!
//! Both negotiate the representation: the table file (`application/vnd.glory.lut`) unless
//! `Accept` prefers `application/json`, which gives the inspect view. Tables are immutable, so
//! `ETag` is the id and a GET may be cached for a year.

use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{Extension, Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use glory_format::TableId;
use serde_json::json;

use crate::AppState;
use crate::admission::Caller;
use crate::cache::CachedTable;
use crate::jobs::{Failure, Flight};
use crate::problem::{Problem, kinds};
use crate::source::CostedKey;

/// The table file's media type.
pub const LUT_MEDIA_TYPE: &str = "application/vnd.glory.lut";
/// `Cache-Control` of a table: it never changes.
pub const IMMUTABLE: &str = "public, max-age=31536000, immutable";

/// `POST /v1/luts`.
pub async fn create(
    State(state): State<AppState>,
    caller: Option<Extension<Caller>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    if !acceptable(&headers) {
        return not_acceptable("/v1/luts");
    }
    let json_view = wants_json(&headers);
    let body = match body {
        Ok(b) => b,
        Err(rejection) => {
            let status = rejection.status();
            let mut p = Problem::status(status).detail(rejection.body_text());
            if status == StatusCode::PAYLOAD_TOO_LARGE {
                p.limit = Some(state.config().body_limit_bytes as f64);
                p.unit = Some("bytes".into());
            }
            return p.instance("/v1/luts").into_response();
        }
    };
    // Read with every key at most once: serde_json alone would keep the last of two.
    let value = match glory_request::parse_json(&body) {
        Ok(v) => v,
        Err(glory_request::BodyError::NotJson(e)) => {
            return Problem::new(
                StatusCode::BAD_REQUEST,
                kinds::INVALID_BODY,
                "The body is not JSON",
            )
            .detail(e)
            .pointer("")
            .instance("/v1/luts")
            .into_response();
        }
        Err(glory_request::BodyError::Field(e)) => {
            return Problem::field(&e).instance("/v1/luts").into_response();
        }
    };
    let caller = caller.map_or_else(Caller::unknown, |Extension(c)| c);
    if glory_request::family::is_family_body(&value) {
        return crate::families::create(&state, &caller, &headers, &value).await;
    }
    let prepared = match glory_request::TableSpec::from_body(&value)
        .and_then(|spec| state.source().prepare(&spec))
    {
        Ok(p) => p,
        Err(e) => return Problem::field(&e).instance("/v1/luts").into_response(),
    };
    match obtain(&state, &caller, prepared, "/v1/luts").await {
        TableState::Ready(entry) => table_response(&entry, json_view, StatusCode::OK, false),
        TableState::Computing(flight) => await_or_accept(&state, flight, json_view).await,
        TableState::Refused(p) => p.into_response(),
    }
}

/// Where a table stands for a request that needs it: POST /v1/luts and GET /v1/render.png both
/// go through [`obtain`].
#[allow(clippy::large_enum_variant)] // a refusal is the answer; one is built per request.
pub(crate) enum TableState {
    /// In memory or in the store.
    Ready(Arc<CachedTable>),
    /// Being computed (joined, or started by this call).
    Computing(Flight),
    /// Over budget, the pool is full, or the store does not answer; `instance` is the path.
    Refused(Problem),
}

/// The table `prepared` names: 1. the memory tier, 2. a computation already running, 3. the
/// store, then 4. the cost check before any work, 5. the admission policy (`caller`'s token and
/// budget, the memory budget: admission.rs) and 6. one computation on the bounded pool, shared by
/// every identical request.
pub(crate) async fn obtain(
    state: &AppState,
    caller: &Caller,
    prepared: CostedKey,
    instance: &str,
) -> TableState {
    obtain_as(state, Some(caller), prepared, instance).await
}

/// [`obtain`] for a member of a table family, whose cost the family's admission paid: the
/// same tiers, the same cost check and the same shared computation, no second charge.
pub(crate) async fn obtain_prepaid(
    state: &AppState,
    prepared: CostedKey,
    instance: &str,
) -> TableState {
    obtain_as(state, None, prepared, instance).await
}

async fn obtain_as(
    state: &AppState,
    caller: Option<&Caller>,
    prepared: CostedKey,
    instance: &str,
) -> TableState {
    let id = prepared.id.clone();
    if let Some(entry) = state.cache().get(&id) {
        state.metrics().hit("memory");
        return TableState::Ready(entry);
    }
    state.metrics().miss("memory");
    if let Some(flight) = state.jobs().in_flight(&id) {
        return TableState::Computing(flight);
    }
    match state.lookup_store(&id).await {
        Ok(Some(entry)) => return TableState::Ready(entry),
        Ok(None) => {}
        // The store is down (logged and counted in `lookup_store`): compute locally and serve
        // from memory; `/readyz` says the service is degraded.
        Err(_) => {}
    }
    if let Some(p) = over_budget(state, &prepared) {
        state.metrics().refuse("over_budget");
        return TableState::Refused(p.instance(instance));
    }
    let peak = state.source().peak_bytes(&prepared);
    let admitted = match caller {
        Some(caller) => state
            .admission()
            .admit(state.config(), caller, &prepared, peak)
            .map(Some),
        None => Ok(None),
    };
    let charge = match admitted {
        Ok(c) => c,
        Err(p) => {
            state.metrics().refuse(match p.status {
                401 => "unauthorized",
                403 => "public",
                429 => "client_budget",
                _ => "over_budget",
            });
            return TableState::Refused(p.instance(instance));
        }
    };
    match state.jobs().join_or_start(state, prepared) {
        Ok(Ok(flight)) => {
            if !flight.started_here
                && let Some(charge) = charge
            {
                state.admission().refund(charge);
            }
            // Claimed (or found claimed) in the store first: any replica answers for its job.
            flight.settled().await;
            TableState::Computing(flight)
        }
        Ok(Err(entry)) => {
            if let Some(charge) = charge {
                state.admission().refund(charge);
            }
            TableState::Ready(entry)
        }
        Err(full) => {
            if let Some(charge) = charge {
                state.admission().refund(charge);
            }
            state.metrics().refuse("pool_full");
            TableState::Refused(
                Problem::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    kinds::BUSY,
                    "Every worker is busy and the queue is full",
                )
                .detail(format!(
                    "{} computations are running or queued; try again later",
                    state.jobs().pending()
                ))
                .retry_after(full.retry_after_s)
                .instance(instance),
            )
        }
    }
}

pub(crate) fn over_budget(state: &AppState, p: &CostedKey) -> Option<Problem> {
    let c = state.config();
    let refuse = |estimate: f64, limit: f64, unit: &str| {
        let mut pr = Problem::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            kinds::OVER_BUDGET,
            "The table would cost more than this server computes",
        )
        .detail(format!(
            "estimated {estimate:.3e} {unit}, limit {limit:.3e} {unit}; ask for fewer wavelengths, angles or smaller droplets"
        ))
        .pointer("");
        pr.estimate = Some(estimate);
        pr.limit = Some(limit);
        pr.unit = Some(unit.to_string());
        pr
    };
    // NaN estimates are refused too.
    if p.cost_units.is_nan() || p.cost_units > c.compute_budget {
        return Some(refuse(
            finite_or_max(p.cost_units),
            c.compute_budget,
            "cost units",
        ));
    }
    if p.estimated_seconds.is_nan() || p.estimated_seconds > c.compute_budget_seconds {
        return Some(refuse(
            finite_or_max(p.estimated_seconds),
            c.compute_budget_seconds,
            "seconds",
        ));
    }
    None
}

fn finite_or_max(x: f64) -> f64 {
    if x.is_finite() { x } else { f64::MAX }
}

/// Waits for a short computation (200 with the table), or answers 202 with the job for a long
/// one.
async fn await_or_accept(state: &AppState, flight: Flight, json_view: bool) -> Response {
    let job = flight.job.clone();
    if job.estimated_seconds <= state.config().inline_seconds {
        return match flight.wait().await {
            Ok(entry) => table_response(&entry, json_view, StatusCode::OK, false),
            Err(f) => failure_problem(&f, "/v1/luts").into_response(),
        };
    }
    let url = format!("/v1/jobs/{}", job.id);
    let body = json!({
        "id": job.table_id.as_str(),
        "job": url,
        "state": job.state().as_str(),
    });
    let mut resp = (StatusCode::ACCEPTED, axum::Json(body)).into_response();
    if let Ok(v) = HeaderValue::from_str(&url) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    resp
}

/// The problem for a computation that produced no table.
pub(crate) fn failure_problem(f: &Failure, instance: &str) -> Problem {
    match f {
        Failure::Compute(e) => {
            let mut p = Problem::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                kinds::COMPUTE_FAILED,
                "The table could not be computed",
            )
            .detail(glory_request::short_numbers(&e.message))
            .instance(instance);
            p.pointer = Some(e.pointer.clone().unwrap_or_default());
            p
        }
        Failure::Cancelled(why) => Problem::new(
            StatusCode::CONFLICT,
            crate::jobs::CANCELLED,
            "The table's job was cancelled",
        )
        .detail(why.clone())
        .instance(instance),
        // A bug: the log has it; the client gets a problem, not a hang.
        Failure::Internal(_) => Problem::status(StatusCode::INTERNAL_SERVER_ERROR)
            .detail("the table source failed; the log has the details")
            .instance(instance),
    }
}

fn store_unavailable(e: crate::StoreError) -> Problem {
    Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        kinds::STORE_UNAVAILABLE,
        "The table store does not answer",
    )
    .detail(e.to_string())
    .retry_after(5)
}

/// `GET /v1/luts/{id}` and `HEAD` (whose body the server leaves out, keeping the GET's
/// `Content-Length`).
pub async fn get(
    State(state): State<AppState>,
    headers: HeaderMap,
    path: Result<Path<String>, PathRejection>,
) -> Response {
    let raw = path.map(|Path(s)| s).unwrap_or_default();
    let id = match TableId::parse(&raw) {
        Ok(id) => id,
        Err(e) => {
            return Problem::not_found(format!("no such table: {e}"))
                .instance(format!("/v1/luts/{}", truncate(&raw, 80)))
                .into_response();
        }
    };
    if !acceptable(&headers) {
        return not_acceptable(&format!("/v1/luts/{id}"));
    }
    let json_view = wants_json(&headers);
    let etag = etag(&id, json_view);
    // The entry is looked up (and, from the store, decoded and checked) even for a matching
    // `If-None-Match`: the table is immutable, so the tag is current if the table exists, but a
    // corrupt entry does not exist — it is removed, and the answer is 404, never 304.
    match state.lookup(&id).await {
        Ok(Some(entry)) if if_none_match(&headers, &etag) => {
            let mut resp = StatusCode::NOT_MODIFIED.into_response();
            set_table_headers(resp.headers_mut(), &entry, &etag, true);
            resp
        }
        Ok(Some(entry)) if !json_view && headers.contains_key(header::RANGE) => {
            range_response(&entry, &headers, &etag)
        }
        Ok(Some(entry)) => table_response(&entry, json_view, StatusCode::OK, true),
        Ok(None) => {
            if let Some(resp) = crate::families::get(&state, &id, &headers).await {
                return resp;
            }
            Problem::not_found(format!("no table or table family {id} is stored"))
                .instance(format!("/v1/luts/{id}"))
                .into_response()
        }
        Err(e) => store_unavailable(e).into_response(),
    }
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

fn etag(id: &TableId, json_view: bool) -> String {
    if json_view {
        format!("\"{id}.json\"")
    } else {
        format!("\"{id}\"")
    }
}

/// True when `If-None-Match` lists `etag` (weak or strong) or is `*`.
pub(crate) fn if_none_match(headers: &HeaderMap, etag: &str) -> bool {
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .any(|t| t == "*" || t.strip_prefix("W/").unwrap_or(t) == etag)
}

/// True when `Accept` is absent or names, with a quality above 0, a representation a table
/// route can send: the table file, its JSON view, or a wildcard over either.
pub fn acceptable(headers: &HeaderMap) -> bool {
    accepts(headers, &["application/json", LUT_MEDIA_TYPE])
}

/// True when `Accept` is absent or names, with a quality above 0, one of `types` (each
/// `application/…`) or a wildcard over it (RFC 9110 §12.5.1).
pub(crate) fn accepts(headers: &HeaderMap, types: &[&str]) -> bool {
    let mut any = false;
    for v in headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
    {
        for range in v.split(',') {
            let mut parts = range.split(';');
            let mt = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            if mt.is_empty() {
                continue;
            }
            any = true;
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .filter_map(|q| q.trim().parse::<f64>().ok())
                .find(|q| q.is_finite())
                .unwrap_or(1.0);
            let known =
                matches!(mt.as_str(), "application/*" | "*/*") || types.contains(&mt.as_str());
            if known && q > 0.0 {
                return true;
            }
        }
    }
    !any
}

/// 406 for an `Accept` that names nothing a table route can send.
pub(crate) fn not_acceptable(instance: &str) -> Response {
    not_acceptable_as(
        instance,
        &format!(
            "a table is sent as {LUT_MEDIA_TYPE} (the file) or application/json (its inspect \
             view); the Accept header names neither"
        ),
        &format!("{LUT_MEDIA_TYPE}, application/json"),
    )
}

/// 406 problem at `instance`: `detail` says what the route sends, `allowed` lists its types.
pub(crate) fn not_acceptable_as(instance: &str, detail: &str, allowed: &str) -> Response {
    let mut p = Problem::new(
        StatusCode::NOT_ACCEPTABLE,
        "urn:glory:problem:not-acceptable",
        "No representation the request accepts",
    )
    .detail(detail)
    .pointer("")
    .instance(instance);
    p.allowed = Some(allowed.into());
    p.into_response()
}

/// One byte range of the table file (`Range: bytes=A-B`, `A-` or `-N`, RFC 9110 §14): 206 with
/// `Content-Range`; a range past the end is 416 with `Content-Range: bytes */LEN`. Several ranges,
/// another unit, or an `If-Range` that is not the table's tag give the whole file (200), as the
/// RFC allows.
fn range_response(entry: &Arc<CachedTable>, headers: &HeaderMap, etag: &str) -> Response {
    let whole = || table_response(entry, false, StatusCode::OK, true);
    if let Some(v) = headers.get(header::IF_RANGE) {
        if v.to_str().ok().map(str::trim) != Some(etag) {
            return whole();
        }
    }
    let len = entry.bytes.len() as u64;
    let Some(spec) = headers
        .get(header::RANGE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().strip_prefix("bytes="))
    else {
        return whole();
    };
    if spec.contains(',') {
        return whole();
    }
    let Some((a, b)) = spec.trim().split_once('-') else {
        return whole();
    };
    let (a, b) = (a.trim(), b.trim());
    let range = match (a.parse::<u64>(), b.parse::<u64>()) {
        (Ok(start), Ok(end)) if start <= end => Some((start, end.min(len.saturating_sub(1)))),
        (Ok(start), Err(_)) if b.is_empty() => Some((start, len.saturating_sub(1))),
        (Err(_), Ok(n)) if a.is_empty() && n > 0 => {
            Some((len.saturating_sub(n), len.saturating_sub(1)))
        }
        (Err(_), Ok(0)) if a.is_empty() => None,
        _ => return whole(),
    };
    let Some((start, end)) = range.filter(|&(s, e)| s < len && s <= e) else {
        let mut p = Problem::new(
            StatusCode::RANGE_NOT_SATISFIABLE,
            "urn:glory:problem:range-not-satisfiable",
            "The range is outside the table file",
        )
        .detail(format!("the table file is {len} bytes long"))
        .pointer("");
        p.limit = Some(len as f64);
        p.unit = Some("bytes".into());
        let mut resp = p.into_response();
        if let Ok(v) = HeaderValue::from_str(&format!("bytes */{len}")) {
            resp.headers_mut().insert(header::CONTENT_RANGE, v);
        }
        return resp;
    };
    let mut resp = Response::new(Body::from(entry.bytes.slice(start as usize..=end as usize)));
    *resp.status_mut() = StatusCode::PARTIAL_CONTENT;
    let h = resp.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(LUT_MEDIA_TYPE),
    );
    if let Ok(v) = HeaderValue::from_str(&format!("bytes {start}-{end}/{len}")) {
        h.insert(header::CONTENT_RANGE, v);
    }
    set_table_headers(h, entry, etag, true);
    resp
}

/// True when `Accept` gives `application/json` a higher quality than the table's media type.
pub fn wants_json(headers: &HeaderMap) -> bool {
    let mut json_q: f64 = 0.0;
    let mut lut_q: f64 = -1.0;
    let mut any = false;
    for v in headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
    {
        for range in v.split(',') {
            let mut parts = range.split(';');
            let mt = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .filter_map(|q| q.trim().parse::<f64>().ok())
                .find(|q| q.is_finite())
                .unwrap_or(1.0);
            any = true;
            match mt.as_str() {
                "application/json" => json_q = json_q.max(q),
                LUT_MEDIA_TYPE => lut_q = lut_q.max(q + 0.001),
                "application/*" | "*/*" => lut_q = lut_q.max(q),
                _ => {}
            }
        }
    }
    any && json_q > 0.0 && json_q > lut_q
}

/// The header that says whether the store holds a table (`false`: computed here, refused by the
/// store, served from memory only; it is computed again after this replica forgets it).
pub const GLORY_STORED: &str = "glory-stored";

fn set_table_headers(h: &mut HeaderMap, entry: &CachedTable, etag: &str, immutable: bool) {
    if let Ok(v) = HeaderValue::from_str(etag) {
        h.insert(header::ETAG, v);
    }
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/luts/{}", entry.id)) {
        h.insert(header::LOCATION, v);
    }
    h.insert(header::VARY, HeaderValue::from_static("accept"));
    if immutable {
        h.insert(header::CACHE_CONTROL, HeaderValue::from_static(IMMUTABLE));
    }
    h.insert(
        GLORY_STORED,
        HeaderValue::from_static(if entry.stored { "true" } else { "false" }),
    );
}

/// The table (or its JSON view) with its headers. The JSON view is built for HEAD too, so that
/// `Content-Length` is the GET's (the server leaves the body out).
fn table_response(
    entry: &Arc<CachedTable>,
    json_view: bool,
    status: StatusCode,
    immutable: bool,
) -> Response {
    let (ct, body) = if json_view {
        let body = Body::from(serde_json::to_vec(&json_view_of(entry)).unwrap_or_default());
        ("application/json", body)
    } else {
        (LUT_MEDIA_TYPE, Body::from(entry.bytes.clone()))
    };
    let mut resp = Response::new(body);
    *resp.status_mut() = status;
    let h = resp.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(ct));
    if !json_view {
        h.insert(header::ACCEPT_RANGES, HeaderValue::from_static("bytes"));
    }
    set_table_headers(h, entry, &etag(&entry.id, json_view), immutable);
    resp
}

/// The inspect view: the same JSON as `glory lut inspect --json` (one view, defined in the client
/// crate).
pub fn json_view_of(entry: &CachedTable) -> serde_json::Value {
    glory_format::json::table_json(&entry.table)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accept(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_str(v).unwrap());
        h
    }

    #[test]
    fn negotiation() {
        assert!(!wants_json(&HeaderMap::new()));
        assert!(wants_json(&accept("application/json")));
        assert!(!wants_json(&accept("*/*")));
        assert!(!wants_json(&accept("application/vnd.glory.lut")));
        assert!(!wants_json(&accept(
            "application/vnd.glory.lut, application/json"
        )));
        assert!(wants_json(&accept(
            "application/vnd.glory.lut;q=0.5, application/json"
        )));
        assert!(!wants_json(&accept("application/json;q=0")));
        assert!(!wants_json(&accept("text/html")));
    }

    #[test]
    fn acceptable_representations() {
        assert!(acceptable(&HeaderMap::new()));
        assert!(acceptable(&accept("*/*")));
        assert!(acceptable(&accept("text/html, application/*;q=0.1")));
        assert!(acceptable(&accept("application/json")));
        assert!(!acceptable(&accept("text/html")));
        assert!(!acceptable(&accept("image/png, application/json;q=0")));
    }

    #[test]
    fn etags() {
        let mut h = HeaderMap::new();
        h.insert(
            header::IF_NONE_MATCH,
            HeaderValue::from_static("\"a\", W/\"b\""),
        );
        assert!(if_none_match(&h, "\"a\""));
        assert!(if_none_match(&h, "\"b\""));
        assert!(!if_none_match(&h, "\"c\""));
    }
}
