//! The Legendre export drives a real DISORT (nanodisort, the cdisort C code): the moments of a
//! coarse (0.25°, tolerance 1e-2) table reproduce the slab's fluxes that the same DISORT computes
//! from a finer (0.05°, 1e-3) table's phase function, and our δ-M numbers give DISORT's own δ-M
//! fluxes when DISORT is handed the scaled problem with its truncation turned off.

use std::time::Instant;

use glory_export::moments::{self, Options};

use crate::support::{script, sphere, tmp};

#[test]
fn moments_reproduce_disort_fluxes_of_a_finer_phase_function() {
    let t0 = Instant::now();
    let coarse = sphere(0.25, 1e-2);
    let fine = sphere(0.05, 1e-3);
    eprintln!("tables built in {:.1} s", t0.elapsed().as_secs_f64());
    let o = Options::default();
    let c = moments::export(&coarse, &o).unwrap();
    let f = moments::export(&fine, &o).unwrap();
    eprintln!(
        "moments: coarse {} (resolved {}), fine {} (resolved {})",
        c.count, c.resolved, f.count, f.resolved
    );
    // The count follows the forward peak: 5 µm at 550 nm is x ≈ 57, moments to about 2x.
    assert!(c.count > 60 && c.count < 400, "count {}", c.count);
    assert!((c.wavelengths[0].moments[1] - coarse.g[0]).abs() < 1e-3);
    let Some(py) = glory_testkit::python(&["numpy", "nanodisort"]) else {
        return;
    };
    let dir = tmp();
    let (cp, fp) = (dir.path().join("coarse.json"), dir.path().join("fine.json"));
    std::fs::write(&cp, moments::to_json(&c).unwrap()).unwrap();
    std::fs::write(&fp, moments::to_json(&f).unwrap()).unwrap();
    let out = std::process::Command::new(py)
        .arg(script("disort_check.py"))
        .arg(&cp)
        .arg(&fp)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the DISORT check failed");
}
