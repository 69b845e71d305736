//! Colour: per-pixel spectra to linear sRGB, and the exposure.
//!
//! The chain is optics' [`SrgbPipeline`]: CIE 1931 2° XYZ relative to the reference white, Bradford
//! adaptation of that white to D65, the IEC 61966-2-1 matrix. The reference is the sun's spectrum at
//! the fog's top. With [`WhitePoint::Sunlight`] (the default) it is also the white, so a white cloud
//! (a spectrum proportional to the sunlight that reaches it) comes out neutral, as the eye adapted to
//! that light sees it; with [`WhitePoint::D65`] there is no adaptation, and the sunlight keeps its
//! colour (a low sun's warm light stays warm). Each wavelength sample stands for its grid cell: the
//! colour-matching functions are integrated over the cell and the sun averaged over it
//! ([`Integration::CellMean`], optics' `SolarSpectrum::cell_means`), so a 20 nm grid neither hits nor
//! misses a Fraunhofer line. The pipeline is linear in the spectrum, so it is reduced once to a
//! 3 × N matrix (its response to each wavelength's sample) and a pixel costs 3N multiply-adds.
//!
//! Display: [`Tone`] maps linear values to the [0, 1] a PNG holds. By default
//! ([`Tone::Compress`]) a colour brighter than the shoulder is scaled down as a whole, so its hue
//! and saturation stay (a glory's core that would clip stays coloured); [`Tone::Clip`] clips each
//! channel at 1 (linear, as before; OpenEXR files are never tone-mapped).
//!
//! Exposure: automatic by default, scaling so that a percentile of the image's luminance (Y of linear
//! sRGB, Rec. 709 weights) maps to a target; or a fixed factor on the radiance relative to the white.

use glory_optics::colour::{Adaptation, Integration, SrgbPipeline};

use super::RenderError;
use super::scene::{Exposure, WhitePoint};

/// Rec. 709 / sRGB luminance weights of linear R, G, B.
pub const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// The matrix from a spectrum *relative to the white* (`S(λ)/W(λ)`, e.g. `πL/E`) to linear sRGB, on
/// one wavelength grid: the pipeline's response to each wavelength's sample of the white.
#[derive(Debug, Clone)]
pub struct ToRgb {
    rows: [Vec<f64>; 3],
}

impl ToRgb {
    /// For spectra on `grid_nm`, with `white` (on the same grid, absolute) as the reference white;
    /// [`ToRgb::rgb`] then takes spectra relative to it, so all ones is `R = G = B = 1`.
    pub fn new(grid_nm: &[f64], white: &[f64]) -> Result<Self, RenderError> {
        Self::with_white(grid_nm, white, WhitePoint::Sunlight)
    }

    /// For spectra on `grid_nm` relative to `reference` (the sunlight at the fog, absolute, on the
    /// same grid), with `white_point` as the picture's white: with [`WhitePoint::Sunlight`] all
    /// ones is `R = G = B = 1`; with [`WhitePoint::D65`] all ones is the sunlight's own colour at
    /// `Y = 1`.
    pub fn with_white(
        grid_nm: &[f64],
        white: &[f64],
        white_point: WhitePoint,
    ) -> Result<Self, RenderError> {
        let adaptation = match white_point {
            WhitePoint::Sunlight => Adaptation::ToReference,
            WhitePoint::D65 => Adaptation::None,
        };
        let p = SrgbPipeline::with(grid_nm, white, Integration::CellMean, adaptation)?;
        let n = grid_nm.len();
        let mut rows = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut e = vec![0.0; n];
        for i in 0..n {
            e[i] = white[i];
            let c = p.linear_srgb(&e)?;
            rows[0][i] = c.r;
            rows[1][i] = c.g;
            rows[2][i] = c.b;
            e[i] = 0.0;
        }
        Ok(Self { rows })
    }

    /// Linear sRGB (unclipped) of `relative`, a spectrum divided by the white.
    #[inline]
    pub fn rgb(&self, relative: &[f64]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (c, row) in out.iter_mut().zip(&self.rows) {
            *c = row.iter().zip(relative).map(|(a, b)| a * b).sum();
        }
        out
    }
}

/// How linear sRGB becomes the [0, 1] a PNG holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tone {
    /// Hue-preserving highlight compression (the default): negative components clip at 0; then a
    /// colour whose largest component `M` exceeds [`SHOULDER`] is scaled as a whole by `f(M)/M`,
    /// `f(M) = s + (1 − s)(1 − exp(−(M − s)/(1 − s)))`, which meets the identity with slope 1 at
    /// `s` and tends to 1. The ratios R : G : B stay, so chromaticity and CIELAB hue stay.
    #[default]
    Compress,
    /// Each component clipped to [0, 1], linear below (a saturated colour above 1 turns towards
    /// white, and its hue shifts).
    Clip,
}

/// Where [`Tone::Compress`]'s shoulder starts: the largest linear component left unchanged.
pub const SHOULDER: f64 = 0.8;

impl Tone {
    /// The name written in requests: `compress` or `clip`.
    pub fn name(self) -> &'static str {
        match self {
            Tone::Compress => "compress",
            Tone::Clip => "clip",
        }
    }

    /// Linear sRGB (exposed, unclipped) to linear display values in [0, 1].
    #[inline]
    pub fn apply(self, c: [f64; 3]) -> [f64; 3] {
        let c = c.map(|v| if v.is_finite() { v.max(0.0) } else { 0.0 });
        match self {
            Tone::Clip => c.map(|v| v.min(1.0)),
            Tone::Compress => {
                let m = c[0].max(c[1]).max(c[2]);
                if m <= SHOULDER {
                    return c;
                }
                let s = SHOULDER;
                let f = s + (1.0 - s) * (-(-(m - s) / (1.0 - s)).exp_m1());
                c.map(|v| (v * (f / m)).min(1.0))
            }
        }
    }
}

/// Luminance of linear sRGB.
#[inline]
pub fn luminance(c: [f32; 3]) -> f64 {
    LUMA[0] * c[0] as f64 + LUMA[1] * c[1] as f64 + LUMA[2] * c[2] as f64
}

/// The factor that the exposure applies to the linear values of `pixels`.
pub fn exposure_scale(pixels: &[[f32; 3]], exposure: Exposure) -> f64 {
    match exposure {
        Exposure::Fixed(k) => k,
        Exposure::Auto { percentile, target } => {
            let mut y: Vec<f64> = pixels.iter().map(|&c| luminance(c)).collect();
            if y.is_empty() {
                return 1.0;
            }
            let k = ((percentile / 100.0) * (y.len() - 1) as f64).round() as usize;
            let (_, v, _) = y.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
            if *v > 0.0 { target / *v } else { 1.0 }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_white_is_white_and_proportional_spectra_are_grey() {
        let grid: Vec<f64> = (0..41).map(|k| 380.0 + 10.0 * k as f64).collect();
        let white: Vec<f64> = grid.iter().map(|l| 1.0 + (l - 380.0) / 400.0).collect();
        let m = ToRgb::new(&grid, &white).unwrap();
        let c = m.rgb(&vec![1.0; grid.len()]);
        for v in c {
            assert!((v - 1.0).abs() < 1e-9, "{c:?}");
        }
        let c = m.rgb(&vec![0.3; grid.len()]);
        assert!(
            (c[0] - 0.3).abs() < 1e-9 && (c[2] - 0.3).abs() < 1e-9,
            "{c:?}"
        );
    }

    #[test]
    fn auto_exposure_maps_the_percentile_to_the_target() {
        let px: Vec<[f32; 3]> = (1..=100).map(|k| [k as f32; 3]).collect();
        let s = exposure_scale(
            &px,
            Exposure::Auto {
                percentile: 50.0,
                target: 0.5,
            },
        );
        assert!(
            (s * 51.0 - 0.5).abs() < 1e-6 || (s * 50.0 - 0.5).abs() < 1e-6,
            "{s}"
        );
    }
}
