//! The engine against the arbitrary-precision oracle, cell by cell: `bench/stability/oracle.csv`
//! holds Lorenz–Mie in 40 significant digits (mpmath, textbook formulas: `bench/stability/oracle.py`,
//! made by `bench/stability/generate.py`) over x 1e-6…1e5, Re m 0.5…10, Im m 0…10. In every cell of
//! the declared domain the engine is within [`ORACLE_TOLERANCE`] of it — Qext, Qsca, Qback and g
//! relative, S1 and S2 relative to the cell's largest |S| (as in shared/reference) — or refuses the
//! cell with an `OpticsError`.

use glory_optics::mie::{self, AngleSet, check_domain, mie};
use num_complex::Complex64;

/// The error the engine must meet against the oracle in every cell of its declared domain.
pub const ORACLE_TOLERANCE: f64 = 1e-6;

/// One cell of the oracle: x, m and Qext, Qsca, Qback, g, then S1 and S2 at each angle.
pub struct OracleCell {
    pub x: f64,
    pub m: Complex64,
    pub q: [f64; 4],
    pub s1: Vec<Complex64>,
    pub s2: Vec<Complex64>,
    /// Digits in which the cell's values at 40 and at 60 digits agree (NaN where not checked).
    pub agree_digits: f64,
}

/// The angles (degrees) and cells of the stored oracle.
pub fn read_oracle() -> (Vec<f64>, Vec<OracleCell>) {
    let path = glory_testkit::workspace_root().join("bench/stability/oracle.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let angles: Vec<f64> = head
        .iter()
        .filter_map(|h| h.strip_prefix("s1re_"))
        .map(|a| a.parse().unwrap())
        .collect();
    let first = head.iter().position(|&h| h == "qext").expect("qext column");
    let agree = head
        .iter()
        .position(|&h| h == "agree_digits")
        .expect("agree_digits column");
    let cells = lines
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| {
                    if s.is_empty() {
                        f64::NAN
                    } else {
                        s.parse().unwrap()
                    }
                })
                .collect();
            let s = &v[first + 4..];
            let c = |k: usize| Complex64::new(s[k], s[k + 1]);
            OracleCell {
                x: v[0],
                m: Complex64::new(v[1], v[2]),
                q: [v[first], v[first + 1], v[first + 2], v[first + 3]],
                s1: (0..angles.len()).map(|i| c(4 * i)).collect(),
                s2: (0..angles.len()).map(|i| c(4 * i + 2)).collect(),
                agree_digits: v[agree],
            }
        })
        .collect();
    (angles, cells)
}

/// The largest error of a code's values against the oracle's cell, and the quantity it is in.
pub fn cell_error(
    cell: &OracleCell,
    q: [f64; 4],
    s1: &[Complex64],
    s2: &[Complex64],
) -> (f64, String) {
    let names = ["qext", "qsca", "qback", "g"];
    let mut worst = (0.0f64, String::new());
    let mut see = |e: f64, what: String| {
        // A NaN counts as an infinite error.
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > worst.0 {
            worst = (e, what);
        }
    };
    for k in 0..4 {
        see((q[k] - cell.q[k]).abs() / cell.q[k].abs(), names[k].into());
    }
    let scale = cell
        .s1
        .iter()
        .chain(&cell.s2)
        .map(|s| s.norm())
        .fold(0.0, f64::max);
    for (i, ((a, b), (o1, o2))) in s1
        .iter()
        .zip(s2)
        .zip(cell.s1.iter().zip(&cell.s2))
        .enumerate()
    {
        see((a - o1).norm() / scale, format!("s1[{i}]"));
        see((b - o2).norm() / scale, format!("s2[{i}]"));
    }
    worst
}

/// The stored oracle checked itself: wherever it was computed at two precisions (every cell up to
/// x = 1e3, a few beyond) they agree to at least 25 digits; and the grid spans the declared domain.
#[test]
fn oracle_data_agrees_with_itself_and_spans_the_domain() {
    let (angles, cells) = read_oracle();
    assert!(angles.contains(&180.0) && angles.contains(&0.0));
    let checked: Vec<&OracleCell> = cells.iter().filter(|c| !c.agree_digits.is_nan()).collect();
    assert!(checked.len() >= 900, "{} cells checked", checked.len());
    for c in &checked {
        assert!(
            c.agree_digits >= 25.0,
            "x = {}, m = {}: {} digits",
            c.x,
            c.m,
            c.agree_digits
        );
    }
    let span = |f: &dyn Fn(&OracleCell) -> f64| {
        cells
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    assert_eq!(span(&|c| c.x), (mie::X_MIN, mie::X_MAX));
    assert_eq!(span(&|c| c.m.re), (mie::M_RE_MIN, mie::M_RE_MAX));
    assert_eq!(span(&|c| c.m.im), (mie::M_IM_MIN, mie::M_IM_MAX));
    for c in &cells {
        assert!(
            c.q[..3].iter().all(|v| *v > 0.0 && v.is_finite()),
            "x = {}, m = {}",
            c.x,
            c.m
        );
        assert!(
            c.q[3].abs() <= 1.0,
            "x = {}, m = {}: g = {}",
            c.x,
            c.m,
            c.q[3]
        );
    }
}

/// The oracle's own check: every published case of shared/reference within its tolerance, and two
/// precisions agreeing to ≥ 25 digits on the hardest cells (`python bench/stability/oracle.py`).
#[test]
fn oracle_reproduces_the_published_cases() {
    let Some(shared) = glory_testkit::shared_dir() else {
        return;
    };
    let Some(python) = glory_testkit::python(&["mpmath"]) else {
        return;
    };
    let script = glory_testkit::workspace_root().join("bench/stability/oracle.py");
    let out = std::process::Command::new(&python)
        .arg(&script)
        .env("GLORY_SHARED", &shared)
        .output()
        .expect("run oracle.py");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("published cases: 53, all within tolerance"),
        "{stdout}"
    );
}

#[test]
fn engine_within_tolerance_of_the_oracle_in_every_cell() {
    let (angles, cells) = read_oracle();
    assert!(cells.len() >= 1000, "{} cells", cells.len());
    let set = AngleSet::from_degrees(&angles).unwrap();
    let mut failures = Vec::new();
    let mut worst = (0.0, String::new());
    for c in &cells {
        match mie(c.x, c.m, &set) {
            Ok(r) => {
                let e = r.efficiencies;
                let (err, what) = cell_error(c, [e.qext, e.qsca, e.qback, e.g], &r.s1, &r.s2);
                let line = format!("x = {}, m = {}: {what} off by {err:.2e}", c.x, c.m);
                if err > worst.0 {
                    worst = (err, line.clone());
                }
                if err.is_nan() || err > ORACLE_TOLERANCE {
                    failures.push(line);
                }
            }
            // A refusal must be the domain check's, with a message naming the bound.
            Err(e) => {
                assert!(
                    check_domain(c.x, c.m).is_err(),
                    "x = {}, m = {}: {e}",
                    c.x,
                    c.m
                );
            }
        }
    }
    eprintln!("worst cell: {}", worst.1);
    assert!(
        failures.is_empty(),
        "{} of {} cells above {ORACLE_TOLERANCE:e}:\n{}",
        failures.len(),
        cells.len(),
        failures.join("\n")
    );
}
