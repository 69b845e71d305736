//! Writes the input of `render/tests/it/mitsuba_fog.py` for the `fog` preset at 550 nm (a point
//! sun, the observer's silhouette, a table over the whole sphere: 0.1–1° steps to 150°, 0.05° from
//! there), with glory's own π L/E per pixel (averaged over 4 × 4 points in each pixel, as Mitsuba's
//! box filter does) under "glory". `bench/mitsuba/run.sh` runs it and Mitsuba and compares them.
//!
//! `cargo run --release -p glory-render --example mitsuba_input -- WIDTH HEIGHT > input.json`

use glory_render::light::Light;
use glory_render::scene::Density;
use glory_render::{Droplets, Pinhole, presets};
use glory_request::{StrOr, TableSpec};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("WIDTH HEIGHT"))
        .collect();
    let (w, h) = (
        args.first().copied().unwrap_or(48),
        args.get(1).copied().unwrap_or(36),
    );
    let mut angles: Vec<f64> = glory_render::picture::sphere_angles()
        .into_iter()
        .filter(|&a| a < 150.0)
        .collect();
    angles.extend((0..=600).map(|k| 150.0 + 0.05 * k as f64));
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=10,veff=0.01".into()),
        wavelengths_nm: StrOr::Str("550,560".into()),
        angles_deg: StrOr::Value(angles),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(0.03),
        precision: None,
    };
    let p = glory_request::prepare(&spec).expect("a valid table");
    let d = Droplets::from_table(&glory_request::build(&p, &|_| {}).expect("the table"))
        .expect("droplets");
    let mut s = presets::fog();
    s.sun.angular_diameter_deg = 0.0;
    s.camera.width = w;
    s.camera.height = h;
    let light = Light::new(&s, &d).expect("the light");
    let cam = Pinhole::new(&s);
    let mut spectrum = vec![0.0; 2];
    let mut glory = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let mut acc = 0.0;
            for (a, b) in (0..16).map(|k| (k % 4, k / 4)) {
                let v = cam.ray(
                    x as f64 + (a as f64 + 0.5) / 4.0,
                    y as f64 + (b as f64 + 0.5) / 4.0,
                );
                light.spectrum(v, &mut spectrum);
                acc += spectrum[0] / 16.0;
            }
            glory.push(acc);
        }
    }
    let na = d.angles_deg.len();
    let Density::VisibilityM(_) = s.fog.density else {
        unreachable!("the fog preset gives a visibility")
    };
    let sil = s
        .observer
        .silhouette
        .expect("the fog preset has an observer");
    let doc = serde_json::json!({
        "width": w, "height": h, "fov_deg": s.camera.fov_deg,
        "sun_elevation_deg": s.sun.elevation_deg, "sun_azimuth_deg": s.sun.azimuth_deg,
        "top_below_eye_m": s.fog.top_below_eye_m, "depth_m": s.fog.depth_m,
        "beta_per_m": light.beta[0], "ssa": d.ssa[0],
        "angles_deg": d.angles_deg, "p11": &d.p11[..na],
        "silhouette": {"width_m": sil.width_m, "height_m": sil.height_m,
                       "centre_below_eye_m": sil.centre_below_eye_m},
        "glory": glory,
    });
    println!("{doc}");
}
