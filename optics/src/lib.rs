//! # glory-optics: the physics of the glory, pure and fast
//!
//! Everything here is a pure function of its inputs: no files, no network, no global state.
//!
//! ## Conventions, kept by every API in this crate
//! * The relative refractive index is `m = n + iκ` with **κ ≥ 0 absorbing** (Bohren & Huffman 1983,
//!   time dependence `exp(−iωt)`). Wiscombe's MIEV0 and miepython use `n − iκ`; their amplitudes are the
//!   complex conjugates of ours, their efficiencies are the same.
//! * The size parameter is `x = 2π r N / λ` with `λ` the vacuum wavelength and `N` the real index of the
//!   medium; `m` is relative to the medium.
//! * `S1`, `S2` are the dimensionless amplitude functions of Bohren & Huffman eq. 4.74 (unnormalised):
//!   `Qext = 4 Re S(0°) / x²`, `dC_sca/dΩ = (|S1|² + |S2|²) / (2k²)`.
//! * `Qback = |Σ (2n+1)(−1)ⁿ (aₙ − bₙ)|² / x² = 4π (dC_sca/dΩ)(180°) / (π r²)`, a per-direction quantity
//!   that may exceed `Qext`.

pub mod aerosol;
pub mod approx;
pub mod colour;
pub mod distribution;
pub mod error;
pub mod legendre;
pub mod mie;
pub mod polydisperse;
pub mod quadrature;
pub mod rayleigh;
mod simd;
pub mod solar;
pub mod species;
pub mod water;

pub use error::OpticsError;

/// Version of the engine that computes tables; part of every key, so a new engine gives new ids.
/// The suffix names what changes the numbers: the radius rule (Gauss–Kronrod 7/15, errors summed
/// in absolute value), the initial panel width (0.5 in x), the series cut-off of the batched sums
/// (terms below 1e-9 × tolerance of the largest), the proxy stage of 24 angles, the Chebyshev nodes
/// in θ for the orders the sums use (`chebsum`), the coefficient lanes' fused multiply-adds
/// (`fma`, a change of rounding) and their continued fractions stopping lane by lane (`lentz1`: the
/// start of the logarithmic derivative no longer iterates past its convergence; 1e-15 changes).
pub const ENGINE_VERSION: &str = concat!(
    "glory-optics/",
    env!("CARGO_PKG_VERSION"),
    "+gk15-sumabs-dx0.5-cut1e-9-proxy24-chebsum-fma-lentz1"
);
