//! How much the wavelength grid matters: the `fog` preset (or `--preset NAME`) rendered from a
//! 10 nm table (41 wavelengths, the default) and from a 5 nm one (81), at the same exposure, compared
//! pixel by pixel as displayed (linear sRGB clipped to [0, 1]) by CIEDE2000 under D65.
//!
//! `cargo run --release -p glory-render --example wavelength_grid -- [PRESET] [WIDTH HEIGHT]`
//! (docs/gallery.md reports its output; the tables take most of the time).

use glory_optics::colour::{Rgb, d65_white, delta_e_2000, linear_srgb_to_xyz, xyz_to_lab};
use glory_render::picture::{PictureSpec, plan, render_image};
use glory_render::scene::Exposure;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset = args.first().cloned().unwrap_or_else(|| "fog".into());
    let w: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(320);
    let h: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(240);
    let render = |grid: &str, exposure: Option<f64>| {
        let spec = PictureSpec {
            preset: Some(preset.clone()),
            width: Some(w),
            height: Some(h),
            wavelengths_nm: Some(grid.into()),
            ..Default::default()
        };
        let mut p = plan(&spec).expect("a valid request");
        if let Some(k) = exposure {
            p.scene.exposure = Exposure::Fixed(k);
        }
        let build = |t| {
            let prepared = glory_request::prepare(t).expect("a valid table");
            glory_request::build(&prepared, &|_| {}).expect("the table")
        };
        let all: Vec<glory_format::Table> = p.tables().into_iter().map(build).collect();
        let refs: Vec<&glory_format::Table> = all.iter().collect();
        render_image(&p, &refs, &|_| {}).expect("the picture")
    };
    let coarse = render("380:780:41", None);
    let fine = render("380:780:81", Some(coarse.exposure_scale));
    let lab = |c: [f32; 3]| {
        let rgb = Rgb {
            r: (c[0] as f64).clamp(0.0, 1.0),
            g: (c[1] as f64).clamp(0.0, 1.0),
            b: (c[2] as f64).clamp(0.0, 1.0),
        };
        xyz_to_lab(linear_srgb_to_xyz(rgb).unwrap(), d65_white()).unwrap()
    };
    let mut de: Vec<f64> = coarse
        .pixels
        .iter()
        .zip(&fine.pixels)
        .map(|(a, b)| delta_e_2000(lab(*a), lab(*b)).unwrap())
        .collect();
    de.sort_by(f64::total_cmp);
    let n = de.len();
    let mean = de.iter().sum::<f64>() / n as f64;
    println!(
        "{preset} {w}x{h}: CIEDE2000 between the 10 nm and 5 nm pictures: mean {mean:.3}, median {:.3}, \
         95th percentile {:.3}, 99th {:.3}, max {:.3}; pixels above 1: {:.1} %",
        de[n / 2],
        de[n * 95 / 100],
        de[n * 99 / 100],
        de[n - 1],
        100.0 * de.iter().filter(|&&d| d > 1.0).count() as f64 / n as f64
    );
}
