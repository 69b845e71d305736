//! Size-averaged scattering of a droplet population: what a table holds.
//!
//! For each wavelength the builder integrates, over the truncated, normalised size distribution n(r),
//!
//! ```text
//! ⟨C_ext⟩ = ∫ Qext πr² n dr,  ⟨C_sca⟩, ⟨C_abs⟩ likewise,  ⟨g C_sca⟩,  ⟨C_back⟩/4π = ∫ Qback πr²/(4π) n dr
//! ⟨i₁(θ)⟩ = ∫ |S1(θ)|²/k² n dr,   ⟨i₂(θ)⟩ = ∫ |S2(θ)|²/k² n dr     (k = 2πN/λ, µm⁻¹)
//! ```
//!
//! and reports the phase function P11(θ) = 4π·½(⟨i₁⟩ + ⟨i₂⟩)/⟨C_sca⟩ (so ∫P11 dΩ = 4π; PHYSICS.md §2,
//! the corrected eq. 12), the degree of linear polarisation −P12/P11 = (⟨i₁⟩ − ⟨i₂⟩)/(⟨i₁⟩ + ⟨i₂⟩)
//! (Bohren & Huffman 1983 eq. 13.3 sign), single-scattering albedo, asymmetry parameter and the
//! backscatter cross-section per steradian dC_sca/dΩ(180°).
//!
//! ## Choosing the radii
//! The integrand is not smooth in r: Mie resonances and the interference that makes the glory put
//! structure on scales of δx ≪ 1 near 180°. Uniform sampling needs ~40 000 radii for 1e-3 there.
//! The builder instead integrates adaptively **on what the table holds**: Gauss–Kronrod (7, 15) panels
//! in r, starting at width δx = [`INITIAL_PANEL_DX`] in size parameter, each giving an integral and an
//! error estimate |K15 − G7| for every tabulated quantity; panels are bisected, worst first, until for
//! every angle the summed error estimate of ⟨i₁ + i₂⟩ and for the cross-sections the summed estimate
//! is below `tolerance` times the value. The table reports the largest such ratio as its
//! `error_estimate`.
//!
//! ## Two stages
//! Most of the radii that refinement evaluates are parents it later bisects (about 45 % on the glory
//! slice). When the request has at least 2 × [`PROXY_ANGLES`] angles, the refinement above first runs
//! on [`PROXY_ANGLES`] of them, evenly spread (the *proxy stage*, where a radius costs little more
//! than its coefficients); then the panels it ended with are evaluated at every angle and refined
//! further on every angle, by the same rule, until the tolerance holds there. The reported estimate
//! is always the second stage's, on every requested angle.
//!
//! A proxy-stage panel born with an error estimate below [`SPECULATION_SCORE`] of the allowed error
//! is at once evaluated at every angle too, from the coefficients just computed for it; the second
//! stage takes that evaluation if the span survives (bit for bit what evaluating it there would
//! give), so it computes coefficients only for the remaining spans: on the glory slice 120 375
//! coefficient computations instead of 169 830, with no speculated panel split later.
//!
//! ## Angles
//! Dense angle grids are evaluated at fewer Chebyshev nodes in θ and interpolated exactly (every
//! size-averaged angular quantity is a cosine polynomial of bounded degree; [`AngleInterpolation`]):
//! 601 angles over 150–180° become 283 nodes at 550 nm (the 383 orders the sums use up to x = 343).
//! Each panel's error estimate is carried to
//! the requested angles by a local interpolation, the final i₁, i₂ by the exact one.
//!
//! ## Cost
//! Each radius costs its coefficients aₙ, bₙ (eight radii at once, one per vector lane:
//! `mie::coefficient_lanes`) and the angular sums at the evaluated angles. By default
//! ([`AngularKernel::Batched`]) πₙ, τₙ are tabulated once per table in a [`BatchTable`] and a panel's
//! 15 radii are summed together, a register-blocked matrix product (`mie::batch`); the sums stop at
//! terms below 1e-9·tolerance of the largest. Panels of a refinement round are evaluated in parallel
//! (rayon), [`WAVELENGTHS_AT_ONCE`] wavelengths at a time, with scratch buffers kept for the whole
//! build.
//!
//! ## Memory
//! Bounded whatever the request: each wavelength's table of πₙ ± τₙ is at most
//! [`BATCH_TABLE_MAX_BYTES`] (256 MiB; beyond it the builder falls back to the recurrence, which
//! needs no table: 16 bytes × (evaluated angles rounded up to 16) × (n_max rounded up to even + 2),
//! e.g. 2 MB for the 283 nodes of 601 angles at x ≤ 343), the proxy stage's is smaller; the map from
//! nodes to requested angles at most [`INTERPOLATION_MAX_BYTES`] (64 MiB; 1.5 MB for 601 angles);
//! each thread holds 15 × angles × 32 bytes of amplitudes; one wavelength's panels hold at most
//! `max_panels × (3·angles + 7) × 8` bytes, and a proxy stage's at most that much more for the
//! full-angle panels it speculated (each counted against the same `max_panels`); two wavelengths are
//! in flight at once.

mod kronrod;

use num_complex::Complex64;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::OpticsError;
use crate::distribution::{Moments, TruncatedDistribution};
use crate::mie::{self, AngleSet, BatchEvaluator, BatchTable, Mie, MieCoefficients};

/// Width, in size parameter, of the initial panels. On the glory slice at tolerance 1e-3, before the
/// proxy stage, the radii needed were 117k (δx = 0.5), 107k (0.25), 102k (0.12), 121k (0.06): finer
/// starts waste nodes where the integrand is smooth, coarser ones waste the bisected parents. With
/// the proxy stage parents are cheap and what counts is the full-angle work: 3.48e9 term×angle×radius
/// at δx = 0.5 against 3.79e9 at 0.25 and 4.46e9 at 0.125 (BENCHMARKS.md §2).
pub const INITIAL_PANEL_DX: f64 = 0.5;
/// Angles of the proxy stage: a request with at least twice as many first refines its radius panels
/// on this many of its angles (every radius then costs its coefficients and a few sums), and only the
/// panels that stage ends with are evaluated at every angle and refined further (BENCHMARKS.md §2).
pub const PROXY_ANGLES: usize = 24;
/// Wavelengths integrated at once, each with its panels in parallel: one wavelength's last
/// refinement rounds hold few panels, and a second one fills the threads they leave idle (on the
/// 41-wavelength slice the two threads were busy 91 % of the wall time one at a time). Two, not
/// more: each wavelength in flight holds its panels (memory section of the module docs).
pub const WAVELENGTHS_AT_ONCE: usize = 2;
/// Smallest tolerance a table may ask for.
pub const TOLERANCE_MIN: f64 = 1e-6;
/// Largest tolerance a table may ask for.
pub const TOLERANCE_MAX: f64 = 0.1;
/// Default cap on panels per wavelength.
pub const DEFAULT_MAX_PANELS: usize = 20_000;
/// Largest [`BatchTable`] (πₙ, τₙ of the table's angles up to the largest x's order) the builder
/// makes; beyond it each radius runs the angular recurrence itself (slower, no table).
pub const BATCH_TABLE_MAX_BYTES: usize = 256 << 20;

/// The droplets' refractive index as a function of wavelength (m = n + iκ, κ ≥ 0 absorbing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IndexModel {
    /// The same index at every wavelength.
    Constant(Complex64),
    /// Liquid water at this temperature, [`crate::water::water_index`].
    Water { temperature_c: f64 },
}

impl IndexModel {
    /// The index at a vacuum wavelength in nm.
    pub fn at(&self, wavelength_nm: f64) -> Result<Complex64, OpticsError> {
        match *self {
            IndexModel::Constant(m) => Ok(m),
            IndexModel::Water { temperature_c } => {
                crate::water::water_index(wavelength_nm, temperature_c)
            }
        }
    }
}

/// Everything a table is computed from.
#[derive(Debug, Clone)]
pub struct TableRequest {
    /// The droplet population, truncated and normalised.
    pub distribution: TruncatedDistribution,
    /// Vacuum wavelengths, nm.
    pub wavelengths_nm: Vec<f64>,
    /// The droplets' refractive index.
    pub index: IndexModel,
    /// Real index of the medium N (x = 2πrN/λ, m relative = m/N).
    pub medium_index: f64,
    /// Scattering angles, degrees, in [0, 180].
    pub angles_deg: Vec<f64>,
    /// Relative accuracy asked of P11 at every angle and of the cross-sections.
    pub tolerance: f64,
    /// Cap on panels per wavelength (bounds memory and time); hitting it ends refinement early and the
    /// error estimate says how far it got.
    pub max_panels: usize,
    /// Width, in size parameter, of the initial panels ([`INITIAL_PANEL_DX`] by default).
    pub initial_panel_dx: f64,
}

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

/// What a request will cost, estimated before any Mie work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostEstimate {
    /// Radii over all wavelengths (initial panels × 15 × an allowance for refinement).
    pub radii: f64,
    /// Σ over radii of terms × angle evaluations: the inner-loop work.
    pub term_angle_products: f64,
    /// Seconds on one core of the reference machine (BENCHMARKS.md).
    pub core_seconds: f64,
}

/// Seconds per unit of the estimate's cost model, measured on this machine (BENCHMARKS.md §2.1, one
/// thread, the glory slice at tolerance 1e-3): per (term × angle × radius) of the batched sums, with
/// their rows, stores and the |S|² accumulation (≈ 0.13 ns for the kernel alone); and per term and
/// radius of the coefficient lanes (≈ 10 ns per lane and order, over the lanes' top order, which
/// runs past the terms). Used only for estimates; the test `estimate_follows_the_build` holds the
/// counted parts to the build's own counts.
const NS_PER_TERM_ANGLE: f64 = 0.18;
const NS_PER_TERM: f64 = 12.0;
/// Of the radii a wavelength evaluates, the share in the final panels, which the full stage sums at
/// every node (measured on the glory slice: 60 180 of 120 375 at 1e-3, 0.47–0.52 at 1e-2…1e-4); the
/// proxy stage sums all of them at its few angles.
const FINAL_SHARE: f64 = 0.5;
/// Radii per wavelength that refinement typically needs, as a multiple of the initial panels' nodes:
/// `0.75 · tolerance^−0.4 · δx₀/0.5`, fitted on the glory slice of BENCHMARKS.md (4.8× at 1e-2, 12× at
/// 1e-3 with δx₀ = 0.5; the final radii hardly depend on δx₀, so the multiple scales with it).
fn refinement_allowance(tolerance: f64, dx0: f64) -> f64 {
    (0.75 * tolerance.powf(-0.4) * dx0 / 0.5).max(1.0)
}

impl TableRequest {
    /// Check every field against its domain.
    pub fn validate(&self) -> Result<(), OpticsError> {
        if self.wavelengths_nm.is_empty() {
            return Err(OpticsError::InvalidList {
                name: "wavelengths_nm",
                reason: "needs at least one wavelength".into(),
            });
        }
        for &l in &self.wavelengths_nm {
            OpticsError::check_range("wavelengths_nm", l, 100.0, 100_000.0)?;
            let m = self.index.at(l)?;
            mie::check_domain(1.0, m / self.medium_index)?;
        }
        OpticsError::check_range("medium_index", self.medium_index, 1.0, 3.0)?;
        OpticsError::check_range("tolerance", self.tolerance, TOLERANCE_MIN, TOLERANCE_MAX)?;
        AngleSet::from_degrees(&self.angles_deg)?;
        let (_, r_max) = self.distribution.range();
        let l_min = self
            .wavelengths_nm
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let x_max = mie::size_parameter(r_max * 1000.0, l_min, self.medium_index);
        OpticsError::check_range("largest size parameter", x_max, 0.0, mie::X_MAX)?;
        OpticsError::check_range("initial_panel_dx", self.initial_panel_dx, 1e-4, 100.0)?;
        if self.max_panels == 0 {
            return Err(OpticsError::InvalidList {
                name: "max_panels",
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }

    /// The cost, estimated from the grid sizes and the size-parameter range alone, for the builder
    /// as it runs by default: every radius summed at the proxy stage's angles (when there is one),
    /// the final panels' radii at the Chebyshev nodes standing for the requested angles (or at the
    /// requested angles, where nodes would not be fewer), every radius's coefficients once.
    pub fn estimate(&self) -> Result<CostEstimate, OpticsError> {
        self.validate()?;
        let angles = AngleSet::from_degrees(&self.angles_deg)?;
        let evals = angles.evaluations().max(1) as f64;
        let proxy = if self.distribution.has_continuous()
            && proxy_degrees(&self.angles_deg, PROXY_ANGLES).is_some()
        {
            PROXY_ANGLES as f64
        } else {
            0.0
        };
        let sorted = sorted_distinct(&self.angles_deg);
        let (r_min, r_max) = self.distribution.range();
        let (mut radii, mut work, mut secs) = (0.0, 0.0, 0.0);
        for &l in &self.wavelengths_nm {
            let k = 2.0 * std::f64::consts::PI * self.medium_index / (l / 1000.0);
            let (x0, x1) = (k * r_min, k * r_max);
            let panels = ((x1 - x0) / self.initial_panel_dx).ceil().max(1.0);
            let n = if self.distribution.has_continuous() {
                panels * 15.0 * refinement_allowance(self.tolerance, self.initial_panel_dx)
            } else {
                self.distribution.atoms().len() as f64
            };
            // Terms grow like x: the mean over a uniform spread in x; the nodes follow the largest
            // order the sums use (`largest_summed_order`), about that count at x1.
            let terms_at = |x: f64| x + 4.05 * x.cbrt() + 2.0;
            let terms = terms_at(0.5 * (x0 + x1));
            let top = terms_at(x1).ceil() as usize;
            let full = interpolation_nodes(&sorted, self.angles_deg.len(), top)
                .map_or(evals, |c| c as f64);
            let units = if proxy > 0.0 {
                n * terms * (proxy + FINAL_SHARE * full)
            } else {
                n * terms * full
            };
            radii += n;
            work += units;
            secs += (units * NS_PER_TERM_ANGLE + n * terms * NS_PER_TERM) * 1e-9;
        }
        Ok(CostEstimate {
            radii,
            term_angle_products: work,
            core_seconds: secs,
        })
    }
}

/// One Gauss–Kronrod panel of one wavelength's integral.
struct Panel {
    a: f64,
    b: f64,
    /// Kronrod integrals: i1 (J), i2 (J), cext, csca, cabs, g·csca, cback.
    value: Vec<f64>,
    /// |K − G| of i1 + i2 (J), then of cext, csca.
    err: Vec<f64>,
    /// Σ of the series terms over the panel's radii.
    terms: u64,
    /// The same span at every angle of the full stage, evaluated from this panel's coefficients
    /// when it was born (proxy stage only; see [`SPECULATION_SCORE`]).
    full: Option<Box<Panel>>,
}

impl Panel {
    /// The panel's largest share of the allowed error, over the angles and cross-sections.
    fn score(&self, allowed: &[f64]) -> f64 {
        self.err
            .iter()
            .zip(allowed)
            .map(|(e, a)| e / a)
            .fold(0.0, f64::max)
    }
}

/// A proxy-stage panel born with an error estimate below this share of the allowed error is also
/// evaluated at every angle of the full stage at once, from the coefficients just computed for it,
/// and the full stage takes that evaluation if the span survives (exactly what evaluating the span
/// there would give: same nodes, same coefficient groups). Measured on the glory slice (tolerance
/// 1e-3): 87 % of the panels born in the proxy stage that survived it were born below 1e-3 and none
/// born below it was split later (of those born below 3e-3, 154 were); the full stage then computes
/// the coefficients of only the remaining spans. A panel speculated and later split costs its
/// full-angle sums in vain (counted in the work); a wrong guess costs time, never accuracy.
pub const SPECULATION_SCORE: f64 = 1e-3;

/// The full stage a proxy stage speculates for: its [`Wavelength`] and the current allowed errors of
/// the proxy's angles and cross-sections.
struct Speculation<'a, 'b> {
    full: &'a Wavelength<'b>,
    allowed: &'a [f64],
}

/// Number of cross-section quantities after the 2J angular ones.
const N_CROSS: usize = 5;

/// Per-thread scratch for evaluating radii (the default, empty, holds no buffers).
#[derive(Default)]
struct Scratch {
    mie: Mie,
    s1: Vec<Complex64>,
    s2: Vec<Complex64>,
    batch: BatchEvaluator,
    /// |S1|², |S2|² of a panel's 15 radii, radius-major (with a [`BatchTable`]; one radius's
    /// without).
    i1: Vec<f64>,
    i2: Vec<f64>,
    /// A panel's Gauss sums, one radius's integrand and the Kronrod − Gauss differences at the
    /// evaluated angles: kept, so that a panel allocates only what it keeps (its Kronrod sums and
    /// error estimates). Fresh buffers for every panel cost the builder 5 % in the allocator and in
    /// first-touch page faults.
    gauss: Vec<f64>,
    one: Vec<f64>,
    diff: Vec<f64>,
}

impl Scratch {
    /// The batch evaluator, and `i1`, `i2` as `len` intensities each. They only grow: the stages
    /// alternate between the proxy's few angles and the full stage's many on the same scratch, and
    /// shrinking would make every growth zero the buffers again.
    fn intensities(&mut self, len: usize) -> (&mut BatchEvaluator, &mut [f64], &mut [f64]) {
        if self.i1.len() < len {
            self.i1.resize(len, 0.0);
            self.i2.resize(len, 0.0);
        }
        (&mut self.batch, &mut self.i1[..len], &mut self.i2[..len])
    }
}

/// `buf` taken out of its scratch as `len` zeros (its allocation kept; put it back after).
fn take_zeroed(buf: &mut Vec<f64>, len: usize) -> Vec<f64> {
    let mut v = std::mem::take(buf);
    v.clear();
    v.resize(len, 0.0);
    v
}

/// Scratches kept for the whole build and lent to each parallel job. rayon's `map_init` makes a new
/// value for every job it splits a round of panels into, and a scratch holds about 1 MB of buffers
/// (the lanes', the rows', the amplitudes'), so making them afresh cost a build its allocation, the
/// zeroing and the first-touch page faults of those buffers again at every round.
#[derive(Default)]
struct ScratchPool(std::sync::Mutex<Vec<Scratch>>);

/// A scratch lent from a [`ScratchPool`], given back when dropped.
struct Lease<'a> {
    scratch: Scratch,
    pool: &'a ScratchPool,
}

impl Drop for Lease<'_> {
    fn drop(&mut self) {
        if let Ok(mut pool) = self.pool.0.lock() {
            pool.push(std::mem::take(&mut self.scratch));
        }
    }
}

/// The vectors of panels a stage has dropped (split parents, and their speculated full-stage
/// panels), for its new panels to reuse: a panel keeps about 10 kB of sums and error estimates, and
/// allocating them afresh while the parents are freed made the allocator hand memory back to the
/// system and fault it in again, round after round (6 % of a build).
#[derive(Default)]
struct VecPool(std::sync::Mutex<Vec<Vec<f64>>>);

impl VecPool {
    /// An empty vector, with room from a dropped panel where there is one.
    fn take(&self) -> Vec<f64> {
        let mut v = self
            .0
            .lock()
            .ok()
            .and_then(|mut p| p.pop())
            .unwrap_or_default();
        v.clear();
        v
    }

    /// `len` zeros.
    fn zeros(&self, len: usize) -> Vec<f64> {
        let mut v = self.take();
        v.resize(len, 0.0);
        v
    }

    /// A panel's vectors (and its speculated panel's) back to the pool.
    fn give(&self, p: Panel) {
        let Panel {
            value, err, full, ..
        } = p;
        if let Ok(mut pool) = self.0.lock() {
            pool.push(value);
            pool.push(err);
        }
        if let Some(f) = full {
            self.give(*f);
        }
    }
}

/// Everything fixed for one wavelength.
struct Wavelength<'a> {
    k: f64,
    dx0: f64,
    m: Complex64,
    angles: &'a AngleSet,
    /// πₙ, τₙ tabulated once per table, when it fits [`BATCH_TABLE_MAX_BYTES`].
    table: Option<&'a BatchTable>,
    /// Where the angular sums may stop ([`BatchEvaluator::with_term_cutoff`]).
    term_cutoff: f64,
    dist: &'a TruncatedDistribution,
    /// When `angles` are Chebyshev nodes standing for the requested angles: the map to them.
    interp: Option<&'a AngleInterpolation>,
    /// The build's scratches (every stage and wavelength uses the same term cutoff).
    pool: &'a ScratchPool,
    /// This stage's dropped panels' vectors.
    vecs: &'a VecPool,
}

impl Wavelength<'_> {
    /// An angular quantity at the evaluated angles, at the requested ones.
    fn at_requested(&self, v: &[f64]) -> Vec<f64> {
        match self.interp {
            Some(i) => i.apply(v),
            None => v.to_vec(),
        }
    }

    /// Accumulate `weight ×` the integrand at radius r into `value` (layout of [`Panel::value`]);
    /// returns the number of series terms used.
    fn add_radius(
        &self,
        r: f64,
        weight: f64,
        scratch: &mut Scratch,
        value: &mut [f64],
    ) -> Result<u64, OpticsError> {
        if weight == 0.0 {
            return Ok(0);
        }
        let x = self.k * r;
        let j = self.angles.len();
        let Scratch {
            mie,
            s1,
            s2,
            i1,
            i2,
            ..
        } = scratch;
        let c = mie.evaluate(x, self.m, self.angles, s1, s2)?;
        i1.clear();
        i1.extend(s1.iter().map(|s| s.norm_sqr()));
        i2.clear();
        i2.extend(s2.iter().map(|s| s.norm_sqr()));
        Ok(self.accumulate(r, weight, c, &i1[..j], &i2[..j], value))
    }

    /// `value += weight ×` the integrand of the sphere of radius r with coefficients `c` and
    /// intensities `i1` = |S1|², `i2` = |S2|²; returns its number of terms.
    fn accumulate(
        &self,
        r: f64,
        weight: f64,
        c: &MieCoefficients,
        i1: &[f64],
        i2: &[f64],
        value: &mut [f64],
    ) -> u64 {
        let e = c.efficiencies();
        let j = self.angles.len();
        let w_i = weight / (self.k * self.k);
        for (q, s) in value[..j].iter_mut().zip(i1) {
            *q += w_i * s;
        }
        for (q, s) in value[j..2 * j].iter_mut().zip(i2) {
            *q += w_i * s;
        }
        let area = std::f64::consts::PI * r * r * weight;
        let cross = &mut value[2 * j..];
        cross[0] += e.qext * area;
        cross[1] += e.qsca * area;
        cross[2] += e.qabs * area;
        cross[3] += e.g * e.qsca * area;
        cross[4] += e.qback * area / (4.0 * std::f64::consts::PI);
        c.terms() as u64
    }

    fn new_scratch(&self) -> Scratch {
        Scratch {
            mie: Mie::new(),
            s1: vec![Complex64::default(); self.angles.len()],
            s2: vec![Complex64::default(); self.angles.len()],
            batch: BatchEvaluator::new()
                .with_term_cutoff(self.term_cutoff)
                .without_coefficient_vectors(),
            i1: Vec::new(),
            i2: Vec::new(),
            gauss: Vec::new(),
            one: Vec::new(),
            diff: Vec::new(),
        }
    }

    /// A scratch from the build's pool (or a new one), its amplitudes sized for these angles.
    fn lease(&self) -> Lease<'_> {
        let pooled = self.pool.0.lock().ok().and_then(|mut p| p.pop());
        let mut scratch = pooled.unwrap_or_else(|| self.new_scratch());
        let a = self.angles.len();
        scratch.s1.resize(a, Complex64::default());
        scratch.s2.resize(a, Complex64::default());
        Lease {
            scratch,
            pool: self.pool,
        }
    }

    /// Integrate over one panel with the (7, 15) pair.
    fn panel(&self, a: f64, b: f64, scratch: &mut Scratch) -> Result<Panel, OpticsError> {
        let j = self.angles.len();
        if let Some(table) = self.table {
            // All 15 radii at once against the shared table (`mie::batch`).
            let xs = kronrod::nodes(a, b).map(|(r, _, _)| self.k * r);
            let (batch, i1, i2) = scratch.intensities(15 * j);
            batch.evaluate_intensities(&xs, self.m, table, i1, i2)?;
            return self.batched_panel(a, b, scratch);
        }
        let q = 2 * j + N_CROSS;
        let mut kron = self.vecs.zeros(q);
        let (mut gauss, mut one) = (
            take_zeroed(&mut scratch.gauss, q),
            take_zeroed(&mut scratch.one, q),
        );
        let mut terms = 0;
        for (r, wk, wg) in kronrod::nodes(a, b) {
            let pdf = self.dist.pdf(r)?;
            one.iter_mut().for_each(|v| *v = 0.0);
            terms += self.add_radius(r, pdf, scratch, &mut one)?;
            for i in 0..q {
                kron[i] += wk * one[i];
                gauss[i] += wg * one[i];
            }
        }
        let panel = self.finish_panel(a, b, kron, &gauss, terms, &mut scratch.diff);
        (scratch.gauss, scratch.one) = (gauss, one);
        Ok(panel)
    }

    /// The same span at this wavelength's angles from the coefficients `scratch.batch` holds for its
    /// nodes (a proxy stage's [`Self::panel`] just computed them); `None` without a table.
    fn resummed(
        &self,
        a: f64,
        b: f64,
        scratch: &mut Scratch,
    ) -> Result<Option<Panel>, OpticsError> {
        let Some(table) = self.table else {
            return Ok(None);
        };
        let j = self.angles.len();
        let (batch, i1, i2) = scratch.intensities(15 * j);
        batch.resum_intensities(table, i1, i2)?;
        self.batched_panel(a, b, scratch).map(Some)
    }

    /// The panel from its 15 radii's |S1|², |S2|² in `scratch.i1`, `i2` and their coefficients in
    /// `scratch.batch`.
    fn batched_panel(&self, a: f64, b: f64, scratch: &mut Scratch) -> Result<Panel, OpticsError> {
        let j = self.angles.len();
        let q = 2 * j + N_CROSS;
        let mut kron = self.vecs.zeros(q);
        let (mut gauss, mut one) = (
            take_zeroed(&mut scratch.gauss, q),
            take_zeroed(&mut scratch.one, q),
        );
        let mut terms = 0;
        let cs = scratch.batch.coefficients();
        for (i, ((r, wk, wg), c)) in kronrod::nodes(a, b).iter().zip(cs).enumerate() {
            let pdf = self.dist.pdf(*r)?;
            let (s1, s2) = (&scratch.i1[i * j..][..j], &scratch.i2[i * j..][..j]);
            terms += scratch.batch.terms_used()[i] as u64;
            if *wg == 0.0 {
                // A Kronrod-only node: straight into the Kronrod sums.
                self.accumulate(*r, pdf * wk, c, s1, s2, &mut kron);
                continue;
            }
            one.iter_mut().for_each(|v| *v = 0.0);
            self.accumulate(*r, pdf, c, s1, s2, &mut one);
            for ((k, g), o) in kron.iter_mut().zip(gauss.iter_mut()).zip(&one) {
                *k += wk * o;
                *g += wg * o;
            }
        }
        let panel = self.finish_panel(a, b, kron, &gauss, terms, &mut scratch.diff);
        (scratch.gauss, scratch.one) = (gauss, one);
        Ok(panel)
    }

    /// A panel from its Kronrod and Gauss sums: the error estimate |K15 − G7| of i₁ + i₂ at the
    /// requested angles (carried there by the local interpolation), then of C_ext, C_sca.
    fn finish_panel(
        &self,
        a: f64,
        b: f64,
        kron: Vec<f64>,
        gauss: &[f64],
        terms: u64,
        diff: &mut Vec<f64>,
    ) -> Panel {
        let j = self.angles.len();
        diff.clear();
        diff.extend((0..j).map(|i| kron[i] + kron[j + i] - gauss[i] - gauss[j + i]));
        let mut err = self.vecs.take();
        err.reserve(self.interp.map_or(j, |i| i.requested) + 2);
        match self.interp {
            Some(i) => i.apply_local_abs(diff, &mut err),
            None => err.extend(diff.iter().map(|d| d.abs())),
        }
        err.push((kron[2 * j] - gauss[2 * j]).abs());
        err.push((kron[2 * j + 1] - gauss[2 * j + 1]).abs());
        Panel {
            a,
            b,
            value: kron,
            err,
            terms,
            full: None,
        }
    }
}

/// How the builder forms the angular sums of each radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngularKernel {
    /// A panel's 15 radii at once against a [`BatchTable`] of πₙ, τₙ (`mie::batch`), falling back to
    /// [`AngularKernel::Recurrence`] when the table would exceed [`BATCH_TABLE_MAX_BYTES`]. The
    /// default, measured faster (BENCHMARKS.md §2).
    Batched,
    /// Each radius on its own with the πₙ, τₙ recurrence ([`Mie::evaluate`]), every term kept.
    Recurrence,
}

/// Build the table: see the module docs. `progress` receives the fraction done, in [0, 1].
pub fn build(
    req: &TableRequest,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<SizeAveragedTable, OpticsError> {
    build_with_kernel(req, AngularKernel::Batched, progress)
}

/// [`build`] with a chosen [`AngularKernel`] (for measurements; both give the same table to
/// rounding and the term cutoff).
pub fn build_with_kernel(
    req: &TableRequest,
    kernel: AngularKernel,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<SizeAveragedTable, OpticsError> {
    let options = BuildOptions {
        kernel,
        ..BuildOptions::default()
    };
    build_with_options(req, &options, progress)
}

/// How the builder works, for measurements: every choice gives the same table to within its
/// tolerance. [`build`] uses the default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuildOptions {
    /// How the angular sums are formed.
    pub kernel: AngularKernel,
    /// Angles of the proxy stage (0: none), [`PROXY_ANGLES`] by default.
    pub proxy_angles: usize,
    /// Evaluate at Chebyshev nodes and interpolate, where that needs fewer angles
    /// ([`AngleInterpolation`]); on by default.
    pub angle_nodes: bool,
    /// Let the proxy stage evaluate the panels born below [`SPECULATION_SCORE`] for the full stage
    /// too (the same table, fewer coefficient computations); on by default.
    pub speculate: bool,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            kernel: AngularKernel::Batched,
            proxy_angles: PROXY_ANGLES,
            angle_nodes: true,
            speculate: true,
        }
    }
}

/// [`build`] with chosen [`BuildOptions`].
pub fn build_with_options(
    req: &TableRequest,
    options: &BuildOptions,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<SizeAveragedTable, OpticsError> {
    req.validate()?;
    let kernel = options.kernel;
    let moments = req.distribution.moments()?;
    let l_min = req
        .wavelengths_nm
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let proxy_set = match proxy_degrees(&req.angles_deg, options.proxy_angles) {
        Some(d) if req.distribution.has_continuous() => Some(AngleSet::from_degrees(&d)?),
        _ => None,
    };
    let proxy_table = match &proxy_set {
        Some(set) => batch_table(req, set, largest_order(req, l_min), kernel)?,
        None => None,
    };
    let nw = req.wavelengths_nm.len();
    let pool = ScratchPool::default();
    // Each wavelength's share of the progress, as f64 bits.
    let done: Vec<AtomicU64> = (0..nw).map(|_| AtomicU64::new(0)).collect();
    let report = |iw: usize, f: f64| {
        done[iw].store(f.clamp(0.0, 1.0).to_bits(), Ordering::Relaxed);
        let sum: f64 = done
            .iter()
            .map(|d| f64::from_bits(d.load(Ordering::Relaxed)))
            .sum();
        progress(sum / nw as f64);
    };
    let one = |iw: usize| -> Result<WavelengthResult, OpticsError> {
        let l = req.wavelengths_nm[iw];
        // The angles each wavelength evaluates: Chebyshev nodes for its own largest order (fewer at
        // the longer wavelengths), or the requested angles; πₙ ± τₙ tabulated for them.
        let n_max = largest_order(req, l);
        let interp = if options.angle_nodes {
            AngleInterpolation::new(&req.angles_deg, largest_summed_order(req, l, n_max)?)?
        } else {
            None
        };
        let angles = match &interp {
            Some(i) => AngleSet::from_degrees(&i.nodes_deg)?,
            None => AngleSet::from_degrees(&req.angles_deg)?,
        };
        let table = batch_table(req, &angles, n_max, kernel)?;
        let (full_vecs, proxy_vecs) = (VecPool::default(), VecPool::default());
        let wl = Wavelength {
            k: 2.0 * std::f64::consts::PI * req.medium_index / (l / 1000.0),
            dx0: req.initial_panel_dx,
            m: req.index.at(l)? / req.medium_index,
            angles: &angles,
            table: table.as_ref(),
            term_cutoff: term_cutoff(req.tolerance),
            dist: &req.distribution,
            interp: interp.as_ref(),
            pool: &pool,
            vecs: &full_vecs,
        };
        let proxy = proxy_set.as_ref().map(|set| Wavelength {
            angles: set,
            table: proxy_table.as_ref(),
            interp: None,
            vecs: &proxy_vecs,
            ..wl
        });
        let result = integrate_wavelength(
            &wl,
            proxy.as_ref(),
            options.speculate,
            req.tolerance,
            req.max_panels,
            &|f| report(iw, f),
        )?;
        report(iw, 1.0);
        Ok(result)
    };
    // [`WAVELENGTHS_AT_ONCE`] wavelengths at a time, each with its panels in parallel.
    let mut out = Vec::with_capacity(nw);
    let order: Vec<usize> = (0..nw).collect();
    for group in order.chunks(WAVELENGTHS_AT_ONCE) {
        let results: Vec<Result<WavelengthResult, OpticsError>> =
            group.par_iter().map(|&iw| one(iw)).collect();
        for r in results {
            out.push(r?);
        }
    }
    let error_estimate = out.iter().map(|w| w.error_estimate).fold(0.0, f64::max);
    Ok(SizeAveragedTable {
        wavelengths: out,
        moments,
        error_estimate,
    })
}

/// The highest order any radius of the request needs at vacuum wavelength `l` (nm): that of the
/// largest droplet.
fn largest_order(req: &TableRequest, l: f64) -> usize {
    let (_, r_max) = req.distribution.range();
    mie::max_terms(mie::size_parameter(r_max * 1000.0, l, req.medium_index))
}

/// The highest order the angular sums use at vacuum wavelength `l` (nm), for the Chebyshev nodes:
/// the most terms any of eight droplets at the top of the range, 0.25 apart in x, keeps under the
/// sums' cutoff ([`term_cutoff`]; the count moves by a term or two with the resonances), plus a
/// margin of 4, at most `n_max`. The coefficients themselves run on to 1e-22 of the largest term, about 10 % more
/// orders at x = 343 (421 against 379 here); those orders add below 1e-12 of the sums, and the nodes'
/// own margin (10 + 12 (2Nℓ)^⅓ beyond degree 2Nℓ) covers a component a few orders higher.
fn largest_summed_order(req: &TableRequest, l: f64, n_max: usize) -> Result<usize, OpticsError> {
    let (_, r_max) = req.distribution.range();
    let x_max = mie::size_parameter(r_max * 1000.0, l, req.medium_index);
    let m = req.index.at(l)? / req.medium_index;
    let mut c = mie::MieCoefficients::default();
    let mut top = 0;
    for i in 0..8 {
        let x = (x_max - 0.25 * i as f64).max(0.5 * x_max);
        c.compute(x, m)?;
        top = top.max(mie::trimmed_terms(&c, term_cutoff(req.tolerance)));
    }
    Ok((top + 4).min(n_max))
}

/// Requested angles served from Chebyshev nodes in θ.
///
/// Every size-averaged angular quantity the table holds is, in θ, a cosine polynomial of degree at
/// most 2N (N the largest order summed): πₙ(cos θ) and τₙ(cos θ) are polynomials of degree n−1 and n
/// in cos θ (BH 4.46–4.47), so |S1|², |S2|² have degree ≤ 2N, and averaging over radii keeps that.
/// On an interval of half-width ℓ the Chebyshev coefficients of cos(kθ) are Bessel values J_j(kℓ),
/// which fall below 1e-15 once j > kℓ + 12 (kℓ)^⅓ (the Airy regime of J_j near its turning point,
/// Ai(15) ≈ 1e-17). So `C = 2Nℓ + 12 (2Nℓ)^⅓ + 10` Chebyshev–Lobatto nodes over the requested span
/// represent it to rounding, and barycentric interpolation (Berrut & Trefethen 2004, SIAM Rev. 46,
/// 501, eq. 5.2 with the weights of the second-kind points) gives the requested angles; its Lebesgue
/// constant is below 4 for C ≤ 10⁴. Used only where C is less than 0.8 × the number of distinct
/// requested angles and the map fits [`INTERPOLATION_MAX_BYTES`]: dense grids such as 601 angles over
/// 150–180° (C = 303 up to x = 343).
#[derive(Debug, Clone)]
pub struct AngleInterpolation {
    /// The nodes, degrees, both ends of the requested span included exactly.
    pub nodes_deg: Vec<f64>,
    /// Weight of node i for requested angle t at `i·requested + t` (node-major, so that applying
    /// the map is a run of contiguous multiply-adds).
    weights: Vec<f64>,
    requested: usize,
    /// For the panels' error estimates: per requested angle, the first of its [`LOCAL`] nearest
    /// nodes and their Lagrange weights.
    local: Vec<(usize, [f64; LOCAL])>,
}

/// Largest map from nodes to requested angles [`AngleInterpolation`] builds (8 bytes per node and
/// angle: 1.5 MB for 601 angles); beyond it the angles are evaluated directly.
pub const INTERPOLATION_MAX_BYTES: usize = 64 << 20;

/// How many Chebyshev nodes [`AngleInterpolation::new`] takes for the distinct sorted angles
/// `sorted` (of `requested` angles in all) up to order `n_max`: about 2·n_max·(half the span in
/// radians) + 12·(that)^⅓ + 10; `None` where that would not be fewer than 0.8 of the angles, for
/// fewer than 3 angles, or past [`INTERPOLATION_MAX_BYTES`].
fn interpolation_nodes(sorted: &[f64], requested: usize, n_max: usize) -> Option<usize> {
    let (&lo, &hi) = (sorted.first()?, sorted.last()?);
    let half = 0.5 * (hi - lo).to_radians();
    let kl = 2.0 * n_max as f64 * half;
    let count = (kl + 12.0 * kl.cbrt() + 10.0).ceil() as usize;
    if sorted.len() < 3
        || count as f64 >= 0.8 * sorted.len() as f64
        || (count * requested).saturating_mul(8) > INTERPOLATION_MAX_BYTES
    {
        return None;
    }
    Some(count)
}

/// Nodes of the local interpolation that carries each panel's error estimate to the requested
/// angles: accurate to about 1e-4 of the estimate at the densest grids (the estimate needs no more),
/// and 60× cheaper than the exact map.
const LOCAL: usize = 10;

impl AngleInterpolation {
    /// The nodes for `degrees` (a request) up to order `n_max`, or `None` where they would not be
    /// fewer.
    pub fn new(degrees: &[f64], n_max: usize) -> Result<Option<Self>, OpticsError> {
        let sorted = sorted_distinct(degrees);
        let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
        let Some(count) = interpolation_nodes(&sorted, degrees.len(), n_max) else {
            return Ok(None);
        };
        let mid = 0.5 * (lo + hi);
        let last = count - 1;
        let nodes_deg: Vec<f64> = (0..count)
            .map(|i| match i {
                0 => hi,
                i if i == last => lo,
                i => mid + 0.5 * (hi - lo) * (std::f64::consts::PI * i as f64 / last as f64).cos(),
            })
            .collect();
        let bary: Vec<f64> = (0..count)
            .map(|i| {
                let s = if i % 2 == 0 { 1.0 } else { -1.0 };
                if i == 0 || i == last { 0.5 * s } else { s }
            })
            .collect();
        let a = degrees.len();
        let mut weights = vec![0.0; a * count];
        let mut row = vec![0.0; count];
        for (t, &d) in degrees.iter().enumerate() {
            row.iter_mut().for_each(|r| *r = 0.0);
            if let Some(k) = nodes_deg.iter().position(|&n| n == d) {
                row[k] = 1.0;
            } else {
                let mut total = 0.0;
                for (r, (&n, &w)) in row.iter_mut().zip(nodes_deg.iter().zip(&bary)) {
                    *r = w / (d - n);
                    total += *r;
                }
                row.iter_mut().for_each(|r| *r /= total);
            }
            for (i, &r) in row.iter().enumerate() {
                weights[i * a + t] = r;
            }
        }
        // Nodes run from hi down to lo; the LOCAL nearest to d form a window.
        let local = degrees
            .iter()
            .map(|&d| {
                let nearest = nodes_deg
                    .iter()
                    .enumerate()
                    .min_by(|a, b| (a.1 - d).abs().total_cmp(&(b.1 - d).abs()))
                    .map_or(0, |n| n.0);
                let start = nearest
                    .saturating_sub(LOCAL / 2)
                    .min(count.saturating_sub(LOCAL));
                let xs: Vec<f64> = (0..LOCAL.min(count))
                    .map(|k| nodes_deg[start + k])
                    .collect();
                let mut w = [0.0; LOCAL];
                for (k, wk) in w.iter_mut().enumerate().take(xs.len()) {
                    *wk = xs
                        .iter()
                        .enumerate()
                        .filter(|&(i, _)| i != k)
                        .map(|(_, &xi)| (d - xi) / (xs[k] - xi))
                        .product();
                }
                (start, w)
            })
            .collect();
        Ok(Some(Self {
            nodes_deg,
            weights,
            requested: degrees.len(),
            local,
        }))
    }

    /// Values at the nodes → values at the requested angles.
    pub fn apply(&self, at_nodes: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.requested];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the feature this function is compiled for was detected at run time.
                unsafe { axpy_columns_avx512(&self.weights, at_nodes, &mut out) };
                return out;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: as above.
                unsafe { axpy_columns_avx2(&self.weights, at_nodes, &mut out) };
                return out;
            }
        }
        axpy_columns(&self.weights, at_nodes, &mut out);
        out
    }
}

/// `out += Σᵢ vᵢ · columnᵢ`, the columns `out.len()` long one after another in `columns`.
#[inline(always)]
fn axpy_columns(columns: &[f64], v: &[f64], out: &mut [f64]) {
    for (column, &v) in columns.chunks_exact(out.len()).zip(v) {
        for (o, w) in out.iter_mut().zip(column) {
            *o += w * v;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn axpy_columns_avx512(columns: &[f64], v: &[f64], out: &mut [f64]) {
    axpy_columns(columns, v, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn axpy_columns_avx2(columns: &[f64], v: &[f64], out: &mut [f64]) {
    axpy_columns(columns, v, out)
}

impl AngleInterpolation {
    /// Values at the nodes → their moduli at the requested angles by the local interpolation (for
    /// error estimates only), appended to `out`.
    fn apply_local_abs(&self, at_nodes: &[f64], out: &mut Vec<f64>) {
        out.extend(self.local.iter().map(|(start, w)| {
            let v: f64 = w.iter().zip(&at_nodes[*start..]).map(|(w, v)| w * v).sum();
            v.abs()
        }));
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.nodes_deg.len()
    }
}

/// The distinct values of `degrees`, ascending.
fn sorted_distinct(degrees: &[f64]) -> Vec<f64> {
    let mut sorted = degrees.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    sorted.dedup();
    sorted
}

/// `count` of the requested angles, evenly spread over them in sorted order (both ends kept), for
/// the proxy stage; `None` when the request has fewer than twice as many (the stage would not pay).
fn proxy_degrees(degrees: &[f64], count: usize) -> Option<Vec<f64>> {
    let sorted = sorted_distinct(degrees);
    if count < 2 || sorted.len() < 2 * count {
        return None;
    }
    let last = sorted.len() - 1;
    let picked: Vec<f64> = (0..count)
        .map(|i| sorted[(i * last + (count - 1) / 2) / (count - 1)])
        .collect();
    Some(picked)
}

/// Relative term size below which the builder's angular sums stop: 1e-9 of the tolerance. A dropped
/// term changes S by less than its size times the number of terms (< 1e-5 of the largest term), and
/// even the backward sum, which can be 1e-5 of the largest term at x = 1e4, moves by less than 1e-9 of
/// the tolerance.
fn term_cutoff(tolerance: f64) -> f64 {
    1e-9 * tolerance
}

/// The πₙ ± τₙ table of `angles` up to order `n_max` shared by every radius (of one wavelength, or
/// of all for the proxy stage), if it fits [`BATCH_TABLE_MAX_BYTES`] and the distribution has a
/// continuous part (atoms are evaluated one by one).
fn batch_table(
    req: &TableRequest,
    angles: &AngleSet,
    n_max: usize,
    kernel: AngularKernel,
) -> Result<Option<BatchTable>, OpticsError> {
    if !req.distribution.has_continuous() || kernel == AngularKernel::Recurrence {
        return Ok(None);
    }
    if BatchTable::bytes(angles, n_max) > BATCH_TABLE_MAX_BYTES {
        return Ok(None);
    }
    BatchTable::new(angles, n_max, BATCH_TABLE_MAX_BYTES).map(Some)
}

/// How one wavelength's integral went: the panels it ended with and what it cost.
struct Refined {
    panels: Vec<Panel>,
    error_estimate: f64,
    radii: usize,
    terms: u64,
    /// Σ terms of the full-stage evaluations speculated on the way (whether their spans survived
    /// or not), to count in the full stage's work.
    speculated_terms: u64,
}

/// Bisect `panels` of `wl`, worst first, until the summed error estimate of every angle's i₁ + i₂
/// and of C_ext, C_sca is below `tol` of its value (`base`: what the atoms add, in the panels'
/// layout), or `max_panels` is reached. `progress` gets the fraction of the way, on a log scale, from
/// the first estimate to the tolerance. With `full` (a proxy stage), new panels born below
/// [`SPECULATION_SCORE`] are evaluated for `full` too.
fn refine(
    wl: &Wavelength<'_>,
    full: Option<&Wavelength<'_>>,
    mut panels: Vec<Panel>,
    base: &[f64],
    tol: f64,
    max_panels: usize,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Refined, OpticsError> {
    let j = wl.angles.len();
    let (mut radii, mut terms, mut speculated_terms) = (0usize, 0u64, 0u64);
    let mut first_ratio = None;
    let error_estimate = loop {
        // Totals over panels (recomputed: cheap next to the Mie work, and free of drift). The
        // error estimate is the plain sum of the panels' |K15 − G7|. (Adding them in quadrature,
        // as if unresolved Mie ripple gave errors of random sign, underestimates the error at
        // 180°: missed resonance peaks bias every under-resolved panel low. Measured in
        // BENCHMARKS.md.)
        let mut value = base.to_vec();
        let mut err_sum = vec![0.0; panels.first().map_or(0, |p| p.err.len())];
        for p in &panels {
            value.iter_mut().zip(&p.value).for_each(|(t, v)| *t += v);
            err_sum.iter_mut().zip(&p.err).for_each(|(t, v)| *t += v);
        }
        let sum: Vec<f64> = (0..j).map(|i| value[i] + value[j + i]).collect();
        let scale: Vec<f64> = wl
            .at_requested(&sum)
            .into_iter()
            .chain([value[2 * j], value[2 * j + 1]])
            .map(|v| v.abs().max(f64::MIN_POSITIVE))
            .collect();
        let ratio = err_sum
            .iter()
            .zip(&scale)
            .map(|(v, s)| v / s)
            .fold(0.0, f64::max);
        let first = *first_ratio.get_or_insert(ratio);
        if ratio <= tol || panels.len() >= max_panels {
            break ratio;
        }
        if first > tol {
            progress(((first / ratio).ln() / (first / tol).ln()).clamp(0.0, 0.99));
        }
        // Score each panel by its largest share of the allowed error; split the worst.
        let allowed: Vec<f64> = scale.iter().map(|s| tol * s).collect();
        let mut scored: Vec<(f64, usize)> = panels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = p.score(&allowed);
                // A panel too narrow to split further is left as it is.
                let splittable = p.b - p.a > 1e-9 * p.b;
                (if splittable { s } else { 0.0 }, i)
            })
            .collect();
        scored.sort_unstable_by(|x, y| y.0.total_cmp(&x.0));
        if scored[0].0 == 0.0 {
            break ratio;
        }
        let cutoff = 0.25 * scored[0].0;
        let room = max_panels.saturating_sub(panels.len()).max(1);
        let batch = scored
            .iter()
            .take_while(|s| s.0 >= cutoff && s.0 > 0.0)
            .take(room.min((panels.len() / 2).max(8)))
            .map(|s| s.1)
            .collect::<Vec<_>>();
        let mut halves = Vec::with_capacity(2 * batch.len());
        for &i in &batch {
            let (a, b) = (panels[i].a, panels[i].b);
            let mid = 0.5 * (a + b);
            halves.push((a, mid));
            halves.push((mid, b));
        }
        let speculation = full.map(|full| Speculation {
            full,
            allowed: &allowed,
        });
        let mut new = evaluate_panels(wl, &halves, speculation.as_ref())?;
        radii += 15 * new.len();
        terms += new.iter().map(|p| p.terms).sum::<u64>();
        speculated_terms += new
            .iter()
            .filter_map(|p| p.full.as_ref().map(|f| f.terms))
            .sum::<u64>();
        let mut remove = batch;
        remove.sort_unstable_by(|a, b| b.cmp(a));
        for i in remove {
            wl.vecs.give(panels.swap_remove(i));
        }
        panels.append(&mut new);
    };
    Ok(Refined {
        panels,
        error_estimate,
        radii,
        terms,
        speculated_terms,
    })
}

/// One wavelength: the atoms exactly, the continuous part by [`refine`] — first, when the request
/// has many angles, on `proxy` (a subset of them, see [`PROXY_ANGLES`]) from the initial panels,
/// then on every angle from the panels the proxy stage ended with.
fn integrate_wavelength(
    wl: &Wavelength<'_>,
    proxy: Option<&Wavelength<'_>>,
    speculate: bool,
    tol: f64,
    max_panels: usize,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<WavelengthResult, OpticsError> {
    let j = wl.angles.len();
    let q = 2 * j + N_CROSS;
    let mut total = vec![0.0; q];
    let mut radii = 0usize;
    let mut terms = 0u64;
    let mut work = 0.0;

    // The monodisperse parts are exact: one evaluation each.
    let mut scratch = wl.new_scratch();
    for atom in wl.dist.atoms() {
        terms += wl.add_radius(atom.r_um, atom.weight, &mut scratch, &mut total)?;
        radii += 1;
    }
    work += terms as f64 * wl.angles.evaluations() as f64;
    let mut panels: Vec<Panel> = Vec::new();
    let mut error_estimate = 0.0;
    if wl.dist.has_continuous() {
        let (r_min, r_max) = wl.dist.range();
        let edges = wl.dist.panel_edges(wl.dx0 / wl.k, 0.25)?;
        let mut spans: Vec<(f64, f64)> = edges.windows(2).map(|w| (w[0], w[1])).collect();
        debug_assert!(spans.first().is_none_or(|s| s.0 == r_min));
        debug_assert!(spans.last().is_none_or(|s| s.1 == r_max));
        let mut stage_progress: (f64, f64) = (0.0, 1.0);
        let (mut ready, mut speculated_terms) = (Vec::new(), 0u64);
        if let Some(pw) = proxy {
            // The atoms in the proxy's layout, for its scale.
            let pj = pw.angles.len();
            let mut base = vec![0.0; 2 * pj + N_CROSS];
            let mut ps = pw.new_scratch();
            let mut pterms = 0;
            for atom in wl.dist.atoms() {
                pterms += pw.add_radius(atom.r_um, atom.weight, &mut ps, &mut base)?;
            }
            let first = evaluate_panels(pw, &spans, None)?;
            let first_radii = 15 * first.len();
            pterms += first.iter().map(|p| p.terms).sum::<u64>();
            let report = |f: f64| progress(0.5 * f);
            let full = if speculate { Some(wl) } else { None };
            let done = refine(pw, full, first, &base, tol, max_panels, &report)?;
            radii += first_radii + done.radii;
            pterms += done.terms;
            terms += pterms;
            work += pterms as f64 * pw.angles.evaluations() as f64;
            speculated_terms = done.speculated_terms;
            // The spans it ended with: those evaluated for the full stage already, and the rest.
            spans.clear();
            for p in done.panels {
                match p.full {
                    Some(f) => ready.push(*f),
                    None => spans.push((p.a, p.b)),
                }
            }
            stage_progress = (0.5, 0.5);
        }
        let mut first = evaluate_panels(wl, &spans, None)?;
        let mut fterms: u64 = first.iter().map(|p| p.terms).sum::<u64>() + speculated_terms;
        radii += 15 * first.len();
        first.append(&mut ready);
        // In span order, as one evaluation of every span would give them.
        first.sort_unstable_by(|a, b| a.a.total_cmp(&b.a));
        let report = |f: f64| progress(stage_progress.0 + stage_progress.1 * f);
        let done = refine(wl, None, first, &total, tol, max_panels, &report)?;
        radii += done.radii;
        fterms += done.terms;
        terms += fterms;
        work += fterms as f64 * wl.angles.evaluations() as f64;
        error_estimate = done.error_estimate;
        panels = done.panels;
    }
    for p in &panels {
        total.iter_mut().zip(&p.value).for_each(|(t, v)| *t += v);
    }
    let (i1, rest) = total.split_at(j);
    let (i2, cross) = rest.split_at(j);
    // Interpolated values carry an error of about 1e-15 of the largest over the span: clamp the
    // (physically non-negative) intensities so that a deep minimum cannot round below zero.
    let clamp = |v: Vec<f64>| -> Vec<f64> { v.into_iter().map(|x| x.max(0.0)).collect() };
    let (i1, i2) = (clamp(wl.at_requested(i1)), clamp(wl.at_requested(i2)));
    Ok(finish_wavelength(
        &i1,
        &i2,
        cross,
        error_estimate,
        radii,
        terms,
        work,
    ))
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

/// Evaluate panels in parallel, one per task, each thread with its own Mie scratch; with
/// `speculation`, a panel born below [`SPECULATION_SCORE`] is evaluated for its full stage too.
fn evaluate_panels(
    wl: &Wavelength<'_>,
    spans: &[(f64, f64)],
    speculation: Option<&Speculation<'_, '_>>,
) -> Result<Vec<Panel>, OpticsError> {
    spans
        .par_iter()
        .map_init(
            || wl.lease(),
            |lease, &(a, b)| {
                let scratch = &mut lease.scratch;
                let mut p = wl.panel(a, b, scratch)?;
                // Only after a batched panel: `resummed` sums the coefficients the batch holds.
                if let (Some(sp), Some(_)) = (speculation, wl.table) {
                    if p.score(sp.allowed) < SPECULATION_SCORE {
                        p.full = sp.full.resummed(a, b, scratch)?.map(Box::new);
                    }
                }
                Ok(p)
            },
        )
        .collect()
}
