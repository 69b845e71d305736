//! Requested angles served from Chebyshev nodes in θ ([`AngleInterpolation`]): the exact
//! barycentric map (Berrut & Trefethen 2004, SIAM Rev. 46, 501, eq. 5.2) for the final intensities,
//! the local Lagrange one for the panels' error estimates, and the kernel that applies the map.

use crate::OpticsError;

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
    /// The requested angles, degrees, in request order.
    requested_deg: Vec<f64>,
    /// The barycentric weights of the nodes (second-kind points: ±1, halved at the ends).
    bary: Vec<f64>,
    pub(super) requested: usize,
    /// For the panels' error estimates: per requested angle, the first of its [`LOCAL`] nearest
    /// nodes and their Lagrange weights.
    local: Vec<(usize, [f64; LOCAL])>,
}

/// Largest map from nodes to requested angles [`AngleInterpolation`] takes on (nodes × angles × 8
/// bytes: 1.5 MB for 601 angles; the exact map is formed as it is applied, once per table, and not
/// stored); beyond it the angles are evaluated directly.
pub const INTERPOLATION_MAX_BYTES: usize = 64 << 20;

/// How many Chebyshev nodes [`AngleInterpolation::new`] takes for the distinct sorted angles
/// `sorted` (of `requested` angles in all) up to order `n_max`: about 2·n_max·(half the span in
/// radians) + 12·(that)^⅓ + 10; `None` where that would not be fewer than 0.8 of the angles, for
/// fewer than 3 angles, or past [`INTERPOLATION_MAX_BYTES`].
pub(super) fn interpolation_nodes(sorted: &[f64], requested: usize, n_max: usize) -> Option<usize> {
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
        let Some(count) = interpolation_nodes(&sorted, degrees.len(), n_max) else {
            return Ok(None);
        };
        Ok(Some(Self::with_count(degrees, count)))
    }

    /// `count` nodes (at least 2) for `degrees`, whatever the orders: exact only for quantities of
    /// a degree the nodes carry (for measurements, [`BuildOptions::sum_nodes`]).
    ///
    /// [`BuildOptions::sum_nodes`]: super::BuildOptions::sum_nodes
    pub fn with_count(degrees: &[f64], count: usize) -> Self {
        let sorted = sorted_distinct(degrees);
        let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
        let count = count.max(2);
        let last = count - 1;
        let nodes_deg = node_degrees(lo, hi, count);
        let bary: Vec<f64> = (0..count)
            .map(|i| {
                let s = if i % 2 == 0 { 1.0 } else { -1.0 };
                if i == 0 || i == last { 0.5 * s } else { s }
            })
            .collect();
        // Nodes run from hi down to lo; the LOCAL nearest to d form a window.
        let local = degrees
            .iter()
            .map(|&d| {
                // The first node at or below d, or the one before it (the nodes descend).
                let i = nodes_deg.partition_point(|&n| n > d).min(count - 1);
                let nearest = match i {
                    0 => 0,
                    i if (nodes_deg[i - 1] - d).abs() <= (nodes_deg[i] - d).abs() => i - 1,
                    i => i,
                };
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
        Self {
            nodes_deg,
            requested_deg: degrees.to_vec(),
            bary,
            requested: degrees.len(),
            local,
        }
    }

    /// Values at the nodes → values at the requested angles, by the exact (barycentric) map,
    /// formed as it is applied: a division per node and angle, once per table and band.
    pub fn apply(&self, at_nodes: &[f64]) -> Vec<f64> {
        self.requested_deg
            .iter()
            .map(|&d| {
                if let Some(k) = self.nodes_deg.iter().position(|&n| n == d) {
                    return at_nodes[k];
                }
                let (mut num, mut den) = (0.0, 0.0);
                for ((&n, &w), &v) in self.nodes_deg.iter().zip(&self.bary).zip(at_nodes) {
                    let r = w / (d - n);
                    num += r * v;
                    den += r;
                }
                num / den
            })
            .collect()
    }
}

impl AngleInterpolation {
    /// Values at the nodes → their moduli at the requested angles by the local interpolation (for
    /// error estimates only), appended to `out`.
    pub(super) fn apply_local_abs(&self, at_nodes: &[f64], out: &mut Vec<f64>) {
        out.extend(self.local.iter().map(|(start, w)| {
            let v: f64 = w.iter().zip(&at_nodes[*start..]).map(|(w, v)| w * v).sum();
            v.abs()
        }));
    }

    /// Values at the nodes → values at the requested angles by the local interpolation (about
    /// 1e-4 of the values: for the refinement's scale, not the table), appended to `out`.
    pub(super) fn apply_local(&self, at_nodes: &[f64], out: &mut Vec<f64>) {
        out.extend(self.local.iter().map(|(start, w)| {
            w.iter()
                .zip(&at_nodes[*start..])
                .map(|(w, v)| w * v)
                .sum::<f64>()
        }));
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.nodes_deg.len()
    }
}

/// `count` Chebyshev–Lobatto nodes over [lo, hi] degrees, from hi down to lo, both ends exact.
pub(super) fn node_degrees(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let mid = 0.5 * (lo + hi);
    let last = count.saturating_sub(1).max(1);
    (0..count)
        .map(|i| match i {
            0 => hi,
            i if i == last => lo,
            i => mid + 0.5 * (hi - lo) * (std::f64::consts::PI * i as f64 / last as f64).cos(),
        })
        .collect()
}

/// The distinct values of `degrees`, ascending.
pub(super) fn sorted_distinct(degrees: &[f64]) -> Vec<f64> {
    let mut sorted = degrees.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    sorted.dedup();
    sorted
}
