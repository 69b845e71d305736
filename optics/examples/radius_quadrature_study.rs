//! Dump the glory slice's integrand on a fine uniform grid in size parameter, for studying radius
//! quadrature rules offline (BENCHMARKS.md §2.3).
//!
//! The slice: gamma r_eff = 10 µm, v_eff = 0.1 (tails cut at 1e-5), m = 1.333, λ = 550 nm, 601
//! angles 150–180°. For x on a uniform grid of spacing h over [k·r_min, k·r_max] it writes, per x,
//! f(θ) = (|S1|² + |S2|²)/k² · n(r) · dr/dx at the 601 angles, then Q_sca πr² n dr/dx, as f32
//! little-endian rows of 602 values, to the file given (default /tmp/glory-integrand.f32), and
//! prints the grid.
//!
//! Run: `cargo run --release -p glory-optics --example radius_quadrature_study -- [FILE] [LOG2_INV_H]`

use glory_optics::distribution::Distribution;
use glory_optics::mie::{AngleSet, BatchEvaluator, BatchTable, max_terms};
use num_complex::Complex64;
use rayon::prelude::*;
use std::io::Write;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "/tmp/glory-integrand.f32".into());
    let second = args.next();
    if let Some(tol) = second.as_deref().and_then(|s| s.strip_prefix("build=")) {
        return build(&path, tol.parse().expect("build=TOL"));
    }
    let log2_inv_h: i32 = second.map_or(10, |s| s.parse().expect("LOG2_INV_H"));
    let h = 2f64.powi(-log2_inv_h);
    let dist = Distribution::gamma_eff(10.0, 0.1)
        .unwrap()
        .truncate_default(1e-5)
        .unwrap();
    let (r_min, r_max) = dist.range();
    let k = 2.0 * std::f64::consts::PI / 0.55;
    let (x0, x1) = (k * r_min, k * r_max);
    let n = ((x1 - x0) / h).floor() as usize + 1;
    let deg: Vec<f64> = (0..601).map(|i| 150.0 + 0.05 * i as f64).collect();
    let angles = AngleSet::from_degrees(&deg).unwrap();
    let table = BatchTable::new(&angles, max_terms(x1), 1 << 30).unwrap();
    let m = Complex64::new(1.333, 0.0);
    let a = angles.len();
    let t = std::time::Instant::now();
    let rows: Vec<Vec<f32>> = (0..n)
        .collect::<Vec<_>>()
        .par_chunks(15)
        .map_init(BatchEvaluator::new, |ev, idx| {
            let xs: Vec<f64> = idx.iter().map(|&i| x0 + h * i as f64).collect();
            let mut s1 = vec![Complex64::default(); xs.len() * a];
            let mut s2 = s1.clone();
            let cs = ev.evaluate(&xs, m, &table, &mut s1, &mut s2).unwrap();
            let mut out = Vec::with_capacity(xs.len());
            for (i, (&x, c)) in xs.iter().zip(cs).enumerate() {
                let r = x / k;
                let w = dist.pdf(r).unwrap() / k;
                let mut row: Vec<f32> = (0..a)
                    .map(|j| {
                        ((s1[i * a + j].norm_sqr() + s2[i * a + j].norm_sqr()) / (k * k) * w) as f32
                    })
                    .collect();
                row.push((c.efficiencies().qsca * std::f64::consts::PI * r * r * w) as f32);
                out.push(row);
            }
            out
        })
        .flatten()
        .collect();
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    for row in &rows {
        for v in row {
            f.write_all(&v.to_le_bytes()).unwrap();
        }
    }
    println!(
        "x0 {x0} x1 {x1} h {h} n {n} cols {} secs {:.1} file {path}",
        a + 1,
        t.elapsed().as_secs_f64()
    );
}

/// The builder's table for the slice at `tol`: P11 at the 601 angles, then C_sca, as f64 rows.
fn build(path: &str, tol: f64) {
    use glory_optics::polydisperse::{INITIAL_PANEL_DX, IndexModel, TableRequest};
    let req = TableRequest {
        distribution: Distribution::gamma_eff(10.0, 0.1)
            .unwrap()
            .truncate_default(1e-5)
            .unwrap(),
        // GLORY_WL=380,480,… : those wavelengths with water at 20 °C instead of the slice's 550 nm.
        wavelengths_nm: std::env::var("GLORY_WL").map_or(vec![550.0], |v| {
            v.split(',').map(|x| x.parse().expect("GLORY_WL")).collect()
        }),
        index: if std::env::var("GLORY_WL").is_ok() {
            IndexModel::Water {
                temperature_c: 20.0,
            }
        } else {
            IndexModel::Constant(Complex64::new(1.333, 0.0))
        },
        medium_index: 1.0,
        angles_deg: (0..601).map(|i| 150.0 + 0.05 * i as f64).collect(),
        tolerance: tol,
        max_panels: 400_000,
        initial_panel_dx: std::env::var("GLORY_DX0")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(INITIAL_PANEL_DX),
    };
    let t = std::time::Instant::now();
    let proxy: usize = std::env::var("GLORY_PROXY")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(glory_optics::polydisperse::PROXY_ANGLES);
    let options = glory_optics::polydisperse::BuildOptions {
        proxy_angles: proxy,
        angle_nodes: std::env::var("GLORY_NODES").as_deref() != Ok("0"),
        speculate: std::env::var("GLORY_SPECULATE").as_deref() != Ok("0"),
        ..Default::default()
    };
    let out = glory_optics::polydisperse::build_with_options(&req, &options, &|_| {}).unwrap();
    let w = &out.wavelengths[0];
    let total_work: f64 = out.wavelengths.iter().map(|w| w.work).sum();
    let total_radii: usize = out.wavelengths.iter().map(|w| w.radii).sum();
    eprintln!("all wavelengths: {total_radii} radii, work {total_work:.3e}");
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for v in w.p11.iter().chain([&w.csca_um2]) {
        f.write_all(&v.to_le_bytes()).unwrap();
    }
    println!(
        "tol {tol} radii {} work {:.3e} estimate {:.3e} secs {:.2} cpu {:.2}",
        w.radii,
        w.work,
        w.error_estimate,
        t.elapsed().as_secs_f64(),
        cpu_seconds()
    );
}

/// CPU seconds of this process (user + system), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}
