//! The camera and the picture of a request: the fog's visibility, the picture's size and field of
//! view, the polariser, the exposure, the white, the PNG's bit depth and its tone.

use glory_request::FieldError;

use super::{MAX_PIXELS, MAX_SIDE_PX, PictureSpec, err, in_range};
use crate::Scene;
use crate::colour::Tone;
use crate::png::BitDepth;
use crate::scene::{Density, Exposure, WhitePoint};

/// Set the scene's fog density, camera, exposure and white from the request; returns the exposure
/// as written (`auto` or a factor), the bit depth and the tone.
pub(super) fn apply(
    spec: &PictureSpec,
    scene: &mut Scene,
) -> Result<(String, BitDepth, Tone), FieldError> {
    if let Some(v) = spec.visibility_m {
        scene.fog.density = Density::VisibilityM(in_range("/visibility_m", v, 1.0, 1e6, " m")?);
    }
    for (pointer, v, slot) in [
        ("/width", spec.width, &mut scene.camera.width),
        ("/height", spec.height, &mut scene.camera.height),
    ] {
        if let Some(v) = v {
            if !(1..=MAX_SIDE_PX).contains(&v) {
                return Err(err(
                    pointer,
                    format!("{v} is out of range"),
                    &format!("1 to {MAX_SIDE_PX} pixels"),
                ));
            }
            *slot = v;
        }
    }
    let pixels = scene.camera.width * scene.camera.height;
    if pixels > MAX_PIXELS {
        return Err(err(
            "/width",
            format!(
                "{} × {} = {pixels} pixels is too many",
                scene.camera.width, scene.camera.height
            ),
            &format!("width × height up to {MAX_PIXELS}"),
        ));
    }
    if let Some(f) = spec.fov_deg {
        scene.camera.fov_deg = in_range("/fov_deg", f, 0.01, 170.0, " degrees")?;
    }
    let exposure = spec.exposure.as_deref().unwrap_or("auto");
    scene.exposure = match exposure {
        "auto" => Exposure::default(),
        s => Exposure::Fixed(
            s.parse::<f64>()
                .ok()
                .filter(|k| k.is_finite() && *k > 0.0 && *k <= 1e12)
                .ok_or_else(|| {
                    err(
                        "/exposure",
                        format!("{s:?} is not an exposure"),
                        "auto, or a number above 0 up to 1e12",
                    )
                })?,
        ),
    };
    let bits = match spec.bits.unwrap_or(8) {
        8 => BitDepth::Eight,
        16 => BitDepth::Sixteen,
        b => return Err(err("/bits", format!("{b} is not a bit depth"), "8, 16")),
    };
    let tone = match spec.tone.as_deref().unwrap_or("compress") {
        "compress" => Tone::Compress,
        "clip" => Tone::Clip,
        t => {
            return Err(err(
                "/tone",
                format!("{t:?} is not a tone"),
                "compress, clip",
            ));
        }
    };
    scene.white = match spec.white.as_deref().unwrap_or("sunlight") {
        "sunlight" => WhitePoint::Sunlight,
        "d65" => WhitePoint::D65,
        w => {
            return Err(err(
                "/white",
                format!("{w:?} is not a white"),
                "sunlight, d65",
            ));
        }
    };
    scene.camera.polariser_deg = match spec.polariser_deg.as_deref().unwrap_or("none") {
        "none" => None,
        p => {
            let allowed = "none, or an angle 0 to 180 degrees";
            let v: f64 = p
                .parse()
                .map_err(|_| err("/polariser_deg", format!("{p:?} is not an angle"), allowed))?;
            if !(v.is_finite() && (0.0..=180.0).contains(&v)) {
                return Err(err(
                    "/polariser_deg",
                    format!("{} is out of range", glory_request::short(v)),
                    allowed,
                ));
            }
            Some(v)
        }
    };
    Ok((exposure.to_owned(), bits, tone))
}
