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
    let data = glory_testkit::workspace_root().join("bench/stability");
    let out = glory(&[
        "chart",
        "stability",
        "--quick",
        "-o",
        png.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
    ]);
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

    // The codes' map: every code in every cell of the oracle, glory's engine within its bound in
    // each, every status one of the documented ones, an error exactly where a code answered.
    let (header, rows) = csv(&dir.join("stability-codes.csv"));
    assert_eq!(
        header,
        [
            "code", "x", "m_re", "m_im", "error", "quantity", "status", "message"
        ]
    );
    let (_, cells) = glory_cli::stability_codes::read_oracle(&data).unwrap();
    assert_eq!(
        rows.len(),
        glory_cli::stability_codes::CODES.len() * cells.len()
    );
    for r in &rows {
        assert!(
            ["ok", "nan", "refused", "crash", "timeout", "missing"].contains(&r[6].as_str()),
            "{r:?}"
        );
        assert_eq!(r[4].is_empty(), r[6] != "ok", "{r:?}");
        if r[0] == "glory" {
            assert_eq!(r[6], "ok", "{r:?}");
            let e: f64 = r[4].parse().unwrap();
            assert!(e <= glory_cli::stability_codes::ENGINE_TOLERANCE, "{r:?}");
        }
    }
    // The peers' known failures are on it: scattnlay's Qext at x = 1e-6 far off.
    assert!(rows.iter().any(|r| r[0] == "scattnlay"
        && r[1] == "0.000001"
        && r[4].parse::<f64>().is_ok_and(|e| e > 1.0)));
    decode_png(&dir.join("stability-codes.png"));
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
/// colour target of the one from the full table inside the rings (95th percentile of ΔE2000 before
/// clipping), and the table costs less. The measure can fail: three wavelengths are far off, and a
/// picture with no glory at all (Jendersie–d'Eon's HG + Draine blend) scores high inside the rings
/// where the whole picture's mean rates it low.
#[test]
fn scene_sized_table_is_within_the_colour_target_and_cheaper() {
    use glory_render::compare::{glory_delta_e, rings_gamma_deg};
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
    let gamma = rings_gamma_deg(10.0);
    let rings = |t: &glory_format::Table| {
        let img = render::render(&scene, &Droplets::from_table(t).unwrap(), &|_| {}).unwrap();
        let (p95, max, n) = glory_delta_e(&img, &img_f, &scene, gamma).unwrap();
        (p95, max, n, chart::delta_e(&img, &img_f).unwrap().0)
    };
    let (p95, max, n, mean) = rings(&ts);
    eprintln!(
        "scene-sized: rings p95 {p95:.3} max {max:.3} ({n} pixels); whole picture mean {mean:.3}"
    );
    assert!(n > 1000, "{n} pixels inside the rings");
    assert!(
        p95 <= picture::DEFAULT_DELTA_E_TARGET,
        "p95 ΔE2000 in the rings {p95} (max {max})"
    );
    // And the comparison can fail: a table of three wavelengths is far off.
    let mut coarse = plan.table.clone();
    coarse.wavelengths_nm = StrOr::Value(vec![450.0, 550.0, 650.0]);
    let tc = glory_request::build(&glory_request::prepare(&coarse).unwrap(), &|_| {}).unwrap();
    assert!(rings(&tc).0 > picture::DEFAULT_DELTA_E_TARGET);
    // No glory at all: high inside the rings, though the whole picture's mean is far lower.
    let jd = glory_optics::approx::build(
        glory_optics::approx::PhaseMethod::JendersieDEon,
        &ps.request,
        glory_optics::approx::Fallback::Refuse,
        &|_| {},
    )
    .unwrap();
    let (p95, _, _, mean) = rings(&glory_request::to_format(&ps, &jd.table));
    eprintln!("no glory: rings p95 {p95:.3}; whole picture mean {mean:.3}");
    assert!(p95 > 3.0 * picture::DEFAULT_DELTA_E_TARGET, "{p95}");
    assert!(p95 > 2.0 * mean, "{p95} vs {mean}");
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
