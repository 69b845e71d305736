//! `glory chart`: what each way of computing a table costs and how wrong it is, measured and drawn.
//!
//! * [`speed_accuracy`]: the `fog` preset's scene ([`glory_render::picture::plan`]); its table built by every
//!   [`PhaseMethod`] and setting, each timed (wall-clock seconds on this machine), its phase function
//!   compared with an exact, finely sampled reference over 170–180° ([`p11_error`]: relative L2 over
//!   those angles and every common wavelength), its picture rendered with the reference's exposure
//!   and compared pixel by pixel: inside the rings ([`glory_render::compare::glory_delta_e`]:
//!   CIEDE2000 of the unclipped linear colours within the fifth ring, `delta_e2000_rings_p95` and
//!   `delta_e2000_rings_max`, the measure that is plotted and that sizes tables) and over the whole
//!   picture ([`delta_e`]: of the displayed, clipped colours, `delta_e2000` the mean over pixels,
//!   `delta_e2000_p95` the 95th percentile; most pixels are plain fog, so it rates even a picture
//!   without a glory well). The
//!   scene-sized table ([`glory_render::picture::scene_sized`]) is one more row. Seconds against error,
//!   log–log, with the Pareto front (no other row is both faster and more accurate) drawn.
//! * [`stability`]: single spheres over a grid of (x, Re m, Im m), each method's P11 over 170–180°
//!   against the exact engine's: the error, and whether it is within [`MAP_TOLERANCE`], above it,
//!   refused (outside the method's declared domain) or broken (a non-finite value, an error).
//!
//! Both write the PNG (plotters, bitmap backend) and a CSV beside it (same name, `.csv`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use glory_optics::approx::{self, ApproxError, Fallback, PhaseMethod};
use glory_optics::colour;
use num_complex::Complex64;
use plotters::prelude::*;

use glory_render::picture::{self, PictureSpec};
use glory_render::{self as render, Droplets, Image, scene::Exposure};
use glory_request::{StrOr, TableSpec};

/// Wavelengths of `--quick`, nm.
pub const QUICK_WAVELENGTHS: &str = "450,550,650";

/// Error of a single sphere's P11 (relative L2 over 170–180°) that the stability map calls "ok".
pub const MAP_TOLERANCE: f64 = 0.3;

/// One row of `speed-accuracy.csv`: one table built.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedRow {
    pub method: String,
    pub setting: String,
    /// Wall-clock seconds to build the table.
    pub seconds: f64,
    /// Relative L2 error of P11 over 170–180° against the reference.
    pub p11_error: f64,
    /// Mean CIEDE2000 over pixels against the reference picture.
    pub delta_e2000: f64,
    /// 95th percentile of CIEDE2000 over pixels.
    pub delta_e2000_p95: f64,
    /// 95th percentile of CIEDE2000 inside the rings, before clipping.
    pub rings_p95: f64,
    /// Largest CIEDE2000 inside the rings, before clipping.
    pub rings_max: f64,
    /// Number of angles × wavelengths the table holds.
    pub table_values: usize,
    /// The method that produced the numbers (differs from `method` after a fallback).
    pub used: String,
}

/// One row of `stability.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityRow {
    pub method: String,
    pub x: f64,
    pub m_re: f64,
    pub m_im: f64,
    /// Relative L2 error over 170–180°; `None` when refused or broken.
    pub error: Option<f64>,
    /// `ok`, `above-tolerance`, `refused`, `nan`, `error`.
    pub status: &'static str,
}

/// The CSV beside a PNG: same stem, `.csv`.
pub fn csv_path(png: &Path) -> PathBuf {
    png.with_extension("csv")
}

/// Relative L2 error of `test`'s P11 against `reference`'s over θ in [170°, 180°], over every
/// wavelength both hold; `test` is interpolated linearly in θ onto the reference's angles.
pub fn p11_error(test: &glory_format::Table, reference: &glory_format::Table) -> f64 {
    let (ra, ta) = (&reference.angles_deg, &test.angles_deg);
    let (nr, nt) = (ra.len(), ta.len());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (ir, l) in reference.wavelengths_nm.iter().enumerate() {
        let Some(it) = test
            .wavelengths_nm
            .iter()
            .position(|v| (v - l).abs() < 1e-9)
        else {
            continue;
        };
        let trow = &test.p11[it * nt..(it + 1) * nt];
        let rrow = &reference.p11[ir * nr..(ir + 1) * nr];
        for (k, &t) in ra.iter().enumerate() {
            if t >= 170.0 {
                a.push(approx::interp(ta, trow, t));
                b.push(rrow[k]);
            }
        }
    }
    approx::relative_l2(&a, &b)
}

/// CIEDE2000 between two pictures of the same size, pixel by pixel, of the displayed colours (linear
/// sRGB clipped to [0, 1], to XYZ and L*a*b* with the D65 white): (mean, 95th percentile).
pub fn delta_e(a: &Image, b: &Image) -> Result<(f64, f64), String> {
    if a.width != b.width || a.height != b.height {
        return Err("pictures of different sizes".into());
    }
    let white = colour::d65_white();
    let lab = |p: [f32; 3]| -> Result<colour::Lab, String> {
        let c = |v: f32| (v as f64).clamp(0.0, 1.0);
        let xyz = colour::linear_srgb_to_xyz(colour::Rgb {
            r: c(p[0]),
            g: c(p[1]),
            b: c(p[2]),
        })
        .map_err(|e| e.to_string())?;
        colour::xyz_to_lab(xyz, white).map_err(|e| e.to_string())
    };
    let mut d = Vec::with_capacity(a.pixels.len());
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        d.push(colour::delta_e_2000(lab(*p)?, lab(*q)?).map_err(|e| e.to_string())?);
    }
    if d.is_empty() {
        return Ok((0.0, 0.0));
    }
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let k = ((0.95 * (d.len() - 1) as f64).round() as usize).min(d.len() - 1);
    let (_, p95, _) = d.select_nth_unstable_by(k, |x, y| x.total_cmp(y));
    Ok((mean, *p95))
}

/// The methods and settings of the speed–accuracy chart (each builds the scene's full table);
/// `quick`: one of each kind.
pub fn speed_methods(quick: bool) -> Vec<PhaseMethod> {
    if quick {
        return vec![
            PhaseMethod::Exact,
            PhaseMethod::ExactTolerance(1e-1),
            PhaseMethod::ExactWavelengths(2),
            PhaseMethod::ExactF32,
            PhaseMethod::VanDeHulst { panel_dx: 0.5 },
            PhaseMethod::HenyeyGreenstein { panel_dx: 1.0 },
            PhaseMethod::JendersieDEon,
        ];
    }
    vec![
        PhaseMethod::Exact,
        PhaseMethod::ExactTolerance(3e-2),
        PhaseMethod::ExactTolerance(1e-1),
        PhaseMethod::ExactWavelengths(21),
        PhaseMethod::ExactWavelengths(11),
        PhaseMethod::ExactWavelengths(6),
        PhaseMethod::ExactF32,
        PhaseMethod::VanDeHulst { panel_dx: 1.0 },
        PhaseMethod::VanDeHulst { panel_dx: 0.5 },
        PhaseMethod::HenyeyGreenstein { panel_dx: 1.0 },
        PhaseMethod::JendersieDEon,
    ]
}

fn table_spec(angles: Vec<f64>, wavelengths: Vec<f64>, tolerance: f64, d: &str) -> TableSpec {
    TableSpec {
        distribution: StrOr::Str(d.into()),
        wavelengths_nm: StrOr::Value(wavelengths),
        angles_deg: StrOr::Value(angles),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(tolerance),
        precision: None,
    }
}

/// Build `spec`'s table by `method`; returns it with the seconds it took and the method used.
fn timed_build(
    spec: &TableSpec,
    method: PhaseMethod,
) -> Result<(glory_format::Table, f64, PhaseMethod), String> {
    let p = glory_request::prepare(spec).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let t = approx::build(method, &p.request, Fallback::Exact, &|_| {})
        .map_err(|e: ApproxError| e.to_string())?;
    let secs = t0.elapsed().as_secs_f64();
    Ok((glory_request::to_format(&p, &t.table), secs, t.method))
}

fn render_fixed(
    scene: &render::Scene,
    table: &glory_format::Table,
    exposure: Option<f64>,
) -> Result<Image, String> {
    let mut s = scene.clone();
    if let Some(k) = exposure {
        s.exposure = Exposure::Fixed(k);
    }
    let d = Droplets::from_table(table).map_err(|e| e.0)?;
    render::render(&s, &d, &|_| {}).map_err(|e| e.0)
}

/// Run the speed–accuracy measurement and write `out_png` and its CSV. `log` gets one line per row.
pub fn speed_accuracy(
    out_png: &Path,
    quick: bool,
    log: &dyn Fn(&str),
) -> Result<Vec<SpeedRow>, String> {
    check_writable(out_png)?;
    // The fog preset's scene; quick: a small, narrow picture with three wavelengths (its
    // "scene-sized" row then sizes only the angles).
    let spec = if quick {
        PictureSpec {
            width: Some(32),
            height: Some(24),
            fov_deg: Some(8.0),
            wavelengths_nm: Some(QUICK_WAVELENGTHS.into()),
            ..PictureSpec::default()
        }
    } else {
        PictureSpec {
            width: Some(320),
            height: Some(240),
            ..PictureSpec::default()
        }
    };
    let plan = picture::plan(&spec).map_err(|e| e.to_string())?;
    let scene = &plan.scene;
    let dist = plan.preset.distribution;
    let full_wl: Vec<f64> = glory_format::Grid::parse(if quick {
        QUICK_WAVELENGTHS
    } else {
        picture::DEFAULT_WAVELENGTHS_NM
    })
    .map_err(|e| e.to_string())?
    .expand();
    let full_angles = picture::angles_for(scene);
    let lo = full_angles[0];
    // The reference: tolerance 1e-3 (quick: 1e-2), angle step halved.
    let n_ref = 2 * (full_angles.len() - 1);
    let ref_angles: Vec<f64> = (0..=n_ref)
        .map(|k| 180.0 - (n_ref - k) as f64 * (180.0 - lo) / n_ref as f64)
        .collect();
    let ref_tol = if quick { 1e-2 } else { 1e-3 };
    let full_tol = picture::DEFAULT_TOLERANCE;
    let mut rows = Vec::new();
    let (reference, ref_secs, _) = timed_build(
        &table_spec(ref_angles, full_wl.clone(), ref_tol, dist),
        PhaseMethod::Exact,
    )?;
    let ref_img = render_fixed(scene, &reference, None)?;
    let k = ref_img.exposure_scale;
    // Inside the rings: out to the fifth ring of the distribution's effective radius.
    let r_eff = glory_render::picture::DropletSizes::of(dist, "/distribution", ref_tol)
        .map_err(|e| e.to_string())?
        .r_eff_um;
    let gamma = render::compare::rings_gamma_deg(r_eff);
    let rings = |img: &Image| -> Result<(f64, f64), String> {
        let (p95, max, _) =
            render::compare::glory_delta_e(img, &ref_img, scene, gamma).map_err(|e| e.0)?;
        Ok((p95, max))
    };
    rows.push(SpeedRow {
        method: "exact".into(),
        setting: format!("reference tolerance={ref_tol} step/2"),
        seconds: ref_secs,
        p11_error: 0.0,
        delta_e2000: 0.0,
        delta_e2000_p95: 0.0,
        rings_p95: 0.0,
        rings_max: 0.0,
        table_values: reference.p11.len(),
        used: "exact".into(),
    });
    log(&row_line(&rows[0]));
    let full = table_spec(full_angles.clone(), full_wl.clone(), full_tol, dist);
    for m in speed_methods(quick) {
        let (t, secs, used) = timed_build(&full, m)?;
        let img = render_fixed(scene, &t, Some(k))?;
        let (mean, p95) = delta_e(&img, &ref_img)?;
        let (rings_p95, rings_max) = rings(&img)?;
        let setting = match m {
            PhaseMethod::Exact => format!("full table tolerance={full_tol}"),
            _ => m.setting(),
        };
        rows.push(SpeedRow {
            method: m.name().into(),
            setting,
            seconds: secs,
            p11_error: p11_error(&t, &reference),
            delta_e2000: mean,
            delta_e2000_p95: p95,
            rings_p95,
            rings_max,
            table_values: t.p11.len(),
            used: used.name().into(),
        });
        log(&row_line(rows.last().expect("pushed")));
    }
    // The scene-sized table, as `glory render` builds it by default.
    let (t, secs, _) = timed_build(&plan.table, PhaseMethod::Exact)?;
    let sizes = picture::DropletSizes::of(dist, "/distribution", picture::DEFAULT_TOLERANCE)
        .map_err(|e| e.to_string())?;
    let sizing = picture::scene_sized(scene, picture::DEFAULT_DELTA_E_TARGET, &[sizes]);
    let img = render_fixed(scene, &t, Some(k))?;
    let (mean, p95) = delta_e(&img, &ref_img)?;
    let (rings_p95, rings_max) = rings(&img)?;
    rows.push(SpeedRow {
        method: "scene-sized".into(),
        setting: sizing.describe(),
        seconds: secs,
        p11_error: p11_error(&t, &reference),
        delta_e2000: mean,
        delta_e2000_p95: p95,
        rings_p95,
        rings_max,
        table_values: t.p11.len(),
        used: "exact".into(),
    });
    log(&row_line(rows.last().expect("pushed")));
    write_speed_csv(&csv_path(out_png), &rows)?;
    plot_speed(out_png, &rows, quick)?;
    Ok(rows)
}

fn row_line(r: &SpeedRow) -> String {
    format!(
        "{:<18} {:<36} {:>9.3} s  p11 {:>9.2e}  ΔE rings p95 {:>7.3} max {:>7.3}  all mean {:>7.3} p95 {:>7.3}",
        r.method,
        r.setting,
        r.seconds,
        r.p11_error,
        r.rings_p95,
        r.rings_max,
        r.delta_e2000,
        r.delta_e2000_p95
    )
}

fn write_speed_csv(path: &Path, rows: &[SpeedRow]) -> Result<(), String> {
    let mut s = String::from(
        "method,setting,seconds,p11_error,delta_e2000,delta_e2000_p95,table_values,used,pareto,\
         delta_e2000_rings_p95,delta_e2000_rings_max\n",
    );
    let front = pareto(rows, |r| r.rings_p95);
    for (i, r) in rows.iter().enumerate() {
        s.push_str(&format!(
            "{},{},{:.6},{:.6e},{:.6},{:.6},{},{},{},{:.6},{:.6}\n",
            r.method,
            r.setting.replace(',', ";"),
            r.seconds,
            r.p11_error,
            r.delta_e2000,
            r.delta_e2000_p95,
            r.table_values,
            r.used,
            front.contains(&i),
            r.rings_p95,
            r.rings_max
        ));
    }
    write_file(path, s.as_bytes())
}

/// Fail before any work when the outputs cannot be written: create the folder and both files.
fn check_writable(png: &Path) -> Result<(), String> {
    for p in [png.to_path_buf(), csv_path(png)] {
        write_file(&p, b"")?;
    }
    Ok(())
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Indices of the rows on the Pareto front of (seconds, error): none is both faster and more
/// accurate. Sorted by seconds. The reference itself (error 0 by definition) is left out.
pub fn pareto<F: Fn(&SpeedRow) -> f64>(rows: &[SpeedRow], error: F) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..rows.len())
        .filter(|&i| !rows[i].setting.starts_with("reference"))
        .collect();
    idx.sort_by(|&a, &b| {
        rows[a]
            .seconds
            .total_cmp(&rows[b].seconds)
            .then(error(&rows[a]).total_cmp(&error(&rows[b])))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        let e = error(&rows[i]);
        if e < best {
            front.push(i);
            best = e;
        }
    }
    front
}

/// The edges in log₁₀ x of heat-map cell `i` on the grid `xs`: halfway to its neighbours, and
/// `end` beyond the first and the last cell.
pub(crate) fn log_cell_edges(xs: &[f64], i: usize, end: f64) -> (f64, f64) {
    let c = xs[i].log10();
    let left = if i == 0 {
        c - end
    } else {
        0.5 * (c + xs[i - 1].log10())
    };
    let right = if i + 1 == xs.len() {
        c + end
    } else {
        0.5 * (c + xs[i + 1].log10())
    };
    (left, right)
}

/// The label of a chart's row axis at `v`: the row's value where `v` is a row's index, else none
/// (a heat map's rows are drawn at the integers).
pub(crate) fn row_label<T: std::fmt::Display>(rows: &[T], v: f64) -> String {
    let i = v.round();
    if i >= 0.0 && (i as usize) < rows.len() && (v - i).abs() < 1e-6 {
        rows[i as usize].to_string()
    } else {
        String::new()
    }
}

fn plot_err<E: std::fmt::Display>(e: E) -> String {
    format!("chart: {e}")
}

fn plot_speed(path: &Path, rows: &[SpeedRow], quick: bool) -> Result<(), String> {
    crate::plot_font::register()?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let root = BitMapBackend::new(path, (1400, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let title = format!(
        "glory: table build time vs error, fog preset{} (shared 2-core machine)",
        if quick { ", --quick" } else { "" }
    );
    let (top, body) = root.split_vertically(40);
    top.draw(&Text::new(title, (20, 10), ("sans-serif", 22).into_font()))
        .map_err(plot_err)?;
    let panels = body.split_evenly((1, 2));
    type Pick = fn(&SpeedRow) -> f64;
    let specs: [(&str, Pick, f64); 2] = [
        (
            "P11 error, relative L2 over 170–180°",
            |r| r.p11_error,
            1e-6,
        ),
        (
            "picture ΔE2000 inside the rings, 95th percentile",
            |r| r.rings_p95,
            1e-3,
        ),
    ];
    let t_min = rows.iter().map(|r| r.seconds).fold(f64::INFINITY, f64::min);
    let t_max = rows.iter().map(|r| r.seconds).fold(0.0, f64::max);
    let (x0, x1) = ((t_min / 2.0).max(1e-5), (t_max * 2.0).max(1e-4));
    for (area, (label, pick, floor)) in panels.iter().zip(specs) {
        let val = |r: &SpeedRow| pick(r).max(floor);
        let y1 = rows.iter().map(val).fold(floor, f64::max) * 3.0;
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .caption(label, ("sans-serif", 18))
            .build_cartesian_2d((x0..x1).log_scale(), (floor / 2.0..y1).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("seconds to build the table (wall clock)")
            .y_desc(format!("error (values below {floor:e} drawn at it)"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| format!("{v}"))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        let front = pareto(rows, val);
        chart
            .draw_series(LineSeries::new(
                front.iter().map(|&i| (rows[i].seconds, val(&rows[i]))),
                RGBColor(220, 60, 40).stroke_width(2),
            ))
            .map_err(plot_err)?
            .label("Pareto front")
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    RGBColor(220, 60, 40).stroke_width(2),
                )
            });
        for (i, r) in rows.iter().enumerate() {
            let on = front.contains(&i);
            let colour = method_colour(&r.method);
            let p = (r.seconds, val(r));
            let radius = if on { 7 } else { 5 };
            let label = format!("{} {}", r.method, short_setting(&r.setting));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(p)
                        + Circle::new((0, 0), radius, colour.filled())
                        + Text::new(label, (9, -5), ("sans-serif", 11).into_font()),
                ))
                .map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn short_setting(s: &str) -> String {
    if s == "-" {
        String::new()
    } else {
        s.chars().take(28).collect()
    }
}

fn method_colour(m: &str) -> RGBColor {
    match m {
        "exact" => RGBColor(0, 0, 0),
        "exact-tolerance" => RGBColor(60, 60, 200),
        "exact-wavelengths" => RGBColor(0, 150, 200),
        "exact-f32" => RGBColor(120, 120, 120),
        "van-de-hulst" => RGBColor(200, 120, 0),
        "henyey-greenstein" => RGBColor(160, 0, 160),
        "jendersie-deon" => RGBColor(0, 150, 60),
        "scene-sized" => RGBColor(220, 0, 0),
        _ => RGBColor(100, 100, 100),
    }
}

/// The methods of the stability map.
pub fn stability_methods() -> Vec<PhaseMethod> {
    vec![
        PhaseMethod::Exact,
        PhaseMethod::ExactF32,
        PhaseMethod::VanDeHulst { panel_dx: 0.5 },
        PhaseMethod::HenyeyGreenstein { panel_dx: 1.0 },
        PhaseMethod::JendersieDEon,
    ]
}

/// The (x, Re m, Im m) grid of the stability map.
pub fn stability_grid(quick: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    if quick {
        (
            vec![5.0, 30.0, 100.0, 300.0],
            vec![1.33, 1.6],
            vec![0.0, 0.01],
        )
    } else {
        (
            vec![
                1.0, 3.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 75.0, 100.0, 150.0, 200.0, 300.0,
                500.0, 1000.0, 2000.0, 5000.0,
            ],
            vec![1.1, 1.2, 1.25, 1.3, 1.33, 1.36, 1.4, 1.45, 1.5, 1.7, 2.0],
            vec![0.0, 1e-4, 1e-2, 0.1],
        )
    }
}

/// One cell of the stability map.
pub fn stability_cell(method: PhaseMethod, x: f64, m: Complex64) -> StabilityRow {
    let angles: Vec<f64> = (0..=200).map(|k| 170.0 + 0.05 * k as f64).collect();
    let mut row = StabilityRow {
        method: method.name().into(),
        x,
        m_re: m.re,
        m_im: m.im,
        error: None,
        status: "error",
    };
    let exact = match approx::sphere_p11(PhaseMethod::Exact, x, m, &angles) {
        Ok(p) => p,
        Err(ApproxError::OutsideDomain { .. }) => {
            row.status = "refused";
            return row;
        }
        Err(_) => return row,
    };
    match approx::sphere_p11(method, x, m, &angles) {
        Ok(p) if p.iter().all(|v| v.is_finite()) => {
            let e = approx::relative_l2(&p, &exact);
            row.error = Some(e);
            row.status = if !e.is_finite() {
                "nan"
            } else if e <= MAP_TOLERANCE {
                "ok"
            } else {
                "above-tolerance"
            };
        }
        Ok(_) => row.status = "nan",
        Err(ApproxError::OutsideDomain { .. }) => row.status = "refused",
        Err(_) => row.status = "error",
    }
    row
}

/// Run the stability map and write `out_png` and its CSV.
pub fn stability(out_png: &Path, quick: bool) -> Result<Vec<StabilityRow>, String> {
    check_writable(out_png)?;
    use rayon::prelude::*;
    let (xs, res, ims) = stability_grid(quick);
    let mut cells = Vec::new();
    for m in stability_methods() {
        for &im in &ims {
            for &re in &res {
                for &x in &xs {
                    cells.push((m, x, Complex64::new(re, im)));
                }
            }
        }
    }
    let rows: Vec<StabilityRow> = cells
        .par_iter()
        .map(|&(m, x, mi)| stability_cell(m, x, mi))
        .collect();
    let mut s = String::from("method,x,m_re,m_im,error,status\n");
    for r in &rows {
        let e = r.error.map(|e| format!("{e:.6e}")).unwrap_or_default();
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            r.method, r.x, r.m_re, r.m_im, e, r.status
        ));
    }
    write_file(&csv_path(out_png), s.as_bytes())?;
    plot_stability(out_png, &rows, &xs, &res, &ims)?;
    Ok(rows)
}

fn status_colour(r: &StabilityRow) -> RGBColor {
    match r.status {
        "ok" => {
            // Darker green for smaller error.
            let e = r.error.unwrap_or(0.0).max(1e-6);
            let t = ((e.log10() + 6.0) / (MAP_TOLERANCE.log10() + 6.0)).clamp(0.0, 1.0);
            RGBColor((40.0 + 150.0 * t) as u8, (120.0 + 100.0 * t) as u8, 60)
        }
        "above-tolerance" => RGBColor(230, 150, 40),
        "refused" => RGBColor(190, 190, 190),
        "nan" => RGBColor(200, 0, 0),
        _ => RGBColor(90, 0, 90),
    }
}

fn plot_stability(
    path: &Path,
    rows: &[StabilityRow],
    xs: &[f64],
    res: &[f64],
    ims: &[f64],
) -> Result<(), String> {
    crate::plot_font::register()?;
    let methods = stability_methods();
    let (w, h) = (360 * ims.len() as u32 + 40, 230 * methods.len() as u32 + 80);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (top, body) = root.split_vertically(60);
    for (k, line) in [
        "Stability: single-sphere P11 over 170–180°, relative L2 error against exact Mie"
            .to_owned(),
        format!(
            "green: ≤ {MAP_TOLERANCE} (darker = smaller), orange: above, grey: refused (outside \
             the method's domain), red: NaN"
        ),
    ]
    .into_iter()
    .enumerate()
    {
        top.draw(&Text::new(
            line,
            (15, 8 + 24 * k as i32),
            ("sans-serif", 16).into_font(),
        ))
        .map_err(plot_err)?;
    }
    let cells = body.split_evenly((methods.len(), ims.len()));
    let lx = |x: f64| x.log10();
    let (xl0, xl1) = (lx(xs[0]) - 0.15, lx(xs[xs.len() - 1]) + 0.15);
    let (r0, r1) = (0usize, res.len());
    for (mi, m) in methods.iter().enumerate() {
        for (ii, &im) in ims.iter().enumerate() {
            let area = &cells[mi * ims.len() + ii];
            let mut chart = ChartBuilder::on(area)
                .margin(6)
                .x_label_area_size(28)
                .y_label_area_size(40)
                .caption(format!("{}, Im m = {im}", m.name()), ("sans-serif", 13))
                .build_cartesian_2d(xl0..xl1, r0 as f64 - 0.5..r1 as f64 - 0.5)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(6)
                .x_label_formatter(&|v| format!("{:.0}", 10f64.powf(*v)))
                .y_labels(res.len())
                .y_label_formatter(&|v| crate::chart::row_label(res, *v))
                .label_style(("sans-serif", 10))
                .x_desc("x")
                .y_desc("Re m")
                .draw()
                .map_err(plot_err)?;
            let edge = |i: usize| log_cell_edges(xs, i, 0.15);
            for r in rows.iter().filter(|r| r.method == m.name() && r.m_im == im) {
                let ri = res.iter().position(|&v| v == r.m_re).unwrap_or(0) as f64;
                let xi = xs.iter().position(|&v| v == r.x).unwrap_or(0);
                let (a, b) = edge(xi);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, ri - 0.45), (b, ri + 0.45)],
                        status_colour(r).filled(),
                    )))
                    .map_err(plot_err)?;
            }
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// One row of `builder-growth.csv` (written by `optics/examples/builder_growth.rs`,
/// `bench/growth/run.sh`): one table built, by glory's builder or a peer.
#[derive(Debug, Clone, PartialEq)]
pub struct GrowthRow {
    /// `glory`, a variant of it (`glory-1band`: without its size bands; `glory-k7`, `glory-k15`,
    /// `glory-k21`: with that Gauss–Kronrod pair) or `scatrs`.
    pub code: String,
    pub r_eff_um: f64,
    pub v_eff: f64,
    /// 601 (the glory slice, 150–180°) or 1801 (the full sphere).
    pub angles: usize,
    /// glory's tolerance, or scatrs' rtol.
    pub tolerance: f64,
    /// User + system CPU seconds of the build.
    pub cpu_s: f64,
}

/// The rows of a growth CSV (header first; the columns [`GrowthRow`] names, by header name).
pub fn read_growth_csv(text: &str) -> Result<Vec<GrowthRow>, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .ok_or("growth CSV: empty")?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("growth CSV: no column {name}"))
    };
    let (c, r, v, a, t, s) = (
        col("code")?,
        col("r_eff_um")?,
        col("v_eff")?,
        col("angles")?,
        col("tolerance")?,
        col("cpu_s")?,
    );
    lines
        .enumerate()
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |k: usize| -> Result<f64, String> {
                f.get(k).and_then(|v| v.parse().ok()).ok_or(format!(
                    "growth CSV line {}: column {k} is not a number",
                    i + 2
                ))
            };
            Ok(GrowthRow {
                code: f.get(c).unwrap_or(&"").to_string(),
                r_eff_um: num(r)?,
                v_eff: num(v)?,
                angles: num(a)? as usize,
                tolerance: num(t)?,
                cpu_s: num(s)?,
            })
        })
        .collect()
}

/// Least-squares slope of ln(CPU s) against ln(r_eff) over the rows with r_eff in [lo, hi]: the
/// cost exponent.
pub fn growth_exponent(rows: &[&GrowthRow], lo: f64, hi: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.r_eff_um >= lo && r.r_eff_um <= hi && r.cpu_s > 0.0)
        .map(|r| (r.r_eff_um.ln(), r.cpu_s.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// `glory chart growth`: draw the builder's CPU seconds against r_eff from the CSV beside `png`
/// (written by `bench/growth/run.sh`), the glory slice and the full sphere side by side, one line per
/// (code, v_eff, tolerance), the cost exponent between 10 and 50 µm in the legend. Returns the rows.
pub fn growth(png: &Path) -> Result<Vec<GrowthRow>, String> {
    let csv = csv_path(png);
    let text = std::fs::read_to_string(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let rows = read_growth_csv(&text)?;
    if rows.is_empty() {
        return Err(format!("{}: no rows", csv.display()));
    }
    crate::plot_font::register()?;
    let root = BitMapBackend::new(png, (1400, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (top, body) = root.split_vertically(40);
    top.draw(&Text::new(
        "glory: the table builder's CPU seconds against droplet size (gamma, m = 1.333, 550 nm; 2 cores)",
        (20, 10),
        ("sans-serif", 20).into_font(),
    ))
    .map_err(plot_err)?;
    let panels = body.split_evenly((1, 2));
    let y0 = rows
        .iter()
        .map(|r| r.cpu_s)
        .filter(|&s| s > 0.0)
        .fold(f64::INFINITY, f64::min);
    let y1 = rows.iter().map(|r| r.cpu_s).fold(0.0, f64::max);
    for (area, (angles, label)) in panels.iter().zip([
        (601, "glory slice, 601 angles 150–180°"),
        (1801, "full sphere, 1801 angles 0–180°"),
    ]) {
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .caption(label, ("sans-serif", 18))
            .build_cartesian_2d((1.5f64..60.0).log_scale(), (y0 / 2.0..y1 * 2.0).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("r_eff, µm")
            .y_desc("CPU seconds (user + system)")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| format!("{v}"))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        let mut keys: Vec<(String, String, String)> = Vec::new();
        for r in rows.iter().filter(|r| r.angles == angles) {
            let k = (
                r.code.clone(),
                format!("{}", r.v_eff),
                format!("{:e}", r.tolerance),
            );
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
        for (i, (code, v, tol)) in keys.iter().enumerate() {
            let mut line: Vec<&GrowthRow> = rows
                .iter()
                .filter(|r| {
                    r.angles == angles
                        && &r.code == code
                        && &format!("{}", r.v_eff) == v
                        && &format!("{:e}", r.tolerance) == tol
                        && r.cpu_s > 0.0
                })
                .collect();
            line.sort_by(|a, b| a.r_eff_um.total_cmp(&b.r_eff_um));
            let colour = growth_colour(code, i);
            let slope = growth_exponent(&line, 10.0, 50.0)
                .map_or(String::new(), |e| format!(", exponent 10–50 µm {e:.2}"));
            let what = if code == "scatrs" { "rtol" } else { "tol" };
            let style = if tol.starts_with("1e-2") || tol.starts_with("1e-4") {
                colour.stroke_width(1)
            } else {
                colour.stroke_width(3)
            };
            chart
                .draw_series(LineSeries::new(
                    line.iter().map(|r| (r.r_eff_um, r.cpu_s)),
                    style,
                ))
                .map_err(plot_err)?
                .label(format!("{code} v_eff {v} {what} {tol}{slope}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            chart
                .draw_series(
                    line.iter()
                        .map(|r| Circle::new((r.r_eff_um, r.cpu_s), 3, colour.filled())),
                )
                .map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(rows)
}

fn growth_colour(code: &str, i: usize) -> RGBColor {
    let shade = (i % 4) as u8 * 40;
    match code {
        "glory" => RGBColor(20 + shade / 2, 80 + shade, 200),
        "glory-1band" => RGBColor(120 + shade, 120 + shade, 120 + shade),
        _ => RGBColor(220, 60 + shade, 40),
    }
}
