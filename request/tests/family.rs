//! A table family: its grid holds linear interpolation between neighbours within the requested
//! tolerance, measured at the midpoints of the final grid's intervals (tables built afresh there);
//! its members are the single-table requests' own tables; its id is stable and its refusals name
//! the field.

use glory_request::family::{
    FamilySpec, build_family, interpolation_error, member_spec, prepare_family, round4,
};
use glory_request::{StrOr, TableSpec, build, prepare};

fn spec(tol: f64) -> FamilySpec {
    FamilySpec {
        reff_um: (4.0, 8.0),
        veff: vec![0.1],
        interpolation_tolerance: tol,
        member: TableSpec {
            distribution: StrOr::Str(String::new()),
            wavelengths_nm: StrOr::Str("500,600".into()),
            angles_deg: StrOr::Str("170:180:21".into()),
            index: StrOr::Str("water".into()),
            temperature_c: None,
            medium_index: None,
            tolerance: Some(1e-3),
            precision: None,
        },
    }
}

fn local(s: &TableSpec) -> Result<glory_format::Table, String> {
    let p = prepare(s).map_err(|e| e.message)?;
    build(&p, &|_| {}).map_err(|e| e.to_string())
}

#[test]
fn family_grid_holds_interpolation_at_the_midpoints() {
    let f = spec(0.05);
    let plan = prepare_family(&f).unwrap();
    assert_eq!(plan.id, prepare_family(&f).unwrap().id);
    assert_ne!(plan.id, prepare_family(&spec(0.02)).unwrap().id);
    let (least, most) = plan.estimate_core_seconds;
    assert!(least > 0.0 && most > least);
    let mut calls = 0;
    let (fam, members) = build_family(&plan, &mut |s| {
        calls += 1;
        local(s)
    })
    .unwrap();
    let row = &fam.rows[0];
    eprintln!(
        "grid {:?} µm ({} members, {} builds), worst accepted midpoint error {:.3e}",
        row.reff_um,
        row.reff_um.len(),
        calls,
        row.worst_accepted_error
    );
    assert!(row.reff_um.len() >= 3);
    assert!(row.reff_um.windows(2).all(|w| w[1] > w[0]));
    // Members are single-table requests: same ids.
    for (r, id) in row.reff_um.iter().zip(&row.member_ids) {
        let p = prepare(&member_spec(&f, *r, 0.1)).unwrap();
        assert_eq!(p.id.as_str(), id);
    }
    // Midpoints of the final intervals, built afresh: the interpolation error there.
    let mut worst = 0.0f64;
    for (i, w) in row.reff_um.windows(2).enumerate() {
        let m = round4((w[0] * w[1]).sqrt());
        if !(m > w[0] && m < w[1]) {
            continue;
        }
        let mid = local(&member_spec(&f, m, 0.1)).unwrap();
        let e = interpolation_error(&members[0][i], &members[0][i + 1], &mid);
        worst = worst.max(e);
    }
    eprintln!("measured at the final grid's midpoints: worst {worst:.3e}");
    assert!(worst <= f.interpolation_tolerance, "{worst}");
}

#[test]
fn family_refusals_name_the_field() {
    let mut f = spec(0.05);
    f.reff_um = (8.0, 4.0);
    assert_eq!(prepare_family(&f).unwrap_err().pointer, "/family/reff_um");
    let mut f = spec(0.05);
    f.interpolation_tolerance = f64::NAN;
    assert_eq!(
        prepare_family(&f).unwrap_err().pointer,
        "/family/interpolation_tolerance"
    );
    let mut f = spec(0.05);
    f.veff = vec![0.1, 7.0];
    let e = prepare_family(&f).unwrap_err();
    assert!(e.pointer.starts_with("/family/veff/1"), "{}", e.pointer);
    let mut f = spec(0.05);
    f.member.tolerance = Some(5.0);
    assert_eq!(prepare_family(&f).unwrap_err().pointer, "/tolerance");
}

#[test]
fn a_family_body_is_the_command_line_family() {
    let body = |family: serde_json::Value| {
        serde_json::json!({
            "family": family,
            "wavelengths_nm": "500,600",
            "angles_deg": "170:180:21",
            "tolerance": 1e-3,
        })
    };
    let want = prepare_family(&spec(0.05)).unwrap().id;
    for family in [
        serde_json::json!({"reff_um": [4, 8], "veff": [0.1], "interpolation_tolerance": 0.05}),
        serde_json::json!({"reff_um": "4:8", "veff": "0.1", "interpolation_tolerance": 0.05}),
        serde_json::json!({"reff_um": [4, 8], "interpolation_tolerance": 0.05}),
    ] {
        let f = FamilySpec::from_body(&body(family.clone())).unwrap();
        assert_eq!(prepare_family(&f).unwrap().id, want, "{family}");
    }
    let pointer = |b: serde_json::Value| {
        FamilySpec::from_body(&b)
            .and_then(|f| prepare_family(&f))
            .unwrap_err()
            .pointer
    };
    assert_eq!(
        pointer(body(serde_json::json!({"reff_um": [4]}))),
        "/family/reff_um"
    );
    assert_eq!(
        pointer(body(serde_json::json!({"reff_um": [4, "x"]}))),
        "/family/reff_um/1"
    );
    assert_eq!(
        pointer(body(serde_json::json!({"reff_um": [4, 8], "vef": 0.1}))),
        "/family/vef"
    );
    assert_eq!(
        pointer(body(serde_json::json!({"reff_um": [0.1, 8]}))),
        "/family/reff_um"
    );
    assert_eq!(
        pointer(body(
            serde_json::json!({"reff_um": [4, 8], "veff": [0.1, 9]})
        )),
        "/family/veff/1"
    );
    let mut b = body(serde_json::json!({"reff_um": [4, 8]}));
    b["distribution"] = "gamma:reff_um=10,veff=0.1".into();
    assert_eq!(pointer(b), "/distribution");
    let mut b = body(serde_json::json!({"reff_um": [4, 8]}));
    b["tolerance"] = 3.0.into();
    assert_eq!(pointer(b), "/tolerance");
}
