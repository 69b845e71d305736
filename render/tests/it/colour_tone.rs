//! The display side of the colour: hue-preserving highlight compression against per-channel
//! clipping on the `aircraft` preset, whose glory core is brighter than the white; and the two
//! white points (the sunlight at the fog, daylight D65) on a low sun.

use glory_optics::colour::{self, Rgb};
use glory_render::colour::{SHOULDER, Tone};
use glory_render::picture::{self, PictureSpec};
use glory_render::png::{BitDepth, srgb_bytes};
use glory_render::scene::{SunSpectrum, WhitePoint};
use glory_render::{Droplets, Image};

fn build(spec: &glory_request::TableSpec) -> glory_format::Table {
    let p = glory_request::prepare(spec).unwrap();
    glory_request::build(&p, &|_| {}).unwrap()
}

/// CIELAB (D65) lightness, chroma and hue angle (degrees) of linear sRGB.
fn lch(c: [f64; 3]) -> (f64, f64, f64) {
    let xyz = colour::linear_srgb_to_xyz(Rgb {
        r: c[0],
        g: c[1],
        b: c[2],
    })
    .unwrap();
    let lab = colour::xyz_to_lab(xyz, colour::d65_white()).unwrap();
    (lab.l, lab.a.hypot(lab.b), lab.b.atan2(lab.a).to_degrees())
}

fn hue_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

fn aircraft() -> (Image, picture::PicturePlan) {
    let plan = picture::plan(&PictureSpec {
        preset: Some("aircraft".into()),
        width: Some(128),
        height: Some(96),
        ..PictureSpec::default()
    })
    .unwrap();
    let tables: Vec<_> = plan.tables().into_iter().map(build).collect();
    let refs: Vec<_> = tables.iter().collect();
    let img = picture::render_image(&plan, &refs, &|_| {}).unwrap();
    (img, plan)
}

/// The aircraft's glory core is brighter than the white in some channel; clipping turns it towards
/// white (8-bit 255, 255, 255 where the linear colour is far from neutral) and moves its hue, while
/// the default compression keeps every pixel's CIELAB hue within 0.5° of the unclipped linear
/// value's and never saturates all three channels of a coloured pixel.
#[test]
fn the_aircraft_core_keeps_its_hue_under_the_default_tone() {
    let (img, plan) = aircraft();
    assert_eq!(plan.tone, Tone::Compress);
    let peak = img.pixels.iter().flatten().cloned().fold(0.0f32, f32::max);
    eprintln!("peak linear value {peak}");
    let mut hot = 0;
    let (mut worst_compress, mut worst_clip) = (0.0f64, 0.0f64);
    for p in &img.pixels {
        let lin = p.map(f64::from);
        let m = lin[0].max(lin[1]).max(lin[2]);
        if m <= 1.0 || lin.iter().any(|v| *v <= 0.0) {
            continue;
        }
        let (_, chroma, h) = lch(lin);
        if chroma < 5.0 {
            continue;
        }
        hot += 1;
        let c = Tone::Compress.apply(lin);
        let k = Tone::Clip.apply(lin);
        assert!(c.iter().all(|v| (0.0..=1.0).contains(v)), "{c:?}");
        assert!(c.iter().any(|v| *v < 0.999), "{lin:?} → {c:?}: whiteout");
        worst_compress = worst_compress.max(hue_difference(lch(c).2, h));
        worst_clip = worst_clip.max(hue_difference(lch(k).2, h));
    }
    eprintln!(
        "{hot} coloured pixels above 1; hue shift: compress {worst_compress:.3}°, clip {worst_clip:.2}°"
    );
    assert!(
        hot >= 5,
        "the aircraft's core no longer clips ({hot} pixels)"
    );
    assert!(worst_compress < 0.5, "{worst_compress}");
    assert!(worst_clip > 3.0, "{worst_clip}");
    // In the PNG's bytes: clipping makes (near-)white pixels of coloured light, compression none.
    let count_white = |tone: Tone| {
        srgb_bytes(&img, BitDepth::Eight, tone)
            .chunks(3)
            .filter(|p| p.iter().all(|v| *v >= 254))
            .count()
    };
    let (w_clip, w_compress) = (count_white(Tone::Clip), count_white(Tone::Compress));
    eprintln!("8-bit white pixels: clip {w_clip}, compress {w_compress}");
    assert!(w_clip > 0);
    assert_eq!(w_compress, 0);
}

/// The compression is the identity up to the shoulder, continuous with slope 1 there, monotonic,
/// below 1 everywhere, and keeps the ratios of the components.
#[test]
fn the_compression_is_a_smooth_shoulder() {
    for v in [0.0, 0.1, 0.5, SHOULDER] {
        assert_eq!(Tone::Compress.apply([v, v / 2.0, 0.0])[0], v);
    }
    let f = |m: f64| Tone::Compress.apply([m, 0.0, 0.0])[0];
    let h = 1e-6;
    assert!(((f(SHOULDER + h) - f(SHOULDER)) / h - 1.0).abs() < 1e-3);
    let mut last = 0.0;
    for k in 0..200 {
        let m = SHOULDER + 0.05 * k as f64;
        let y = f(m);
        assert!(y >= last - 1e-12 && y <= 1.0, "{m}: {y}");
        last = y;
    }
    let c = Tone::Compress.apply([3.0, 1.5, 0.3]);
    assert!((c[1] / c[0] - 0.5).abs() < 1e-12 && (c[2] / c[0] - 0.1).abs() < 1e-12);
    // Clip: per channel, negatives at 0.
    assert_eq!(Tone::Clip.apply([3.0, 0.5, -0.2]), [1.0, 0.5, 0.0]);
    assert_eq!(Tone::Compress.apply([f64::NAN, 0.5, -0.2]), [0.0, 0.5, 0.0]);
}

/// The white point: with the sunlight as white a sunlit white cloud (a flat scatterer) is neutral at
/// any sun elevation; with D65 it keeps the low sun's warmth (red above blue, more so at 5° than at
/// 40°).
#[test]
fn the_white_point_removes_or_keeps_a_low_suns_warmth() {
    let w: Vec<f64> = (0..21).map(|k| 380.0 + 20.0 * k as f64).collect();
    let a: Vec<f64> = (0..=200).map(|k| 170.0 + 0.05 * k as f64).collect();
    let d = Droplets::constant(&w, &a, 1.0, 300.0, 0.85);
    let centre = |elevation: f64, white: WhitePoint| {
        let mut s = glory_render::presets::fog();
        s.sun.elevation_deg = elevation;
        s.observer.silhouette = None;
        s.camera.width = 16;
        s.camera.height = 12;
        s.camera.fov_deg = 4.0;
        s.white = white;
        let img = glory_render::render(&s, &d, &|_| {}).unwrap();
        img.at(8, 6).map(f64::from)
    };
    for e in [5.0, 40.0] {
        let c = centre(e, WhitePoint::Sunlight);
        assert!(
            (c[0] / c[1] - 1.0).abs() < 1e-3 && (c[2] / c[1] - 1.0).abs() < 1e-3,
            "{e}°: {c:?}"
        );
    }
    let (low, high) = (centre(5.0, WhitePoint::D65), centre(40.0, WhitePoint::D65));
    eprintln!("D65 white: sun 5° {low:?}, 40° {high:?}");
    assert!(low[0] / low[2] > 1.3, "{low:?}");
    assert!(
        low[0] / low[2] > high[0] / high[2] + 0.1,
        "{low:?} {high:?}"
    );
    // Even the high sun is warmer than D65 (the sun alone, without the sky's blue, is ≈ 5800 K).
    assert!(high[0] / high[2] > 1.0, "{high:?}");
    // A flat sun above a clear sky (no air) is D65's own neutral only if the sun is D65: an equal-
    // energy sun is pinkish-white, warmer in red than in blue relative to D65.
    let mut s = glory_render::presets::fog();
    s.atmosphere.enabled = false;
    s.sun.spectrum = SunSpectrum::Flat;
    s.observer.silhouette = None;
    s.camera.width = 4;
    s.camera.height = 4;
    s.camera.fov_deg = 2.0;
    s.white = WhitePoint::D65;
    let c = glory_render::render(&s, &d, &|_| {}).unwrap().at(2, 2);
    assert!(c[0] > c[2], "{c:?}");
    // The query parameter reaches the scene and the cache key.
    let p = picture::plan(&PictureSpec {
        white: Some("d65".into()),
        ..PictureSpec::default()
    })
    .unwrap();
    assert_eq!(p.scene.white, WhitePoint::D65);
    assert!(p.canonical_query().contains("&white=d65"));
}
