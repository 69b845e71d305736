//! A picture's table sized to its scene (`picture::scene_sized`): the wavelengths follow the rings'
//! colour oscillations, so one droplet size, big drops and a point sun are not aliased, and the
//! default fog gets no more than its colour floor. Each picture from the sized table is compared
//! with one from a table of twice as many wavelengths by ΔE2000 inside the rings (`compare.rs`),
//! and so is the picture from the old fixed 21-wavelength grid.

use glory_render::compare::{glory_delta_e, rings_gamma_deg};
use glory_render::picture::{
    self, DEFAULT_DELTA_E_TARGET, DropletSizes, PictureSpec, ring_wavelengths, scene_sized,
};
use glory_render::scene::Exposure;
use glory_render::{Droplets, Image, Scene, render};
use glory_request::{StrOr, TableSpec};

fn build(distribution: &str, wavelengths: Vec<f64>, angles: Vec<f64>, tol: f64) -> Droplets {
    let spec = TableSpec {
        distribution: StrOr::Str(distribution.into()),
        wavelengths_nm: StrOr::Value(wavelengths),
        angles_deg: StrOr::Value(angles),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(tol),
        precision: None,
    };
    let p = glory_request::prepare(&spec).unwrap();
    Droplets::from_table(&glory_request::build(&p, &|_| {}).unwrap()).unwrap()
}

fn even(count: usize) -> Vec<f64> {
    (0..count)
        .map(|k| 380.0 + 400.0 * k as f64 / (count - 1) as f64)
        .collect()
}

/// The p95 ΔE2000 inside the rings of the sized table's picture and of one from `coarse`
/// wavelengths, against a table of twice the sized count (all exposed alike); and the sized count.
fn aliasing(
    scene: &Scene,
    distribution: &str,
    sizes: DropletSizes,
    coarse: usize,
) -> (usize, f64, f64) {
    let sized = scene_sized(scene, DEFAULT_DELTA_E_TARGET, &[sizes]);
    let n = sized.wavelengths_nm.len();
    let angles = sized.angles_deg.clone();
    let picture = |count: usize, exposure: Option<f64>| -> Image {
        let d = build(distribution, even(count), angles.clone(), 1e-2);
        let mut s = scene.clone();
        if let Some(k) = exposure {
            s.exposure = Exposure::Fixed(k);
        }
        render(&s, &d, &|_| {}).unwrap()
    };
    let reference = picture(2 * n - 1, None);
    let k = Some(reference.exposure_scale);
    let gamma = rings_gamma_deg(sizes.r_eff_um);
    let de = |img: &Image| glory_delta_e(img, &reference, scene, gamma).unwrap().0;
    let (own, old) = (de(&picture(n, k)), de(&picture(coarse, k)));
    (n, own, old)
}

fn small(fov_deg: f64, width: usize, height: usize) -> Scene {
    let mut s = glory_render::presets::fog();
    s.observer.silhouette = None;
    s.camera.fov_deg = fov_deg;
    s.camera.width = width;
    s.camera.height = height;
    s
}

/// The default fog (gamma r_eff = 10 µm, v_eff = 0.01, the real sun) gets its colour floor of 21
/// wavelengths and no more: its spread and the sun's disk wash the rings out before they oscillate
/// faster across the visible, and its spread washes out one sphere's ripple.
#[test]
fn the_default_fog_gets_no_more_than_its_floor() {
    let p = picture::plan(&PictureSpec::default()).unwrap();
    let sizes = DropletSizes::of(p.preset.distribution, "/distribution", 1e-2).unwrap();
    assert!(
        (sizes.r_eff_um - 10.0).abs() < 0.2 && (sizes.v_eff - 0.01).abs() < 2e-3,
        "{sizes:?}"
    );
    assert!(ring_wavelengths(&p.scene, &[sizes]) <= 21);
    match &p.table.wavelengths_nm {
        StrOr::Value(w) => assert_eq!(w, &even(21)),
        StrOr::Str(w) => panic!("{w}"),
    }
    // One size gets the finest grid (its ripple), a narrower spread under a point sun more than
    // the floor (its rings), and the sun's disk fewer than a point sun.
    assert_eq!(
        ring_wavelengths(&p.scene, &[DropletSizes::mono(10.0)]),
        picture::MAX_WAVELENGTHS
    );
    let narrow = DropletSizes::of("gamma:reff_um=10,veff=0.002", "/distribution", 1e-2).unwrap();
    let mut point = p.scene.clone();
    point.sun.angular_diameter_deg = 0.0;
    assert!(ring_wavelengths(&point, &[narrow]) > 21);
    assert!(ring_wavelengths(&point, &[narrow]) > ring_wavelengths(&p.scene, &[narrow]));
}

/// One droplet size (10 µm): its glory ripples in x = 2πr/λ at every angle, which the finest grid
/// (0.5 nm) follows within the target of a grid twice as fine; 41 wavelengths alias it.
#[test]
fn monodisperse_drops_are_not_aliased() {
    let s = small(16.0, 40, 30);
    let (n, own, old) = aliasing(&s, "mono:r_um=10", DropletSizes::mono(10.0), 41);
    eprintln!(
        "mono 10 µm: {n} wavelengths, p95 ΔE2000 in the rings {own:.3}; 41 wavelengths {old:.3}"
    );
    assert_eq!(n, picture::MAX_WAVELENGTHS);
    assert!(own <= DEFAULT_DELTA_E_TARGET, "{own}");
    assert!(old > DEFAULT_DELTA_E_TARGET, "{old}");
}

/// Big drops (25 µm, one size) under the real sun: rings of 0.4° to 0.9° period, and the ripple.
#[test]
fn big_drops_are_not_aliased() {
    let s = small(8.0, 40, 30);
    let (n, own, old) = aliasing(&s, "mono:r_um=25", DropletSizes::mono(25.0), 41);
    eprintln!(
        "mono 25 µm: {n} wavelengths, p95 ΔE2000 in the rings {own:.3}; 41 wavelengths {old:.3}"
    );
    assert!(own <= DEFAULT_DELTA_E_TARGET, "{own}");
    assert!(old > DEFAULT_DELTA_E_TARGET, "{old}");
}

/// A point sun over a narrow fog (r_eff 10 µm, v_eff 0.002): nothing blurs the rings but the size
/// spread, and they oscillate faster across the visible than the floor follows.
#[test]
fn a_point_sun_is_not_aliased() {
    let mut s = small(30.0, 48, 36);
    s.sun.angular_diameter_deg = 0.0;
    let d = "gamma:reff_um=10,veff=0.002";
    let sizes = DropletSizes::of(d, "/distribution", 1e-2).unwrap();
    let (n, own, old) = aliasing(&s, d, sizes, 11);
    eprintln!(
        "point sun, narrow fog: {n} wavelengths, p95 ΔE2000 in the rings {own:.3}; 11 wavelengths {old:.3}"
    );
    assert!(n > 21, "{n}");
    assert!(own <= DEFAULT_DELTA_E_TARGET, "{own}");
    assert!(old > own, "{old} vs {own}");
}
