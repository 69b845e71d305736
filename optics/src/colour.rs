//! Colour science: spectra to CIE XYZ, chromatic adaptation, sRGB, CIELAB and CIEDE2000.
//!
//! What goes in: a spectrum sampled on a wavelength grid (nm), and the spectrum of the light that the
//! eye takes as white (the reference). What comes out: CIE 1931 XYZ relative to that white, XYZ
//! adapted to D65 by the Bradford transform, linear and encoded sRGB, CIELAB and colour differences.
//!
//! ## Conventions
//! * Observer: CIE 1931 2° colour-matching functions `x̄, ȳ, z̄` (CIE 018:2019 dataset, 360–830 nm at
//!   1 nm, as distributed with colour-science 0.4.7; `optics/data/cie1931_2deg_1nm.csv`), linearly
//!   interpolated between the 1 nm samples. Outside 360–830 nm: [`OpticsError::OutOfRange`].
//! * Integration: the trapezoid rule on the caller's samples, `∫ S x̄ dλ ≈ Σ wᵢ S(λᵢ) x̄(λᵢ)` with
//!   `wᵢ = (λᵢ₊₁ − λᵢ₋₁)/2` (half intervals at the ends). CIE 15:2004 §7.1 defines XYZ as these
//!   integrals; the glory's colours come from spectral cancellation, so sample at ≤ 5 nm.
//!   Or, for coarse grids ([`SpectralIntegrator::cell_mean`], [`Integration::CellMean`]), each
//!   sample standing for its grid cell and the CMFs integrated over the cell, so that a 20 nm grid
//!   gives a flat spectrum's colour exactly and an illuminant averaged over the same cells (the
//!   sun's, `solar::SolarSpectrum::cell_means`) neither hits nor misses its Fraunhofer lines.
//! * Normalisation: [`SpectralIntegrator::xyz_relative`] gives `X = ∫ S x̄ dλ / ∫ S_ref ȳ dλ` (so the
//!   reference white has `Y = 1`, CIE 15:2004 eq. 7.1–7.3 with `k = 1/∫ S_ref ȳ dλ`);
//!   [`SpectralIntegrator::xyz`] gives the raw integrals (units of `S` times nm).
//! * XYZ is on the scale `Y_white = 1`; CIELAB on `L* ∈ [0, 100]`.
//! * sRGB (IEC 61966-2-1:1999): primaries R (0.64, 0.33), G (0.30, 0.60), B (0.15, 0.06), white D65
//!   (0.3127, 0.3290). The XYZ ↔ linear sRGB matrices are derived from these chromaticities at full
//!   precision (the standard's printed 4-decimal matrix is their rounding, and is tested against),
//!   so D65 maps to `R = G = B = 1` exactly. Linear values outside `[0, 1]` (out of gamut) are kept;
//!   clipping or gamut mapping is the renderer's choice.
//! * Sunlight is not D65: XYZ relative to the actual illuminant is adapted to D65 by the Bradford
//!   transform before the sRGB matrix ([`SrgbPipeline`] does all of it).
//!
//! ## Example
//! ```
//! use glory_optics::colour::SrgbPipeline;
//! let grid: Vec<f64> = (380..=780).step_by(5).map(f64::from).collect();
//! let white = vec![1.0; grid.len()]; // the light taken as white: equal energy here
//! let p = SrgbPipeline::new(&grid, &white)?;
//! let grey = p.linear_srgb(&vec![0.25; grid.len()])?;
//! assert!((grey.r - 0.25).abs() < 1e-9 && (grey.b - 0.25).abs() < 1e-9);
//! let srgb = p.srgb(&vec![0.25; grid.len()])?; // encoded, ≈ 0.537
//! assert!((srgb.g - 0.537).abs() < 1e-3);
//! # Ok::<(), glory_optics::OpticsError>(())
//! ```
//!
//! Architecture invariant: no files at run time (the table is embedded with `include_str!` and parsed
//! once), no global mutable state, and no NaN out: non-finite input is an [`OpticsError`].

use std::sync::OnceLock;

use crate::OpticsError;

/// Shortest wavelength of the colour-matching functions, nm.
pub const LAMBDA_MIN_NM: f64 = 360.0;
/// Longest wavelength of the colour-matching functions, nm.
pub const LAMBDA_MAX_NM: f64 = 830.0;

/// The embedded CIE 1931 2° table (CIE 018:2019 via colour-science 0.4.7), see the file's header.
const CMF_CSV: &str = include_str!("../data/cie1931_2deg_1nm.csv");

/// CIE XYZ tristimulus values (dimensionless, on the scale of the chosen normalisation).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Xyz {
    /// X.
    pub x: f64,
    /// Y (luminance factor).
    pub y: f64,
    /// Z.
    pub z: f64,
}

/// CIE 1976 L*a*b* (CIE 15:2004 §8.2.1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lab {
    /// Lightness L*, 0–100.
    pub l: f64,
    /// Red–green a*.
    pub a: f64,
    /// Yellow–blue b*.
    pub b: f64,
}

/// An RGB triple: linear or encoded sRGB, as the producing function says.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rgb {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
}

type Mat3 = [[f64; 3]; 3];

impl Xyz {
    /// XYZ from components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    /// XYZ from chromaticity `(x, y)` and luminance `Y` (CIE 15:2004 eq. 7.4 inverted):
    /// `X = x Y / y`, `Z = (1 − x − y) Y / y`. Requires finite inputs and `y > 0`.
    pub fn from_xy(x: f64, y: f64, lum: f64) -> Result<Self, OpticsError> {
        OpticsError::check_range("chromaticity x", x, 0.0, 1.0)?;
        OpticsError::check_range("chromaticity y", y, 1e-12, 1.0)?;
        check_finite("luminance Y", lum)?;
        Ok(Self::new(x * lum / y, lum, (1.0 - x - y) * lum / y))
    }

    /// Chromaticity `(x, y) = (X, Y)/(X + Y + Z)`; errors if `X + Y + Z` is not positive.
    pub fn chromaticity(&self) -> Result<(f64, f64), OpticsError> {
        self.check()?;
        let s = self.x + self.y + self.z;
        if s.is_nan() || s <= 0.0 {
            return Err(OpticsError::OutOfRange {
                name: "X + Y + Z (for chromaticity)",
                value: s,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        Ok((self.x / s, self.y / s))
    }

    fn check(&self) -> Result<(), OpticsError> {
        check_finite("X", self.x)?;
        check_finite("Y", self.y)?;
        check_finite("Z", self.z)?;
        Ok(())
    }

    fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    fn from_array(v: [f64; 3]) -> Self {
        Self::new(v[0], v[1], v[2])
    }
}

fn check_finite(name: &'static str, v: f64) -> Result<f64, OpticsError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(OpticsError::NonFinite { name, value: v })
    }
}

/// The cell of sample `i` of an increasing grid: from halfway to the previous sample (or the first
/// sample) to halfway to the next (or the last), nm.
pub fn cell(grid_nm: &[f64], i: usize) -> (f64, f64) {
    let n = grid_nm.len();
    let a = if i == 0 {
        grid_nm[0]
    } else {
        0.5 * (grid_nm[i - 1] + grid_nm[i])
    };
    let b = if i + 1 >= n {
        grid_nm[n - 1]
    } else {
        0.5 * (grid_nm[i] + grid_nm[i + 1])
    };
    (a, b)
}

/// `∫ₐᵇ f dλ` of column `col` of the 1 nm CMF table, as the piecewise-linear function through its
/// rows (exact for that function).
fn integrate_uniform_linear(t: &[[f64; 4]], col: usize, a: f64, b: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let at = |l: f64| {
        let pos = (l - LAMBDA_MIN_NM).clamp(0.0, (t.len() - 1) as f64);
        let i = (pos.floor() as usize).min(t.len() - 2);
        let f = pos - i as f64;
        t[i][col] + f * (t[i + 1][col] - t[i][col])
    };
    // Break at the table's nodes: on each piece the trapezoid rule is exact.
    let mut acc = 0.0;
    let mut x0 = a;
    while x0 < b {
        let next = ((x0 - LAMBDA_MIN_NM).floor() + 1.0 + LAMBDA_MIN_NM).min(b);
        acc += 0.5 * (next - x0) * (at(x0) + at(next));
        x0 = next;
    }
    acc
}

// ---------------------------------------------------------------------------------------------
// Colour-matching functions

/// The CIE 1931 2° table as `[λ, x̄, ȳ, z̄]` rows, 360–830 nm at 1 nm (471 rows), parsed once.
pub fn cmf_table() -> &'static [[f64; 4]] {
    static TABLE: OnceLock<Vec<[f64; 4]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut rows = Vec::with_capacity(471);
        for line in CMF_CSV.lines() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') || line.starts_with("wavelength") {
                continue;
            }
            let mut row = [0.0; 4];
            let mut n = 0;
            for (i, field) in line.split(',').enumerate() {
                assert!(i < 4, "CMF table: too many fields in {line:?}");
                row[i] = field
                    .trim()
                    .parse()
                    .unwrap_or_else(|e| panic!("CMF table: bad number in {line:?}: {e}"));
                n += 1;
            }
            assert_eq!(n, 4, "CMF table: expected 4 fields in {line:?}");
            rows.push(row);
        }
        // The embedded file is a build-time constant: check its layout once, loudly.
        assert_eq!(rows.len(), 471, "CMF table: expected 471 rows");
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r[0], LAMBDA_MIN_NM + i as f64, "CMF table: not 1 nm steps");
        }
        rows
    })
}

/// CIE 1931 2° colour-matching functions `(x̄, ȳ, z̄)(λ)` at `λ` in nm (360–830), returned as an
/// [`Xyz`]; linear interpolation between the 1 nm samples of the CIE 018:2019 table.
pub fn cmf(lambda_nm: f64) -> Result<Xyz, OpticsError> {
    OpticsError::check_range("wavelength (nm)", lambda_nm, LAMBDA_MIN_NM, LAMBDA_MAX_NM)?;
    Ok(cmf_unchecked(lambda_nm))
}

fn cmf_unchecked(lambda_nm: f64) -> Xyz {
    let t = cmf_table();
    let pos = lambda_nm - LAMBDA_MIN_NM;
    let i = (pos.floor() as usize).min(t.len() - 2);
    let f = pos - i as f64;
    let (a, b) = (t[i], t[i + 1]);
    Xyz::new(
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
        a[3] + f * (b[3] - a[3]),
    )
}

// ---------------------------------------------------------------------------------------------
// Spectrum → XYZ

/// Trapezoid-rule weights times `x̄ȳz̄` on a fixed wavelength grid, precomputed so that a spectrum on
/// that grid becomes XYZ in one dot product (the renderer converts many spectra on one grid).
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralIntegrator {
    grid: Vec<f64>,
    weights: Vec<[f64; 3]>,
}

impl SpectralIntegrator {
    /// For samples at `grid_nm`: finite, strictly increasing, at least 2, all within 360–830 nm.
    pub fn new(grid_nm: &[f64]) -> Result<Self, OpticsError> {
        if grid_nm.len() < 2 {
            return Err(OpticsError::InvalidList {
                name: "wavelength grid",
                reason: format!("need at least 2 wavelengths, got {}", grid_nm.len()),
            });
        }
        for &l in grid_nm {
            OpticsError::check_range("wavelength (nm)", l, LAMBDA_MIN_NM, LAMBDA_MAX_NM)?;
        }
        if let Some(p) = grid_nm.windows(2).find(|p| p[1] <= p[0]) {
            return Err(OpticsError::InvalidList {
                name: "wavelength grid",
                reason: format!("must be strictly increasing, got {} then {}", p[0], p[1]),
            });
        }
        let n = grid_nm.len();
        let weights = (0..n)
            .map(|i| {
                let lo = grid_nm[i.saturating_sub(1)];
                let hi = grid_nm[(i + 1).min(n - 1)];
                let w = 0.5 * (hi - lo);
                let c = cmf_unchecked(grid_nm[i]);
                [w * c.x, w * c.y, w * c.z]
            })
            .collect();
        Ok(Self {
            grid: grid_nm.to_vec(),
            weights,
        })
    }

    /// For samples at `grid_nm` (as [`SpectralIntegrator::new`]), each sample standing for its
    /// grid cell: the weight of sample `i` is `∫ x̄ȳz̄ dλ` over its cell `[c_i, c_{i+1}]`, the cell
    /// edges halfway between neighbouring samples (the grid's ends at the ends), with the
    /// colour-matching functions integrated exactly as the piecewise-linear functions of their
    /// 1 nm table. A spectrum constant over each cell integrates exactly, so a flat spectrum gives
    /// `∫ x̄ȳz̄ dλ` over the grid's span at any spacing; a coarse grid neither hits nor misses a
    /// narrow feature of the CMFs (in the manner of ASTM E308's weights, without their
    /// interpolation correction).
    pub fn cell_mean(grid_nm: &[f64]) -> Result<Self, OpticsError> {
        let mut s = Self::new(grid_nm)?;
        let t = cmf_table();
        for (i, w) in s.weights.iter_mut().enumerate() {
            let (a, b) = cell(grid_nm, i);
            *w = [1, 2, 3].map(|c| integrate_uniform_linear(t, c, a, b));
        }
        Ok(s)
    }

    /// A uniform grid `start, start + step, …, end` (nm); `end − start` must be a whole number of
    /// steps (to 1e-9 nm).
    pub fn uniform(start_nm: f64, end_nm: f64, step_nm: f64) -> Result<Self, OpticsError> {
        OpticsError::check_range("grid start (nm)", start_nm, LAMBDA_MIN_NM, LAMBDA_MAX_NM)?;
        OpticsError::check_range("grid end (nm)", end_nm, start_nm, LAMBDA_MAX_NM)?;
        OpticsError::check_range(
            "grid step (nm)",
            step_nm,
            1e-3,
            LAMBDA_MAX_NM - LAMBDA_MIN_NM,
        )?;
        let steps = (end_nm - start_nm) / step_nm;
        let n = steps.round();
        if (steps - n).abs() * step_nm > 1e-9 || n < 1.0 {
            return Err(OpticsError::InvalidList {
                name: "uniform wavelength grid",
                reason: format!("({end_nm} − {start_nm}) is not a positive multiple of {step_nm}"),
            });
        }
        let n = n as usize;
        let grid: Vec<f64> = (0..=n)
            .map(|i| {
                if i == n {
                    end_nm
                } else {
                    start_nm + step_nm * i as f64
                }
            })
            .collect();
        Self::new(&grid)
    }

    /// The wavelengths, nm.
    pub fn grid(&self) -> &[f64] {
        &self.grid
    }

    /// Raw tristimulus integrals `(∫ S x̄ dλ, ∫ S ȳ dλ, ∫ S z̄ dλ)` by the trapezoid rule (CIE 15:2004
    /// §7.1 with `k = 1`); units of `S` times nm. `spectrum` must match the grid and be finite.
    pub fn xyz(&self, spectrum: &[f64]) -> Result<Xyz, OpticsError> {
        if spectrum.len() != self.grid.len() {
            return Err(OpticsError::InvalidList {
                name: "spectrum",
                reason: format!(
                    "has {} samples, the grid has {}",
                    spectrum.len(),
                    self.grid.len()
                ),
            });
        }
        let mut acc = [0.0; 3];
        for (s, w) in spectrum.iter().zip(&self.weights) {
            check_finite("spectrum sample", *s)?;
            acc[0] += s * w[0];
            acc[1] += s * w[1];
            acc[2] += s * w[2];
        }
        Ok(Xyz::from_array(acc))
    }

    /// XYZ of `spectrum` relative to a reference white `reference` on the same grid:
    /// `X = ∫ S x̄ dλ / ∫ S_ref ȳ dλ` etc. (CIE 15:2004 eqs. 7.1–7.3 with `k = 1/∫ S_ref ȳ dλ`), so the
    /// reference itself has `Y = 1`. For a reflectance `R` under illuminant `I`, pass `R·I` and `I`.
    /// Errors if `∫ S_ref ȳ dλ` is not positive.
    pub fn xyz_relative(&self, spectrum: &[f64], reference: &[f64]) -> Result<Xyz, OpticsError> {
        let k = self.scale_for(reference)?;
        let v = self.xyz(spectrum)?;
        Ok(Xyz::new(k * v.x, k * v.y, k * v.z))
    }

    /// `k = 1/∫ S_ref ȳ dλ` for a reference white on this grid.
    pub fn scale_for(&self, reference: &[f64]) -> Result<f64, OpticsError> {
        let y = self.xyz(reference)?.y;
        if y.is_nan() || y <= 0.0 {
            return Err(OpticsError::OutOfRange {
                name: "∫ S_ref ȳ dλ of the reference white",
                value: y,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        Ok(1.0 / y)
    }
}

// ---------------------------------------------------------------------------------------------
// Matrices

fn mat_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

/// Inverse of a 3×3 matrix by the adjugate; `None` if (numerically) singular.
fn mat_inv(m: &Mat3) -> Option<Mat3> {
    let c = |i: usize, j: usize| {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
        m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    let scale = m.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    if det.is_nan() || det.abs() <= 1e-12 * scale.powi(3) {
        return None;
    }
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = c(j, i) / det;
        }
    }
    Some(out)
}

/// The D65 white point of sRGB, `(x, y) = (0.3127, 0.3290)`, `Y = 1` (IEC 61966-2-1:1999).
pub fn d65_white() -> Xyz {
    Xyz::new(0.3127 / 0.3290, 1.0, (1.0 - 0.3127 - 0.3290) / 0.3290)
}

struct SrgbMatrices {
    rgb_to_xyz: Mat3,
    xyz_to_rgb: Mat3,
}

/// `M` with `XYZ = M · RGB` from the primaries' chromaticities and the white point (the standard
/// derivation, e.g. SMPTE RP 177-1993 §3.3): columns `Sᵢ (xᵢ/yᵢ, 1, zᵢ/yᵢ)` with `S` chosen so that
/// `RGB = (1, 1, 1)` maps to the white.
fn srgb_matrices() -> &'static SrgbMatrices {
    static M: OnceLock<SrgbMatrices> = OnceLock::new();
    M.get_or_init(|| {
        let prim = [(0.64, 0.33), (0.30, 0.60), (0.15, 0.06)];
        let mut p = [[0.0; 3]; 3];
        for (j, (x, y)) in prim.iter().enumerate() {
            p[0][j] = x / y;
            p[1][j] = 1.0;
            p[2][j] = (1.0 - x - y) / y;
        }
        let s = mat_vec(
            &mat_inv(&p).expect("sRGB primaries are independent"),
            d65_white().to_array(),
        );
        let mut m = p;
        for row in &mut m {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell *= s[j];
            }
        }
        SrgbMatrices {
            rgb_to_xyz: m,
            xyz_to_rgb: mat_inv(&m).expect("invertible"),
        }
    })
}

/// The linear-sRGB → XYZ matrix (D65, `Y_white = 1`), derived at full precision; rounds to the
/// IEC 61966-2-1 printed matrix (0.4124, 0.3576, 0.1805; 0.2126, 0.7152, 0.0722; 0.0193, 0.1192, 0.9505).
pub fn srgb_to_xyz_matrix() -> [[f64; 3]; 3] {
    srgb_matrices().rgb_to_xyz
}

/// The XYZ → linear-sRGB matrix, the inverse of [`srgb_to_xyz_matrix`]; within 4e-4 of the printed
/// IEC 61966-2-1 matrix (3.2406, −1.5372, −0.4986; −0.9689, 1.8758, 0.0415; 0.0557, −0.2040, 1.0570),
/// which colour-science uses as is (so there D65 is white only to ≈ 1e-4).
pub fn xyz_to_srgb_matrix() -> [[f64; 3]; 3] {
    srgb_matrices().xyz_to_rgb
}

/// D65-relative XYZ (`Y_white = 1`) → linear sRGB (IEC 61966-2-1:1999 §5.2, matrix at full precision).
/// No clipping: out-of-gamut colours have components outside `[0, 1]`.
pub fn xyz_to_linear_srgb(xyz: Xyz) -> Result<Rgb, OpticsError> {
    xyz.check()?;
    let v = mat_vec(&srgb_matrices().xyz_to_rgb, xyz.to_array());
    Ok(Rgb {
        r: v[0],
        g: v[1],
        b: v[2],
    })
}

/// Linear sRGB → D65-relative XYZ, the inverse of [`xyz_to_linear_srgb`].
pub fn linear_srgb_to_xyz(rgb: Rgb) -> Result<Xyz, OpticsError> {
    for (name, v) in [("R", rgb.r), ("G", rgb.g), ("B", rgb.b)] {
        check_finite(name, v)?;
    }
    Ok(Xyz::from_array(mat_vec(
        &srgb_matrices().rgb_to_xyz,
        [rgb.r, rgb.g, rgb.b],
    )))
}

// ---------------------------------------------------------------------------------------------
// Chromatic adaptation

/// The (linearised) Bradford cone-response matrix (Lam 1985, PhD thesis, Univ. of Bradford; Hunt,
/// *The Reproduction of Colour*, 6th ed., 2004, §A.3; as used by ICC.1 v4 Annex E). Rows give
/// `(ρ, γ, β)` from XYZ.
pub const BRADFORD: [[f64; 3]; 3] = [
    [0.8951, 0.2664, -0.1614],
    [-0.7502, 1.7135, 0.0367],
    [0.0389, -0.0685, 1.0296],
];

/// The von Kries-type Bradford adaptation matrix from `source_white` to `target_white` (both XYZ):
/// `M = B⁻¹ · diag(ρ_t/ρ_s, γ_t/γ_s, β_t/β_s) · B` with `B` = [`BRADFORD`]. It maps the source white
/// exactly onto the target white. Errors: non-finite whites or a white with a non-positive cone
/// response.
pub fn bradford_matrix(source_white: Xyz, target_white: Xyz) -> Result<[[f64; 3]; 3], OpticsError> {
    source_white.check()?;
    target_white.check()?;
    let s = mat_vec(&BRADFORD, source_white.to_array());
    let t = mat_vec(&BRADFORD, target_white.to_array());
    for v in s.iter().chain(&t) {
        if v.is_nan() || *v <= 0.0 {
            return Err(OpticsError::OutOfRange {
                name: "Bradford cone response of a white point",
                value: *v,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
    }
    let d = [
        [t[0] / s[0], 0.0, 0.0],
        [0.0, t[1] / s[1], 0.0],
        [0.0, 0.0, t[2] / s[2]],
    ];
    let b_inv = mat_inv(&BRADFORD).expect("Bradford matrix is invertible");
    Ok(mat_mul(&b_inv, &mat_mul(&d, &BRADFORD)))
}

/// Adapt `xyz`, seen under `source_white`, to `target_white` by [`bradford_matrix`].
pub fn adapt_bradford(xyz: Xyz, source_white: Xyz, target_white: Xyz) -> Result<Xyz, OpticsError> {
    xyz.check()?;
    let m = bradford_matrix(source_white, target_white)?;
    Ok(Xyz::from_array(mat_vec(&m, xyz.to_array())))
}

// ---------------------------------------------------------------------------------------------
// sRGB transfer function

/// sRGB encoding (inverse EOTF) of one linear component, IEC 61966-2-1:1999 eq. 5.2:
/// `12.92 v` for `v ≤ 0.0031308`, else `1.055 v^(1/2.4) − 0.055`. Values below 0 follow the linear
/// segment and values above 1 the power law (no clipping), as colour-science does.
pub fn srgb_encode(v: f64) -> Result<f64, OpticsError> {
    check_finite("linear sRGB component", v)?;
    Ok(if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    })
}

/// sRGB decoding (EOTF), IEC 61966-2-1:1999 eq. 5.1: `V/12.92` for `V ≤ 0.04045`, else
/// `((V + 0.055)/1.055)^2.4`; the inverse of [`srgb_encode`].
pub fn srgb_decode(v: f64) -> Result<f64, OpticsError> {
    check_finite("encoded sRGB component", v)?;
    Ok(if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    })
}

/// [`srgb_encode`] on each component.
pub fn encode_rgb(rgb: Rgb) -> Result<Rgb, OpticsError> {
    Ok(Rgb {
        r: srgb_encode(rgb.r)?,
        g: srgb_encode(rgb.g)?,
        b: srgb_encode(rgb.b)?,
    })
}

/// [`srgb_decode`] on each component.
pub fn decode_rgb(rgb: Rgb) -> Result<Rgb, OpticsError> {
    Ok(Rgb {
        r: srgb_decode(rgb.r)?,
        g: srgb_decode(rgb.g)?,
        b: srgb_decode(rgb.b)?,
    })
}

// ---------------------------------------------------------------------------------------------
// CIELAB

const LAB_EPS: f64 = 216.0 / 24389.0; // (6/29)³
const LAB_KAPPA: f64 = 24389.0 / 27.0; // (29/3)³

/// CIE 1976 L*a*b* of `xyz` relative to `white` (CIE 15:2004 eqs. 8.1–8.3, with the exact rational
/// constants `ε = (6/29)³`, `κ = (29/3)³` of CIE 15:2004 Note 8.4): `f(t) = t^(1/3)` for `t > ε`, else
/// `(κ t + 16)/116`; `L* = 116 f(Y/Yₙ) − 16`, `a* = 500 (f(X/Xₙ) − f(Y/Yₙ))`,
/// `b* = 200 (f(Y/Yₙ) − f(Z/Zₙ))`. The white's components must be positive.
pub fn xyz_to_lab(xyz: Xyz, white: Xyz) -> Result<Lab, OpticsError> {
    xyz.check()?;
    check_white(white)?;
    let f = |t: f64| {
        if t > LAB_EPS {
            t.cbrt()
        } else {
            (LAB_KAPPA * t + 16.0) / 116.0
        }
    };
    let (fx, fy, fz) = (f(xyz.x / white.x), f(xyz.y / white.y), f(xyz.z / white.z));
    Ok(Lab {
        l: 116.0 * fy - 16.0,
        a: 500.0 * (fx - fy),
        b: 200.0 * (fy - fz),
    })
}

/// Inverse of [`xyz_to_lab`] (CIE 15:2004 §8.2.1 inverted).
pub fn lab_to_xyz(lab: Lab, white: Xyz) -> Result<Xyz, OpticsError> {
    for (name, v) in [("L*", lab.l), ("a*", lab.a), ("b*", lab.b)] {
        check_finite(name, v)?;
    }
    check_white(white)?;
    let fy = (lab.l + 16.0) / 116.0;
    let fx = fy + lab.a / 500.0;
    let fz = fy - lab.b / 200.0;
    let finv = |f: f64| {
        let t = f * f * f;
        if t > LAB_EPS {
            t
        } else {
            (116.0 * f - 16.0) / LAB_KAPPA
        }
    };
    Ok(Xyz::new(
        white.x * finv(fx),
        white.y * finv(fy),
        white.z * finv(fz),
    ))
}

fn check_white(white: Xyz) -> Result<(), OpticsError> {
    white.check()?;
    for (name, v) in [
        ("white X", white.x),
        ("white Y", white.y),
        ("white Z", white.z),
    ] {
        OpticsError::check_range(name, v, f64::MIN_POSITIVE, f64::MAX)?;
    }
    Ok(())
}

/// CIEDE2000 colour difference ΔE₀₀ with `k_L = k_C = k_H = 1`, implemented as in Sharma, Wu & Dalal
/// (2005), Color Res. Appl. 30, 21–30, eqs. 1–22, including their conventions for the hue angle of
/// neutral colours (`h′ = 0` when `a′ = b′ = 0`), the mean hue (eq. 14) and `Δh′` (eq. 10).
pub fn delta_e_2000(lab1: Lab, lab2: Lab) -> Result<f64, OpticsError> {
    for (name, v) in [
        ("L*₁", lab1.l),
        ("a*₁", lab1.a),
        ("b*₁", lab1.b),
        ("L*₂", lab2.l),
        ("a*₂", lab2.a),
        ("b*₂", lab2.b),
    ] {
        check_finite(name, v)?;
    }
    use std::f64::consts::PI;
    let deg = PI / 180.0;
    let pow7 = |x: f64| x.powi(7);
    let c25_7 = pow7(25.0);
    // eqs. 2–5
    let c1 = lab1.a.hypot(lab1.b);
    let c2 = lab2.a.hypot(lab2.b);
    let c_bar = 0.5 * (c1 + c2);
    let g = 0.5 * (1.0 - (pow7(c_bar) / (pow7(c_bar) + c25_7)).sqrt());
    let a1p = (1.0 + g) * lab1.a;
    let a2p = (1.0 + g) * lab2.a;
    let c1p = a1p.hypot(lab1.b);
    let c2p = a2p.hypot(lab2.b);
    // eq. 7: hue angle in degrees, [0, 360), 0 for neutral.
    let hue = |b: f64, ap: f64| {
        if b == 0.0 && ap == 0.0 {
            0.0
        } else {
            let h = b.atan2(ap) / deg;
            if h < 0.0 { h + 360.0 } else { h }
        }
    };
    let h1p = hue(lab1.b, a1p);
    let h2p = hue(lab2.b, a2p);
    // eqs. 8–12
    let dlp = lab2.l - lab1.l;
    let dcp = c2p - c1p;
    let dhp = if c1p * c2p == 0.0 {
        0.0
    } else {
        let d = h2p - h1p;
        if d > 180.0 {
            d - 360.0
        } else if d < -180.0 {
            d + 360.0
        } else {
            d
        }
    };
    let d_big_hp = 2.0 * (c1p * c2p).sqrt() * (0.5 * dhp * deg).sin();
    // eqs. 13–22
    let l_bar = 0.5 * (lab1.l + lab2.l);
    let cp_bar = 0.5 * (c1p + c2p);
    let hp_bar = if c1p * c2p == 0.0 {
        h1p + h2p
    } else if (h1p - h2p).abs() <= 180.0 {
        0.5 * (h1p + h2p)
    } else if h1p + h2p < 360.0 {
        0.5 * (h1p + h2p + 360.0)
    } else {
        0.5 * (h1p + h2p - 360.0)
    };
    let t = 1.0 - 0.17 * ((hp_bar - 30.0) * deg).cos()
        + 0.24 * (2.0 * hp_bar * deg).cos()
        + 0.32 * ((3.0 * hp_bar + 6.0) * deg).cos()
        - 0.20 * ((4.0 * hp_bar - 63.0) * deg).cos();
    let d_theta = 30.0 * (-((hp_bar - 275.0) / 25.0).powi(2)).exp();
    let r_c = 2.0 * (pow7(cp_bar) / (pow7(cp_bar) + c25_7)).sqrt();
    let l50 = (l_bar - 50.0).powi(2);
    let s_l = 1.0 + 0.015 * l50 / (20.0 + l50).sqrt();
    let s_c = 1.0 + 0.045 * cp_bar;
    let s_h = 1.0 + 0.015 * cp_bar * t;
    let r_t = -(2.0 * d_theta * deg).sin() * r_c;
    let (tl, tc, th) = (dlp / s_l, dcp / s_c, d_big_hp / s_h);
    Ok((tl * tl + tc * tc + th * th + r_t * tc * th)
        .max(0.0)
        .sqrt())
}

// ---------------------------------------------------------------------------------------------
// The whole chain

/// Spectrum → (XYZ relative to a reference white) → Bradford to D65 → linear sRGB → encoded sRGB,
/// on one wavelength grid. The reference spectrum (e.g. the sunlight reaching the fog) is the white:
/// a spectrum equal to it comes out as `R = G = B = 1` (linear), and any spectrum proportional to it
/// as a neutral grey.
#[derive(Debug, Clone, PartialEq)]
pub struct SrgbPipeline {
    integrator: SpectralIntegrator,
    k: f64,
    white: Xyz,
    to_rgb: Mat3,
}

/// How a [`SrgbPipeline`] integrates a sampled spectrum against the colour-matching functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integration {
    /// The trapezoid rule on the samples, CMFs sampled at them ([`SpectralIntegrator::new`]).
    #[default]
    Trapezoid,
    /// Each sample stands for its grid cell, CMFs integrated over it
    /// ([`SpectralIntegrator::cell_mean`]).
    CellMean,
}

/// Which white a [`SrgbPipeline`] maps to the display's D65.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Adaptation {
    /// The reference: Bradford from the reference's chromaticity to D65, so the reference itself
    /// comes out neutral (the eye adapted to that light).
    #[default]
    ToReference,
    /// None: XYZ goes to sRGB as it is (D65 is the white), so the reference keeps its own colour
    /// (a daylight-balanced camera); the reference still has `Y = 1`.
    None,
}

impl SrgbPipeline {
    /// Build for `grid_nm` (see [`SpectralIntegrator::new`]) and `reference` white on it.
    pub fn new(grid_nm: &[f64], reference: &[f64]) -> Result<Self, OpticsError> {
        Self::with(
            grid_nm,
            reference,
            Integration::Trapezoid,
            Adaptation::ToReference,
        )
    }

    /// Build with a choice of integration and of the white that maps to D65.
    pub fn with(
        grid_nm: &[f64],
        reference: &[f64],
        integration: Integration,
        adaptation: Adaptation,
    ) -> Result<Self, OpticsError> {
        let integrator = match integration {
            Integration::Trapezoid => SpectralIntegrator::new(grid_nm)?,
            Integration::CellMean => SpectralIntegrator::cell_mean(grid_nm)?,
        };
        let k = integrator.scale_for(reference)?;
        let raw = integrator.xyz(reference)?;
        let white = Xyz::new(k * raw.x, 1.0, k * raw.z);
        let adapt = match adaptation {
            Adaptation::ToReference => bradford_matrix(white, d65_white())?,
            Adaptation::None => {
                white.check()?;
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            }
        };
        let to_rgb = mat_mul(&srgb_matrices().xyz_to_rgb, &adapt);
        Ok(Self {
            integrator,
            k,
            white,
            to_rgb,
        })
    }

    /// The integrator (grid and weights).
    pub fn integrator(&self) -> &SpectralIntegrator {
        &self.integrator
    }

    /// XYZ of the reference white (`Y = 1`).
    pub fn white(&self) -> Xyz {
        self.white
    }

    /// XYZ of `spectrum` relative to the reference white (`Y_white = 1`), before adaptation.
    pub fn xyz(&self, spectrum: &[f64]) -> Result<Xyz, OpticsError> {
        let v = self.integrator.xyz(spectrum)?;
        Ok(Xyz::new(self.k * v.x, self.k * v.y, self.k * v.z))
    }

    /// XYZ adapted to D65 by Bradford (the input to the sRGB matrix of [`SrgbPipeline::new`]).
    pub fn xyz_d65(&self, spectrum: &[f64]) -> Result<Xyz, OpticsError> {
        adapt_bradford(self.xyz(spectrum)?, self.white, d65_white())
    }

    /// Linear sRGB, unclipped.
    pub fn linear_srgb(&self, spectrum: &[f64]) -> Result<Rgb, OpticsError> {
        let v = mat_vec(&self.to_rgb, self.xyz(spectrum)?.to_array());
        Ok(Rgb {
            r: v[0],
            g: v[1],
            b: v[2],
        })
    }

    /// Encoded sRGB (transfer function applied to the unclipped linear values).
    pub fn srgb(&self, spectrum: &[f64]) -> Result<Rgb, OpticsError> {
        encode_rgb(self.linear_srgb(spectrum)?)
    }
}
