//! The renderer's colour path (spectrum relative to the white → its 3 × N matrix → linear sRGB →
//! 16-bit encoded sRGB) against colour-science, through `tests/colour_science.py`: blackbodies, the
//! solar spectrum, narrow bands, equal energy and a glory-like ringing spectrum, on the 10 nm and 5 nm
//! grids the renderer uses, under the whites it uses (the reddened sunlight at the fog, for the ASTM
//! G173 sun and the paper's 5700 K blackbody). CIEDE2000 under 0.5 for each.
//!
//! The Python check needs colour-science (`glory_testkit::python`: the test venv, or
//! `GLORY_PYTHON`); without it the test skips with one line, and fails under `GLORY_REQUIRE_ALL=1`.

use glory_optics::solar::SolarSpectrum;
use glory_render::colour::{LUMA, ToRgb};
use glory_render::light::{paper_blackbody, sun_at_fog};
use glory_render::png::{BitDepth, Tone, srgb_bytes};
use glory_render::{Image, Scene};
use serde_json::json;

/// Planck's law up to a constant (c₂ = 1.438776877e-2 m K, CODATA 2018), λ in nm.
fn planck(lambda_nm: f64, t_k: f64) -> f64 {
    let l = lambda_nm * 1e-9;
    1.0 / (l.powi(5) * (1.438_776_877e-2 / (l * t_k)).exp_m1()) * 1e-30
}

fn case(name: &str, grid: &[f64], scene: &Scene) -> serde_json::Value {
    let white = sun_at_fog(scene, grid).unwrap();
    let m = ToRgb::new(grid, &white).unwrap();
    let etr = SolarSpectrum::AstmG173Etr.sample(grid).unwrap();
    let band = |c: f64, s: f64| -> Vec<f64> {
        grid.iter()
            .map(|l| (-0.5 * ((l - c) / s).powi(2)).exp())
            .collect()
    };
    let mut spectra: Vec<(String, Vec<f64>)> = vec![
        ("white".into(), white.clone()),
        ("equal-energy".into(), vec![1.0; grid.len()]),
        ("astm-g173-etr".into(), etr),
    ];
    for t in [2500.0, 5700.0, 6504.0, 12000.0] {
        spectra.push((
            format!("blackbody-{t}K"),
            grid.iter().map(|&l| planck(l, t)).collect(),
        ));
    }
    for (c, s) in [(450.0, 12.0), (530.0, 12.0), (580.0, 25.0), (620.0, 12.0)] {
        spectra.push((format!("band-{c}nm-sigma{s}"), band(c, s)));
    }
    // The white modulated as a glory's spectrum is: rings of period ~ 2r/λ in γ give a cosine in
    // 1/λ at a fixed angle.
    spectra.push((
        "glory-like".into(),
        grid.iter()
            .zip(&white)
            .map(|(l, w)| w * (1.0 + 0.6 * (2.0 * std::f64::consts::PI * 1.0e4 / l).cos()))
            .collect(),
    ));
    let mut out = Vec::new();
    let mut pixels = Vec::new();
    let mut scaled = Vec::new();
    for (name, s) in spectra {
        let rel: Vec<f64> = s.iter().zip(&white).map(|(a, w)| a / w).collect();
        let c = m.rgb(&rel);
        let y = LUMA[0] * c[0] + LUMA[1] * c[1] + LUMA[2] * c[2];
        // Scaled to Y = 0.4, a mid-grey-ish level that leaves room inside the gamut.
        let k = 0.4 / y;
        let lin = c.map(|v| v * k);
        pixels.push(lin.map(|v| v as f32));
        scaled.push((name, s.iter().map(|v| v * k).collect::<Vec<_>>(), lin));
    }
    let img = Image {
        width: pixels.len(),
        height: 1,
        pixels,
        exposure_scale: 1.0,
    };
    let bytes = srgb_bytes(&img, BitDepth::Sixteen, Tone::Clip);
    for (i, (name, values, lin)) in scaled.into_iter().enumerate() {
        let enc: Vec<f64> = (0..3)
            .map(|c| {
                let j = 2 * (3 * i + c);
                u16::from_be_bytes([bytes[j], bytes[j + 1]]) as f64 / 65535.0
            })
            .collect();
        out.push(json!({"name": name, "values": values, "linear": lin, "encoded": enc}));
    }
    json!({"name": name, "grid_nm": grid, "white": white, "spectra": out})
}

#[test]
fn the_renderers_colours_agree_with_colour_science() {
    let grid10: Vec<f64> = (0..41).map(|k| 380.0 + 10.0 * k as f64).collect();
    let grid5: Vec<f64> = (0..81).map(|k| 380.0 + 5.0 * k as f64).collect();
    let etr_sun = glory_render::presets::fog();
    let mut bb_sun = glory_render::presets::fog();
    bb_sun.sun.spectrum = paper_blackbody();
    bb_sun.sun.elevation_deg = 5.0;
    let doc = json!({"cases": [
        case("etr-15deg-10nm", &grid10, &etr_sun),
        case("etr-15deg-5nm", &grid5, &etr_sun),
        case("blackbody-5deg-10nm", &grid10, &bb_sun),
    ]});
    let Some(python) = glory_testkit::python(&["colour", "numpy"]) else {
        return;
    };
    let script = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/it/colour_science.py"
    ));
    let run = glory_testkit::run_python_json(&python, script, &doc, &[]);
    eprintln!("{}", run.stdout);
    assert_eq!(
        run.status,
        Some(0),
        "colour-science disagrees with the renderer:\n{}\n{}",
        run.stdout,
        run.stderr
    );
}
