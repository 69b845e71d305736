//! The 7-point Gauss / 15-point Kronrod pair on [−1, 1] (Kronrod 1965; the constants as tabulated in
//! QUADPACK, Piessens, de Doncker-Kapenga, Überhuber & Kahaner 1983, routine QK15).
//!
//! The Kronrod rule reuses the Gauss nodes, so one set of 15 evaluations gives both an integral
//! (Kronrod, exact to degree 22) and an error estimate |K15 − G7| (G7 is exact to degree 13 only, so
//! the difference overestimates the Kronrod rule's error wherever the integrand is resolved).

/// Kronrod abscissae, descending, the last is 0; odd indices (1, 3, 5, 7) are the Gauss nodes.
pub(crate) const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights for `XGK`.
pub(crate) const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights for `XGK[1]`, `XGK[3]`, `XGK[5]`, `XGK[7]`.
pub(crate) const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The 10-point Gauss / 21-point Kronrod pair (QUADPACK routine QK21, the same source): Kronrod
/// abscissae, descending, the last 0; odd indices are the Gauss nodes.
pub(crate) const XGK21: [f64; 11] = [
    0.995_657_163_025_808_1,
    0.973_906_528_517_171_7,
    0.930_157_491_355_708_2,
    0.865_063_366_688_984_5,
    0.780_817_726_586_416_9,
    0.679_409_568_299_024_4,
    0.562_757_134_668_604_7,
    0.433_395_394_129_247_2,
    0.294_392_862_701_460_2,
    0.148_874_338_981_631_2,
    0.0,
];
/// Kronrod weights for `XGK21`.
pub(crate) const WGK21: [f64; 11] = [
    0.011_694_638_867_371_874,
    0.032_558_162_307_964_73,
    0.054_755_896_574_351_996,
    0.075_039_674_810_919_95,
    0.093_125_454_583_697_6,
    0.109_387_158_802_297_64,
    0.123_491_976_262_065_85,
    0.134_709_217_311_473_33,
    0.142_775_938_577_060_08,
    0.147_739_104_901_338_5,
    0.149_445_554_002_916_9,
];
/// Gauss weights for `XGK21[1]`, `[3]`, `[5]`, `[7]`, `[9]` (the centre is not a 10-point Gauss
/// node).
pub(crate) const WG21: [f64; 5] = [
    0.066_671_344_308_688_14,
    0.149_451_349_150_580_6,
    0.219_086_362_515_982_04,
    0.269_266_719_309_996_35,
    0.295_524_224_714_752_87,
];

/// The 3-point Gauss / 7-point Kronrod pair (Kronrod 1965; the values as in Laurie 1997's table of
/// Gauss–Kronrod rules): abscissae, descending, the last 0; odd indices are the Gauss nodes
/// (±√(3/5)) and so is the centre.
pub(crate) const XGK7: [f64; 4] = [
    0.960_491_268_708_020_3,
    0.774_596_669_241_483_4,
    0.434_243_749_346_802_56,
    0.0,
];
/// Kronrod weights for `XGK7`.
pub(crate) const WGK7: [f64; 4] = [
    0.104_656_226_026_467_27,
    0.268_488_089_868_333_44,
    0.401_397_414_775_962_2,
    0.450_916_538_658_474_14,
];
/// Gauss weights for `XGK7[1]` and the centre: 5/9 and 8/9.
pub(crate) const WG7: [f64; 2] = [5.0 / 9.0, 8.0 / 9.0];

/// Most nodes of any panel rule.
pub(crate) const MAX_NODES: usize = 21;

/// The Gauss–Kronrod pair a panel is integrated with: every pair gives the Kronrod integral and the
/// error estimate |K − G| from one set of evaluations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PanelRule {
    /// Gauss 3 / Kronrod 7.
    K7,
    /// Gauss 7 / Kronrod 15 (QK15).
    K15,
    /// Gauss 10 / Kronrod 21 (QK21).
    K21,
}

impl PanelRule {
    /// Radii a panel evaluates.
    pub const fn nodes(self) -> usize {
        match self {
            PanelRule::K7 => 7,
            PanelRule::K15 => 15,
            PanelRule::K21 => 21,
        }
    }
}

/// A panel's nodes on [a, b] with their Kronrod and Gauss weights (the Gauss weight is 0 on the
/// Kronrod-only nodes), the first `rule.nodes()` entries of the array.
pub(crate) struct Nodes {
    pub(crate) all: [(f64, f64, f64); MAX_NODES],
    pub(crate) len: usize,
}

impl Nodes {
    pub(crate) fn as_slice(&self) -> &[(f64, f64, f64)] {
        &self.all[..self.len]
    }
}

/// The nodes of `rule` on [a, b] (pairs symmetric about the centre, the centre last).
pub(crate) fn rule_nodes(rule: PanelRule, a: f64, b: f64) -> Nodes {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let (xgk, wgk, wg): (&[f64], &[f64], &[f64]) = match rule {
        PanelRule::K7 => (&XGK7, &WGK7, &WG7),
        PanelRule::K15 => (&XGK, &WGK, &WG),
        PanelRule::K21 => (&XGK21, &WGK21, &WG21),
    };
    let half = xgk.len() - 1;
    let mut all = [(0.0, 0.0, 0.0); MAX_NODES];
    for k in 0..half {
        let g = if k % 2 == 1 { wg[k / 2] } else { 0.0 };
        all[2 * k] = (c - h * xgk[k], h * wgk[k], h * g);
        all[2 * k + 1] = (c + h * xgk[k], h * wgk[k], h * g);
    }
    // The centre is a Gauss node of the odd-order Gauss rule (7) only.
    let g = if half % 2 == 1 { wg[half / 2] } else { 0.0 };
    all[2 * half] = (c, h * wgk[half], h * g);
    Nodes {
        all,
        len: 2 * half + 1,
    }
}

/// The 15 nodes of the rule on [a, b], with their Kronrod and Gauss weights (the Gauss weight is 0
/// on the Kronrod-only nodes).
#[cfg(test)]
pub(crate) fn nodes(a: f64, b: f64) -> [(f64, f64, f64); 15] {
    let n = rule_nodes(PanelRule::K15, a, b);
    let mut out = [(0.0, 0.0, 0.0); 15];
    out.copy_from_slice(n.as_slice());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks that the Kronrod weights of `nodes` (on [0.5, 2]) integrate x^d exactly up to
    /// `kronrod_degree`, and the Gauss weights up to `gauss_degree`.
    fn assert_exact(nodes: &[(f64, f64, f64)], kronrod_degree: i32, gauss_degree: i32, name: &str) {
        for degree in 0..=kronrod_degree {
            let (mut k, mut g) = (0.0, 0.0);
            for &(x, wk, wg) in nodes {
                let f = x.powi(degree);
                k += wk * f;
                g += wg * f;
            }
            let exact = (2f64.powi(degree + 1) - 0.5f64.powi(degree + 1)) / (degree + 1) as f64;
            assert!(
                (k - exact).abs() < 1e-13 * exact,
                "{name} Kronrod, degree {degree}"
            );
            if degree <= gauss_degree {
                assert!(
                    (g - exact).abs() < 1e-13 * exact,
                    "{name} Gauss, degree {degree}"
                );
            }
        }
    }

    #[test]
    fn k7_exact_for_polynomials_of_its_degree() {
        assert_exact(
            rule_nodes(PanelRule::K7, 0.5, 2.0).as_slice(),
            10,
            5,
            "7-point",
        );
    }

    #[test]
    fn k21_exact_for_polynomials_of_its_degree() {
        assert_exact(
            rule_nodes(PanelRule::K21, 0.5, 2.0).as_slice(),
            31,
            19,
            "21-point",
        );
        // Degree 32 is beyond the 21-point rule: the test can fail.
        let k: f64 = rule_nodes(PanelRule::K21, -1.0, 1.0)
            .as_slice()
            .iter()
            .map(|&(x, wk, _)| wk * x.powi(32))
            .sum();
        assert!((k - 2.0 / 33.0).abs() > 1e-12);
    }

    #[test]
    fn exact_for_polynomials_of_their_degree() {
        assert_exact(&nodes(0.5, 2.0), 22, 13, "15-point");
    }
}
