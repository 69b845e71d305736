//! Colour science against published data (CIE tables, IEC 61966-2-1, Sharma et al. 2005) and, through
//! `tests/colour_check.py`, against the colour-science Python package.
//!
//! The Python check needs a Python that imports colour-science and numpy (`glory_testkit::python`:
//! `GLORY_PYTHON`, else the venv of `scripts/test.sh`, else `python3`); without one it is skipped
//! with one line, or fails under `GLORY_REQUIRE_ALL=1`. A disagreement always fails.

use glory_optics::OpticsError;
use glory_optics::colour::{
    Lab, Rgb, SpectralIntegrator, SrgbPipeline, Xyz, adapt_bradford, bradford_matrix, cmf,
    cmf_table, d65_white, delta_e_2000, lab_to_xyz, linear_srgb_to_xyz, srgb_decode, srgb_encode,
    srgb_to_xyz_matrix, xyz_to_lab, xyz_to_linear_srgb, xyz_to_srgb_matrix,
};

fn grid_1nm() -> Vec<f64> {
    (360..=830).map(f64::from).collect()
}

/// Planck's law up to a constant, `λ⁻⁵ / (exp(c₂/(λT)) − 1)`, `c₂ = hc/k = 1.438776877e-2 m K`
/// (CODATA 2018), λ in nm.
fn planck(lambda_nm: f64, t_k: f64) -> f64 {
    let l = lambda_nm * 1e-9;
    let c2 = 1.438_776_877e-2;
    1.0 / (l.powi(5) * (c2 / (l * t_k)).exp_m1()) * 1e-30
}

fn gaussian(lambda_nm: f64, centre: f64, sigma: f64) -> f64 {
    (-0.5 * ((lambda_nm - centre) / sigma).powi(2)).exp()
}

#[test]
fn cmf_table_values_and_interpolation() {
    let t = cmf_table();
    assert_eq!(t.len(), 471);
    // Spot values of the CIE 1931 2° table (CIE 018:2019): 360, 555, 600, 830 nm.
    let c = cmf(555.0).unwrap();
    assert_eq!((c.x, c.y, c.z), (0.512_050_1, 1.0, 0.005_749_999));
    let c = cmf(360.0).unwrap();
    assert_eq!((c.x, c.y, c.z), (0.000_129_9, 3.917e-6, 0.000_606_1));
    let c = cmf(600.0).unwrap();
    assert_eq!((c.x, c.y, c.z), (1.0622, 0.631, 0.0008));
    let c = cmf(830.0).unwrap();
    assert_eq!((c.x, c.y, c.z), (1.251_141e-6, 4.5181e-7, 0.0));
    // Linear interpolation halfway.
    let (a, b, m) = (
        cmf(500.0).unwrap(),
        cmf(501.0).unwrap(),
        cmf(500.5).unwrap(),
    );
    assert!((m.y - 0.5 * (a.y + b.y)).abs() < 1e-15);
    assert!((m.z - 0.5 * (a.z + b.z)).abs() < 1e-15);
    assert!(matches!(cmf(359.0), Err(OpticsError::OutOfRange { .. })));
    assert!(matches!(cmf(f64::NAN), Err(OpticsError::NonFinite { .. })));
    // ȳ peaks at 555 nm.
    let peak = t.iter().max_by(|a, b| a[2].total_cmp(&b[2])).unwrap();
    assert_eq!(peak[0], 555.0);
}

#[test]
fn integration_is_the_trapezoid_rule() {
    let g = SpectralIntegrator::uniform(400.0, 700.0, 5.0).unwrap();
    assert_eq!(g.grid().len(), 61);
    // A spectrum that is 1 at one interior sample and 0 elsewhere integrates to 5 nm · x̄ȳz̄ there.
    let mut s = vec![0.0; 61];
    s[30] = 1.0; // 550 nm
    let v = g.xyz(&s).unwrap();
    let c = cmf(550.0).unwrap();
    assert!((v.y - 5.0 * c.y).abs() < 1e-14);
    // End samples carry half an interval.
    let mut s = vec![0.0; 61];
    s[0] = 1.0;
    assert!((g.xyz(&s).unwrap().x - 2.5 * cmf(400.0).unwrap().x).abs() < 1e-15);
    // Relative XYZ: the reference white has Y = 1.
    let e = vec![1.0; 61];
    assert!((g.xyz_relative(&e, &e).unwrap().y - 1.0).abs() < 1e-15);
    // Errors.
    assert!(g.xyz(&[1.0; 3]).is_err());
    let mut bad = vec![1.0; 61];
    bad[3] = f64::NAN;
    assert!(matches!(g.xyz(&bad), Err(OpticsError::NonFinite { .. })));
    assert!(g.xyz_relative(&e, &vec![0.0; 61]).is_err());
    assert!(SpectralIntegrator::new(&[500.0]).is_err());
    assert!(SpectralIntegrator::new(&[500.0, 500.0]).is_err());
    assert!(SpectralIntegrator::new(&[350.0, 500.0]).is_err());
    assert!(SpectralIntegrator::uniform(400.0, 700.0, 7.0).is_err());
}

#[test]
fn srgb_matrices_match_iec_61966_2_1() {
    let printed_fwd = [
        [0.4124, 0.3576, 0.1805],
        [0.2126, 0.7152, 0.0722],
        [0.0193, 0.1192, 0.9505],
    ];
    let printed_inv = [
        [3.2406, -1.5372, -0.4986],
        [-0.9689, 1.8758, 0.0415],
        [0.0557, -0.2040, 1.0570],
    ];
    let (m, mi) = (srgb_to_xyz_matrix(), xyz_to_srgb_matrix());
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (m[i][j] - printed_fwd[i][j]).abs() <= 5e-5 + 1e-12,
                "M[{i}][{j}]"
            );
            // The printed inverse was rounded from a less precise forward matrix: 4e-4 apart.
            assert!(
                (mi[i][j] - printed_inv[i][j]).abs() <= 4e-4,
                "M⁻¹[{i}][{j}]"
            );
        }
    }
    // D65 is white, exactly.
    let w = xyz_to_linear_srgb(d65_white()).unwrap();
    for v in [w.r, w.g, w.b] {
        assert!((v - 1.0).abs() < 1e-14, "{w:?}");
    }
    // D65 chromaticity.
    let (x, y) = d65_white().chromaticity().unwrap();
    assert!((x - 0.3127).abs() < 1e-15 && (y - 0.3290).abs() < 1e-15);
    // Round trip.
    let rgb = Rgb {
        r: 0.2,
        g: -0.1,
        b: 0.9,
    };
    let back = xyz_to_linear_srgb(linear_srgb_to_xyz(rgb).unwrap()).unwrap();
    assert!((back.r - rgb.r).abs() < 1e-14 && (back.g - rgb.g).abs() < 1e-14);
}

#[test]
fn srgb_transfer_function() {
    // IEC 61966-2-1: encode(0.5) = 1.055 · 0.5^(1/2.4) − 0.055.
    assert!((srgb_encode(0.5).unwrap() - 0.735_356_983_052_449_3).abs() < 1e-12);
    assert!((srgb_decode(0.5).unwrap() - 0.214_041_140_482_232_55).abs() < 1e-12);
    assert_eq!(srgb_encode(0.0).unwrap(), 0.0);
    assert!((srgb_encode(1.0).unwrap() - 1.0).abs() < 1e-15);
    assert!((srgb_encode(0.001).unwrap() - 0.012_92).abs() < 1e-15);
    // Nearly continuous at the joint (the standard's constants leave a ~1e-8 step).
    let j = 0.003_130_8;
    assert!((srgb_encode(j).unwrap() - srgb_encode(j * (1.0 + 1e-9)).unwrap()).abs() < 1e-7);
    for v in [-0.2, 0.0, 1e-4, 0.003, 0.01, 0.2, 0.7, 1.0, 1.3] {
        let rt = srgb_decode(srgb_encode(v).unwrap()).unwrap();
        assert!((rt - v).abs() < 1e-14, "{v} → {rt}");
    }
    assert!(srgb_encode(f64::NAN).is_err());
    assert!(srgb_decode(f64::INFINITY).is_err());
}

#[test]
fn cielab_known_values() {
    let w = d65_white();
    let white = xyz_to_lab(w, w).unwrap();
    assert!((white.l - 100.0).abs() < 1e-12 && white.a.abs() < 1e-12 && white.b.abs() < 1e-12);
    let black = xyz_to_lab(Xyz::new(0.0, 0.0, 0.0), w).unwrap();
    assert!(black.l.abs() < 1e-12);
    // The colour-science documentation example (XYZ_to_Lab, D65 at (0.3127, 0.3290)):
    // XYZ (0.20654008, 0.12197225, 0.05136952) → L*a*b* (41.5278752, 52.6385830, 26.9231792).
    let lab = xyz_to_lab(Xyz::new(0.206_540_08, 0.121_972_25, 0.051_369_52), w).unwrap();
    assert!((lab.l - 41.527_875_2).abs() < 1e-6, "{lab:?}");
    assert!((lab.a - 52.638_583_0).abs() < 1e-6, "{lab:?}");
    assert!((lab.b - 26.923_179_2).abs() < 1e-6, "{lab:?}");
    // Y = 0.18 (mid grey): L* = 116 · 0.18^(1/3) − 16 = 49.4961.
    let grey = xyz_to_lab(Xyz::new(0.18 * w.x, 0.18, 0.18 * w.z), w).unwrap();
    assert!((grey.l - 49.496_107_610_1).abs() < 1e-6);
    // Round trips, both branches of f.
    for xyz in [Xyz::new(0.3, 0.2, 0.5), Xyz::new(0.001, 0.002, 0.0005)] {
        let back = lab_to_xyz(xyz_to_lab(xyz, w).unwrap(), w).unwrap();
        assert!((back.x - xyz.x).abs() < 1e-14 && (back.z - xyz.z).abs() < 1e-14);
    }
    assert!(xyz_to_lab(xyz_to_lab_bad(), w).is_err());
    assert!(xyz_to_lab(Xyz::new(0.1, 0.1, 0.1), Xyz::new(0.0, 1.0, 1.0)).is_err());
}

fn xyz_to_lab_bad() -> Xyz {
    Xyz::new(f64::NAN, 0.0, 0.0)
}

/// Sharma, Wu & Dalal (2005), Color Res. Appl. 30, 21, Table 1: all 34 pairs with ΔE₀₀ to 4 decimals.
const SHARMA: [([f64; 3], [f64; 3], f64); 34] = [
    (
        [50.0000, 2.6772, -79.7751],
        [50.0000, 0.0000, -82.7485],
        2.0425,
    ),
    (
        [50.0000, 3.1571, -77.2803],
        [50.0000, 0.0000, -82.7485],
        2.8615,
    ),
    (
        [50.0000, 2.8361, -74.0200],
        [50.0000, 0.0000, -82.7485],
        3.4412,
    ),
    (
        [50.0000, -1.3802, -84.2814],
        [50.0000, 0.0000, -82.7485],
        1.0000,
    ),
    (
        [50.0000, -1.1848, -84.8006],
        [50.0000, 0.0000, -82.7485],
        1.0000,
    ),
    (
        [50.0000, -0.9009, -85.5211],
        [50.0000, 0.0000, -82.7485],
        1.0000,
    ),
    (
        [50.0000, 0.0000, 0.0000],
        [50.0000, -1.0000, 2.0000],
        2.3669,
    ),
    (
        [50.0000, -1.0000, 2.0000],
        [50.0000, 0.0000, 0.0000],
        2.3669,
    ),
    (
        [50.0000, 2.4900, -0.0010],
        [50.0000, -2.4900, 0.0009],
        7.1792,
    ),
    (
        [50.0000, 2.4900, -0.0010],
        [50.0000, -2.4900, 0.0010],
        7.1792,
    ),
    (
        [50.0000, 2.4900, -0.0010],
        [50.0000, -2.4900, 0.0011],
        7.2195,
    ),
    (
        [50.0000, 2.4900, -0.0010],
        [50.0000, -2.4900, 0.0012],
        7.2195,
    ),
    (
        [50.0000, -0.0010, 2.4900],
        [50.0000, 0.0009, -2.4900],
        4.8045,
    ),
    (
        [50.0000, -0.0010, 2.4900],
        [50.0000, 0.0010, -2.4900],
        4.8045,
    ),
    (
        [50.0000, -0.0010, 2.4900],
        [50.0000, 0.0011, -2.4900],
        4.7461,
    ),
    (
        [50.0000, 2.5000, 0.0000],
        [50.0000, 0.0000, -2.5000],
        4.3065,
    ),
    (
        [50.0000, 2.5000, 0.0000],
        [73.0000, 25.0000, -18.0000],
        27.1492,
    ),
    (
        [50.0000, 2.5000, 0.0000],
        [61.0000, -5.0000, 29.0000],
        22.8977,
    ),
    (
        [50.0000, 2.5000, 0.0000],
        [56.0000, -27.0000, -3.0000],
        31.9030,
    ),
    (
        [50.0000, 2.5000, 0.0000],
        [58.0000, 24.0000, 15.0000],
        19.4535,
    ),
    ([50.0000, 2.5000, 0.0000], [50.0000, 3.1736, 0.5854], 1.0000),
    ([50.0000, 2.5000, 0.0000], [50.0000, 3.2972, 0.0000], 1.0000),
    ([50.0000, 2.5000, 0.0000], [50.0000, 1.8634, 0.5757], 1.0000),
    ([50.0000, 2.5000, 0.0000], [50.0000, 3.2592, 0.3350], 1.0000),
    (
        [60.2574, -34.0099, 36.2677],
        [60.4626, -34.1751, 39.4387],
        1.2644,
    ),
    (
        [63.0109, -31.0961, -5.8663],
        [62.8187, -29.7946, -4.0864],
        1.2630,
    ),
    (
        [61.2901, 3.7196, -5.3901],
        [61.4292, 2.2480, -4.9620],
        1.8731,
    ),
    (
        [35.0831, -44.1164, 3.7933],
        [35.0232, -40.0716, 1.5901],
        1.8645,
    ),
    (
        [22.7233, 20.0904, -46.6940],
        [23.0331, 14.9730, -42.5619],
        2.0373,
    ),
    (
        [36.4612, 47.8580, 18.3852],
        [36.2715, 50.5065, 21.2231],
        1.4146,
    ),
    (
        [90.8027, -2.0831, 1.4410],
        [91.1528, -1.6435, 0.0447],
        1.4441,
    ),
    (
        [90.9257, -0.5406, -0.9208],
        [88.6381, -0.8985, -0.7239],
        1.5381,
    ),
    (
        [6.7747, -0.2908, -2.4247],
        [5.8714, -0.0985, -2.2286],
        0.6377,
    ),
    (
        [2.0776, 0.0795, -1.1350],
        [0.9033, -0.0636, -0.5514],
        0.9082,
    ),
];

fn lab(v: [f64; 3]) -> Lab {
    Lab {
        l: v[0],
        a: v[1],
        b: v[2],
    }
}

#[test]
fn ciede2000_matches_sharma_wu_dalal_table_1() {
    for (i, (a, b, want)) in SHARMA.iter().enumerate() {
        let got = delta_e_2000(lab(*a), lab(*b)).unwrap();
        assert!(
            (got - want).abs() < 5e-5,
            "pair {}: got {got:.6}, want {want:.4}",
            i + 1
        );
        let rev = delta_e_2000(lab(*b), lab(*a)).unwrap();
        assert!((rev - got).abs() < 1e-12, "pair {} not symmetric", i + 1);
    }
    assert_eq!(
        delta_e_2000(lab([40.0, 10.0, -5.0]), lab([40.0, 10.0, -5.0])).unwrap(),
        0.0
    );
    assert!(delta_e_2000(lab([f64::NAN, 0.0, 0.0]), lab([0.0; 3])).is_err());
}

#[test]
fn bradford_adaptation() {
    // Lindbloom's Bradford D50 → D65 matrix (whites D50 = (0.96422, 1, 0.82521),
    // D65 = (0.95047, 1, 1.08883)).
    let d50 = Xyz::new(0.96422, 1.0, 0.82521);
    let d65 = Xyz::new(0.95047, 1.0, 1.08883);
    let want = [
        [0.955_576_6, -0.023_039_3, 0.063_163_6],
        [-0.028_289_5, 1.009_941_6, 0.021_007_7],
        [0.012_298_2, -0.020_483_0, 1.329_909_8],
    ];
    let m = bradford_matrix(d50, d65).unwrap();
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (m[i][j] - want[i][j]).abs() < 1e-6,
                "M[{i}][{j}] = {}",
                m[i][j]
            );
        }
    }
    // The source white goes exactly to the target white; adapting to itself is the identity.
    let w = adapt_bradford(d50, d50, d65).unwrap();
    assert!((w.x - d65.x).abs() < 1e-14 && (w.z - d65.z).abs() < 1e-14);
    let same = bradford_matrix(d65, d65).unwrap();
    for (i, row) in same.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let id = if i == j { 1.0 } else { 0.0 };
            assert!((v - id).abs() < 1e-14);
        }
    }
    assert!(bradford_matrix(Xyz::new(0.0, 0.0, 0.0), d65).is_err());
}

#[test]
fn flat_spectrum_under_equal_energy_adapted_to_d65_is_neutral() {
    let grid = grid_1nm();
    let e = vec![1.0; grid.len()];
    let p = SrgbPipeline::new(&grid, &e).unwrap();
    for level in [1.0, 0.5, 0.18, 1e-3] {
        let s: Vec<f64> = e.iter().map(|v| v * level).collect();
        let rgb = p.linear_srgb(&s).unwrap();
        assert!(
            (rgb.r - rgb.g).abs() < 1e-6 * level && (rgb.g - rgb.b).abs() < 1e-6 * level,
            "{rgb:?}"
        );
        assert!((rgb.g - level).abs() < 1e-6 * level, "{rgb:?}");
        let enc = p.srgb(&s).unwrap();
        assert!((enc.r - enc.g).abs() < 1e-6 && (enc.g - enc.b).abs() < 1e-6);
    }
    // Equal-energy white is close to (1/3, 1/3) but not at D65: adaptation matters.
    let (x, y) = p.white().chromaticity().unwrap();
    assert!(
        (x - 1.0 / 3.0).abs() < 2e-4 && (y - 1.0 / 3.0).abs() < 2e-4,
        "{x} {y}"
    );
    let unadapted = xyz_to_linear_srgb(p.xyz(&e).unwrap()).unwrap();
    assert!((unadapted.r - unadapted.b).abs() > 0.1, "{unadapted:?}");
    // A 5700 K blackbody relative to itself is neutral too.
    let bb: Vec<f64> = grid.iter().map(|&l| planck(l, 5700.0)).collect();
    let p = SrgbPipeline::new(&grid, &bb).unwrap();
    let rgb = p.linear_srgb(&bb).unwrap();
    assert!((rgb.r - 1.0).abs() < 1e-12 && (rgb.b - 1.0).abs() < 1e-12);
}

/// The test spectra for colour-science: name and samples on the 1 nm grid.
fn test_spectra(grid: &[f64]) -> Vec<(String, Vec<f64>)> {
    let mut out = Vec::new();
    for t in [3000.0, 5700.0, 6500.0] {
        let s: Vec<f64> = grid.iter().map(|&l| planck(l, t)).collect();
        let peak = s.iter().copied().fold(0.0, f64::max);
        out.push((
            format!("blackbody {t} K"),
            s.iter().map(|v| v / peak).collect(),
        ));
    }
    for (c, w) in [
        (450.0, 10.0),
        (530.0, 10.0),
        (580.0, 5.0),
        (610.0, 10.0),
        (680.0, 20.0),
    ] {
        out.push((
            format!("gaussian {c} nm σ {w} nm"),
            grid.iter().map(|&l| 0.4 * gaussian(l, c, w)).collect(),
        ));
    }
    out.push(("flat 0.5".into(), vec![0.5; grid.len()]));
    out
}

#[test]
fn agrees_with_colour_science() {
    let Some(python) = glory_testkit::python(&["colour", "numpy"]) else {
        return;
    };
    let grid = grid_1nm();
    let reference = vec![1.0; grid.len()];
    let p = SrgbPipeline::new(&grid, &reference).unwrap();
    let w = p.white();
    let mut spectra = Vec::new();
    for (name, s) in test_spectra(&grid) {
        let xyz = p.xyz(&s).unwrap();
        let lab = xyz_to_lab(xyz, w).unwrap();
        let lin = p.linear_srgb(&s).unwrap();
        let enc = p.srgb(&s).unwrap();
        spectra.push(serde_json::json!({
            "name": name,
            "values": s,
            "xyz": [xyz.x, xyz.y, xyz.z],
            "lab": [lab.l, lab.a, lab.b],
            "linear_srgb": [lin.r, lin.g, lin.b],
            "srgb": [enc.r, enc.g, enc.b],
        }));
    }
    let pairs: Vec<_> = SHARMA
        .iter()
        .map(|(a, b, _)| {
            serde_json::json!({
                "lab1": a, "lab2": b,
                "de2000": delta_e_2000(lab(*a), lab(*b)).unwrap(),
            })
        })
        .collect();
    let d50 = Xyz::new(0.96422, 1.0, 0.82521);
    let sample = Xyz::new(0.3, 0.4, 0.2);
    let adapted = adapt_bradford(sample, d50, d65_white()).unwrap();
    let encode: Vec<_> = [-0.05, 0.0, 0.002, 0.0031308, 0.01, 0.18, 0.5, 1.0, 1.2]
        .iter()
        .map(|&v| [v, srgb_encode(v).unwrap()])
        .collect();
    let doc = serde_json::json!({
        "grid_nm": grid,
        "reference": reference,
        "white_xyz": [w.x, w.y, w.z],
        "spectra": spectra,
        "lab_pairs": pairs,
        "bradford": {
            "xyz": [sample.x, sample.y, sample.z],
            "source_white": [d50.x, d50.y, d50.z],
            "target_white": [d65_white().x, d65_white().y, d65_white().z],
            "adapted": [adapted.x, adapted.y, adapted.z],
        },
        "encode": encode,
    });

    // The interpreter imports colour-science (checked above), so any exit but 0 is a failure: 1 a
    // disagreement, 3 an import that broke after all, anything else the script itself.
    let run = glory_testkit::run_python_json(
        &python,
        &crate::python_script("colour_check.py"),
        &doc,
        &[],
    );
    eprintln!("{}", run.stdout);
    assert!(
        run.status == Some(0),
        "colour-science disagrees with glory-optics (colour_check.py under {}, status {:?}):\n\
         {}\n{}\n(the input JSON is kept in the temporary folder)",
        python.display(),
        run.status,
        run.stdout,
        run.stderr
    );
}

/// Coarse grids keep the colour of flat light and of sunlight when each sample stands for its grid
/// cell (the CMFs integrated over the cell, the sun averaged over it), against colour-science at
/// 1 nm (`tests/colour_cells.py`): the flat spectrum exactly, the sun within ΔE2000 0.2 at 5 to 40
/// nm; the point-sampled colours are printed beside them.
#[test]
fn coarse_grids_keep_the_colour_of_flat_light_and_sunlight() {
    use glory_optics::solar::SolarSpectrum;
    let sun = SolarSpectrum::AstmG173Etr;
    let fine: Vec<f64> = (380..=780).map(f64::from).collect();
    let etr_1nm = sun.sample(&fine).unwrap();
    let mut grids = Vec::new();
    for step in [5.0, 10.0, 20.0, 40.0] {
        let n = (400.0 / step) as usize;
        let grid: Vec<f64> = (0..=n).map(|k| 380.0 + step * k as f64).collect();
        let cell = SpectralIntegrator::cell_mean(&grid).unwrap();
        let point = SpectralIntegrator::new(&grid).unwrap();
        let flat = vec![1.0; grid.len()];
        let xyz = |g: &SpectralIntegrator, s: &[f64]| {
            let v = g.xyz(s).unwrap();
            [v.x, v.y, v.z]
        };
        // A flat spectrum integrates exactly on cells, at any spacing.
        let exact = SpectralIntegrator::cell_mean(&fine)
            .unwrap()
            .xyz(&vec![1.0; fine.len()]);
        let (e, c) = (exact.unwrap(), cell.xyz(&flat).unwrap());
        assert!((c.y / e.y - 1.0).abs() < 1e-12, "{step} nm: {c:?} vs {e:?}");
        let means = sun.cell_means(&grid).unwrap();
        let samples = sun.sample(&grid).unwrap();
        grids.push(serde_json::json!({
            "step_nm": step,
            "flat": {"cell": xyz(&cell, &flat), "point": xyz(&point, &flat)},
            "sun": {"cell": xyz(&cell, &means), "point": xyz(&point, &samples)},
        }));
    }
    // The cell means of the sun average its lines: a whole-span mean is the band's mean.
    let two = sun.cell_means(&[380.0, 780.0]).unwrap();
    let band = glory_optics::solar::etr_visible_irradiance() / 400.0;
    assert!(
        ((two[0] + two[1]) / 2.0 / band - 1.0).abs() < 1e-3,
        "{two:?} {band}"
    );
    let doc = serde_json::json!({"fine_nm": fine, "etr_1nm": etr_1nm, "grids": grids});
    let Some(python) = glory_testkit::python(&["colour", "numpy"]) else {
        return;
    };
    let run = glory_testkit::run_python_json(
        &python,
        &crate::python_script("colour_cells.py"),
        &doc,
        &[],
    );
    eprintln!("{}", run.stdout);
    assert!(
        run.status == Some(0),
        "coarse grids off against colour-science:\n{}\n{}",
        run.stdout,
        run.stderr
    );
}

/// Each sample's cell weight is the CMFs' integral over its cell: a spectrum that is 1 at one
/// sample gives `∫ x̄ȳz̄` from halfway to the previous sample to halfway to the next.
#[test]
fn cell_weights_integrate_the_cmfs_over_each_cell() {
    let grid: Vec<f64> = (0..=20).map(|k| 380.0 + 20.0 * k as f64).collect();
    let g = SpectralIntegrator::cell_mean(&grid).unwrap();
    let mut s = vec![0.0; grid.len()];
    s[9] = 1.0; // 560 nm: its cell is 550–570 nm
    let v = g.xyz(&s).unwrap();
    let fine: f64 = (0..=2000)
        .map(|k| {
            let l = 550.0 + 0.01 * k as f64;
            let w = if k == 0 || k == 2000 { 0.5 } else { 1.0 };
            w * 0.01 * cmf(l).unwrap().y
        })
        .sum();
    assert!((v.y / fine - 1.0).abs() < 1e-6, "{} vs {fine}", v.y);
    // Not the point sample times the width (ȳ is curved over 20 nm).
    assert!((v.y / (20.0 * cmf(560.0).unwrap().y) - 1.0).abs() > 1e-3);
    assert_eq!(glory_optics::colour::cell(&grid, 0), (380.0, 390.0));
    assert_eq!(glory_optics::colour::cell(&grid, 20), (770.0, 780.0));
}
