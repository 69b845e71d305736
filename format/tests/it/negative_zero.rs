//! SPEC.md §7.2 rule 4: a number is written as C's `printf("%.11e")` writes it, except that zero of
//! either sign is `0.00000000000e+00` (printf writes `-0.00000000000e+00` for −0). That is what
//! glory's ids have always been computed with; a reader that follows printf for −0 computes
//! another id and refuses glory's tables with a negative zero in the key.

use glory_format::canonical::format_number;
use glory_format::{IndexModel, Precision};
use sha2::{Digest, Sha256};

use crate::common::{
    Msg, Variant, assert_glory_classifies, body, edited, sample, variant, with_msg,
};

#[test]
fn zero_of_either_sign_is_written_without_a_sign() {
    assert_eq!(format_number(0.0), "0.00000000000e+00");
    assert_eq!(format_number(-0.0), "0.00000000000e+00");
    // printf (and Rust's own `{:e}`) keep the sign: the canonical form does not.
    assert_eq!(format!("{:.11e}", -0.0), "-0.00000000000e0");
    // The smallest numbers keep theirs.
    assert_eq!(format_number(-5e-324), "-4.94065645841e-324");
}

#[test]
fn negative_zero_gives_the_id_of_zero() {
    let (t, _) = sample(Precision::F64);
    let mut a = t.key.clone();
    a.index = IndexModel::Constant { re: 1.33, im: 0.0 };
    let mut b = a.clone();
    b.index = IndexModel::Constant { re: 1.33, im: -0.0 };
    b.angles_deg[0] = -0.0;
    assert_eq!(a.canonical_bytes(), b.canonical_bytes());
    assert_eq!(a.id(), b.id());
}

pub fn variants() -> Vec<Variant> {
    let (t, _) = sample(Precision::F64);
    let file = edited(&t, |t| {
        t.key.index = IndexModel::Constant { re: 1.33, im: -0.0 }
    });
    // The id as a reader following printf for −0 would compute it.
    let mut t2 = t.clone();
    t2.key.index = IndexModel::Constant { re: 1.33, im: -0.0 };
    let text = String::from_utf8(t2.key.canonical_bytes()).unwrap();
    let printf = text.replace("\"im\":0.00000000000e+00", "\"im\":-0.00000000000e+00");
    assert_ne!(printf, text);
    let printf_id: String = Sha256::digest(printf.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let mut m = body(&file);
    *m.at("id") = Msg::Str(printf_id);
    vec![
        variant("im -0 with glory's id", file.clone(), "ok"),
        variant(
            "im -0 with printf's id",
            with_msg(&file, &m),
            "Invalid/IdMismatch",
        ),
    ]
}

#[test]
fn glory_classifies_negative_zero_variants_as_the_spec_says() {
    assert_glory_classifies(&variants());
}
