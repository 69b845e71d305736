//! # glory-render: the CPU reference renderer
//!
//! A picture of the glory and the spectre on fog, from a scene and a droplet table. One renderer:
//! the CLI (`glory render`) and the server's PNG route both call it, through [`picture`], which turns
//! the parameters people write into a checked [`Scene`] and the tables it needs.
//!
//! The pieces, each in a file named after it: [`scene`] (what is rendered), [`droplets`] (the
//! table's optical properties), [`disk`] (the sun's disk blur of P11, once per table), [`shadow`]
//! (the observer's silhouette, umbra and penumbra), [`light`] (single scattering in the fog slab in
//! closed form, the multiple-scattering approximation, the reddened sun), [`colour`] (spectrum →
//! linear sRGB, exposure, the white and the tone), [`compare`] (ΔE2000 of two pictures inside the
//! rings), [`png`] (8- and 16-bit sRGB; the file writer behind the `png` feature),
//! `exr` (linear OpenEXR, behind the `exr` feature), [`presets`] (the scenes after the paper's
//! figures, the one table of presets), [`sun_position`] (the sun for a place and a time) and
//! [`picture`] (picture requests: parameters → scene and tables).
//!
//! The structure of the problem that makes it fast: in parallel sunlight the scattering angle is the
//! same at every point of a view ray, so the spectral work is per angle, not per sample. For rays
//! into deep fog away from the shadow, the radiance is `RGB₁(γ)/k + RGB_ms` with `RGB₁` tabulated on
//! the 1-D γ grid of the blurred phase function: a pixel costs one interpolation. Other rays (thin
//! fog, the shadow, the sky) take the per-wavelength path.
//!
//! Architecture invariant: no I/O and no network here except the PNG and OpenEXR writers to a
//! caller's writer; tables come in already computed.

pub mod colour;
pub mod compare;
pub mod disk;
pub mod droplets;
#[cfg(feature = "exr")]
pub mod exr;
pub mod light;
pub mod multiple;
pub mod picture;
pub mod png;
pub mod presets;
pub mod scene;
pub mod shadow;
pub mod sun_position;

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

pub use droplets::Droplets;
pub use scene::Scene;

use light::Light;
use scene::Vec3;

/// A renderer error, for the user: one line.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderError(pub String);

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RenderError {}

impl From<glory_optics::OpticsError> for RenderError {
    fn from(e: glory_optics::OpticsError) -> Self {
        Self(e.to_string())
    }
}

/// A rendered picture: linear sRGB (D65), exposed, unclipped, row-major from the top left.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 3]>,
    /// The factor the exposure applied to radiance relative to the white.
    pub exposure_scale: f64,
}

impl Image {
    /// The pixel at column `x`, row `y`.
    pub fn at(&self, x: usize, y: usize) -> [f32; 3] {
        self.pixels[y * self.width + x]
    }
}

/// The pinhole camera's ray through the centre of pixel (`x`, `y`).
#[derive(Debug, Clone, Copy)]
pub struct Pinhole {
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    half_w: f64,
    half_h: f64,
    width: usize,
    height: usize,
}

fn normalise(v: Vec3) -> Vec3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / n)
}

impl Pinhole {
    /// For a scene's camera.
    pub fn new(scene: &Scene) -> Self {
        let f = scene.view_direction();
        let r = if f[0].abs() + f[1].abs() < 1e-12 {
            [1.0, 0.0, 0.0]
        } else {
            normalise([f[1], -f[0], 0.0])
        };
        let u = [
            r[1] * f[2] - r[2] * f[1],
            r[2] * f[0] - r[0] * f[2],
            r[0] * f[1] - r[1] * f[0],
        ];
        let c = &scene.camera;
        let half_w = (c.fov_deg.to_radians() / 2.0).tan();
        Self {
            forward: f,
            right: r,
            up: u,
            half_w,
            half_h: half_w * c.height as f64 / c.width as f64,
            width: c.width,
            height: c.height,
        }
    }

    /// Unit direction through image point (`px`, `py`) in pixel units (0..width, 0..height; the
    /// centre of pixel (x, y) is (x + ½, y + ½)).
    pub fn ray(&self, px: f64, py: f64) -> Vec3 {
        let x = (2.0 * px / self.width as f64 - 1.0) * self.half_w;
        let y = (1.0 - 2.0 * py / self.height as f64) * self.half_h;
        normalise([
            self.forward[0] + x * self.right[0] + y * self.up[0],
            self.forward[1] + x * self.right[1] + y * self.up[1],
            self.forward[2] + x * self.right[2] + y * self.up[2],
        ])
    }

    /// Focal length in pixels (the angle of a point at radius r px from the centre is atan(r/f)).
    pub fn focal_px(&self) -> f64 {
        self.width as f64 / (2.0 * self.half_w)
    }
}

/// Everything computed once per scene and table, before the pixels: the blurred phase function, the
/// spectra and the per-angle colours.
#[derive(Debug, Clone)]
pub struct PreparedScene {
    pub light: Light,
    pub to_rgb: colour::ToRgb,
    /// Linear RGB of single scattering with k = 1, on the γ grid of `light.phase`.
    rgb_single: Vec<[f64; 3]>,
    /// Linear RGB of the multiply scattered light on the grid of `light.multiple`.
    rgb_multiple: Vec<[f64; 3]>,
    /// The camera's polariser, when it has one.
    polariser: Option<Box<Polariser>>,
    /// The fog's second region: its boundary's normal and offset, and its own preparation.
    second: Option<(Vec3, f64, Box<PreparedScene>)>,
}

/// A linear polariser on the camera, and what single scattering needs to pass through it.
///
/// Single scattering of sunlight by spheres is partially polarised: with `I = P11` and the degree
/// of linear polarisation `DoLP = −P12/P11` (positive: perpendicular to the scattering plane,
/// format/SPEC.md), a polariser whose axis makes the angle α with the scattering plane passes
/// `½ I [1 − DoLP cos 2α]` (Bohren & Huffman 1983, §2.11 and §4.4: `S11 ± S12` behind a polariser
/// parallel or perpendicular to the plane). In the picture a pixel's scattering plane is the great
/// circle through it and the antisolar point, which the pinhole (gnomonic) projection draws as the
/// straight line through the pixel and the antisolar point's image; so α = φ − ψ, with φ the
/// direction of that line at the pixel and ψ the polariser's axis, both in the picture: the glory's
/// azimuthal pattern `½ P11 [1 − DoLP cos 2(φ − ψ)]`. Crossed polarisers (ψ, ψ + 90°) add up to the
/// unpolarised picture. The multiply scattered light and the sky are taken as unpolarised (½ of
/// them passes).
#[derive(Debug, Clone)]
struct Polariser {
    /// The camera's forward, right and up.
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// cos 2ψ, sin 2ψ.
    cos_2psi: f64,
    sin_2psi: f64,
    /// The antisolar direction.
    antisolar: Vec3,
    /// Q̄ (`disk::BlurredPhase::polarised`) on the γ grid of `light.phase`.
    q: disk::BlurredPhase,
    /// Linear RGB of `ϖ/4 · Q̄` with k = 1, on that grid.
    rgb_q: Vec<[f64; 3]>,
    /// The same scene's light with single scattering alone (the general path's polarised part).
    single: Light,
}

impl Polariser {
    /// cos 2(φ − ψ) for the unit view ray `v`: φ the direction in the picture of the ray's
    /// scattering plane (the image of the antisolar direction's part perpendicular to `v`); 0 at the
    /// antisolar point itself (where DoLP is 0).
    fn cos_2alpha(&self, v: Vec3) -> f64 {
        let dot = |a: Vec3, b: Vec3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let a = self.antisolar;
        let av = dot(a, v);
        let e = [a[0] - av * v[0], a[1] - av * v[1], a[2] - av * v[2]];
        if dot(e, e) <= 1e-24 {
            return 0.0;
        }
        // The image of a direction e at v: the derivative of v/(v·f), ∝ e − v (e·f)/(v·f).
        let vf = dot(v, self.forward);
        let t = dot(e, self.forward) / vf;
        let d = [e[0] - t * v[0], e[1] - t * v[1], e[2] - t * v[2]];
        let (x, y) = (dot(d, self.right), dot(d, self.up));
        let n = x * x + y * y;
        if n <= 1e-24 {
            return 0.0;
        }
        ((x * x - y * y) * self.cos_2psi + 2.0 * x * y * self.sin_2psi) / n
    }
}

impl PreparedScene {
    /// Prepare a scene with its droplets (a scene with a second region needs [`PreparedScene::regions`]).
    pub fn new(scene: &Scene, d: &Droplets) -> Result<Self, RenderError> {
        Self::regions(scene, d, None)
    }

    /// Prepare a scene with the droplets of its first region and, when the fog has a second region,
    /// of that one (on the same wavelength grid).
    pub fn regions(
        scene: &Scene,
        d: &Droplets,
        second: Option<&Droplets>,
    ) -> Result<Self, RenderError> {
        let mut p = Self::one(scene, d, scene.fog.density)?;
        match (&scene.fog.second, second) {
            (None, None) => {}
            (Some(r), Some(d2)) => {
                if d2.wavelengths_nm != d.wavelengths_nm {
                    return Err(RenderError(
                        "the two regions' tables must share one wavelength grid".into(),
                    ));
                }
                let q = Self::one(scene, d2, r.density)?;
                p.second = Some((r.normal(), r.offset_m, Box::new(q)));
            }
            (Some(_), None) => {
                return Err(RenderError(
                    "the scene's fog has two regions; give the second region's droplets too".into(),
                ));
            }
            (None, Some(_)) => {
                return Err(RenderError(
                    "droplets for a second region, but the scene's fog has one region".into(),
                ));
            }
        }
        Ok(p)
    }

    fn one(scene: &Scene, d: &Droplets, density: scene::Density) -> Result<Self, RenderError> {
        let light = Light::with_density(scene, d, density)?;
        let to_rgb =
            colour::ToRgb::with_white(&light.wavelengths_nm, &light.sun_at_fog, scene.white)?;
        let per_angle = |values: &[f64], n: usize| -> Vec<[f64; 3]> {
            let mut spec = vec![0.0; light.wavelengths_nm.len()];
            (0..n)
                .map(|k| {
                    for (i, s) in spec.iter_mut().enumerate() {
                        *s = light.amp[i] * values[i * n + k];
                    }
                    to_rgb.rgb(&spec)
                })
                .collect()
        };
        let rgb_single = per_angle(&light.phase.values, light.phase.n);
        let ms = &light.multiple;
        let mut spec = vec![0.0; light.wavelengths_nm.len()];
        let rgb_multiple = (0..ms.n_elevation * ms.n_azimuth)
            .map(|c| {
                for (i, s) in spec.iter_mut().enumerate() {
                    *s = ms.grid(i)[c];
                }
                to_rgb.rgb(&spec)
            })
            .collect();
        let polariser = match scene.camera.polariser_deg {
            None => None,
            Some(psi) => {
                let ph = &light.phase;
                let gamma_max = ph.step_deg * (ph.n - 2) as f64;
                let q = disk::BlurredPhase::polarised(
                    d,
                    scene.sun.angular_diameter_deg,
                    gamma_max,
                    ph.step_deg,
                )?;
                let rgb_q = per_angle(&q.values, q.n);
                let mut alone = scene.clone();
                alone.multiple_scattering = scene::MultipleScattering::Off;
                let single = Light::with_density(&alone, d, density)?;
                let cam = Pinhole::new(scene);
                let two_psi = 2.0 * psi.to_radians();
                Some(Box::new(Polariser {
                    forward: cam.forward,
                    right: cam.right,
                    up: cam.up,
                    cos_2psi: two_psi.cos(),
                    sin_2psi: two_psi.sin(),
                    antisolar: scene.sun_direction().map(|x| -x),
                    q,
                    rgb_q,
                    single,
                }))
            }
        };
        Ok(Self {
            light,
            to_rgb,
            rgb_single,
            rgb_multiple,
            polariser,
            second: None,
        })
    }

    /// π L/E per wavelength for the unit view ray `v`, through the camera's polariser when it has
    /// one, into `out`; `scratch` holds one spectrum (used only with a polariser).
    pub fn spectrum(&self, v: Vec3, out: &mut [f64], scratch: &mut [f64]) {
        let ray = self.light.ray(v);
        if let (Some((b, offset, q)), light::Ray::Fog { t0, .. }) = (&self.second, &ray) {
            let entry = v.map(|x| x * t0);
            if entry[0] * b[0] + entry[1] * b[1] > *offset {
                return q.spectrum(v, out, scratch);
            }
        }
        self.light.spectrum(v, out);
        let Some(pol) = &self.polariser else {
            return;
        };
        let light::Ray::Fog { gamma_deg, .. } = ray else {
            // The sky, taken as unpolarised.
            out.iter_mut().for_each(|o| *o *= 0.5);
            return;
        };
        // The singly scattered part, and its polarised part Q̄/P̄ of it.
        pol.single.spectrum(v, scratch);
        let c2a = pol.cos_2alpha(v);
        for (i, (o, s)) in out.iter_mut().zip(scratch.iter()).enumerate() {
            let p = self.light.phase.at(i, gamma_deg);
            let q = pol.q.at(i, gamma_deg);
            let polarised = if p > 0.0 { s * q / p } else { 0.0 };
            *o = 0.5 * *o - 0.5 * c2a * polarised;
        }
    }

    /// Linear RGB relative to the white (before exposure) for the unit view ray `v`; `scratch` holds
    /// two spectra (one without a polariser).
    pub fn pixel(&self, v: Vec3, scratch: &mut [f64]) -> [f64; 3] {
        let ray = self.light.ray(v);
        if let (Some((b, offset, q)), light::Ray::Fog { t0, .. }) = (&self.second, &ray) {
            // The region where the ray enters the fog.
            let entry = v.map(|x| x * t0);
            if entry[0] * b[0] + entry[1] * b[1] > *offset {
                return q.pixel(v, scratch);
            }
        }
        if let light::Ray::Fog {
            gamma_deg,
            k,
            mu_v,
            phi_deg,
            ..
        } = ray
        {
            if self.light.is_simple(v, &ray) {
                let (i, w) = self.light.phase.locate(gamma_deg);
                let (a, b) = (self.rgb_single[i], self.rgb_single[i + 1]);
                let m = self
                    .light
                    .multiple
                    .interpolate_rgb(&self.rgb_multiple, mu_v, phi_deg);
                let total = [0, 1, 2].map(|c| (a[c] + w * (b[c] - a[c])) / k + m[c]);
                let Some(pol) = &self.polariser else {
                    return total;
                };
                let (qa, qb) = (pol.rgb_q[i], pol.rgb_q[i + 1]);
                let c2a = pol.cos_2alpha(v);
                return [0, 1, 2]
                    .map(|c| 0.5 * total[c] - 0.5 * c2a * (qa[c] + w * (qb[c] - qa[c])) / k);
            }
        }
        let nw = self.light.wavelengths_nm.len();
        if self.polariser.is_some() {
            let mut own;
            let (out, rest) = if scratch.len() >= 2 * nw {
                scratch.split_at_mut(nw)
            } else {
                own = vec![0.0; 2 * nw];
                own.split_at_mut(nw)
            };
            self.spectrum(v, out, rest);
            return self.to_rgb.rgb(out);
        }
        self.light.spectrum(v, &mut scratch[..nw]);
        self.to_rgb.rgb(&scratch[..nw])
    }
}

/// Render a scene with its droplets; `progress` is called with the fraction done (0 to 1) as rows
/// complete.
pub fn render(
    scene: &Scene,
    droplets: &Droplets,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Image, RenderError> {
    render_regions(scene, droplets, None, progress)
}

/// Render a scene whose fog may have a second region, with that region's droplets.
pub fn render_regions(
    scene: &Scene,
    droplets: &Droplets,
    second: Option<&Droplets>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Image, RenderError> {
    let prepared = PreparedScene::regions(scene, droplets, second)?;
    Ok(render_prepared(scene, &prepared, progress))
}

/// Render with a [`PreparedScene`] scene (reuse it for several exposures or to time the pixels alone).
pub fn render_prepared(
    scene: &Scene,
    prepared: &PreparedScene,
    progress: &(dyn Fn(f64) + Sync),
) -> Image {
    let cam = Pinhole::new(scene);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let nw = prepared.light.wavelengths_nm.len();
    let mut pixels = vec![[0.0f32; 3]; w * h];
    let done = AtomicUsize::new(0);
    pixels.par_chunks_mut(w).enumerate().for_each_init(
        || vec![0.0; 2 * nw],
        |scratch, (y, row)| {
            for (x, p) in row.iter_mut().enumerate() {
                let v = cam.ray(x as f64 + 0.5, y as f64 + 0.5);
                *p = prepared.pixel(v, scratch).map(|c| c as f32);
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if n % 16 == 0 || n == h {
                progress(n as f64 / h as f64);
            }
        },
    );
    let s = colour::exposure_scale(&pixels, scene.exposure);
    for p in &mut pixels {
        *p = p.map(|c| (c as f64 * s) as f32);
    }
    Image {
        width: w,
        height: h,
        pixels,
        exposure_scale: s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_image_centre_looks_at_the_antisolar_point() {
        let s = crate::presets::fog();
        let cam = Pinhole::new(&s);
        let v = cam.ray(s.camera.width as f64 / 2.0, s.camera.height as f64 / 2.0);
        let sun = s.sun_direction();
        let c = v[0] * sun[0] + v[1] * sun[1] + v[2] * sun[2];
        assert!((c + 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_fast_path_agrees_with_the_per_wavelength_path() {
        let angles: Vec<f64> = (0..=300).map(|k| 150.0 + 0.1 * k as f64).collect();
        let mut d = Droplets::constant(&[450.0, 550.0, 650.0], &angles, 1.0, 300.0, 0.85);
        for (j, p) in d.p11.iter_mut().enumerate() {
            *p = 1.0 + 0.5 * ((j % 301) as f64 * 0.37).sin() + 0.1 * (j / 301) as f64;
        }
        let mut s = crate::presets::fog();
        s.observer.silhouette = None;
        s.fog.depth_m = f64::INFINITY;
        let p = PreparedScene::new(&s, &d).unwrap();
        let cam = Pinhole::new(&s);
        let mut scratch = vec![0.0; 3];
        for (x, y) in [(10.0, 300.0), (320.0, 240.0), (600.0, 470.0)] {
            let v = cam.ray(x, y);
            assert!(p.light.is_simple(v, &p.light.ray(v)));
            let fast = p.pixel(v, &mut scratch);
            p.light.spectrum(v, &mut scratch);
            let slow = p.to_rgb.rgb(&scratch);
            for c in 0..3 {
                assert!(
                    (fast[c] - slow[c]).abs() < 1e-9 * slow[c].abs().max(1.0),
                    "{fast:?} {slow:?}"
                );
            }
        }
    }
}
