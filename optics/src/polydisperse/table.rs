//! What a table holds: the size-averaged quantities of each wavelength ([`WavelengthResult`]), the
//! table of them ([`SizeAveragedTable`]), and the phase function and degree of polarisation formed
//! from the averaged intensities (PHYSICS.md §2; Bohren & Huffman 1983 eq. 13.3).

use crate::distribution::Moments;

/// Size-averaged quantities at one wavelength.
#[derive(Debug, Clone, PartialEq)]
pub struct WavelengthResult {
    /// Extinction cross-section per droplet, µm².
    pub cext_um2: f64,
    /// Scattering cross-section per droplet, µm².
    pub csca_um2: f64,
    /// Absorption cross-section per droplet, µm² (≥ 0, integrated directly).
    pub cabs_um2: f64,
    /// Single-scattering albedo ⟨C_sca⟩/⟨C_ext⟩.
    pub ssa: f64,
    /// Asymmetry parameter ⟨g C_sca⟩/⟨C_sca⟩.
    pub g: f64,
    /// Backscatter cross-section per steradian, dC_sca/dΩ at exactly 180°, µm²/sr.
    pub cback_um2_sr: f64,
    /// Phase function at each angle, ∫P11 dΩ = 4π.
    pub p11: Vec<f64>,
    /// −P12/P11 at each angle.
    pub dolp: Vec<f64>,
    /// The largest ratio, over angles and cross-sections, of the error estimate to the value.
    pub error_estimate: f64,
    /// Number of radii (Mie evaluations) used.
    pub radii: usize,
    /// Σ over those radii of the series terms kept (both stages of the refinement).
    pub terms: u64,
    /// The (term × angle × radius) work of the angular sums: each radius's terms times the angle
    /// evaluations ([`AngleSet::evaluations`]) of the stage that evaluated it (the proxy stage's
    /// subset or every angle).
    ///
    /// [`AngleSet::evaluations`]: crate::mie::AngleSet::evaluations
    pub work: f64,
}

/// A computed table, in physics terms (the format crate stores it).
#[derive(Debug, Clone, PartialEq)]
pub struct SizeAveragedTable {
    /// One result per requested wavelength, in order.
    pub wavelengths: Vec<WavelengthResult>,
    /// Moments of the distribution.
    pub moments: Moments,
    /// The largest error estimate over all wavelengths.
    pub error_estimate: f64,
}

/// A wavelength's result from the size-averaged i1, i2 (µm², per angle) and the five cross-section
/// sums (C_ext, C_sca, C_abs, g·C_sca, C_back): P11 = 2π (i1 + i2) / C_sca (i = |S|²/k², so
/// ∫P11 dΩ = 4π; Bohren & Huffman 1983 conventions), and −P12/P11 = (i1 − i2)/(i1 + i2).
pub(crate) fn finish_wavelength(
    i1: &[f64],
    i2: &[f64],
    cross: &[f64],
    error_estimate: f64,
    radii: usize,
    terms: u64,
    work: f64,
) -> WavelengthResult {
    let [cext, csca, cabs, gcsca, cback] = [cross[0], cross[1], cross[2], cross[3], cross[4]];
    let p11 = i1
        .iter()
        .zip(i2)
        .map(|(a, b)| {
            if csca > 0.0 {
                2.0 * std::f64::consts::PI * (a + b) / csca
            } else {
                0.0
            }
        })
        .collect();
    let dolp = i1
        .iter()
        .zip(i2)
        .map(|(a, b)| if a + b > 0.0 { (a - b) / (a + b) } else { 0.0 })
        .collect();
    WavelengthResult {
        cext_um2: cext,
        csca_um2: csca,
        cabs_um2: cabs,
        ssa: if cext > 0.0 { csca / cext } else { 1.0 },
        g: if csca > 0.0 { gcsca / csca } else { 0.0 },
        cback_um2_sr: cback,
        p11,
        dolp,
        error_estimate,
        radii,
        terms,
        work,
    }
}
