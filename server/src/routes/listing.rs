//! `GET /v1/luts`: the tables held, in pages.
//!
//! The tables are those of the store (`luts/`) and those held only in the memory tier (the store
//! refused their write), in id order. A page holds at most `limit` tables (100 unless given, at
//! most [`MAX_LIMIT`]); `next` is the URL of the following page, whose `cursor` is the last id of
//! this one (clients treat it as opaque). Each table is listed with its key (the `key` of its JSON
//! view) and the length of its file. The key is inside the file's compressed body (format/SPEC.md
//! §3), so a table found only in the store is read and decoded for its key: a page decodes at
//! most `limit` tables, [`DECODE_CONCURRENCY`] at a time, and keeps none of them in memory (a
//! listing does not evict the tables being served).

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::Json;
use axum::extract::{RawQuery, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use futures::StreamExt;
use glory_format::{DecodeLimits, TableId, decode_with_limits};
use serde_json::{Value, json};

use crate::AppState;
use crate::cache::CachedTable;
use crate::problem::{Problem, kinds};

/// Tables per page unless `limit` says otherwise.
pub const DEFAULT_LIMIT: usize = 100;
/// The largest `limit`.
pub const MAX_LIMIT: usize = 1000;
/// Tables read and decoded at once for one page.
pub const DECODE_CONCURRENCY: usize = 4;

const INSTANCE: &str = "/v1/luts";

/// `GET /v1/luts?limit=N&cursor=ID`.
pub async fn list(State(state): State<AppState>, RawQuery(raw): RawQuery) -> Response {
    let (limit, after) = match parse_query(raw.as_deref().unwrap_or("")) {
        Ok(q) => q,
        Err(p) => return p.instance(INSTANCE).into_response(),
    };
    // One more than the page from each tier says whether a next page exists.
    let held = state.cache().tables_after(after.as_ref(), limit + 1);
    let stored = match state.store().ids_after(after.as_ref(), limit + 1).await {
        Ok(s) => s,
        Err(e) => {
            state.metrics().store_errors.inc();
            tracing::error!(error = %e, "store listing failed");
            return Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                kinds::STORE_UNAVAILABLE,
                "The table store does not answer",
            )
            .detail(e.to_string())
            .retry_after(5)
            .instance(INSTANCE)
            .into_response();
        }
    };
    // A table held in memory is listed from there (no read, no decode); the store's length is
    // that of the same file.
    let mut ids: BTreeMap<TableId, Held> = stored
        .into_iter()
        .map(|(id, len)| (id, Held::Stored(len)))
        .collect();
    for t in held {
        ids.insert(t.id.clone(), Held::Memory(t));
    }
    let more = ids.len() > limit;
    let page: Vec<(TableId, Held)> = ids.into_iter().take(limit).collect();
    let next = match (more, page.last()) {
        (true, Some((last, _))) => Value::String(format!("/v1/luts?limit={limit}&cursor={last}")),
        _ => Value::Null,
    };
    let items: Vec<Value> = futures::stream::iter(page)
        .map(|(id, held)| {
            let state = state.clone();
            async move {
                match held {
                    Held::Memory(t) => {
                        Some(item(&id, &t.table.key, t.bytes.len() as u64, t.stored))
                    }
                    Held::Stored(len) => read_key(&state, &id)
                        .await
                        .map(|key| item(&id, &key, len, true)),
                }
            }
        })
        .buffered(DECODE_CONCURRENCY)
        .filter_map(|x| async move { x })
        .collect()
        .await;
    let mut resp = (
        StatusCode::OK,
        Json(json!({ "items": items, "next": next })),
    )
        .into_response();
    resp.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    resp
}

/// Where a listed table is found.
enum Held {
    Memory(Arc<CachedTable>),
    /// In the store only, with its file's length.
    Stored(u64),
}

fn item(id: &TableId, key: &glory_format::TableKey, len: u64, stored: bool) -> Value {
    json!({ "id": id.as_str(), "key": key, "bytes": len, "stored": stored })
}

/// The key of stored table `id`, decoded from its file; `None` (and a warning in the log) when
/// the entry vanished or does not decode to table `id` (`GET /v1/luts/{id}` removes such an
/// entry).
async fn read_key(state: &AppState, id: &TableId) -> Option<glory_format::TableKey> {
    let bytes = match state.store().get(id).await {
        Ok(Some(b)) => b,
        Ok(None) => return None,
        Err(e) => {
            state.metrics().store_errors.inc();
            tracing::error!(table = %id, error = %e, "store read failed while listing");
            return None;
        }
    };
    let want = id.clone();
    let decoded = tokio::task::spawn_blocking(move || {
        decode_with_limits(&bytes, &DecodeLimits::default())
            .map_err(|e| e.to_string())
            .and_then(|t| {
                if t.id == want {
                    Ok(t.key)
                } else {
                    Err(format!("the entry holds table {}", t.id))
                }
            })
    })
    .await
    .unwrap_or_else(|e| Err(format!("decoder panicked: {e}")));
    match decoded {
        Ok(key) => Some(key),
        Err(e) => {
            tracing::warn!(table = %id, error = %e, "stored entry left out of the listing");
            None
        }
    }
}

/// `limit` and `cursor` from the query string. Unknown, repeated or malformed parameters are 400,
/// a `limit` out of range 422, each naming the parameter and what it takes.
fn parse_query(raw: &str) -> Result<(usize, Option<TableId>), Box<Problem>> {
    let bad = |status: StatusCode, name: &str, detail: String, allowed: &str| {
        let mut p = Problem::new(
            status,
            kinds::INVALID_FIELD,
            "A query parameter is unknown, malformed or out of range",
        )
        .detail(detail)
        .pointer(if name.is_empty() {
            String::new()
        } else {
            format!("/{name}")
        });
        p.allowed = Some(allowed.to_string());
        Box::new(p)
    };
    let limit_range = format!("a whole number from 1 to {MAX_LIMIT}");
    let pairs: Vec<(String, String)> = serde_urlencoded::from_str(raw).map_err(|e| {
        bad(
            StatusCode::BAD_REQUEST,
            "",
            format!("the query string does not parse: {e}"),
            "limit, cursor",
        )
    })?;
    let (mut limit, mut cursor) = (None, None);
    for (i, (k, v)) in pairs.iter().enumerate() {
        if pairs[..i].iter().any(|(k2, _)| k2 == k) {
            return Err(bad(
                StatusCode::BAD_REQUEST,
                k,
                format!("{k} is given more than once"),
                "each parameter at most once",
            ));
        }
        match k.as_str() {
            "limit" => {
                let n: u64 = v.trim().parse().map_err(|_| {
                    bad(
                        StatusCode::BAD_REQUEST,
                        k,
                        format!("limit: {:?} is not a whole number", truncate(v)),
                        &limit_range,
                    )
                })?;
                if !(1..=MAX_LIMIT as u64).contains(&n) {
                    return Err(bad(
                        StatusCode::UNPROCESSABLE_ENTITY,
                        k,
                        format!("limit: {n} is outside 1 to {MAX_LIMIT}"),
                        &limit_range,
                    ));
                }
                limit = Some(n as usize);
            }
            "cursor" => {
                cursor = Some(TableId::parse(v).map_err(|e| {
                    bad(
                        StatusCode::BAD_REQUEST,
                        k,
                        format!("cursor: {e}"),
                        "the cursor of a `next` link of an earlier page",
                    )
                })?);
            }
            _ => {
                return Err(bad(
                    StatusCode::BAD_REQUEST,
                    k,
                    format!("unknown parameter {:?}", truncate(k)),
                    "limit, cursor",
                ));
            }
        }
    }
    Ok((limit.unwrap_or(DEFAULT_LIMIT), cursor))
}

fn truncate(s: &str) -> String {
    s.chars().take(80).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_parameters() {
        assert_eq!(parse_query("").unwrap(), (DEFAULT_LIMIT, None));
        let id = "ab".repeat(32);
        let (n, c) = parse_query(&format!("limit=7&cursor={id}")).unwrap();
        assert_eq!((n, c.unwrap().as_str()), (7, id.as_str()));
        for (q, status, pointer) in [
            ("limit=0", 422, "/limit"),
            ("limit=1001", 422, "/limit"),
            ("limit=-1", 400, "/limit"),
            ("limit=x", 400, "/limit"),
            ("limit=1&limit=2", 400, "/limit"),
            ("cursor=zz", 400, "/cursor"),
            ("offset=3", 400, "/offset"),
        ] {
            let p = parse_query(q).unwrap_err();
            assert_eq!(p.status, status, "{q}");
            assert_eq!(p.pointer.as_deref(), Some(pointer), "{q}");
            assert!(p.allowed.is_some(), "{q}");
        }
        assert_eq!(
            parse_query("limit=0").unwrap_err().allowed.as_deref(),
            Some("a whole number from 1 to 1000")
        );
    }
}
