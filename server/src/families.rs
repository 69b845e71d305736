//! Table families over HTTP: `POST /v1/luts` with a `family` instead of a `distribution`.
//!
//! A family is the command line's `glory lut build --family-reff-um` (`glory_request::family`):
//! gamma droplets over an r_eff range, one grid per v_eff, bisected until linear interpolation
//! between neighbours holds the requested tolerance. Here:
//!
//! - **One content-addressed object.** Its id is the family's canonical hash
//!   ([`prepare_family_with`], the members keyed by the table source, so the id is the command
//!   line's for the real source); its manifest (`glory-family/1`: the grid and the member ids,
//!   the bytes of the command line's `family.json`) is stored at `<prefix>/families/<id>.json`
//!   and served by `GET /v1/luts/{id}` as JSON.
//! - **Members are tables.** Each member is the single-table request
//!   `gamma:reff_um=R,veff=V` with the family's other fields, obtained through the same tiers and
//!   the same shared computation as `POST /v1/luts` ([`crate::routes::luts::obtain_prepaid`]):
//!   a member held already is not computed again, a member computing already is joined, and a
//!   later single-table request for a member finds it.
//! - **Cost up front.** Before any work, the family's planned members (both ends and the first
//!   midpoint of every v_eff) go through the per-table cost check (422), and the family as one
//!   request through the admission policy (`admission.rs`: the token, `--anonymous`, the peak
//!   memory, the client's budget: 401, 422, 429), charged its most: [`MAX_MEMBERS`] members per
//!   v_eff at the largest planned member's estimate. When it is built, what its members did not
//!   cost here (members found held, joined, or fewer than the most) is given back.
//! - **A job when long.** A family whose most is within `--inline-seconds` answers 200 with its
//!   manifest; a longer one answers 202 with `/v1/jobs/{id}` (the job id is the family id),
//!   polled and cancelled like a table's job. A family's job runs on the replica that took the
//!   POST (its members are claimed in the store one by one, so replicas given the same family
//!   share every member); another replica answers for it once its manifest is stored. A family
//!   job nobody waits for or asks about for the grace period is cancelled before its next member.
//!
//! [`MAX_MEMBERS`]: glory_request::family::MAX_MEMBERS

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use glory_format::TableId;
use glory_request::family::{FamilyPlan, FamilySpec, build_family, prepare_family_with};
use glory_request::{FieldError, StrOr};
use serde_json::{Value, json};
use tokio::sync::watch;

use crate::AppState;
use crate::admission::{Caller, Charge};
use crate::cache::CachedTable;
use crate::interest::Interest;
use crate::jobs::{Failure, JobState, JobView, eta};
use crate::problem::Problem;
use crate::routes::luts::{self, TableState};
use crate::source::{ComputeError, CostedKey};

/// Finished family jobs kept here (with their manifests) for polling.
pub const MAX_FINISHED_FAMILIES: usize = 1000;

/// What a family job ends with: the manifest's bytes.
pub type FamilyOutcome = Result<Bytes, Failure>;

/// A checked family: its plan (id, grids) and its planned members as the source keys them.
#[derive(Debug, Clone)]
pub struct PlannedFamily {
    pub plan: FamilyPlan,
    /// Both ends and the first midpoint of every v_eff.
    pub members: Vec<CostedKey>,
    /// The planned members' estimates together, seconds: the least the family costs.
    pub least_seconds: f64,
    /// The most it costs: [`glory_request::family::MAX_MEMBERS`] members per v_eff at the
    /// largest planned member's estimate.
    pub most_seconds: f64,
}

/// Checks a family request and keys it through `state`'s table source, before any work.
pub fn plan(state: &AppState, spec: &FamilySpec) -> Result<PlannedFamily, FieldError> {
    let source = state.source();
    let mut members = Vec::new();
    let plan = prepare_family_with(spec, &mut |s| {
        let p = source.prepare(s)?;
        let out = (p.key.canonical_bytes(), p.estimated_seconds);
        members.push(p);
        Ok(out)
    })?;
    let (least_seconds, most_seconds) = plan.estimate_core_seconds;
    Ok(PlannedFamily {
        plan,
        members,
        least_seconds,
        most_seconds,
    })
}

/// One family's build, here.
#[derive(Debug)]
pub struct FamilyJob {
    /// The family id (the job id too).
    pub id: TableId,
    pub least_seconds: f64,
    pub most_seconds: f64,
    n_rows: usize,
    /// The first member of each v_eff's row (its `distribution`), to count rows begun.
    row_starts: Vec<String>,
    got: AtomicUsize,
    rows_begun: AtomicUsize,
    status: Mutex<Status>,
    /// Who waits for it or asked about it, and its cancellation.
    interest: Interest,
    rx: watch::Receiver<Option<FamilyOutcome>>,
}

#[derive(Debug)]
struct Status {
    state: JobState,
    started: Option<Instant>,
    error: Option<String>,
}

impl FamilyJob {
    fn status(&self) -> std::sync::MutexGuard<'_, Status> {
        self.status.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Someone asked about the job now.
    pub fn touch(&self) {
        self.interest.touch();
    }

    /// Asks the build to stop before its next member.
    pub fn request_cancel(&self, reason: &str) {
        self.interest.request_cancel(reason);
    }

    fn cancelled(&self) -> Option<Failure> {
        self.interest
            .cancel_requested()
            .then(|| Failure::Cancelled(self.interest.cancel_reason()))
    }

    /// Whether the build has ended.
    pub fn finished(&self) -> bool {
        matches!(
            self.status().state,
            JobState::Done | JobState::Failed | JobState::Cancelled
        )
    }

    /// The manifest, once built.
    pub fn manifest(&self) -> Option<Bytes> {
        match &*self.rx.borrow() {
            Some(Ok(b)) => Some(b.clone()),
            _ => None,
        }
    }

    /// Members obtained over members obtained plus the fewest still to come (one more in the
    /// row being built, three in every row not begun); 1 once built.
    pub fn fraction(&self) -> f64 {
        if self.status().state == JobState::Done {
            return 1.0;
        }
        let got = self.got.load(Ordering::Relaxed) as f64;
        let unbegun = self
            .n_rows
            .saturating_sub(self.rows_begun.load(Ordering::Relaxed)) as f64;
        got / (got + 1.0 + 3.0 * unbegun)
    }

    /// A snapshot in the shape of a table's job.
    pub fn view(&self) -> JobView {
        let (state, error, started) = {
            let s = self.status();
            (s.state, s.error.clone(), s.started)
        };
        let fraction = self.fraction();
        let eta_seconds = match state {
            JobState::Done | JobState::Failed | JobState::Cancelled => 0.0,
            JobState::Queued => self.least_seconds.max(0.0),
            JobState::Running => eta(
                fraction,
                started.map_or(0.0, |t| t.elapsed().as_secs_f64()),
                self.least_seconds,
            ),
        };
        JobView {
            id: self.id.to_string(),
            table_id: self.id.clone(),
            state,
            fraction,
            eta_seconds,
            error,
        }
    }

    /// Waits for the manifest.
    pub async fn wait(&self) -> FamilyOutcome {
        let _w = self.interest.waiting();
        let mut rx = self.rx.clone();
        match rx.wait_for(|o| o.is_some()).await {
            Ok(o) => o.clone().expect("waited for Some"),
            Err(_) => Err(Failure::Internal("the family's build was lost".into())),
        }
    }

    /// Counts member `spec` as obtained.
    fn got_member(&self, distribution: &StrOr<glory_format::DistributionSpec>) {
        if let StrOr::Str(d) = distribution
            && self.row_starts.iter().any(|r| r == d)
        {
            self.rows_begun.fetch_add(1, Ordering::Relaxed);
        }
        self.got.fetch_add(1, Ordering::Relaxed);
    }
}

/// The family jobs of this process: running, and the latest finished.
#[derive(Default)]
pub struct Families {
    inner: Mutex<Inner>,
}

#[derive(Default)]
struct Inner {
    jobs: HashMap<TableId, Arc<FamilyJob>>,
    finished: VecDeque<TableId>,
}

impl Families {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The family job `id` known here (running or recently finished).
    pub fn get(&self, id: &TableId) -> Option<Arc<FamilyJob>> {
        self.lock().jobs.get(id).cloned()
    }

    fn finish(&self, job: &Arc<FamilyJob>, outcome: &FamilyOutcome) {
        {
            let mut s = job.status();
            match outcome {
                Ok(_) => s.state = JobState::Done,
                Err(f @ Failure::Cancelled(_)) => {
                    s.state = JobState::Cancelled;
                    s.error = Some(f.to_string());
                }
                Err(f) => {
                    s.state = JobState::Failed;
                    s.error = Some(f.to_string());
                }
            }
        }
        let mut inner = self.lock();
        inner.finished.push_back(job.id.clone());
        while inner.finished.len() > MAX_FINISHED_FAMILIES {
            if let Some(old) = inner.finished.pop_front()
                && inner.jobs.get(&old).is_some_and(|j| j.finished())
            {
                inner.jobs.remove(&old);
            }
        }
    }
}

/// Where a family stands for a request.
#[allow(clippy::large_enum_variant)] // a refusal is the answer; one is built per request.
pub enum FamilyState {
    /// Built: the manifest.
    Ready(Bytes),
    /// Being built (joined, or started by this call).
    Computing(Arc<FamilyJob>),
    /// Over budget, or refused by the admission policy.
    Refused(Problem),
}

/// The family `planned`: 1. a build here (running, or finished with its manifest), 2. the store,
/// then 3. the per-table cost check of its planned members, 4. the admission policy for the whole
/// family at its most, and 5. a build, shared by every identical request here.
pub async fn obtain(
    state: &AppState,
    caller: &Caller,
    planned: PlannedFamily,
    instance: &str,
) -> FamilyState {
    let id = planned.plan.id.clone();
    if let Some(job) = state.families().get(&id) {
        if let Some(m) = job.manifest() {
            return FamilyState::Ready(m);
        }
        if !job.finished() {
            job.touch();
            return FamilyState::Computing(job);
        }
        // Failed or cancelled: built again below.
    }
    match state.store().read(&state.store().family_key(&id)).await {
        Ok(Some(m)) => return FamilyState::Ready(m),
        Ok(None) => {}
        Err(e) => {
            state.metrics().store_errors.inc();
            tracing::warn!(family = %id, error = %crate::store::error_chain(&e), "cannot read the family's manifest; building it");
        }
    }
    for m in &planned.members {
        if let Some(p) = luts::over_budget(state, m) {
            state.metrics().refuse("over_budget");
            return FamilyState::Refused(p.instance(instance));
        }
    }
    let peak = planned
        .members
        .iter()
        .map(|m| state.source().peak_bytes(m))
        .fold(0.0, f64::max);
    let charge = match state.admission().admit_cost(
        state.config(),
        caller,
        &format!("the family {id}"),
        planned.most_seconds,
        peak,
    ) {
        Ok(c) => c,
        Err(p) => {
            state.metrics().refuse(match p.status {
                401 => "unauthorized",
                429 => "client_budget",
                _ => "over_budget",
            });
            return FamilyState::Refused(p.instance(instance));
        }
    };
    let spec = &planned.plan.spec;
    let row_starts = spec
        .veff
        .iter()
        .filter_map(|&v| {
            match glory_request::family::member_spec(spec, spec.reff_um.0, v).distribution {
                StrOr::Str(s) => Some(s),
                StrOr::Value(_) => None,
            }
        })
        .collect();
    let (tx, rx) = watch::channel(None);
    let job = Arc::new(FamilyJob {
        id: id.clone(),
        least_seconds: planned.least_seconds,
        most_seconds: planned.most_seconds,
        n_rows: spec.veff.len(),
        row_starts,
        got: AtomicUsize::new(0),
        rows_begun: AtomicUsize::new(0),
        status: Mutex::new(Status {
            state: JobState::Queued,
            started: None,
            error: None,
        }),
        interest: Interest::default(),
        rx,
    });
    {
        let mut inner = state.families().lock();
        if let Some(j) = inner.jobs.get(&id)
            && !j.finished()
        {
            // Started by another request since this one looked.
            let j = j.clone();
            drop(inner);
            state.admission().refund(charge);
            j.touch();
            return FamilyState::Computing(j);
        }
        inner.jobs.insert(id.clone(), job.clone());
    }
    tracing::info!(family = %id, least_seconds = planned.least_seconds, most_seconds = planned.most_seconds, "building a table family");
    tokio::spawn(run(state.clone(), planned, job.clone(), tx, charge));
    FamilyState::Computing(job)
}

/// The build's task: every member through [`member`], the manifest stored, the unspent charge
/// given back, the waiters told.
async fn run(
    state: AppState,
    planned: PlannedFamily,
    job: Arc<FamilyJob>,
    tx: watch::Sender<Option<FamilyOutcome>>,
    charge: Charge,
) {
    {
        let mut s = job.status();
        s.state = JobState::Running;
        s.started = Some(Instant::now());
    }
    let handle = tokio::runtime::Handle::current();
    let (st, j, plan) = (state.clone(), job.clone(), planned.plan.clone());
    let grace = state.config().job_grace();
    // The bisection is the command line's (`build_family`), on a blocking thread that waits for
    // each member in turn.
    let built = tokio::task::spawn_blocking(move || {
        let mut spent = 0.0;
        let r = build_family(&plan, &mut |spec| {
            if !j.interest.wanted(grace) {
                j.request_cancel("nobody waited for it or asked about it");
            }
            if let Some(c) = j.cancelled() {
                return Err(c);
            }
            let prepared = st.source().prepare(spec).map_err(|e| {
                Failure::Compute(ComputeError {
                    message: e.to_string(),
                    pointer: Some(e.pointer),
                })
            })?;
            let (entry, started_here) = handle.block_on(member(&st, &j, prepared.clone()))?;
            if started_here {
                spent += prepared.estimated_seconds;
            }
            j.got_member(&spec.distribution);
            Ok(entry.table.clone())
        });
        (r.map(|(family, _members)| family), spent)
    })
    .await;
    let (outcome, spent) = match built {
        Ok((Ok(family), spent)) => match serde_json::to_vec_pretty(&family) {
            Ok(b) => (Ok(Bytes::from(b)), spent),
            Err(e) => (Err(Failure::Internal(e.to_string())), spent),
        },
        Ok((Err(f), spent)) => (Err(f), spent),
        Err(e) => (
            Err(Failure::Internal(format!(
                "the family's build panicked: {e}"
            ))),
            planned.most_seconds,
        ),
    };
    state.admission().refund_unspent(&charge, spent);
    if let Ok(m) = &outcome {
        let key = state.store().family_key(&job.id);
        match state.store().overwrite(&key, m.clone()).await {
            Ok(()) => {
                tracing::info!(family = %job.id, members = job.got.load(Ordering::Relaxed), "built the table family")
            }
            Err(e) => {
                state.metrics().store_errors.inc();
                tracing::error!(family = %job.id, error = %crate::store::error_chain(&e), "could not store the family's manifest; serving it from memory only");
            }
        }
    }
    state.families().finish(&job, &outcome);
    let _ = tx.send(Some(outcome));
}

/// One member, as a single-table request would get it, without a second charge: held, joined,
/// or computed here (`true`). A full pool is waited out.
async fn member(
    state: &AppState,
    job: &FamilyJob,
    prepared: CostedKey,
) -> Result<(Arc<CachedTable>, bool), Failure> {
    let instance = format!("/v1/jobs/{}", job.id);
    loop {
        match luts::obtain_prepaid(state, prepared.clone(), &instance).await {
            TableState::Ready(e) => return Ok((e, false)),
            TableState::Computing(flight) => {
                let here = flight.started_here;
                return flight.wait().await.map(|e| (e, here));
            }
            TableState::Refused(p) if p.status == 503 => {
                if let Some(c) = job.cancelled() {
                    return Err(c);
                }
                let wait = p.retry_after.unwrap_or(1).clamp(1, 5);
                tokio::time::sleep(Duration::from_secs(wait)).await;
            }
            TableState::Refused(p) => {
                return Err(Failure::Compute(ComputeError {
                    message: p.detail.unwrap_or(p.title),
                    pointer: p.pointer,
                }));
            }
        }
    }
}

/// `POST /v1/luts` with a family (`value`, read already).
pub async fn create(
    state: &AppState,
    caller: &Caller,
    headers: &HeaderMap,
    value: &Value,
) -> Response {
    const INSTANCE: &str = "/v1/luts";
    if !accepts_json(headers) {
        return not_acceptable(INSTANCE);
    }
    let planned = match FamilySpec::from_body(value).and_then(|f| plan(state, &f)) {
        Ok(p) => p,
        Err(e) => return Problem::field(&e).instance(INSTANCE).into_response(),
    };
    let id = planned.plan.id.clone();
    match obtain(state, caller, planned, INSTANCE).await {
        FamilyState::Ready(m) => manifest_response(&id, m, false),
        FamilyState::Computing(job) if job.most_seconds <= state.config().inline_seconds => {
            match job.wait().await {
                Ok(m) => manifest_response(&id, m, false),
                Err(f) => luts::failure_problem(&f, INSTANCE).into_response(),
            }
        }
        FamilyState::Computing(job) => {
            let url = format!("/v1/jobs/{id}");
            let body = json!({
                "id": id.as_str(),
                "job": url,
                "state": job.view().state.as_str(),
            });
            let mut resp = (StatusCode::ACCEPTED, axum::Json(body)).into_response();
            if let Ok(v) = HeaderValue::from_str(&url) {
                resp.headers_mut().insert(header::LOCATION, v);
            }
            resp
        }
        FamilyState::Refused(p) => p.into_response(),
    }
}

/// `GET /v1/luts/{id}` of a family: its manifest, from this process's build or the store; `None`
/// when `id` is no family known here or stored.
pub async fn get(state: &AppState, id: &TableId, headers: &HeaderMap) -> Option<Response> {
    let manifest = match state.families().get(id).and_then(|j| j.manifest()) {
        Some(m) => m,
        None => state
            .store()
            .read(&state.store().family_key(id))
            .await
            .ok()
            .flatten()?,
    };
    let instance = format!("/v1/luts/{id}");
    if !accepts_json(headers) {
        return Some(not_acceptable(&instance));
    }
    if luts::if_none_match(headers, &etag(id)) {
        let mut resp = StatusCode::NOT_MODIFIED.into_response();
        set_headers(resp.headers_mut(), id, true);
        return Some(resp);
    }
    Some(manifest_response(id, manifest, true))
}

/// The job view of family `id`: its build here, or `done` when its manifest is stored.
pub async fn job_view(state: &AppState, id: &TableId) -> Option<JobView> {
    if let Some(j) = state.families().get(id) {
        j.touch();
        return Some(j.view());
    }
    let stored = state.store().read(&state.store().family_key(id)).await;
    matches!(stored, Ok(Some(_))).then(|| JobView::done(id))
}

fn etag(id: &TableId) -> String {
    format!("\"{id}.json\"")
}

fn set_headers(h: &mut HeaderMap, id: &TableId, immutable: bool) {
    if let Ok(v) = HeaderValue::from_str(&etag(id)) {
        h.insert(header::ETAG, v);
    }
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/luts/{id}")) {
        h.insert(header::LOCATION, v);
    }
    h.insert(header::VARY, HeaderValue::from_static("accept"));
    if immutable {
        h.insert(
            header::CACHE_CONTROL,
            HeaderValue::from_static(luts::IMMUTABLE),
        );
    }
}

fn manifest_response(id: &TableId, manifest: Bytes, immutable: bool) -> Response {
    let mut resp = Response::new(axum::body::Body::from(manifest));
    let h = resp.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    set_headers(h, id, immutable);
    resp
}

/// True when `Accept` is absent or admits `application/json` (a family has no other
/// representation).
pub fn accepts_json(headers: &HeaderMap) -> bool {
    crate::routes::luts::accepts(headers, &["application/json"])
}

fn not_acceptable(instance: &str) -> Response {
    crate::routes::luts::not_acceptable_as(
        instance,
        "a table family is sent as application/json (its manifest); the Accept header does not \
         take it",
        "application/json",
    )
}
