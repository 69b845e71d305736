//! S1, S2 of a batch of spheres at one angle set, with πₙ ± τₙ read from a table laid out for it.
//!
//! For R spheres and A angles the sums S1 = Σ cₙ(aₙπₙ + bₙτₙ), S2 = Σ cₙ(aₙτₙ + bₙπₙ) (BH 4.74) are
//! complex-by-real matrix products [R × N]·[N × A]. As they stand they cost 4 complex × real
//! multiply-adds (8 real FMAs) per (term × angle × sphere); rearranged as Wiscombe's MIEV0 sums them,
//!
//!   S₊ = S1 + S2 = Σ cₙ(aₙ + bₙ)(πₙ + τₙ),   S₋ = S1 − S2 = Σ cₙ(aₙ − bₙ)(πₙ − τₙ),
//!
//! they cost 2 (4 real FMAs, 8 flops), and S1 = (S₊ + S₋)/2, S2 = (S₊ − S₋)/2 once per angle at the
//! end (the ½ is folded into the coefficients). The recurrence kernel of
//! [`super::amplitudes`](mod@super::amplitudes) recomputes πₙ, τₙ for every sphere; here πₙ ± τₙ are
//! computed once per table ([`BatchTable`]) and every sphere pays only the 4 FMAs.
//!
//! The kernel is a register-blocked matrix product: a vector of W angles times R spheres keeps its
//! accumulators (S₊, S₋ re and im: 4 per sphere and register of angles) in registers while the
//! orders stream past. The table is stored block by block, [order][π+τ (16), π−τ (16)], so that a
//! block's orders are one contiguous run (about (n_max + 3) × 256 bytes: 69 kB at n_max = 268, x = 200). The
//! blocks are outermost and a block's orders are taken in chunks of 64 (16 kB, which stays in L1
//! while every group of R spheres of the batch runs over it, their partial sums waiting in memory);
//! the coefficient rows of the whole batch, order-major with the spheres side by side, are written
//! by the coefficient lanes straight into that layout (no copy between the two). With 4 FMAs per
//! sphere, order and register the kernel is bound by loads unless a table register serves several spheres and a
//! broadcast coefficient several registers: the AVX-512 build takes 16 angles (two registers) × 3
//! spheres, the AVX2 build 8 angles (two registers) × 1 sphere (`run_avx512`, `run_avx2`).
//! BENCHMARKS.md §2 measures this against the recurrence and against faer's matrix multiply.
//!
//! Pairs θ, 180° − θ share a column: πₙ(−μ) = σπₙ(μ), τₙ(−μ) = −στₙ(μ), σ = (−1)ⁿ⁻¹ (BH 4.48), so
//! (π+τ)(−μ) = σ(π−τ)(μ) and (π−τ)(−μ) = σ(π+τ)(μ): S₊(−μ) = Σ σcₙ(aₙ+bₙ)(πₙ−τₙ)(μ), S₋(−μ) =
//! Σ σcₙ(aₙ−bₙ)(πₙ+τₙ)(μ), 2 more complex × real multiply-adds on the same table and coefficients. The
//! pairs kernel keeps 8 accumulators per sphere and vector and takes the orders two at a time, σ = +1
//! then −1, so that σ is the sign of a multiply-add and not a second copy of the coefficients: singles
//! and pairs stream the same rows, cₙ(aₙ+bₙ)/2, cₙ(aₙ−bₙ)/2 (32 bytes per order and sphere).
//! Exactly 0° and 180° use the closed forms.

mod evaluator;
mod kernels;
mod table;
#[cfg(test)]
mod tests;

pub use evaluator::BatchEvaluator;
pub(crate) use evaluator::trimmed_terms;
pub use table::BatchTable;
