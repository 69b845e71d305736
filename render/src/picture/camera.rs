//! The camera and the picture of a request: the fog's visibility, the picture's size and field of
//! view, the exposure and the PNG's bit depth.

use glory_request::FieldError;

use super::{MAX_PIXELS, MAX_SIDE_PX, PictureSpec, err, in_range};
use crate::Scene;
use crate::png::BitDepth;
use crate::scene::{Density, Exposure};

/// Set the scene's fog density, camera and exposure from the request; returns the exposure as
/// written (`auto` or a factor) and the bit depth.
pub(super) fn apply(
    spec: &PictureSpec,
    scene: &mut Scene,
) -> Result<(String, BitDepth), FieldError> {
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
    Ok((exposure.to_owned(), bits))
}
