//! The glory slice — gamma r_eff = 10 µm, v_eff = 0.1, m = 1.333, λ = 550 nm, P11 at 601 angles
//! 150–180° — built by glory's table builder and by scatrs' adaptive ensemble, side by side; and the
//! same at 41 wavelengths 380–780 nm with the index of water (20 °C).
//!
//! Before the criterion timings it prints, for each method and setting, the time of one build, the
//! radii and (term × angle × radius) work, and its P11 error against a reference (glory at tolerance
//! 1e-5): max over the 601 angles and at 180°. glory runs with its default options, and without the
//! proxy stage and the Chebyshev angle nodes ("one stage", every radius at every angle), and that
//! with the per-radius recurrence instead of the batched sums. Both use the gamma's own tails (glory: cut where they
//! carry < 1e-5; scatrs: its automatic range). `GLORY_BENCH_SLOW=1` adds scatrs at rtol 1e-4 and
//! 1e-5 (about a minute each, one thread); `GLORY_BENCH_41=1` adds the 41-wavelength slice (glory
//! at 1e-3, scatrs at rtol 1e-3 and, with `GLORY_BENCH_SLOW=1` too, at rtol 1e-5 on 2 of the 41
//! wavelengths), with errors at 380 and 780 nm; `GLORY_BENCH_41=only` runs that part alone, and
//! `GLORY_BENCH_41=scatrs-1e-5` scatrs at rtol 1e-5 on all 41 (about 25 minutes), and
//! `GLORY_BENCH_41=full` the 41-wavelength part with scatrs at rtol 1e-5 on all 41 and (with
//! `GLORY_PYTHON`) miepython's 2000-radius average at each, glory again at the end (about 30 minutes).
//!
//! With `GLORY_PYTHON` (a Python with miepython and numpy) it adds miepython's uniform average over
//! 2000 radii (and 40 000 with `GLORY_BENCH_SLOW=1`), `benches/miepython_uniform.py`.
//!
//! `GLORY_BENCH_TOLS=1e-3` (a comma-separated list) picks glory's tolerances (default 1e-2,3e-3,1e-3).
//! Each row gives wall and CPU seconds (all threads): on a machine shared with other builds, the CPU
//! time is the steadier number.
//!
//! Run: `cargo bench -p glory-optics --bench builder`

use criterion::{Criterion, criterion_group, criterion_main};
use glory_optics::distribution::Distribution;
use glory_optics::polydisperse::{
    AngularKernel, BuildOptions, INITIAL_PANEL_DX, IndexModel, SizeAveragedTable, TableRequest,
    build_with_kernel, build_with_options,
};
use num_complex::Complex64;
use std::time::Instant;

fn angles() -> Vec<f64> {
    (0..601).map(|i| 150.0 + 0.05 * i as f64).collect()
}

fn wavelengths_41() -> Vec<f64> {
    (0..41).map(|i| 380.0 + 10.0 * i as f64).collect()
}

fn request(tol: f64, wavelengths: Vec<f64>, index: IndexModel) -> TableRequest {
    TableRequest {
        distribution: Distribution::gamma_eff(10.0, 0.1)
            .unwrap()
            .truncate_default(1e-5)
            .unwrap(),
        wavelengths_nm: wavelengths,
        index,
        medium_index: 1.0,
        angles_deg: angles(),
        tolerance: tol,
        max_panels: 200_000,
        initial_panel_dx: INITIAL_PANEL_DX,
    }
}

const M: IndexModel = IndexModel::Constant(Complex64::new(1.333, 0.0));
const WATER: IndexModel = IndexModel::Water {
    temperature_c: 20.0,
};

fn glory(tol: f64, kernel: AngularKernel) -> SizeAveragedTable {
    build_with_kernel(&request(tol, vec![550.0], M), kernel, &|_| {}).unwrap()
}

fn glory_p11(tol: f64) -> Vec<f64> {
    glory(tol, AngularKernel::Batched).wavelengths[0]
        .p11
        .clone()
}

fn scatrs_p11(rtol: f64, wavelengths_nm: &[f64], index: IndexModel) -> Vec<Vec<f64>> {
    use scatrs::ensemble::{EnsembleOptions, SizeDistribution, compute};
    let mu: Vec<f64> = angles().iter().map(|d| d.to_radians().cos()).collect();
    let dist = SizeDistribution::Gamma {
        effective_radius: 10.0,
        effective_variance: 0.1,
    };
    let opts = EnsembleOptions::new().with_rtol(rtol).with_mu(mu);
    let wl_um: Vec<f64> = wavelengths_nm.iter().map(|l| l / 1000.0).collect();
    let m: Vec<Complex64> = wavelengths_nm
        .iter()
        .map(|&l| index.at(l).unwrap())
        .collect();
    let r = compute(&dist, &wl_um, &m, &opts).unwrap();
    r.iter()
        .map(|w| w.values.phase.as_ref().unwrap().f11.clone())
        .collect()
}

/// P11 of the slice from `benches/miepython_uniform.py` with `count` uniform radii over glory's
/// range, and the seconds it reports.
fn miepython_uniform(python: &str, count: usize) -> (Vec<f64>, String) {
    let (p11, secs) = miepython_uniform_at(python, count, 550.0, 1.333);
    (p11, format!("miepython (numba) own timer {secs:.2} s"))
}

/// P11 from `benches/miepython_uniform.py` at one wavelength (nm) and real index, and its own time.
fn miepython_uniform_at(python: &str, count: usize, wavelength_nm: f64, m: f64) -> (Vec<f64>, f64) {
    let dist = request(1e-3, vec![550.0], M).distribution;
    let (r0, r1) = dist.range();
    let dir = std::env::temp_dir().join(format!("glory-miepython-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (req, out) = (dir.join("req.json"), dir.join("out.json"));
    let body = serde_json::json!({
        "wavelength_nm": wavelength_nm, "m": m, "r_eff_um": 10.0, "v_eff": 0.1,
        "r_min_um": r0, "r_max_um": r1, "angles_deg": angles(), "radii": count,
    });
    std::fs::write(&req, body.to_string()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/miepython_uniform.py");
    let status = std::process::Command::new(python)
        .args([script.as_ref(), req.as_os_str(), out.as_os_str()])
        .status()
        .unwrap();
    assert!(status.success(), "{script} failed");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let p11 = v["p11"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(v["jit"], true, "miepython ran without numba");
    (p11, v["seconds"].as_f64().unwrap())
}

/// CPU seconds (user + system, all threads) of this process so far, from /proc/self/stat (Linux;
/// 0 elsewhere). On a machine shared with other builds the wall time of a 2-thread run suffers more
/// than that of a 1-thread one, so the report gives both.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // Linux reports in USER_HZ, 100 per second on every mainstream configuration.
    (ticks(11) + ticks(12)) / 100.0
}

fn errors(p: &[f64], reference: &[f64]) -> (f64, f64) {
    let worst = p
        .iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs() / b)
        .fold(0.0, f64::max);
    let back = (p[600] - reference[600]).abs() / reference[600];
    (worst, back)
}

fn one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(f)
}

/// (term × angle × radius) work of a build, as the builder counts it (each stage's radii times the
/// angles that stage evaluates).
fn work(t: &SizeAveragedTable) -> (usize, f64) {
    let radii = t.wavelengths.iter().map(|w| w.radii).sum();
    (radii, t.wavelengths.iter().map(|w| w.work).sum())
}

fn report() {
    let reference = glory_p11(1e-5);
    println!("glory slice, error against glory at tolerance 1e-5 (max over angles / at 180°):");
    let timed = |name: &str, f: &dyn Fn() -> (Vec<f64>, String)| {
        let (t, c) = (Instant::now(), cpu_seconds());
        let (p, extra) = f();
        let (s, c) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let (w, b) = errors(&p, &reference);
        println!(
            "  {name:<40} {s:>7.2} s wall {c:>7.2} s CPU   max {w:.2e}   180° {b:.2e}   {extra}"
        );
    };
    let glory_row = |tol: f64, options: BuildOptions| {
        let t = build_with_options(&request(tol, vec![550.0], M), &options, &|_| {}).unwrap();
        let (radii, w) = work(&t);
        let extra = format!(
            "{radii} radii, {w:.3e} term×angle×radius, estimate {:.2e}",
            t.error_estimate
        );
        (t.wavelengths[0].p11.clone(), extra)
    };
    let tols: Vec<f64> = std::env::var("GLORY_BENCH_TOLS")
        .ok()
        .map(|v| {
            v.split(',')
                .map(|t| t.parse().expect("GLORY_BENCH_TOLS: numbers"))
                .collect()
        })
        .unwrap_or_else(|| vec![1e-2, 3e-3, 1e-3]);
    // The default; then without the proxy stage and the Chebyshev nodes (one stage, every angle,
    // as before them); then also with the per-radius recurrence instead of the batched sums.
    let one_stage = BuildOptions {
        proxy_angles: 0,
        angle_nodes: false,
        ..BuildOptions::default()
    };
    let recurrence = BuildOptions {
        kernel: AngularKernel::Recurrence,
        ..one_stage
    };
    for tol in tols {
        timed(&format!("glory tol {tol:e} (2 threads)"), &|| {
            glory_row(tol, BuildOptions::default())
        });
        timed(&format!("glory tol {tol:e} (1 thread)"), &|| {
            one_thread(|| glory_row(tol, BuildOptions::default()))
        });
        timed(&format!("glory tol {tol:e} one stage (2 threads)"), &|| {
            glory_row(tol, one_stage)
        });
        timed(
            &format!("glory tol {tol:e} one stage, recurrence (2 thr)"),
            &|| glory_row(tol, recurrence),
        );
    }
    let slow = std::env::var("GLORY_BENCH_SLOW").is_ok();
    let mut rtols = vec![1e-3];
    if slow {
        rtols.extend([1e-4, 1e-5]);
    }
    for rtol in rtols {
        timed(&format!("scatrs rtol {rtol:e} (1 thread)"), &|| {
            let p = one_thread(|| scatrs_p11(rtol, &[550.0], M));
            (p[0].clone(), String::new())
        });
    }
    // miepython's uniform average (GLORY_PYTHON with miepython; its own timer, which leaves out
    // numba's compilation; the row's wall and CPU columns include Python's start).
    if let Ok(python) = std::env::var("GLORY_PYTHON") {
        let mut counts = vec![2000];
        if slow {
            counts.push(40_000);
        }
        for n in counts {
            timed(&format!("miepython uniform {n} radii (1 thread)"), &|| {
                miepython_uniform(&python, n)
            });
        }
    }
    if std::env::var("GLORY_BENCH_41").is_ok() {
        report_41(slow, false);
    }
}

/// Only the 41-wavelength slice (`GLORY_BENCH_41=only`).
fn report_41_only() -> bool {
    matches!(
        std::env::var("GLORY_BENCH_41").as_deref(),
        Ok("only" | "full")
    )
}

/// The 41-wavelength slice: water at 20 °C, 380–780 nm. Errors are checked at 380 and 780 nm against
/// glory at tolerance 1e-4 there (a 41-wavelength reference would take longer than everything else
/// together); scatrs at rtol 1e-5 runs at those two only.
fn report_41(slow: bool, full: bool) {
    println!("glory slice at 41 wavelengths 380–780 nm (water, 20 °C):");
    let wl = wavelengths_41();
    let check = [0usize, 40];
    let sub: Vec<f64> = check.iter().map(|&i| wl[i]).collect();
    let reference = build_with_kernel(
        &request(1e-4, sub.clone(), WATER),
        AngularKernel::Batched,
        &|_| {},
    )
    .unwrap();
    // Worst error over the checked wavelengths; `p[k]` is wavelength `check[k]`.
    let worst = |p: &[&Vec<f64>]| {
        p.iter()
            .zip(&reference.wavelengths)
            .map(|(p, r)| errors(p, &r.p11).0)
            .fold(0.0, f64::max)
    };
    let glory_41 = || {
        let (t, c) = (Instant::now(), cpu_seconds());
        let table = build_with_kernel(
            &request(1e-3, wl.clone(), WATER),
            AngularKernel::Batched,
            &|_| {},
        )
        .unwrap();
        let (s, c) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let p: Vec<&Vec<f64>> = check.iter().map(|&i| &table.wavelengths[i].p11).collect();
        let (radii, w) = work(&table);
        println!(
            "  glory tol 1e-3, 41 wavelengths (2 threads)      {s:>8.2} s wall {c:>8.2} s CPU   max {:.2e}   {radii} radii, {w:.3e} term×angle×radius, estimate {:.2e}",
            worst(&p),
            table.error_estimate
        );
    };
    glory_41();
    // scatrs at all 41 wavelengths, one thread, timed and checked at 380 and 780 nm.
    let scatrs_41 = |rtol: f64| {
        let (t, c) = (Instant::now(), cpu_seconds());
        let all = one_thread(|| scatrs_p11(rtol, &wl, WATER));
        let (s, c) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let p: Vec<&Vec<f64>> = check.iter().map(|&i| &all[i]).collect();
        println!(
            "  scatrs rtol {rtol:.0e}, 41 wavelengths (1 thread)     {s:>8.2} s wall {c:>8.2} s CPU   max {:.2e}",
            worst(&p)
        );
    };
    scatrs_41(1e-3);
    if full {
        // Everything at all 41 wavelengths, glory again at the end to bracket the machine's speed.
        scatrs_41(1e-5);
        if let Ok(python) = std::env::var("GLORY_PYTHON") {
            let (t, mut own) = (Instant::now(), 0.0);
            let mut p = Vec::new();
            for &l in &wl {
                let m = WATER.at(l).unwrap().re;
                let (v, secs) = miepython_uniform_at(&python, 2000, l, m);
                own += secs;
                p.push(v);
            }
            let s = t.elapsed().as_secs_f64();
            let q: Vec<&Vec<f64>> = check.iter().map(|&i| &p[i]).collect();
            println!(
                "  miepython uniform 2000 radii, 41 wavelengths    {s:>8.2} s wall {own:>8.2} s own timer   max {:.2e}",
                worst(&q)
            );
        }
        glory_41();
    } else if slow {
        // rtol 1e-5 at all 41 would take ~20 min: the checked wavelengths only.
        let (t, c) = (Instant::now(), cpu_seconds());
        let five = one_thread(|| scatrs_p11(1e-5, &sub, WATER));
        let (s, c) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let p: Vec<&Vec<f64>> = five.iter().collect();
        println!(
            "  scatrs rtol 1e-5, 380 and 780 nm (1 thread)     {s:>8.2} s wall {c:>8.2} s CPU   max {:.2e}",
            worst(&p)
        );
    }
}

/// scatrs at rtol 1e-5 at all 41 wavelengths alone (about 25 minutes of one core), its errors at
/// 380 and 780 nm against glory at tolerance 1e-4 there: `GLORY_BENCH_41=scatrs-1e-5`.
fn report_41_scatrs_1e5() {
    let wl = wavelengths_41();
    let sub = vec![wl[0], wl[40]];
    let reference =
        build_with_kernel(&request(1e-4, sub, WATER), AngularKernel::Batched, &|_| {}).unwrap();
    let (t, c) = (Instant::now(), cpu_seconds());
    let all = one_thread(|| scatrs_p11(1e-5, &wl, WATER));
    let (s, c) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
    let worst = [0usize, 40]
        .iter()
        .zip(&reference.wavelengths)
        .map(|(&i, r)| errors(&all[i], &r.p11).0)
        .fold(0.0, f64::max);
    println!(
        "  scatrs rtol 1e-5, 41 wavelengths (1 thread)     {s:>8.2} s wall {c:>8.2} s CPU   max {worst:.2e} (380, 780 nm)"
    );
}

fn bench(c: &mut Criterion) {
    if std::env::var("GLORY_BENCH_41").as_deref() == Ok("scatrs-1e-5") {
        report_41_scatrs_1e5();
        return;
    }
    if report_41_only() {
        report_41(
            std::env::var("GLORY_BENCH_SLOW").is_ok(),
            std::env::var("GLORY_BENCH_41").as_deref() == Ok("full"),
        );
        return;
    }
    report();
    let mut g = c.benchmark_group("glory_slice");
    g.sample_size(10);
    g.bench_function("glory_tol1e-3", |b| b.iter(|| glory_p11(1e-3)));
    g.bench_function("glory_tol1e-3_recurrence", |b| {
        b.iter(|| glory(1e-3, AngularKernel::Recurrence))
    });
    g.bench_function("glory_tol1e-2", |b| b.iter(|| glory_p11(1e-2)));
    g.bench_function("scatrs_rtol1e-3_1thread", |b| {
        b.iter(|| one_thread(|| scatrs_p11(1e-3, &[550.0], M)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
