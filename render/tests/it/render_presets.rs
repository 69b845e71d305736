//! The presets after the paper's figures: every preset in `PRESETS` renders (tiny, few
//! wavelengths) through the picture layer; the Fig. 7 fogs lose ring contrast as the optical depth
//! grows; the Fig. 9 aircraft's two regions each show their own droplets' glory; the Fig. 8 sun
//! positions come from the solar-position algorithm.

use glory_render::colour::LUMA;
use glory_render::picture::{PictureSpec, plan, render_image};
use glory_render::presets::PRESETS;
use glory_render::scene::{Exposure, MultipleScattering};
use glory_render::{Droplets, Image, Scene, presets, render, render_regions};
use glory_request::{StrOr, TableSpec};

fn build(spec: &TableSpec) -> glory_format::Table {
    let p = glory_request::prepare(spec).unwrap();
    glory_request::build(&p, &|_| {}).unwrap()
}

#[test]
fn every_preset_renders() {
    for preset in PRESETS {
        let spec = PictureSpec {
            preset: Some(preset.name.into()),
            width: Some(24),
            height: Some(18),
            fov_deg: Some(6.0),
            wavelengths_nm: Some("450:650:3".into()),
            tolerance: Some(0.05),
            ..Default::default()
        };
        let p = plan(&spec).unwrap_or_else(|e| panic!("{}: {e}", preset.name));
        assert_eq!(p.second_table.is_some(), p.scene.fog.second.is_some());
        let all: Vec<glory_format::Table> = p.tables().into_iter().map(build).collect();
        let tables: Vec<&glory_format::Table> = all.iter().collect();
        let img =
            render_image(&p, &tables, &|_| {}).unwrap_or_else(|e| panic!("{}: {e}", preset.name));
        assert_eq!((img.width, img.height), (24, 18));
        let lum: Vec<f64> = img.pixels.iter().map(|&c| lum(c)).collect();
        assert!(
            img.pixels.iter().all(|c| c.iter().all(|v| v.is_finite())),
            "{}",
            preset.name
        );
        assert!(
            lum.iter().cloned().fold(0.0, f64::max) > 0.1,
            "{}",
            preset.name
        );
        // The PNG too.
        let png = glory_render::picture::render_png_with(&p, &tables, &|_| {}).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(
            p.canonical_query()
                .starts_with(&format!("preset={}&", preset.name))
        );
    }
}

#[test]
fn a_two_region_plan_needs_its_second_table() {
    let p = plan(&PictureSpec {
        preset: Some("aircraft".into()),
        width: Some(8),
        height: Some(6),
        fov_deg: Some(4.0),
        wavelengths_nm: Some("450:650:3".into()),
        tolerance: Some(0.05),
        ..Default::default()
    })
    .unwrap();
    let t = build(&p.table);
    let e = glory_render::picture::render_png_with(&p, &[&t], &|_| {}).unwrap_err();
    assert!(e.0.contains("second region"), "{e}");
    assert!(
        p.canonical_query()
            .contains("second_distribution=gamma:reff_um=12")
    );
    let e = plan(&PictureSpec {
        second_distribution: Some("gamma:reff_um=5,veff=0.01".into()),
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.pointer, "/second_distribution");
}

#[test]
fn a_local_time_places_the_sun_and_bad_ones_are_named() {
    let at = |t: &str, place: Option<&str>| {
        plan(&PictureSpec {
            preset: Some("emei-3pm".into()),
            local_time: Some(t.into()),
            place: place.map(Into::into),
            ..Default::default()
        })
    };
    // The preset's own time gives the preset's sun.
    let p = at("2005-10-01T15:00+08:00", None).unwrap();
    let s = presets::emei_3pm();
    assert_eq!(p.scene.sun.elevation_deg, s.sun.elevation_deg);
    assert_eq!(p.scene.sun.azimuth_deg, s.sun.azimuth_deg);
    // The same instant written in UTC.
    let q = at("2005-10-01T07:00Z", None).unwrap();
    assert!((q.scene.sun.elevation_deg - s.sun.elevation_deg).abs() < 1e-9);
    // Night, a bad time, a bad place, a place without a time, a time and an elevation.
    assert_eq!(
        at("2005-10-01T23:00+08:00", None).unwrap_err().pointer,
        "/local_time"
    );
    assert_eq!(
        at("2005-10-01 3pm", None).unwrap_err().pointer,
        "/local_time"
    );
    assert_eq!(
        at("2005-10-01T15:00+08:00", Some("91,0"))
            .unwrap_err()
            .pointer,
        "/place"
    );
    let e = plan(&PictureSpec {
        local_time: Some("2005-10-01T15:00+08:00".into()),
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.pointer, "/place", "the fog preset has no place");
    let e = plan(&PictureSpec {
        place: Some("29.5,103.3".into()),
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.pointer, "/local_time");
    let e = plan(&PictureSpec {
        preset: Some("emei-3pm".into()),
        local_time: Some("2005-10-01T15:00+08:00".into()),
        sun_elevation_deg: Some(20.0),
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.pointer, "/local_time");
}

fn lum(c: [f32; 3]) -> f64 {
    LUMA[0] * c[0] as f64 + LUMA[1] * c[1] as f64 + LUMA[2] * c[2] as f64
}

fn droplets(distribution: &str) -> Droplets {
    let spec = TableSpec {
        distribution: StrOr::Str(distribution.into()),
        wavelengths_nm: StrOr::Str("500:600:3".into()),
        angles_deg: StrOr::Str("168:180:241".into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(2e-2),
        precision: None,
    };
    Droplets::from_table(&build(&spec)).unwrap()
}

/// Ring contrast of a picture: (max − min)/mean of the azimuthally averaged luminance between 0.6°
/// and 5° from the centre (the first rings of 10 µm drops), bins of 0.1°.
fn ring_contrast(img: &Image, fov_deg: f64) -> f64 {
    let f = img.width as f64 / 2.0 / (fov_deg.to_radians() / 2.0).tan();
    let (cx, cy) = (img.width as f64 / 2.0, img.height as f64 / 2.0);
    let mut sum = vec![0.0; 50];
    let mut n = vec![0usize; 50];
    for y in 0..img.height {
        for x in 0..img.width {
            let r = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
            let b = ((r / f).atan().to_degrees() / 0.1) as usize;
            if b < 50 {
                sum[b] += lum(img.at(x, y));
                n[b] += 1;
            }
        }
    }
    let prof: Vec<f64> = (6..50).map(|b| sum[b] / n[b].max(1) as f64).collect();
    let max = prof.iter().cloned().fold(0.0, f64::max);
    let min = prof.iter().cloned().fold(f64::INFINITY, f64::min);
    let mean = prof.iter().sum::<f64>() / prof.len() as f64;
    (max - min) / mean
}

#[test]
fn the_fig7_rings_lose_contrast_as_the_fog_thickens() {
    let d = droplets("gamma:reff_um=10,veff=0.01");
    let contrast = |mut s: Scene| {
        s.observer.silhouette = None;
        s.sun.elevation_deg = 40.0;
        s.camera.fov_deg = 11.0;
        s.camera.width = 128;
        s.camera.height = 128;
        ring_contrast(&render(&s, &d, &|_| {}).unwrap(), 11.0)
    };
    let (dense, medium, thin) = (
        contrast(presets::fog_dense()),
        contrast(presets::fog_medium()),
        contrast(presets::fog_thin()),
    );
    eprintln!("ring contrast: dense {dense:.3}, medium {medium:.3}, thin {thin:.3}");
    assert!(
        thin > 1.2 * medium && medium > 1.2 * dense,
        "{thin} {medium} {dense}"
    );
}

#[test]
fn each_side_of_the_aircraft_boundary_shows_its_own_droplets() {
    let (cloud, fog) = (
        droplets("gamma:reff_um=6,veff=0.01"),
        droplets("gamma:reff_um=12,veff=0.01"),
    );
    let mut s = presets::aircraft();
    s.camera.fov_deg = 16.0;
    s.camera.width = 64;
    s.camera.height = 48;
    s.exposure = Exposure::Fixed(1.0);
    s.multiple_scattering = MultipleScattering::TwoStream;
    let both = render_regions(&s, &cloud, Some(&fog), &|_| {}).unwrap();
    let region = s.fog.second.unwrap();
    let mut only_cloud = s.clone();
    only_cloud.fog.second = None;
    let a = render(&only_cloud, &cloud, &|_| {}).unwrap();
    let mut only_fog = only_cloud.clone();
    only_fog.fog.density = region.density;
    let b = render(&only_fog, &fog, &|_| {}).unwrap();
    // Pixel by pixel, the two-region picture is one or the other, split by the boundary.
    let cam = glory_render::Pinhole::new(&s);
    let n = region.normal();
    let h = s.fog.top_below_eye_m;
    let (mut in_a, mut in_b) = (0, 0);
    for y in 0..48 {
        for x in 0..64 {
            let v = cam.ray(x as f64 + 0.5, y as f64 + 0.5);
            let t0 = h / -v[2];
            let beyond = t0 * (v[0] * n[0] + v[1] * n[1]) > region.offset_m;
            let expect = if beyond { b.at(x, y) } else { a.at(x, y) };
            assert_eq!(both.at(x, y), expect, "({x}, {y}) beyond: {beyond}");
            if beyond { in_b += 1 } else { in_a += 1 }
        }
    }
    assert!(in_a > 300 && in_b > 300, "{in_a} {in_b}");
    assert!(a.pixels != b.pixels);
}
