//! How the table builder's cost grows with droplet size: one build per (r_eff, v_eff, angle set,
//! tolerance), gamma droplets of m = 1.333 at 550 nm (tails cut where they carry < 1e-5), with CPU
//! seconds (user + system of every thread, getrusage), radii, terms and the (term × angle × radius)
//! work, one CSV row per build on stdout.
//!
//! `cargo run --release -p glory-optics --example builder_growth -- CODE R_EFF V_EFF slice|sphere
//! TOL ...` (groups of five); `slice` is 601 angles 150–180°, `sphere` 1801 angles 0–180°. CODE is
//! `glory` (the default builder), `glory-1band` (without the size bands: every final radius at the
//! nodes of the largest droplet, as before them), `glory-k7`, `glory-k15`, `glory-k21` (the default
//! builder with the 3/7, 7/15 or 10/21 Gauss–Kronrod pair, `BuildOptions::rule`; `GLORY_DX0` sets
//! the initial panel width), `glory-nodesN` (the full stage at N Chebyshev nodes in one band,
//! `BuildOptions::sum_nodes`, for measurements), `scatrs` (TOL is its rtol; one thread) or
//! `estimate` (`TableRequest::estimate` of the request, no build: core-seconds, radii and units in
//! the CPU, radii and work columns). With `GLORY_GROWTH_REF=TOL` each glory row also gives P11's
//! largest relative error against a glory build at that tolerance (`true_error`).

use glory_optics::distribution::Distribution;
use glory_optics::polydisperse::{
    BuildOptions, INITIAL_PANEL_DX, IndexModel, PanelRule, TableRequest, build, build_with_options,
};
use num_complex::Complex64;

/// User + system CPU seconds of this process (every thread), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn angles(set: &str) -> Vec<f64> {
    match set {
        "slice" => (0..601).map(|i| 150.0 + 0.05 * i as f64).collect(),
        "sphere" => (0..1801).map(|i| 0.1 * i as f64).collect(),
        _ => panic!("angle set: slice or sphere"),
    }
}

fn request(r_eff: f64, v_eff: f64, set: &str, tol: f64) -> TableRequest {
    TableRequest {
        distribution: Distribution::gamma_eff(r_eff, v_eff)
            .unwrap()
            .truncate_default(1e-5)
            .unwrap(),
        wavelengths_nm: vec![550.0],
        index: IndexModel::Constant(Complex64::new(1.333, 0.0)),
        medium_index: 1.0,
        angles_deg: angles(set),
        tolerance: tol,
        max_panels: 1_000_000,
        initial_panel_dx: INITIAL_PANEL_DX,
    }
}

fn worst(p: &[f64], r: &[f64]) -> f64 {
    p.iter()
        .zip(r)
        .map(|(a, b)| (a - b).abs() / b)
        .fold(0.0, f64::max)
}

fn scatrs_p11(r_eff: f64, v_eff: f64, set: &str, rtol: f64) -> Vec<f64> {
    use scatrs::ensemble::{EnsembleOptions, SizeDistribution, compute};
    let mu: Vec<f64> = angles(set).iter().map(|d| d.to_radians().cos()).collect();
    let dist = SizeDistribution::Gamma {
        effective_radius: r_eff,
        effective_variance: v_eff,
    };
    let opts = EnsembleOptions::new().with_rtol(rtol).with_mu(mu);
    let r = compute(&dist, &[0.55], &[Complex64::new(1.333, 0.0)], &opts).unwrap();
    r[0].values.phase.as_ref().unwrap().f11.clone()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let reference: Option<f64> = std::env::var("GLORY_GROWTH_REF")
        .ok()
        .map(|v| v.parse().expect("GLORY_GROWTH_REF: a tolerance"));
    println!(
        "code,r_eff_um,v_eff,angles,tolerance,cpu_s,wall_s,radii,terms,work,error_estimate,true_error"
    );
    for g in args.chunks(5) {
        let [code, r, v, set, tol] = g else {
            panic!("groups of five: code r_eff v_eff slice|sphere tol")
        };
        let (r, v, tol): (f64, f64, f64) =
            (r.parse().unwrap(), v.parse().unwrap(), tol.parse().unwrap());
        let n_angles = angles(set).len();
        let (c0, t0) = (cpu_seconds(), std::time::Instant::now());
        match code.as_str() {
            c if c.starts_with("glory") => {
                let mut req = request(r, v, set, tol);
                if let Some(dx0) = std::env::var("GLORY_DX0").ok().and_then(|v| v.parse().ok()) {
                    req.initial_panel_dx = dx0;
                }
                let mut options = BuildOptions {
                    size_bands: code != "glory-1band",
                    ..BuildOptions::default()
                };
                match code.as_str() {
                    "glory-k7" => options.rule = PanelRule::K7,
                    "glory-k15" => options.rule = PanelRule::K15,
                    "glory-k21" => options.rule = PanelRule::K21,
                    "glory" | "glory-1band" => {}
                    c => {
                        let n = c.strip_prefix("glory-nodes").and_then(|n| n.parse().ok());
                        options.sum_nodes = Some(n.expect("code: glory-nodesN"));
                    }
                }
                let t = build_with_options(&req, &options, &|_| {}).unwrap();
                let (cpu, wall) = (cpu_seconds() - c0, t0.elapsed().as_secs_f64());
                let w = &t.wavelengths[0];
                let truth = reference.map_or(f64::NAN, |rt| {
                    let rq = request(r, v, set, rt);
                    worst(&w.p11, &build(&rq, &|_| {}).unwrap().wavelengths[0].p11)
                });
                println!(
                    "{code},{r},{v},{n_angles},{tol:e},{cpu:.2},{wall:.2},{},{},{:.4e},{:.3e},{truth:.3e}",
                    w.radii, w.terms, w.work, w.error_estimate
                );
            }
            "estimate" => {
                // The service's cost estimate for the same request, in the build's columns:
                // core-seconds for CPU, estimated radii and (term × angle × radius) units.
                let e = request(r, v, set, tol).estimate().unwrap();
                println!(
                    "estimate,{r},{v},{n_angles},{tol:e},{:.3},,{:.0},,{:.4e},,",
                    e.core_seconds, e.radii, e.term_angle_products
                );
            }
            "scatrs" => {
                let _ = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap()
                    .install(|| scatrs_p11(r, v, set, tol));
                let (cpu, wall) = (cpu_seconds() - c0, t0.elapsed().as_secs_f64());
                println!("scatrs,{r},{v},{n_angles},{tol:e},{cpu:.2},{wall:.2},,,,,");
            }
            _ => panic!("code: glory or scatrs"),
        }
    }
}
