//! The renderer's multiply scattered light against CDISORT (nanodisort's bindings,
//! `tests/it/disort_reference.py`: 32 streams, the table's phase function as Legendre moments, δ-M,
//! Nakajima–Tanaka correction) for the `fog` preset's droplets, per wavelength, over optical depths
//! 0.5–30, sun elevations 5–60° and view directions to the corners of the 40° field; and the slab's
//! reflected flux. The radiance compared is the total π L/E of each, a point sun in both, no
//! shadow; DISORT's intensity-corrected first order is re-evaluated with the table's own P11 instead
//! of the Legendre sum of the moments it was given (`disort_reference.py`), as if it had been given
//! them all. The older two-stream fill (with the first order alone) is run through the same
//! comparison and must fail it.
//!
//! Needs a Python with nanodisort (`glory_testkit::python`): without it the test skips with one
//! line, and fails under `GLORY_REQUIRE_ALL=1`.

use glory_render::light::{Light, Ray, phase_moments};
use glory_render::picture::{sphere_angles, sphere_table};
use glory_render::scene::{Density, MultipleScattering};
use glory_render::{Droplets, Pinhole, presets};
use glory_request::{StrOr, TableSpec};
use serde_json::json;

fn table(wavelengths: &str, angles: Vec<f64>, tolerance: f64) -> Droplets {
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=10,veff=0.01".into()),
        wavelengths_nm: StrOr::Str(wavelengths.into()),
        angles_deg: StrOr::Value(angles),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(tolerance),
        precision: None,
    };
    let p = glory_request::prepare(&spec).unwrap();
    Droplets::from_table(&glory_request::build(&p, &|_| {}).unwrap()).unwrap()
}

/// What a picture of the `fog` preset's droplets gets: the ring slice (here 150–180° at 0.05°,
/// tolerance 0.03) with its whole-sphere moments from the picture's coarse sphere table
/// (`picture::sphere_table`); and, for DISORT, the same droplets over the whole sphere at
/// tolerance 0.01 (0.1° steps near forward, 0.05° from 150°), at the three wavelengths.
fn fog_droplets() -> (Droplets, Droplets) {
    let slice: Vec<f64> = (0..=600).map(|k| 150.0 + 0.05 * k as f64).collect();
    let coarse = {
        let p = glory_request::prepare(&sphere_table("gamma:reff_um=10,veff=0.01")).unwrap();
        Droplets::from_table(&glory_request::build(&p, &|_| {}).unwrap()).unwrap()
    };
    let mine = table("450,550,650", slice.clone(), 0.03)
        .with_sphere(&coarse)
        .unwrap();
    let mut full: Vec<f64> = sphere_angles().into_iter().filter(|&a| a < 150.0).collect();
    full.extend(slice);
    (mine, table("450,550,650", full, 0.01))
}

struct Case {
    tau: f64,
    elevation: f64,
    light: Light,
    /// (μ_v, φ, the renderer's π L/E per wavelength, γ) per view.
    views: Vec<(f64, f64, Vec<f64>, f64)>,
}

fn cases(d: &Droplets, fill: MultipleScattering) -> Vec<Case> {
    let mut out = Vec::new();
    for tau in [0.5, 3.9, 30.0] {
        for elevation in [5.0, 15.0, 60.0] {
            let mut s = presets::fog();
            s.sun.elevation_deg = elevation;
            s.sun.angular_diameter_deg = 0.0;
            s.observer.silhouette = None;
            s.multiple_scattering = fill;
            s.camera.width = 64;
            s.camera.height = 48;
            s.fog.depth_m = 400.0;
            // τ = 3.912 D / V at 550 nm.
            s.fog.density = Density::VisibilityM(3.912 * 400.0 / tau);
            let light = Light::new(&s, d).unwrap();
            let cam = Pinhole::new(&s);
            let mut views = Vec::new();
            for (x, y) in [
                (0.5, 0.5),
                (32.0, 0.5),
                (63.5, 0.5),
                (0.5, 24.0),
                (32.0, 24.0),
                (63.5, 24.0),
                (0.5, 47.5),
                (32.0, 47.5),
                (63.5, 47.5),
            ] {
                let v = cam.ray(x, y);
                if let Ray::Fog {
                    mu_v,
                    phi_deg,
                    gamma_deg,
                    ..
                } = light.ray(v)
                {
                    // Grazing views (within 2° of the fog's top) are the sky's edge.
                    if mu_v < 2f64.to_radians().sin() {
                        continue;
                    }
                    let mut spectrum = vec![0.0; d.wavelengths_nm.len()];
                    light.spectrum(v, &mut spectrum);
                    views.push((mu_v, phi_deg, spectrum, gamma_deg));
                }
            }
            out.push(Case {
                tau,
                elevation,
                light,
                views,
            });
        }
    }
    out
}

/// Largest relative errors (radiance away from the antisolar point, radiance at it, flux) of a
/// fill from the droplets `d` against DISORT given the phase function of `reference`, printing
/// each case. The antisolar point is where the observer's shadow falls in a picture.
fn compare(
    d: &Droplets,
    reference: &Droplets,
    fill: MultipleScattering,
    python: &std::path::Path,
) -> (f64, f64, f64) {
    let cs = cases(d, fill);
    let moments = phase_moments(reference, 64).unwrap();
    let nw = d.wavelengths_nm.len();
    let na = d.angles_deg.len();
    let mut req = Vec::new();
    for c in &cs {
        for (i, chi) in moments.iter().enumerate() {
            req.push(json!({
                "tau": c.light.beta[i] * 400.0,
                "ssa": d.ssa[i],
                "moments": chi,
                "mu0": c.elevation.to_radians().sin(),
                "views": c.views.iter().map(|(m, p, _, _)| [*m, *p]).collect::<Vec<_>>(),
                "angles_deg": d.angles_deg,
                "p11": &d.p11[i * na..(i + 1) * na],
            }));
        }
    }
    let script = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/it/disort_reference.py"
    ));
    let run =
        glory_testkit::run_python_json(python, script, &json!({"nstr": 32, "cases": req}), &[]);
    assert_eq!(run.status, Some(0), "{}\n{}", run.stdout, run.stderr);
    let doc: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let res = doc["cases"].as_array().unwrap();
    let (mut worst, mut centre, mut worst_flux) = (0.0f64, 0.0f64, 0.0f64);
    for (ci, c) in cs.iter().enumerate() {
        for i in 0..nw {
            let r = &res[ci * nw + i];
            let total: Vec<f64> = serde_json::from_value(r["total"].clone()).unwrap();
            let flux = r["flux"].as_f64().unwrap();
            let mut line = format!(
                "{fill:?} τ550 {:>4} sun {:>2}° λ {:>3}: flux {:.4} vs DISORT {:.4}; πL/E",
                c.tau, c.elevation, d.wavelengths_nm[i], c.light.multiple.flux[i], flux
            );
            worst_flux = worst_flux.max((c.light.multiple.flux[i] / flux - 1.0).abs());
            for (k, (_, _, spectrum, gamma)) in c.views.iter().enumerate() {
                let (mine, theirs) = (spectrum[i], total[k]);
                let e = (mine / theirs - 1.0).abs();
                if *gamma < 1.0 {
                    centre = centre.max(e);
                } else {
                    worst = worst.max(e);
                }
                line += &format!(" {mine:.4}/{theirs:.4}");
            }
            eprintln!("{line}");
        }
    }
    eprintln!(
        "{fill:?}: worst radiance error {worst:.4} (at the antisolar point {centre:.4}), \
         worst flux error {worst_flux:.4}"
    );
    (worst, centre, worst_flux)
}

#[test]
fn the_multiply_scattered_light_matches_disort_per_wavelength_and_the_two_stream_fill_does_not() {
    let Some(python) = glory_testkit::python(&["nanodisort", "numpy"]) else {
        return;
    };
    let (d, reference) = fog_droplets();
    let (radiance, centre, flux) =
        compare(&d, &reference, MultipleScattering::AddingDoubling, &python);
    assert!(radiance < 0.03, "radiance off DISORT by {radiance}");
    // At the antisolar point the forward peak's second glory is largest, and the share δ-M gives
    // it depends on the number of streams (16 here, 32 in DISORT): 3.5 % (0.0 % against DISORT at
    // 16 streams).
    assert!(
        centre < 0.05,
        "radiance at the antisolar point off DISORT by {centre}"
    );
    assert!(flux < 0.01, "reflected flux off DISORT by {flux}");
    let (old, _, old_flux) = compare(&d, &reference, MultipleScattering::TwoStream, &python);
    assert!(old > 0.3 && old_flux > 0.1, "{old} {old_flux}");
}
