//! Computations: one per table id, shared by everyone who asks, on a bounded pool.
//!
//! **Singleflight.** [`Jobs::join_or_start`] either joins the computation already running for an
//! id or starts one; every waiter gets the same result. The computation runs in its own task, so
//! a client that disconnects cancels nothing for the others, and the result is written to the
//! store and the memory cache *before* the computation stops being findable here, so a request
//! that arrives in between finds it in one place or the other.
//!
//! **The pool.** At most `workers` computations run at once; at most `max_queue` more wait.
//! Beyond that, a new computation is refused ([`PoolFull`], 503 with `Retry-After`). Joining a
//! computation that already exists is always allowed.
//!
//! **Job records.** Each computation has a [`Job`]: state (queued, running, done, failed),
//! fraction done, estimated time left, and the table's URL when done. Records of finished jobs
//! are kept for the most recent [`MAX_FINISHED_RECORDS`] and hold no table.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use bytes::Bytes;
use glory_format::{EncodeOptions, TableId, encode};
use tokio::sync::{Semaphore, watch};

use crate::AppState;
use crate::cache::CachedTable;
use crate::source::{ComputeError, CostedKey};

/// Finished job records kept for polling.
pub const MAX_FINISHED_RECORDS: usize = 10_000;

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobState {
    Queued,
    Running,
    Done,
    Failed,
}

impl JobState {
    /// The name the API uses.
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Done => "done",
            JobState::Failed => "failed",
        }
    }
}

/// Why a computation produced no table.
#[derive(Debug, Clone)]
pub enum Failure {
    /// The source refused or failed.
    Compute(ComputeError),
    /// The source panicked or returned a table that does not encode: a bug, logged.
    Internal(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Compute(e) => write!(f, "{e}"),
            Failure::Internal(e) => write!(f, "internal error: {e}"),
        }
    }
}

/// What waiters receive.
pub type Outcome = Result<Arc<CachedTable>, Failure>;

/// One computation's record.
#[derive(Debug)]
pub struct Job {
    /// The job id (a UUID), as in `/v1/jobs/{id}`.
    pub id: String,
    /// The table it computes.
    pub table_id: TableId,
    /// The source's estimate, seconds.
    pub estimated_seconds: f64,
    progress: AtomicU64,
    status: Mutex<Status>,
}

#[derive(Debug)]
struct Status {
    state: JobState,
    started: Option<Instant>,
    error: Option<String>,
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

impl Job {
    fn new(prepared: &CostedKey) -> Job {
        Job {
            id: uuid::Uuid::new_v4().to_string(),
            table_id: prepared.id.clone(),
            estimated_seconds: finite_nonneg(prepared.estimated_seconds),
            progress: AtomicU64::new(0f64.to_bits()),
            status: Mutex::new(Status {
                state: JobState::Queued,
                started: None,
                error: None,
            }),
        }
    }

    fn status(&self) -> std::sync::MutexGuard<'_, Status> {
        self.status.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn set_progress(&self, f: f64) {
        let f = if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            0.0
        };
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

    /// Seconds left: from the progress rate once there is some, else from the estimate.
    pub fn eta_seconds(&self) -> f64 {
        let s = self.status();
        match s.state {
            JobState::Done | JobState::Failed => 0.0,
            JobState::Queued => self.estimated_seconds,
            JobState::Running => {
                let elapsed = s.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
                let f = self.fraction();
                let eta = if f >= 0.05 {
                    elapsed * (1.0 - f) / f
                } else {
                    self.estimated_seconds - elapsed
                };
                finite_nonneg(eta)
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
}

fn finite_nonneg(x: f64) -> f64 {
    if x.is_finite() { x.max(0.0) } else { 0.0 }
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
    /// Waits for the result. Dropping this future cancels nothing.
    pub async fn wait(mut self) -> Outcome {
        match self.rx.wait_for(|o| o.is_some()).await {
            Ok(o) => o.clone().expect("waited for Some"),
            // The computing task ended without sending: only if it panicked outside the
            // blocking section, which is a bug.
            Err(_) => Err(Failure::Internal("the computation was lost".into())),
        }
    }
}

/// Every computation, running, queued or recently finished.
pub struct Jobs {
    workers: Arc<Semaphore>,
    n_workers: usize,
    capacity: usize,
    inner: Mutex<Inner>,
    /// Signalled whenever a computation finishes (for shutdown's drain).
    idle: tokio::sync::Notify,
}

struct Inner {
    /// Unfinished computations by table id.
    in_flight: HashMap<TableId, Flight>,
    /// Every kept record by job id.
    records: HashMap<String, Arc<Job>>,
    /// Finished job ids, oldest first.
    finished: VecDeque<String>,
}

impl Jobs {
    /// A pool of `workers` (at least 1) with room for `max_queue` waiting computations.
    pub fn new(workers: usize, max_queue: usize) -> Jobs {
        let workers = workers.max(1);
        Jobs {
            workers: Arc::new(Semaphore::new(workers)),
            n_workers: workers,
            capacity: workers.saturating_add(max_queue),
            inner: Mutex::new(Inner {
                in_flight: HashMap::new(),
                records: HashMap::new(),
                finished: VecDeque::new(),
            }),
            idle: tokio::sync::Notify::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The record of job `id`.
    pub fn get(&self, id: &str) -> Option<Arc<Job>> {
        self.lock().records.get(id).cloned()
    }

    /// The unfinished computation of table `id`, if any.
    pub fn in_flight(&self, id: &TableId) -> Option<Flight> {
        self.lock().in_flight.get(id).cloned().map(|mut f| {
            f.started_here = false;
            f
        })
    }

    /// Unfinished computations (running and queued).
    pub fn pending(&self) -> usize {
        self.lock().in_flight.len()
    }

    /// Joins the computation of `prepared.id`, or starts one on `state`'s pool.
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
            return Ok(Ok(f));
        }
        if let Some(entry) = state.cache().get(&prepared.id) {
            return Ok(Err(entry));
        }
        // Small tables keep `--reserved-workers` places beyond the queue (pools.rs).
        let capacity = if state.pools().is_small(&prepared) {
            self.capacity + state.config().reserved_workers
        } else {
            self.capacity
        };
        if inner.in_flight.len() >= capacity {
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
        inner.records.insert(job.id.clone(), job.clone());
        drop(inner);
        state.metrics().queue_depth.inc();
        tokio::spawn(run(state.clone(), prepared, job, tx));
        Ok(Ok(flight))
    }

    fn finish(&self, job: &Job, outcome: &Outcome) {
        {
            let mut s = job.status();
            match outcome {
                Ok(_) => s.state = JobState::Done,
                Err(e) => {
                    s.state = JobState::Failed;
                    s.error = Some(e.to_string());
                }
            }
        }
        let mut inner = self.lock();
        inner.in_flight.remove(&job.table_id);
        inner.finished.push_back(job.id.clone());
        while inner.finished.len() > MAX_FINISHED_RECORDS {
            if let Some(old) = inner.finished.pop_front() {
                inner.records.remove(&old);
            }
        }
        drop(inner);
        self.idle.notify_waiters();
    }

    /// Waits until no computation is pending, or `grace` has passed. Returns the number still
    /// pending.
    pub async fn drain(&self, grace: std::time::Duration) -> usize {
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

/// The computing task: waits for a worker, computes on a blocking thread, encodes, stores,
/// caches, then tells the waiters.
async fn run(
    state: AppState,
    prepared: CostedKey,
    job: Arc<Job>,
    tx: watch::Sender<Option<Outcome>>,
) {
    let jobs = state.jobs();
    let metrics = state.metrics().clone();
    // A worker slot, its share of the memory budget and its rayon pool (pools.rs).
    let peak = state.source().peak_bytes(&prepared);
    let permit = state
        .pools()
        .acquire(&prepared, peak, jobs.workers.clone())
        .await;
    let pool = permit.pool();
    metrics.queue_depth.dec();
    metrics.running.inc();
    {
        let mut s = job.status();
        s.state = JobState::Running;
        s.started = Some(Instant::now());
    }
    let span = tracing::info_span!("compute", table = %prepared.id, job = %job.id);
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
        let progress = |f: f64| job2.set_progress(f);
        let table = pool
            .install(|| source.compute(&prepared2, &progress))
            .map_err(Failure::Compute)?;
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
    drop(permit);
    metrics.running.dec();
    let seconds = started.elapsed().as_secs_f64();
    metrics.compute_seconds.inc_by(seconds);
    metrics.compute_duration.observe(seconds);
    let outcome: Outcome = match result {
        Ok(Ok((table, bytes))) => {
            metrics.tables_computed.inc();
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
            tracing::info!(table = %entry.id, seconds, bytes = entry.bytes.len(), "computed");
            Ok(entry)
        }
        Ok(Err(f)) => {
            metrics.compute_failures.inc();
            match &f {
                Failure::Compute(e) => {
                    tracing::warn!(table = %prepared.id, error = %e, "computation refused")
                }
                Failure::Internal(e) => {
                    tracing::error!(table = %prepared.id, error = %e, "computation failed")
                }
            }
            Err(f)
        }
        Err(join) => {
            metrics.compute_failures.inc();
            tracing::error!(table = %prepared.id, error = %join, "the table source panicked");
            Err(Failure::Internal("the table source panicked".into()))
        }
    };
    jobs.finish(&job, &outcome);
    // Receivers may all be gone (every client left); that is fine.
    let _ = tx.send(Some(outcome));
}
