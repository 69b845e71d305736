//! The glory blurred by the sun's disk: P11(λ, γ) convolved with a uniform disk of the sun's angular
//! radius, on a uniform 1-D grid of γ = 180° − θ, once per table (never per pixel).
//!
//! In parallel light from a point the scattered radiance in the direction at angle γ from the
//! antisolar point is ∝ P11(γ). From a disk of angular radius ρ and uniform radiance, each point of
//! the disk contributes its own antisolar point, so the radiance is the average of P11 over the disk
//! shifted to γ: `P̄(γ) = (1/πρ²) ∫_{|u|≤ρ} P11(|γ⃗ + u⃗|) d²u` (small angles, flat sky patch).
//! Limb darkening is ignored (a uniform disk, as MiePlot's "solar disk" option). The quadrature is
//! the midpoint rule on 8 equal-area annuli × 16 azimuths over the half disk (the integrand is
//! symmetric in azimuth), exact for the disk's area; rings have periods ≳ 0.3° for drops ≤ 50 µm,
//! so 128 points over a 0.27° radius resolve them (the tests bound the error on a ramp).

use rayon::prelude::*;

use super::RenderError;
use super::droplets::Droplets;

const ANNULI: usize = 8;
const AZIMUTHS: usize = 16;

/// P̄(λ, γ) on `γ_k = k · step_deg`, k = 0..n, row-major `[wavelength][k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BlurredPhase {
    /// Grid step in γ, degrees.
    pub step_deg: f64,
    /// Number of γ samples per wavelength.
    pub n: usize,
    /// Values, `[wavelength][k]`.
    pub values: Vec<f64>,
}

impl BlurredPhase {
    /// Convolve `d`'s P11 with a disk of angular diameter `diameter_deg` (0: no blur) for
    /// γ in `[0, gamma_max_deg]` at `step_deg`. The table must cover θ down to
    /// 180° − gamma_max − diameter/2.
    pub fn new(
        d: &Droplets,
        diameter_deg: f64,
        gamma_max_deg: f64,
        step_deg: f64,
    ) -> Result<Self, RenderError> {
        Self::blur(d, &d.p11, diameter_deg, gamma_max_deg, step_deg, false)
    }

    /// The polarised part of single scattering, blurred by the sun's disk: `Q̄(λ, γ)`, the average
    /// over the disk of `−P12 = DoLP · P11` at each disk point's own antisolar offset `γ⃗ + u⃗`,
    /// times `cos 2Δφ`, where `Δφ` is the angle between that point's scattering plane and the
    /// pixel's (the plane through the antisolar point and the pixel, `γ⃗`): the Stokes Q of the
    /// blurred light in the pixel's own frame (its U averages to zero by symmetry). A polariser
    /// at angle α to the pixel's scattering plane passes `½ (P̄ − Q̄ cos 2α)`. Same grid and
    /// coverage as [`BlurredPhase::new`].
    pub fn polarised(
        d: &Droplets,
        diameter_deg: f64,
        gamma_max_deg: f64,
        step_deg: f64,
    ) -> Result<Self, RenderError> {
        let minus_p12: Vec<f64> = d.p11.iter().zip(&d.dolp).map(|(p, q)| p * q).collect();
        Self::blur(d, &minus_p12, diameter_deg, gamma_max_deg, step_deg, true)
    }

    /// `values` (on `d`'s grids) averaged over the disk; `polarised`: times `cos 2Δφ`.
    fn blur(
        d: &Droplets,
        table: &[f64],
        diameter_deg: f64,
        gamma_max_deg: f64,
        step_deg: f64,
        polarised: bool,
    ) -> Result<Self, RenderError> {
        let rho = diameter_deg / 2.0;
        let needed = 180.0 - gamma_max_deg - rho;
        let (lo, hi) = (d.angles_deg[0], d.angles_deg[d.angles_deg.len() - 1]);
        if lo > needed + 1e-9 || hi < 180.0 - 1e-9 {
            return Err(RenderError(format!(
                "the table covers {lo}–{hi}°, the picture needs {needed:.3}–180° \
                 (its field of view and the sun's disk)"
            )));
        }
        let n = (gamma_max_deg / step_deg).ceil() as usize + 2;
        // Disk samples (offset radius, cos and sin of its azimuth), equal weights.
        let mut samples = Vec::with_capacity(ANNULI * AZIMUTHS);
        if rho > 0.0 {
            for i in 0..ANNULI {
                let r = rho * ((i as f64 + 0.5) / ANNULI as f64).sqrt();
                for j in 0..AZIMUTHS {
                    let phi = std::f64::consts::PI * (j as f64 + 0.5) / AZIMUTHS as f64;
                    samples.push((r, phi.cos(), phi.sin()));
                }
            }
        } else {
            samples.push((0.0, 1.0, 0.0));
        }
        let nw = d.wavelengths_nm.len();
        let na = d.angles_deg.len();
        let mut values = vec![0.0; nw * n];
        // On a uniform angle grid (what the CLI asks for) the lookup is an index, not a search.
        let a = &d.angles_deg;
        let h = (hi - lo) / (na - 1) as f64;
        let uniform = a
            .iter()
            .enumerate()
            .all(|(k, &t)| (t - (lo + k as f64 * h)).abs() <= 1e-9 * hi.abs().max(1.0));
        let p11_at = |i: usize, theta: f64| {
            let row = &table[i * na..(i + 1) * na];
            let k = a.partition_point(|&x| x <= theta).clamp(1, na - 1);
            let w = (theta - a[k - 1]) / (a[k] - a[k - 1]);
            row[k - 1] + w * (row[k] - row[k - 1])
        };
        values.par_chunks_mut(n).enumerate().for_each(|(i, out)| {
            let row = &table[i * na..(i + 1) * na];
            let p_at = |theta: f64| -> f64 {
                let t = theta.clamp(lo, hi);
                if uniform {
                    let x = (t - lo) / h;
                    let k = (x as usize).min(na - 2);
                    let w = x - k as f64;
                    row[k] + w * (row[k + 1] - row[k])
                } else {
                    p11_at(i, t)
                }
            };
            for (k, o) in out.iter_mut().enumerate() {
                let g = k as f64 * step_deg;
                let acc: f64 = samples
                    .iter()
                    .map(|&(r, c, s)| {
                        let v2 = (g * g + r * r + 2.0 * g * r * c).max(0.0);
                        let p = p_at(180.0 - v2.sqrt());
                        if !polarised {
                            p
                        } else if v2 > 0.0 {
                            // cos 2Δφ of γ⃗ + u⃗ = (g + r c, r s) against γ⃗ = (g, 0).
                            let (x, y) = (g + r * c, r * s);
                            p * (x * x - y * y) / v2
                        } else {
                            0.0
                        }
                    })
                    .sum();
                *o = acc / samples.len() as f64;
            }
        });
        Ok(Self {
            step_deg,
            n,
            values,
        })
    }

    /// Index and weight of γ on the grid (clamped to the last interval).
    #[inline]
    pub fn locate(&self, gamma_deg: f64) -> (usize, f64) {
        let x = (gamma_deg / self.step_deg).max(0.0);
        let k = (x as usize).min(self.n - 2);
        (k, (x - k as f64).min(1.0))
    }

    /// P̄ at wavelength index `i` and γ.
    pub fn at(&self, i: usize, gamma_deg: f64) -> f64 {
        let (k, w) = self.locate(gamma_deg);
        let row = &self.values[i * self.n..(i + 1) * self.n];
        row[k] + w * (row[k + 1] - row[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_phase_function_is_unchanged_by_the_blur() {
        let angles: Vec<f64> = (0..=100).map(|k| 170.0 + 0.1 * k as f64).collect();
        let d = Droplets::constant(&[500.0, 600.0], &angles, 3.0, 1.0, 0.8);
        let b = BlurredPhase::new(&d, 0.533, 9.0, 0.05).unwrap();
        assert!(b.values.iter().all(|v| (v - 3.0).abs() < 1e-12));
    }

    #[test]
    fn a_linear_ramp_in_gamma_is_smoothed_only_near_the_centre() {
        // P11 = γ (degrees): away from γ = 0 the disk average of |γ⃗ + u⃗| is γ + ρ²/(8γ) to leading
        // order; at γ = 0 it is the mean distance from a disk's centre, 2ρ/3.
        let angles: Vec<f64> = (0..=200).map(|k| 170.0 + 0.05 * k as f64).collect();
        let mut d = Droplets::constant(&[500.0, 600.0], &angles, 0.0, 1.0, 0.8);
        let na = angles.len();
        for i in 0..2 {
            for (k, a) in angles.iter().enumerate() {
                d.p11[i * na + k] = 180.0 - a;
            }
        }
        let rho = 0.2665;
        let b = BlurredPhase::new(&d, 2.0 * rho, 9.0, 0.05).unwrap();
        assert!(
            (b.at(0, 0.0) - 2.0 * rho / 3.0).abs() < 2e-3,
            "{}",
            b.at(0, 0.0)
        );
        let g = 5.0;
        assert!(
            (b.at(1, g) - (g + rho * rho / (8.0 * g))).abs() < 2e-5,
            "{}",
            b.at(1, g)
        );
    }

    #[test]
    fn a_table_too_narrow_for_the_picture_is_refused() {
        let angles: Vec<f64> = (0..=10).map(|k| 175.0 + 0.5 * k as f64).collect();
        let d = Droplets::constant(&[500.0, 600.0], &angles, 1.0, 1.0, 0.8);
        assert!(BlurredPhase::new(&d, 0.533, 5.0, 0.05).is_err());
        assert!(BlurredPhase::new(&d, 0.533, 4.5, 0.05).is_ok());
    }
}
