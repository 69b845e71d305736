//! The build entry points ([`build`], [`build_with_kernel`], [`build_with_options`]) and what
//! they fix for a request before integrating: the proxy stage's angles, each wavelength's Chebyshev
//! nodes and table of πₙ ± τₙ, the angular sums' term cutoff, and [`WAVELENGTHS_AT_ONCE`]
//! wavelengths in flight at a time.

use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

use super::interpolation::{AngleInterpolation, sorted_distinct};
pub use super::kronrod::PanelRule;
use super::refine::integrate_wavelength;
use super::request::TableRequest;
use super::scratch::{ScratchPool, VecPool};
use super::stage::{Band, Wavelength};
use super::table::{SizeAveragedTable, WavelengthResult};
use crate::OpticsError;
use crate::mie::{self, AngleSet, BatchTable};

/// Angles of the proxy stage: a request with at least twice as many first refines its radius panels
/// on this many of its angles (every radius then costs its coefficients and a few sums), and only the
/// panels that stage ends with are evaluated at every angle and refined further (BENCHMARKS.md §2).
pub const PROXY_ANGLES: usize = 24;

/// Wavelengths integrated at once, each with its panels in parallel: one wavelength's last
/// refinement rounds hold few panels, and a second one fills the threads they leave idle (on the
/// 41-wavelength slice the two threads were busy 91 % of the wall time one at a time). Two, not
/// more: each wavelength in flight holds its panels (the memory section of the [`polydisperse`]
/// docs).
///
/// [`polydisperse`]: super
pub const WAVELENGTHS_AT_ONCE: usize = 2;

/// Largest [`BatchTable`] (πₙ, τₙ of the table's angles up to the largest x's order) the builder
/// makes; beyond it each radius runs the angular recurrence itself (slower, no table).
pub const BATCH_TABLE_MAX_BYTES: usize = 256 << 20;

/// How the builder forms the angular sums of each radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngularKernel {
    /// A panel's 15 radii at once against a [`BatchTable`] of πₙ, τₙ (`mie::batch`), falling back to
    /// [`AngularKernel::Recurrence`] when the table would exceed [`BATCH_TABLE_MAX_BYTES`]. The
    /// default, measured faster (BENCHMARKS.md §2).
    Batched,
    /// Each radius on its own with the πₙ, τₙ recurrence ([`Mie::evaluate`]), every term kept.
    ///
    /// [`Mie::evaluate`]: crate::mie::Mie::evaluate
    Recurrence,
}

/// Build the table: see the [`polydisperse`] docs. `progress` receives the fraction done, in
/// [0, 1].
///
/// [`polydisperse`]: super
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
    ///
    /// [`SPECULATION_SCORE`]: super::SPECULATION_SCORE
    pub speculate: bool,
    /// Split the full stage's size range into bands, each evaluated at the Chebyshev nodes for its
    /// own top order ([`BAND_RATIO`]); off, one band for the largest droplet (the builder before the
    /// bands, for measurements). On by default.
    pub size_bands: bool,
    /// The Gauss–Kronrod pair of every radius panel.
    pub rule: PanelRule,
    /// The full stage at this many Chebyshev nodes, one band for every droplet, whatever their
    /// orders (`None`, the default: the nodes each band's orders need). For measurements only: the
    /// size-averaged table is smoother in angle than any one droplet (bench/quadrature-study,
    /// `angular_degree.py`), but the interpolation error of fewer nodes is not in the estimate.
    pub sum_nodes: Option<usize>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            kernel: AngularKernel::Batched,
            proxy_angles: PROXY_ANGLES,
            angle_nodes: true,
            speculate: true,
            size_bands: true,
            rule: PanelRule::K15,
            sum_nodes: None,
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
    let proxy_band = proxy_set.as_ref().map(|set| {
        [Band {
            x_top: f64::INFINITY,
            angles: set,
            table: proxy_table.as_ref(),
            interp: None,
        }]
    });
    let one = |iw: usize| -> Result<WavelengthResult, OpticsError> {
        let l = req.wavelengths_nm[iw];
        // The angles each band of size parameter evaluates: Chebyshev nodes for its own largest
        // order, or the requested angles; πₙ ± τₙ tabulated for them.
        let stores = band_stores(req, l, options)?;
        let bands: Vec<Band<'_>> = stores
            .iter()
            .map(|s| Band {
                x_top: s.x_top,
                angles: &s.angles,
                table: s.table.as_ref(),
                interp: s.interp.as_ref(),
            })
            .collect();
        let (full_vecs, proxy_vecs) = (VecPool::default(), VecPool::default());
        let wl = Wavelength {
            k: 2.0 * std::f64::consts::PI * req.medium_index / (l / 1000.0),
            dx0: req.initial_panel_dx,
            rule: options.rule,
            m: req.index.at(l)? / req.medium_index,
            bands: &bands,
            requested: req.angles_deg.len(),
            term_cutoff: term_cutoff(req.tolerance),
            dist: &req.distribution,
            pool: &pool,
            vecs: &full_vecs,
        };
        let proxy = proxy_band.as_ref().map(|band| Wavelength {
            bands: band,
            requested: band[0].angles.len(),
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

/// The highest order the angular sums use for droplets up to size parameter `x_top` at index `m`,
/// for the Chebyshev nodes: the most terms any of eight droplets at the top of the range, 0.25 apart
/// in x, keeps under the sums' cutoff ([`term_cutoff`]; the count moves by a term or two with the
/// resonances), plus a margin of 4, at most `n_max`. The coefficients themselves run on to 1e-22 of
/// the largest term, about 10 % more orders at x = 343 (421 against 379 here); those orders add
/// below 1e-12 of the sums, and the nodes' own margin (10 + 12 (2Nℓ)^⅓ beyond degree 2Nℓ) covers a
/// component a few orders higher.
fn largest_summed_order(
    x_top: f64,
    m: num_complex::Complex64,
    tolerance: f64,
    n_max: usize,
) -> Result<usize, OpticsError> {
    let mut c = mie::MieCoefficients::default();
    let mut top = 0;
    for i in 0..8 {
        let x = (x_top - 0.25 * i as f64).max(0.5 * x_top);
        c.compute(x, m)?;
        top = top.max(mie::trimmed_terms(&c, term_cutoff(tolerance)));
    }
    Ok((top + 4).min(n_max))
}

/// Ratio of the size parameters that bound neighbouring bands of the full stage: each band's
/// Chebyshev nodes follow its own top order, so a radius is summed at no more than 1.25× the
/// nodes its own order needs (measured in BENCHMARKS.md, *How the cost grows*).
pub const BAND_RATIO: f64 = 1.25;

/// Most bands a wavelength's full stage splits its size range into.
pub(super) const MAX_BANDS: usize = 24;

/// One band's angles, table and map, owned ([`Band`] borrows them).
struct BandStore {
    x_top: f64,
    angles: AngleSet,
    table: Option<BatchTable>,
    interp: Option<AngleInterpolation>,
}

/// The full stage's bands at vacuum wavelength `l` (nm), ascending: the top one up to the
/// largest droplet, then down by [`BAND_RATIO`] while the bands below still hold droplets and take
/// fewer angles; bands at the requested angles (where nodes would not be fewer) are one band. The
/// lower bands stop where their tables together would pass [`BATCH_TABLE_MAX_BYTES`] (the lowest
/// band then takes every smaller droplet too). Without angle nodes, one band at the requested
/// angles.
fn band_stores(
    req: &TableRequest,
    l: f64,
    options: &BuildOptions,
) -> Result<Vec<BandStore>, OpticsError> {
    let (r_min, r_max) = req.distribution.range();
    let x_min = mie::size_parameter(r_min * 1000.0, l, req.medium_index);
    let x_max = mie::size_parameter(r_max * 1000.0, l, req.medium_index);
    let m = req.index.at(l)? / req.medium_index;
    if let Some(count) = options.sum_nodes {
        let n_max = largest_order(req, l);
        let interp = AngleInterpolation::with_count(&req.angles_deg, count);
        let angles = AngleSet::from_degrees(&interp.nodes_deg)?;
        let table = batch_table(req, &angles, n_max, options.kernel)?;
        return Ok(vec![BandStore {
            x_top: x_max,
            angles,
            table,
            interp: Some(interp),
        }]);
    }
    let (mut stores, mut table_bytes) = (Vec::<BandStore>::new(), 0);
    let mut x_top = x_max;
    loop {
        let n_max = if stores.is_empty() {
            largest_order(req, l)
        } else {
            mie::max_terms(x_top)
        };
        let interp = if options.angle_nodes {
            let summed = largest_summed_order(x_top, m, req.tolerance, n_max)?;
            AngleInterpolation::new(&req.angles_deg, summed)?
        } else {
            None
        };
        let angles = match &interp {
            Some(i) => AngleSet::from_degrees(&i.nodes_deg)?,
            None => AngleSet::from_degrees(&req.angles_deg)?,
        };
        let t_bytes = BatchTable::bytes(&angles, n_max);
        let fits = table_bytes + t_bytes <= BATCH_TABLE_MAX_BYTES;
        let same_as_above = stores
            .last()
            .is_some_and(|s| s.interp.is_none() && interp.is_none());
        if !stores.is_empty() && !fits {
            break;
        }
        if !same_as_above {
            table_bytes += t_bytes;
            let table = batch_table(req, &angles, n_max, options.kernel)?;
            stores.push(BandStore {
                x_top,
                angles,
                table,
                interp,
            });
        }
        x_top /= BAND_RATIO;
        let more = options.angle_nodes && options.size_bands;
        if !more || x_top <= x_min || stores.len() >= MAX_BANDS {
            break;
        }
    }
    // A band merged into the one above takes its droplets: the band above reaches down.
    stores.reverse();
    Ok(stores)
}

/// `count` of the requested angles, evenly spread over them in sorted order (both ends kept), for
/// the proxy stage; `None` when the request has fewer than twice as many (the stage would not pay).
pub(super) fn proxy_degrees(degrees: &[f64], count: usize) -> Option<Vec<f64>> {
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
