//! The OpenEXR textures read back (16-bit float, the texels as computed to half precision), white
//! under its own light, and the atlas's rows in r_eff order.

use glory_export::texture::{self, Options};
use glory_optics::solar::SolarSpectrum;

use crate::support::table;

#[test]
fn texture_round_trips_and_white_stays_white() {
    let a = table(10.0, "400:700:7", "170:180:101", 1e-2);
    let b = table(5.0, "400:700:7", "170:180:101", 1e-2);
    let o = Options::default();
    let tex = texture::atlas(&[&a, &b], &o).unwrap();
    assert_eq!((tex.width, tex.height), (101, 2));
    assert!(tex.reff_um[0] < tex.reff_um[1]);
    let bytes = texture::to_exr(&tex).unwrap();
    let dir = crate::support::tmp();
    let path = dir.path().join("atlas.exr");
    std::fs::write(&path, &bytes).unwrap();
    let img = exr::prelude::read_first_rgba_layer_from_file(
        &path,
        |res, _| vec![[0.0f32; 3]; res.width() * res.height()],
        |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * 101 + pos.x()] = [r, g, b];
        },
    )
    .unwrap();
    let back = &img.layer_data.channel_data.pixels;
    let worst = back
        .iter()
        .zip(&tex.rgb)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] / q[c] - 1.0).abs()))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "half-float round trip {worst:e}");
    let attrs = &img.layer_data.attributes.other;
    assert!(attrs.keys().any(|k| k == "glory_reff_um"));

    // An isotropic scatterer under the sun, relative to the sun as white, is (1, 1, 1).
    let mut iso = b.clone();
    iso.p11.iter_mut().for_each(|p| *p = 1.0);
    let t = texture::texture(&iso, &o).unwrap();
    for p in &t.rgb {
        for c in p {
            assert!((c - 1.0).abs() < 1e-6, "{p:?}");
        }
    }
    // Relative to another white it is not: a 4000 K sun (white relative to itself) is red
    // against the ETR white.
    let warm = texture::texture(
        &iso,
        &Options {
            sun: SolarSpectrum::Blackbody {
                temperature_k: 4000.0,
            },
            white: Some(SolarSpectrum::AstmG173Etr),
            ..o
        },
    )
    .unwrap();
    let p = warm.rgb[0];
    assert!(p[0] > p[2] * 1.2, "{p:?}");
    // The glory's rings: the texture varies with angle, and differs between the rows.
    let (r0, r1) = (&tex.rgb[..101], &tex.rgb[101..]);
    let spread = |r: &[[f32; 3]]| {
        let g: Vec<f32> = r.iter().map(|p| p[1]).collect();
        g.iter().cloned().fold(0.0f32, f32::max) / g.iter().cloned().fold(f32::MAX, f32::min)
    };
    assert!(spread(r0) > 2.0 && spread(r1) > 1.5);
    // Angles outside the table are refused.
    let e = texture::texture(
        &a,
        &Options {
            angles: Some((160.0, 180.0, 64)),
            ..o
        },
    )
    .unwrap_err();
    assert!(e.0.contains("outside"), "{e}");
}

/// The same texture gives the same OpenEXR bytes every time: its named attributes are written in
/// name order (the exr crate keeps them in a hash map whose order changes with each map's
/// random seed) and its blocks in their own order.
#[test]
fn texture_bytes_are_the_same_every_time() {
    let a = table(10.0, "400:700:7", "150:180:301", 1e-2);
    let b = table(5.0, "400:700:7", "150:180:301", 1e-2);
    let tex = texture::atlas(&[&a, &b], &Options::default()).unwrap();
    let first = texture::to_exr(&tex).unwrap();
    for _ in 0..8 {
        assert!(
            texture::to_exr(&tex).unwrap() == first,
            "a second write gave other bytes"
        );
    }
}
