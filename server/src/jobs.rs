//! Computations: one per table id across every replica on a store, shared by everyone who asks,
//! on a bounded pool; their jobs readable from any replica.
//!
//! **The job id is the table id.** `POST /v1/luts` answers `202` with `/v1/jobs/{id}`, `id` the
//! table's; any replica can answer that URL, during the computation (from the job's record in the
//! shared store, `claims.rs`) and after it (the table is stored: `done`).
//!
//! **Singleflight, in the process and across the set.** [`Jobs::join_or_start`] either joins the
//! flight this process has for the id or starts one. A flight first claims the table in the store
//! ([`claims::acquire`]): the replica that creates the claim computes (its *owner*); a replica that
//! finds a live claim *follows* it, reading the record for progress and the store for the table,
//! and takes the computation over if the claim's lease expires (its owner died). Every waiter gets
//! the same result. With the store down nothing can be claimed, and the table is computed here.
//! The computation runs in its own task, so a client that disconnects cancels nothing for the
//! others, and the result is written to the store and the memory cache *before* the flight stops
//! being findable here, so a request that arrives in between finds it in one place or the other.
//!
//! **The pool.** At most `workers` computations run at once; at most `max_queue` more wait.
//! Beyond that, a new computation is refused ([`PoolFull`], 503 with `Retry-After`). Joining a
//! computation that already exists is always allowed; following one takes no worker.
//!
//! **Cancellation.** A job is cancelled by `DELETE /v1/jobs/{id}` (on any replica: one that does
//! not own it writes a cancel mark the owner reads when it renews its lease), and when nobody has
//! waited for or asked about it for the grace period (`--job-grace-s`; followers pass their
//! clients' interest on to the owner through the store). The computation stops at its next
//! progress report or group of wavelengths ([`JobProgress`]); the record says `cancelled`.
//!
//! **Progress.** The fraction is the source's (the builder's counts of work done, `lut_source.rs`);
//! the time left is the measured rate, the running time × (1 − f) / f, once there is any progress,
//! and before that the estimate less the running time, never below one second while it runs.
//!
//! Records of finished jobs are kept here for the most recent [`MAX_FINISHED_RECORDS`] and hold no
//! table.

use std::collections::{HashMap, VecDeque};
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bytes::Bytes;
use glory_format::{EncodeOptions, TableId, TableKey, encode};
use tokio::sync::{Notify, Semaphore, watch};

use crate::AppState;
use crate::cache::CachedTable;
use crate::claims::{self, Acquired, Claim, Record};
use crate::interest::Interest;
use crate::source::{ComputeError, CostedKey, JobProgress};

/// Finished job records kept for polling.
pub const MAX_FINISHED_RECORDS: usize = 10_000;

/// The problem type of a request whose job was cancelled.
pub const CANCELLED: &str = "urn:glory:problem:cancelled";

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobState {
    Queued,
    Running,
    Done,
    Failed,
    Cancelled,
}

impl JobState {
    /// The name the API uses.
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Done => "done",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
        }
    }

    /// The state named `s` (a record's), `None` for an unknown name.
    pub fn parse(s: &str) -> Option<JobState> {
        Some(match s {
            "queued" => JobState::Queued,
            "running" => JobState::Running,
            "done" => JobState::Done,
            "failed" => JobState::Failed,
            "cancelled" => JobState::Cancelled,
            _ => return None,
        })
    }
}

/// Why a computation produced no table.
#[derive(Debug, Clone)]
pub enum Failure {
    /// The source refused or failed.
    Compute(ComputeError),
    /// The source panicked or returned a table that does not encode: a bug, logged.
    Internal(String),
    /// The job was cancelled (`DELETE`, or nobody waited for it any more).
    Cancelled(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Compute(e) => write!(f, "{e}"),
            Failure::Internal(e) => write!(f, "internal error: {e}"),
            Failure::Cancelled(why) => write!(f, "cancelled: {why}"),
        }
    }
}

/// What waiters receive.
pub type Outcome = Result<Arc<CachedTable>, Failure>;

/// This process's part in a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Not yet known (claiming).
    Claiming,
    /// It computes, holding the claim.
    Owner,
    /// It computes without a claim (the store did not answer).
    Unclaimed,
    /// Another replica computes; this one reads its record.
    Follower,
}

/// One computation's record, here.
#[derive(Debug)]
pub struct Job {
    /// The job id: the table id, as in `/v1/jobs/{id}`.
    pub id: String,
    /// The table it computes.
    pub table_id: TableId,
    /// The table's key.
    pub key: TableKey,
    /// The source's estimate, seconds.
    pub estimated_seconds: f64,
    progress: AtomicU64,
    status: Mutex<Status>,
    /// Who waits for it or asked about it, and its cancellation.
    interest: Interest,
    /// A chunk of a split table, started by this replica's scout: wanted while its plan is.
    chunk: AtomicBool,
    /// Signalled when the role is settled (claimed, followed, or computed unclaimed).
    settled: Notify,
}

#[derive(Debug)]
struct Status {
    state: JobState,
    started: Option<Instant>,
    error: Option<String>,
    role: Role,
    /// A followed job's time left, from its record.
    remote_eta: Option<f64>,
}

/// A snapshot of a job, for `GET /v1/jobs/{id}`.
#[derive(Debug, Clone)]
pub struct JobView {
    pub id: String,
    pub table_id: TableId,
    pub state: JobState,
    pub fraction: f64,
    pub eta_seconds: f64,
    pub error: Option<String>,
}

impl JobView {
    /// The view of a job's record in the store.
    pub fn of_record(r: &Record, id: &TableId) -> JobView {
        let state = JobState::parse(&r.state).unwrap_or(JobState::Queued);
        let done = state == JobState::Done;
        // A claim whose lease has expired waits for a replica to take it over.
        let state = if state == JobState::Running && !r.is_live(claims::now_ms()) {
            JobState::Queued
        } else {
            state
        };
        JobView {
            id: id.to_string(),
            table_id: id.clone(),
            state,
            fraction: if done { 1.0 } else { finite_unit(r.fraction) },
            eta_seconds: if r.is_final() {
                0.0
            } else {
                finite_nonneg(r.eta_seconds)
            },
            error: r.error.clone(),
        }
    }

    /// The view of a stored table's (finished) job.
    pub fn done(id: &TableId) -> JobView {
        JobView {
            id: id.to_string(),
            table_id: id.clone(),
            state: JobState::Done,
            fraction: 1.0,
            eta_seconds: 0.0,
            error: None,
        }
    }
}

impl Job {
    fn new(prepared: &CostedKey) -> Job {
        Job {
            id: prepared.id.to_string(),
            table_id: prepared.id.clone(),
            key: prepared.key.clone(),
            estimated_seconds: finite_nonneg(prepared.estimated_seconds),
            progress: AtomicU64::new(0f64.to_bits()),
            status: Mutex::new(Status {
                state: JobState::Queued,
                started: None,
                error: None,
                role: Role::Claiming,
                remote_eta: None,
            }),
            interest: Interest::default(),
            chunk: AtomicBool::new(false),
            settled: Notify::new(),
        }
    }

    fn status(&self) -> std::sync::MutexGuard<'_, Status> {
        self.status.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn set_progress(&self, f: f64) {
        let f = finite_unit(f);
        // Progress only moves forward.
        let _ = self
            .progress
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |old| {
                (f > f64::from_bits(old)).then_some(f.to_bits())
            });
    }

    /// Fraction done, in [0, 1].
    pub fn fraction(&self) -> f64 {
        f64::from_bits(self.progress.load(Ordering::Relaxed))
    }

    /// The job's state now.
    pub fn state(&self) -> JobState {
        self.status().state
    }

    /// This process's part in it.
    pub fn role(&self) -> Role {
        self.status().role
    }

    /// Seconds left: see the module docs.
    pub fn eta_seconds(&self) -> f64 {
        let s = self.status();
        match s.state {
            JobState::Done | JobState::Failed | JobState::Cancelled => 0.0,
            _ if s.role == Role::Follower => s.remote_eta.unwrap_or(self.estimated_seconds),
            JobState::Queued => self.estimated_seconds,
            JobState::Running => {
                let elapsed = s.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
                eta(self.fraction(), elapsed, self.estimated_seconds)
            }
        }
    }

    /// A snapshot.
    pub fn view(&self) -> JobView {
        let (state, error) = {
            let s = self.status();
            (s.state, s.error.clone())
        };
        JobView {
            id: self.id.clone(),
            table_id: self.table_id.clone(),
            state,
            fraction: if state == JobState::Done {
                1.0
            } else {
                self.fraction()
            },
            eta_seconds: self.eta_seconds(),
            error,
        }
    }

    /// Someone asked about the job now.
    pub fn touch(&self) {
        self.interest.touch();
    }

    /// Marks it as a chunk of a split table (`chunks.rs`): the table's owner waits for it
    /// through the store, so it is not cancelled for want of interest here.
    pub fn mark_chunk(&self) {
        self.chunk.store(true, Ordering::Relaxed);
    }

    /// Whether anyone waits for it, or asked about it within `grace`.
    fn wanted(&self, grace: Duration) -> bool {
        self.chunk.load(Ordering::Relaxed) || self.interest.wanted(grace)
    }

    /// Asks the computation to stop (it does at its next progress report).
    pub fn request_cancel(&self, reason: &str) {
        self.interest.request_cancel(reason);
    }

    /// Whether cancellation was asked for.
    pub fn cancel_requested(&self) -> bool {
        self.interest.cancel_requested()
    }

    fn cancel_reason(&self) -> String {
        self.interest.cancel_reason()
    }

    fn set_role(&self, role: Role) {
        self.status().role = role;
        self.settled.notify_waiters();
    }

    /// Takes a followed job's state and progress from its record.
    fn follow_record(&self, r: &Record) {
        self.set_progress(r.fraction);
        let mut s = self.status();
        s.role = Role::Follower;
        if let Some(st) = JobState::parse(&r.state)
            && matches!(st, JobState::Queued | JobState::Running)
        {
            s.state = st;
        }
        s.remote_eta = Some(finite_nonneg(r.eta_seconds));
        drop(s);
        self.settled.notify_waiters();
    }

    /// The record this replica writes for its claim of generation `generation`.
    fn record(&self, owner: &str, generation: u64, lease: Duration) -> Record {
        let view = self.view();
        let now = claims::now_ms();
        Record {
            id: self.id.clone(),
            generation,
            owner: owner.to_string(),
            state: view.state.as_str().to_string(),
            fraction: view.fraction,
            eta_seconds: view.eta_seconds,
            estimated_seconds: self.estimated_seconds,
            error: view.error,
            expires_unix_ms: now + lease.as_millis() as u64,
            updated_unix_ms: now,
            key: self.key.clone(),
        }
    }
}

/// Seconds left of a running computation `fraction` done after `elapsed` s, estimated at
/// `estimate` s: the measured rate once there is progress; before, the estimate less the time
/// elapsed, at least 1 s (it is still running).
pub fn eta(fraction: f64, elapsed: f64, estimate: f64) -> f64 {
    let f = finite_unit(fraction);
    let e = if f > 0.0 {
        elapsed * (1.0 - f) / f
    } else {
        (estimate - elapsed).max(1.0)
    };
    finite_nonneg(e)
}

fn finite_nonneg(x: f64) -> f64 {
    if x.is_finite() { x.max(0.0) } else { 0.0 }
}

fn finite_unit(x: f64) -> f64 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The pool is full.
#[derive(Debug, Clone, Copy)]
pub struct PoolFull {
    /// Suggested seconds before retrying.
    pub retry_after_s: u64,
}

/// A computation someone is waiting on.
#[derive(Clone)]
pub struct Flight {
    /// Its record.
    pub job: Arc<Job>,
    rx: watch::Receiver<Option<Outcome>>,
    /// True for the caller that started it.
    pub started_here: bool,
}

impl Flight {
    /// Waits (at most 5 s) until the flight has claimed its table in the store, found it
    /// claimed, or given up claiming (store down): from then on every replica can answer for
    /// its job, so a `202` given after this is never followed by a `404` elsewhere.
    pub async fn settled(&self) {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(5);
        loop {
            let n = self.job.settled.notified();
            let ended = matches!(
                self.job.state(),
                JobState::Done | JobState::Failed | JobState::Cancelled
            );
            if ended || self.job.role() != Role::Claiming {
                return;
            }
            if tokio::time::timeout_at(deadline, n).await.is_err() {
                return;
            }
        }
    }

    /// Waits for the result. Dropping this future cancels nothing at once; a job that nobody
    /// waits for or asks about is cancelled after the grace period.
    pub async fn wait(mut self) -> Outcome {
        let job = self.job.clone();
        let _w = job.interest.waiting();
        match self.rx.wait_for(|o| o.is_some()).await {
            Ok(o) => o.clone().expect("waited for Some"),
            // The computing task ended without sending: only if it panicked outside the
            // blocking section, which is a bug.
            Err(_) => Err(Failure::Internal("the computation was lost".into())),
        }
    }
}

/// Every computation, running, queued, followed or recently finished.
pub struct Jobs {
    workers: Arc<Semaphore>,
    n_workers: usize,
    capacity: usize,
    lease: Duration,
    grace: Duration,
    /// This replica's name in the records it owns.
    replica: String,
    inner: Mutex<Inner>,
    /// Signalled whenever a computation finishes (for shutdown's drain).
    idle: Notify,
}

struct Inner {
    /// Unfinished flights by table id.
    in_flight: HashMap<TableId, Flight>,
    /// Kept records of finished jobs by job id.
    records: HashMap<String, Arc<Job>>,
    /// Finished job ids, oldest first.
    finished: VecDeque<String>,
}

impl Jobs {
    /// A pool of `workers` (at least 1) with room for `max_queue` waiting computations; claims
    /// held for `lease`, jobs cancelled after `grace` without interest; `replica` names this
    /// process in its records.
    pub fn new(
        workers: usize,
        max_queue: usize,
        lease: Duration,
        grace: Duration,
        replica: String,
    ) -> Jobs {
        let workers = workers.max(1);
        Jobs {
            workers: Arc::new(Semaphore::new(workers)),
            n_workers: workers,
            capacity: workers.saturating_add(max_queue),
            lease,
            grace,
            replica,
            inner: Mutex::new(Inner {
                in_flight: HashMap::new(),
                records: HashMap::new(),
                finished: VecDeque::new(),
            }),
            idle: Notify::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The job `id` known here: a flight's, or a finished one's kept record.
    pub fn get(&self, id: &str) -> Option<Arc<Job>> {
        let inner = self.lock();
        if let Ok(tid) = TableId::parse(id)
            && let Some(f) = inner.in_flight.get(&tid)
        {
            return Some(f.job.clone());
        }
        inner.records.get(id).cloned()
    }

    /// The unfinished flight of table `id`, if any (asking counts as interest in it).
    pub fn in_flight(&self, id: &TableId) -> Option<Flight> {
        self.lock().in_flight.get(id).cloned().map(|mut f| {
            f.started_here = false;
            f.job.touch();
            f
        })
    }

    /// Whether a flight of table `id` is here (without counting as interest).
    pub fn in_flight_any(&self, id: &TableId) -> bool {
        self.lock().in_flight.contains_key(id)
    }

    /// Resolves when a computation here finishes next.
    pub async fn finished(&self) {
        self.idle.notified().await
    }

    /// Workers free now.
    pub fn free_workers(&self) -> usize {
        self.workers.available_permits()
    }

    /// Unfinished flights (running, queued and followed).
    pub fn pending(&self) -> usize {
        self.lock().in_flight.len()
    }

    /// The claim lease.
    pub fn lease(&self) -> Duration {
        self.lease
    }

    /// Joins the flight of `prepared.id`, or starts one on `state`'s pool.
    ///
    /// Checks the memory cache again under the lock, so that a computation that finished since
    /// the caller looked is not repeated: `Ok(Err(entry))` is that cached table.
    pub fn join_or_start(
        &self,
        state: &AppState,
        prepared: CostedKey,
    ) -> Result<Result<Flight, Arc<CachedTable>>, PoolFull> {
        let mut inner = self.lock();
        if let Some(f) = inner.in_flight.get(&prepared.id) {
            let mut f = f.clone();
            f.started_here = false;
            f.job.touch();
            return Ok(Ok(f));
        }
        if let Some(entry) = state.cache().get(&prepared.id) {
            return Ok(Err(entry));
        }
        // Followed jobs take no worker and no place in the queue; small tables keep
        // `--reserved-workers` places beyond it (pools.rs).
        let computing = inner
            .in_flight
            .values()
            .filter(|f| f.job.role() != Role::Follower)
            .count();
        let capacity = if state.pools().is_small(&prepared) {
            self.capacity + state.config().reserved_workers
        } else {
            self.capacity
        };
        if computing >= capacity {
            let soonest = inner
                .in_flight
                .values()
                .map(|f| f.job.eta_seconds())
                .fold(f64::INFINITY, f64::min);
            let retry = if soonest.is_finite() {
                soonest.ceil()
            } else {
                1.0
            };
            return Err(PoolFull {
                retry_after_s: (retry as u64).clamp(1, 3600),
            });
        }
        let job = Arc::new(Job::new(&prepared));
        let (tx, rx) = watch::channel(None);
        let flight = Flight {
            job: job.clone(),
            rx,
            started_here: true,
        };
        inner.in_flight.insert(prepared.id.clone(), flight.clone());
        inner.records.remove(&job.id);
        drop(inner);
        tokio::spawn(run(state.clone(), prepared, job, tx));
        Ok(Ok(flight))
    }

    fn finish(&self, job: &Arc<Job>, outcome: &Outcome) {
        let followed = job.role() == Role::Follower;
        {
            let mut s = job.status();
            match outcome {
                Ok(_) => s.state = JobState::Done,
                Err(Failure::Cancelled(_)) => {
                    s.state = JobState::Cancelled;
                    s.error = Some(
                        outcome
                            .as_ref()
                            .err()
                            .map(|e| e.to_string())
                            .unwrap_or_default(),
                    );
                }
                Err(e) => {
                    s.state = JobState::Failed;
                    s.error = Some(e.to_string());
                }
            }
        }
        let mut inner = self.lock();
        inner.in_flight.remove(&job.table_id);
        // A follower that stopped following (nobody here asked any more) keeps no record: the
        // job goes on elsewhere, and its record is in the store.
        let stopped_following = followed && matches!(outcome, Err(Failure::Cancelled(_)));
        if !stopped_following {
            inner.records.insert(job.id.clone(), job.clone());
            inner.finished.push_back(job.id.clone());
        }
        while inner.finished.len() > MAX_FINISHED_RECORDS {
            if let Some(old) = inner.finished.pop_front() {
                inner.records.remove(&old);
            }
        }
        drop(inner);
        job.settled.notify_waiters();
        self.idle.notify_waiters();
    }

    /// Waits until no computation is pending, or `grace` has passed. Returns the number still
    /// pending.
    pub async fn drain(&self, grace: Duration) -> usize {
        let deadline = tokio::time::Instant::now() + grace;
        loop {
            let notified = self.idle.notified();
            let n = self.pending();
            if n == 0 {
                return 0;
            }
            if tokio::time::timeout_at(deadline, notified).await.is_err() {
                return self.pending();
            }
        }
    }

    /// The number of workers.
    pub fn workers(&self) -> usize {
        self.n_workers
    }
}

/// The flight's task: claims, then computes or follows, then tells the waiters.
async fn run(
    state: AppState,
    prepared: CostedKey,
    job: Arc<Job>,
    tx: watch::Sender<Option<Outcome>>,
) {
    let outcome = drive(&state, &prepared, &job).await;
    state.jobs().finish(&job, &outcome);
    // Receivers may all be gone (every client left); that is fine.
    let _ = tx.send(Some(outcome));
}

async fn drive(state: &AppState, prepared: &CostedKey, job: &Arc<Job>) -> Outcome {
    let jobs = state.jobs();
    let store = state.store();
    let lease = jobs.lease;
    let mut rounds = 0;
    loop {
        rounds += 1;
        if job.cancel_requested() {
            return Err(Failure::Cancelled(job.cancel_reason()));
        }
        let acquired = claims::acquire(store, &prepared.id, |g| {
            let mut r = job.record(&jobs.replica, g, lease);
            r.state = JobState::Queued.as_str().into();
            r
        })
        .await;
        match acquired {
            Ok(Acquired::Owned(claim)) => {
                if rounds > 1 {
                    state.metrics().jobs_taken_over.inc();
                    tracing::warn!(table = %prepared.id, generation = claim.generation, "took over a computation whose claim had expired");
                }
                return compute(state, prepared, job, Some(claim)).await;
            }
            Ok(Acquired::Done) => match state.lookup_store(&prepared.id).await {
                Ok(Some(entry)) => return Ok(entry),
                // Removed as corrupt, or unreadable: compute it (a few rounds at most).
                _ if rounds < 3 => continue,
                _ => return compute(state, prepared, job, None).await,
            },
            Ok(Acquired::Live(record)) => {
                if rounds == 1 {
                    state.metrics().jobs_followed.inc();
                }
                tracing::info!(table = %prepared.id, owner = %record.owner, generation = record.generation, "following the computation of another replica");
                if let Some(outcome) = follow(state, job, *record).await {
                    return outcome;
                }
                // The claim expired (or vanished): claim it again.
            }
            Err(e) => {
                state.metrics().store_errors.inc();
                tracing::warn!(table = %prepared.id, error = %crate::store::error_chain(&e), "cannot claim the table in the store; computing it here unclaimed");
                return compute(state, prepared, job, None).await;
            }
        }
    }
}

/// Follows another replica's computation of `job`'s table until the table is stored (the
/// outcome), the job ends (failed, cancelled), or the claim expires or vanishes (`None`: claim it
/// again).
async fn follow(state: &AppState, job: &Arc<Job>, mut record: Record) -> Option<Outcome> {
    let jobs = state.jobs();
    let store = state.store();
    let id = &job.table_id;
    job.follow_record(&record);
    let mut cancel_sent = false;
    let mut interest_sent: Option<Instant> = None;
    let mut store_failing_since: Option<Instant> = None;
    loop {
        tokio::time::sleep(claims::poll_every(jobs.lease)).await;
        if !job.wanted(jobs.grace) {
            return Some(Err(Failure::Cancelled(
                "nobody here waits for it any more".into(),
            )));
        }
        let read = async {
            if store.exists(id).await? {
                return Ok::<_, crate::StoreError>(Err(()));
            }
            Ok(Ok(claims::latest(store, id).await?))
        };
        match read.await {
            Ok(Err(())) => match state.lookup_store(id).await {
                Ok(Some(entry)) => return Some(Ok(entry)),
                _ => return None,
            },
            Ok(Ok(Some(r))) => {
                store_failing_since = None;
                record = r;
                job.follow_record(&record);
                match JobState::parse(&record.state) {
                    Some(JobState::Failed) => {
                        return Some(Err(Failure::Compute(ComputeError::new(
                            record.error.clone().unwrap_or_else(|| "failed".into()),
                        ))));
                    }
                    Some(JobState::Cancelled) => {
                        return Some(Err(Failure::Cancelled(
                            record.error.clone().unwrap_or_else(|| "cancelled".into()),
                        )));
                    }
                    _ => {}
                }
                if !record.is_live(claims::now_ms()) {
                    if job.cancel_requested() {
                        return Some(Err(Failure::Cancelled(job.cancel_reason())));
                    }
                    return None;
                }
            }
            Ok(Ok(None)) => return None,
            Err(e) => {
                let since = *store_failing_since.get_or_insert_with(Instant::now);
                tracing::debug!(table = %id, error = %e, "cannot read the followed job");
                // The store gone for longer than a lease: nobody can finish it there.
                if since.elapsed() > jobs.lease {
                    return None;
                }
                continue;
            }
        }
        if job.cancel_requested() && !cancel_sent {
            cancel_sent = claims::request_cancel(store, id, record.generation)
                .await
                .is_ok();
        }
        if interest_sent.is_none_or(|t| t.elapsed() >= claims::renew_every(jobs.lease)) {
            let _ = claims::note_interest(store, id).await;
            interest_sent = Some(Instant::now());
        }
    }
}

/// The panic payload with which a cancelled computation unwinds from its progress report (no
/// panic hook runs for it: `resume_unwind`).
struct Cancelled;

/// The progress and cancellation a computation sees.
struct Control(Arc<Job>);

impl JobProgress for Control {
    fn report(&self, fraction: f64) {
        self.0.set_progress(fraction);
        if self.0.cancel_requested() {
            std::panic::resume_unwind(Box::new(Cancelled));
        }
    }
    fn cancelled(&self) -> bool {
        self.0.cancel_requested()
    }
}

/// Computes `prepared` here: waits for a worker, computes on a blocking thread, encodes, stores,
/// caches; meanwhile renews the claim, if any, and watches for cancellation.
async fn compute(
    state: &AppState,
    prepared: &CostedKey,
    job: &Arc<Job>,
    claim: Option<Claim>,
) -> Outcome {
    let jobs = state.jobs();
    let metrics = state.metrics().clone();
    job.set_role(if claim.is_some() {
        Role::Owner
    } else {
        Role::Unclaimed
    });
    let (stop_tx, stop_rx) = watch::channel(false);
    let supervisor = tokio::spawn(supervise(
        state.clone(),
        job.clone(),
        claim.clone(),
        stop_rx,
    ));
    let split = {
        let c = state.config();
        let nw = prepared.key.wavelengths_nm.len();
        state.source().splits_by_wavelength()
            && prepared.estimated_seconds > c.chunk_s
            && nw > c.chunk_wavelengths.max(1)
    };
    if split && let Some(outcome) = compute_chunked(state, prepared, job).await {
        let _ = stop_tx.send(true);
        let _ = supervisor.await;
        return finish_owned(state, prepared, job, claim, outcome).await;
    }
    metrics.queue_depth.inc();
    // A worker slot, its share of the memory budget and its rayon pool (pools.rs), unless the
    // job is cancelled while it waits.
    let peak = state.source().peak_bytes(prepared);
    let cancelled = job.interest.cancelled();
    let permit = if job.cancel_requested() {
        None
    } else {
        tokio::select! {
            p = state.pools().acquire(prepared, peak, jobs.workers.clone()) => Some(p),
            _ = cancelled => None,
        }
    };
    metrics.queue_depth.dec();
    let outcome = match permit {
        Some(permit) if !job.cancel_requested() => {
            let o = compute_with(state, prepared, job, permit.pool()).await;
            drop(permit);
            o
        }
        _ => Err(Failure::Cancelled(job.cancel_reason())),
    };
    let _ = stop_tx.send(true);
    let _ = supervisor.await;
    finish_owned(state, prepared, job, claim, outcome).await
}

/// What the owner does once the table is made or not: removes or closes its claim, and offers a
/// table the store refused to it again later.
async fn finish_owned(
    state: &AppState,
    prepared: &CostedKey,
    job: &Arc<Job>,
    claim: Option<Claim>,
    outcome: Outcome,
) -> Outcome {
    let jobs = state.jobs();
    let metrics = state.metrics().clone();
    if let Some(claim) = &claim {
        let store = state.store();
        let final_state = match &outcome {
            Ok(entry) if entry.stored => {
                if let Err(e) = claims::clear(store, &prepared.id).await {
                    tracing::warn!(table = %prepared.id, error = %e, "could not remove the finished job's claims");
                }
                None
            }
            // Computed but not stored (the store is down or full): kept trying in the
            // background, the claim held meanwhile, so that nobody computes it again.
            Ok(_) => None,
            Err(Failure::Cancelled(why)) => Some((JobState::Cancelled, why.clone())),
            Err(e) => Some((JobState::Failed, e.to_string())),
        };
        if let Some((st, why)) = final_state {
            let mut r = job.record(&jobs.replica, claim.generation, Duration::ZERO);
            r.state = st.as_str().into();
            r.error = Some(why);
            if let Err(e) = claims::write(store, claim, &r).await {
                tracing::warn!(table = %prepared.id, error = %e, "could not record the job's end");
            }
        }
    }
    // Computed but not stored (the store is down or full): offered to it again in the
    // background, the claim held meanwhile, so that nobody computes it again.
    if let Ok(entry) = &outcome
        && !entry.stored
    {
        tokio::spawn(store_later(
            state.clone(),
            job.clone(),
            entry.clone(),
            claim.clone(),
        ));
    }
    if let Err(Failure::Cancelled(why)) = &outcome {
        metrics.jobs_cancelled.inc();
        tracing::info!(table = %prepared.id, reason = %why, "job cancelled");
    }
    outcome
}

/// How long a table the store refused is offered to it again.
const STORE_LATER_FOR: Duration = Duration::from_secs(3600);

/// Writes a computed table the store refused once it takes writes again (every renewal period,
/// for [`STORE_LATER_FOR`]), renewing the claim meanwhile; then removes the job's folder and
/// keeps the table as stored. Nothing computed while the store was down is lost.
async fn store_later(
    state: AppState,
    job: Arc<Job>,
    entry: Arc<CachedTable>,
    claim: Option<Claim>,
) {
    let jobs = state.jobs();
    let store = state.store();
    let started = Instant::now();
    while started.elapsed() < STORE_LATER_FOR {
        tokio::time::sleep(claims::renew_every(jobs.lease)).await;
        if store.put(&entry.id, entry.bytes.clone()).await.is_ok() {
            if claim.is_some() {
                let _ = claims::clear(store, &entry.id).await;
            }
            state.remember(Arc::new(CachedTable {
                id: entry.id.clone(),
                bytes: entry.bytes.clone(),
                table: entry.table.clone(),
                stored: true,
            }));
            tracing::info!(table = %entry.id, "stored the table the store had refused");
            return;
        }
        if let Some(claim) = &claim {
            let r = job.record(&jobs.replica, claim.generation, jobs.lease);
            let _ = claims::write(store, claim, &r).await;
        }
    }
    tracing::error!(table = %entry.id, "the store refused the table for an hour; giving up on it");
}

/// While `job` waits or computes here: renews its claim (with its progress), notices a claim
/// lost to another replica, a cancel mark, interest from other replicas, and cancels the job when
/// nobody wants it for the grace period.
async fn supervise(
    state: AppState,
    job: Arc<Job>,
    mut claim: Option<Claim>,
    mut stop: watch::Receiver<bool>,
) {
    let jobs = state.jobs();
    let store = state.store();
    let mut interest_seen = None;
    loop {
        let tick = tokio::time::sleep(claims::renew_every(jobs.lease));
        tokio::select! {
            _ = tick => {}
            _ = stop.wait_for(|s| *s) => return,
        }
        if !job.wanted(jobs.grace) && !job.cancel_requested() {
            tracing::info!(table = %job.table_id, grace_s = jobs.grace.as_secs_f64(), "nobody waits for the job or asks about it: cancelling");
            job.request_cancel("nobody waited for it or asked about it");
        }
        let Some(c) = &claim else { continue };
        // The claim's generation is this replica's alone to write: renewing is a plain write.
        let r = job.record(&jobs.replica, c.generation, jobs.lease);
        if let Err(e) = claims::write(store, c, &r).await {
            tracing::warn!(table = %job.table_id, error = %e, "could not renew the claim");
        }
        match claims::scan(store, &job.table_id).await {
            Ok(f) => {
                if f.latest.is_some_and(|g| g > c.generation) {
                    state.metrics().claims_lost.inc();
                    tracing::warn!(table = %job.table_id, generation = c.generation, "another replica took the claim over; finishing without renewing it");
                    claim = None;
                    continue;
                }
                if f.cancelled.contains(&c.generation) && !job.cancel_requested() {
                    job.request_cancel("cancelled by a request to another replica");
                }
                if f.interest.is_some() && f.interest != interest_seen {
                    if interest_seen.is_some() {
                        job.touch();
                    }
                    interest_seen = f.interest;
                }
            }
            Err(e) => tracing::debug!(table = %job.table_id, error = %e, "cannot read the claims"),
        }
    }
}

/// The computation proper, holding a worker, in the rayon pool `pool` (pools.rs).
async fn compute_with(
    state: &AppState,
    prepared: &CostedKey,
    job: &Arc<Job>,
    pool: Arc<rayon::ThreadPool>,
) -> Outcome {
    let metrics = state.metrics().clone();
    metrics.running.inc();
    {
        let mut s = job.status();
        s.state = JobState::Running;
        s.started = Some(Instant::now());
    }
    let span = tracing::info_span!("compute", table = %prepared.id);
    let started = Instant::now();
    let source = state.source();
    let job2 = job.clone();
    let prepared2 = prepared.clone();
    let result = tokio::task::spawn_blocking(move || {
        let _g = span.enter();
        tracing::info!(
            estimated_seconds = prepared2.estimated_seconds,
            cost_units = prepared2.cost_units,
            "computing"
        );
        let control = Control(job2.clone());
        let computed = std::panic::catch_unwind(AssertUnwindSafe(|| {
            pool.install(|| source.compute_job(&prepared2, &control))
        }));
        let table = match computed {
            Ok(Ok(t)) => t,
            _ if job2.cancel_requested() => return Err(Failure::Cancelled(job2.cancel_reason())),
            Ok(Err(e)) => return Err(Failure::Compute(e)),
            Err(panic) => std::panic::resume_unwind(panic),
        };
        if table.id != prepared2.id {
            return Err(Failure::Internal(format!(
                "the source returned table {} for key {}",
                table.id, prepared2.id
            )));
        }
        let bytes = encode(&table, &EncodeOptions::default())
            .map_err(|e| Failure::Internal(format!("the computed table does not encode: {e}")))?;
        Ok((table.narrowed(), Bytes::from(bytes)))
    })
    .await;
    metrics.running.dec();
    let seconds = started.elapsed().as_secs_f64();
    metrics.compute_seconds.inc_by(seconds);
    metrics.compute_duration.observe(seconds);
    match result {
        Ok(Ok((table, bytes))) => {
            metrics.tables_computed.inc();
            tracing::info!(table = %prepared.id, seconds, "computed");
            Ok(keep(state, prepared, table, bytes).await)
        }
        Ok(Err(f)) => {
            match &f {
                Failure::Compute(e) => {
                    metrics.compute_failures.inc();
                    tracing::warn!(table = %prepared.id, error = %e, "computation refused")
                }
                Failure::Internal(e) => {
                    metrics.compute_failures.inc();
                    tracing::error!(table = %prepared.id, error = %e, "computation failed")
                }
                Failure::Cancelled(_) => {}
            }
            Err(f)
        }
        Err(join) => {
            metrics.compute_failures.inc();
            tracing::error!(table = %prepared.id, error = %join, "the table source panicked");
            Err(Failure::Internal("the table source panicked".into()))
        }
    }
}

/// Stores a made table (its file `bytes`, `table` as stored) and keeps it in memory.
async fn keep(
    state: &AppState,
    prepared: &CostedKey,
    table: glory_format::Table,
    bytes: Bytes,
) -> Arc<CachedTable> {
    let metrics = state.metrics();
    let stored = match state.store().put(&prepared.id, bytes.clone()).await {
        Ok(()) => true,
        Err(e) => {
            metrics.store_errors.inc();
            metrics.tables_not_stored.inc();
            tracing::error!(
                table = %prepared.id,
                error = %crate::store::error_chain(&e),
                "could not store the table; serving it from memory only (Glory-Stored: false)"
            );
            false
        }
    };
    let entry = Arc::new(CachedTable {
        id: prepared.id.clone(),
        bytes,
        table,
        stored,
    });
    state.remember(entry.clone());
    entry
}

/// The owner's part in a split table (`chunks.rs`): writes the chunk plan, waits until every
/// chunk is stored (the scouts of every replica, this one's included, compute them), assembles
/// and keeps the table. `None` when the plan cannot be written (the store is down): then the
/// table is computed here in one piece.
async fn compute_chunked(
    state: &AppState,
    prepared: &CostedKey,
    job: &Arc<Job>,
) -> Option<Outcome> {
    let store = state.store();
    let keys = crate::chunks::chunk_keys(&prepared.key, state.config().chunk_wavelengths);
    let plan = crate::chunks::Plan {
        id: prepared.id.to_string(),
        chunks: keys.clone(),
    };
    if let Err(e) = crate::chunks::write_plan(state, &prepared.id, &plan).await {
        tracing::warn!(table = %prepared.id, error = %e, "cannot write the chunk plan; computing the table in one piece");
        return None;
    }
    tracing::info!(table = %prepared.id, chunks = keys.len(), "split into wavelength chunks");
    {
        let mut s = job.status();
        s.state = JobState::Running;
        s.started = Some(Instant::now());
    }
    let ids: Vec<TableId> = keys.iter().map(|k| k.id()).collect();
    let total: usize = keys.iter().map(|k| k.wavelengths_nm.len()).sum();
    // Chunks found stored stay so until the assembly removes them: each round looks only at
    // the others, once a second or as soon as a computation here finishes.
    let mut stored = vec![false; ids.len()];
    // Rounds in which a chunk found stored could not be read back (removed as corrupt, or the
    // store unreadable): the chunk is looked for again and computed again if need be.
    let mut read_back_failures = 0;
    let parts = loop {
        if job.cancel_requested() {
            crate::chunks::remove_plan(state, &prepared.id).await;
            return Some(Err(Failure::Cancelled(job.cancel_reason())));
        }
        for (i, id) in ids.iter().enumerate() {
            if !stored[i] && store.exists(id).await.unwrap_or(false) {
                stored[i] = true;
            }
        }
        let done: usize = keys
            .iter()
            .zip(&stored)
            .filter(|(_, s)| **s)
            .map(|(k, _)| k.wavelengths_nm.len())
            .sum();
        job.set_progress(done as f64 / total.max(1) as f64);
        if done == total {
            let mut parts = Vec::with_capacity(ids.len());
            for (i, id) in ids.iter().enumerate() {
                match state.lookup_store(id).await {
                    Ok(Some(e)) => parts.push(e.table.clone()),
                    _ => stored[i] = false,
                }
            }
            if parts.len() == ids.len() {
                break parts;
            }
            read_back_failures += 1;
            if read_back_failures >= 3 {
                return Some(Err(Failure::Internal(
                    "chunks of a split table could not be read back".into(),
                )));
            }
            // Written again, the plan is read again by every scout, which then looks for its
            // chunks anew (they remember the chunks they found stored while the plan stands).
            let _ = crate::chunks::write_plan(state, &prepared.id, &plan).await;
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs(1)) => {}
            _ = state.jobs().finished() => {}
        }
    };
    let table = crate::chunks::assemble(&prepared.key, &parts);
    let bytes = match encode(&table, &EncodeOptions::default()) {
        Ok(b) => Bytes::from(b),
        Err(e) => {
            return Some(Err(Failure::Internal(format!(
                "the assembled table does not encode: {e}"
            ))));
        }
    };
    let entry = keep(state, prepared, table.narrowed(), bytes).await;
    state.metrics().tables_assembled.inc();
    tracing::info!(table = %prepared.id, chunks = ids.len(), "assembled from its chunks");
    crate::chunks::remove_plan(state, &prepared.id).await;
    for id in &ids {
        // A store that fails one request now and then must not leave a chunk behind.
        for _ in 0..3 {
            if store.delete(id).await.is_ok() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        let _ = claims::clear(store, id).await;
    }
    Some(Ok(entry))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_left_is_never_zero_while_running_and_follows_the_rate() {
        // No progress yet, past the estimate: still at least a second, not 0.
        assert_eq!(eta(0.0, 50.0, 12.0), 1.0);
        assert_eq!(eta(0.0, 2.0, 12.0), 10.0);
        // Below 5 %: from the measured rate, not the estimate.
        assert!((eta(0.01, 10.0, 1.0) - 990.0).abs() < 1e-9);
        assert!((eta(0.24, 50.0, 12.0) - 50.0 * 0.76 / 0.24).abs() < 1e-9);
        assert_eq!(eta(1.0, 5.0, 1.0), 0.0);
        assert_eq!(eta(f64::NAN, 5.0, 10.0), 5.0);
    }
}
