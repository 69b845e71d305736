//! `GET /v1/preview.png`: the quickest honest picture for a parameter set, never starting an exact
//! computation.
//!
//! The query is `GET /v1/render.png`'s, checked the same way (400 and 422 with the same
//! pointers, the same pixel budget). Then:
//! - the exact picture when it is cached, or when every table it needs is in memory or the store
//!   (rendered and kept, as `render.png` would): `Glory-Preview: exact`, with its `ETag`;
//! - otherwise an **approximate** picture: each table that is not cached is replaced by the
//!   source's quick approximation ([`TableSource::preview`]: van de Hulst's backscatter form
//!   inside its measured domain, else the exact engine at a few wavelengths and a coarse
//!   tolerance, within `--preview-seconds`; refused beyond, 422 `urn:glory:problem:no-preview`).
//!   The answer says `Glory-Preview: approximate` and each table's method in
//!   `Glory-Preview-Method`, is `Cache-Control: no-store` and has no `ETag`; neither the
//!   approximate tables nor the picture are cached or stored, so nothing approximate is ever
//!   served as a table or as the exact picture.
//!
//! A preview takes one of the `--workers` render slots and runs on the render pool, and each
//! approximate table takes `--preview-seconds` from the client's compute budget (429 past it),
//! token or not, public mode or not.
//!
//! [`TableSource::preview`]: crate::source::TableSource::preview

use std::sync::Arc;
use std::time::Instant;

use axum::body::Body;
use axum::extract::{Extension, RawQuery, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use glory_render::picture::{self, PictureSpec};

use crate::AppState;
use crate::admission::Caller;
use crate::cache::CachedPicture;
use crate::problem::Problem;
use crate::routes::render::{self, TABLES_HEADER};

/// The route's path, the `instance` of its problems.
pub const PATH: &str = "/v1/preview.png";

/// Problem type of a preview the source cannot make quickly (outside every quick method's domain
/// or budget).
pub const NO_PREVIEW: &str = "urn:glory:problem:no-preview";

/// `exact` or `approximate`.
pub const PREVIEW_HEADER: &str = "glory-preview";
/// For an approximate preview, how each table of the picture was made, in the order of
/// `Glory-Tables`, `; `-separated: `cached` (the exact table) or `<method> <setting>`.
pub const METHOD_HEADER: &str = "glory-preview-method";

/// Where a preview's table came from.
enum Part {
    Exact(Arc<crate::cache::CachedTable>),
    Approximate(Box<crate::source::PreviewTable>),
}

/// `GET /v1/preview.png` (and `HEAD`).
pub async fn get(
    State(state): State<AppState>,
    caller: Option<Extension<Caller>>,
    RawQuery(raw): RawQuery,
) -> Response {
    let m = state.metrics().clone();
    let raw = raw.unwrap_or_default();
    let refuse = |p: Problem| {
        m.render_outcome("refused");
        p.instance(PATH).into_response()
    };
    let spec = match serde_urlencoded::from_str::<PictureSpec>(&raw) {
        Ok(spec) => spec,
        Err(e) => return refuse(render::query_problem(&e, &raw)),
    };
    let plan = match picture::plan(&spec) {
        Ok(p) => p,
        Err(e) => return refuse(Problem::field(&e)),
    };
    let (w, h) = (plan.scene.camera.width, plan.scene.camera.height);
    let limit = state.config().render_max_pixels;
    if w.saturating_mul(h) > limit {
        state.metrics().refuse("over_budget");
        return refuse(render::over_pixel_budget(w, h, limit));
    }
    let specs: Vec<_> = plan.tables().into_iter().cloned().collect();
    let mut prepared = Vec::new();
    for t in &specs {
        match state.source().prepare(t) {
            Ok(p) => prepared.push(p),
            Err(mut e) => {
                if e.pointer == "/angles_deg" {
                    e.pointer = "/fov_deg".into();
                }
                return refuse(Problem::field(&e));
            }
        }
    }
    let ids: Vec<&str> = prepared.iter().map(|p| p.id.as_str()).collect();
    let tables = ids.join("+");
    let key = render::picture_key(&tables, &plan.canonical_query());
    let etag = format!("\"{key}\"");
    if let Some(p) = state.cache().get_picture(&key) {
        m.render_outcome("cached");
        return exact(render::png_response(p.png.clone(), &etag, &tables));
    }

    // The tables that exist; a store that cannot be read counts as a miss.
    let mut parts: Vec<Option<Arc<crate::cache::CachedTable>>> = Vec::new();
    for p in &prepared {
        parts.push(state.lookup(&p.id).await.ok().flatten());
    }
    if parts.iter().all(Option::is_some) {
        let entries = parts.into_iter().flatten().collect();
        return match render::render(&state, plan, entries).await {
            Ok(png) => {
                m.render_outcome("rendered");
                let png = crate::memfile::bytes(&png).unwrap_or(png);
                state.remember_picture(Arc::new(CachedPicture::new(
                    key,
                    png.clone(),
                    tables.clone(),
                )));
                exact(render::png_response(png, &etag, &tables))
            }
            Err(p) => refuse(p),
        };
    }

    // Approximate: each missing table costs the client at most `--preview-seconds`.
    let caller = caller.map_or_else(Caller::unknown, |Extension(c)| c);
    let max_seconds = state.config().preview_seconds;
    let missing = parts.iter().filter(|p| p.is_none()).count();
    if let Err(p) = state.admission().charge(
        state.config(),
        &caller,
        max_seconds * missing as f64,
        "an approximate preview",
    ) {
        state.metrics().refuse("client_budget");
        return refuse(p);
    }
    let _permit = state.render_permits().acquire_owned().await;
    let started = Instant::now();
    let pool = state.pools().render();
    let source = state.source();
    let result = tokio::task::spawn_blocking(move || {
        pool.install(|| -> Result<(Vec<u8>, Vec<String>, f64), Box<Problem>> {
            let mut made = Vec::with_capacity(specs.len());
            for (spec, part) in specs.iter().zip(parts) {
                made.push(match part {
                    Some(e) => Part::Exact(e),
                    None => Part::Approximate(Box::new(
                        source
                            .preview(spec, max_seconds)
                            .map_err(|e| Box::new(no_preview(&e)))?,
                    )),
                });
            }
            let tables: Vec<&glory_format::Table> = made
                .iter()
                .map(|p| match p {
                    Part::Exact(e) => &e.table,
                    Part::Approximate(a) => &a.table,
                })
                .collect();
            let png = picture::render_png_with(&plan, &tables, &|_| {})
                .map_err(|e| Box::new(render_failed(&e.to_string())))?;
            let mut seconds = 0.0;
            let methods = made
                .iter()
                .map(|p| match p {
                    Part::Exact(_) => "cached".to_owned(),
                    Part::Approximate(a) => {
                        seconds += a.estimated_seconds;
                        format!("{} {}", a.method, a.setting)
                    }
                })
                .collect();
            Ok((png, methods, seconds))
        })
    })
    .await;
    let elapsed = started.elapsed().as_secs_f64();
    match result {
        Ok(Ok((png, methods, estimated))) => {
            m.render_outcome("previewed");
            tracing::info!(seconds = elapsed, estimated, methods = ?methods, "approximate preview");
            approximate(Bytes::from(png), &tables, &methods.join("; "), estimated)
        }
        Ok(Err(p)) => {
            m.render_outcome("failed");
            (*p).instance(PATH).into_response()
        }
        Err(join) => {
            tracing::error!(error = %join, "the preview panicked");
            m.render_outcome("failed");
            Problem::status(StatusCode::INTERNAL_SERVER_ERROR)
                .detail("the preview failed; the log has the details")
                .instance(PATH)
                .into_response()
        }
    }
}

fn no_preview(e: &crate::source::ComputeError) -> Problem {
    Problem::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        NO_PREVIEW,
        "No quick approximate preview of this picture",
    )
    .detail(glory_request::short_numbers(&e.message))
    .pointer(e.pointer.clone().unwrap_or_default())
}

fn render_failed(message: &str) -> Problem {
    Problem::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        render::RENDER_FAILED,
        "The picture could not be rendered",
    )
    .detail(glory_request::short_numbers(message))
    .pointer("")
}

/// The exact picture, labelled.
fn exact(mut resp: Response) -> Response {
    resp.headers_mut()
        .insert(PREVIEW_HEADER, HeaderValue::from_static("exact"));
    resp
}

/// An approximate picture: labelled, never cached (no `ETag`, `no-store`).
fn approximate(png: Bytes, tables: &str, methods: &str, estimated: f64) -> Response {
    let mut resp = Response::new(Body::from(png));
    let h = resp.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static("image/png"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(PREVIEW_HEADER, HeaderValue::from_static("approximate"));
    if let Ok(v) = HeaderValue::from_str(methods) {
        h.insert(METHOD_HEADER, v);
    }
    if let Ok(v) = HeaderValue::from_str(&glory_request::short(estimated)) {
        h.insert("glory-preview-estimate-seconds", v);
    }
    if let Ok(v) = HeaderValue::from_str(tables) {
        h.insert(TABLES_HEADER, v);
    }
    resp
}
