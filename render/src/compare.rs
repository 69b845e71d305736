//! Comparing pictures where the glory is: CIEDE2000 pixel by pixel inside the rings, before any
//! clipping or tone mapping.
//!
//! A picture's colour error must be measured on the glory, not on the fog around it: most pixels of
//! a glory picture are plain fog, so a mean over all of them rates even a picture with no glory at
//! all well. [`glory_delta_e`] takes the pixels within [`rings_gamma_deg`] of the antisolar point
//! (out to the fifth ring), converts their exposed, unclipped linear sRGB to CIELAB under D65 (L*
//! above 100 where a core is brighter than the white), and gives the 95th percentile and the
//! largest CIEDE2000 (Sharma, Wu & Dalal 2005, optics' `colour::delta_e_2000`).

use glory_optics::colour::{self, Lab, Rgb};

use super::scene::Scene;
use super::{Image, Pinhole, RenderError};

/// The angle from the antisolar point out to the fifth ring of red light (650 nm) for droplets of
/// effective radius `r_eff_um`, degrees: `5.5 · λ/(2 r)`. The rings' maxima lie near
/// `(n + 0.1) λ/(2r)` (Laven's 2.03°, 3.95°, 5.75°, 7.63° for 10 µm at 650 nm, PHYSICS.md §3), so
/// this takes in the fifth ring whole: 10.2° for 10 µm.
pub fn rings_gamma_deg(r_eff_um: f64) -> f64 {
    (5.5 * 0.650 / (2.0 * r_eff_um.max(0.1))).to_degrees()
}

/// CIEDE2000 of two pictures of one scene inside the rings (γ ≤ `gamma_max_deg`), from their
/// exposed, unclipped linear values: `(95th percentile, maximum, pixels compared)`. An error when
/// the sizes differ or no pixel lies inside.
pub fn glory_delta_e(
    a: &Image,
    b: &Image,
    scene: &Scene,
    gamma_max_deg: f64,
) -> Result<(f64, f64, usize), RenderError> {
    if a.width != b.width || a.height != b.height {
        return Err(RenderError("pictures of different sizes".into()));
    }
    let cam = Pinhole::new(scene);
    let anti = scene.sun_direction().map(|x| -x);
    let cos_max = gamma_max_deg.to_radians().cos();
    let white = colour::d65_white();
    let lab = |p: [f32; 3]| -> Result<Lab, RenderError> {
        let xyz = colour::linear_srgb_to_xyz(Rgb {
            r: p[0] as f64,
            g: p[1] as f64,
            b: p[2] as f64,
        })?;
        Ok(colour::xyz_to_lab(xyz, white)?)
    };
    let mut d = Vec::new();
    for y in 0..a.height {
        for x in 0..a.width {
            let v = cam.ray(x as f64 + 0.5, y as f64 + 0.5);
            if v[0] * anti[0] + v[1] * anti[1] + v[2] * anti[2] < cos_max {
                continue;
            }
            d.push(colour::delta_e_2000(lab(a.at(x, y))?, lab(b.at(x, y))?)?);
        }
    }
    if d.is_empty() {
        return Err(RenderError(format!(
            "no pixel lies within {gamma_max_deg}° of the antisolar point"
        )));
    }
    d.sort_by(|p, q| p.total_cmp(q));
    let k = ((0.95 * (d.len() - 1) as f64).round() as usize).min(d.len() - 1);
    Ok((d[k], d[d.len() - 1], d.len()))
}
