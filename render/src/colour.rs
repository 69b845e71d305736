//! Colour: per-pixel spectra to linear sRGB, and the exposure.
//!
//! The chain is optics' [`SrgbPipeline`]: CIE 1931 2° XYZ relative to the reference white, Bradford
//! adaptation of that white to D65, the IEC 61966-2-1 matrix. The reference white is the sun's
//! spectrum at the fog's top, so a white cloud (a spectrum proportional to the sunlight that reaches
//! it) comes out neutral, as the eye adapted to that light sees it. The pipeline is linear in the
//! spectrum, so it is reduced once to a 3 × N matrix (its response to each wavelength's sample) and a
//! pixel costs 3N multiply-adds.
//!
//! Exposure: automatic by default, scaling so that a percentile of the image's luminance (Y of linear
//! sRGB, Rec. 709 weights) maps to a target; or a fixed factor on the radiance relative to the white.

use glory_optics::colour::SrgbPipeline;

use super::RenderError;
use super::scene::Exposure;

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
        let p = SrgbPipeline::new(grid_nm, white)?;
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
