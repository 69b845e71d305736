//! Where computations run, kept apart from serving and from each other.
//!
//! - **Three rayon pools**, sized by configuration: heavy tables (`--compute-threads`, at
//!   `--compute-nice`), small tables (`--small-threads`: estimated at most `--inline-seconds`)
//!   and pictures (`--render-threads`). The builder and the renderer run inside
//!   [`rayon::ThreadPool::install`], so their parallel loops stay in their own pool: a heavy
//!   build that has every one of its threads busy holds none of the others, and the
//!   operating system gives serving and small work the CPU first (the heavy threads are
//!   niced).
//! - **Worker slots.** A heavy computation takes one of the `--workers` slots; a small one takes
//!   one of the `--reserved-workers` slots kept for it, or a general one, whichever frees
//!   first. So a heavy job cannot take the capacity of small tables.
//! - **Memory.** A heavy computation waits until its estimated peak memory
//!   ([`crate::TableSource::peak_bytes`]) fits in the compute memory budget beside the running
//!   ones, and holds that share until it ends. Small computations are not held back by it (their
//!   peak is bounded by their size: a table estimated at most `--inline-seconds`).

use std::sync::Arc;

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::config::Config;
use crate::source::CostedKey;

/// Bytes per permit of the memory semaphore.
pub const MEMORY_UNIT: u64 = 64 << 10;

/// The pools and the slots of one server.
pub struct Pools {
    heavy: Arc<rayon::ThreadPool>,
    small: Arc<rayon::ThreadPool>,
    render: Arc<rayon::ThreadPool>,
    reserved: Arc<Semaphore>,
    memory: Arc<Semaphore>,
    memory_units: u32,
    small_seconds: f64,
}

/// What a running computation holds: its slot, its share of memory, and the pool it runs in.
/// Dropping it gives them back.
pub struct Lease {
    pool: Arc<rayon::ThreadPool>,
    _slot: Option<OwnedSemaphorePermit>,
    _memory: Option<OwnedSemaphorePermit>,
    /// Whether it runs in the small pool.
    pub small: bool,
}

impl Lease {
    /// The rayon pool to run the computation in.
    pub fn pool(&self) -> Arc<rayon::ThreadPool> {
        self.pool.clone()
    }
}

fn pool(name: &'static str, threads: usize, nice: i32) -> Arc<rayon::ThreadPool> {
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(move |i| format!("glory-{name}-{i}"))
        .start_handler(move |_| lower_priority(nice));
    match b.build() {
        Ok(p) => Arc::new(p),
        // Only when no thread can be spawned at all; one more try with a single thread.
        Err(e) => {
            tracing::error!(error = %e, pool = name, "cannot start the pool's threads");
            Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .expect("a one-thread pool"),
            )
        }
    }
}

/// Raises the calling thread's nice value by `nice` (Linux: per thread).
fn lower_priority(nice: i32) {
    if nice <= 0 {
        return;
    }
    #[cfg(target_os = "linux")]
    // SAFETY: plain system calls on the calling thread, no memory passed.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        let _ = libc::setpriority(libc::PRIO_PROCESS, tid, nice.clamp(0, 19));
    }
}

impl Pools {
    /// The pools `config` asks for.
    pub fn new(config: &Config) -> Pools {
        let units = config.compute_memory_budget().div_ceil(MEMORY_UNIT);
        let units = u32::try_from(units)
            .unwrap_or(u32::MAX)
            .min(Semaphore::MAX_PERMITS as u32);
        Pools {
            heavy: pool("compute", config.compute_threads, config.compute_nice),
            small: pool("small", config.small_threads, 0),
            render: pool("render", config.render_threads, 0),
            reserved: Arc::new(Semaphore::new(config.reserved_workers)),
            memory: Arc::new(Semaphore::new(units as usize)),
            memory_units: units,
            small_seconds: config.inline_seconds,
        }
    }

    /// The pool pictures are rendered in.
    pub fn render(&self) -> Arc<rayon::ThreadPool> {
        self.render.clone()
    }

    /// Whether `prepared` is a small computation.
    pub fn is_small(&self, prepared: &CostedKey) -> bool {
        prepared.estimated_seconds <= self.small_seconds
    }

    /// Waits for what `prepared` needs to run, `general` being the `--workers` slots: a slot
    /// (a reserved one or a general one for a small table, a general one for a heavy one) and,
    /// for a heavy one, its peak memory of `peak_bytes`.
    pub async fn acquire(
        &self,
        prepared: &CostedKey,
        peak_bytes: f64,
        general: Arc<Semaphore>,
    ) -> Lease {
        if self.is_small(prepared) {
            let slot = tokio::select! {
                biased;
                p = self.reserved.clone().acquire_owned() => p.ok(),
                p = general.acquire_owned() => p.ok(),
            };
            return Lease {
                pool: self.small.clone(),
                _slot: slot,
                _memory: None,
                small: true,
            };
        }
        let units = if peak_bytes.is_finite() && peak_bytes > 0.0 {
            ((peak_bytes / MEMORY_UNIT as f64).ceil() as u64).min(self.memory_units as u64) as u32
        } else {
            0
        };
        // Memory first, then a slot: a computation waiting for memory holds no worker.
        let memory = if units > 0 {
            self.memory.clone().acquire_many_owned(units).await.ok()
        } else {
            None
        };
        let slot = general.acquire_owned().await.ok();
        Lease {
            pool: self.heavy.clone(),
            _slot: slot,
            _memory: memory,
            small: false,
        }
    }

    /// Bytes of the compute memory budget held by running computations now.
    pub fn memory_held(&self) -> u64 {
        (self.memory_units as u64 - self.memory.available_permits() as u64) * MEMORY_UNIT
    }
}
