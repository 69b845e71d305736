//! Thread CPU time for the benchmarks that run on a shared machine.

/// CPU seconds of the calling thread (/proc/thread-self/stat, Linux; NaN elsewhere): on a machine
/// shared with other work the thread's CPU time, not the wall time, is what its work took.
pub fn thread_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/thread-self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15, in
    // USER_HZ (100 per second on every mainstream configuration).
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (ticks(11) + ticks(12)) / 100.0
}

/// CPU seconds of every thread of this process, to the nanosecond: the sum over
/// /proc/self/task/*/schedstat of the time on a CPU (Linux; NaN elsewhere). For work that runs in a
/// thread pool, where the calling thread's own time says nothing.
#[allow(dead_code)]
pub fn process_cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    let mut ns = 0u64;
    for t in tasks.flatten() {
        let Ok(s) = std::fs::read_to_string(t.path().join("schedstat")) else {
            continue;
        };
        ns += s
            .split_whitespace()
            .next()
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0);
    }
    ns as f64 * 1e-9
}
