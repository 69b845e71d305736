//! scatrs 0.3.0 (an independent Rust Lorenz–Mie code, a dev-dependency) on every cell of the
//! stability oracle's grid, for the stability map:
//!
//! `cargo run --release -p glory-optics --example stability_scatrs`
//!
//! reads `bench/stability/oracle.csv` (only its x, m and angles) and writes
//! `bench/stability/scatrs.csv` in the layout of `bench/stability/peers.csv`: status `ok`, `nan`,
//! `refused` (scatrs returned an error: outside its validated domain x ≤ 2e4, for instance; the
//! message is kept) or `crash` (it panicked). scatrs is called with its default options and
//! returns the project's convention already (m = n + iκ, Bohren & Huffman amplitudes).

use std::fmt::Write as _;
use std::path::PathBuf;

use num_complex::Complex64;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let oracle = std::fs::read_to_string(root.join("bench/stability/oracle.csv"))
        .expect("read bench/stability/oracle.csv");
    let mut lines = oracle.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let angles: Vec<f64> = head
        .iter()
        .filter_map(|h| h.strip_prefix("s1re_"))
        .map(|a| a.parse().expect("angle"))
        .collect();
    let mu: Vec<f64> = angles
        .iter()
        .map(|d| match *d {
            0.0 => 1.0,
            180.0 => -1.0,
            90.0 => 0.0,
            d => d.to_radians().cos(),
        })
        .collect();
    let mut out = String::from(
        "# Made by: cargo run --release -p glory-optics --example stability_scatrs\n\
         peer,version,x,m_re,m_im,status,message,qext,qsca,qback,g",
    );
    for a in &angles {
        write!(out, ",s1re_{a},s1im_{a},s2re_{a},s2im_{a}").unwrap();
    }
    out.push('\n');
    for l in lines {
        let v: Vec<&str> = l.split(',').take(3).collect();
        let (x, re, im): (f64, f64, f64) = (
            v[0].parse().unwrap(),
            v[1].parse().unwrap(),
            v[2].parse().unwrap(),
        );
        let m = Complex64::new(re, im);
        let result = std::panic::catch_unwind(|| {
            let mut ws = scatrs::mie::Mie::<f64>::new();
            let sol = ws
                .compute(x, m, &scatrs::mie::MieOptions::new())
                .map_err(|e| e.to_string())?;
            let q = sol.efficiencies();
            let n = mu.len();
            let (mut s1, mut s2) = (vec![Complex64::default(); n], vec![Complex64::default(); n]);
            sol.amplitudes(
                &mu,
                scatrs::mie::AmplitudeBuffers {
                    s1: &mut s1,
                    s2: &mut s2,
                },
            )
            .map_err(|e| e.to_string())?;
            let mut vals = vec![q.q_ext, q.q_sca, q.q_back, q.g];
            for (a, b) in s1.iter().zip(&s2) {
                vals.extend([a.re, a.im, b.re, b.im]);
            }
            Ok::<_, String>(vals)
        });
        let (status, message, vals) = match result {
            Ok(Ok(vals)) if vals.iter().all(|v| v.is_finite()) => ("ok", String::new(), vals),
            Ok(Ok(vals)) => ("nan", String::new(), vals),
            Ok(Err(e)) => ("refused", e.replace([',', '\n'], ";"), Vec::new()),
            Err(_) => ("crash", "panicked".to_owned(), Vec::new()),
        };
        write!(out, "scatrs,0.3.0,{x:?},{re:?},{im:?},{status},{message}").unwrap();
        for v in vals {
            write!(out, ",{v:?}").unwrap();
        }
        out.push('\n');
    }
    let path = root.join("bench/stability/scatrs.csv");
    std::fs::write(&path, out).expect("write bench/stability/scatrs.csv");
    eprintln!("{}", path.display());
}
