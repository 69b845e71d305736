//! The scene presets, defined here alone: [`PRESETS`] names each with its description, its default
//! droplets and its place, and each scene is a constructor below. The `fog` preset is the default
//! scene; the others follow the seed paper's figures (PHYSICS.md §1, item 11).
//!
//! * Fig. 7, dense, medium and thin fog: the same observer and sun as the `fog` preset, the fog's
//!   optical depth `τ = 3.912 D/V` at 550 nm falling from 26 through 3.9 to 0.63. The paper sees
//!   the rings grow and turn more vivid as the fog thins; the vividness is the optical depth (the
//!   multiple-scattering fill falls with τ), the growth must be smaller droplets (the ring radius
//!   depends on the droplets, not on their number), so the presets' default droplets are 12, 9 and
//!   6 µm ([`PRESETS`]).
//! * Fig. 8, the sun at 3, 4 and 5 pm on Mount Emei: an observer at the Golden Summit (29.52° N,
//!   103.33° E, 3077 m) above a cloud sea 50 m below, on 2005-10-01 (a date of our choosing; the paper
//!   gives none) in China Standard Time (UTC+8), the sun placed by `sun_position.rs`.
//! * Fig. 9, an aircraft over a cloud–fog boundary: the eye in an aircraft 150 m above a layer whose
//!   two regions hold different droplets, the boundary a vertical plane near the antisolar point, the
//!   aircraft's fuselage and wings shadowing the layer.

use glory_optics::solar::SolarSpectrum;

use crate::scene::{
    Atmosphere, Camera, Density, Exposure, Fog, MultipleScattering, Observer, SecondRegion,
    Silhouette, Sun, SunSpectrum, WhitePoint,
};
use crate::sun_position::{JINDING, JINDING_ALTITUDE_M, LocalTime, Place, sun_position};
use crate::{RenderError, Scene};

/// A scene preset: its name, what it shows, and its default droplets.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    /// The droplet distribution when the request gives none.
    pub distribution: &'static str,
    /// The droplets of the fog's second region, for a scene that has one.
    pub second_distribution: Option<&'static str>,
    /// Where the scene is, for a request that gives a `local_time` and no `place`.
    pub place: Option<Place>,
    /// The scene, before the request's parameters are applied.
    pub scene: fn() -> Scene,
}

const ONE_REGION: Preset = Preset {
    name: "",
    description: "",
    distribution: "gamma:reff_um=10,veff=0.01",
    second_distribution: None,
    place: None,
    scene: fog,
};

/// The presets, in the order `--help` lists them: `fog`, then after the seed paper's figures (the
/// module doc says what each follows and what it assumes).
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "fog",
        description: "an observer on a mountain, a fog bank 10 m below the eye, the sun low behind, \
                      the camera on the antisolar point",
        ..ONE_REGION
    },
    Preset {
        name: "fog-dense",
        description: "Fig. 7a: dense fog (visibility 60 m, 400 m deep, optical depth 26), 12 µm drops",
        distribution: "gamma:reff_um=12,veff=0.01",
        scene: fog_dense,
        ..ONE_REGION
    },
    Preset {
        name: "fog-medium",
        description: "Fig. 7b: medium fog (visibility 200 m, 200 m deep, optical depth 3.9), 9 µm drops",
        distribution: "gamma:reff_um=9,veff=0.01",
        scene: fog_medium,
        ..ONE_REGION
    },
    Preset {
        name: "fog-thin",
        description: "Fig. 7c: thin fog (visibility 500 m, 80 m deep, optical depth 0.63), 6 µm drops",
        distribution: "gamma:reff_um=6,veff=0.01",
        scene: fog_thin,
        ..ONE_REGION
    },
    Preset {
        name: "emei-3pm",
        description: "Fig. 8: the Golden Summit of Mount Emei (29.52° N, 103.33° E, 3077 m) at \
                      15:00 China Standard Time on 2005-10-01, a cloud sea 50 m below",
        place: Some(JINDING),
        scene: emei_3pm,
        ..ONE_REGION
    },
    Preset {
        name: "emei-4pm",
        description: "Fig. 8: Mount Emei at 16:00 on 2005-10-01",
        place: Some(JINDING),
        scene: emei_4pm,
        ..ONE_REGION
    },
    Preset {
        name: "emei-5pm",
        description: "Fig. 8: Mount Emei at 17:00 on 2005-10-01",
        place: Some(JINDING),
        scene: emei_5pm,
        ..ONE_REGION
    },
    Preset {
        name: "aircraft",
        description: "Fig. 9: from an aircraft 150 m above a cloud (6 µm drops, visibility 80 m) \
                      meeting fog (12 µm, 120 m) at a boundary through the antisolar point",
        distribution: "gamma:reff_um=6,veff=0.01",
        second_distribution: Some("gamma:reff_um=12,veff=0.01"),
        scene: aircraft,
        ..ONE_REGION
    },
];

/// The preset called `name`.
pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// The `fog` preset: an observer on a mountain (1500 m), a deep fog bank whose top is 10 m below
/// the eye, 250 m visibility, the sun 15° high behind, the camera on the antisolar point with a
/// 40° horizontal field of view, 640 × 480.
pub fn fog() -> Scene {
    Scene {
        sun: Sun {
            elevation_deg: 15.0,
            azimuth_deg: 90.0,
            angular_diameter_deg: glory_optics::solar::SUN_ANGULAR_DIAMETER_DEG,
            spectrum: SunSpectrum::Solar(SolarSpectrum::AstmG173Etr),
        },
        atmosphere: Atmosphere::default(),
        observer: Observer {
            altitude_m: 1500.0,
            silhouette: Some(Silhouette::default()),
            more_silhouettes: Vec::new(),
        },
        fog: Fog {
            top_below_eye_m: 10.0,
            depth_m: 400.0,
            density: Density::VisibilityM(250.0),
            tilt_deg: 0.0,
            tilt_azimuth_deg: 0.0,
            second: None,
        },
        camera: Camera {
            polariser_deg: None,
            direction: None,
            fov_deg: 40.0,
            width: 640,
            height: 480,
        },
        exposure: Exposure::default(),
        white: WhitePoint::Sunlight,
        multiple_scattering: MultipleScattering::AddingDoubling,
    }
}

fn fog_with(visibility_m: f64, depth_m: f64) -> Scene {
    let mut s = fog();
    s.fog.density = Density::VisibilityM(visibility_m);
    s.fog.depth_m = depth_m;
    s
}

/// Fig. 7 (a): dense fog, visibility 60 m, 400 m deep (τ ≈ 26).
pub fn fog_dense() -> Scene {
    fog_with(60.0, 400.0)
}

/// Fig. 7 (b): medium fog, visibility 200 m, 200 m deep (τ ≈ 3.9).
pub fn fog_medium() -> Scene {
    fog_with(200.0, 200.0)
}

/// Fig. 7 (c): thin fog, visibility 500 m, 80 m deep (τ ≈ 0.63).
pub fn fog_thin() -> Scene {
    fog_with(500.0, 80.0)
}

/// The date of the Mount Emei presets.
pub const EMEI_DATE: &str = "2005-10-01";

/// An observer on the Golden Summit of Mount Emei at `local_time` (with its UTC offset), above a
/// cloud sea 50 m below the eye, 120 m deep (optical depth 3.1 at 550 nm), visibility 150 m.
pub fn emei_at(local_time: &str) -> Result<Scene, RenderError> {
    let t = LocalTime::parse(local_time)?;
    let p = sun_position(JINDING, &t);
    let mut s = fog();
    s.sun.elevation_deg = p.elevation_deg;
    s.sun.azimuth_deg = p.azimuth_deg;
    s.observer.altitude_m = JINDING_ALTITUDE_M;
    s.fog.top_below_eye_m = 50.0;
    s.fog.depth_m = 120.0;
    s.fog.density = Density::VisibilityM(150.0);
    Ok(s)
}

fn emei_hour(hour: u32) -> Scene {
    emei_at(&format!("{EMEI_DATE}T{hour:02}:00+08:00")).expect("a valid preset time")
}

/// Fig. 8: Mount Emei at 3 pm.
pub fn emei_3pm() -> Scene {
    emei_hour(15)
}

/// Fig. 8: Mount Emei at 4 pm.
pub fn emei_4pm() -> Scene {
    emei_hour(16)
}

/// Fig. 8: Mount Emei at 5 pm.
pub fn emei_5pm() -> Scene {
    emei_hour(17)
}

/// Fig. 9: from an aircraft 150 m above a cloud–fog layer 150 m thick (eye at 3000 m), the sun 25°
/// high in the south-west, the aircraft flying across the sun's rays: a fuselage 40 m × 4 m and wings of 34 m span
/// and 4 m chord (lying, so foreshortened by the sun's elevation). The layer: cloud (visibility 80 m)
/// on one side of a vertical boundary that runs at 20° to the antisolar line and passes through the
/// antisolar point on the cloud top, fog (visibility 120 m) on the other.
pub fn aircraft() -> Scene {
    let mut s = fog();
    s.sun.elevation_deg = 25.0;
    s.sun.azimuth_deg = 225.0;
    s.observer.altitude_m = 3000.0;
    s.observer.silhouette = Some(Silhouette {
        width_m: 40.0,
        height_m: 4.0,
        centre_below_eye_m: 0.0,
        lying: false,
    });
    s.observer.more_silhouettes = vec![Silhouette {
        width_m: 4.0,
        height_m: 34.0,
        centre_below_eye_m: 1.0,
        lying: true,
    }];
    s.fog.top_below_eye_m = 150.0;
    s.fog.depth_m = 150.0;
    s.fog.density = Density::VisibilityM(80.0);
    // The boundary runs at 20° to the antisolar line on the cloud top and passes through the
    // antisolar point there (the eye's shadow), so it splits the glory and the shadow.
    let mut second = SecondRegion {
        azimuth_deg: (s.sun.azimuth_deg + 180.0 + 90.0 + 20.0).rem_euclid(360.0),
        offset_m: 0.0,
        density: Density::VisibilityM(120.0),
    };
    let sun = s.sun_direction();
    let t0 = s.fog.top_below_eye_m / sun[2];
    let n = second.normal();
    second.offset_m = -t0 * (sun[0] * n[0] + sun[1] * n[1]);
    s.fog.second = Some(second);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_a_valid_scene() {
        for s in [
            fog_dense(),
            fog_medium(),
            fog_thin(),
            emei_3pm(),
            emei_4pm(),
            emei_5pm(),
            aircraft(),
        ] {
            s.validate().unwrap();
        }
    }

    #[test]
    fn the_emei_sun_sinks_through_the_afternoon_in_the_west() {
        let e: Vec<Scene> = vec![emei_3pm(), emei_4pm(), emei_5pm()];
        for w in e.windows(2) {
            assert!(w[1].sun.elevation_deg < w[0].sun.elevation_deg - 8.0);
            assert!(w[1].sun.azimuth_deg > w[0].sun.azimuth_deg);
        }
        for s in &e {
            assert!((200.0..280.0).contains(&s.sun.azimuth_deg), "{:?}", s.sun);
            assert!(s.sun.elevation_deg > 5.0, "{:?}", s.sun);
        }
    }

    #[test]
    fn the_fig7_fogs_thin_in_optical_depth() {
        let tau = |s: Scene| match s.fog.density {
            Density::VisibilityM(v) => crate::light::KOSCHMIEDER * s.fog.depth_m / v,
            Density::NumberPerCm3(_) => unreachable!(),
        };
        let (a, b, c) = (tau(fog_dense()), tau(fog_medium()), tau(fog_thin()));
        assert!(a > 5.0 * b && b > 5.0 * c && c < 1.0, "{a} {b} {c}");
    }
}
