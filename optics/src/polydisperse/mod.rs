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
//! The pair is a choice ([`BuildOptions::rule`], [`PanelRule`]): the 3/7 and 10/21 pairs build
//! the same table to within the tolerance, for measurements; the 7/15 pair is the default. On the
//! glory slice at 1e-3 (r_eff 10 µm) the 7-point pair sums 18 % less counted work for a true error
//! of 3.1e-4 against the default's 5.4e-4 (the same estimate, 9.8e-4), with about as many
//! coefficient computations and no clear gain in CPU time; the 21-point pair needs 23 % more radii
//! (BENCHMARKS.md §2.4).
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
//! A panel's share is a cosine polynomial of the degree its own radii's orders give, so the full
//! stage splits the size range into **size bands** [`BAND_RATIO`] = 1.25 apart in x (from the
//! largest droplet down; at most 24, their tables together within [`BATCH_TABLE_MAX_BYTES`]), each
//! summed at the nodes of its own top order: on the glory slice 31 % fewer (term × angle × radius)
//! units than at the largest droplet's nodes, 39 % on the full sphere (r_eff 10 µm; BENCHMARKS.md §2.4). Each band's sums go to the
//! requested angles by the exact map once, at the end; each panel's error estimate, and the scale
//! the refinement compares it with, by a local interpolation (to about 1e-4 of the values).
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
//! Bounded whatever the request: each wavelength's tables of πₙ ± τₙ, one per size band, are
//! together at most [`BATCH_TABLE_MAX_BYTES`] (256 MiB; a top table beyond it makes the builder
//! fall back to the recurrence, which needs no table: 16 bytes × (evaluated angles rounded up to 16)
//! × (n_max rounded up to even + 2), e.g. 2 MB for the 283 nodes of 601 angles at x ≤ 343, and the
//! bands below it about 2.8× that together), the proxy stage's is smaller; the maps from nodes to
//! requested angles are formed as they are applied, and hold 88 bytes per requested angle and band
//! (each map at most [`INTERPOLATION_MAX_BYTES`] if it were stored);
//! each thread holds 15 × angles × 32 bytes of amplitudes; one wavelength's panels hold at most
//! `max_panels × (3·angles + 7) × 8` bytes, and a proxy stage's at most that much more for the
//! full-angle panels it speculated (each counted against the same `max_panels`); two wavelengths are
//! in flight at once.
//!
//! [`BatchTable`]: crate::mie::BatchTable

mod build;
mod estimate;
mod interpolation;
mod kronrod;
mod refine;
mod request;
mod scratch;
mod stage;
mod table;

pub use build::{
    AngularKernel, BAND_RATIO, BATCH_TABLE_MAX_BYTES, BuildOptions, PROXY_ANGLES, PanelRule,
    WAVELENGTHS_AT_ONCE, build, build_with_kernel, build_with_options,
};
pub use estimate::CostEstimate;
pub use interpolation::{AngleInterpolation, INTERPOLATION_MAX_BYTES};
pub use request::{
    DEFAULT_MAX_PANELS, INITIAL_PANEL_DX, IndexModel, TOLERANCE_MAX, TOLERANCE_MIN, TableRequest,
};
pub use stage::SPECULATION_SCORE;
pub(crate) use table::finish_wavelength;
pub use table::{SizeAveragedTable, WavelengthResult};
