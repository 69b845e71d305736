//! The builder's scratch buffers, kept for the whole build: each thread's [`Scratch`] (its Mie and
//! batch evaluators, amplitudes, intensities and sums), lent from a [`ScratchPool`], and the
//! vectors of dropped panels ([`VecPool`]) for new panels to reuse.

use num_complex::Complex64;

use super::stage::Panel;
use crate::mie::{BatchEvaluator, Mie};

/// Per-thread scratch for evaluating radii (the default, empty, holds no buffers).
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) mie: Mie,
    pub(super) s1: Vec<Complex64>,
    pub(super) s2: Vec<Complex64>,
    pub(super) batch: BatchEvaluator,
    /// |S1|², |S2|² of a panel's 15 radii, radius-major (with a [`BatchTable`]; one radius's
    /// without).
    ///
    /// [`BatchTable`]: crate::mie::BatchTable
    pub(super) i1: Vec<f64>,
    pub(super) i2: Vec<f64>,
    /// A panel's Gauss sums, one radius's integrand and the Kronrod − Gauss differences at the
    /// evaluated angles: kept, so that a panel allocates only what it keeps (its Kronrod sums and
    /// error estimates). Fresh buffers for every panel cost the builder 5 % in the allocator and in
    /// first-touch page faults.
    pub(super) gauss: Vec<f64>,
    pub(super) one: Vec<f64>,
    pub(super) diff: Vec<f64>,
}

impl Scratch {
    /// The batch evaluator, and `i1`, `i2` as `len` intensities each. They only grow: the stages
    /// alternate between the proxy's few angles and the full stage's many on the same scratch, and
    /// shrinking would make every growth zero the buffers again.
    pub(super) fn intensities(
        &mut self,
        len: usize,
    ) -> (&mut BatchEvaluator, &mut [f64], &mut [f64]) {
        if self.i1.len() < len {
            self.i1.resize(len, 0.0);
            self.i2.resize(len, 0.0);
        }
        (&mut self.batch, &mut self.i1[..len], &mut self.i2[..len])
    }
}

/// `buf` taken out of its scratch as `len` zeros (its allocation kept; put it back after).
pub(super) fn take_zeroed(buf: &mut Vec<f64>, len: usize) -> Vec<f64> {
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
pub(super) struct ScratchPool(pub(super) std::sync::Mutex<Vec<Scratch>>);

/// A scratch lent from a [`ScratchPool`], given back when dropped.
pub(super) struct Lease<'a> {
    pub(super) scratch: Scratch,
    pub(super) pool: &'a ScratchPool,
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
pub(super) struct VecPool(std::sync::Mutex<Vec<Vec<f64>>>);

impl VecPool {
    /// An empty vector, with room from a dropped panel where there is one.
    pub(super) fn take(&self) -> Vec<f64> {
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
    pub(super) fn zeros(&self, len: usize) -> Vec<f64> {
        let mut v = self.take();
        v.resize(len, 0.0);
        v
    }

    /// A panel's vectors (and its speculated panel's) back to the pool.
    pub(super) fn give(&self, p: Panel) {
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
