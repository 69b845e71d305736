//! SPEC.md §8.1: the definitions the values keep only to rounding, and the allowance for each.
//! cabs = cext − csca is checked on decoding; cback = csca·P11(180°)/4π is a check a reader may
//! make and report, not a reason to refuse a file.

use glory_format::{Allowance, Precision, ValidationError, decode, encode, synthetic};

use crate::common::{Variant, assert_glory_classifies, edited, opts, sample, variant};

const F32_RELATIVE: f64 = 2.384_185_791_015_625e-7; // 2⁻²²

#[test]
fn the_allowances_are_the_spec_s() {
    let f64s = Allowance::cabs(Precision::F64);
    assert_eq!((f64s.relative, f64s.absolute), (1e-10, 0.0));
    let f64b = Allowance::cback(Precision::F64);
    assert_eq!((f64b.relative, f64b.absolute), (1e-9, 0.0));
    for a in [
        Allowance::cabs(Precision::F32),
        Allowance::cback(Precision::F32),
    ] {
        assert_eq!(a.relative, 2f64.powi(-22));
        assert_eq!(a.relative, F32_RELATIVE);
        assert_eq!(a.absolute, 2f64.powi(-148));
    }
}

pub fn variants() -> Vec<Variant> {
    let (t64, b64) = sample(Precision::F64);
    let (t32, b32) = sample(Precision::F32);
    let shift = |t: &glory_format::Table, by: f64| {
        edited(t, |t| {
            let c = t.cext_um2[1];
            t.cabs_um2[1] += by * c;
        })
    };
    // Subnormal f32 cross-sections: rounding alone moves cabs by a whole subnormal step.
    let u = f64::from(f32::from_bits(1));
    let tiny = edited(&t32, |t| {
        t.cext_um2 = vec![2.6 * u; 3];
        t.csca_um2 = vec![1.3 * u; 3];
        t.cabs_um2 = vec![1.3 * u; 3];
        t.ssa = vec![0.5; 3];
        t.cback_um2_sr = vec![0.0; 3];
    });
    vec![
        variant("f64 as written", b64, "ok"),
        variant("f32 as written", b32, "ok"),
        variant("f64 cabs off by 0.5e-10 cext", shift(&t64, 0.5e-10), "ok"),
        variant(
            "f64 cabs off by 2e-10 cext",
            shift(&t64, 2e-10),
            "Invalid/Definition",
        ),
        variant(
            "f64 cabs off by -2e-10 cext",
            shift(&t64, -2e-10),
            "Invalid/Definition",
        ),
        variant(
            "f32 cabs off by 2^-24 cext",
            shift(&t32, 2f64.powi(-24)),
            "ok",
        ),
        variant(
            "f32 cabs off by 2^-21 cext",
            shift(&t32, 2f64.powi(-21)),
            "Invalid/Definition",
        ),
        variant("f32 subnormal cross-sections", tiny, "ok"),
        variant(
            "f64 cabs 0",
            edited(&t64, |t| t.cabs_um2[2] = 0.0),
            "Invalid/Definition",
        ),
    ]
}

#[test]
fn glory_classifies_definition_variants_as_the_spec_says() {
    assert_glory_classifies(&variants());
}

#[test]
fn encoding_refuses_a_cabs_beyond_the_allowance() {
    let (mut t, _) = sample(Precision::F64);
    t.cabs_um2[0] += 1e-9 * t.cext_um2[0];
    assert!(matches!(
        encode(&t, &opts()),
        Err(glory_format::EncodeError::Invalid(
            ValidationError::Definition {
                field: "cabs_um2",
                index: 0,
                ..
            }
        ))
    ));
}

#[test]
fn backscatter_holds_for_glory_s_tables_and_is_only_reported() {
    for p in [Precision::F32, Precision::F64] {
        for (nw, na) in [(3, 5), (41, 601)] {
            let t = synthetic::table(nw, na, p).narrowed();
            t.check_backscatter().unwrap();
        }
        // Off by more than the allowance: reported, still a valid table.
        let mut t = synthetic::table(3, 5, p).narrowed();
        t.cback_um2_sr[1] *= 1.0 + 1e-5;
        assert!(matches!(
            t.check_backscatter(),
            Err(ValidationError::Definition {
                field: "cback_um2_sr",
                index: 1,
                ..
            })
        ));
        t.validate().unwrap();
        // Without 180° in the grid there is nothing to check.
        let mut t = synthetic::table(3, 5, p);
        t.key.angles_deg[4] = 179.0;
        t.angles_deg[4] = 179.0;
        t.cback_um2_sr[0] = 1.0;
        t.check_backscatter().unwrap();
    }
    // The golden files (format 1.0) do not keep it, and decode.
    let golden = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/golden/v1.glorylut"
    ))
    .unwrap();
    let t = decode(&golden).unwrap();
    assert!(t.check_backscatter().is_err());
}
