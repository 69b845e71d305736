//! `glory chart … --quick` into a temporary folder: the CSVs have the contract's columns and one row
//! per table built (per grid cell), every number finite, and the PNGs decode. Plus the scene-sized
//! table against the full one: within the colour target, and cheaper.

use crate::glory;
use std::path::PathBuf;

use glory_cli::chart;
use glory_render::picture::{self, PictureSpec};
use glory_render::{self as render, Droplets};
use glory_request::{StrOr, TableSpec};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glory-chart-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn decode_png(path: &std::path::Path) -> (u32, u32) {
    let f = std::fs::File::open(path).unwrap();
    let mut r = png::Decoder::new(f).read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    // Not a blank image: more than a handful of distinct colours.
    let mut seen = std::collections::HashSet::new();
    for px in buf[..info.buffer_size()].chunks(3) {
        seen.insert(px.to_vec());
    }
    assert!(seen.len() > 5, "{} colours", seen.len());
    (info.width, info.height)
}

fn csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    (header, rows)
}

/// Whether `glory chart` has a font for its text (skips the test with one line otherwise).
fn have_font() -> bool {
    glory_testkit::program(
        "GLORY_CHART_FONT",
        &glory_cli::plot_font::FONT_PATHS,
        "scripts/test.sh installs fonts-dejavu-core",
    )
    .is_some()
}

#[test]
fn speed_accuracy_quick_writes_its_csv_and_png() {
    if !have_font() {
        return;
    }
    let dir = tmp("speed");
    let png = dir.join("speed-accuracy.png");
    let out = glory(&[
        "chart",
        "speed-accuracy",
        "--quick",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = csv(&dir.join("speed-accuracy.csv"));
    assert_eq!(
        header[..5],
        ["method", "setting", "seconds", "p11_error", "delta_e2000"]
    );
    // The reference, every method of the chart, and the scene-sized table: one row each.
    assert_eq!(rows.len(), chart::speed_methods(true).len() + 2);
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        for v in &r[2..5] {
            let v: f64 = v.parse().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{r:?}");
        }
    }
    let method = |name: &str| rows.iter().find(|r| r[0] == name).unwrap();
    let num = |r: &Vec<String>, i: usize| r[i].parse::<f64>().unwrap();
    // The reference has no error; HG has a large one in the glory region; f32 a tiny one.
    assert_eq!(num(&rows[0], 3), 0.0);
    assert!(num(method("henyey-greenstein"), 3) > 0.3);
    // f32 storage changes the error of the exact table it rounds by less than 1e-5.
    assert!((num(method("exact-f32"), 3) - num(&rows[1], 3)).abs() < 1e-5);
    assert!(method("scene-sized")[1].contains("wavelengths="));
    let (w, h) = decode_png(&png);
    assert!(w >= 800 && h >= 400, "{w}×{h}");
}

#[test]
fn stability_quick_writes_its_csv_and_png() {
    if !have_font() {
        return;
    }
    let dir = tmp("stability");
    let png = dir.join("stability.png");
    let out = glory(&["chart", "stability", "--quick", "-o", png.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = csv(&dir.join("stability.csv"));
    assert_eq!(header, ["method", "x", "m_re", "m_im", "error", "status"]);
    let (xs, res, ims) = chart::stability_grid(true);
    assert_eq!(
        rows.len(),
        chart::stability_methods().len() * xs.len() * res.len() * ims.len()
    );
    for r in &rows {
        assert!(
            ["ok", "above-tolerance", "refused", "nan", "error"].contains(&r[5].as_str()),
            "{r:?}"
        );
        assert_eq!(
            r[4].is_empty(),
            r[5] == "refused" || r[5] == "error",
            "{r:?}"
        );
        assert_ne!(r[5], "nan", "{r:?}");
    }
    // The van de Hulst form is refused below its smallest x and for Re m = 1.6.
    let vdh: Vec<_> = rows.iter().filter(|r| r[0] == "van-de-hulst").collect();
    assert!(
        vdh.iter()
            .filter(|r| r[1] == "5" || r[2] == "1.6" || r[3] != "0")
            .all(|r| r[5] == "refused")
    );
    assert!(vdh.iter().any(|r| r[5] == "ok"));
    decode_png(&png);
}

#[test]
fn chart_errors_are_one_line_and_exit_2() {
    let out = glory(&[
        "chart",
        "speed-accuracy",
        "--quick",
        "-o",
        "/proc/nonexistent/x.png",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.lines().last().unwrap().starts_with("glory: "), "{err}");
}

/// The picture from the scene-sized table (what `glory render` builds by default) is within the
/// colour target of the one from the full table, and the table costs less.
#[test]
fn scene_sized_table_is_within_the_colour_target_and_cheaper() {
    let spec = PictureSpec {
        width: Some(96),
        height: Some(72),
        fov_deg: Some(16.0),
        ..PictureSpec::default()
    };
    let plan = picture::plan(&spec).unwrap();
    let full = TableSpec {
        distribution: StrOr::Str(plan.preset.distribution.into()),
        wavelengths_nm: StrOr::Str(picture::DEFAULT_WAVELENGTHS_NM.into()),
        angles_deg: StrOr::Value(picture::angles_for(&plan.scene)),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(picture::DEFAULT_TOLERANCE),
        precision: None,
    };
    let (pf, ps) = (
        glory_request::prepare(&full).unwrap(),
        glory_request::prepare(&plan.table).unwrap(),
    );
    assert!(
        ps.estimate.core_seconds < 0.6 * pf.estimate.core_seconds,
        "scene-sized {} s vs full {} s",
        ps.estimate.core_seconds,
        pf.estimate.core_seconds
    );
    let (tf, ts) = (
        glory_request::build(&pf, &|_| {}).unwrap(),
        glory_request::build(&ps, &|_| {}).unwrap(),
    );
    let img_f = render::render(&plan.scene, &Droplets::from_table(&tf).unwrap(), &|_| {}).unwrap();
    let mut scene = plan.scene.clone();
    scene.exposure = render::scene::Exposure::Fixed(img_f.exposure_scale);
    let img_s = render::render(&scene, &Droplets::from_table(&ts).unwrap(), &|_| {}).unwrap();
    let (mean, p95) = chart::delta_e(&img_s, &img_f).unwrap();
    assert!(
        mean <= picture::DEFAULT_DELTA_E_TARGET,
        "mean ΔE2000 {mean} (p95 {p95})"
    );
    // And the comparison can fail: a table of three wavelengths is far off.
    let mut coarse = plan.table.clone();
    coarse.wavelengths_nm = StrOr::Value(vec![450.0, 550.0, 650.0]);
    let tc = glory_request::build(&glory_request::prepare(&coarse).unwrap(), &|_| {}).unwrap();
    let img_c = render::render(&scene, &Droplets::from_table(&tc).unwrap(), &|_| {}).unwrap();
    assert!(chart::delta_e(&img_c, &img_f).unwrap().0 > picture::DEFAULT_DELTA_E_TARGET);
}

/// `glory chart growth` draws the CSV beside its PNG (as `bench/growth/run.sh` writes it) and
/// leaves the CSV as it was; the fitted exponent of a cubic cost is 3.
#[test]
fn growth_draws_the_csv_beside_it() {
    let rows: Vec<String> = [2.0f64, 10.0, 20.0, 50.0]
        .iter()
        .flat_map(|&r| {
            [
                format!("glory,{r},0.1,601,1e-3,{},1,1,1,1,1,NaN", 1e-3 * r.powi(3)),
                format!("scatrs,{r},0.1,1801,1e-5,{},1,,,,,", 2e-3 * r.powi(3)),
            ]
        })
        .collect();
    let text = format!(
        "code,r_eff_um,v_eff,angles,tolerance,cpu_s,wall_s,radii,terms,work,error_estimate,true_error\n{}\n",
        rows.join("\n")
    );
    let parsed = chart::read_growth_csv(&text).unwrap();
    assert_eq!(parsed.len(), 8);
    let glory_rows: Vec<&chart::GrowthRow> = parsed.iter().filter(|r| r.code == "glory").collect();
    let e = chart::growth_exponent(&glory_rows, 10.0, 50.0).unwrap();
    assert!((e - 3.0).abs() < 1e-9, "exponent {e}");
    assert!(chart::read_growth_csv("code,r_eff_um\nglory,2\n").is_err());
    if !have_font() {
        return;
    }
    let dir = tmp("growth");
    let png = dir.join("builder-growth.png");
    std::fs::write(chart::csv_path(&png), &text).unwrap();
    let out = glory(&["chart", "growth", "-o", png.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    decode_png(&png);
    assert_eq!(
        std::fs::read_to_string(chart::csv_path(&png)).unwrap(),
        text
    );
}
