//! Pictures, from a request to a scene and its table: the one place where the parameters of
//! `glory render` and of the server's `GET /v1/render.png` become a [`Scene`] and the [`TableSpec`] of
//! the droplet table it needs. The CLI and the server both call [`plan`], so a parameter means the
//! same thing in both, is checked the same way, and fails with the same [`FieldError`] (a JSON
//! pointer to the parameter and its allowed range).
//!
//! ```
//! use glory_render::picture::{PictureSpec, plan};
//!
//! let spec = PictureSpec {
//!     sun_elevation_deg: Some(20.0),
//!     width: Some(320),
//!     height: Some(240),
//!     ..PictureSpec::default()
//! };
//! let p = plan(&spec).unwrap();
//! assert_eq!(p.scene.camera.width, 320);
//! // The table covers every scattering angle the camera sees, up to backscatter.
//! assert_eq!(p.angles_deg().last(), Some(&180.0));
//! assert!(p.canonical_query().starts_with("preset=fog&"));
//! ```

use glory_request::{FieldError, StrOr, TableSpec, short, short_numbers};
use serde::Deserialize;

use crate::Scene;
use crate::colour::Tone;
use crate::png::BitDepth;
use crate::presets::{PRESETS, Preset, preset};
use crate::scene::{Density, WhitePoint};

mod camera;
mod droplets;
mod sun;

pub use droplets::{
    DEFAULT_DELTA_E_TARGET, DropletSizes, MAX_WAVELENGTHS, SAMPLES_PER_OSCILLATION,
    SPHERE_TOLERANCE, SPHERE_WAVELENGTHS_NM, TableSizing, VISIBLE_RING_CONTRAST, angles_for,
    ring_wavelengths, scene_sized, sphere_angles, sphere_table,
};

/// A picture request as people write it: the CLI's flags or the query string of
/// `GET /v1/render.png`, every field optional (the preset fills in the rest).
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PictureSpec {
    /// Scene preset (see [`PRESETS`]); default `fog`.
    pub preset: Option<String>,
    /// Sun elevation above the horizon, degrees.
    pub sun_elevation_deg: Option<f64>,
    /// Sun azimuth east of north, degrees.
    pub sun_azimuth_deg: Option<f64>,
    /// Where the observer stands, `LAT,LON` in degrees (north and east positive), for `local_time`.
    pub place: Option<String>,
    /// When, `YYYY-MM-DDTHH:MM[:SS]±HH:MM`: the sun's elevation and azimuth then come from the NOAA
    /// solar-position algorithm at `place` (or the preset's place).
    pub local_time: Option<String>,
    /// `etr` (ASTM G173 extraterrestrial, the default) or `blackbody` (the paper's 5700 K).
    pub sun_spectrum: Option<String>,
    /// Droplet size distribution, as for tables (`gamma:reff_um=10,veff=0.01`, `preset:fog`, …).
    pub distribution: Option<String>,
    /// The droplets of the fog's second region (presets with two regions only, e.g. `aircraft`).
    pub second_distribution: Option<String>,
    /// Meteorological visibility in the fog, m.
    pub visibility_m: Option<f64>,
    /// Picture width, pixels.
    pub width: Option<usize>,
    /// Picture height, pixels.
    pub height: Option<usize>,
    /// Horizontal field of view, degrees.
    pub fov_deg: Option<f64>,
    /// Wavelengths of the table, nm (`START:STOP:COUNT` or `A,B,C`), within 380–780.
    pub wavelengths_nm: Option<String>,
    /// Relative accuracy of the table.
    pub tolerance: Option<f64>,
    /// `auto` or a positive factor on radiance relative to the sunlight's white.
    pub exposure: Option<String>,
    /// Bits per channel of the PNG: 8 or 16.
    pub bits: Option<u8>,
    /// How the PNG holds colours brighter than its white: `compress` (the default: hue-preserving
    /// highlight compression) or `clip` (each channel clipped at 1, linear below).
    pub tone: Option<String>,
    /// The picture's white: `sunlight` (the default: the sunlight at the fog, so a low sun's warmth
    /// is removed) or `d65` (daylight, which keeps it).
    pub white: Option<String>,
    /// A linear polariser on the camera: its axis in degrees anticlockwise from the picture's
    /// horizontal (0 to 180), or `none` (the default).
    pub polariser_deg: Option<String>,
}

/// Wavelength grid of a picture's full table (the reference a scene-sized table is measured against):
/// 41 wavelengths, 10 nm apart.
pub const DEFAULT_WAVELENGTHS_NM: &str = "380:780:41";
/// Relative accuracy of a picture's full table.
pub const DEFAULT_TOLERANCE: f64 = 1e-2;
/// Largest picture, pixels per side.
pub const MAX_SIDE_PX: usize = 8192;
/// Largest picture, pixels in all.
pub const MAX_PIXELS: usize = 16 << 20;

/// A checked picture request: the scene to render, the table it needs, and how to encode it.
#[derive(Debug, Clone)]
pub struct PicturePlan {
    pub preset: &'static Preset,
    pub scene: Scene,
    /// The droplet table the scene needs (angles from the camera's field of view); for a fog with
    /// two regions, the first region's.
    pub table: TableSpec,
    /// The second region's table (same wavelengths and angles), when the fog has two regions.
    pub second_table: Option<TableSpec>,
    /// Each region's whole-sphere table, coarse, for the multiple scattering (first region's first).
    pub sphere_tables: Vec<TableSpec>,
    pub bits: BitDepth,
    /// How the PNG holds colours brighter than its white.
    pub tone: Tone,
    /// Every parameter, defaults filled in (for [`PicturePlan::canonical_query`]).
    resolved: Resolved,
}

#[derive(Debug, Clone)]
struct Resolved {
    distribution: String,
    second_distribution: Option<String>,
    wavelengths_nm: Vec<f64>,
    tolerance: f64,
    sun_spectrum: String,
    exposure: String,
}

impl PicturePlan {
    /// Every table the picture needs, in the order [`render_image`] takes them: the first region's,
    /// the second region's (if any), then the regions' whole-sphere tables in the same order.
    pub fn tables(&self) -> Vec<&TableSpec> {
        std::iter::once(&self.table)
            .chain(self.second_table.as_ref())
            .chain(&self.sphere_tables)
            .collect()
    }

    /// The table's angle grid.
    pub fn angles_deg(&self) -> &[f64] {
        match &self.table.angles_deg {
            StrOr::Value(v) => v,
            StrOr::Str(_) => &[],
        }
    }

    /// The request in one canonical spelling, every default filled in, parameters in a fixed order
    /// and numbers in their shortest round-trip form: equal pictures have equal strings (the
    /// server's cache key for rendered images).
    pub fn canonical_query(&self) -> String {
        let s = &self.scene;
        let r = &self.resolved;
        let density = match s.fog.density {
            Density::VisibilityM(v) => format!("visibility_m={v}"),
            Density::NumberPerCm3(n) => format!("number_per_cm3={n}"),
        };
        let wl: Vec<String> = r.wavelengths_nm.iter().map(|w| w.to_string()).collect();
        let second = match (&r.second_distribution, &s.fog.second) {
            (Some(d), Some(region)) => format!(
                "&second_distribution={d}&second_{}",
                match region.density {
                    Density::VisibilityM(v) => format!("visibility_m={v}"),
                    Density::NumberPerCm3(n) => format!("number_per_cm3={n}"),
                }
            ),
            _ => String::new(),
        };
        let white = match s.white {
            WhitePoint::Sunlight => "sunlight",
            WhitePoint::D65 => "d65",
        };
        let polariser = match s.camera.polariser_deg {
            None => "none".to_owned(),
            Some(p) => p.to_string(),
        };
        format!(
            "preset={}&sun_elevation_deg={}&sun_azimuth_deg={}&sun_spectrum={}&distribution={}\
             {second}&{density}&width={}&height={}\
             &fov_deg={}&wavelengths_nm={}&tolerance={}&exposure={}&bits={}\
             &tone={}&white={white}&polariser_deg={polariser}",
            self.preset.name,
            s.sun.elevation_deg,
            s.sun.azimuth_deg,
            r.sun_spectrum,
            r.distribution,
            s.camera.width,
            s.camera.height,
            s.camera.fov_deg,
            wl.join(","),
            r.tolerance,
            r.exposure,
            match self.bits {
                BitDepth::Eight => 8,
                BitDepth::Sixteen => 16,
            },
            self.tone.name(),
        )
    }
}

pub(crate) fn err(pointer: &str, message: String, allowed: &str) -> FieldError {
    FieldError {
        pointer: pointer.into(),
        message,
        allowed: Some(allowed.into()),
    }
}

pub(crate) fn in_range(
    pointer: &str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, FieldError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(err(
            pointer,
            format!("{} is out of range", short(v)),
            &format!("{} to {}{unit}", short(lo), short(hi)),
        ))
    }
}

/// Check a picture request and turn it into a scene and the tables it needs. No Mie work is done;
/// the tables' own fields (distribution, wavelengths, tolerance) are checked again, with the same
/// pointers, by [`glory_request::prepare`].
pub fn plan(spec: &PictureSpec) -> Result<PicturePlan, FieldError> {
    let name = spec.preset.as_deref().unwrap_or("fog");
    let preset = preset(name).ok_or_else(|| {
        let names: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
        err(
            "/preset",
            format!("{name:?} is not a preset"),
            &names.join(", "),
        )
    })?;
    let mut scene = (preset.scene)();
    let sun_spectrum = sun::apply(spec, preset, &mut scene)?;
    let (exposure, bits, tone) = camera::apply(spec, &mut scene)?;
    scene
        .validate()
        .map_err(|e| err("", short_numbers(&e.0), "the preset's own ranges"))?;
    let t = droplets::tables(spec, preset, &scene)?;
    Ok(PicturePlan {
        preset,
        scene,
        table: t.table,
        second_table: t.second_table,
        sphere_tables: t.sphere_tables,
        bits,
        tone,
        resolved: Resolved {
            distribution: t.distribution,
            second_distribution: t.second_distribution,
            wavelengths_nm: t.wavelengths_nm,
            tolerance: t.tolerance,
            sun_spectrum: sun_spectrum.to_owned(),
            exposure,
        },
    })
}

/// Render a planned picture with its tables, given in the order of [`PicturePlan::tables`].
pub fn render_image(
    plan: &PicturePlan,
    tables: &[&glory_format::Table],
    progress: &(dyn Fn(f64) + Sync),
) -> Result<crate::Image, crate::RenderError> {
    let want = plan.tables().len();
    if tables.len() != want {
        let what = if plan.second_table.is_some() {
            "the first region's, the second region's, and each region's whole-sphere table"
        } else {
            "the ring table and the whole-sphere table"
        };
        return Err(crate::RenderError(format!(
            "the picture needs {want} tables ({what}), got {}",
            tables.len()
        )));
    }
    let regions = 1 + usize::from(plan.second_table.is_some());
    let region = |k: usize| -> Result<crate::Droplets, crate::RenderError> {
        crate::Droplets::from_table(tables[k])?
            .with_sphere(&crate::Droplets::from_table(tables[regions + k])?)
    };
    let droplets = region(0)?;
    let second = (regions == 2).then(|| region(1)).transpose()?;
    crate::render_regions(&plan.scene, &droplets, second.as_ref(), progress)
}

/// Render a planned picture with its tables (in the order of [`PicturePlan::tables`]) and encode
/// it as PNG.
#[cfg(feature = "png")]
pub fn render_png_with(
    plan: &PicturePlan,
    tables: &[&glory_format::Table],
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Vec<u8>, crate::RenderError> {
    let img = render_image(plan, tables, progress)?;
    let mut out = Vec::new();
    crate::png::write_png(&img, plan.bits, plan.tone, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parsed the way the server parses a query string (axum's `Query` is serde_urlencoded).
    fn query(q: &[(&str, &str)]) -> PictureSpec {
        serde_urlencoded::from_str(&serde_urlencoded::to_string(q).unwrap()).unwrap()
    }

    #[test]
    fn equal_pictures_written_differently_share_one_canonical_query() {
        let a = plan(&PictureSpec::default()).unwrap();
        let b = plan(&query(&[
            ("preset", "fog"),
            ("sun_elevation_deg", "15"),
            ("wavelengths_nm", "380,400,420,440,460,480,500,520,540,560,580,600,620,640,660,680,700,720,740,760,780"),
            ("width", "640"),
        ]))
        .unwrap();
        assert_eq!(a.canonical_query(), b.canonical_query());
        let c = plan(&query(&[("sun_elevation_deg", "16")])).unwrap();
        assert_ne!(a.canonical_query(), c.canonical_query());
    }

    #[test]
    fn every_bad_parameter_is_named_with_its_range() {
        for (q, pointer) in [
            (("preset", "moon"), "/preset"),
            (("sun_elevation_deg", "95"), "/sun_elevation_deg"),
            (("sun_elevation_deg", "-1"), "/sun_elevation_deg"),
            (("fov_deg", "0"), "/fov_deg"),
            (("visibility_m", "0.5"), "/visibility_m"),
            (("wavelengths_nm", "300:700:5"), "/wavelengths_nm"),
            (("wavelengths_nm", "a:b"), "/wavelengths_nm"),
            (("exposure", "-2"), "/exposure"),
            (("sun_spectrum", "led"), "/sun_spectrum"),
            (("distribution", "@/etc/passwd"), "/distribution"),
            (("tone", "filmic"), "/tone"),
            (("white", "d50"), "/white"),
            (("polariser_deg", "200"), "/polariser_deg"),
            (("polariser_deg", "north"), "/polariser_deg"),
        ] {
            let e = plan(&query(&[q])).unwrap_err();
            assert_eq!(e.pointer, pointer, "{q:?}: {e}");
            assert!(e.allowed.is_some(), "{q:?}");
        }
        let e = plan(&PictureSpec {
            width: Some(0),
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(e.pointer, "/width");
        let e = plan(&PictureSpec {
            width: Some(8000),
            height: Some(8000),
            ..Default::default()
        })
        .unwrap_err();
        assert!(e.message.contains("too many"), "{e}");
    }

    #[test]
    fn the_table_covers_the_field_of_view() {
        let p = plan(&PictureSpec {
            fov_deg: Some(60.0),
            ..Default::default()
        })
        .unwrap();
        let a = p.angles_deg();
        assert!(180.0 - a[0] >= p.scene.max_gamma_deg(), "{}", a[0]);
        // No coarser than a pixel (60° over 640) nor a quarter of the sun's disk.
        let pitch: f64 = 60.0 / 640.0;
        let limit = pitch.min(p.scene.sun.angular_diameter_deg / 4.0);
        assert!(a.windows(2).all(|w| w[1] - w[0] <= limit + 1e-9));
        assert!(a.windows(2).all(|w| w[1] - w[0] >= 0.01 - 1e-9));
        // The full table's grid stays at 0.05°.
        let full = angles_for(&p.scene);
        assert!(full.windows(2).all(|w| w[1] - w[0] <= 0.05 + 1e-12));
    }

    #[test]
    fn a_grid_that_cannot_form_a_white_is_refused_before_any_table() {
        // (With each sample standing for its grid cell, two far apart such as 440,660 cover
        // 440–660 nm and form one.)
        for wl in ["550,560", "550", "380:480:5"] {
            let e = plan(&query(&[("wavelengths_nm", wl)])).unwrap_err();
            assert_eq!(e.pointer, "/wavelengths_nm", "{wl}: {e}");
            assert!(e.message.contains("white"), "{wl}: {e}");
            assert!(e.allowed.as_deref().unwrap().contains("380 to 780"), "{e}");
            assert!(!e.to_string().contains("0000000000"), "{e}");
        }
        for wl in [
            "450,550,650",
            "380:780:21",
            "400:700:7",
            "440,660",
            "400,700",
        ] {
            for elevation in ["5", "15", "89.5"] {
                let q = [("wavelengths_nm", wl), ("sun_elevation_deg", elevation)];
                assert!(plan(&query(&q)).is_ok(), "{q:?}");
            }
        }
    }

    #[test]
    fn a_tolerance_out_of_range_is_blamed_on_the_tolerance() {
        for t in ["0", "-1", "0.5", "1e308", "NaN"] {
            let e = plan(&query(&[("tolerance", t)])).unwrap_err();
            assert_eq!(e.pointer, "/tolerance", "{t}: {e}");
            assert_eq!(e.allowed.as_deref(), Some("1e-6 to 0.1"), "{t}");
            assert!(e.message.len() < 40, "{e}");
        }
        assert!(plan(&query(&[("tolerance", "0.03")])).is_ok());
    }
}
