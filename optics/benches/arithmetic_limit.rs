//! The table builder against the machine's arithmetic limit for the work it counts, both measured in
//! the same run, one after the other, several times (the goal: within 3× of the machine's arithmetic
//! limit for the (term × angle × radius) work the builder actually does).
//!
//! Each round: the FMA peak of one thread (`common/fma.rs`: 16 independent chains of 512-bit FMAs on
//! registers, flops per second, the best of three), then the glory slice (gamma r_eff = 10 µm, v_eff = 0.1, m =
//! 1.333, λ = 550 nm, P11 at 601 angles 150–180°, tolerance 1e-3) built on a one-thread pool, its CPU
//! time summed over the process's threads. The builder counts its (term × angle × radius) units
//! (`WavelengthResult::work`); each is 2 complex-by-real multiply-adds (S₊, S₋) = 4 real FMAs =
//! 8 flops. The limit is those flops at the peak just measured; the ratio is the build's CPU time
//! over it. The machine's speed jumps between two states here (about 1.5× apart, seconds to
//! minutes each: the other hardware thread of the core busy or not) and the two measurements meet
//! them at random, so the rounds alternate, each ratio is from a pair measured seconds apart, and
//! the last line also sets the fastest build against the highest peak.
//!
//! `GLORY_LIMIT_ROUNDS` (default 7) sets the rounds; `GLORY_LIMIT_WL=380,480,…` builds those
//! wavelengths of water at 20 °C instead of the one at 550 nm.
//!
//! Run: `cargo bench -p glory-optics --bench arithmetic_limit`

#[path = "common/cpu_time.rs"]
mod cpu_time;
#[path = "common/fma.rs"]
mod fma;
use cpu_time::process_cpu_seconds;
use glory_optics::distribution::Distribution;
use glory_optics::polydisperse::{INITIAL_PANEL_DX, IndexModel, TableRequest, build};
use num_complex::Complex64;

/// Flops per real FMA-counted unit: S₊ and S₋, each a complex-by-real multiply-add (2 FMAs).
const FLOPS_PER_UNIT: f64 = 8.0;

fn request() -> TableRequest {
    let (wavelengths_nm, index) = match std::env::var("GLORY_LIMIT_WL") {
        Ok(v) => (
            v.split(',')
                .map(|x| {
                    x.trim()
                        .parse()
                        .expect("GLORY_LIMIT_WL: nm, comma-separated")
                })
                .collect(),
            IndexModel::Water {
                temperature_c: 20.0,
            },
        ),
        Err(_) => (
            vec![550.0],
            IndexModel::Constant(Complex64::new(1.333, 0.0)),
        ),
    };
    TableRequest {
        distribution: Distribution::gamma_eff(10.0, 0.1)
            .unwrap()
            .truncate_default(1e-5)
            .unwrap(),
        wavelengths_nm,
        index,
        medium_index: 1.0,
        angles_deg: (0..601).map(|i| 150.0 + 0.05 * i as f64).collect(),
        tolerance: 1e-3,
        max_panels: 200_000,
        initial_panel_dx: INITIAL_PANEL_DX,
    }
}

/// The counted flops of the request's build (deterministic: the same every round).
fn table_flops(req: &TableRequest) -> f64 {
    let t = build(req, &|_| {}).unwrap();
    t.wavelengths.iter().map(|w| w.work).sum::<f64>() * FLOPS_PER_UNIT
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::var("GLORY_LIMIT_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    let req = request();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let iters = 40_000_000;
    fma::run(iters / 10, true); // warm up, let the clock settle
    // One build first, so that no round pays the process's first touch of its memory.
    pool.install(|| build(&req, &|_| {})).unwrap();
    let (mut peaks, mut cpus, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..rounds {
        // The peak from wall time, the best of three runs of ~0.1 s: the thread's CPU time here
        // comes in 10 ms ticks, too coarse for one run, and a register-only loop on an otherwise
        // idle core loses nothing to the wall clock.
        let (peak, name) = (0..3)
            .map(|_| {
                let (wall, _, name) = fma::run(iters, true);
                (wall, name)
            })
            .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a });
        let c0 = process_cpu_seconds();
        let table = pool.install(|| build(&req, &|_| {})).unwrap();
        let cpu = process_cpu_seconds() - c0;
        let work: f64 = table.wavelengths.iter().map(|w| w.work).sum();
        let limit = work * FLOPS_PER_UNIT / peak;
        let ratio = cpu / limit;
        println!(
            "arithmetic_limit round {round}: peak ({name}) {:.1} GFLOP/s; build \
             {cpu:.3} CPU-s for {work:.4e} units = {:.3e} flops, {limit:.3} s at the peak: {ratio:.2}×",
            peak * 1e-9,
            work * FLOPS_PER_UNIT,
        );
        peaks.push(peak);
        cpus.push(cpu);
        ratios.push(ratio);
    }
    let best_peak = peaks.iter().copied().fold(0.0, f64::max);
    let best_cpu = cpus.iter().copied().fold(f64::INFINITY, f64::min);
    let flops = table_flops(&req);
    println!(
        "arithmetic_limit median of {rounds}: peak {:.1} GFLOP/s, build {:.3} CPU-s, ratio {:.2}× \
         (range {:.2}–{:.2}×); best against best (the fastest build, the highest peak: the \
         machine at its quietest for each): {best_cpu:.3} CPU-s against {:.3} s, {:.2}×",
        median(&mut peaks) * 1e-9,
        median(&mut cpus),
        median(&mut ratios.clone()),
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max),
        flops / best_peak,
        best_cpu / (flops / best_peak),
    );
}
