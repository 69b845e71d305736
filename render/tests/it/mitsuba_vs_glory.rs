//! The whole picture against Mitsuba 3: the `fog` preset's slab, sun and observer rendered by
//! Mitsuba's volumetric path tracer (`tests/it/mitsuba_scene.py`, `volpath` without a depth limit)
//! from glory's own Mitsuba export (glory-export's `tabphase` per wavelength, σt and albedo, loaded
//! from the Python module `mitsuba::to_python` writes), and by the reference renderer from the same
//! table. A code nobody here wrote, with a different method (Monte Carlo in 3D against adding–
//! doubling in a plane-parallel slab plus a closed-form first order and shadow), on the same scene.
//!
//! The sun has its disk in both: glory's uniform disk (the blurred phase function and the shadow's
//! penumbra), and in Mitsuba, whose `directional` emitter is a point, 16 directional emitters of
//! equal irradiance on an equal-area (sunflower) pattern over the 0.533° disk, the kind of pattern
//! glory's shadow uses. A point sun in both would do as well at this test's tolerance: the disk
//! changes glory's bins by at most 0.23 σ (0.004 of π L/E in the shadow, under 0.001 outside it;
//! printed as "point − disk" and asserted under 1 σ).
//!
//! Two views of the preset at 550 nm, each against 8 independent Mitsuba runs (seeds): the rings,
//! 48 × 36 pixels over 12° (0.25° pixels) at 256 samples per pixel, in annuli of γ (the angle from
//! the antisolar point) out to 8°, the shadow's pixels left out; and the shadow close up, 32 × 24
//! over 3.2° at 512, in two bins: the shadow (the pixels that the observer's shadow leaves with
//! less than 95 % of their light in glory's picture; at most 82 %, as the view ray runs along the
//! shadow's column, which ends 54 m behind the body, 15 m into the fog) and the rest. 6.6 M paths
//! in all; the whole test took 43 CPU s on the shared 2-core machine with the LLVM variant. Each
//! bin's Mitsuba mean has its standard error from the spread of the 8 seeds' bin means (Mitsuba's
//! estimate is heavy-tailed: next-event estimation weighs the sun by the forward-peaked phase
//! function, so a per-pixel σ would be unreliable; a bin mean over 10⁵–10⁶ paths is not). A bin
//! agrees when |glory − Mitsuba| ≤ 3σ + 3 % of Mitsuba (the 3 % for what glory approximates on
//! purpose: δ-M with 16 streams per hemisphere, within 1.6 % of CDISORT away from the antisolar
//! point and 3.5 % at it, and the export's `tabphase` interpolation, within 0.4 % of the table).
//! Measured: glory 3–8 % above Mitsuba in every bin, +0.3 to +2.9 σ, at most 0.70 of the allowance
//! (a heavy-tailed mean from few seeds more often falls below its expectation than above).
//!
//! The older two-stream fill (multiple scattering 57–77 % too low) is run through the same
//! comparison and must fail it in every bin: measured 5.7–18.6 σ below Mitsuba, at least 1.7 times
//! the allowance (the shadow bin, the noisiest).
//!
//! Needs a Python with mitsuba and numpy (`glory_testkit::python`): without it the test skips with
//! one line, and fails under `GLORY_REQUIRE_ALL=1`. Mitsuba's LLVM variant needs a libLLVM that
//! Dr.Jit supports (`DRJIT_LIBLLVM_PATH`, set by scripts/test.sh to Debian's libLLVM 19); without
//! one the script falls back to the scalar variant.

use glory_export::mitsuba::{self, Options};
use glory_render::light::Light;
use glory_render::picture::sphere_angles;
use glory_render::scene::{MultipleScattering, Scene};
use glory_render::{Droplets, Pinhole, presets};
use glory_request::{StrOr, TableSpec};
use serde_json::json;

/// A view of the scene: its camera, Mitsuba's samples, and the annuli of γ (degrees) its pixels
/// outside the shadow are binned in.
struct View {
    name: &'static str,
    width: usize,
    height: usize,
    fov_deg: f64,
    spp: usize,
    annuli: &'static [(f64, f64)],
    /// Whether the shadow's pixels are a bin (else they are left out).
    shadow: bool,
}

/// The rings, 0.25° pixels out to γ ≈ 7.5°; and the shadow close up, 0.1° pixels.
const VIEWS: [View; 2] = [
    View {
        name: "rings",
        width: 48,
        height: 36,
        fov_deg: 12.0,
        spp: 256,
        annuli: &[(0.0, 1.5), (1.5, 3.0), (3.0, 5.0), (5.0, 8.0)],
        shadow: false,
    },
    View {
        name: "shadow",
        width: 32,
        height: 24,
        fov_deg: 3.2,
        spp: 512,
        annuli: &[(0.0, 3.0)],
        shadow: true,
    },
];
/// Independent runs of Mitsuba per view; their spread gives its standard error.
const SEEDS: usize = 8;
/// Directional emitters over the sun's disk in Mitsuba.
const SUN_POINTS: usize = 16;
/// A pixel is in the shadow when the observer's shadow leaves it less than this share of its light.
const SHADOW_DIP: f64 = 0.95;
/// The allowance for glory's deliberate approximations, relative.
const BIAS: f64 = 0.03;

/// The `fog` preset's droplets over the whole sphere (the picture's ring angles at 0.05° from 150°,
/// 0.1–1° steps before), at 550 nm (and 560 nm, as a table needs two wavelengths to be a spectrum).
fn table() -> glory_format::Table {
    let mut angles: Vec<f64> = sphere_angles().into_iter().filter(|&a| a < 150.0).collect();
    angles.extend((0..=600).map(|k| 150.0 + 0.05 * k as f64));
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=10,veff=0.01".into()),
        wavelengths_nm: StrOr::Str("550,560".into()),
        angles_deg: StrOr::Value(angles),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(0.01),
        precision: None,
    };
    let p = glory_request::prepare(&spec).unwrap();
    glory_request::build(&p, &|_| {}).unwrap()
}

fn scene(v: &View) -> Scene {
    let mut s = presets::fog();
    s.camera.width = v.width;
    s.camera.height = v.height;
    s.camera.fov_deg = v.fov_deg;
    s
}

/// glory's π L/E at 550 nm per pixel, row-major from the top left, averaged over 4 × 4 points in
/// each pixel (Mitsuba's box filter).
fn picture(s: &Scene, d: &Droplets) -> Vec<f64> {
    let light = Light::new(s, d).unwrap();
    let cam = Pinhole::new(s);
    let mut spectrum = vec![0.0; d.wavelengths_nm.len()];
    let mut out = Vec::with_capacity(s.camera.width * s.camera.height);
    for y in 0..s.camera.height {
        for x in 0..s.camera.width {
            let mut acc = 0.0;
            for k in 0..16 {
                let (a, b) = ((k % 4) as f64, (k / 4) as f64);
                light.spectrum(
                    cam.ray(x as f64 + (a + 0.5) / 4.0, y as f64 + (b + 0.5) / 4.0),
                    &mut spectrum,
                );
                acc += spectrum[0] / 16.0;
            }
            out.push(acc);
        }
    }
    out
}

/// Per pixel its bin: 0 the shadow, k the k-th annulus outside it, or none.
fn bins(s: &Scene, view: &View, shadowed: &[f64], open: &[f64]) -> Vec<Option<usize>> {
    let cam = Pinhole::new(s);
    let anti = s.sun_direction().map(|x| -x);
    let w = s.camera.width;
    (0..shadowed.len())
        .map(|p| {
            if shadowed[p] < SHADOW_DIP * open[p] {
                return view.shadow.then_some(0);
            }
            let v = cam.ray((p % w) as f64 + 0.5, (p / w) as f64 + 0.5);
            let c = (v[0] * anti[0] + v[1] * anti[1] + v[2] * anti[2]).clamp(-1.0, 1.0);
            let gamma = c.acos().to_degrees();
            view.annuli
                .iter()
                .position(|&(lo, hi)| gamma >= lo && gamma < hi)
                .map(|k| k + 1)
        })
        .collect()
}

fn bin_means(values: &[f64], bin: &[Option<usize>], n_bins: usize) -> Vec<f64> {
    let mut sum = vec![0.0; n_bins];
    let mut n = vec![0usize; n_bins];
    for (v, b) in values.iter().zip(bin) {
        if let Some(b) = b {
            sum[*b] += v;
            n[*b] += 1;
        }
    }
    sum.iter()
        .zip(&n)
        .map(|(s, &n)| s / n.max(1) as f64)
        .collect()
}

fn bin_name(annuli: &[(f64, f64)], b: usize) -> String {
    if b == 0 {
        "shadow".into()
    } else {
        let (lo, hi) = annuli[b - 1];
        format!("γ {lo}–{hi}°")
    }
}

/// Of one view: the largest |glory − Mitsuba| over its allowance (3σ + BIAS), the smallest of the
/// same for the two-stream fill, printing each bin.
fn compare(
    v: &View,
    t: &glory_format::Table,
    d: &Droplets,
    python: &std::path::Path,
) -> (f64, f64) {
    let s = scene(v);
    let light = Light::new(&s, d).unwrap();
    // The export's σt = N ⟨C_ext⟩ with the number density the scene's visibility gives.
    let n_cm3 = light.beta[0] / (t.cext_um2[0] * 1e-6);
    let e = mitsuba::export(
        t,
        &Options {
            number_density_cm3: n_cm3,
            ..Options::default()
        },
    )
    .unwrap();
    let band = &e.bands[0];
    assert!((band.sigma_t / light.beta[0] - 1.0).abs() < 1e-12);
    eprintln!(
        "export: {} tabphase values, error at the table's angles in 1-179° {:.1e}; σt {:.5} /m, albedo {:.6}",
        band.values.len(),
        band.error_inside,
        band.sigma_t,
        band.albedo
    );

    // glory: the disk sun (the preset's), the point sun, no shadow (to find it), the old fill.
    let disk = picture(&s, d);
    let mut point_sun = s.clone();
    point_sun.sun.angular_diameter_deg = 0.0;
    let point = picture(&point_sun, d);
    let mut no_body = s.clone();
    no_body.observer.silhouette = None;
    let open = picture(&no_body, d);
    let mut old = s.clone();
    old.multiple_scattering = MultipleScattering::TwoStream;
    let two_stream = picture(&old, d);
    let bin = bins(&s, v, &disk, &open);
    let n_bins = v.annuli.len() + 1;
    let dip = disk
        .iter()
        .zip(&open)
        .map(|(a, b)| a / b)
        .fold(f64::INFINITY, f64::min);

    let dir = std::env::temp_dir().join(format!(
        "glory-mitsuba-vs-glory-{}-{}",
        std::process::id(),
        v.name
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let media = dir.join("media.py");
    std::fs::write(&media, mitsuba::to_python(&e)).unwrap();
    let band_id = format!("glory_{}nm", band.wavelength_nm);
    let sil = s.observer.silhouette.unwrap();
    let input = json!({
        "media": media, "bands": [band_id],
        "width": v.width, "height": v.height, "fov_deg": v.fov_deg, "spp": v.spp, "seeds": SEEDS,
        "sun_elevation_deg": s.sun.elevation_deg, "sun_azimuth_deg": s.sun.azimuth_deg,
        "sun_diameter_deg": s.sun.angular_diameter_deg, "sun_points": SUN_POINTS,
        "top_below_eye_m": s.fog.top_below_eye_m, "depth_m": s.fog.depth_m,
        "silhouette": {"width_m": sil.width_m, "height_m": sil.height_m,
                       "centre_below_eye_m": sil.centre_below_eye_m},
    });
    let script = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/it/mitsuba_scene.py"
    ));
    let run = glory_testkit::run_python_json(python, script, &input, &[]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(run.status, Some(0), "{}\n{}", run.stdout, run.stderr);
    let doc: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let seeds: Vec<Vec<f64>> = serde_json::from_value(doc["bands"][&band_id].clone()).unwrap();
    assert_eq!(seeds.len(), SEEDS);
    let per_seed: Vec<Vec<f64>> = seeds
        .iter()
        .map(|img| bin_means(img, &bin, n_bins))
        .collect();

    let g = bin_means(&disk, &bin, n_bins);
    let gp = bin_means(&point, &bin, n_bins);
    let g2 = bin_means(&two_stream, &bin, n_bins);
    let go = bin_means(&open, &bin, n_bins);
    eprintln!(
        "{}: Mitsuba {} ({SEEDS} seeds × {} spp, {}×{} over {}°, sun of {SUN_POINTS} points); \
         the shadow's deepest pixel keeps {dip:.3} of its light in glory",
        v.name, doc["variant"], v.spp, v.width, v.height, v.fov_deg
    );
    eprintln!(
        "bin          pixels  Mitsuba ± σ        glory   (Δ/σ)   no shadow  point − disk (/σ)   two-stream (Δ/σ)"
    );
    let mut worst_good = 0.0f64;
    let mut least_old = f64::INFINITY;
    for b in (if v.shadow { 0 } else { 1 })..n_bins {
        let n = bin.iter().filter(|x| **x == Some(b)).count();
        assert!(n >= 10, "{} has {n} pixels", bin_name(v.annuli, b));
        let m: Vec<f64> = per_seed.iter().map(|x| x[b]).collect();
        let mean = m.iter().sum::<f64>() / SEEDS as f64;
        let var = m.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (SEEDS - 1) as f64;
        let sigma = (var / SEEDS as f64).sqrt();
        let allowed = 3.0 * sigma + BIAS * mean;
        worst_good = worst_good.max((g[b] - mean).abs() / allowed);
        least_old = least_old.min((g2[b] - mean).abs() / allowed);
        eprintln!(
            "{:<12} {n:>6}  {mean:.4} ± {sigma:.4}   {:.4}  ({:+.1})   {:.4}     {:+.4} ({:+.2})      {:.4} ({:+.1})",
            bin_name(v.annuli, b),
            g[b],
            (g[b] - mean) / sigma,
            go[b],
            gp[b] - g[b],
            (gp[b] - g[b]) / sigma,
            g2[b],
            (g2[b] - mean) / sigma,
        );
        assert!(
            (gp[b] - g[b]).abs() < sigma,
            "the sun's disk changes glory's {} by more than the noise",
            bin_name(v.annuli, b)
        );
    }
    (worst_good, least_old)
}

#[test]
fn mitsuba_renders_the_fog_scene_from_the_export_as_glory_does_and_not_as_the_two_stream_fill() {
    let t = table();
    let d = Droplets::from_table(&t).unwrap();
    let Some(python) = glory_testkit::python(&["numpy", "mitsuba"]) else {
        return;
    };
    let (mut worst_good, mut least_old) = (0.0f64, f64::INFINITY);
    for v in &VIEWS {
        let (a, b) = compare(v, &t, &d, &python);
        worst_good = worst_good.max(a);
        least_old = least_old.min(b);
    }
    eprintln!(
        "glory uses {worst_good:.2} of the allowance (3σ + {BIAS}) at most; the two-stream fill at least {least_old:.2}"
    );
    assert!(
        worst_good <= 1.0,
        "glory off Mitsuba beyond the noise: {worst_good:.2} of the allowance"
    );
    assert!(
        least_old > 1.0,
        "the comparison does not tell the two-stream fill apart in every bin ({least_old:.2})"
    );
}
