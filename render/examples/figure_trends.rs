//! The numbers docs/gallery.md quotes beside Fig. 7 and Fig. 8: for each of their presets, with the
//! adding–doubling multiple scattering and with the older two-stream fill, the ring contrast
//! ((max − min)/mean of the azimuthally averaged luminance 0.6–5° from the antisolar point, the
//! shadow left out) and the fog's luminance 15° from the antisolar point relative to the white
//! (mostly multiply scattered light).
//!
//! `cargo run --release -p glory-render --example figure_trends`

use glory_render::picture::{PictureSpec, plan, render_image};
use glory_render::scene::{Exposure, MultipleScattering};

fn lum(c: [f32; 3]) -> f64 {
    let l = glory_render::colour::LUMA;
    l[0] * c[0] as f64 + l[1] * c[1] as f64 + l[2] * c[2] as f64
}

fn main() {
    let build = |t: &glory_request::TableSpec| {
        let prepared = glory_request::prepare(t).expect("a valid table");
        glory_request::build(&prepared, &|_| {}).expect("the table")
    };
    println!("preset      fill        ring contrast  fill (γ = 15°)   sun elevation");
    for preset in [
        "fog-dense",
        "fog-medium",
        "fog-thin",
        "emei-3pm",
        "emei-4pm",
        "emei-5pm",
    ] {
        let fov = 34.0;
        let spec = PictureSpec {
            preset: Some(preset.into()),
            width: Some(200),
            height: Some(200),
            fov_deg: Some(fov),
            ..Default::default()
        };
        let mut p = plan(&spec).expect("a valid request");
        p.scene.observer.silhouette = None;
        p.scene.exposure = Exposure::Fixed(1.0);
        let all: Vec<glory_format::Table> = p.tables().into_iter().map(build).collect();
        let refs: Vec<&glory_format::Table> = all.iter().collect();
        for fill in [
            MultipleScattering::AddingDoubling,
            MultipleScattering::TwoStream,
        ] {
            p.scene.multiple_scattering = fill;
            let img = render_image(&p, &refs, &|_| {}).expect("the picture");
            let f = img.width as f64 / 2.0 / (fov.to_radians() / 2.0).tan();
            let (cx, cy) = (img.width as f64 / 2.0, img.height as f64 / 2.0);
            let mut sum = vec![0.0; 200];
            let mut n = vec![0usize; 200];
            for y in 0..img.height {
                for x in 0..img.width {
                    let r = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                    let b = ((r / f).atan().to_degrees() / 0.1) as usize;
                    if b < 200 {
                        sum[b] += lum(img.at(x, y));
                        n[b] += 1;
                    }
                }
            }
            let prof: Vec<f64> = (6..50).map(|b| sum[b] / n[b].max(1) as f64).collect();
            let max = prof.iter().cloned().fold(0.0, f64::max);
            let min = prof.iter().cloned().fold(f64::INFINITY, f64::min);
            let mean = prof.iter().sum::<f64>() / prof.len() as f64;
            let at15 = (148..152).map(|b| sum[b]).sum::<f64>()
                / (148..152).map(|b| n[b]).sum::<usize>().max(1) as f64;
            println!(
                "{preset:<11} {:<11} {:>13.3} {:>15.3} {:>14.2}°",
                format!("{fill:?}"),
                (max - min) / mean,
                at15,
                p.scene.sun.elevation_deg
            );
        }
    }
}
