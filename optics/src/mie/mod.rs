//! Lorenz–Mie theory for a homogeneous sphere: the exact reference every other method is measured
//! against.
//!
//! * [`MieCoefficients`]: aₙ, bₙ and the efficiencies ([`Efficiencies`]: Qext, Qsca, Qabs, Qback, g).
//! * [`AngleSet`]: scattering angles prepared once, reused for every sphere.
//! * [`BatchEvaluator`]: many spheres at once against a [`BatchTable`] of πₙ, τₙ (the table builder's
//!   path).
//! * [`Mie`]: a reusable evaluator — coefficients and S1, S2 at an angle set, without allocating after
//!   the first call. [`mie`] is the one-shot form.
//!
//! Domain: size parameter x ∈ [1e-6, 1e5], Re m ∈ [0.5, 10], Im m ∈ [0, 10] (κ ≥ 0 absorbs). Outside
//! it, or for non-finite input, every function returns [`OpticsError`]; inside it, every number is
//! finite. Conventions as in the crate docs (Bohren & Huffman amplitudes, m = n + iκ).
//!
//! ```
//! use glory_optics::mie::{mie, AngleSet};
//! use num_complex::Complex64;
//!
//! let angles = AngleSet::linspace_deg(0.0, 180.0, 181)?;
//! let r = mie(10.0, Complex64::new(1.33, 1e-8), &angles)?;
//! // The optical theorem: Qext = 4 Re S(0°) / x².
//! assert!((r.efficiencies.qext - 4.0 * r.s1[0].re / 100.0).abs() < 1e-12);
//! # Ok::<(), glory_optics::OpticsError>(())
//! ```

mod amplitudes;
mod angles;
mod angular_table;
mod batch;
mod coefficient_lanes;
mod coefficients;
mod logderiv;

pub use angles::{AngleSet, MAX_ANGLES, cos_deg, linspace};
pub use angular_table::{AngularTable, MAX_TABLE_BYTES};
pub(crate) use batch::trimmed_terms;
pub use batch::{BatchEvaluator, BatchTable};
pub use coefficients::{Efficiencies, MieCoefficients, check_domain, wiscombe_terms};

use num_complex::Complex64;

use crate::OpticsError;

/// Smallest size parameter in the validated domain.
pub const X_MIN: f64 = 1e-6;
/// Largest size parameter in the validated domain.
pub const X_MAX: f64 = 1e5;
/// Smallest real part of the relative refractive index.
pub const M_RE_MIN: f64 = 0.5;
/// Largest real part of the relative refractive index.
pub const M_RE_MAX: f64 = 10.0;
/// Smallest imaginary part (κ = 0: no absorption).
pub const M_IM_MIN: f64 = 0.0;
/// Largest imaginary part.
pub const M_IM_MAX: f64 = 10.0;

/// Size parameter x = 2π r N / λ for radius and vacuum wavelength in the same unit, medium index N.
pub fn size_parameter(radius: f64, wavelength: f64, medium_index: f64) -> f64 {
    2.0 * std::f64::consts::PI * radius * medium_index / wavelength
}

/// Everything the engine computes for one sphere at a set of angles.
#[derive(Debug, Clone, PartialEq)]
pub struct MieResult {
    /// Size parameter.
    pub x: f64,
    /// Relative refractive index, n + iκ.
    pub m: Complex64,
    /// Number of terms of the series used.
    pub terms: usize,
    /// Efficiencies and asymmetry parameter.
    pub efficiencies: Efficiencies,
    /// S1 at each angle of the set, in its order.
    pub s1: Vec<Complex64>,
    /// S2 at each angle of the set, in its order.
    pub s2: Vec<Complex64>,
}

/// A reusable evaluator: keeps the coefficient and order buffers between spheres, so that evaluating
/// many spheres allocates nothing after the first. One per thread.
#[derive(Default)]
pub struct Mie {
    coefficients: MieCoefficients,
    orders: Vec<amplitudes::Order>,
}

impl Mie {
    /// A new evaluator with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Compute the coefficients for (x, m) and S1, S2 at `angles` into `s1`, `s2` (each
    /// `angles.len()` long); returns the coefficients, from which efficiencies follow.
    pub fn evaluate(
        &mut self,
        x: f64,
        m: Complex64,
        angles: &AngleSet,
        s1: &mut [Complex64],
        s2: &mut [Complex64],
    ) -> Result<&MieCoefficients, OpticsError> {
        check_outputs(angles, s1, s2)?;
        self.coefficients.compute(x, m)?;
        amplitudes::prepare_orders(&self.coefficients, &mut self.orders);
        amplitudes::sums(&self.orders, angles, s1, s2);
        Ok(&self.coefficients)
    }

    /// As [`Mie::evaluate`], with πₙ, τₙ read from `table`, which must have been built for `angles`
    /// with at least as many orders as this sphere needs (`MieCoefficients::terms`; a table built
    /// with [`max_terms`] for the largest x suffices).
    pub fn evaluate_with_table(
        &mut self,
        x: f64,
        m: Complex64,
        angles: &AngleSet,
        table: &AngularTable,
        s1: &mut [Complex64],
        s2: &mut [Complex64],
    ) -> Result<&MieCoefficients, OpticsError> {
        check_outputs(angles, s1, s2)?;
        self.coefficients.compute(x, m)?;
        if self.coefficients.terms() > table.n_max() {
            return Err(OpticsError::InvalidList {
                name: "angular table",
                reason: format!(
                    "x = {x} needs {} orders, the table has {}",
                    self.coefficients.terms(),
                    table.n_max()
                ),
            });
        }
        amplitudes::prepare_orders(&self.coefficients, &mut self.orders);
        amplitudes::sums_with_table(&self.orders, angles, table, s1, s2);
        Ok(&self.coefficients)
    }

    /// The coefficients of the last sphere evaluated.
    pub fn coefficients(&self) -> &MieCoefficients {
        &self.coefficients
    }
}

/// The output slices must hold one value per angle.
fn check_outputs(angles: &AngleSet, s1: &[Complex64], s2: &[Complex64]) -> Result<(), OpticsError> {
    if s1.len() != angles.len() || s2.len() != angles.len() {
        return Err(OpticsError::InvalidList {
            name: "s1/s2",
            reason: format!("output slices must have {} elements", angles.len()),
        });
    }
    Ok(())
}

/// An upper bound on the number of terms [`MieCoefficients`] keeps for size parameters up to `x`: the
/// size of an [`AngularTable`] that serves every sphere up to `x`.
pub fn max_terms(x: f64) -> usize {
    coefficients::max_order(x)
}

/// One sphere, one call: coefficients, efficiencies and S1, S2 at `angles`.
pub fn mie(x: f64, m: Complex64, angles: &AngleSet) -> Result<MieResult, OpticsError> {
    let mut s1 = vec![Complex64::new(0.0, 0.0); angles.len()];
    let mut s2 = s1.clone();
    let mut eval = Mie::new();
    let c = eval.evaluate(x, m, angles, &mut s1, &mut s2)?;
    Ok(MieResult {
        x,
        m,
        terms: c.terms(),
        efficiencies: c.efficiencies(),
        s1,
        s2,
    })
}

/// S1, S2 at `angles` from coefficients already computed (for example, with a different angle set).
pub fn amplitudes(
    coefficients: &MieCoefficients,
    angles: &AngleSet,
) -> (Vec<Complex64>, Vec<Complex64>) {
    let mut orders = Vec::new();
    amplitudes::prepare_orders(coefficients, &mut orders);
    let mut s1 = vec![Complex64::new(0.0, 0.0); angles.len()];
    let mut s2 = s1.clone();
    amplitudes::sums(&orders, angles, &mut s1, &mut s2);
    (s1, s2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reading πₙ, τₙ from a table gives the recurrence's S1, S2.
    #[test]
    fn table_and_recurrence_agree() {
        let deg: Vec<f64> = (0..=60)
            .map(|i| 3.0 * i as f64)
            .chain([12.5, 170.25])
            .collect();
        let angles = AngleSet::from_degrees(&deg).unwrap();
        let table = AngularTable::new(&angles, max_terms(400.0)).unwrap();
        let mut eval = Mie::new();
        let n = angles.len();
        let (mut a1, mut a2) = (vec![Complex64::default(); n], vec![Complex64::default(); n]);
        let (mut b1, mut b2) = (a1.clone(), a2.clone());
        for x in [0.5, 37.0, 400.0] {
            let m = Complex64::new(1.33, 1e-4);
            eval.evaluate(x, m, &angles, &mut a1, &mut a2).unwrap();
            eval.evaluate_with_table(x, m, &angles, &table, &mut b1, &mut b2)
                .unwrap();
            let scale = a1[0].norm();
            for i in 0..n {
                assert!(
                    (a1[i] - b1[i]).norm() < 1e-12 * scale,
                    "x={x} S1 at {}",
                    deg[i]
                );
                assert!(
                    (a2[i] - b2[i]).norm() < 1e-12 * scale,
                    "x={x} S2 at {}",
                    deg[i]
                );
            }
        }
        let short = AngularTable::new(&angles, 10).unwrap();
        assert!(
            eval.evaluate_with_table(
                400.0,
                Complex64::new(1.33, 0.0),
                &angles,
                &short,
                &mut b1,
                &mut b2
            )
            .is_err()
        );
    }

    /// The vector builds and the baseline build agree to rounding.
    #[test]
    fn dispatched_kernel_matches_baseline() {
        let angles =
            AngleSet::from_degrees(&[0.0, 1.0, 30.0, 90.0, 150.0, 179.0, 180.0, 45.5, 100.0])
                .unwrap();
        let c = MieCoefficients::new(300.0, Complex64::new(1.33, 1e-3)).unwrap();
        let mut orders = Vec::new();
        amplitudes::prepare_orders(&c, &mut orders);
        let n = angles.len();
        let (mut a1, mut a2) = (vec![Complex64::default(); n], vec![Complex64::default(); n]);
        let (mut b1, mut b2) = (a1.clone(), a2.clone());
        amplitudes::sums(&orders, &angles, &mut a1, &mut a2);
        amplitudes::sums_baseline(&orders, &angles, &mut b1, &mut b2);
        let scale = a1[0].norm();
        for i in 0..n {
            assert!((a1[i] - b1[i]).norm() < 1e-12 * scale, "S1 at {i}");
            assert!((a2[i] - b2[i]).norm() < 1e-12 * scale, "S2 at {i}");
        }
    }
}
