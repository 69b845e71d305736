//! Canonical keys in both directions: equal requests written differently give one id, and a
//! change to any field beyond the 12-digit rounding gives another.

use glory_format::{
    DistributionSpec, Grid, IndexModel, MixtureComponent, Precision, TableId, TableKey,
};
use proptest::prelude::*;

fn base() -> TableKey {
    TableKey {
        distribution: DistributionSpec::Gamma {
            reff_um: 10.0,
            veff: 0.1,
            rmin_um: 0.5,
            rmax_um: 60.0,
        },
        wavelengths_nm: Grid::parse("400:800:41").unwrap().expand(),
        index: IndexModel::Water {
            temperature_c: 10.0,
        },
        medium_index: 1.0,
        angles_deg: Grid::parse("0:180:601").unwrap().expand(),
        tolerance: 1e-6,
        precision: Precision::F32,
        engine_version: "glory-optics 0.1.0".into(),
    }
}

#[test]
fn field_order_and_integer_spelling_do_not_matter() {
    let a = r#"{"distribution":{"kind":"mono","r_um":10},"wavelengths_nm":[500,600],
        "index":{"kind":"constant","re":1.33,"im":0},"medium_index":1,"angles_deg":[0,90,180],
        "tolerance":0.000001,"precision":"f64","engine_version":"e1"}"#;
    let b = r#"{"engine_version":"e1","precision":"f64","tolerance":1e-6,"angles_deg":[0.0,90.0,180.0],
        "medium_index":1.0,"index":{"im":0.0,"re":1.330,"kind":"constant"},
        "wavelengths_nm":[5.0e2,600.0],"distribution":{"r_um":10.0,"kind":"mono"}}"#;
    let ka: TableKey = serde_json::from_str(a).unwrap();
    let kb: TableKey = serde_json::from_str(b).unwrap();
    assert_eq!(ka.canonical_bytes(), kb.canonical_bytes());
    assert_eq!(ka.id(), kb.id());
}

#[test]
fn range_and_explicit_list_give_one_id() {
    let mut a = base();
    a.wavelengths_nm = Grid::parse("400:800:5").unwrap().expand();
    a.angles_deg = Grid::parse("0:180:7").unwrap().expand();
    let mut b = base();
    b.wavelengths_nm = Grid::parse("400,500,600,700,800").unwrap().expand();
    b.angles_deg = vec![0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0];
    assert_eq!(a.id(), b.id());
    // A range whose points are not exact in binary still matches the decimal list.
    let mut c = base();
    c.angles_deg = Grid::parse("0:1:11").unwrap().expand();
    let mut d = base();
    d.angles_deg = (0..=10).map(|i| i as f64 / 10.0).collect();
    let mut e = base();
    e.angles_deg = vec![
        0.0,
        0.1,
        0.2,
        0.30000000000000004,
        0.4,
        0.5,
        0.6,
        0.7,
        0.8,
        0.9,
        1.0,
    ];
    assert_eq!(c.id(), d.id());
    assert_eq!(c.id(), e.id());
}

#[test]
fn negative_zero_and_sub_rounding_noise_do_not_matter() {
    let a = base();
    let mut b = base();
    b.angles_deg[0] = -0.0;
    b.medium_index = 1.0 + 1e-15;
    b.tolerance = 1e-6 * (1.0 + 1e-14);
    assert_eq!(a.id(), b.id());
}

#[test]
fn mixture_and_mode_order_and_weight_scale_do_not_matter() {
    let mono = |r| DistributionSpec::Mono { r_um: r };
    let mix = |c: Vec<(f64, f64)>| DistributionSpec::Mixture {
        components: c
            .into_iter()
            .map(|(w, r)| MixtureComponent {
                weight: w,
                distribution: mono(r),
            })
            .collect(),
    };
    let mut a = base();
    a.distribution = mix(vec![(1.0, 5.0), (3.0, 10.0)]);
    let mut b = base();
    b.distribution = mix(vec![(0.75, 10.0), (0.25, 5.0)]);
    assert_eq!(a.id(), b.id());
    let mut c = base();
    c.distribution = mix(vec![(0.25, 10.0), (0.75, 5.0)]);
    assert_ne!(a.id(), c.id());

    let ln = |m: Vec<(f64, f64, f64)>| crate::key_rules::log_normal(&m);
    let mut d = base();
    d.distribution = ln(vec![(2.0, 3.0, 1.5), (2.0, 8.0, 1.3)]);
    let mut e = base();
    e.distribution = ln(vec![(0.5, 8.0, 1.3), (0.5, 3.0, 1.5)]);
    assert_eq!(d.id(), e.id());
}

/// Every way of changing one field of [`base`], each beyond the rounding.
fn single_field_changes() -> Vec<(&'static str, TableKey)> {
    let mut v = Vec::new();
    let mut push = |name, f: &dyn Fn(&mut TableKey)| {
        let mut k = base();
        f(&mut k);
        v.push((name, k));
    };
    let gamma = |k: &mut TableKey, i: usize, x: f64| {
        if let DistributionSpec::Gamma {
            reff_um,
            veff,
            rmin_um,
            rmax_um,
        } = &mut k.distribution
        {
            *[reff_um, veff, rmin_um, rmax_um][i] += x;
        }
    };
    push("reff", &|k| gamma(k, 0, 1e-9));
    push("veff", &|k| gamma(k, 1, 1e-9));
    push("rmin", &|k| gamma(k, 2, 1e-9));
    push("rmax", &|k| gamma(k, 3, 1e-8));
    push("kind", &|k| {
        k.distribution = DistributionSpec::ModifiedGamma {
            rc_um: 10.0,
            alpha: 0.1,
            gamma: 1.0,
            rmin_um: 0.5,
            rmax_um: 60.0,
        }
    });
    push("wavelength value", &|k| k.wavelengths_nm[7] += 1e-8);
    push("wavelength count", &|k| {
        k.wavelengths_nm.pop();
    });
    push("index model", &|k| {
        k.index = IndexModel::Constant { re: 1.333, im: 0.0 }
    });
    push("water temperature", &|k| {
        k.index = IndexModel::Water {
            temperature_c: 10.000001,
        }
    });
    push("medium", &|k| k.medium_index = 1.00027);
    push("angle value", &|k| k.angles_deg[300] += 1e-9);
    push("angle count", &|k| {
        k.angles_deg = Grid::parse("0:180:1801").unwrap().expand()
    });
    push("tolerance", &|k| k.tolerance = 1.0001e-6);
    push("precision", &|k| k.precision = Precision::F64);
    push("engine", &|k| {
        k.engine_version = "glory-optics 0.1.1".into()
    });
    v
}

#[test]
fn any_single_field_change_changes_the_id() {
    let mut ids = vec![("base", base().id())];
    for (name, k) in single_field_changes() {
        k.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        ids.push((name, k.id()));
    }
    for i in 0..ids.len() {
        for j in i + 1..ids.len() {
            assert_ne!(ids[i].1, ids[j].1, "{} and {}", ids[i].0, ids[j].0);
        }
    }
}

#[test]
fn ids_are_64_lowercase_hex_and_parse_back() {
    let id = base().id();
    assert_eq!(id.as_str().len(), 64);
    assert_eq!(TableId::parse(id.as_str()).unwrap(), id);
    assert_eq!(id.to_string(), id.as_str());
    for bad in [
        "",
        "abc",
        &"g".repeat(64),
        &"A".repeat(64),
        &"a".repeat(65),
        &format!("{}/", &"a".repeat(63)),
    ] {
        assert!(TableId::parse(bad).is_err(), "{bad:?}");
    }
    let json = serde_json::to_string(&id).unwrap();
    assert_eq!(serde_json::from_str::<TableId>(&json).unwrap(), id);
    assert!(serde_json::from_str::<TableId>("\"../../etc/passwd\"").is_err());
}

#[test]
fn base_key_id_is_stable() {
    // Ids name cached files: a change to the canonical rules must be deliberate (new schema).
    assert_eq!(
        base().id().as_str(),
        "eeae1c0c6a1a686a2d1b583f59d05de482b112810c052a958a993e6117c8407e"
    );
}

fn arb_key() -> impl Strategy<Value = TableKey> {
    (
        1.0f64..30.0,
        0.01f64..0.5,
        1usize..40,
        1usize..200,
        1.0f64..1.5,
        0.0f64..0.1,
        prop::bool::ANY,
    )
        .prop_map(|(reff, veff, nw, na, re, im, f32)| TableKey {
            distribution: DistributionSpec::Gamma {
                reff_um: reff,
                veff,
                rmin_um: 0.1,
                rmax_um: 100.0,
            },
            wavelengths_nm: Grid::Range {
                start: 350.0,
                stop: 1000.0,
                count: nw + 1,
            }
            .expand(),
            index: IndexModel::Constant { re, im },
            medium_index: 1.0,
            angles_deg: Grid::Range {
                start: 0.0,
                stop: 180.0,
                count: na + 1,
            }
            .expand(),
            tolerance: 1e-5,
            precision: if f32 { Precision::F32 } else { Precision::F64 },
            engine_version: "p".into(),
        })
}

proptest! {
    #[test]
    fn relative_change_above_1e_10_changes_the_id(k in arb_key(), which in 0usize..6, d in 1e-10f64..1.0) {
        let mut m = k.clone();
        match which {
            0 => if let DistributionSpec::Gamma { reff_um, .. } = &mut m.distribution { *reff_um *= 1.0 + d },
            1 => if let DistributionSpec::Gamma { veff, .. } = &mut m.distribution { *veff *= 1.0 + d },
            2 => if let IndexModel::Constant { re, .. } = &mut m.index { *re *= 1.0 + d },
            3 => { let n = m.wavelengths_nm.len(); m.wavelengths_nm[n - 1] *= 1.0 + d },
            4 => m.tolerance *= 1.0 + d,
            _ => m.medium_index *= 1.0 + d,
        }
        prop_assert_ne!(k.id(), m.id());
    }

    #[test]
    fn json_round_trip_and_range_spelling_keep_the_id(k in arb_key()) {
        let json = serde_json::to_string(&k).unwrap();
        let back: TableKey = serde_json::from_str(&json).unwrap();
        prop_assert_eq!(back.id(), k.id());
        // The same grid written out at 15 significant digits, as a person or another tool would.
        let mut listed = k.clone();
        listed.angles_deg = k.angles_deg.iter().map(|a| format!("{a:.14e}").parse().unwrap()).collect();
        prop_assert_eq!(listed.id(), k.id());
    }
}
