//! The paper's Fig. 5: the glory's intensity against the angle from backscatter for a single droplet
//! and for a population of droplets (the paper's "particle sphere"), at a few wavelengths, without
//! the atmosphere. Drawn as SVG with the `plotters` crate; its text needs the font of
//! [`crate::plot_font::register`], which the caller registers first (the renderer reads no files).
//!
//! What it shows: one droplet's rings are sharp and go on out to large angles, with the colours'
//! rings drifting apart (period ≈ λ/2r); a population of sizes (gamma, v_eff = 0.01) washes out all
//! but the first few, which is why at most the fourth ring is seen (the paper's remark).

use plotters::prelude::*;

use glory_render::{Droplets, RenderError};

/// A curve's colour for wavelength `nm` (a rough spectral hue for the plot, not colorimetry).
fn hue(nm: f64) -> RGBColor {
    if nm < 490.0 {
        RGBColor(40, 70, 220)
    } else if nm < 580.0 {
        RGBColor(20, 150, 40)
    } else {
        RGBColor(210, 40, 30)
    }
}

fn plot_err<E: std::fmt::Display>(e: E) -> RenderError {
    RenderError(format!("drawing the plot: {e}"))
}

/// The figure as an SVG document: two panels, `single` (one droplet) and `population`, each P11
/// against γ = 180° − θ on a log scale for every wavelength of the tables. Both tables must cover
/// θ from 180° − `gamma_max_deg` to 180°.
pub fn fig5_svg(
    single: (&str, &Droplets),
    population: (&str, &Droplets),
    gamma_max_deg: f64,
) -> Result<String, RenderError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let panels = root.split_evenly((1, 2));
        for (area, (title, d)) in panels.iter().zip([single, population]) {
            let na = d.angles_deg.len();
            let curves: Vec<(f64, Vec<(f64, f64)>)> = d
                .wavelengths_nm
                .iter()
                .enumerate()
                .map(|(i, &nm)| {
                    let pts = (0..na)
                        .rev()
                        .map(|k| (180.0 - d.angles_deg[k], d.p11[i * na + k]))
                        .filter(|(g, p)| *g <= gamma_max_deg && *p > 0.0)
                        .collect();
                    (nm, pts)
                })
                .collect();
            let all = curves.iter().flat_map(|(_, c)| c.iter().map(|p| p.1));
            let (lo, hi) = all.fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(p), b.max(p)));
            if !(lo.is_finite() && hi > lo) {
                return Err(RenderError(format!("{title}: nothing to plot")));
            }
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..gamma_max_deg, (lo * 0.8..hi * 1.25).log_scale())
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc("γ = 180° − θ (degrees)")
                .y_desc("phase function P11 (∫P11 dΩ = 4π)")
                .y_label_formatter(&|v| format!("{v:.2}"))
                .x_label_formatter(&|v| format!("{v:.0}"))
                .light_line_style(WHITE)
                .draw()
                .map_err(plot_err)?;
            for (nm, pts) in curves {
                let c = hue(nm);
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(plot_err)?
                    .label(format!("{nm} nm"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_figure_has_both_panels_and_a_curve_per_wavelength() {
        if glory_testkit::program(
            "GLORY_CHART_FONT",
            &crate::plot_font::FONT_PATHS,
            "scripts/test.sh installs fonts-dejavu-core",
        )
        .is_none()
        {
            return;
        }
        crate::plot_font::register().unwrap();
        let a: Vec<f64> = (0..=100).map(|k| 170.0 + 0.1 * k as f64).collect();
        let mut d = Droplets::constant(&[450.0, 550.0, 650.0], &a, 1.0, 300.0, 0.85);
        for (j, p) in d.p11.iter_mut().enumerate() {
            *p = 2.0 + (j as f64 * 0.3).sin();
        }
        let svg = fig5_svg(("one droplet", &d), ("population", &d), 10.0).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("one droplet") && svg.contains("population"));
        assert!(
            svg.matches("<polyline").count() >= 6,
            "3 curves in each panel"
        );
        assert!(svg.contains("650 nm"));
    }
}
