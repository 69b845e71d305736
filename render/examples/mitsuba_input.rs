//! glory against Mitsuba 3 in colour, the `fog` preset (`bench/mitsuba/run.sh` runs it).
//!
//! `mitsuba_input input DIR WIDTH HEIGHT FOV_DEG WAVELENGTHS` builds the `fog` droplets' table over
//! the whole sphere (0.1–1° steps to 150°, 0.05° from there, tolerance 0.01) at WAVELENGTHS
//! (`START:STOP:COUNT` or a list), writes glory's Mitsuba export of it (`DIR/media.py`, one
//! `tabphase` medium per wavelength, σt from the scene's visibility), the scene for
//! `render/tests/it/mitsuba_scene.py` (`DIR/input.json`: the sun's disk as 16 directional
//! emitters), and glory's π L/E per wavelength and pixel with its disk sun (`DIR/glory.json`,
//! averaged over 4 × 4 points in each pixel, as Mitsuba's box filter does).
//!
//! `mitsuba_input compose DIR OUT.png` reads those and Mitsuba's `DIR/mitsuba.json`, turns both
//! spectral pictures into colour by glory's pipeline (`colour::ToRgb`: cell-mean CIE 1931 functions,
//! the sunlight at the fog as the white, one exposure for both, from glory's picture), prints per
//! bin of γ (the shadow, then annuli) their luminances, ratio ± 1σ (from the spread of Mitsuba's
//! seeds) and the CIEDE2000 of the bins' mean colours, and ΔE2000 inside the rings
//! (`compare::glory_delta_e`); Mitsuba's own noise in each is the same measure between the halves
//! of its seeds. OUT.png: glory | Mitsuba | per-pixel ΔE2000 between them | the same between the halves of
//! Mitsuba's seeds (its noise); ΔE2000 from black (0) to white (10), each pixel 4 × 4.

use glory_optics::colour::{self as oc, Lab, Rgb};
use glory_render::colour::{ToRgb, exposure_scale, luminance};
use glory_render::compare::{glory_delta_e, rings_gamma_deg};
use glory_render::light::Light;
use glory_render::picture::sphere_angles;
use glory_render::png::{BitDepth, write_png};
use glory_render::scene::Scene;
use glory_render::{Droplets, Image, Pinhole, presets};
use glory_request::{StrOr, TableSpec};
use serde_json::{Value, json};
use std::path::Path;

const SUN_POINTS: usize = 16;
/// Annuli of γ outside the shadow, degrees.
const ANNULI: [(f64, f64); 7] = [
    (0.0, 1.5),
    (1.5, 3.0),
    (3.0, 5.0),
    (5.0, 8.0),
    (8.0, 10.2),
    (10.2, 13.0),
    (13.0, 17.0),
];

fn scene(w: usize, h: usize, fov: f64) -> Scene {
    let mut s = presets::fog();
    s.camera.width = w;
    s.camera.height = h;
    s.camera.fov_deg = fov;
    s
}

fn picture(s: &Scene, d: &Droplets) -> Vec<Vec<f64>> {
    let light = Light::new(s, d).expect("the light");
    let cam = Pinhole::new(s);
    let nw = d.wavelengths_nm.len();
    let mut spectrum = vec![0.0; nw];
    let mut out = vec![Vec::with_capacity(s.camera.width * s.camera.height); nw];
    for y in 0..s.camera.height {
        for x in 0..s.camera.width {
            let mut acc = vec![0.0; nw];
            for k in 0..16 {
                let (a, b) = ((k % 4) as f64, (k / 4) as f64);
                light.spectrum(
                    cam.ray(x as f64 + (a + 0.5) / 4.0, y as f64 + (b + 0.5) / 4.0),
                    &mut spectrum,
                );
                acc.iter_mut()
                    .zip(&spectrum)
                    .for_each(|(o, v)| *o += v / 16.0);
            }
            out.iter_mut().zip(&acc).for_each(|(o, v)| o.push(*v));
        }
    }
    out
}

fn input(dir: &Path, w: usize, h: usize, fov: f64, wavelengths: &str) {
    let mut angles: Vec<f64> = sphere_angles().into_iter().filter(|&a| a < 150.0).collect();
    angles.extend((0..=600).map(|k| 150.0 + 0.05 * k as f64));
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=10,veff=0.01".into()),
        wavelengths_nm: StrOr::Str(wavelengths.into()),
        angles_deg: StrOr::Value(angles),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(0.01),
        precision: None,
    };
    let p = glory_request::prepare(&spec).expect("a valid table");
    let t = glory_request::build(&p, &|_| {}).expect("the table");
    let d = Droplets::from_table(&t).expect("droplets");
    let s = scene(w, h, fov);
    let light = Light::new(&s, &d).expect("the light");
    let n_cm3 = light.beta[0] / (t.cext_um2[0] * 1e-6);
    let e = glory_export::mitsuba::export(
        &t,
        &glory_export::mitsuba::Options {
            number_density_cm3: n_cm3,
            ..Default::default()
        },
    )
    .expect("the export");
    std::fs::create_dir_all(dir).expect("the output folder");
    let media = dir.join("media.py");
    std::fs::write(&media, glory_export::mitsuba::to_python(&e)).expect("media.py");
    for b in &e.bands {
        eprintln!(
            "{} nm: {} tabphase values, error at the table's angles in 1-179° {:.1e}",
            b.wavelength_nm,
            b.values.len(),
            b.error_inside
        );
    }
    let sil = s.observer.silhouette.expect("the fog preset's observer");
    let req = json!({
        "media": media.canonicalize().expect("media.py"),
        "bands": e.bands.iter().map(|b| format!("glory_{}nm", b.wavelength_nm)).collect::<Vec<_>>(),
        "width": w, "height": h, "fov_deg": fov, "spp": 256, "seeds": 4,
        "sun_elevation_deg": s.sun.elevation_deg, "sun_azimuth_deg": s.sun.azimuth_deg,
        "sun_diameter_deg": s.sun.angular_diameter_deg, "sun_points": SUN_POINTS,
        "top_below_eye_m": s.fog.top_below_eye_m, "depth_m": s.fog.depth_m,
        "silhouette": {"width_m": sil.width_m, "height_m": sil.height_m,
                       "centre_below_eye_m": sil.centre_below_eye_m},
    });
    std::fs::write(dir.join("input.json"), req.to_string()).expect("input.json");
    let mut no_body = s.clone();
    no_body.observer.silhouette = None;
    let doc = json!({
        "wavelengths_nm": d.wavelengths_nm, "sun_at_fog": light.sun_at_fog,
        "width": w, "height": h, "fov_deg": fov,
        "glory": picture(&s, &d), "no_shadow": picture(&no_body, &d),
    });
    std::fs::write(dir.join("glory.json"), doc.to_string()).expect("glory.json");
}

fn read(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .expect("JSON")
}

fn lab(c: [f32; 3]) -> Lab {
    let xyz = oc::linear_srgb_to_xyz(Rgb {
        r: c[0] as f64,
        g: c[1] as f64,
        b: c[2] as f64,
    })
    .expect("XYZ");
    oc::xyz_to_lab(xyz, oc::d65_white()).expect("Lab")
}

fn de(a: [f32; 3], b: [f32; 3]) -> f64 {
    oc::delta_e_2000(lab(a), lab(b)).expect("ΔE2000")
}

fn compose(dir: &Path, out: &Path) {
    let g = read(&dir.join("glory.json"));
    let m = read(&dir.join("mitsuba.json"));
    let req = read(&dir.join("input.json"));
    let f = |v: &Value| -> Vec<f64> { serde_json::from_value(v.clone()).expect("numbers") };
    let grid = f(&g["wavelengths_nm"]);
    let (w, h) = (
        g["width"].as_u64().unwrap() as usize,
        g["height"].as_u64().unwrap() as usize,
    );
    let s = scene(w, h, g["fov_deg"].as_f64().unwrap());
    let to_rgb = ToRgb::with_white(&grid, &f(&g["sun_at_fog"]), s.white).expect("colour");
    let glory: Vec<Vec<f64>> = serde_json::from_value(g["glory"].clone()).unwrap();
    let open: Vec<Vec<f64>> = serde_json::from_value(g["no_shadow"].clone()).unwrap();
    let bands: Vec<String> = serde_json::from_value(req["bands"].clone()).unwrap();
    // Mitsuba: [band][seed][pixel].
    let mit: Vec<Vec<Vec<f64>>> = bands
        .iter()
        .map(|b| serde_json::from_value(m["bands"][b].clone()).expect("Mitsuba's band"))
        .collect();
    let seeds = mit[0].len();
    let n = w * h;
    // A spectral picture from a set of seeds, and its colours.
    let mean = |set: &[usize]| -> Vec<Vec<f64>> {
        mit.iter()
            .map(|band| {
                (0..n)
                    .map(|p| set.iter().map(|&k| band[k][p]).sum::<f64>() / set.len() as f64)
                    .collect()
            })
            .collect()
    };
    let rgb = |spec: &[Vec<f64>]| -> Vec<[f64; 3]> {
        (0..n)
            .map(|p| to_rgb.rgb(&spec.iter().map(|b| b[p]).collect::<Vec<_>>()))
            .collect()
    };
    let all: Vec<usize> = (0..seeds).collect();
    let even: Vec<usize> = (0..seeds).step_by(2).collect();
    let odd: Vec<usize> = (1..seeds).step_by(2).collect();
    let g_rgb = rgb(&glory);
    let k = exposure_scale(
        &g_rgb
            .iter()
            .map(|c| c.map(|v| v as f32))
            .collect::<Vec<_>>(),
        s.exposure,
    );
    let image = |c: &[[f64; 3]]| Image {
        width: w,
        height: h,
        pixels: c.iter().map(|p| p.map(|v| (v * k) as f32)).collect(),
        exposure_scale: k,
    };
    let gi = image(&g_rgb);
    let mi_all = image(&rgb(&mean(&all)));
    let mi_even = image(&rgb(&mean(&even)));
    let mi_odd = image(&rgb(&mean(&odd)));
    let per_seed: Vec<Image> = (0..seeds).map(|k| image(&rgb(&mean(&[k])))).collect();

    // Bins: the shadow (darkened by over 20 % in glory's picture at 550 nm or the nearest), annuli.
    let i550 = grid
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 550.0).abs().total_cmp(&(b.1 - 550.0).abs()))
        .unwrap()
        .0;
    let cam = Pinhole::new(&s);
    let anti = s.sun_direction().map(|x| -x);
    let bin: Vec<Option<usize>> = (0..n)
        .map(|p| {
            if glory[i550][p] < 0.8 * open[i550][p] {
                return Some(0);
            }
            let v = cam.ray((p % w) as f64 + 0.5, (p / w) as f64 + 0.5);
            let gamma = (v[0] * anti[0] + v[1] * anti[1] + v[2] * anti[2])
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            ANNULI
                .iter()
                .position(|&(lo, hi)| gamma >= lo && gamma < hi)
                .map(|k| k + 1)
        })
        .collect();
    let bin_mean = |img: &Image, b: usize| -> Option<[f32; 3]> {
        let mut acc = [0.0f64; 3];
        let mut count = 0;
        for (p, c) in img.pixels.iter().enumerate() {
            if bin[p] == Some(b) {
                (0..3).for_each(|i| acc[i] += c[i] as f64);
                count += 1;
            }
        }
        (count > 0).then(|| acc.map(|a| (a / count as f64) as f32))
    };
    println!(
        "{} bands ({}–{} nm), {w}×{h} over {}°, Mitsuba {} ({seeds} seeds × {} spp, sun of {SUN_POINTS} points)",
        grid.len(),
        grid[0],
        grid[grid.len() - 1],
        s.camera.fov_deg,
        m["variant"],
        req["spp"]
    );
    println!(
        "bin          pixels  Y glory  Y Mitsuba  ratio ± 1σ       ΔE2000 of the bin's mean colour (Mitsuba's halves)"
    );
    for b in 0..=ANNULI.len() {
        let count = bin.iter().filter(|x| **x == Some(b)).count();
        let (Some(gc), Some(mc), Some(ec), Some(oc_)) = (
            bin_mean(&gi, b),
            bin_mean(&mi_all, b),
            bin_mean(&mi_even, b),
            bin_mean(&mi_odd, b),
        ) else {
            continue;
        };
        let ys: Vec<f64> = per_seed
            .iter()
            .map(|im| luminance(bin_mean(im, b).unwrap()))
            .collect();
        let ym = luminance(mc);
        let var = ys.iter().map(|y| (y - ym).powi(2)).sum::<f64>() / (seeds - 1).max(1) as f64;
        let sigma = (var / seeds as f64).sqrt();
        let name = if b == 0 {
            "shadow".to_string()
        } else {
            format!("γ {}–{}°", ANNULI[b - 1].0, ANNULI[b - 1].1)
        };
        println!(
            "{name:<12} {count:>6}  {:.4}   {ym:.4}     {:.3} ± {:.3}    {:.2} ({:.2})",
            luminance(gc),
            luminance(gc) / ym,
            sigma / ym,
            de(gc, mc),
            de(ec, oc_)
        );
    }
    let rings = rings_gamma_deg(10.0);
    let (p95, max, px) = glory_delta_e(&gi, &mi_all, &s, rings).expect("ΔE");
    let (np95, nmax, _) = glory_delta_e(&mi_even, &mi_odd, &s, rings).expect("ΔE");
    println!(
        "per pixel inside the rings (γ ≤ {rings:.1}°, {px} pixels): ΔE2000 glory–Mitsuba 95th percentile {p95:.2}, max {max:.2}; \
         Mitsuba's halves {np95:.2}, {nmax:.2}"
    );
    // glory | Mitsuba | ΔE2000 glory–Mitsuba | ΔE2000 between Mitsuba's halves (its noise), 2 white
    // pixels between, each pixel 4 × 4.
    let gap = 2;
    let (tw, scale) = (4 * w + 3 * gap, 4);
    let mut px = vec![[1.0f32; 3]; tw * h];
    let grey = |d: f64| {
        let v = (d / 10.0).min(1.0) as f32;
        [v, v, v]
    };
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (gi.at(x, y), mi_all.at(x, y));
            px[y * tw + x] = a;
            px[y * tw + w + gap + x] = b;
            px[y * tw + 2 * (w + gap) + x] = grey(de(a, b));
            px[y * tw + 3 * (w + gap) + x] = grey(de(mi_even.at(x, y), mi_odd.at(x, y)));
        }
    }
    let big = Image {
        width: tw * scale,
        height: h * scale,
        pixels: (0..h * scale)
            .flat_map(|y| (0..tw * scale).map(move |x| (x, y)))
            .map(|(x, y)| px[(y / scale) * tw + x / scale])
            .collect(),
        exposure_scale: k,
    };
    let file = std::fs::File::create(out).expect("the PNG");
    write_png(
        &big,
        BitDepth::Eight,
        glory_render::colour::Tone::default(),
        std::io::BufWriter::new(file),
    )
    .expect("the PNG");
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let usage = "mitsuba_input input DIR WIDTH HEIGHT FOV_DEG WAVELENGTHS | compose DIR OUT.png";
    match a.first().map(String::as_str) {
        Some("input") if a.len() == 6 => input(
            Path::new(&a[1]),
            a[2].parse().expect(usage),
            a[3].parse().expect(usage),
            a[4].parse().expect(usage),
            &a[5],
        ),
        Some("compose") if a.len() == 3 => compose(Path::new(&a[1]), Path::new(&a[2])),
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
}
