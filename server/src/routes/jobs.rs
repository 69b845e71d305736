//! `GET /v1/jobs/{job}` (how a computation is going) and `DELETE /v1/jobs/{job}` (cancel it);
//! a table family's build is a job too, its id the family's (`families.rs`).
//!
//! The job id is the table id, and every replica on the store answers for every job: from its own
//! flight when it computes or follows the table, else from the job's record in the store
//! (`claims.rs`), else `done` when the table is stored. A poll that finds a record but no flight
//! here starts following it, so that a job whose owner died is taken over once its lease expires
//! even when the clients only poll.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use glory_format::TableId;
use serde_json::json;

use crate::AppState;
use crate::claims::{self, Record};
use crate::jobs::{JobState, JobView, Role};
use crate::problem::{Problem, kinds};
use crate::source::CostedKey;

type JobPath = Result<Path<String>, axum::extract::rejection::PathRejection>;

fn not_found(id: &str) -> Response {
    Problem::not_found(format!(
        "no job {id:?}: a job's id is its table's id, and no replica computes, follows or stores that table"
    ))
    .instance(format!("/v1/jobs/{}", id.chars().take(80).collect::<String>()))
    .into_response()
}

fn store_unavailable(id: &TableId, e: crate::StoreError) -> Response {
    Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        kinds::STORE_UNAVAILABLE,
        "The table store does not answer",
    )
    .detail(format!("cannot read the job's record: {e}"))
    .retry_after(5)
    .instance(format!("/v1/jobs/{id}"))
    .into_response()
}

/// The job's state, fraction done and time left; the table's URL once done.
pub async fn get(State(state): State<AppState>, path: JobPath) -> Response {
    let Ok(Path(raw)) = path else {
        return not_found("");
    };
    let Ok(id) = TableId::parse(&raw) else {
        return not_found(&raw);
    };
    if let Some(job) = state.families().get(&id) {
        job.touch();
        return Json(view_json(&job.view())).into_response();
    }
    if let Some(job) = state.jobs().get(id.as_str()) {
        job.touch();
        // A followed job's view is as old as the last read of its record: the table may be
        // stored since.
        let stale = job.role() == Role::Follower
            && !matches!(job.state(), JobState::Done)
            && state.store().exists(&id).await.unwrap_or(false);
        if !stale {
            return Json(view_json(&job.view())).into_response();
        }
        return Json(view_json(&JobView::done(&id))).into_response();
    }
    if state.cache().get(&id).is_some() {
        return Json(view_json(&JobView::done(&id))).into_response();
    }
    match state.store().exists(&id).await {
        Ok(true) => return Json(view_json(&JobView::done(&id))).into_response(),
        Ok(false) => {}
        Err(e) => return store_unavailable(&id, e),
    }
    let record = match claims::latest(state.store(), &id).await {
        Ok(Some(r)) => r,
        Ok(None) => {
            return match crate::families::job_view(&state, &id).await {
                Some(v) => Json(view_json(&v)).into_response(),
                None => not_found(id.as_str()),
            };
        }
        Err(e) => return store_unavailable(&id, e),
    };
    if !record.is_final()
        && let Some(prepared) = prepared_of(&state, &record)
        && let Ok(Ok(flight)) = state.jobs().join_or_start(&state, prepared)
    {
        // Followed from here on (taken over if its lease has expired); the record is the news.
        flight.job.touch();
    }
    Json(view_json(&JobView::of_record(&record, &id))).into_response()
}

/// `DELETE /v1/jobs/{job}`: cancels the computation (202 with the job, whose state becomes
/// `cancelled` once the computing replica has stopped); 409 when it has finished already.
pub async fn delete(State(state): State<AppState>, path: JobPath) -> Response {
    let Ok(Path(raw)) = path else {
        return not_found("");
    };
    let Ok(id) = TableId::parse(&raw) else {
        return not_found(&raw);
    };
    let instance = format!("/v1/jobs/{id}");
    let finished = |v: &JobView| {
        Problem::new(
            StatusCode::CONFLICT,
            crate::jobs::CANCELLED,
            "The job has finished",
        )
        .detail(format!(
            "job {id} is {}; there is nothing to cancel",
            v.state.as_str()
        ))
        .instance(instance.clone())
        .into_response()
    };
    if let Some(job) = state.families().get(&id) {
        if job.finished() {
            return finished(&job.view());
        }
        job.request_cancel("cancelled by a DELETE request");
        return accepted(&job.view());
    }
    if let Some(flight) = state.jobs().in_flight(&id) {
        flight.job.request_cancel("cancelled by a DELETE request");
        return accepted(&flight.job.view());
    }
    if let Some(job) = state.jobs().get(id.as_str()) {
        return finished(&job.view());
    }
    match state.store().exists(&id).await {
        Ok(true) => return finished(&JobView::done(&id)),
        Ok(false) => {}
        Err(e) => return store_unavailable(&id, e),
    }
    match claims::latest(state.store(), &id).await {
        Ok(Some(r)) if r.is_final() => finished(&JobView::of_record(&r, &id)),
        Ok(Some(r)) => match claims::request_cancel(state.store(), &id, r.generation).await {
            Ok(()) => accepted(&JobView::of_record(&r, &id)),
            Err(e) => store_unavailable(&id, e),
        },
        Ok(None) => match crate::families::job_view(&state, &id).await {
            Some(v) => finished(&v),
            None => not_found(id.as_str()),
        },
        Err(e) => store_unavailable(&id, e),
    }
}

fn accepted(v: &JobView) -> Response {
    let mut body = view_json(v);
    body["cancel_requested"] = json!(true);
    (StatusCode::ACCEPTED, Json(body)).into_response()
}

/// The prepared key of a record, for following or taking it over; `None` when this replica's
/// source keys it otherwise (another engine version).
fn prepared_of(state: &AppState, r: &Record) -> Option<CostedKey> {
    let k = &r.key;
    let body = json!({
        "distribution": k.distribution,
        "wavelengths_nm": k.wavelengths_nm,
        "angles_deg": k.angles_deg,
        "index": k.index,
        "medium_index": k.medium_index,
        "tolerance": k.tolerance,
        "precision": k.precision,
    });
    let spec = glory_request::TableSpec::from_body(&body).ok()?;
    let p = state.source().prepare(&spec).ok()?;
    (p.id.as_str() == r.id).then_some(p)
}

/// The JSON of a job record.
pub fn view_json(v: &JobView) -> serde_json::Value {
    let mut body = json!({
        "id": v.table_id.as_str(),
        "job": format!("/v1/jobs/{}", v.id),
        "state": v.state.as_str(),
        "fraction": v.fraction,
        "eta_seconds": v.eta_seconds,
    });
    if v.state == JobState::Done {
        body["table"] = json!(format!("/v1/luts/{}", v.table_id));
    }
    if let Some(e) = &v.error {
        body["error"] = json!(e);
    }
    body
}
