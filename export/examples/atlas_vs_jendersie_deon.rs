//! The chart of docs/exports.md: what a real-time engine reads from the glory atlas (the luminance
//! of its linear-sRGB texels, under the ASTM G173 sun relative to itself) against the
//! Jendersie–d'Eon fit engines use today (HG + Draine blend, SIGGRAPH 2023 talk, at d = 2 r_eff),
//! over the glory angles 170°–180°, for r_eff = 4, 8 and 16 µm.
//!
//! cargo run --release -p glory-export --example atlas_vs_jendersie_deon -- docs/img
//! writes atlas-vs-jendersie-deon.svg and .csv there.

use glory_export::texture::{self, Options};
use glory_format::Table;
use glory_optics::approx::analytic::JendersieDEon;
use glory_request::{StrOr, TableSpec};

fn table(reff: f64) -> Table {
    let spec = TableSpec {
        distribution: StrOr::Str(format!("gamma:reff_um={reff},veff=0.1")),
        wavelengths_nm: StrOr::Str("400:700:16".into()),
        angles_deg: StrOr::Str("170:180:201".into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(1e-3),
        precision: None,
    };
    let p = glory_request::prepare(&spec).expect("spec");
    glory_request::build(&p, &|_| {}).expect("table")
}

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let reffs = [4.0, 8.0, 16.0];
    let tables: Vec<Table> = reffs.iter().map(|&r| table(r)).collect();
    let refs: Vec<&Table> = tables.iter().collect();
    let tex = texture::atlas(&refs, &Options::default()).expect("atlas");
    let luma = |p: [f32; 3]| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
    let mut csv =
        String::from("r_eff_um,angle_deg,atlas_luminance,atlas_r,atlas_g,atlas_b,jendersie_deon\n");
    let mut series = Vec::new();
    let mut ymax = 0.0f64;
    for (row, &reff) in tex.reff_um.iter().enumerate() {
        let jd = JendersieDEon::for_diameter(2.0 * reff).expect("inside the fit");
        let mut a = Vec::new();
        let mut j = Vec::new();
        for (k, &ang) in tex.angles_deg.iter().enumerate() {
            let p = tex.rgb[row * tex.width + k];
            let y = luma(p);
            let q = jd.phase(ang.to_radians().cos());
            csv.push_str(&format!(
                "{reff:.4},{ang:.3},{y:.6e},{:.6e},{:.6e},{:.6e},{q:.6e}\n",
                p[0], p[1], p[2]
            ));
            a.push((ang, y));
            j.push((ang, q));
            ymax = ymax.max(y).max(q);
        }
        series.push((reff, a, j));
    }
    // A plain SVG: angle across, P11 (4π-normalised) up, linear.
    let (w, h, l, r, t, b) = (760.0, 420.0, 70.0, 20.0, 30.0, 50.0);
    let x = |a: f64| l + (a - 170.0) / 10.0 * (w - l - r);
    let y = |v: f64| h - b - v / (ymax * 1.05) * (h - t - b);
    let colours = ["#1f77b4", "#d62728", "#2ca02c"];
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{l}\" y=\"18\">Glory atlas (luminance, solid) vs Jendersie–d'Eon (dashed), P11 with ∫P dΩ = 4π</text>\n"
    );
    svg.push_str(&format!(
        "<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/>\n",
        h - b, w - r, h - b, h - b
    ));
    for k in 0..=10 {
        let a = 170.0 + k as f64;
        svg.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{a}</text>\n",
            x(a),
            h - b + 16.0
        ));
    }
    for k in 0..=4 {
        let v = ymax * 1.05 * k as f64 / 4.0;
        svg.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{v:.2}</text>\n",
            l - 6.0,
            y(v) + 4.0
        ));
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">scattering angle (degrees)</text>\n",
        (l + w - r) / 2.0,
        h - 12.0
    ));
    for (i, (reff, a, j)) in series.iter().enumerate() {
        let c = colours[i % 3];
        let pts = |s: &[(f64, f64)]| {
            s.iter()
                .map(|(p, v)| format!("{:.1},{:.1}", x(*p), y(*v)))
                .collect::<Vec<_>>()
                .join(" ")
        };
        svg.push_str(&format!(
            "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"1.6\" points=\"{}\"/>\n<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"1.6\" stroke-dasharray=\"6 4\" points=\"{}\"/>\n<text x=\"{}\" y=\"{}\" fill=\"{c}\">r_eff {reff:.1} µm (d = {:.0} µm)</text>\n",
            pts(a),
            pts(j),
            l + 12.0,
            t + 18.0 + 16.0 * i as f64,
            2.0 * reff
        ));
    }
    svg.push_str("</svg>\n");
    std::fs::write(dir.join("atlas-vs-jendersie-deon.svg"), svg).expect("svg");
    std::fs::write(dir.join("atlas-vs-jendersie-deon.csv"), csv).expect("csv");
    for (reff, a, j) in &series {
        let peak = a.iter().map(|p| p.1).fold(0.0, f64::max);
        let jd180 = j.last().map(|p| p.1).unwrap_or(0.0);
        let a180 = a.last().map(|p| p.1).unwrap_or(0.0);
        println!(
            "r_eff {reff:.2} µm: atlas at 180° {a180:.3}, max over 170–180° {peak:.3}; Jendersie–d'Eon at 180° {jd180:.3}"
        );
    }
}
