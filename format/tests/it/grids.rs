//! SPEC.md §7.2 rule 1 and §8: a stored grid is bit for bit the key's list, and a
//! `start:stop:count` grid expands to its points only when evaluated in the stated order.

use glory_format::{Grid, Precision};

use crate::common::{
    Msg, Variant, assert_glory_classifies, body, edited, sample, variant, with_msg,
};

/// Point i of `start:stop:count` as SPEC.md writes it: start + ((stop − start)·i)/(count − 1),
/// one f64 operation at a time, and the last point is stop.
fn spec_point(start: f64, stop: f64, count: usize, i: usize) -> f64 {
    if i + 1 == count {
        stop
    } else {
        start + (stop - start) * i as f64 / (count - 1) as f64
    }
}

#[test]
fn expansion_is_the_spec_formula_bit_for_bit() {
    for (start, stop, count) in [
        (0.0, 180.0, 3601),
        (400.0, 800.0, 41),
        (350.0, 1000.0, 7),
        (0.0, 1.0, 11),
        (-3.5, 2.25, 1000),
    ] {
        let g = Grid::Range { start, stop, count }.expand();
        for (i, x) in g.iter().enumerate() {
            assert_eq!(
                x.to_bits(),
                spec_point(start, stop, count, i).to_bits(),
                "{start}:{stop}:{count} [{i}]"
            );
        }
    }
    assert_eq!(
        Grid::Range {
            start: 5.0,
            stop: 5.0,
            count: 1
        }
        .expand(),
        vec![5.0]
    );
}

#[test]
fn another_order_changes_904_of_3601_points_by_one_ulp_but_not_the_id() {
    let g = Grid::parse("0:180:3601").unwrap().expand();
    let other: Vec<f64> = (0..3601)
        .map(|i| {
            if i == 3600 {
                180.0
            } else {
                180.0 * (i as f64 / 3600.0)
            }
        })
        .collect();
    let differ: Vec<usize> = (0..3601).filter(|&i| g[i] != other[i]).collect();
    assert_eq!(differ.len(), 904);
    for &i in &differ {
        let ulp = f64::from_bits(g[i].to_bits() + 1) - g[i];
        assert!(
            (g[i] - other[i]).abs() <= ulp,
            "[{i}] {} {}",
            g[i],
            other[i]
        );
    }
    // The id rounds to 12 digits, so both expansions name the same table; the stored grid is
    // the one in the key, so only the spec's order reproduces it.
    let (t, _) = sample(Precision::F64);
    let mut a = t.key.clone();
    a.angles_deg = g;
    let mut b = a.clone();
    b.angles_deg = other;
    assert_eq!(a.id(), b.id());
    assert_ne!(a.angles_deg, b.angles_deg);
}

pub fn variants() -> Vec<Variant> {
    let (t, b) = sample(Precision::F64);
    let bits = |m: &mut Msg, field: &str, i: usize, f: &dyn Fn(f64) -> f64| {
        let Msg::Bin(x) = m.at(field) else { panic!() };
        let v = f64::from_le_bytes(x[8 * i..8 * i + 8].try_into().unwrap());
        x[8 * i..8 * i + 8].copy_from_slice(&f(v).to_le_bytes());
    };
    let mut up = body(&b);
    bits(&mut up, "wavelengths_nm", 1, &|x| {
        f64::from_bits(x.to_bits() + 1)
    });
    let mut neg = body(&b);
    bits(&mut neg, "angles_deg", 0, &|_| -0.0);
    let mut last = body(&b);
    bits(&mut last, "angles_deg", 4, &|x| {
        f64::from_bits(x.to_bits() - 1)
    });
    // A key whose first angle is −0: the stored grid must be −0 as well.
    let key_neg = edited(&t, |t| {
        t.key.angles_deg[0] = -0.0;
        t.angles_deg[0] = -0.0;
    });
    let mut key_neg_stored_pos = body(&key_neg);
    bits(&mut key_neg_stored_pos, "angles_deg", 0, &|_| 0.0);
    vec![
        variant(
            "stored wavelength one ulp up",
            with_msg(&b, &up),
            "Invalid/GridMismatch",
        ),
        variant(
            "stored angle 180 one ulp down",
            with_msg(&b, &last),
            "Invalid/GridMismatch",
        ),
        variant(
            "stored angle -0, key 0",
            with_msg(&b, &neg),
            "Invalid/GridMismatch",
        ),
        variant("stored angle -0, key -0", key_neg.clone(), "ok"),
        variant(
            "stored angle 0, key -0",
            with_msg(&key_neg, &key_neg_stored_pos),
            "Invalid/GridMismatch",
        ),
    ]
}

#[test]
fn glory_classifies_grid_variants_as_the_spec_says() {
    assert_glory_classifies(&variants());
}
