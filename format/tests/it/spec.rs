//! SPEC.md's worked examples are checked against the code, so the document cannot drift.

use glory_format::{DistributionSpec, IndexModel, Precision, TableKey};

const SPEC: &str = include_str!("../../SPEC.md");

/// The lines of the first fenced block after `marker`.
fn block_after(marker: &str) -> Vec<&'static str> {
    let rest = &SPEC[SPEC.find(marker).expect("marker in SPEC.md")..];
    let start = rest.find("```").unwrap();
    let body = &rest[start..];
    let body = &body[body.find('\n').unwrap() + 1..];
    body[..body.find("```").unwrap()].lines().collect()
}

#[test]
fn worked_key_example_matches() {
    let key: TableKey =
        serde_json::from_str(&block_after("The key (in any field order").join("\n")).unwrap();
    assert_eq!(
        key,
        TableKey {
            distribution: DistributionSpec::Mono { r_um: 10.0 },
            wavelengths_nm: vec![550.0],
            index: IndexModel::Constant { re: 1.33, im: 0.0 },
            medium_index: 1.0,
            angles_deg: vec![0.0, 180.0],
            tolerance: 1e-6,
            precision: Precision::F32,
            engine_version: "glory-optics 0.1.0".into(),
        }
    );
    let text = block_after("has the canonical text").concat();
    assert_eq!(text.as_bytes(), key.canonical_bytes().as_slice());
    assert!(SPEC.contains(&format!("({} bytes", text.len())));
    assert!(SPEC.contains(&format!("and the id `{}`", key.id())));
}

#[test]
fn hand_decoded_header_matches_the_golden_file() {
    let golden = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/golden/v1.glorylut"
    ))
    .unwrap();
    let lines = block_after("`tests/golden/v1.glorylut` (");
    let mut bytes = Vec::new();
    for line in &lines[..3] {
        let hex: String = line[10..50].split_whitespace().collect();
        for i in (0..hex.len()).step_by(2) {
            bytes.push(u8::from_str_radix(&hex[i..i + 2], 16).unwrap());
        }
    }
    assert_eq!(bytes, golden[..48]);
    assert!(SPEC.contains(&format!("({} bytes)", golden.len())));
    let sum = &golden[golden.len() - 32..];
    let hex: String = sum.iter().map(|b| format!("{b:02x}")).collect();
    assert!(
        SPEC.contains(&format!("`{}…{}`", &hex[..8], &hex[56..])),
        "checksum excerpt"
    );
}

#[test]
fn the_title_and_the_header_table_name_this_version() {
    let version = format!(
        "{}.{}",
        glory_format::FORMAT_MAJOR,
        glory_format::FORMAT_MINOR
    );
    assert!(SPEC.starts_with(&format!("# The glory LUT format, version {version}\n")));
    assert!(SPEC.contains(&format!("| value in format {version} / meaning |")));
    assert!(!SPEC.contains("format 1.0 value"));
}

/// Every failure the variants reach has its name in SPEC.md: §4's in brackets, §8's too.
#[test]
fn every_failure_the_tests_reach_is_named_in_the_spec() {
    let lists = [
        crate::container::variants(),
        crate::framing::variants(),
        crate::body_rules::variants(),
        crate::key_rules::variants(),
        crate::negative_zero::variants(),
        crate::grids::variants(),
        crate::definitions::variants(),
    ];
    let mut classes: Vec<&str> = lists.iter().flatten().map(|v| v.class).collect();
    classes.sort_unstable();
    classes.dedup();
    for class in classes {
        if class == "ok" {
            continue;
        }
        let name = class.strip_prefix("Invalid/").unwrap_or(class);
        assert!(
            SPEC.contains(&format!("[`{name}`")) || SPEC.contains(&format!("`{name}`]")),
            "SPEC.md does not name {name}"
        );
    }
}

#[test]
fn the_spec_states_the_code_s_limits_and_allowances() {
    use glory_format::{
        Allowance, MAX_BODY_DEPTH, MAX_ENGINE_VERSION_LEN, MAX_MIXTURE_DEPTH, Precision,
    };
    assert_eq!(MAX_BODY_DEPTH, 64);
    assert!(SPEC.contains("nest at most **64** levels deep"));
    assert_eq!(MAX_MIXTURE_DEPTH, 8);
    assert!(SPEC.contains("mixtures nest at\n  most 8 deep"));
    assert_eq!(MAX_ENGINE_VERSION_LEN, 256);
    assert!(SPEC.contains("`engine_version`: 1 to 256 bytes of UTF-8"));
    assert!(SPEC.contains("| ε | 10⁻¹⁰ for cabs, 10⁻⁹ for cback | 2⁻²² ≈ 2.38·10⁻⁷ |"));
    assert!(SPEC.contains("| δ | 0 | 2⁻¹⁴⁸ (≈ 2.8·10⁻⁴⁵) |"));
    assert_eq!(Allowance::cabs(Precision::F64).relative, 1e-10);
    assert_eq!(Allowance::cback(Precision::F64).relative, 1e-9);
    assert_eq!(Allowance::cabs(Precision::F32).relative, 2f64.powi(-22));
    assert_eq!(Allowance::cback(Precision::F32).absolute, 2f64.powi(-148));
    assert!(SPEC.contains("904 of the 3 601 points of `0:180:3601`"));
}
