//! `GET /v1/render.png`: a glory picture for a parameter set, through the one renderer.
//!
//! The query string's parameters are the fields of [`PictureSpec`] (the CLI's `glory render`
//! flags, same names and meanings); [`picture::plan`] checks them and names the table the scene
//! needs. That table comes through the same path as `POST /v1/luts` ([`luts::obtain`]: memory,
//! a running computation, the store, the cost check, one computation on the bounded pool). A
//! table that is not ready and is estimated to take longer than `--inline-seconds` is not
//! waited for: the computation starts and the answer is 503 with `Retry-After` and a problem
//! naming the job, so a page can show progress and retry.
//!
//! Rendering runs on a blocking thread (the renderer's rayon pool does the pixels), at most
//! `--workers` pictures at once. The PNG is kept in the memory tier under the SHA-256 of the
//! renderer's version, the table id (which holds the engine version) and
//! [`PicturePlan::canonical_query`]; that hash is the `ETag`, and since equal hashes mean equal
//! bytes, the response is immutable and `If-None-Match` answers 304 without rendering.

use std::sync::Arc;
use std::time::Instant;

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use glory_render::picture::{self, PicturePlan, PictureSpec};
use serde_json::json;
use sha2::{Digest, Sha256};

use crate::AppState;
use crate::admission::Caller;
use crate::cache::{CachedPicture, CachedTable};
use crate::problem::{PROBLEM_JSON, Problem, kinds};
use crate::routes::luts::{self, IMMUTABLE, TableState};

/// The route's path, the `instance` of its problems.
const PATH: &str = "/v1/render.png";

/// Problem type of the 503 answered while the picture's table is computed.
pub const COMPUTING: &str = "urn:glory:problem:computing";
/// Problem type of a picture the renderer refused.
pub const RENDER_FAILED: &str = "urn:glory:problem:render-failed";

/// Longest `Retry-After` while a table is computed, seconds: a page should come back often
/// enough to show progress.
const MAX_RETRY_AFTER_S: u64 = 30;

/// `GET /v1/render.png` (and `HEAD`).
pub async fn get(State(state): State<AppState>, req: Request) -> Response {
    // The request itself, not extractors that copy its headers, caller and query: a cached
    // picture is answered from them without an allocation of its own.
    let headers = req.headers();
    let m = state.metrics();
    let raw = req.uri().query().unwrap_or_default();
    // A query seen before (its parameters in any order) is served before any planning: the
    // normalised query names the picture's key, and the key its bytes.
    // The query exactly as sent is tried first (a page or a client repeats its own spelling),
    // then its normalised form.
    let exact = state.cache().picture_of_query(raw);
    let normalised = if exact.is_some() {
        None
    } else {
        normalised_query(raw)
    };
    if let Some((key, picture)) = exact.or_else(|| {
        normalised
            .as_deref()
            .and_then(|q| state.cache().picture_of_query(q))
    }) {
        if lists_key(headers, &key) {
            m.render_outcome("not_modified");
            return not_modified(&format!("\"{key}\""), None);
        }
        if let Some(p) = picture {
            m.render_outcome("cached");
            return cached_png_response(&p);
        }
    }
    let refuse = |p: Problem| {
        m.render_outcome("refused");
        p.instance(PATH).into_response()
    };
    let spec = match serde_urlencoded::from_str::<PictureSpec>(raw) {
        Ok(spec) => spec,
        Err(e) => return refuse(query_problem(&e, raw)),
    };
    let plan = match picture::plan(&spec) {
        Ok(p) => p,
        Err(e) => return refuse(Problem::field(&e)),
    };
    let (w, h) = (plan.scene.camera.width, plan.scene.camera.height);
    let limit = state.config().render_max_pixels;
    if w.saturating_mul(h) > limit {
        state.metrics().refuse("over_budget");
        return refuse(over_pixel_budget(w, h, limit));
    }
    // Every table the scene needs (two for a fog of two regions), prepared as a POST would be.
    let mut prepared = Vec::new();
    for t in plan.tables() {
        match state.source().prepare(t) {
            Ok(p) => prepared.push(p),
            Err(mut e) => {
                // The angle grid is derived from the field of view.
                if e.pointer == "/angles_deg" {
                    e.pointer = "/fov_deg".into();
                }
                return refuse(Problem::field(&e));
            }
        }
    }
    let ids: Vec<&str> = prepared.iter().map(|p| p.id.as_str()).collect();
    let tables = ids.join("+");
    let key = picture_key(&tables, &plan.canonical_query());
    let etag = format!("\"{key}\"");
    if let Some(q) = normalised {
        if q != raw {
            state.cache().remember_query(raw.to_string(), &key);
        }
        state.cache().remember_query(q, &key);
    }

    // Equal keys mean equal bytes: a matching tag needs no rendering.
    if luts::if_none_match(headers, &etag) {
        m.render_outcome("not_modified");
        return not_modified(&etag, Some(&tables));
    }
    if let Some(p) = state.cache().get_picture(&key) {
        m.render_outcome("cached");
        return cached_png_response(&p);
    }

    let caller = req
        .extensions()
        .get::<Caller>()
        .cloned()
        .unwrap_or_else(Caller::unknown);
    // Every table is asked for before the answer: a picture whose tables are not ready starts
    // them all (the ring slice and the whole-sphere tables compute side by side), and its 503
    // names the first that is still computing.
    let mut entries = Vec::new();
    let mut computing = None;
    for p in prepared {
        let entry = match luts::obtain(&state, &caller, p, PATH).await {
            TableState::Ready(entry) => entry,
            TableState::Refused(mut p) => {
                // A picture refused for want of the token (or in public mode) may still be
                // previewed.
                if matches!(p.status, 401 | 403) {
                    p.preview = Some(preview_url(raw));
                }
                return refuse(p);
            }
            TableState::Computing(flight) => {
                if flight.job.estimated_seconds > state.config().inline_seconds {
                    computing.get_or_insert(flight.job.clone());
                    continue;
                }
                match flight.wait().await {
                    Ok(entry) => entry,
                    Err(f) => {
                        m.render_outcome("failed");
                        return luts::failure_problem(&f, PATH).into_response();
                    }
                }
            }
        };
        entries.push(entry);
    }
    if let Some(job) = computing {
        m.render_outcome("computing");
        return computing_response(&job, raw);
    }

    match render(&state, plan, entries).await {
        Ok(png) => {
            m.render_outcome("rendered");
            // Kept in a memory file, the picture is sent by the kernel without a copy.
            let png = crate::memfile::bytes(&png).unwrap_or(png);
            let picture = Arc::new(CachedPicture::new(key, png, tables));
            state.remember_picture(picture.clone());
            cached_png_response(&picture)
        }
        Err(p) => {
            m.render_outcome("failed");
            p.instance(PATH).into_response()
        }
    }
}

/// The answer to a plain `GET` of a picture query seen before and still kept, made before the
/// router and its middleware (`crate::conn` asks first): the same bytes and headers as through
/// them, the request counted in the same metrics, its `X-Request-Id` echoed or made. `None`
/// (the request then goes the whole way) for anything else: another method or path, a
/// conditional request, a configured CORS policy or a head over the limits, so that every
/// behaviour of the middleware holds wherever it has something to do. The per-request log line
/// is the trace layer's (`lib.rs`): the same span, target, message and fields.
pub(crate) fn answer_cached<B>(state: &AppState, req: &axum::http::Request<B>) -> Option<Response> {
    if req.method() != axum::http::Method::GET || req.uri().path() != PATH {
        return None;
    }
    let headers = req.headers();
    if headers.contains_key(header::IF_NONE_MATCH)
        || state
            .config()
            .cors_origins
            .as_deref()
            .is_some_and(|o| !o.trim().is_empty())
        || !crate::conn::head_within_limits(req)
    {
        return None;
    }
    let start = Instant::now();
    let (_, picture) = state.cache().picture_of_query(req.uri().query()?)?;
    let picture = picture?;
    let mut resp = cached_png_response(&picture);
    let id = match headers.get(REQUEST_ID) {
        Some(v) => v.clone(),
        None => HeaderValue::from_str(&uuid::Uuid::new_v4().to_string()).ok()?,
    };
    if tracing::enabled!(target: "tower_http::trace::on_response", tracing::Level::INFO) {
        let span = tracing::info_span!(target: "glory_server", "request",
            request_id = %id.to_str().unwrap_or(""), method = "GET", path = PATH);
        let _entered = span.enter();
        tracing::info!(target: "tower_http::trace::on_response",
            latency = %format_args!("{} ms", start.elapsed().as_millis()), status = 200,
            "finished processing request");
    }
    resp.headers_mut().insert(REQUEST_ID, id);
    let m = state.metrics();
    m.render_outcome("cached");
    m.count_request(PATH, "GET", 200, start);
    Some(resp)
}

/// The request id header (set or echoed by the middleware, `lib.rs`).
const REQUEST_ID: &str = "x-request-id";

/// Renders and encodes on a blocking thread, at most `--workers` at once; `entries` are the plan's
/// tables in the order of [`PicturePlan::tables`].
pub(crate) async fn render(
    state: &AppState,
    plan: PicturePlan,
    entries: Vec<Arc<CachedTable>>,
) -> Result<Bytes, Problem> {
    // The semaphore is never closed.
    let _permit = state.render_permits().acquire_owned().await;
    let started = Instant::now();
    // The renderer's parallel loops run in the render pool (pools.rs), never beside a build.
    let pool = state.pools().render();
    let result = tokio::task::spawn_blocking(move || {
        let tables: Vec<&glory_format::Table> = entries.iter().map(|e| &e.table).collect();
        pool.install(|| picture::render_png_with(&plan, &tables, &|_| {}))
    })
    .await;
    let seconds = started.elapsed().as_secs_f64();
    let m = state.metrics();
    m.render_seconds.inc_by(seconds);
    m.render_duration.observe(seconds);
    match result {
        Ok(Ok(png)) => {
            tracing::info!(seconds, bytes = png.len(), "rendered");
            Ok(Bytes::from(png))
        }
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "render refused");
            Err(Problem::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                RENDER_FAILED,
                "The picture could not be rendered",
            )
            .detail(glory_request::short_numbers(&e.to_string()))
            .pointer(""))
        }
        Err(join) => {
            tracing::error!(error = %join, "the renderer panicked");
            Err(Problem::status(StatusCode::INTERNAL_SERVER_ERROR)
                .detail("the renderer failed; the log has the details"))
        }
    }
}

/// The SHA-256 (hex) of what determines a picture's bytes: the renderer's version, the table's
/// id (its key holds the engine version) and the canonical parameters.
pub fn picture_key(table_id: &str, canonical_query: &str) -> String {
    let mut h = Sha256::new();
    h.update(concat!("glory-render/", env!("CARGO_PKG_VERSION"), "\n"));
    h.update(table_id);
    h.update("\n");
    h.update(canonical_query);
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The query's parameters sorted by name and encoded again: equal for every order of the same
/// parameters. `None` when a parameter is given twice or the string does not parse (such a
/// query is refused on the way through planning).
pub fn normalised_query(raw: &str) -> Option<String> {
    let mut pairs: Vec<(String, String)> = serde_urlencoded::from_str(raw).ok()?;
    pairs.sort();
    if pairs.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    serde_urlencoded::to_string(&pairs).ok()
}

/// 304 for a matching tag; `tables` when known (a repeated query answered before planning does not
/// know them, and a 304 need not repeat them).
fn not_modified(etag: &str, tables: Option<&str>) -> Response {
    let mut resp = StatusCode::NOT_MODIFIED.into_response();
    set_picture_headers(resp.headers_mut(), etag, tables.unwrap_or(""));
    resp
}

/// 400 for a query string that does not deserialize: finds the parameter to blame by trying
/// each one alone, and names it.
pub(crate) fn query_problem(error: &serde_urlencoded::de::Error, raw: &str) -> Problem {
    let bad = |pointer: String, detail: String, allowed: Option<String>| {
        let mut p = Problem::new(
            StatusCode::BAD_REQUEST,
            kinds::INVALID_FIELD,
            "A query parameter is unknown or malformed",
        )
        .detail(detail)
        .pointer(pointer);
        p.allowed = allowed;
        p
    };
    let pairs: Vec<(String, String)> = match serde_urlencoded::from_str(raw) {
        Ok(p) => p,
        Err(e) => {
            return bad(
                String::new(),
                format!("the query string does not parse: {e}"),
                None,
            );
        }
    };
    for (i, (k, v)) in pairs.iter().enumerate() {
        if pairs[..i].iter().any(|(k2, _)| k2 == k) {
            return bad(
                format!("/{k}"),
                format!("{k} is given more than once"),
                Some("each parameter at most once".into()),
            );
        }
        let alone = serde_urlencoded::to_string([(k, v)]).unwrap_or_default();
        if let Err(e) = serde_urlencoded::from_str::<PictureSpec>(&alone) {
            let msg = e.to_string();
            let allowed = match msg.split_once("expected one of ") {
                Some((_, fields)) => Some(fields.replace('`', "")),
                None if msg.contains("float") => Some("a number".into()),
                None if msg.contains("digit") || msg.contains("number too large") => {
                    Some("a whole number".into())
                }
                None => None,
            };
            return bad(format!("/{k}"), format!("{k}: {msg}"), allowed);
        }
    }
    bad(
        String::new(),
        format!("Failed to deserialize query string: {error}"),
        None,
    )
}

pub(crate) fn over_pixel_budget(w: usize, h: usize, limit: usize) -> Problem {
    let pixels = w.saturating_mul(h);
    let mut p = Problem::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        kinds::OVER_BUDGET,
        "The picture is larger than this server renders",
    )
    .detail(format!(
        "{w} × {h} = {pixels} pixels, limit {limit}; ask for a smaller width or height"
    ))
    .pointer("/width");
    p.allowed = Some(format!("width × height up to {limit}"));
    p.estimate = Some(pixels as f64);
    p.limit = Some(limit as f64);
    p.unit = Some("pixels".into());
    p
}

/// 503 while the table is computed: `Retry-After`, and a problem with the job's URL, its
/// fraction done and the seconds left.
fn computing_response(job: &crate::jobs::Job, raw: &str) -> Response {
    let view = job.view();
    let eta = view.eta_seconds;
    let retry = (eta.ceil() as u64).clamp(1, MAX_RETRY_AFTER_S);
    let url = format!("/v1/jobs/{}", view.id);
    let mut p = Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        COMPUTING,
        "The table this picture needs is being computed",
    )
    .detail(format!(
        "table {} is {:.0}% done, about {eta:.0} s left (estimated {:.0} s in all); retry after {retry} s, or follow {url}",
        view.table_id,
        100.0 * view.fraction,
        job.estimated_seconds
    ))
    .instance(PATH);
    p.estimate = Some(job.estimated_seconds);
    p.unit = Some("seconds".into());
    p.preview = Some(preview_url(raw));
    let mut body = serde_json::to_value(&p).unwrap_or_else(|_| json!({}));
    if let Some(o) = body.as_object_mut() {
        o.insert("job".into(), json!(url));
        o.insert("table".into(), json!(format!("/v1/luts/{}", view.table_id)));
        o.insert("fraction".into(), json!(view.fraction));
        o.insert("eta_seconds".into(), json!(eta));
    }
    let mut resp = Response::new(Body::from(serde_json::to_vec(&body).unwrap_or_default()));
    *resp.status_mut() = StatusCode::SERVICE_UNAVAILABLE;
    let h = resp.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    h.insert(header::RETRY_AFTER, HeaderValue::from(retry));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    resp
}

/// The approximate preview of the picture of query `raw`.
pub fn preview_url(raw: &str) -> String {
    format!("{}?{raw}", super::preview::PATH)
}

/// The header naming the picture's tables (`id` or `id+id` for a fog of two regions), so that a
/// page can show and offer the table behind the picture (`GET /v1/luts/{id}`).
pub const TABLES_HEADER: &str = "glory-tables";

pub(crate) fn set_picture_headers(h: &mut HeaderMap, etag: &str, tables: &str) {
    if let Ok(v) = HeaderValue::from_str(etag) {
        h.insert(header::ETAG, v);
    }
    if !tables.is_empty()
        && let Ok(v) = HeaderValue::from_str(tables)
    {
        h.insert(TABLES_HEADER, v);
    }
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static(IMMUTABLE));
}

pub(crate) fn png_response(png: Bytes, etag: &str, tables: &str) -> Response {
    let mut resp = Response::new(Body::from(png));
    let h = resp.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static("image/png"));
    set_picture_headers(h, etag, tables);
    resp
}

/// True when `If-None-Match` lists the tag `"key"` (weak or strong) or is `*`
/// ([`luts::if_none_match`] without making the tag).
fn lists_key(headers: &HeaderMap, key: &str) -> bool {
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .any(|t| {
            t == "*"
                || t.strip_prefix("W/")
                    .unwrap_or(t)
                    .strip_prefix('"')
                    .and_then(|t| t.strip_suffix('"'))
                    == Some(key)
        })
}

/// The response of a kept picture: its bytes (not copied) and its header values made once.
fn cached_png_response(p: &CachedPicture) -> Response {
    let mut resp = Response::new(Body::from(p.png.clone()));
    let h = resp.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static("image/png"));
    if let Some(v) = &p.etag {
        h.insert(header::ETAG, v.clone());
    }
    if !p.tables.is_empty()
        && let Some(v) = &p.tables_value
    {
        h.insert(TABLES_HEADER, v.clone());
    }
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static(IMMUTABLE));
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_changes_with_the_table_and_the_parameters() {
        let a = picture_key("t1", "preset=fog&width=64");
        assert_eq!(a.len(), 64);
        assert_eq!(a, picture_key("t1", "preset=fog&width=64"));
        assert_ne!(a, picture_key("t2", "preset=fog&width=64"));
        assert_ne!(a, picture_key("t1", "preset=fog&width=65"));
    }

    #[test]
    fn a_picture_table_has_the_id_of_the_same_table_posted() {
        use crate::source::TableSource;
        let plan = picture::plan(&PictureSpec::default()).unwrap();
        let glory_request::StrOr::Value(wl) = &plan.table.wavelengths_nm else {
            panic!("a picture's wavelengths are a list")
        };
        let glory_request::StrOr::Value(angles) = &plan.table.angles_deg else {
            panic!("a picture's angles are a list")
        };
        let body = json!({
            "distribution": "gamma:reff_um=10,veff=0.01",
            "wavelengths_nm": wl,
            "angles_deg": angles,
            "index": "water",
            "tolerance": plan.table.tolerance,
        });
        let source = crate::lut_source::LutSource;
        let posted = source
            .prepare(&glory_request::TableSpec::from_body(&body).unwrap())
            .unwrap();
        assert_eq!(source.prepare(&plan.table).unwrap().id, posted.id);
    }
}
