//! Light: the radiance reaching the eye along one view ray, per wavelength, relative to the white
//! (the sun's irradiance at the fog's top, so that a perfect white diffuser facing the sun has 1).
//!
//! ## Single scattering (exact for the model)
//! The eye is at distance `h` from the fog's plane top along its upward normal `n̂` (`n̂ = ẑ` for a
//! flat top; a tilted top just turns the slab); a view ray `v̂` going in at `μ_v = −v̂·n̂` enters the fog
//! after `t₀ = h/μ_v` and stays in it for `L = D/μ_v`. A point `s` metres into the fog is `s μ_v`
//! below the top, so the sunlight reaching it has crossed `s μ_v/μ_s` of fog (`μ_s = ŝ·n̂`, the sine
//! of the sun's elevation above the top): the optical path in and out is `β s k` with
//! `k = 1 + μ_v/μ_s`. In parallel
//! sunlight the scattering angle θ between `ŝ` and `−v̂` is the same at every point of the ray, so
//! P11(λ, θ) is looked up once per ray and the Beer–Lambert integral has a closed form
//! (the single-scattering reflection of a homogeneous slab, as in Chandrasekhar 1960, *Radiative
//! Transfer*, ch. I; section not checked here):
//!
//! `π L₁(λ)/E(λ) = ϖ P̄(λ, γ)/4 · β ∫₀ᴸ exp(−β k s) (1 − f(s)) ds`
//!
//! `= ϖ P̄/4 · [(1 − exp(−β L k))/k − β ∫ f(s) exp(−β k s) ds]`,
//!
//! with P̄ the disk-blurred phase function (`disk.rs`) and `f(s)` the fraction of the sun hidden by
//! the observer's silhouette (`shadow.rs`), integrated numerically only on rays that pass near the
//! shadow ([`SHADOW_STEPS`] midpoints over the first 12 optical depths of the path).
//!
//! ## The forward peak (with adding–doubling)
//! A cloud droplet scatters about half its light within a few degrees of forward. That light goes on
//! with the sun's beam, and its backscattering makes a second glory on top of the first. As in
//! Nakajima & Tanaka's TMS correction (JQSRT 40, 51, 1988, eq. 13; DISORT's intensity correction),
//! the share `f` of the phase function that δ-M takes as unscattered (`multiple.rs`) travels with
//! the beam: the formula above is used with `β (1 − ϖf)` for `β` and `ϖ/(1 − ϖf)` for `ϖ` (but for
//! the shadow's term, below), which is the exact first order for an optically thin slab and the
//! first order plus that second glory in a deep one (there `1/(1 − ϖf)` times the first order
//! alone: 1.8 for the `fog` preset's drops, f = χ₁₆ ≈ 0.46). Its rings are the table's, not blurred
//! by the forward peak's width (1–3° for fog drops): an approximation that makes the second glory's
//! rings too sharp, so the ring contrasts of docs/gallery.md are upper bounds. With
//! `MultipleScattering::Off` or `TwoStream`, `f = 0`: the first order alone.
//!
//! ## Multiple scattering
//! The orders above the first, `π L_ms/E (λ, μ_v, φ)`, come from an adding–doubling solution of the
//! same plane-parallel slab per wavelength (`multiple.rs`: the table's phase function as Legendre
//! moments, δ-M scaled, less the solution's own first order as in Nakajima & Tanaka's TMS method),
//! so they depend on the sun's angle μ_s, the view's μ_v and the relative azimuth φ, and the slab's
//! reflected flux is conserved. They are tabulated once per scene on a grid of the view's elevation
//! below the fog's top ([`MS_ELEVATION_STEP_DEG`]) and of φ ([`MS_AZIMUTH_STEP_DEG`]) and
//! interpolated per pixel. Checked against CDISORT per wavelength (`render/tests/it/multiple_vs_disort.rs`).
//!
//! ## The shadow
//! The shadow takes the first order alone: the formula's `f(s)` term is the exact first order's
//! (`β`, `ϖ/4`), and neither the forward peak's second glory nor the rest of the multiply scattered
//! light is shadowed. The silhouette's shadow is a column of fog about as wide as the observer
//! (0.5 m) where the mean free path is 30–100 m: the diffuse light inside it comes from every side,
//! and even the light diffracted forward by 1–2° reaches a point of the column from fog outside it
//! within ~10 m. A backward Monte Carlo along the antisolar ray of the `fog` preset, every order
//! shadowed (`bench/shadow/shadow_mc.py`, a point sun, whose umbra never ends: the strongest case),
//! finds the shadow takes 0.080 of π L/E = 0.263 from the first order and 0.009 more from all
//! the others (5 % of theirs); shadowing the forward peak's share with the beam would have taken
//! 0.147. So the renderer's shadow is about 10 % too shallow at its centre, and right elsewhere. The older `TwoStream` fill (a Lambertian term `μ_s ϖ (R − R₁)` from the
//! diffuse-incidence two-stream albedo `R = (1−g)τ/(2+(1−g)τ)`, Bohren 1987) is kept to compare with:
//! it does not depend on μ_s and is about half the true fill at a low sun.
//!
//! ## The air
//! The sun is reddened on its way down (`scene.rs`, [`sun_at_fog`]). Above the horizon the sky is a
//! placeholder: optically thin Rayleigh single scattering of the sunlight, `E P_R(θ)/(4π) (1 −
//! e^(−τ_R m_v))` with `m_v` the Kasten–Young air mass of the view direction.

use glory_optics::solar::SolarSpectrum;

use super::RenderError;
use super::disk::BlurredPhase;
use super::droplets::Droplets;
use super::multiple::{self, Slab};
use super::scene::{Density, MultipleScattering, Scene, SunSpectrum, Vec3};
use super::shadow::Shadow;

/// Midpoints along the shadowed part of a ray.
pub const SHADOW_STEPS: usize = 128;
/// Optical depths of the path searched for the shadow.
const SHADOW_OPTICAL_DEPTH: f64 = 12.0;
/// Step of the multiple-scattering grid in the view's elevation below the fog's top, degrees.
pub const MS_ELEVATION_STEP_DEG: f64 = 3.0;
/// How many of the table's wavelengths the multiple scattering is solved at (spread evenly,
/// interpolated linearly in between: 50 nm apart on 380–780 nm).
pub const MS_WAVELENGTHS: usize = 9;
/// Step of the multiple-scattering grid in relative azimuth, degrees.
pub const MS_AZIMUTH_STEP_DEG: f64 = 5.0;
/// Koschmieder's constant ln(1/0.02).
pub const KOSCHMIEDER: f64 = 3.912;

/// Kasten & Young (1989) relative optical air mass at elevation `e` degrees (valid to the horizon).
pub fn air_mass(elevation_deg: f64) -> f64 {
    let e = elevation_deg.max(0.0);
    1.0 / (e.to_radians().sin() + 0.50572 * (e + 6.07995).powf(-1.6364))
}

/// Rayleigh optical depth above `altitude_m` at `wavelength_nm` (Bodhaine et al. 1999 at sea level,
/// scaled by the molecular scale height).
fn rayleigh_depth(wavelength_nm: f64, altitude_m: f64) -> Result<f64, RenderError> {
    let atm = glory_optics::rayleigh::MolecularAtmosphere::default();
    let tau0 = atm.vertical_optical_depth(wavelength_nm)?;
    Ok(tau0 * (-altitude_m / 1000.0 / glory_optics::rayleigh::MOLECULAR_SCALE_HEIGHT_KM).exp())
}

/// The sun's spectral irradiance at the fog's top, W m⁻² nm⁻¹ (arbitrary units for a flat sun):
/// above the atmosphere (its mean over each wavelength's grid cell) times `exp(−m (τ_R + τ_A))`.
pub fn sun_at_fog(scene: &Scene, wavelengths_nm: &[f64]) -> Result<Vec<f64>, RenderError> {
    let top = match &scene.sun.spectrum {
        SunSpectrum::Solar(s) => s.cell_means(wavelengths_nm)?,
        SunSpectrum::Flat => vec![1.0; wavelengths_nm.len()],
    };
    let a = &scene.atmosphere;
    if !a.enabled {
        return Ok(top);
    }
    let m = air_mass(scene.sun.elevation_deg);
    let z = scene.observer.altitude_m;
    let tau_a = aerosol_depth(&a.aerosols, wavelengths_nm, z / 1000.0)?;
    wavelengths_nm
        .iter()
        .zip(top)
        .zip(tau_a)
        .map(|((&l, e), tau_a)| Ok(e * (-m * (rayleigh_depth(l, z)? + tau_a)).exp()))
        .collect()
}

/// The aerosol optical depth above `altitude_km` (optics' `aerosol::optical_depth_above`), with
/// each species' mean extinction at each wavelength computed once per process: the Mie averages
/// cost ~10 ms, a picture from cached tables ~150 ms.
fn aerosol_depth(
    layers: &[glory_optics::aerosol::AerosolLayer],
    wavelengths_nm: &[f64],
    altitude_km: f64,
) -> Result<Vec<f64>, RenderError> {
    use glory_optics::aerosol::{EXTINCTION_NODES, mean_extinction_um2, optical_depth_above_with};
    use glory_optics::species::Species;
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static MEMO: OnceLock<Mutex<HashMap<(Species, u64), f64>>> = OnceLock::new();
    let memo = MEMO.get_or_init(Default::default);
    let known = |s: Species, l: f64| memo.lock().ok()?.get(&(s, l.to_bits())).copied();
    Ok(optical_depth_above_with(
        layers,
        wavelengths_nm,
        altitude_km,
        |s, l| match known(s, l) {
            Some(c) => Ok(c),
            None => {
                let c = mean_extinction_um2(s, &[l], EXTINCTION_NODES)?[0];
                if let Ok(mut m) = memo.lock() {
                    m.insert((s, l.to_bits()), c);
                }
                Ok(c)
            }
        },
    )?)
}

/// What one view ray meets.
#[derive(Debug, Clone, Copy)]
pub enum Ray {
    /// Goes up: the sky. `cos_theta` = (−ŝ)·(−v̂) = ŝ·v̂, the cosine of the scattering angle of
    /// sunlight (travelling along −ŝ) into the ray towards the eye (along −v̂).
    Sky { cos_theta: f64, elevation_deg: f64 },
    /// Goes down into the fog.
    Fog {
        /// γ = 180° − θ, degrees: the angle between v̂ and the antisolar direction.
        gamma_deg: f64,
        /// k = 1 + μ_v/μ_s.
        k: f64,
        /// Distance to the fog's top, m.
        t0: f64,
        /// Path length inside the fog, m (may be infinite).
        length: f64,
        /// μ_v = −v̂·n̂, the cosine of the light's direction to the eye from the fog's normal.
        mu_v: f64,
        /// Relative azimuth of the light towards the eye from the sun's beam, degrees (0: away
        /// from the sun, 180: back towards it), in the fog's plane.
        phi_deg: f64,
    },
}

/// The multiply scattered light, π L_ms/E, per wavelength on a grid of the view's elevation below
/// the fog's top (`k · MS_ELEVATION_STEP_DEG`) and the relative azimuth (`j · MS_AZIMUTH_STEP_DEG`).
#[derive(Debug, Clone, PartialEq)]
pub struct MultipleField {
    /// Elevation nodes.
    pub n_elevation: usize,
    /// Azimuth nodes.
    pub n_azimuth: usize,
    /// Values, `[wavelength][elevation][azimuth]`.
    pub values: Vec<f64>,
    /// Reflected flux over incident flux per wavelength (all orders, the δ-M solution).
    pub flux: Vec<f64>,
}

impl MultipleField {
    fn locate(&self, mu_v: f64, phi_deg: f64) -> (usize, f64, usize, f64) {
        let e = mu_v.clamp(0.0, 1.0).asin().to_degrees() / MS_ELEVATION_STEP_DEG;
        let k = (e as usize).min(self.n_elevation - 2);
        let p = (phi_deg.clamp(0.0, 180.0)) / MS_AZIMUTH_STEP_DEG;
        let j = (p as usize).min(self.n_azimuth - 2);
        (k, (e - k as f64).min(1.0), j, (p - j as f64).min(1.0))
    }

    /// The four grid cells around (μ_v, φ) and their bilinear weights.
    pub fn corners(&self, mu_v: f64, phi_deg: f64) -> [(usize, f64); 4] {
        let (k, we, j, wp) = self.locate(mu_v, phi_deg);
        let na = self.n_azimuth;
        [
            (k * na + j, (1.0 - we) * (1.0 - wp)),
            (k * na + j + 1, (1.0 - we) * wp),
            ((k + 1) * na + j, we * (1.0 - wp)),
            ((k + 1) * na + j + 1, we * wp),
        ]
    }

    /// Bilinear interpolation of a grid of RGB values.
    pub fn interpolate_rgb(&self, g: &[[f64; 3]], mu_v: f64, phi_deg: f64) -> [f64; 3] {
        let mut o = [0.0; 3];
        for (c, w) in self.corners(mu_v, phi_deg) {
            for (x, y) in o.iter_mut().zip(g[c]) {
                *x += w * y;
            }
        }
        o
    }

    /// π L_ms/E at wavelength index `i`.
    pub fn at(&self, i: usize, mu_v: f64, phi_deg: f64) -> f64 {
        let g = self.grid(i);
        self.corners(mu_v, phi_deg)
            .iter()
            .map(|&(c, w)| w * g[c])
            .sum()
    }

    /// The grid of wavelength index `i`.
    pub fn grid(&self, i: usize) -> &[f64] {
        let n = self.n_elevation * self.n_azimuth;
        &self.values[i * n..(i + 1) * n]
    }

    /// The multiply scattered light of `scene`'s slab per wavelength.
    fn new(
        scene: &Scene,
        d: &Droplets,
        moments: &[Vec<f64>],
        beta: &[f64],
        depth: f64,
        mu_s: f64,
    ) -> Result<Self, RenderError> {
        use rayon::prelude::*;
        let n_elevation = (90.0 / MS_ELEVATION_STEP_DEG).round() as usize + 1;
        let n_azimuth = (180.0 / MS_AZIMUTH_STEP_DEG).round() as usize + 1;
        let nw = d.wavelengths_nm.len();
        let cells = n_elevation * n_azimuth;
        let view_mu: Vec<f64> = (0..n_elevation)
            .map(|k| {
                (k as f64 * MS_ELEVATION_STEP_DEG)
                    .max(0.25)
                    .to_radians()
                    .sin()
            })
            .collect();
        match scene.multiple_scattering {
            MultipleScattering::Off => Ok(Self {
                n_elevation,
                n_azimuth,
                values: vec![0.0; nw * cells],
                flux: vec![0.0; nw],
            }),
            MultipleScattering::TwoStream => {
                let mut values = Vec::with_capacity(nw * cells);
                let mut flux = Vec::with_capacity(nw);
                for ((g, b_ext), ssa) in d.g.iter().zip(beta).zip(&d.ssa) {
                    let b = (1.0 - g) / 2.0;
                    let tau = b_ext * depth;
                    let (r, r1) = if tau.is_finite() {
                        (
                            2.0 * b * tau / (2.0 + 2.0 * b * tau),
                            b * (1.0 - (-tau).exp()),
                        )
                    } else {
                        (1.0, b)
                    };
                    values.extend(std::iter::repeat_n(mu_s * ssa * (r - r1).max(0.0), cells));
                    flux.push(ssa * r);
                }
                Ok(Self {
                    n_elevation,
                    n_azimuth,
                    values,
                    flux,
                })
            }
            MultipleScattering::AddingDoubling => {
                // Only the elevations the camera sees (with a node's margin), and only at
                // MS_WAVELENGTHS of the table's wavelengths, interpolated linearly in between:
                // the multiply scattered light changes slowly with both.
                let (lo, hi) = view_elevations(scene);
                let k_lo = ((lo / MS_ELEVATION_STEP_DEG).floor() as usize).saturating_sub(1);
                let k_hi = ((hi / MS_ELEVATION_STEP_DEG).ceil() as usize + 1).min(n_elevation - 1);
                let rows = &view_mu[k_lo..=k_hi];
                let nodes: Vec<usize> = if nw <= MS_WAVELENGTHS {
                    (0..nw).collect()
                } else {
                    let mut v: Vec<usize> = (0..MS_WAVELENGTHS)
                        .map(|k| {
                            ((k * (nw - 1)) as f64 / (MS_WAVELENGTHS - 1) as f64).round() as usize
                        })
                        .collect();
                    v.dedup();
                    v
                };
                let solved: Vec<(Vec<f64>, f64)> = nodes
                    .par_iter()
                    .map(|&i| {
                        let slab = Slab {
                            tau: beta[i] * depth,
                            ssa: d.ssa[i],
                            moments: moments[i].clone(),
                        };
                        let r = multiple::reflect(&slab, mu_s, rows)?;
                        let mut g = Vec::with_capacity(cells);
                        for k in 0..n_elevation {
                            let kk = k.clamp(k_lo, k_hi) - k_lo;
                            for j in 0..n_azimuth {
                                let phi = (j as f64 * MS_AZIMUTH_STEP_DEG).to_radians();
                                g.push(r.at(kk, phi).max(0.0));
                            }
                        }
                        Ok((g, r.flux))
                    })
                    .collect::<Result<_, RenderError>>()?;
                let w = &d.wavelengths_nm;
                let mut values = Vec::with_capacity(nw * cells);
                let mut flux = Vec::with_capacity(nw);
                for i in 0..nw {
                    // The nodes on either side of wavelength i.
                    let b = nodes.partition_point(|&n| n < i).min(nodes.len() - 1);
                    let a = if nodes[b] == i || b == 0 { b } else { b - 1 };
                    let t = if nodes[a] == nodes[b] {
                        0.0
                    } else {
                        (w[i] - w[nodes[a]]) / (w[nodes[b]] - w[nodes[a]])
                    };
                    let (ga, gb) = (&solved[a].0, &solved[b].0);
                    values.extend(ga.iter().zip(gb).map(|(x, y)| x + t * (y - x)));
                    flux.push(solved[a].1 + t * (solved[b].1 - solved[a].1));
                }
                Ok(Self {
                    n_elevation,
                    n_azimuth,
                    values,
                    flux,
                })
            }
        }
    }
}

/// The range of view elevations below the fog's top, degrees (0–90), over a 17 × 13 grid of the
/// camera's rays that include its edges and corners.
fn view_elevations(scene: &Scene) -> (f64, f64) {
    let cam = crate::Pinhole::new(scene);
    let n = scene.fog_normal();
    let (w, h) = (scene.camera.width as f64, scene.camera.height as f64);
    let (mut lo, mut hi) = (90.0f64, 0.0f64);
    for a in 0..=16 {
        for b in 0..=12 {
            let v = cam.ray(w * a as f64 / 16.0, h * b as f64 / 12.0);
            let mu = -dot(v, n);
            let e = mu.clamp(0.0, 1.0).asin().to_degrees();
            lo = lo.min(e);
            hi = hi.max(e);
        }
    }
    (lo, hi.max(lo))
}

/// Whether the table covers the whole sphere (what multiple scattering needs).
pub fn covers_sphere(d: &Droplets) -> bool {
    let a = &d.angles_deg;
    a[0] <= 1e-6 && a[a.len() - 1] >= 180.0 - 1e-6
}

/// The Legendre moments χ₀..χ_{l_max} of each wavelength's phase function: from the table when it
/// covers the sphere, else from its whole-sphere moments ([`Droplets::with_sphere`], interpolated
/// in wavelength), else Henyey–Greenstein's `g^l` from its asymmetry parameter (an approximation
/// for direct callers with a slice alone; pictures always carry the sphere).
pub fn phase_moments(d: &Droplets, l_max: usize) -> Result<Vec<Vec<f64>>, RenderError> {
    let na = d.angles_deg.len();
    (0..d.wavelengths_nm.len())
        .map(|i| {
            Ok(if covers_sphere(d) {
                multiple::legendre_moments(&d.angles_deg, &d.p11[i * na..(i + 1) * na], l_max)?
            } else if let Some(s) = d.sphere.as_ref().filter(|s| s.moments[0].len() > l_max) {
                s.at(d.wavelengths_nm[i])[..=l_max].to_vec()
            } else {
                (0..=l_max).map(|l| d.g[i].powi(l as i32)).collect()
            })
        })
        .collect()
}

/// The per-wavelength constants of a scene and the geometry of its rays.
#[derive(Debug, Clone)]
pub struct Light {
    /// Wavelengths, nm.
    pub wavelengths_nm: Vec<f64>,
    /// Sun at the fog's top, W m⁻² nm⁻¹ (the white).
    pub sun_at_fog: Vec<f64>,
    /// β_ext per wavelength, m⁻¹.
    pub beta: Vec<f64>,
    /// ϖ/(4(1 − ϖf)) per wavelength: π L₁/E = amp P̄ G (f = 0 but with adding–doubling).
    pub amp: Vec<f64>,
    /// The extinction the sun's beam and the first order go by, (1 − ϖf) β_ext, m⁻¹.
    pub beta_beam: Vec<f64>,
    /// ϖ/4 per wavelength: the first order alone, which the shadow takes.
    amp_first: Vec<f64>,
    /// π L_ms/E per wavelength, view elevation and azimuth.
    pub multiple: MultipleField,
    /// Rayleigh optical depth above the eye per wavelength, and the depolarisation ρ.
    sky_tau: Vec<f64>,
    sky_rho: Vec<f64>,
    /// The disk-blurred phase function.
    pub phase: BlurredPhase,
    /// The shadow caster, if any.
    pub shadow: Option<Shadow>,
    sun: Vec3,
    normal: Vec3,
    mu_s: f64,
    h: f64,
    depth: f64,
    beta_min: f64,
    beta_ext_min: f64,
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Light {
    /// Everything that does not depend on the pixel.
    pub fn new(scene: &Scene, d: &Droplets) -> Result<Self, RenderError> {
        Self::with_density(scene, d, scene.fog.density)
    }

    /// As [`Light::new`] with the fog's `density` given (the second region's).
    pub fn with_density(
        scene: &Scene,
        d: &Droplets,
        density: Density,
    ) -> Result<Self, RenderError> {
        scene.validate()?;
        d.validate()?;
        let w = &d.wavelengths_nm;
        let sun_at_fog = sun_at_fog(scene, w)?;
        // β_ext = N ⟨C_ext⟩: N cm⁻³ × C µm² = N·1e6 m⁻³ × C·1e-12 m².
        let n_cm3 = match density {
            Density::NumberPerCm3(n) => n,
            Density::VisibilityM(v) => {
                let c550 = interp(w, &d.cext_um2, 550.0);
                KOSCHMIEDER / v / (c550 * 1e-6)
            }
        };
        let beta: Vec<f64> = d.cext_um2.iter().map(|c| n_cm3 * c * 1e-6).collect();
        let n_mom = 2 * multiple::STREAMS_PER_HEMISPHERE;
        let moments = match scene.multiple_scattering {
            MultipleScattering::AddingDoubling => phase_moments(d, n_mom)?,
            _ => Vec::new(),
        };
        // The forward peak's share f that δ-M takes as unscattered, 0 without adding–doubling.
        let peak: Vec<f64> = (0..w.len())
            .map(|i| moments.get(i).map_or(0.0, |m| m[n_mom].clamp(0.0, 0.99)))
            .collect();
        let amp: Vec<f64> = d
            .ssa
            .iter()
            .zip(&peak)
            .map(|(s, f)| s / (4.0 * (1.0 - s * f)))
            .collect();
        let beta_beam: Vec<f64> = beta
            .iter()
            .zip(&d.ssa)
            .zip(&peak)
            .map(|((b, s), f)| b * (1.0 - s * f))
            .collect();
        let normal = scene.fog_normal();
        let mu_s = dot(scene.sun_direction(), normal);
        let depth = scene.fog.depth_m;
        let multiple = MultipleField::new(scene, d, &moments, &beta, depth, mu_s)?;
        let z = scene.observer.altitude_m;
        let sky_tau = w
            .iter()
            .map(|&l| rayleigh_depth(l, z))
            .collect::<Result<Vec<_>, _>>()?;
        let sky_rho = w
            .iter()
            .map(|&l| {
                glory_optics::rayleigh::depolarisation_ratio(
                    l,
                    glory_optics::rayleigh::CO2_DEFAULT_PPM,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let step = 0.02;
        let phase = BlurredPhase::new(
            d,
            scene.sun.angular_diameter_deg,
            scene.max_gamma_deg() + 2.0 * step,
            step,
        )?;
        let parts: Vec<_> = scene
            .observer
            .silhouette
            .iter()
            .chain(&scene.observer.more_silhouettes)
            .copied()
            .collect();
        let shadow = (!parts.is_empty()).then(|| {
            Shadow::of_parts(
                &parts,
                scene.sun_direction(),
                scene.sun.angular_diameter_deg,
            )
        });
        let beta_min = beta_beam.iter().cloned().fold(f64::INFINITY, f64::min);
        let beta_ext_min = beta.iter().cloned().fold(f64::INFINITY, f64::min);
        let amp_first = d.ssa.iter().map(|s| s / 4.0).collect();
        Ok(Self {
            wavelengths_nm: w.clone(),
            sun_at_fog,
            beta,
            amp,
            beta_beam,
            multiple,
            sky_tau,
            sky_rho,
            phase,
            shadow,
            sun: scene.sun_direction(),
            normal,
            mu_s,
            h: scene.fog.top_below_eye_m * normal[2],
            depth,
            beta_min,
            beta_ext_min,
            amp_first,
        })
    }

    /// Classify a unit view ray.
    pub fn ray(&self, v: Vec3) -> Ray {
        let cos_sv = dot(self.sun, v);
        let mu_v = -dot(v, self.normal);
        if mu_v <= 1e-9 {
            return Ray::Sky {
                cos_theta: cos_sv,
                elevation_deg: v[2].clamp(-1.0, 1.0).asin().to_degrees(),
            };
        }
        // The azimuth in the fog's plane between the light going to the eye (−v̂) and the beam
        // (−ŝ).
        let n = self.normal;
        let u = [
            -v[0] - mu_v * n[0],
            -v[1] - mu_v * n[1],
            -v[2] - mu_v * n[2],
        ];
        let b = [
            -self.sun[0] + self.mu_s * n[0],
            -self.sun[1] + self.mu_s * n[1],
            -self.sun[2] + self.mu_s * n[2],
        ];
        let nu = dot(u, u).sqrt() * dot(b, b).sqrt();
        let phi_deg = if nu > 1e-12 {
            (dot(u, b) / nu).clamp(-1.0, 1.0).acos().to_degrees()
        } else {
            0.0
        };
        Ray::Fog {
            gamma_deg: (-cos_sv).clamp(-1.0, 1.0).acos().to_degrees(),
            k: 1.0 + mu_v / self.mu_s,
            t0: self.h / mu_v,
            length: self.depth / mu_v,
            mu_v,
            phi_deg,
        }
    }

    /// Whether a fog ray's radiance is the same spectrum shape at every pixel of its γ: the slab is
    /// optically deep along it (the transmitted part below 1e-9) and no shadow reaches it.
    pub fn is_simple(&self, v: Vec3, r: &Ray) -> bool {
        match *r {
            Ray::Sky { .. } => false,
            Ray::Fog {
                k,
                length,
                t0,
                gamma_deg,
                ..
            } => (-self.beta_min * length * k).exp() < 1e-9 && !self.may_shadow(v, t0, gamma_deg),
        }
    }

    /// A conservative test: can the silhouette's shadow reach this ray inside the fog?
    fn may_shadow(&self, _v: Vec3, t0: f64, gamma_deg: f64) -> bool {
        let Some(sh) = &self.shadow else {
            return false;
        };
        let sin_g = gamma_deg.to_radians().sin();
        let rho = sh.rho();
        // Transverse distance from the axis ≈ t sin γ, the shadow's reach ≈ R + t ρ.
        !(sin_g > 1.02 * rho && t0 * (sin_g - 1.02 * rho) > 1.05 * sh.reach_m())
    }

    /// π L/E per wavelength for the ray `v` into `out` (the general path: any slab, any shadow).
    pub fn spectrum(&self, v: Vec3, out: &mut [f64]) {
        match self.ray(v) {
            Ray::Sky {
                cos_theta,
                elevation_deg,
            } => {
                let m = air_mass(elevation_deg);
                for (i, o) in out.iter_mut().enumerate() {
                    let p = glory_optics::rayleigh::phase_function(
                        cos_theta.clamp(-1.0, 1.0),
                        self.sky_rho[i],
                    )
                    .unwrap_or(1.0);
                    // π L/E = π P/(4π) (1 − e^(−τ m)).
                    *o = p / 4.0 * (1.0 - (-self.sky_tau[i] * m).exp());
                }
            }
            Ray::Fog {
                gamma_deg,
                k,
                t0,
                length,
                mu_v,
                phi_deg,
            } => {
                let (kk, w) = self.phase.locate(gamma_deg);
                let n = self.phase.n;
                // The shadow's f(s) at midpoints, wavelength-independent.
                let mut fs = [0.0f64; SHADOW_STEPS];
                let s_end = (SHADOW_OPTICAL_DEPTH / (self.beta_ext_min * k)).min(length);
                let ds = s_end / SHADOW_STEPS as f64;
                let shadowed = match &self.shadow {
                    Some(sh) if self.may_shadow(v, t0, gamma_deg) => {
                        let mut any = false;
                        for (j, f) in fs.iter_mut().enumerate() {
                            let t = t0 + (j as f64 + 0.5) * ds;
                            *f = sh.blocked_fraction([v[0] * t, v[1] * t, v[2] * t]);
                            any |= *f > 0.0;
                        }
                        any
                    }
                    _ => false,
                };
                for (i, o) in out.iter_mut().enumerate() {
                    let row = &self.phase.values[i * n..(i + 1) * n];
                    let p = row[kk] + w * (row[kk + 1] - row[kk]);
                    let b = self.beta_beam[i];
                    let g = if length.is_finite() {
                        -(-b * length * k).exp_m1() / k
                    } else {
                        1.0 / k
                    };
                    let mut first = self.amp[i] * p * g;
                    if shadowed {
                        // The shadow takes the first order alone (module doc).
                        let bt = self.beta[i];
                        let mut acc = 0.0;
                        for (j, f) in fs.iter().enumerate() {
                            if *f > 0.0 {
                                acc += f * (-bt * k * (j as f64 + 0.5) * ds).exp();
                            }
                        }
                        first -= self.amp_first[i] * p * bt * acc * ds;
                    }
                    *o = first.max(0.0) + self.multiple.at(i, mu_v, phi_deg);
                }
            }
        }
    }
}

/// Linear interpolation of `y(x)` at `x0`, clamped at the ends.
fn interp(x: &[f64], y: &[f64], x0: f64) -> f64 {
    let n = x.len();
    if x0 <= x[0] {
        return y[0];
    }
    if x0 >= x[n - 1] {
        return y[n - 1];
    }
    let k = x.partition_point(|&v| v <= x0).clamp(1, n - 1);
    let w = (x0 - x[k - 1]) / (x[k] - x[k - 1]);
    y[k - 1] + w * (y[k] - y[k - 1])
}

/// The sun's spectrum choice of the seed paper, for the CLI.
pub fn paper_blackbody() -> SunSpectrum {
    SunSpectrum::Solar(SolarSpectrum::paper_blackbody())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn air_mass_is_one_overhead_and_37_9_at_the_horizon() {
        assert!((air_mass(90.0) - 1.0).abs() < 1e-3);
        assert!((air_mass(0.0) - 37.92).abs() < 0.05, "{}", air_mass(0.0));
    }

    #[test]
    fn a_tilted_top_is_entered_on_its_plane_and_one_facing_away_from_the_sun_is_refused() {
        let mut s = crate::presets::fog();
        s.fog.tilt_deg = 12.0;
        s.fog.tilt_azimuth_deg = 30.0;
        let a: Vec<f64> = (0..=300).map(|k| 150.0 + 0.1 * k as f64).collect();
        let d = Droplets::constant(&[450.0, 650.0], &a, 1.0, 300.0, 0.85);
        let l = Light::new(&s, &d).unwrap();
        let n = s.fog_normal();
        for v in [
            super::super::scene::direction(-20.0, 270.0),
            super::super::scene::direction(-5.0, 200.0),
            super::super::scene::direction(-60.0, 10.0),
        ] {
            let Ray::Fog { t0, k, .. } = l.ray(v) else {
                panic!("{v:?} misses the fog");
            };
            // On the plane through (0, 0, −h) with normal n̂.
            let p = [v[0] * t0, v[1] * t0, v[2] * t0 + s.fog.top_below_eye_m];
            assert!(dot(p, n).abs() < 1e-9, "{p:?}");
            let (mu_v, mu_s) = (-dot(v, n), dot(s.sun_direction(), n));
            assert!((k - (1.0 + mu_v / mu_s)).abs() < 1e-12);
        }
        // A ray just below the horizon, along the tilt, misses a top that falls away from it.
        assert!(matches!(
            l.ray(super::super::scene::direction(-2.0, 30.0)),
            Ray::Sky { .. }
        ));
        s.fog.tilt_deg = 30.0;
        // Falling away to the west, steeper than the sun (15° high in the east) is above it.
        s.fog.tilt_azimuth_deg = 270.0;
        assert!(s.validate().is_err());
    }

    #[test]
    fn the_low_sun_is_redder_at_the_fog_than_above_the_air() {
        let s = crate::presets::fog();
        let w = [450.0, 650.0];
        let e = sun_at_fog(&s, &w).unwrap();
        let top = glory_optics::solar::SolarSpectrum::AstmG173Etr
            .sample(&w)
            .unwrap();
        assert!(e[0] / top[0] < e[1] / top[1]);
        assert!(e[1] < top[1]);
    }

    #[test]
    fn the_aerosol_layers_dim_the_sun_more_when_lower_and_thicker() {
        use glory_optics::aerosol::AerosolLayer;
        use glory_optics::species::Species;
        let w = [450.0, 550.0, 650.0];
        let mut clean = crate::presets::fog();
        clean.atmosphere.aerosols.clear();
        let mut hazy = crate::presets::fog();
        hazy.atmosphere.aerosols = vec![AerosolLayer {
            species: Species::Sulfate,
            optical_depth_550: 0.5,
        }];
        let (c, h) = (
            sun_at_fog(&clean, &w).unwrap(),
            sun_at_fog(&hazy, &w).unwrap(),
        );
        // Extra attenuation exp(−m τ_A): sulfate's is larger in the blue (its Ångström α ≈ 1).
        let extra: Vec<f64> = c.iter().zip(&h).map(|(c, h)| -(h / c).ln()).collect();
        assert!(extra[0] > extra[1] && extra[1] > extra[2], "{extra:?}");
        // At 550 nm it is the air mass times the layer's depth above the observer.
        let m = air_mass(hazy.sun.elevation_deg);
        let f = glory_optics::aerosol::column_fraction_above(Species::Sulfate, 1.5).unwrap();
        assert!(
            (extra[1] - m * 0.5 * f).abs() < 1e-9,
            "{} vs {}",
            extra[1],
            m * 0.5 * f
        );
        // A higher observer has less aerosol above.
        let mut high = hazy.clone();
        high.observer.altitude_m = 4000.0;
        let hi = sun_at_fog(&high, &w).unwrap();
        assert!(hi[1] > h[1]);
        let mut bad = hazy.clone();
        bad.atmosphere.aerosols[0].optical_depth_550 = f64::NAN;
        assert!(sun_at_fog(&bad, &w).is_err());
    }
}
