//! Files written by format 1.0 must keep decoding to the same table and the same id.
//!
//! `tests/golden/v1.glorylut` (f64) and `tests/golden/v1-f32.glorylut` were written once, by format
//! 1.0 (`GLORY_REGEN_GOLDEN=1 cargo test -p glory-format --test it golden` rewrites them); never
//! regenerate them to make a failing test pass — a failure here means old files (and caches keyed
//! by old ids) break.

use std::path::PathBuf;

use glory_format::{
    DistributionSpec, EncodeOptions, IndexModel, Moments, Precision, Table, TableKey, decode,
    encode, read_header,
};

/// The golden table: small, with values chosen by hand.
pub fn golden_table(precision: Precision) -> Table {
    let key = TableKey {
        distribution: DistributionSpec::Mono { r_um: 10.0 },
        wavelengths_nm: vec![450.0, 550.0, 650.0],
        index: IndexModel::Constant { re: 1.33, im: 1e-8 },
        medium_index: 1.0,
        angles_deg: vec![0.0, 45.0, 90.0, 135.0, 180.0],
        tolerance: 1e-6,
        precision,
        engine_version: "golden 1".into(),
    };
    let cext = vec![628.5, 630.25, 632.0];
    let csca = vec![628.0, 629.75, 631.5];
    Table {
        id: key.id(),
        wavelengths_nm: key.wavelengths_nm.clone(),
        angles_deg: key.angles_deg.clone(),
        cabs_um2: vec![0.5, 0.5, 0.5],
        ssa: cext.iter().zip(&csca).map(|(e, s)| s / e).collect(),
        g: vec![0.875, 0.86, 0.85],
        cback_um2_sr: vec![0.1 * 628.0 / (4.0 * std::f64::consts::PI), 0.2, 0.3],
        cext_um2: cext,
        csca_um2: csca,
        p11: (0..15).map(|k| 100.0 / (1.0 + k as f64)).collect(),
        dolp: (0..15).map(|k| (k as f64 - 7.0) / 10.0).collect(),
        moments: Moments {
            mean_radius_um: 10.0,
            reff_um: 10.0,
            veff: 0.0,
            mean_area_um2: 314.159,
            volume_um3: 4188.79,
            // Format 1.0 had no liquid water field.
            water_mass_g: None,
        },
        tolerance: 1e-6,
        error_estimate: 2.5e-7,
        precision,
        key,
    }
}

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

const FILES: [(&str, Precision, &str); 2] = [
    (
        "v1.glorylut",
        Precision::F64,
        "8543b22cd731c944b40a3762d2b82e5de200c78f70c44b1d9832f6bd30777ce3",
    ),
    (
        "v1-f32.glorylut",
        Precision::F32,
        "7c02dd0dcb4f0ba2a1eb0805690d72d9d67ccb2a2e29ace9cf16bcd5bde7b195",
    ),
];

#[test]
fn golden_files_decode_to_the_golden_tables() {
    let regen = std::env::var("GLORY_REGEN_GOLDEN").as_deref() == Ok("1");
    for (name, precision, id) in FILES {
        let want = golden_table(precision);
        if regen {
            std::fs::create_dir_all(path("")).unwrap();
            std::fs::write(
                path(name),
                encode(&want, &EncodeOptions::default()).unwrap(),
            )
            .unwrap();
        }
        let bytes = std::fs::read(path(name)).expect("golden file missing: see the module docs");
        let h = read_header(&bytes).unwrap();
        assert_eq!((h.major, h.minor), (1, 0), "{name}");
        let got = decode(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(got, want.narrowed(), "{name}");
        assert_eq!(
            got.id.as_str(),
            id,
            "{name}: the id of the golden key changed"
        );
        assert_eq!(got.p11_at(550.0, 45.0).unwrap(), want.narrowed().p11[6]);
    }
}
