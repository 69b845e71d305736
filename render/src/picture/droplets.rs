//! The droplets of a picture request and the tables they need, each sized to the scene: the angle
//! range and step from the field of view, the pixel pitch, the sun's disk and the finest ring
//! period; the wavelengths and the radius tolerance from the colour target, unless the request
//! gives them.

use glory_optics::polydisperse::{TOLERANCE_MAX, TOLERANCE_MIN};
use glory_request::{FieldError, StrOr, TableSpec, short_numbers};

use super::{DEFAULT_TOLERANCE, PictureSpec, err, in_range};
use crate::Scene;
use crate::presets::Preset;

/// The tables a planned picture needs, with the values they were resolved to.
pub(super) struct PictureTables {
    pub table: TableSpec,
    pub second_table: Option<TableSpec>,
    /// Each region's whole-sphere table for the multiple scattering ([`sphere_table`]).
    pub sphere_tables: Vec<TableSpec>,
    pub distribution: String,
    pub second_distribution: Option<String>,
    pub wavelengths_nm: Vec<f64>,
    pub tolerance: f64,
}

/// The droplet tables of a checked scene.
pub(super) fn tables(
    spec: &PictureSpec,
    preset: &Preset,
    scene: &Scene,
) -> Result<PictureTables, FieldError> {
    let distribution = spec
        .distribution
        .clone()
        .unwrap_or_else(|| preset.distribution.to_owned());
    // A distribution string is checked (and `@FILE` refused: the request layer reads no files)
    // when the largest radius is taken below.
    let second_distribution = match (&scene.fog.second, &spec.second_distribution) {
        (None, Some(_)) => {
            return Err(err(
                "/second_distribution",
                format!("preset {} has one region", preset.name),
                "only for presets with two regions (aircraft)",
            ));
        }
        (None, None) => None,
        (Some(_), given) => {
            let d = given
                .clone()
                .or_else(|| preset.second_distribution.map(str::to_owned))
                .unwrap_or_else(|| distribution.clone());
            Some(d)
        }
    };
    // The tolerance first: the distribution's default truncation below depends on it, and a
    // tolerance out of range would be blamed on the distribution.
    if let Some(t) = spec.tolerance {
        in_range("/tolerance", t, TOLERANCE_MIN, TOLERANCE_MAX, "")?;
    }
    // The table is sized to the scene (angles always; wavelengths and tolerance unless given).
    // The largest droplet of either region sets the finest ring period.
    let tol = spec.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    let mut sizes = vec![sizes_of(&distribution, "/distribution", tol)?];
    if let Some(d) = &second_distribution {
        sizes.push(sizes_of(d, "/second_distribution", tol)?);
    }
    let sizing = scene_sized(scene, DEFAULT_DELTA_E_TARGET, &sizes);
    let wavelengths_nm = match spec.wavelengths_nm.as_deref() {
        None => sizing.wavelengths_nm.clone(),
        Some(wl_str) => {
            let wavelengths_nm = glory_format::Grid::parse(wl_str)
                .map(|g| g.expand())
                .map_err(|e| {
                    err(
                        "/wavelengths_nm",
                        e.to_string(),
                        "START:STOP:COUNT or A,B,C, nm",
                    )
                })?;
            if wavelengths_nm.iter().any(|l| !(380.0..=780.0).contains(l)) {
                return Err(err(
                    "/wavelengths_nm",
                    format!("{wl_str:?} leaves the visible"),
                    WAVELENGTHS_ALLOWED,
                ));
            }
            forms_a_white(scene, &wavelengths_nm, wl_str)?;
            wavelengths_nm
        }
    };
    let tolerance = spec.tolerance.unwrap_or(sizing.tolerance);
    let table = TableSpec {
        distribution: StrOr::Str(distribution.clone()),
        wavelengths_nm: StrOr::Value(wavelengths_nm.clone()),
        angles_deg: StrOr::Value(sizing.angles_deg.clone()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(tolerance),
        precision: None,
    };
    let second_table = second_distribution.as_ref().map(|d| TableSpec {
        distribution: StrOr::Str(d.clone()),
        ..table.clone()
    });
    let sphere_tables = std::iter::once(&distribution)
        .chain(second_distribution.as_ref())
        .map(|d| sphere_table(d))
        .collect();
    Ok(PictureTables {
        table,
        second_table,
        sphere_tables,
        distribution,
        second_distribution,
        wavelengths_nm,
        tolerance,
    })
}

/// Wavelengths of the whole-sphere table, nm: the multiple scattering changes slowly with the
/// wavelength, and its moments are interpolated in between.
pub const SPHERE_WAVELENGTHS_NM: &str = "380:780:6";
/// Relative accuracy of the whole-sphere table: its Legendre moments up to order 16 are integrals
/// over the sphere, where the quadrature's errors at single angles average out
/// (`render/tests/it/multiple_vs_disort.rs` renders from it against DISORT given exact moments).
pub const SPHERE_TOLERANCE: f64 = 0.1;

/// The whole-sphere table of a distribution for the multiple scattering (`multiple.rs`): its
/// [`sphere_angles`], [`SPHERE_WAVELENGTHS_NM`] and [`SPHERE_TOLERANCE`]. It costs about a sixth of
/// the scene's ring table (BENCHMARKS.md, the renderer's section); a full-sphere ring table would
/// cost three times the ring table.
pub fn sphere_table(distribution: &str) -> TableSpec {
    TableSpec {
        distribution: StrOr::Str(distribution.to_owned()),
        wavelengths_nm: StrOr::Str(SPHERE_WAVELENGTHS_NM.into()),
        angles_deg: StrOr::Value(sphere_angles()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(SPHERE_TOLERANCE),
        precision: None,
    }
}

/// The whole sphere, coarse: 0–10° every 0.1° (the diffraction peak, ≥ 6 nodes across its central
/// lobe for drops up to 20 µm), 10–30° every 0.5°, then every 1° to 180°: 291 angles.
pub fn sphere_angles() -> Vec<f64> {
    let mut a: Vec<f64> = (0..100).map(|k| k as f64 * 0.1).collect();
    a.extend((0..40).map(|k| 10.0 + k as f64 * 0.5));
    a.extend((30..=180).map(|k| k as f64));
    a
}

/// What a picture's own wavelength grid must be.
const WAVELENGTHS_ALLOWED: &str = "wavelengths within 380 to 780 nm (START:STOP:COUNT or A,B,C) \
     that sample the visible closely enough for the sunlight to form a white, e.g. 450,550,650 or \
     380:780:21 (all of one colour, such as 550,560, or only blue, such as 380:480:5, do not)";

/// Checks that the sunlight sampled on `wavelengths_nm` forms a white, as the renderer's colours
/// need: they are relative to the sunlight at the fog's top, adapted to D65 by Bradford, which
/// needs three positive cone responses of that white. Without this check a grid such as 550,560
/// is refused by the renderer only after its table has been built.
fn forms_a_white(scene: &Scene, wavelengths_nm: &[f64], written: &str) -> Result<(), FieldError> {
    let refuse = |e: crate::RenderError| {
        // Optics names the quantity and its value, then a range of 300-digit ends that says no
        // more than "positive".
        let why = match e.0.split_once(" is outside the allowed range") {
            Some((what, _)) => format!("{what}, which must be positive"),
            None => e.0.clone(),
        };
        err(
            "/wavelengths_nm",
            format!(
                "{written:?} cannot form the sunlight's white, which the picture's colours are \
                 relative to: {}; sample the visible more closely, from blue to red",
                short_numbers(&why)
            ),
            WAVELENGTHS_ALLOWED,
        )
    };
    // The white and the matrix the renderer builds from it (`PreparedScene`).
    let white = crate::light::sun_at_fog(scene, wavelengths_nm).map_err(refuse)?;
    crate::colour::ToRgb::new(wavelengths_nm, &white).map_err(refuse)?;
    Ok(())
}

/// The sizes of a distribution that set its rings, as the table truncates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropletSizes {
    /// The largest radius, µm (the truncation with the tails the tolerance allows).
    pub r_max_um: f64,
    /// The effective radius r_eff = ⟨r³⟩/⟨r²⟩, µm.
    pub r_eff_um: f64,
    /// The effective variance v_eff (0 for one size).
    pub v_eff: f64,
}

impl DropletSizes {
    /// One size, `r_um`.
    pub fn mono(r_um: f64) -> Self {
        Self {
            r_max_um: r_um,
            r_eff_um: r_um,
            v_eff: 0.0,
        }
    }

    /// The sizes of a distribution written as a string (`gamma:reff_um=10,veff=0.01`, …), truncated
    /// as a table at `tolerance` truncates it; errors point at `pointer`.
    pub fn of(distribution: &str, pointer: &str, tolerance: f64) -> Result<Self, FieldError> {
        sizes_of(distribution, pointer, tolerance)
    }

    /// The radius whose rings the wavelengths must follow, µm: `r_eff (1 + 2 √v_eff)`, at most
    /// `r_max` (the largest droplets that carry weight in the rings: a polydisperse glory is an
    /// r²-weighted sum, and beyond two standard deviations of that weight the rings are washed
    /// out anyway).
    pub fn ring_radius_um(&self) -> f64 {
        (self.r_eff_um * (1.0 + 2.0 * self.v_eff.max(0.0).sqrt())).min(self.r_max_um)
    }

    /// The spread of the r²-weighted radii, µm: `r_eff √v_eff`.
    pub fn sigma_um(&self) -> f64 {
        self.r_eff_um * self.v_eff.max(0.0).sqrt()
    }
}

fn sizes_of(distribution: &str, pointer: &str, tolerance: f64) -> Result<DropletSizes, FieldError> {
    let d = glory_request::parse_distribution(distribution, tolerance * glory_request::TAIL_SHARE)
        .map_err(|e| FieldError {
            pointer: pointer.into(),
            ..e
        })?;
    let bad = |e: glory_optics::OpticsError| {
        err(
            pointer,
            short_numbers(&e.to_string()),
            "gamma:…, lognormal:…, mono:…, modgamma:…, preset:NAME",
        )
    };
    let t = glory_request::truncated(&d).map_err(bad)?;
    let r_max_um = t.range().1;
    let (r_eff_um, v_eff) = if t.range().0 >= r_max_um {
        (r_max_um, 0.0)
    } else {
        let m = t.moments().map_err(bad)?;
        (m.r_eff_um, m.v_eff)
    };
    Ok(DropletSizes {
        r_max_um,
        r_eff_um,
        v_eff,
    })
}

/// The angle grid of the full table a scene needs: θ from 180° − (γ_max + the sun's radius + 0.1°)
/// to 180° at a step of at most 0.05° (the glory's fine structure for any droplet, PHYSICS.md §4).
pub fn angles_for(scene: &Scene) -> Vec<f64> {
    angle_grid(scene, 0.05)
}

/// The lowest θ a scene sees, with the sun's disk and a 0.1° margin.
fn lowest_angle(scene: &Scene) -> f64 {
    (180.0 - scene.max_gamma_deg() - scene.sun.angular_diameter_deg / 2.0 - 0.1).max(0.0)
}

/// A uniform grid from the scene's lowest angle to 180° at a step of at most `step_deg`.
fn angle_grid(scene: &Scene, step_deg: f64) -> Vec<f64> {
    let lo = lowest_angle(scene);
    let n = ((180.0 - lo) / step_deg).ceil().max(1.0) as usize;
    (0..=n)
        .map(|k| 180.0 - (n - k) as f64 * (180.0 - lo) / n as f64)
        .collect()
}

/// Default colour accuracy of a picture against one from the full table: the 95th percentile of
/// CIEDE2000 over the pixels inside the rings (γ up to the fifth ring, `compare.rs`), before
/// clipping (1 is about a just-noticeable difference side by side).
pub const DEFAULT_DELTA_E_TARGET: f64 = 1.0;

/// Wavelength samples per colour oscillation of the rings, at the wavelength that needs the most
/// (measured: `render/tests/it/sizing.rs`).
pub const SAMPLES_PER_OSCILLATION: f64 = 3.0;
/// The ring contrast, relative to that of one droplet size under a point sun, below which rings do
/// not count as visible for the wavelength grid.
pub const VISIBLE_RING_CONTRAST: f64 = 0.1;
/// Most wavelengths a scene-sized table gets (0.5 nm apart over 380–780 nm).
pub const MAX_WAVELENGTHS: usize = 801;
/// The shortest period in size parameter x of the ripple of one sphere's near-backward scattering
/// that the wavelengths follow: water spheres' backscatter oscillates with Δx ≈ 0.81 and, nearly as
/// strongly, its harmonic 0.41 (measured with miepython's Q_back over x = 60–90 and 150–180; Bryant
/// & Cox 1966, JOSA 56, 1529, describe the 0.8 ripple). It is there at every angle of the glory,
/// independent of γ, and a size spread of a few nanometres washes it out.
pub const RIPPLE_PERIOD_X: f64 = 0.41;

/// The smallest table that renders a scene within a colour target: see [`scene_sized`].
#[derive(Debug, Clone, PartialEq)]
pub struct TableSizing {
    /// Angle grid, degrees, uniform, up to 180°.
    pub angles_deg: Vec<f64>,
    /// Its step, degrees.
    pub angle_step_deg: f64,
    /// Wavelengths, nm.
    pub wavelengths_nm: Vec<f64>,
    /// Relative tolerance of the radius quadrature.
    pub tolerance: f64,
}

impl TableSizing {
    /// One line: `step=0.0625 wavelengths=21 tolerance=0.03`.
    pub fn describe(&self) -> String {
        format!(
            "step={:.4} angles={} wavelengths={} tolerance={}",
            self.angle_step_deg,
            self.angles_deg.len(),
            self.wavelengths_nm.len(),
            self.tolerance
        )
    }
}

/// The number of wavelengths over 380–780 nm that sample the rings' colour oscillations of a scene
/// with these droplets (the largest over `sizes`), before any floor from a colour target.
///
/// At a fixed angle γ from the antisolar point the glory's intensity oscillates as
/// `cos(4π r γ/λ)` (rings of period ≈ λ/(2r), PHYSICS.md §3), so across λ_min–λ_max it makes
/// `2 r γ (1/λ_min − 1/λ_max)` oscillations, fastest in λ at the blue end: a uniform grid needs a
/// step `Δλ ≤ λ²/(S · 2 r γ)` with S = [`SAMPLES_PER_OSCILLATION`]. `r` is
/// [`DropletSizes::ring_radius_um`]; γ is the largest angle at which that wavelength's rings are
/// still visible, the smaller of the picture's farthest corner and the angle where the rings'
/// contrast falls to [`VISIBLE_RING_CONTRAST`]: the size spread σ damps them as
/// `exp(−(4π γ σ/λ)²/2)` (a Gaussian spread of phase) and the sun's disk of radius ρ, at any γ,
/// as the envelope of `2 J₁(x)/x`, `x = 4π ρ r/λ` (bounded by `(2/x)·√(2/(πx))`), so a point sun,
/// one droplet size or big drops get more wavelengths, and a narrow fog little more than its floor.
///
/// And the ripple: one sphere's glory also oscillates in x = 2πr/λ with the period
/// [`RIPPLE_PERIOD_X`] at every angle, which needs `Δλ ≤ λ² P_x/(2π r S)`, unless the size spread
/// damps it below the visible contrast (`exp(−(2π σ_x/P_x)²/2)`, `σ_x = 2πσ/λ`): for one size that
/// is the finest grid, [`MAX_WAVELENGTHS`].
pub fn ring_wavelengths(scene: &Scene, sizes: &[DropletSizes]) -> usize {
    let gamma_pic = scene.max_gamma_deg().to_radians();
    let rho = (scene.sun.angular_diameter_deg / 2.0).to_radians();
    let mut step_um = f64::INFINITY;
    for d in sizes {
        let r = d.ring_radius_um().max(1e-3);
        let sigma = d.sigma_um();
        for k in 0..=400 {
            let l = (380.0 + k as f64) * 1e-3;
            let x = 4.0 * std::f64::consts::PI * rho * r / l;
            let disk = if x > 0.0 {
                (2.0 / x * (2.0 / (std::f64::consts::PI * x)).sqrt()).min(1.0)
            } else {
                1.0
            };
            if disk <= VISIBLE_RING_CONTRAST {
                continue;
            }
            let gamma_spread = if sigma > 0.0 {
                l * (2.0 * (disk / VISIBLE_RING_CONTRAST).ln()).sqrt()
                    / (4.0 * std::f64::consts::PI * sigma)
            } else {
                f64::INFINITY
            };
            let gamma = gamma_pic.min(gamma_spread);
            if gamma > 0.0 {
                step_um = step_um.min(l * l / (SAMPLES_PER_OSCILLATION * 2.0 * r * gamma));
            }
        }
        for k in [0, 400] {
            let l = (380.0 + k as f64) * 1e-3;
            let sigma_x = 2.0 * std::f64::consts::PI * sigma / l;
            let phase = 2.0 * std::f64::consts::PI * sigma_x / RIPPLE_PERIOD_X;
            if (-0.5 * phase * phase).exp() > VISIBLE_RING_CONTRAST {
                let r = d.r_max_um.max(1e-3);
                step_um = step_um.min(
                    l * l * RIPPLE_PERIOD_X
                        / (2.0 * std::f64::consts::PI * r * SAMPLES_PER_OSCILLATION),
                );
            }
        }
    }
    if step_um.is_finite() {
        ((0.4 / step_um).ceil() as usize + 1).clamp(2, MAX_WAVELENGTHS)
    } else {
        2
    }
}

/// Size a scene's table to what its picture can show, within `delta_e_target` (95th percentile of
/// CIEDE2000 inside the rings against the picture from the full table of [`angles_for`], 41
/// wavelengths, tolerance 1e-2), for droplets of `sizes` (one per region of the fog).
///
/// * Angles: the scene's range ([`angles_for`]'s lower end, which has the sun's radius in it), at a
///   step no finer than the pixels resolve and no coarser than either a quarter of the sun's disk
///   (the renderer averages P11 over it; no bound for a point sun) or an eighth of the finest ring
///   period,
///   λ_min/(2 r_max) (PHYSICS.md §3: the period is ≈ λ/(2r)): `step = min(fov/width,
///   D_sun/4, P_min/8)`, within 0.01–0.25°.
/// * Wavelengths: the more of the colour target's floor and what the rings' oscillations need
///   ([`ring_wavelengths`]), evenly over 380–780 nm. The floor, from the measured speed–accuracy
///   chart (docs/approximations.md): 21 (20 nm) for a target of 1 or more; 41 (10 nm) for 0.3 to 1;
///   81 (5 nm) below.
/// * Tolerance, by the target: 3e-2 for 1 or more, 1e-2 (the full table's) for 0.3 to 1, 3e-3
///   below.
pub fn scene_sized(scene: &Scene, delta_e_target: f64, sizes: &[DropletSizes]) -> TableSizing {
    let r_max_um = sizes.iter().map(|d| d.r_max_um).fold(0.01, f64::max);
    let pitch = scene.camera.fov_deg / scene.camera.width.max(1) as f64;
    let ring = (0.380 / (2.0 * r_max_um)).to_degrees();
    // A point sun blurs nothing: only the pixels and the rings bound the step then.
    let disk = match scene.sun.angular_diameter_deg {
        d if d > 0.0 => d / 4.0,
        _ => f64::INFINITY,
    };
    let step = pitch.min(disk).min(ring / 8.0).clamp(0.01, 0.25);
    let angles_deg = angle_grid(scene, step);
    let angle_step_deg = angles_deg
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(0.0, f64::max);
    let (floor, tolerance) = if delta_e_target >= 1.0 {
        (21, 3e-2)
    } else if delta_e_target >= 0.3 {
        (41, 1e-2)
    } else {
        (81, 3e-3)
    };
    let count = ring_wavelengths(scene, sizes).max(floor);
    let wavelengths_nm = (0..count)
        .map(|k| 380.0 + 400.0 * k as f64 / (count - 1) as f64)
        .collect();
    TableSizing {
        angles_deg,
        angle_step_deg,
        wavelengths_nm,
        tolerance,
    }
}
