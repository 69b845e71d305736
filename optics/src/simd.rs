//! The instruction set the vector kernels run with, detected once per process.
//!
//! The kernels with vector builds (the angular sums of `mie::amplitudes` and `mie::batch`, the
//! coefficient lanes of `mie::coefficient_lanes`, the map from Chebyshev nodes to requested angles
//! of `polydisperse::interpolation`) each compile the same generic code three times:
//! `#[target_feature(enable = "avx512f,avx2,fma")]`, `#[target_feature(enable = "avx2,fma")]` and
//! the target's baseline (SSE2 on x86-64). Which one runs is chosen here, for all of them alike:
//! [`level`] asks the processor once (`is_x86_feature_detected!`) and caches the answer, and every
//! dispatch site matches on it. A `#[target_feature]` build may be called only for a level [`level`]
//! returned or one below it (`supported`, in the tests, lists those).
//!
//! The builds with FMA round differently from the baseline (one rounding per multiply-add instead of
//! two), so the baseline's tables differ from theirs in the last bits; the AVX2 and AVX-512 builds
//! differ only in vector width and agree to the bit.

use std::sync::OnceLock;

/// An instruction set the kernels have a build for, lowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Level {
    /// No run-time features: the target's baseline, separate multiply and add.
    Baseline,
    /// AVX2 with FMA.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512F with AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// The highest level this processor runs, detected on the first call and cached for the process.
pub(crate) fn level() -> Level {
    static LEVEL: OnceLock<Level> = OnceLock::new();
    *LEVEL.get_or_init(detect)
}

/// Ask the processor: AVX-512F, AVX2 and FMA for [`Level::Avx512`], AVX2 and FMA for
/// [`Level::Avx2`], else [`Level::Baseline`].
fn detect() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx512f") && has!("avx2") && has!("fma") {
            return Level::Avx512;
        }
        if has!("avx2") && has!("fma") {
            return Level::Avx2;
        }
    }
    Level::Baseline
}

/// Every level this processor runs, lowest first: the builds a test can compare.
#[cfg(test)]
pub(crate) fn supported() -> Vec<Level> {
    #[allow(unused_mut)]
    let mut all = vec![Level::Baseline];
    #[cfg(target_arch = "x86_64")]
    all.extend([Level::Avx2, Level::Avx512]);
    all.retain(|&l| l <= level());
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cached level is the detected one, and the baseline is always among the supported.
    #[test]
    fn level_is_detected_once_and_the_baseline_is_supported() {
        assert_eq!(level(), detect());
        assert_eq!(level(), level());
        let s = supported();
        assert_eq!(s.first(), Some(&Level::Baseline));
        assert_eq!(s.last(), Some(&level()));
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }
}
