//! The table of πₙ + τₙ, πₙ − τₙ (BH 4.46–4.47) at an angle set's cosines that every sphere of
//! a batch shares ([`BatchTable`]), stored block by block for the kernels of [`super::kernels`].

use crate::OpticsError;
use crate::mie::angles::AngleSet;

/// Columns per stored block (two AVX-512 registers of f64).
pub(super) const PAD: usize = 16;

/// Rows per stored block for orders up to `n_max`: `n_max` rounded up to even, for the pairs kernel
/// that takes two orders at a time, and two spare zero rows, so that a sub-block starting inside a
/// row still has that many whole rows after it.
fn block_rows(n_max: usize) -> usize {
    n_max.next_multiple_of(2) + 2
}

/// πₙ + τₙ, πₙ − τₙ for n = 1…`n_max` at an angle set's cosines, blocked for [`BatchEvaluator`].
///
/// [`BatchEvaluator`]: super::BatchEvaluator
#[derive(Debug, Clone)]
pub struct BatchTable {
    pub(super) n_max: usize,
    /// Blocks of the pairs' |μ| first, then of the singles' signed μ.
    pub(super) pair_blocks: usize,
    pub(super) single_blocks: usize,
    /// Block b, order n (0-based): π + τ at `b·block_rows(n_max)·2·PAD + n·2·PAD`, π − τ `PAD`
    /// after, counted from `data[start]`; zero past `n_max` and past the last angle.
    data: Vec<f64>,
    /// First element of `data` on a 64-byte boundary, so that no vector load of the kernels
    /// straddles two cache lines (a clone keeps `start` and so may lose the alignment, not the values).
    start: usize,
    pub(super) pairs: Vec<(usize, usize)>,
    pub(super) singles: Vec<usize>,
    /// Whether `singles` are consecutive indices, going up (`Some(false)`) or down (`Some(true)`):
    /// the stores then take W at a time.
    pub(super) singles_run: Option<bool>,
    pub(super) forward: Vec<usize>,
    pub(super) backward: Vec<usize>,
    pub(super) angles: usize,
}

impl BatchTable {
    /// Bytes a table for `angles` up to order `n_max` takes.
    pub fn bytes(angles: &AngleSet, n_max: usize) -> usize {
        let blocks = angles.pairs.len().div_ceil(PAD) + angles.singles.len().div_ceil(PAD);
        (blocks.max(1) * block_rows(n_max) * 2 * PAD + PAD) * 8
    }

    /// Tabulate orders 1…`n_max` at the cosines of `angles`; refuses more than `max_bytes`.
    pub fn new(angles: &AngleSet, n_max: usize, max_bytes: usize) -> Result<Self, OpticsError> {
        let bytes = Self::bytes(angles, n_max);
        if n_max == 0 || bytes > max_bytes {
            return Err(OpticsError::InvalidList {
                name: "batch table",
                reason: format!(
                    "n_max = {n_max} at {} angles needs {bytes} bytes; allowed 1 order to {max_bytes} bytes",
                    angles.len()
                ),
            });
        }
        let pair_blocks = angles.pairs.len().div_ceil(PAD);
        let single_blocks = angles.singles.len().div_ceil(PAD);
        let mut mu = vec![0.0; (pair_blocks + single_blocks) * PAD];
        for (k, p) in angles.pairs.iter().enumerate() {
            mu[k] = p.0;
        }
        for (k, s) in angles.singles.iter().enumerate() {
            mu[pair_blocks * PAD + k] = s.0;
        }
        let len = block_rows(n_max) * 2 * PAD;
        let mut data = vec![0.0; (pair_blocks + single_blocks) * len + PAD];
        let start = data.as_ptr().align_offset(64).min(PAD);
        for (b, block) in data[start..].chunks_exact_mut(len).enumerate() {
            let mu = &mu[b * PAD..(b + 1) * PAD];
            // BH 4.47: πₙ₊₁ = (2n+1)/n μπₙ − (n+1)/n πₙ₋₁, τₙ = nμπₙ − (n+1)πₙ₋₁.
            let (mut prev, mut cur) = ([0.0; PAD], [1.0; PAD]);
            for (n0, row) in block.chunks_exact_mut(2 * PAD).take(n_max).enumerate() {
                let nf = (n0 + 1) as f64;
                for e in 0..PAD {
                    let tau = nf * mu[e] * cur[e] - (nf + 1.0) * prev[e];
                    row[e] = cur[e] + tau;
                    row[PAD + e] = cur[e] - tau;
                    let next = (2.0 * nf + 1.0) / nf * mu[e] * cur[e] - (nf + 1.0) / nf * prev[e];
                    prev[e] = cur[e];
                    cur[e] = next;
                }
            }
        }
        Ok(Self {
            n_max,
            pair_blocks,
            single_blocks,
            data,
            start,
            pairs: angles.pairs.iter().map(|p| (p.1, p.2)).collect(),
            singles: angles.singles.iter().map(|s| s.1).collect(),
            singles_run: if angles.singles.windows(2).all(|w| w[1].1 == w[0].1 + 1) {
                Some(false)
            } else if angles.singles.windows(2).all(|w| w[1].1 + 1 == w[0].1) {
                Some(true)
            } else {
                None
            },
            forward: angles.forward.clone(),
            backward: angles.backward.clone(),
            angles: angles.len(),
        })
    }

    /// Highest order tabulated.
    pub fn n_max(&self) -> usize {
        self.n_max
    }

    /// Number of angles of the set the table was built for.
    pub fn len(&self) -> usize {
        self.angles
    }

    /// Never true: an angle set holds at least one angle.
    pub fn is_empty(&self) -> bool {
        self.angles == 0
    }

    pub(super) fn block(&self, b: usize) -> &[f64] {
        let len = block_rows(self.n_max) * 2 * PAD;
        &self.data[self.start + b * len..self.start + (b + 1) * len]
    }
}
