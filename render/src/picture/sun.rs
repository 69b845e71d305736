//! The sun of a picture request: its elevation and azimuth as given, or from a place and a local
//! time by the NOAA solar-position algorithm (`sun_position`); and its spectrum.

use glory_optics::solar::SolarSpectrum;
use glory_request::{FieldError, short_numbers};

use super::{PictureSpec, err, in_range};
use crate::Scene;
use crate::presets::Preset;
use crate::scene::SunSpectrum;
use crate::sun_position::{self, LocalTime, Place};

/// The spectra a request may name.
const SPECTRA: [&str; 2] = ["etr", "blackbody"];

/// Set the scene's sun from the request; returns the spectrum's name.
pub(super) fn apply(
    spec: &PictureSpec,
    preset: &Preset,
    scene: &mut Scene,
) -> Result<&'static str, FieldError> {
    if let Some(e) = spec.sun_elevation_deg {
        scene.sun.elevation_deg = in_range("/sun_elevation_deg", e, 0.5, 89.5, " degrees")?;
    }
    if let Some(a) = spec.sun_azimuth_deg {
        scene.sun.azimuth_deg = in_range("/sun_azimuth_deg", a, 0.0, 360.0, " degrees")?;
    }
    match (&spec.local_time, &spec.place) {
        (None, Some(_)) => {
            return Err(err(
                "/local_time",
                "a place needs a local time".into(),
                "YYYY-MM-DDTHH:MM[:SS]+HH:MM",
            ));
        }
        (None, None) => {}
        (Some(t), place) => {
            if spec.sun_elevation_deg.is_some() || spec.sun_azimuth_deg.is_some() {
                return Err(err(
                    "/local_time",
                    "give either a local time or the sun's elevation and azimuth, not both".into(),
                    "local_time with place, or sun_elevation_deg and sun_azimuth_deg",
                ));
            }
            let t = LocalTime::parse(t).map_err(|e| {
                err(
                    "/local_time",
                    short_numbers(&e.0),
                    "YYYY-MM-DDTHH:MM[:SS]+HH:MM",
                )
            })?;
            let place = match place {
                Some(p) => Place::parse(p).map_err(|e| {
                    err(
                        "/place",
                        short_numbers(&e.0),
                        "LAT,LON in degrees, -90 to 90, -180 to 180",
                    )
                })?,
                None => preset.place.ok_or_else(|| {
                    err(
                        "/place",
                        format!(
                            "preset {} has no place; a local time needs one",
                            preset.name
                        ),
                        "LAT,LON in degrees, -90 to 90, -180 to 180",
                    )
                })?,
            };
            let p = sun_position::sun_position(place, &t);
            if !(0.5..=89.5).contains(&p.elevation_deg) {
                return Err(err(
                    "/local_time",
                    format!(
                        "the sun is {:.2}° high then (azimuth {:.1}°)",
                        p.elevation_deg, p.azimuth_deg
                    ),
                    "a time when the sun is 0.5 to 89.5 degrees high",
                ));
            }
            scene.sun.elevation_deg = p.elevation_deg;
            scene.sun.azimuth_deg = p.azimuth_deg;
        }
    }
    let sun_spectrum = spec.sun_spectrum.as_deref().unwrap_or("etr");
    scene.sun.spectrum = match sun_spectrum {
        "etr" => SunSpectrum::Solar(SolarSpectrum::AstmG173Etr),
        "blackbody" => crate::light::paper_blackbody(),
        other => {
            return Err(err(
                "/sun_spectrum",
                format!("{other:?} is not a spectrum"),
                "etr, blackbody",
            ));
        }
    };
    Ok(SPECTRA
        .into_iter()
        .find(|s| *s == sun_spectrum)
        .expect("a spectrum matched above"))
}
