//! The renderer against the physics: ring radii from the rendered image's radial profile against
//! the table's band-averaged, disk-blurred P11; their 1/r_eff scaling; neutrality of a spectrally
//! flat scene; the shadow's centre at the antisolar point; and the `glory render` command line.

use glory_render::colour::LUMA;
use glory_render::disk::BlurredPhase;
use glory_render::scene::{MultipleScattering, Silhouette, SunSpectrum};
use glory_render::{Droplets, Image, Scene, render};
use glory_request::{StrOr, TableSpec};

fn table(distribution: &str, wavelengths: &str, angles: &str) -> Droplets {
    let spec = TableSpec {
        distribution: StrOr::Str(distribution.into()),
        wavelengths_nm: StrOr::Str(wavelengths.into()),
        angles_deg: StrOr::Str(angles.into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(1e-2),
        precision: None,
    };
    let p = glory_request::prepare(&spec).unwrap();
    Droplets::from_table(&glory_request::build(&p, &|_| {}).unwrap()).unwrap()
}

/// A small square picture on the antisolar point, no shadow, the sun high enough that the slant of
/// the fog's top varies little across the frame.
fn ring_scene(fov_deg: f64, size: usize) -> Scene {
    let mut s = glory_render::presets::fog();
    s.sun.elevation_deg = 60.0;
    s.observer.silhouette = None;
    s.camera.fov_deg = fov_deg;
    s.camera.width = size;
    s.camera.height = size;
    s
}

fn lum(c: [f32; 3]) -> f64 {
    LUMA[0] * c[0] as f64 + LUMA[1] * c[1] as f64 + LUMA[2] * c[2] as f64
}

/// Azimuthally averaged luminance in bins of `bin_deg` of the angle from the image centre, the angle
/// of a pixel being atan(r / f) for a pinhole of focal length f = (W/2) / tan(fov/2).
fn radial_profile(img: &Image, fov_deg: f64, bin_deg: f64) -> Vec<f64> {
    let f = img.width as f64 / 2.0 / (fov_deg.to_radians() / 2.0).tan();
    let (cx, cy) = (img.width as f64 / 2.0, img.height as f64 / 2.0);
    let nb = (fov_deg / 2.0 / bin_deg) as usize; // the inscribed circle only
    let mut sum = vec![0.0; nb];
    let mut cnt = vec![0usize; nb];
    for y in 0..img.height {
        for x in 0..img.width {
            let r = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
            let b = ((r / f).atan().to_degrees() / bin_deg) as usize;
            if b < nb {
                sum[b] += lum(img.at(x, y));
                cnt[b] += 1;
            }
        }
    }
    sum.iter()
        .zip(&cnt)
        .map(|(s, &c)| s / c.max(1) as f64)
        .collect()
}

/// The first maximum after the first minimum of `v` sampled at `x0 + k·dx`, refined by a parabola.
fn first_ring(v: &[f64], x0: f64, dx: f64) -> f64 {
    let mut k = 1;
    while k + 1 < v.len() && !(v[k] <= v[k - 1] && v[k] <= v[k + 1]) {
        k += 1;
    }
    while k + 1 < v.len() && !(v[k] >= v[k - 1] && v[k] >= v[k + 1]) {
        k += 1;
    }
    assert!(k + 1 < v.len(), "no ring found in {v:?}");
    let (a, b, c) = (v[k - 1], v[k], v[k + 1]);
    let off = 0.5 * (a - c) / (a - 2.0 * b + c);
    x0 + (k as f64 + off) * dx
}

/// The Mie prediction: the first ring of Σ_λ w_λ ϖ_λ P̄(λ, γ), P̄ blurred by the sun's disk and w_λ the
/// luminance weight of each wavelength under the sunlight that reaches the fog.
fn predicted_ring(scene: &Scene, d: &Droplets, gamma_max: f64) -> f64 {
    let step = 0.005;
    let blurred = BlurredPhase::new(d, scene.sun.angular_diameter_deg, gamma_max, step).unwrap();
    let w = &d.wavelengths_nm;
    let sun = glory_render::light::sun_at_fog(scene, w).unwrap();
    let pipe = glory_optics::colour::SrgbPipeline::new(w, &sun).unwrap();
    let weights: Vec<f64> = (0..w.len())
        .map(|i| {
            let mut e = vec![0.0; w.len()];
            e[i] = sun[i];
            let c = pipe.linear_srgb(&e).unwrap();
            LUMA[0] * c.r + LUMA[1] * c.g + LUMA[2] * c.b
        })
        .collect();
    let prof: Vec<f64> = (0..blurred.n)
        .map(|k| {
            (0..w.len())
                .map(|i| weights[i] * d.ssa[i] * blurred.values[i * blurred.n + k])
                .sum()
        })
        .collect();
    first_ring(&prof, 0.0, step)
}

fn ring_radius_from_image(distribution: &str) -> (f64, f64) {
    let d = table(distribution, "500:600:6", "170:180:201");
    let fov = 12.0;
    let s = ring_scene(fov, 256);
    let img = render(&s, &d, &|_| {}).unwrap();
    let bin = 0.04;
    let measured = first_ring(&radial_profile(&img, fov, bin), bin / 2.0, bin);
    (measured, predicted_ring(&s, &d, 8.0))
}

#[test]
fn the_first_bright_ring_is_where_mie_puts_it() {
    let (measured, predicted) = ring_radius_from_image("gamma:reff_um=10,veff=0.005");
    eprintln!("first ring: image {measured:.4}°, Mie {predicted:.4}°");
    // About 2° for 10 µm drops at 550 nm (PHYSICS.md §3: 2.03° at 650 nm, period λ/2r).
    assert!(predicted > 1.3 && predicted < 2.6, "{predicted}");
    assert!(
        (measured / predicted - 1.0).abs() < 0.02,
        "{measured} vs {predicted}"
    );
}

#[test]
fn the_ring_radius_scales_as_one_over_the_effective_radius() {
    let (r8, p8) = ring_radius_from_image("gamma:reff_um=8,veff=0.005");
    let (r16, p16) = ring_radius_from_image("gamma:reff_um=16,veff=0.005");
    eprintln!(
        "8 µm: {r8:.4}° (Mie {p8:.4}°), 16 µm: {r16:.4}° (Mie {p16:.4}°), ratio {:.4}",
        r8 / r16
    );
    assert!((r8 / p8 - 1.0).abs() < 0.02 && (r16 / p16 - 1.0).abs() < 0.03);
    assert!((r8 / r16 / 2.0 - 1.0).abs() < 0.04, "ratio {}", r8 / r16);
}

#[test]
fn a_spectrally_flat_scene_is_neutral_grey() {
    let w: Vec<f64> = (0..41).map(|k| 380.0 + 10.0 * k as f64).collect();
    let a: Vec<f64> = (0..=100).map(|k| 160.0 + 0.2 * k as f64).collect();
    let d = Droplets::constant(&w, &a, 1.7, 400.0, 0.85);
    let mut s = glory_render::presets::fog();
    s.sun.spectrum = SunSpectrum::Flat;
    s.sun.elevation_deg = 40.0;
    s.camera.fov_deg = 16.0;
    s.camera.width = 96;
    s.camera.height = 72;
    s.fog.depth_m = 60.0; // thin: the per-wavelength path, transmitted light and all
    let img = render(&s, &d, &|_| {}).unwrap();
    let mut darkest = f64::INFINITY;
    for c in &img.pixels {
        let m = c.iter().cloned().fold(0.0f32, f32::max) as f64;
        darkest = darkest.min(lum(*c));
        for v in c {
            assert!(
                (*v as f64 - c[1] as f64).abs() <= 1e-3 * m.max(1e-6),
                "{c:?}"
            );
        }
    }
    // The shadow is there (and neutral too).
    assert!(darkest < 0.9 * lum(img.at(2, 2)), "{darkest}");
    // In 8-bit sRGB too.
    let bytes = glory_render::png::srgb_bytes(&img, Default::default(), Default::default());
    for p in bytes.chunks(3) {
        assert!((p[0] as i32 - p[1] as i32).abs() <= 1 && (p[2] as i32 - p[1] as i32).abs() <= 1);
    }
}

/// The centroid (x, y) of what the silhouette removes, the centre of the darkest pixel relative to
/// the unshadowed picture, in pixels, and the picture's size.
fn shadow_centroid(sil: Silhouette) -> ([f64; 2], [f64; 2], usize, usize) {
    let w: Vec<f64> = vec![450.0, 550.0, 650.0];
    let a: Vec<f64> = (0..=100).map(|k| 170.0 + 0.1 * k as f64).collect();
    let d = Droplets::constant(&w, &a, 1.0, 400.0, 0.85);
    let mut s = glory_render::presets::fog();
    s.sun.elevation_deg = 30.0;
    s.camera.fov_deg = 8.0;
    s.camera.width = 121;
    s.camera.height = 97;
    s.multiple_scattering = MultipleScattering::Off;
    s.exposure = glory_render::scene::Exposure::Fixed(1.0);
    s.observer.silhouette = None;
    let lit = render(&s, &d, &|_| {}).unwrap();
    s.observer.silhouette = Some(sil);
    let shaded = render(&s, &d, &|_| {}).unwrap();
    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
    let (mut darkest, mut at) = (f64::INFINITY, [0.0, 0.0]);
    for y in 0..lit.height {
        for x in 0..lit.width {
            let ratio = lum(shaded.at(x, y)) / lum(lit.at(x, y));
            if ratio < darkest {
                (darkest, at) = (ratio, [x as f64 + 0.5, y as f64 + 0.5]);
            }
            let def = (lum(lit.at(x, y)) - lum(shaded.at(x, y))).max(0.0);
            sx += def * (x as f64 + 0.5);
            sy += def * (y as f64 + 0.5);
            sw += def;
        }
    }
    assert!(sw > 0.0, "no shadow at all");
    ([sx / sw, sy / sw], at, lit.width, lit.height)
}

#[test]
fn the_shadow_of_the_eye_is_at_the_antisolar_point() {
    let head = Silhouette {
        width_m: 0.5,
        height_m: 1.8,
        centre_below_eye_m: 0.0,
        lying: false,
    };
    let (centroid, darkest, w, h) = shadow_centroid(head);
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    eprintln!("shadow: darkest {darkest:?}, centroid {centroid:?}, image centre ({cx}, {cy})");
    // The darkest point is the antisolar point. The centroid is there across the sun's plane; along
    // it the fog's top comes nearer below the centre, so the shadow is larger there (the paper's
    // "distortion of the projection surface") and the centroid sits a little lower.
    assert!((darkest[0] - cx).abs() < 1.0 && (darkest[1] - cy).abs() < 1.0);
    assert!((centroid[0] - cx).abs() < 0.1, "{centroid:?}");
    assert!(centroid[1] >= cy && centroid[1] < cy + 2.0, "{centroid:?}");
    // A body below the eye casts its shadow further below the antisolar point in the picture.
    let (body, _, _, _) = shadow_centroid(Silhouette::default());
    assert!(body[1] > centroid[1] + 1.0, "{body:?}");
}
