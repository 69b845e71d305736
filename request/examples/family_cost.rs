//! The cost of a table family against building its members one by one (BENCHMARKS.md).
//!
//! cargo run --release -p glory-request --example family_cost -- family   # the family
//! cargo run --release -p glory-request --example family_cost -- members  # its members, one by one
//!
//! Both build the same family request (gamma droplets, r_eff 4–12 µm, v_eff 0.1, 380–780 nm in 9,
//! the glory slice 170–180° in 101 angles, tolerance 1e-3, interpolation tolerance 2e-2); `members`
//! first asks the family's grid (from a run of `family` whose manifest it reads from stdin) and
//! then builds each member as a single request. Time them with /usr/bin/time (user + sys).

use std::io::Read;

use glory_request::family::{FamilySpec, build_family, member_spec, prepare_family};
use glory_request::{StrOr, TableSpec, build, prepare};

fn spec() -> FamilySpec {
    FamilySpec {
        reff_um: (4.0, 12.0),
        veff: vec![0.1],
        interpolation_tolerance: 2e-2,
        member: TableSpec {
            distribution: StrOr::Str(String::new()),
            wavelengths_nm: StrOr::Str("380:780:9".into()),
            angles_deg: StrOr::Str("170:180:101".into()),
            index: StrOr::Str("water".into()),
            temperature_c: None,
            medium_index: None,
            tolerance: Some(1e-3),
            precision: None,
        },
    }
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let f = spec();
    match mode.as_str() {
        "family" => {
            let plan = prepare_family(&f).expect("family");
            let (fam, _) = build_family(&plan, &mut |s| {
                let p = prepare(s).map_err(|e| e.message)?;
                build(&p, &|_| {}).map_err(|e| e.to_string())
            })
            .expect("built");
            eprintln!(
                "estimated {:.1}–{:.1} core s; {} members",
                plan.estimate_core_seconds.0,
                plan.estimate_core_seconds.1,
                fam.rows[0].reff_um.len()
            );
            println!("{}", serde_json::to_string(&fam).expect("json"));
        }
        "members" => {
            let mut text = String::new();
            std::io::stdin().read_to_string(&mut text).expect("stdin");
            let v: serde_json::Value = serde_json::from_str(&text).expect("manifest");
            let grid: Vec<f64> = v["rows"][0]["reff_um"]
                .as_array()
                .expect("grid")
                .iter()
                .map(|r| r.as_f64().expect("number"))
                .collect();
            for r in &grid {
                let p = prepare(&member_spec(&f, *r, 0.1)).expect("member");
                build(&p, &|_| {}).expect("built");
            }
            eprintln!("{} members built one by one", grid.len());
        }
        _ => eprintln!("usage: family_cost family|members"),
    }
}
