//! The machine's f64 arithmetic limit: independent fused multiply-adds on registers only (no memory
//! traffic), at the widest vector width the CPU has, on the calling thread. Shared by the
//! `fma_peak` and `arithmetic_limit` benches.
//!
//! Each call runs `CHAINS` independent accumulators of 8 lanes, `acc = acc·a + b`, so that the FMA
//! latency (4 cycles) is hidden by ≥ 8 chains in flight per unit; one FMA = 2 flops per lane.

use super::cpu_time::thread_cpu_seconds;
use std::hint::black_box;
use std::time::Instant;

pub const CHAINS: usize = 16;
pub const LANES: usize = 8;

#[inline(always)]
fn kernel(iters: usize, a: f64, b: f64) -> f64 {
    let mut acc = [[0.0f64; LANES]; CHAINS];
    for (c, row) in acc.iter_mut().enumerate() {
        for (l, v) in row.iter_mut().enumerate() {
            *v = (c * LANES + l) as f64 * 1e-3;
        }
    }
    for _ in 0..iters {
        for row in acc.iter_mut() {
            for v in row.iter_mut() {
                *v = v.mul_add(a, b);
            }
        }
    }
    acc.iter().flatten().sum()
}

/// The same with explicit 512-bit registers. The AVX-512 intrinsics are stable since Rust 1.89, so
/// this bench (only this file) needs Rust ≥ 1.89; the crates themselves keep the workspace's MSRV.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
#[allow(clippy::incompatible_msrv)]
fn kernel_avx512(iters: usize, a: f64, b: f64) -> f64 {
    use std::arch::x86_64::*;
    let va = _mm512_set1_pd(a);
    let vb = _mm512_set1_pd(b);
    let mut acc = [_mm512_setzero_pd(); CHAINS];
    for (c, v) in acc.iter_mut().enumerate() {
        *v = _mm512_set1_pd(c as f64 * 1e-3);
    }
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm512_fmadd_pd(*v, va, vb);
        }
    }
    let mut s = 0.0;
    for v in acc {
        s += _mm512_reduce_add_pd(v);
    }
    s
}

/// 256-bit registers, AVX2 + FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn kernel_avx2(iters: usize, a: f64, b: f64) -> f64 {
    use std::arch::x86_64::*;
    let va = _mm256_set1_pd(a);
    let vb = _mm256_set1_pd(b);
    let mut acc = [_mm256_setzero_pd(); CHAINS];
    for (c, v) in acc.iter_mut().enumerate() {
        *v = _mm256_set1_pd(c as f64 * 1e-3);
    }
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm256_fmadd_pd(*v, va, vb);
        }
    }
    let mut s = _mm256_setzero_pd();
    for v in acc {
        s = _mm256_add_pd(s, v);
    }
    let h = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd::<1>(s));
    _mm_cvtsd_f64(_mm_add_pd(h, _mm_unpackhi_pd(h, h)))
}

/// Flops per wall second and per CPU second of one thread over `iters` rounds, and which build ran.
pub fn run(iters: usize, wide: bool) -> (f64, f64, &'static str) {
    let (a, b) = (black_box(0.999_999), black_box(1e-9));
    let cpu = thread_cpu_seconds();
    let t = Instant::now();
    #[cfg(target_arch = "x86_64")]
    let (s, name, lanes) = if wide && std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the features were detected at run time.
        (unsafe { kernel_avx512(iters, a, b) }, "avx512", 8)
    } else if std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
    {
        // SAFETY: as above.
        (unsafe { kernel_avx2(iters, a, b) }, "avx2", 4)
    } else {
        (kernel(iters, a, b), "baseline", LANES)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let (s, name, lanes) = (kernel(iters, a, b), "baseline", LANES);
    black_box(s);
    let flops = 2.0 * (iters * CHAINS * lanes) as f64;
    let wall = t.elapsed().as_secs_f64();
    (flops / wall, flops / (thread_cpu_seconds() - cpu), name)
}
