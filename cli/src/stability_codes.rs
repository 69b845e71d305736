//! `glory chart stability`'s second map: every Lorenz–Mie code against the arbitrary-precision
//! oracle, cell by cell over x 1e-6…1e5, Re m 0.5…10, Im m 0…10.
//!
//! The oracle's values (`oracle.csv`, 40 significant digits, `bench/stability/oracle.py`) and the
//! peers' answers (`peers.csv` from `bench/stability/peers.py`: miepython, scattnlay, PyMieScatt;
//! `scatrs.csv` from the optics example `stability_scatrs`) are read from a data folder
//! (`bench/stability` by default); glory's own engine is run here, in f64. A cell's error is the
//! largest of the relative errors of Qext, Qsca, Qback and g and of |S − S_oracle| / max |S_oracle|
//! over S1 and S2 at the oracle's angles (as in shared/reference). A cell where a code returned an
//! error, a NaN or infinity, died or took too long keeps that status instead of an error.

use std::path::{Path, PathBuf};

use glory_optics::mie::{AngleSet, mie};
use num_complex::Complex64;
use plotters::prelude::*;

/// The error the project's engine is held to in every cell of its declared domain (the optics
/// test `oracle::engine_within_tolerance_of_the_oracle_in_every_cell` asserts it).
pub const ENGINE_TOLERANCE: f64 = 1e-6;

/// The codes on the map, in the order drawn.
pub const CODES: [&str; 5] = ["glory", "scatrs", "miepython", "scattnlay", "pymiescatt"];

/// One cell of the oracle.
#[derive(Debug, Clone)]
pub struct OracleCell {
    pub x: f64,
    pub m: Complex64,
    /// Qext, Qsca, Qback, g.
    pub q: [f64; 4],
    pub s1: Vec<Complex64>,
    pub s2: Vec<Complex64>,
}

/// One row of the CSV: one code in one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CodeRow {
    pub code: String,
    pub x: f64,
    pub m_re: f64,
    pub m_im: f64,
    /// The largest error, where the code answered with finite numbers.
    pub error: Option<f64>,
    /// The quantity of the largest error (`qext`, `s1(180)`, …).
    pub quantity: String,
    /// `ok`, `nan`, `refused`, `crash`, `timeout` or `missing` (no answer stored).
    pub status: String,
    pub message: String,
}

fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty());
    let head = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    Ok((head, rows))
}

fn num(path: &Path, s: &str) -> Result<f64, String> {
    s.parse()
        .map_err(|_| format!("{}: {s:?} is not a number", path.display()))
}

/// Values from column `first` on: Qext, Qsca, Qback, g, then (S1 re, im, S2 re, im) per angle.
fn values(
    path: &Path,
    row: &[String],
    first: usize,
    n_angles: usize,
) -> Result<OracleCell, String> {
    if row.len() < first + 4 + 4 * n_angles {
        return Err(format!(
            "{}: a row has {} columns",
            path.display(),
            row.len()
        ));
    }
    let v: Vec<f64> = row[first..first + 4 + 4 * n_angles]
        .iter()
        .map(|s| num(path, s))
        .collect::<Result<_, _>>()?;
    let c = |k: usize| Complex64::new(v[k], v[k + 1]);
    Ok(OracleCell {
        x: num(path, &row[0])?,
        m: Complex64::new(num(path, &row[1])?, num(path, &row[2])?),
        q: [v[0], v[1], v[2], v[3]],
        s1: (0..n_angles).map(|i| c(4 + 4 * i)).collect(),
        s2: (0..n_angles).map(|i| c(6 + 4 * i)).collect(),
    })
}

/// The oracle's angles (degrees) and cells from `dir/oracle.csv`.
pub fn read_oracle(dir: &Path) -> Result<(Vec<f64>, Vec<OracleCell>), String> {
    let path = dir.join("oracle.csv");
    let (head, rows) = read_csv(&path).map_err(|e| {
        format!("{e} (the stability data: run from the repository root, or pass --data DIR)")
    })?;
    let angles: Vec<f64> = head
        .iter()
        .filter_map(|h| h.strip_prefix("s1re_"))
        .map(|a| num(&path, a))
        .collect::<Result<_, _>>()?;
    let first = head
        .iter()
        .position(|h| h == "qext")
        .ok_or_else(|| format!("{}: no qext column", path.display()))?;
    let cells = rows
        .iter()
        .map(|r| values(&path, r, first, angles.len()))
        .collect::<Result<_, _>>()?;
    Ok((angles, cells))
}

/// The largest error of (q, s1, s2) against the oracle's cell, and the quantity it is in; a NaN
/// counts as an infinite error.
pub fn cell_error(
    cell: &OracleCell,
    angles: &[f64],
    q: [f64; 4],
    s1: &[Complex64],
    s2: &[Complex64],
) -> (f64, String) {
    let names = ["qext", "qsca", "qback", "g"];
    let mut worst = (0.0f64, String::new());
    let mut see = |e: f64, what: String| {
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > worst.0 || worst.1.is_empty() {
            worst = (e, what);
        }
    };
    for k in 0..4 {
        see((q[k] - cell.q[k]).abs() / cell.q[k].abs(), names[k].into());
    }
    let scale = cell
        .s1
        .iter()
        .chain(&cell.s2)
        .map(|s| s.norm())
        .fold(0.0, f64::max);
    for (i, deg) in angles.iter().enumerate() {
        see((s1[i] - cell.s1[i]).norm() / scale, format!("s1({deg})"));
        see((s2[i] - cell.s2[i]).norm() / scale, format!("s2({deg})"));
    }
    worst
}

fn key(x: f64, re: f64, im: f64) -> (u64, u64, u64) {
    (x.to_bits(), re.to_bits(), im.to_bits())
}

/// glory's engine in one cell.
fn glory_row(cell: &OracleCell, angles: &[f64], set: &AngleSet) -> CodeRow {
    let mut row = CodeRow {
        code: "glory".into(),
        x: cell.x,
        m_re: cell.m.re,
        m_im: cell.m.im,
        error: None,
        quantity: String::new(),
        status: "ok".into(),
        message: String::new(),
    };
    match mie(cell.x, cell.m, set) {
        Ok(r) => {
            let e = r.efficiencies;
            let q = [e.qext, e.qsca, e.qback, e.g];
            let finite = q.iter().all(|v| v.is_finite())
                && r.s1
                    .iter()
                    .chain(&r.s2)
                    .all(|s| s.re.is_finite() && s.im.is_finite());
            let (err, what) = cell_error(cell, angles, q, &r.s1, &r.s2);
            row.status = if finite { "ok" } else { "nan" }.into();
            row.error = finite.then_some(err);
            row.quantity = what;
        }
        Err(e) => {
            row.status = "refused".into();
            row.message = e.to_string();
        }
    }
    row
}

/// The oracle's cells and every code's row in each.
#[derive(Debug, Clone)]
pub struct CodesMap {
    pub cells: Vec<OracleCell>,
    pub rows: Vec<CodeRow>,
}

/// Every code in every cell, reading the peers' stored answers from `dir`.
pub fn rows(dir: &Path) -> Result<CodesMap, String> {
    use rayon::prelude::*;
    let (angles, cells) = read_oracle(dir)?;
    let set = AngleSet::from_degrees(&angles).map_err(|e| e.to_string())?;
    let mut out: Vec<CodeRow> = cells
        .par_iter()
        .map(|c| glory_row(c, &angles, &set))
        .collect();
    let oracle: std::collections::HashMap<_, &OracleCell> = cells
        .iter()
        .map(|c| (key(c.x, c.m.re, c.m.im), c))
        .collect();
    for file in ["scatrs.csv", "peers.csv"] {
        let path = dir.join(file);
        let (head, body) = read_csv(&path)?;
        let col = |name: &str| {
            head.iter()
                .position(|h| h == name)
                .ok_or_else(|| format!("{}: no {name} column", path.display()))
        };
        let (c_peer, c_status, c_msg, c_q) =
            (col("peer")?, col("status")?, col("message")?, col("qext")?);
        let (c_x, c_re, c_im) = (col("x")?, col("m_re")?, col("m_im")?);
        for r in &body {
            let get = |c: usize| r.get(c).map(String::as_str).unwrap_or("");
            let (x, re, im) = (
                num(&path, get(c_x))?,
                num(&path, get(c_re))?,
                num(&path, get(c_im))?,
            );
            let Some(cell) = oracle.get(&key(x, re, im)) else {
                continue;
            };
            let mut row = CodeRow {
                code: get(c_peer).to_owned(),
                x,
                m_re: re,
                m_im: im,
                error: None,
                quantity: String::new(),
                status: get(c_status).to_owned(),
                message: get(c_msg).to_owned(),
            };
            if row.status == "ok" || row.status == "nan" {
                // Reorder to (x, m_re, m_im, values…) for `values`.
                let mut v = vec![
                    get(c_x).to_owned(),
                    get(c_re).to_owned(),
                    get(c_im).to_owned(),
                ];
                v.extend(r.iter().skip(c_q).cloned());
                let mine = values(&path, &v, 3, angles.len())?;
                let (err, what) = cell_error(cell, &angles, mine.q, &mine.s1, &mine.s2);
                row.error = (row.status == "ok").then_some(err);
                row.quantity = what;
            }
            out.push(row);
        }
    }
    // A cell a peer has no row for is `missing`.
    for code in CODES {
        let have: std::collections::HashSet<_> = out
            .iter()
            .filter(|r| r.code == code)
            .map(|r| key(r.x, r.m_re, r.m_im))
            .collect();
        for c in &cells {
            if !have.contains(&key(c.x, c.m.re, c.m.im)) {
                out.push(CodeRow {
                    code: code.into(),
                    x: c.x,
                    m_re: c.m.re,
                    m_im: c.m.im,
                    error: None,
                    quantity: String::new(),
                    status: "missing".into(),
                    message: String::new(),
                });
            }
        }
    }
    let rank = |c: &str| CODES.iter().position(|&k| k == c).unwrap_or(CODES.len());
    out.sort_by(|a, b| {
        rank(&a.code)
            .cmp(&rank(&b.code))
            .then(a.m_re.total_cmp(&b.m_re))
            .then(a.m_im.total_cmp(&b.m_im))
            .then(a.x.total_cmp(&b.x))
    });
    Ok(CodesMap { cells, rows: out })
}

/// The codes' map for the stability chart at `out_png`: the PNG and the CSV beside it.
pub fn chart(out_png: &Path, data: &Path) -> Result<Vec<CodeRow>, String> {
    let CodesMap { cells, rows } = rows(data)?;
    let mut s = String::from("code,x,m_re,m_im,error,quantity,status,message\n");
    for r in &rows {
        let e = r.error.map(|e| format!("{e:.3e}")).unwrap_or_default();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.code,
            r.x,
            r.m_re,
            r.m_im,
            e,
            r.quantity,
            r.status,
            r.message.replace([',', '\n'], ";")
        ));
    }
    let csv = out_png.with_extension("csv");
    std::fs::write(&csv, s).map_err(|e| format!("{}: {e}", csv.display()))?;
    plot(out_png, &cells, &rows)?;
    Ok(rows)
}

/// The path of the codes' map beside the approximations' map: `stability.png` → `stability-codes.png`.
pub fn codes_path(png: &Path) -> PathBuf {
    let stem = png
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("stability");
    png.with_file_name(format!("{stem}-codes.png"))
}

/// log10 of the error at the ends of the colour scale.
const LOG_LO: f64 = -16.0;
const LOG_HI: f64 = 0.0;

/// A perceptually ordered colour for log10(error) from LOG_LO (dark blue) through green and yellow to
/// LOG_HI and above (dark red): a piecewise-linear version of the "turbo"-like ramp.
fn error_colour(e: f64) -> RGBColor {
    let t = ((e.max(1e-300).log10() - LOG_LO) / (LOG_HI - LOG_LO)).clamp(0.0, 1.0);
    let stops: [(f64, [f64; 3]); 6] = [
        (0.0, [30.0, 30.0, 120.0]),
        (0.25, [40.0, 110.0, 200.0]),
        (0.5, [60.0, 180.0, 110.0]),
        (0.625, [200.0, 220.0, 60.0]),
        (0.8, [240.0, 140.0, 30.0]),
        (1.0, [150.0, 10.0, 10.0]),
    ];
    let k = stops
        .iter()
        .rposition(|s| s.0 <= t)
        .unwrap_or(0)
        .min(stops.len() - 2);
    let (a, b) = (stops[k], stops[k + 1]);
    let u = (t - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + u * (b.1[i] - a.1[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

fn status_colour(r: &CodeRow) -> RGBColor {
    match (r.status.as_str(), r.error) {
        ("ok", Some(e)) => error_colour(e),
        ("refused", _) => RGBColor(200, 200, 200),
        ("nan", _) => RGBColor(255, 0, 255),
        ("crash", _) => RGBColor(0, 0, 0),
        ("timeout", _) => RGBColor(255, 255, 255),
        _ => RGBColor(120, 120, 120),
    }
}

fn plot_err<E: std::fmt::Display>(e: E) -> String {
    format!("chart: {e}")
}

fn sorted_unique(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn plot(path: &Path, cells: &[OracleCell], rows: &[CodeRow]) -> Result<(), String> {
    crate::plot_font::register()?;
    let xs = sorted_unique(cells.iter().map(|c| c.x).collect());
    let res = sorted_unique(cells.iter().map(|c| c.m.re).collect());
    let ims = sorted_unique(cells.iter().map(|c| c.m.im).collect());
    let (w, h) = (300 * ims.len() as u32 + 60, 190 * CODES.len() as u32 + 120);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (top, body) = root.split_vertically(110);
    for (k, line) in [
        "Stability: each Lorenz–Mie code's worst error per cell against a 40-digit oracle \
         (Qext, Qsca, Qback, g relative; S1, S2 at 0, 30, 90, 150, 179, 180° relative to max |S|)"
            .to_owned(),
        format!(
            "colour: log10 error, {LOG_LO} … {LOG_HI} and above; grey: refused (an error returned), \
             magenta: NaN/inf, black: crashed, white boxed: over the time limit, blank: not in the \
             grid (x = 1e5 has three m); the engine's bound {ENGINE_TOLERANCE:e} is marked on the scale"
        ),
    ]
    .into_iter()
    .enumerate()
    {
        top.draw(&Text::new(line, (15, 8 + 22 * k as i32), ("sans-serif", 14).into_font()))
            .map_err(plot_err)?;
    }
    // The colour scale.
    let (bx, by, bw) = (60i32, 60i32, 600i32);
    for i in 0..bw {
        let e = 10f64.powf(LOG_LO + (LOG_HI - LOG_LO) * i as f64 / bw as f64);
        top.draw(&Rectangle::new(
            [(bx + i, by), (bx + i + 1, by + 18)],
            error_colour(e).filled(),
        ))
        .map_err(plot_err)?;
    }
    for l in (LOG_LO as i32..=LOG_HI as i32).step_by(2) {
        let px = bx + ((l as f64 - LOG_LO) / (LOG_HI - LOG_LO) * bw as f64) as i32;
        top.draw(&Text::new(
            format!("1e{l}"),
            (px - 12, by + 22),
            ("sans-serif", 11).into_font(),
        ))
        .map_err(plot_err)?;
    }
    let px = bx + ((ENGINE_TOLERANCE.log10() - LOG_LO) / (LOG_HI - LOG_LO) * bw as f64) as i32;
    top.draw(&PathElement::new(
        vec![(px, by - 4), (px, by + 22)],
        BLACK.stroke_width(2),
    ))
    .map_err(plot_err)?;
    let panels = body.split_evenly((CODES.len(), ims.len()));
    let lx = |x: f64| x.log10();
    let (xl0, xl1) = (lx(xs[0]) - 0.2, lx(xs[xs.len() - 1]) + 0.2);
    let edge = |i: usize| crate::chart::log_cell_edges(&xs, i, 0.17);
    for (ci, code) in CODES.iter().enumerate() {
        for (ii, &im) in ims.iter().enumerate() {
            let area = &panels[ci * ims.len() + ii];
            let mut chart = ChartBuilder::on(area)
                .margin(5)
                .x_label_area_size(26)
                .y_label_area_size(44)
                .caption(format!("{code}, Im m = {im}"), ("sans-serif", 13))
                .build_cartesian_2d(xl0..xl1, -0.5..res.len() as f64 - 0.5)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(6)
                .x_label_formatter(&|v| format!("1e{:.0}", v))
                .y_labels(res.len())
                .y_label_formatter(&|v| crate::chart::row_label(&res, *v))
                .label_style(("sans-serif", 10))
                .x_desc("x")
                .y_desc("Re m")
                .draw()
                .map_err(plot_err)?;
            for r in rows.iter().filter(|r| r.code == *code && r.m_im == im) {
                let ri = res.iter().position(|&v| v == r.m_re).unwrap_or(0) as f64;
                let xi = xs.iter().position(|&v| v == r.x).unwrap_or(0);
                let (a, b) = edge(xi);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, ri - 0.45), (b, ri + 0.45)],
                        status_colour(r).filled(),
                    )))
                    .map_err(plot_err)?;
                if r.status == "timeout" {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(a, ri - 0.45), (b, ri + 0.45)],
                            RGBColor(120, 120, 120),
                        )))
                        .map_err(plot_err)?;
                }
            }
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
