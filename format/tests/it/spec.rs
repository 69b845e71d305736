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
