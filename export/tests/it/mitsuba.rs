//! The Mitsuba 3 export loaded by Mitsuba itself (scalar_rgb): its phase function's `eval` matches
//! the table at the table's angles, the XML fragment loads, and a small fog slab renders.

use glory_export::mitsuba::{self, Options};
use glory_testkit::run_python_json;

use crate::support::{script, sphere, tmp};

#[test]
fn mitsuba_evaluates_the_exported_phase_function_as_the_table() {
    let t = sphere(0.25, 1e-2);
    let o = Options::default();
    let e = mitsuba::export(&t, &o).unwrap();
    let b = &e.bands[0];
    eprintln!(
        "{} values; error at the table's angles in 1-179 deg {:.2e}, at all {:.2e}",
        b.values.len(),
        b.error_inside,
        b.error_all
    );
    assert!(b.error_inside <= o.tolerance, "{}", b.error_inside);
    // σt = N ⟨C_ext⟩: 100 cm⁻³ × ~160 µm² ≈ 0.016 m⁻¹.
    assert!((b.sigma_t - 100.0 * t.cext_um2[0] * 1e-6).abs() < 1e-15);
    let Some(py) = glory_testkit::python(&["numpy", "mitsuba"]) else {
        return;
    };
    let dir = tmp();
    let (xml, dict) = (dir.path().join("media.xml"), dir.path().join("media.py"));
    std::fs::write(&xml, mitsuba::to_xml(&e)).unwrap();
    std::fs::write(&dict, mitsuba::to_python(&e)).unwrap();
    let input = serde_json::json!({
        "xml": xml, "dict": dict,
        "angles_deg": t.angles_deg, "p11": t.p11_row(0),
        "error_inside": b.error_inside, "error_all": b.error_all,
        "sigma_t": b.sigma_t, "albedo": b.albedo,
    });
    let run = run_python_json(&py, &script("mitsuba_check.py"), &input, &[]);
    eprintln!("{}{}", run.stdout, run.stderr);
    assert_eq!(run.status, Some(0), "the Mitsuba check failed");
}
