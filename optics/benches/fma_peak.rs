//! The machine's f64 arithmetic limit, measured: independent fused multiply-adds on registers only
//! (no memory traffic), at the widest vector width the CPU has, on one thread and on every core.
//!
//! Each thread runs `CHAINS` independent accumulators of 8 lanes, `acc = acc·a + b`, so that the FMA
//! latency (4 cycles) is hidden by ≥ 8 chains in flight per unit; one FMA = 2 flops per lane. This is
//! the limit BENCHMARKS.md §2 compares the table builder's counted work with.
//!
//! Run: `cargo bench -p glory-optics --bench fma_peak`

#[path = "common/cpu_time.rs"]
mod cpu_time;
#[path = "common/fma.rs"]
mod fma;
use fma::{CHAINS, LANES, run};
use std::time::Instant;

fn main() {
    let iters = 100_000_000;
    run(iters / 10, true); // warm up, let the clock settle
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    for rep in 0..4 {
        let wide = rep % 2 == 0;
        let (one, one_cpu, name) = run(iters, wide);
        let t = Instant::now();
        let per: Vec<(f64, f64)> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..threads)
                .map(|_| {
                    s.spawn(|| {
                        let r = run(iters, wide);
                        (r.0, r.1)
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let wall = t.elapsed().as_secs_f64();
        let lanes = if name == "avx2" { 4 } else { LANES };
        let all = 2.0 * (threads * iters * CHAINS * lanes) as f64 / wall;
        let per_cpu: f64 = per.iter().map(|p| p.1).sum::<f64>() / threads as f64;
        println!(
            "fma_peak run {rep} ({name}): 1 thread {:.1} GFLOP/s wall, {:.1} per CPU second; \
             {threads} threads {:.1} GFLOP/s wall, {:.1} per thread CPU second",
            one * 1e-9,
            one_cpu * 1e-9,
            all * 1e-9,
            per_cpu * 1e-9,
        );
    }
}
