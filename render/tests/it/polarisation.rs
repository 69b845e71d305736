//! The camera's polariser against the formula it implements, computed from the table itself:
//! single scattering through a polariser at ψ passes `½ P11 [1 − DoLP cos 2(φ − ψ)]`, φ the
//! pixel's scattering plane; the sign of DoLP (−P12/P11, positive perpendicular to the scattering
//! plane) end to end on small spheres at 97° from the sun; the two crossed polarisers adding up to
//! the unpolarised picture; and the glory's azimuthal pattern.

use glory_render::picture::{self, PictureSpec};
use glory_render::scene::{MultipleScattering, Vec3};
use glory_render::{Droplets, Pinhole, PreparedScene, Scene, render};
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

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalise(v: Vec3) -> Vec3 {
    let n = dot(v, v).sqrt();
    v.map(|x| x / n)
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The picture's horizontal and vertical (right, up) for a camera looking along `f` (level, no roll).
fn camera_axes(f: Vec3) -> (Vec3, Vec3) {
    let r = normalise([f[1], -f[0], 0.0]);
    (r, cross(r, f))
}

/// cos 2(φ − ψ) for the pixel (`px`, `py`) of a camera on the antisolar point: the scattering
/// plane of every pixel is the radial line from the picture's centre (great circles through the
/// centre of a gnomonic projection are straight lines through it).
fn cos_2alpha(scene: &Scene, px: f64, py: f64, psi_deg: f64) -> f64 {
    let (cx, cy) = (
        scene.camera.width as f64 / 2.0,
        scene.camera.height as f64 / 2.0,
    );
    let phi = (-(py - cy)).atan2(px - cx);
    (2.0 * (phi - psi_deg.to_radians())).cos()
}

/// A point sun on deep fog, no shadow, single scattering only.
fn single_scene(fov_deg: f64, psi: Option<f64>) -> Scene {
    let mut s = glory_render::presets::fog();
    s.sun.angular_diameter_deg = 0.0;
    s.observer.silhouette = None;
    s.fog.depth_m = f64::INFINITY;
    s.multiple_scattering = MultipleScattering::Off;
    s.camera.fov_deg = fov_deg;
    s.camera.width = 48;
    s.camera.height = 36;
    s.camera.polariser_deg = psi;
    s
}

/// Per wavelength and per pixel, the renderer's radiance through the polariser is
/// `ϖ/4 · ½ [P11(θ) − (−P12)(θ) cos 2α] / k` from the table: its P11 and −P12 = DoLP · P11 at the
/// tabulated angles, interpolated linearly in θ (the table's angles are the renderer's 0.02° grid,
/// so both interpolate alike), to 1e-9, with φ the pixel's azimuth about the picture's centre.
#[test]
fn the_polarised_radiance_is_the_tables_formula() {
    let d = table("mono:r_um=5", "450,550,650", "160:180:1001");
    let na = d.angles_deg.len();
    for psi in [0.0, 30.0, 90.0, 135.0] {
        let s = single_scene(20.0, Some(psi));
        let p = PreparedScene::new(&s, &d).unwrap();
        let cam = Pinhole::new(&s);
        let (mut out, mut scratch) = (vec![0.0; 3], vec![0.0; 3]);
        let (mut worst, mut checked) = (0.0f64, 0);
        let sun = s.sun_direction();
        for (px, py) in [
            (30.5, 18.0),
            (24.0, 10.5),
            (5.5, 33.5),
            (40.0, 25.0),
            (20.5, 20.5),
        ] {
            let v = cam.ray(px, py);
            p.spectrum(v, &mut out, &mut scratch);
            let theta = theta_of(v, sun);
            let k = 1.0 + (-v[2]) / sun[2];
            let c2a = cos_2alpha(&s, px, py, psi);
            for (i, got) in out.iter().enumerate() {
                let row = i * na..(i + 1) * na;
                let p11 = interp(&d.angles_deg, &d.p11[row.clone()], theta);
                let minus_p12: Vec<f64> = d.p11[row.clone()]
                    .iter()
                    .zip(&d.dolp[row])
                    .map(|(p, q)| p * q)
                    .collect();
                let q = interp(&d.angles_deg, &minus_p12, theta);
                let want = d.ssa[i] / 4.0 * 0.5 * (p11 - q * c2a) / k;
                worst = worst.max((got - want).abs() / want);
                checked += 1;
            }
        }
        assert_eq!(checked, 15);
        assert!(worst < 1e-9, "ψ = {psi}: relative error {worst}");
    }
}

fn theta_of(v: Vec3, sun: Vec3) -> f64 {
    // θ between the sunlight (travelling along −ŝ) and the ray to the eye (along −v̂): cos θ = ŝ·v̂.
    dot(sun, v).clamp(-1.0, 1.0).acos().to_degrees()
}

fn interp(x: &[f64], y: &[f64], x0: f64) -> f64 {
    let k = x.partition_point(|&v| v <= x0).clamp(1, x.len() - 1);
    let w = (x0 - x[k - 1]) / (x[k] - x[k - 1]);
    y[k - 1] + w * (y[k] - y[k - 1])
}

/// Crossed polarisers add up to the unpolarised picture at every pixel (shadow, multiple scattering
/// and the sun's disk included): `I(ψ) + I(ψ + 90°) = I`. And a polariser along a pixel's
/// scattering plane dims the ring where the table's DoLP is positive, across it brightens it.
#[test]
fn crossed_polarisers_add_up_and_the_glory_has_its_azimuthal_pattern() {
    let d = table("gamma:reff_um=8,veff=0.01", "450,550,650", "160:180:1001");
    let mut s = glory_render::presets::fog();
    s.camera.fov_deg = 24.0;
    s.camera.width = 48;
    s.camera.height = 48;
    s.exposure = glory_render::scene::Exposure::Fixed(1.0);
    let plain = render(&s, &d, &|_| {}).unwrap();
    let with = |psi: f64| {
        let mut t = s.clone();
        t.camera.polariser_deg = Some(psi);
        render(&t, &d, &|_| {}).unwrap()
    };
    let (a, b) = (with(20.0), with(110.0));
    let mut worst = 0.0f64;
    for ((p, q), r) in a.pixels.iter().zip(&b.pixels).zip(&plain.pixels) {
        for c in 0..3 {
            let e = ((p[c] + q[c]) as f64 - r[c] as f64).abs() / (r[c] as f64).max(1e-6);
            worst = worst.max(e);
        }
    }
    assert!(worst < 1e-5, "I(ψ) + I(ψ + 90°) vs I: {worst}");
    // The pattern: pixels at the same γ on the horizontal (φ = 0) and vertical (φ = 90°) lines
    // through the centre, behind a horizontal polariser, differ as 1 − D against 1 + D.
    let h = with(0.0);
    let green = |img: &glory_render::Image, x: usize, y: usize| img.at(x, y)[1] as f64;
    let mut differ = 0;
    for off in 4..22 {
        let (right, up) = (green(&h, 24 + off, 24), green(&h, 24, 24 - off));
        let (r0, u0) = (green(&plain, 24 + off, 24), green(&plain, 24, 24 - off));
        // Relative to the unpolarised pixel: ½(1 − D c) on one line, ½(1 + D c) on the other.
        let (fr, fu) = (right / r0, up / u0);
        if (fr - fu).abs() > 0.02 {
            differ += 1;
        }
        assert!(fr > 0.0 && fr < 1.0 && fu > 0.0 && fu < 1.0, "{fr} {fu}");
    }
    assert!(
        differ >= 5,
        "no azimuthal pattern: {differ} of 18 offsets differ"
    );
}

/// The sign of DoLP end to end: small spheres (r = 0.05 µm, Rayleigh-like) seen 97° from the sun
/// polarise perpendicular to the scattering plane, so a polariser along the plane passes almost
/// nothing (½(1 − DoLP) with DoLP ≈ 0.97) and one across it almost all of ½(1 + DoLP).
#[test]
fn small_spheres_polarise_perpendicular_to_the_scattering_plane() {
    let mut s = single_scene(2.0, None);
    s.camera.width = 8;
    s.camera.height = 8;
    s.fog.depth_m = 400.0;
    let v = glory_render::scene::direction(-30.0, 0.0);
    s.camera.direction = Some(v);
    let theta = theta_of(v, s.sun_direction());
    assert!((95.0..100.0).contains(&theta), "{theta}");
    let lo = 180.0 - s.max_gamma_deg() - 0.2;
    let n = ((180.0 - lo) / 0.05).ceil() as usize;
    let d = table(
        "mono:r_um=0.05",
        "450,550,650",
        &format!("{}:180:{}", 180.0 - 0.05 * n as f64, n + 1),
    );
    let dolp = interp(&d.angles_deg, &d.dolp[..n + 1], theta);
    assert!(dolp > 0.9, "DoLP {dolp} at {theta}°");
    // The scattering plane's direction in the picture at the centre.
    let (r, u) = camera_axes(v);
    let sun = s.sun_direction();
    let psi_par = dot(sun, u)
        .atan2(dot(sun, r))
        .to_degrees()
        .rem_euclid(180.0);
    s.exposure = glory_render::scene::Exposure::Fixed(1.0);
    let centre = |psi: Option<f64>| {
        let mut t = s.clone();
        t.camera.polariser_deg = psi;
        render(&t, &d, &|_| {}).unwrap().at(4, 4)[1] as f64
    };
    let (all, along, across) = (
        centre(None),
        centre(Some(psi_par)),
        centre(Some((psi_par + 90.0) % 180.0)),
    );
    eprintln!("DoLP {dolp:.3}: unpolarised {all:.3e}, along {along:.3e}, across {across:.3e}");
    assert!(along < 0.05 * all, "{along} vs {all}");
    assert!(across > 0.9 * all, "{across} vs {all}");
}

/// The request's parameter: `none` by default, an angle 0–180 into the scene and the cache key.
#[test]
fn the_polariser_is_a_picture_parameter() {
    let p = picture::plan(&PictureSpec::default()).unwrap();
    assert_eq!(p.scene.camera.polariser_deg, None);
    assert!(p.canonical_query().contains("&polariser_deg=none"));
    let p = picture::plan(&PictureSpec {
        polariser_deg: Some("45".into()),
        ..PictureSpec::default()
    })
    .unwrap();
    assert_eq!(p.scene.camera.polariser_deg, Some(45.0));
    assert!(p.canonical_query().contains("&polariser_deg=45"));
}
