//! SPEC.md §7.1: the rules a valid key keeps. Each broken one is refused as `Invalid/Key`, the
//! file's id recomputed from the broken key so that nothing else is wrong; the edge of each
//! range is accepted.

use glory_format::{
    DistributionSpec, IndexModel, LogNormalMode, MAX_ENGINE_VERSION_LEN, MAX_MIXTURE_DEPTH,
    MixtureComponent, Precision, Table, TableKey,
};

use crate::common::{Variant, assert_glory_classifies, edited, sample, variant};

fn gamma(reff_um: f64, veff: f64, rmin_um: f64, rmax_um: f64) -> DistributionSpec {
    DistributionSpec::Gamma {
        reff_um,
        veff,
        rmin_um,
        rmax_um,
    }
}

fn modified_gamma(rc_um: f64, alpha: f64, gamma: f64) -> DistributionSpec {
    DistributionSpec::ModifiedGamma {
        rc_um,
        alpha,
        gamma,
        rmin_um: 0.5,
        rmax_um: 60.0,
    }
}

/// A log-normal distribution of `modes` (weight, r_g µm, σ_g) over 0.1–50 µm.
pub fn log_normal(modes: &[(f64, f64, f64)]) -> DistributionSpec {
    DistributionSpec::LogNormal {
        modes: modes
            .iter()
            .map(|&(weight, rg_um, sigma_g)| LogNormalMode {
                weight,
                rg_um,
                sigma_g,
            })
            .collect(),
        rmin_um: 0.1,
        rmax_um: 50.0,
    }
}

fn mixture(weights: &[f64]) -> DistributionSpec {
    DistributionSpec::Mixture {
        components: weights
            .iter()
            .map(|&weight| MixtureComponent {
                weight,
                distribution: DistributionSpec::Mono { r_um: 5.0 },
            })
            .collect(),
    }
}

/// `levels` mixtures, one inside the other, around one radius.
fn nested(levels: usize) -> DistributionSpec {
    (0..levels).fold(DistributionSpec::Mono { r_um: 5.0 }, |d, _| {
        DistributionSpec::Mixture {
            components: vec![MixtureComponent {
                weight: 1.0,
                distribution: d,
            }],
        }
    })
}

/// A valid table (made-up values) on the key grids `wl` × `an`, however invalid they are.
fn on_grids(t: &Table, wl: Vec<f64>, an: Vec<f64>) -> Table {
    let mut t = t.clone();
    let (nw, np) = (wl.len(), wl.len() * an.len());
    t.cext_um2 = vec![600.0; nw];
    t.csca_um2 = vec![599.0; nw];
    t.cabs_um2 = vec![1.0; nw];
    t.ssa = vec![599.0 / 600.0; nw];
    t.g = vec![0.8; nw];
    t.cback_um2_sr = vec![1.0; nw];
    t.p11 = vec![1.0; np];
    t.dolp = vec![0.0; np];
    t.key.wavelengths_nm = wl.clone();
    t.key.angles_deg = an.clone();
    t.wavelengths_nm = wl;
    t.angles_deg = an;
    t
}

pub fn variants() -> Vec<Variant> {
    let (t, _) = sample(Precision::F64);
    let mut v = Vec::new();
    let mut add = |name: &str, class: &'static str, edit: &dyn Fn(&mut TableKey)| {
        v.push(variant(name, edited(&t, |t| edit(&mut t.key)), class));
    };
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    // medium_index, index.re: finite and > 0.
    for (x, class) in [
        (1.0, "ok"),
        (0.0, "Invalid/Key"),
        (-1.0, "Invalid/Key"),
        (nan, "Invalid/Key"),
        (inf, "Invalid/Key"),
    ] {
        add(&format!("medium_index {x:?}"), class, &|k| {
            k.medium_index = x
        });
        add(&format!("index.re {x:?}"), class, &|k| {
            k.index = IndexModel::Constant { re: x, im: 0.0 }
        });
    }
    // index.im: finite and >= 0; temperature_c: finite.
    for (x, class) in [
        (0.0, "ok"),
        (1e-9, "ok"),
        (-1e-300, "Invalid/Key"),
        (nan, "Invalid/Key"),
        (inf, "Invalid/Key"),
    ] {
        add(&format!("index.im {x:?}"), class, &|k| {
            k.index = IndexModel::Constant { re: 1.33, im: x }
        });
    }
    for (x, class) in [(-40.0, "ok"), (nan, "Invalid/Key"), (-inf, "Invalid/Key")] {
        add(&format!("temperature_c {x:?}"), class, &|k| {
            k.index = IndexModel::Water { temperature_c: x }
        });
    }
    // Radii, veff, alpha, gamma: finite and > 0; rmin < rmax.
    let dists: Vec<(&str, DistributionSpec, &'static str)> = vec![
        ("gamma", gamma(10.0, 0.1, 0.5, 60.0), "ok"),
        ("gamma reff 0", gamma(0.0, 0.1, 0.5, 60.0), "Invalid/Key"),
        ("gamma reff nan", gamma(nan, 0.1, 0.5, 60.0), "Invalid/Key"),
        ("gamma veff 0", gamma(10.0, 0.0, 0.5, 60.0), "Invalid/Key"),
        (
            "gamma veff -0.1",
            gamma(10.0, -0.1, 0.5, 60.0),
            "Invalid/Key",
        ),
        ("gamma rmin 0", gamma(10.0, 0.1, 0.0, 60.0), "Invalid/Key"),
        ("gamma rmax inf", gamma(10.0, 0.1, 0.5, inf), "Invalid/Key"),
        (
            "gamma rmin = rmax",
            gamma(10.0, 0.1, 5.0, 5.0),
            "Invalid/Key",
        ),
        (
            "gamma rmin > rmax",
            gamma(10.0, 0.1, 6.0, 5.0),
            "Invalid/Key",
        ),
        ("modified gamma", modified_gamma(8.0, 2.0, 1.0), "ok"),
        (
            "modified gamma rc 0",
            modified_gamma(0.0, 2.0, 1.0),
            "Invalid/Key",
        ),
        (
            "modified gamma alpha 0",
            modified_gamma(8.0, 0.0, 1.0),
            "Invalid/Key",
        ),
        (
            "modified gamma gamma -1",
            modified_gamma(8.0, 2.0, -1.0),
            "Invalid/Key",
        ),
        (
            "modified gamma alpha inf",
            modified_gamma(8.0, inf, 1.0),
            "Invalid/Key",
        ),
        ("mono", DistributionSpec::Mono { r_um: 1e-3 }, "ok"),
        (
            "mono 0",
            DistributionSpec::Mono { r_um: 0.0 },
            "Invalid/Key",
        ),
        (
            "mono -0",
            DistributionSpec::Mono { r_um: -0.0 },
            "Invalid/Key",
        ),
        (
            "mono nan",
            DistributionSpec::Mono { r_um: nan },
            "Invalid/Key",
        ),
        (
            "log-normal",
            log_normal(&[(1.0, 5.0, 1.2), (0.0, 8.0, 1.5)]),
            "ok",
        ),
        (
            "log-normal sigma 1",
            log_normal(&[(1.0, 5.0, 1.0)]),
            "Invalid/Key",
        ),
        (
            "log-normal sigma nan",
            log_normal(&[(1.0, 5.0, nan)]),
            "Invalid/Key",
        ),
        (
            "log-normal rg 0",
            log_normal(&[(1.0, 0.0, 1.2)]),
            "Invalid/Key",
        ),
        (
            "log-normal weight -1",
            log_normal(&[(-1.0, 5.0, 1.2), (2.0, 8.0, 1.5)]),
            "Invalid/Key",
        ),
        (
            "log-normal weights 0",
            log_normal(&[(0.0, 5.0, 1.2), (0.0, 8.0, 1.5)]),
            "Invalid/Key",
        ),
        (
            "log-normal weights overflow",
            log_normal(&[(1e308, 5.0, 1.2), (1e308, 8.0, 1.5)]),
            "Invalid/Key",
        ),
        ("log-normal no modes", log_normal(&[]), "Invalid/Key"),
        ("mixture", mixture(&[1.0, 0.0]), "ok"),
        ("mixture no components", mixture(&[]), "Invalid/Key"),
        ("mixture weight nan", mixture(&[nan, 1.0]), "Invalid/Key"),
        ("mixture weights 0", mixture(&[0.0, -0.0]), "Invalid/Key"),
        ("mixtures 8 deep", nested(MAX_MIXTURE_DEPTH), "ok"),
        (
            "mixtures 9 deep",
            nested(MAX_MIXTURE_DEPTH + 1),
            "Invalid/Key",
        ),
        ("mixtures 20 deep", nested(20), "Invalid/Key"),
        ("mixtures 21 deep", nested(21), "Msgpack"),
    ];
    for (name, d, class) in dists {
        add(name, class, &|k| k.distribution = d.clone());
    }
    // engine_version: 1 to 256 bytes of UTF-8.
    for (n, class) in [
        (1, "ok"),
        (MAX_ENGINE_VERSION_LEN, "ok"),
        (0, "Invalid/Key"),
        (MAX_ENGINE_VERSION_LEN + 1, "Invalid/Key"),
    ] {
        add(&format!("engine_version of {n} bytes"), class, &|k| {
            k.engine_version = "e".repeat(n)
        });
    }
    // 128 two-byte characters are 256 bytes; one more is too long.
    add("engine_version of 128 é", "ok", &|k| {
        k.engine_version = "é".repeat(128)
    });
    add("engine_version of 129 é", "Invalid/Key", &|k| {
        k.engine_version = "é".repeat(129)
    });
    // tolerance: finite and > 0 (the body's tolerance follows the key's).
    for (x, class) in [
        (0.5, "ok"),
        (0.0, "Invalid/Key"),
        (-1e-6, "Invalid/Key"),
        (inf, "Invalid/Key"),
    ] {
        let file = edited(&t, |t| {
            t.key.tolerance = x;
            t.tolerance = x;
        });
        v.push(variant(format!("tolerance {x:?}"), file, class));
    }
    // Grids: non-empty, finite, strictly increasing; wavelengths > 0, angles within [0, 180].
    let grid = |name: &str, wl: Option<Vec<f64>>, an: Option<Vec<f64>>, class: &'static str| {
        let wl = wl.unwrap_or_else(|| t.wavelengths_nm.clone());
        let an = an.unwrap_or_else(|| t.angles_deg.clone());
        variant(name, edited(&on_grids(&t, wl, an), |_| {}), class)
    };
    v.extend([
        grid("wavelengths [1e-300]", Some(vec![1e-300]), None, "ok"),
        grid("no wavelengths", Some(vec![]), None, "Invalid/Key"),
        grid("wavelength 0", Some(vec![0.0, 500.0]), None, "Invalid/Key"),
        grid(
            "wavelength -0",
            Some(vec![-0.0, 500.0]),
            None,
            "Invalid/Key",
        ),
        grid(
            "wavelength negative",
            Some(vec![-1.0, 500.0]),
            None,
            "Invalid/Key",
        ),
        grid(
            "wavelengths repeated",
            Some(vec![500.0, 500.0]),
            None,
            "Invalid/Key",
        ),
        grid(
            "wavelengths decreasing",
            Some(vec![600.0, 500.0]),
            None,
            "Invalid/Key",
        ),
        grid(
            "wavelength inf",
            Some(vec![500.0, inf]),
            None,
            "Invalid/Key",
        ),
        grid("angles [0, 180]", None, Some(vec![0.0, 180.0]), "ok"),
        grid("angle [-0]", None, Some(vec![-0.0]), "ok"),
        grid("no angles", None, Some(vec![]), "Invalid/Key"),
        grid(
            "angle -1e-300",
            None,
            Some(vec![-1e-300, 90.0]),
            "Invalid/Key",
        ),
        grid(
            "angle 180.00000000000003",
            None,
            Some(vec![90.0, 180.00000000000003]),
            "Invalid/Key",
        ),
        grid(
            "angles decreasing",
            None,
            Some(vec![90.0, 45.0]),
            "Invalid/Key",
        ),
        grid("angle nan", None, Some(vec![nan]), "Invalid/Key"),
    ]);
    v
}

#[test]
fn glory_classifies_broken_keys_as_the_spec_says() {
    assert_glory_classifies(&variants());
}

/// What the decoder refuses, `TableKey::validate` refuses: the request layer cannot let through
/// a key that a stored table could not have.
#[test]
fn every_rule_is_the_key_validation() {
    let (t, _) = sample(Precision::F64);
    let mut k = t.key.clone();
    k.medium_index = 0.0;
    assert!(k.validate().is_err());
    let mut k = t.key.clone();
    k.wavelengths_nm.clear();
    assert!(k.validate().is_err());
    let mut k = t.key;
    k.distribution = DistributionSpec::ModifiedGamma {
        rc_um: 1.0,
        alpha: 1.0,
        gamma: f64::NAN,
        rmin_um: 0.5,
        rmax_um: 1.0,
    };
    assert!(k.validate().is_err());
}
