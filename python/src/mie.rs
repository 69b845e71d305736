//! `glory.mie`: Lorenz–Mie efficiencies and amplitudes of many spheres of one refractive index at
//! once, through the table builder's batch engine (`glory_optics::mie::BatchEvaluator`: πₙ ± τₙ
//! tabulated once at the angles, the coefficients of eight spheres per vector lane, the sums
//! S₊ = S1 + S2, S₋ = S1 − S2 of Wiscombe's MIEV0 as a matrix product over a batch).
//!
//! The spheres are sorted by size parameter and cut into batches, so that a batch's spheres need
//! about the same number of terms, and the batches run on rayon's threads; each sphere's values go
//! back to its place in the input. Where the angle table would exceed [`MAX_TABLE_BYTES`] (very
//! large x at many angles) every sphere takes the recurrence path ([`Mie::evaluate`]) instead: the
//! same series, summed with πₙ, τₙ recomputed per sphere.

use glory_optics::OpticsError;
use glory_optics::mie::{AngleSet, BatchEvaluator, BatchTable, Mie, check_domain, max_terms};
use num_complex::Complex64;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rayon::prelude::*;

use crate::errors::{Failure, raise};

/// Spheres per batch: a multiple of the eight coefficient lanes and of the AVX-512 kernel's three
/// spheres, small enough that a thousand spheres make twenty batches for the threads to share.
const BATCH: usize = 48;

/// Largest πₙ ± τₙ table built for one call (n_max of the largest x at the angles given).
const MAX_TABLE_BYTES: usize = 256 << 20;

/// Every quantity of every sphere, in the input's order; S1, S2 sphere-major (`i·A + j`).
#[derive(Debug, Default)]
pub struct MieArrays {
    pub qext: Vec<f64>,
    pub qsca: Vec<f64>,
    pub qabs: Vec<f64>,
    pub qback: Vec<f64>,
    pub g: Vec<f64>,
    pub terms: Vec<i64>,
    pub s1: Vec<Complex64>,
    pub s2: Vec<Complex64>,
}

/// One batch's values, in the batch's order.
struct BatchOut {
    spheres: Vec<usize>,
    eff: Vec<(glory_optics::mie::Efficiencies, usize)>,
    s1: Vec<Complex64>,
    s2: Vec<Complex64>,
}

/// Efficiencies, g, term counts and S1, S2 (Bohren & Huffman eq. 4.74, m = n + iκ) of spheres of
/// size parameters `xs` and index `m` at the angles `deg` (degrees).
pub fn compute(xs: &[f64], m: Complex64, deg: &[f64]) -> Result<MieArrays, Failure> {
    let angles = AngleSet::from_degrees(deg)?;
    for (i, &x) in xs.iter().enumerate() {
        check_domain(x, m).map_err(|e| match xs.len() {
            1 => Failure::from(e),
            _ => Failure::Input(format!("{e} (x[{i}])")),
        })?;
    }
    let n = xs.len();
    let a = angles.len();
    let mut out = MieArrays {
        qext: vec![0.0; n],
        qsca: vec![0.0; n],
        qabs: vec![0.0; n],
        qback: vec![0.0; n],
        g: vec![0.0; n],
        terms: vec![0; n],
        s1: vec![Complex64::default(); n * a],
        s2: vec![Complex64::default(); n * a],
    };
    if n == 0 {
        return Ok(out);
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| xs[i].total_cmp(&xs[j]));
    let x_max = xs[order[n - 1]];
    let table = BatchTable::new(&angles, max_terms(x_max), MAX_TABLE_BYTES).ok();
    let batches: Vec<Result<BatchOut, OpticsError>> = order
        .par_chunks(BATCH)
        .map_init(
            || (BatchEvaluator::new(), Mie::new()),
            |(batch, single), spheres| {
                let bx: Vec<f64> = spheres.iter().map(|&i| xs[i]).collect();
                let mut s1 = vec![Complex64::default(); spheres.len() * a];
                let mut s2 = s1.clone();
                let eff = match &table {
                    Some(t) => batch
                        .evaluate(&bx, m, t, &mut s1, &mut s2)?
                        .iter()
                        .map(|c| (c.efficiencies(), c.terms()))
                        .collect(),
                    None => {
                        let mut eff = Vec::with_capacity(bx.len());
                        for (k, &x) in bx.iter().enumerate() {
                            let r = k * a..(k + 1) * a;
                            let c =
                                single.evaluate(x, m, &angles, &mut s1[r.clone()], &mut s2[r])?;
                            eff.push((c.efficiencies(), c.terms()));
                        }
                        eff
                    }
                };
                Ok(BatchOut {
                    spheres: spheres.to_vec(),
                    eff,
                    s1,
                    s2,
                })
            },
        )
        .collect();
    for b in batches {
        let b = b?;
        for (k, (&i, (e, terms))) in b.spheres.iter().zip(&b.eff).enumerate() {
            out.qext[i] = e.qext;
            out.qsca[i] = e.qsca;
            out.qabs[i] = e.qabs;
            out.qback[i] = e.qback;
            out.g[i] = e.g;
            out.terms[i] = *terms as i64;
            out.s1[i * a..(i + 1) * a].copy_from_slice(&b.s1[k * a..(k + 1) * a]);
            out.s2[i * a..(i + 1) * a].copy_from_slice(&b.s2[k * a..(k + 1) * a]);
        }
    }
    Ok(out)
}

/// `_glory.mie_batch(x, m_re, m_im, angles_deg)`: the arrays of [`compute`] as numpy arrays,
/// `(qext, qsca, qabs, qback, g, terms, s1, s2)`, S1 and S2 of shape (len(x), len(angles_deg)).
/// `glory.mie` (python/glory/_mie.py) broadcasts shapes and groups spheres by index around it.
#[pyfunction]
pub fn mie_batch<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    m_re: f64,
    m_im: f64,
    angles_deg: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    let xs = x.as_array().to_vec();
    let deg = angles_deg.as_array().to_vec();
    let m = Complex64::new(m_re, m_im);
    let r = raise(py, py.detach(|| compute(&xs, m, &deg)))?;
    let (n, a) = (xs.len(), deg.len());
    let matrix = |v: Vec<Complex64>| {
        Array2::from_shape_vec((n, a), v)
            .map(|m| m.into_pyarray(py))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    };
    let items: Vec<Bound<'py, PyAny>> = vec![
        r.qext.into_pyarray(py).into_any(),
        r.qsca.into_pyarray(py).into_any(),
        r.qabs.into_pyarray(py).into_any(),
        r.qback.into_pyarray(py).into_any(),
        r.g.into_pyarray(py).into_any(),
        r.terms.into_pyarray(py).into_any(),
        matrix(r.s1)?.into_any(),
        matrix(r.s2)?.into_any(),
    ];
    PyTuple::new(py, items)
}
