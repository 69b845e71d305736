//! The droplets' optical properties as the renderer uses them: per wavelength the extinction
//! cross-section, single-scattering albedo, asymmetry parameter, and the phase function P11 on an
//! angle grid, normalised ∫ P11 dΩ = 4π (format/SPEC.md). Built from a [`glory_format::Table`], or
//! directly (tests use a wavelength-independent one).

use glory_format::Table;

use super::RenderError;

/// Size-averaged optical properties on a wavelength × angle grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Droplets {
    /// Wavelengths, nm, strictly increasing, within 360–830 nm (the colour-matching functions).
    pub wavelengths_nm: Vec<f64>,
    /// Scattering angles θ, degrees, strictly increasing.
    pub angles_deg: Vec<f64>,
    /// P11, row-major `[wavelength][angle]`, ∫ P11 dΩ = 4π.
    pub p11: Vec<f64>,
    /// Degree of linear polarisation −P12/P11, same layout (positive: polarised perpendicular to
    /// the scattering plane; format/SPEC.md).
    pub dolp: Vec<f64>,
    /// ⟨C_ext⟩ per wavelength, µm².
    pub cext_um2: Vec<f64>,
    /// Single-scattering albedo per wavelength.
    pub ssa: Vec<f64>,
    /// Asymmetry parameter ⟨cos θ⟩ per wavelength.
    pub g: Vec<f64>,
    /// The whole phase function, as Legendre moments, from a coarser table of the same droplets
    /// over the whole sphere ([`Droplets::with_sphere`]), for the multiple scattering when this
    /// table is a slice.
    pub sphere: Option<SphereMoments>,
}

/// Legendre moments χ₀..χ_L of P11 (χ₀ = 1) on a wavelength grid of their own.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereMoments {
    /// Wavelengths, nm, increasing.
    pub wavelengths_nm: Vec<f64>,
    /// `moments[i][l]`.
    pub moments: Vec<Vec<f64>>,
}

impl SphereMoments {
    /// The moments at `wavelength_nm`, linear in wavelength between the grid's (clamped at its ends).
    pub fn at(&self, wavelength_nm: f64) -> Vec<f64> {
        let w = &self.wavelengths_nm;
        let n = w.len();
        if n == 1 || wavelength_nm <= w[0] {
            return self.moments[0].clone();
        }
        if wavelength_nm >= w[n - 1] {
            return self.moments[n - 1].clone();
        }
        let k = w.partition_point(|&x| x <= wavelength_nm).clamp(1, n - 1);
        let t = (wavelength_nm - w[k - 1]) / (w[k] - w[k - 1]);
        self.moments[k - 1]
            .iter()
            .zip(&self.moments[k])
            .map(|(a, b)| a + t * (b - a))
            .collect()
    }
}

impl Droplets {
    /// The renderer's view of a table.
    pub fn from_table(t: &Table) -> Result<Self, RenderError> {
        let d = Self {
            wavelengths_nm: t.wavelengths_nm.clone(),
            angles_deg: t.angles_deg.clone(),
            p11: t.p11.clone(),
            dolp: t.dolp.clone(),
            cext_um2: t.cext_um2.clone(),
            ssa: t.ssa.clone(),
            g: t.g.clone(),
            sphere: None,
        };
        d.validate()?;
        Ok(d)
    }

    /// These droplets with the whole phase function taken from `sphere`, a table of the same
    /// droplets whose angles cover 0–180° (coarser in angle, wavelength and tolerance: only its
    /// first Legendre moments are used, by the multiple scattering).
    pub fn with_sphere(mut self, sphere: &Droplets) -> Result<Self, RenderError> {
        if !crate::light::covers_sphere(sphere) {
            return Err(RenderError(
                "the multiple-scattering table must cover scattering angles 0–180°".into(),
            ));
        }
        let l_max = 2 * crate::multiple::STREAMS_PER_HEMISPHERE;
        let na = sphere.angles_deg.len();
        let moments = (0..sphere.wavelengths_nm.len())
            .map(|i| {
                crate::multiple::legendre_moments(
                    &sphere.angles_deg,
                    &sphere.p11[i * na..(i + 1) * na],
                    l_max,
                )
            })
            .collect::<Result<_, _>>()?;
        self.sphere = Some(SphereMoments {
            wavelengths_nm: sphere.wavelengths_nm.clone(),
            moments,
        });
        Ok(self)
    }

    /// A wavelength-independent scatterer: the same P11 at every angle and wavelength, the same
    /// cross-section, albedo 1, asymmetry `g` and no polarisation (for tests of neutrality; not
    /// physical for P11 ≠ 1).
    pub fn constant(
        wavelengths_nm: &[f64],
        angles_deg: &[f64],
        p11: f64,
        cext_um2: f64,
        g: f64,
    ) -> Self {
        let n = wavelengths_nm.len();
        Self {
            wavelengths_nm: wavelengths_nm.to_vec(),
            angles_deg: angles_deg.to_vec(),
            p11: vec![p11; n * angles_deg.len()],
            dolp: vec![0.0; n * angles_deg.len()],
            cext_um2: vec![cext_um2; n],
            ssa: vec![1.0; n],
            g: vec![g; n],
            sphere: None,
        }
    }

    /// Check lengths, ordering and finiteness.
    pub fn validate(&self) -> Result<(), RenderError> {
        let (nw, na) = (self.wavelengths_nm.len(), self.angles_deg.len());
        if nw < 2 || na < 2 {
            return Err(RenderError(format!(
                "the table needs at least 2 wavelengths and 2 angles, has {nw} and {na}"
            )));
        }
        let increasing =
            |v: &[f64]| v.windows(2).all(|p| p[1] > p[0]) && v.iter().all(|x| x.is_finite());
        if !increasing(&self.wavelengths_nm) || !increasing(&self.angles_deg) {
            return Err(RenderError(
                "the table's grids must be finite and strictly increasing".into(),
            ));
        }
        if self.p11.len() != nw * na
            || self.dolp.len() != nw * na
            || self.cext_um2.len() != nw
            || self.ssa.len() != nw
            || self.g.len() != nw
        {
            return Err(RenderError(
                "the table's arrays do not match its grids".into(),
            ));
        }
        let ok = |v: &[f64]| v.iter().all(|x| x.is_finite() && *x >= 0.0);
        let polarisation = self
            .dolp
            .iter()
            .all(|x| x.is_finite() && x.abs() <= 1.0 + 1e-6);
        if !ok(&self.p11) || !ok(&self.cext_um2) || !ok(&self.ssa) || !polarisation {
            return Err(RenderError(
                "the table holds negative or non-finite values".into(),
            ));
        }
        Ok(())
    }

    /// P11 at wavelength index `i` and angle `theta_deg`, linear in angle; `None` outside the grid.
    pub fn p11_at(&self, i: usize, theta_deg: f64) -> Option<f64> {
        let a = &self.angles_deg;
        let n = a.len();
        if !(theta_deg >= a[0] && theta_deg <= a[n - 1]) {
            return None;
        }
        let k = a.partition_point(|&x| x <= theta_deg).clamp(1, n - 1);
        let (t0, t1) = (a[k - 1], a[k]);
        let w = (theta_deg - t0) / (t1 - t0);
        let row = &self.p11[i * n..(i + 1) * n];
        Some(row[k - 1] + w * (row[k] - row[k - 1]))
    }
}
