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
//! linear sRGB, exposure), [`png`] (8- and 16-bit sRGB; the file writer behind the `png` feature),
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
    /// The fog's second region: its boundary's normal and offset, and its own preparation.
    second: Option<(Vec3, f64, Box<PreparedScene>)>,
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
        let to_rgb = colour::ToRgb::new(&light.wavelengths_nm, &light.sun_at_fog)?;
        let nw = light.wavelengths_nm.len();
        let ph = &light.phase;
        let mut spec = vec![0.0; nw];
        let rgb_single = (0..ph.n)
            .map(|k| {
                for (i, s) in spec.iter_mut().enumerate() {
                    *s = light.amp[i] * ph.values[i * ph.n + k];
                }
                to_rgb.rgb(&spec)
            })
            .collect();
        let ms = &light.multiple;
        let rgb_multiple = (0..ms.n_elevation * ms.n_azimuth)
            .map(|c| {
                for (i, s) in spec.iter_mut().enumerate() {
                    *s = ms.grid(i)[c];
                }
                to_rgb.rgb(&spec)
            })
            .collect();
        Ok(Self {
            light,
            to_rgb,
            rgb_single,
            rgb_multiple,
            second: None,
        })
    }

    /// Linear RGB relative to the white (before exposure) for the unit view ray `v`; `scratch` holds
    /// one spectrum.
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
                return [0, 1, 2].map(|c| (a[c] + w * (b[c] - a[c])) / k + m[c]);
            }
        }
        self.light.spectrum(v, scratch);
        self.to_rgb.rgb(scratch)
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
        || vec![0.0; nw],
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
