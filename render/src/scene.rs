//! What is rendered: the sun, the air it shines through, the observer, the fog layer, the droplets
//! in it and the camera, as plain data with the defaults of the `fog` preset.
//!
//! Coordinates: right-handed, metres, `z` up, the observer's eye at the origin. Azimuths are measured
//! from `+y` (north) towards `+x` (east). The fog is a slab whose plane top lies
//! [`Fog::top_below_eye_m`] (vertically) below the eye, horizontal or tilted by [`Fog::tilt_deg`], and
//! whose bottom lies [`Fog::depth_m`] further in along its normal (`f64::INFINITY` for a
//! half-space), uniform inside: one extinction coefficient `β_ext(λ) = N ⟨C_ext⟩(λ)` (PHYSICS.md
//! errata, eq. 17). Optionally a vertical boundary splits it into two regions with different droplets
//! and densities ([`SecondRegion`], the paper's cloud–fog boundary of Fig. 9).
//!
//! The presets after the paper's figures are in `presets.rs`.

use glory_optics::solar::SolarSpectrum;

use super::RenderError;

/// A direction as a unit vector.
pub type Vec3 = [f64; 3];

/// The unit vector at `elevation_deg` above the horizon and `azimuth_deg` east of north.
pub fn direction(elevation_deg: f64, azimuth_deg: f64) -> Vec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    [e.cos() * a.sin(), e.cos() * a.cos(), e.sin()]
}

/// The light source's spectrum above the atmosphere.
#[derive(Debug, Clone, PartialEq)]
pub enum SunSpectrum {
    /// A measured or model spectrum (ASTM G173 ETR by default, or the paper's 5700 K blackbody).
    Solar(SolarSpectrum),
    /// Equal energy at every wavelength (1 W m⁻² nm⁻¹): for tests of neutrality.
    Flat,
}

/// The air between the top of the atmosphere and the fog: it reddens the sun.
///
/// Transmittance along the sun's path `T(λ) = exp(−m (τ_R(λ) + τ_A(λ)))`: `τ_R` the Rayleigh optical
/// depth of Bodhaine et al. (1999) above the observer's altitude (molecular scale height, optics'
/// `rayleigh`), `τ_A` the optical depth above the observer of [`Atmosphere::aerosols`], layers of
/// the seed paper's Table 1 species with their scale heights and their Mie extinction by wavelength
/// (optics' `aerosol`), and `m` the Kasten & Young (1989) relative air mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Atmosphere {
    /// Whether the air attenuates at all (off: the sun reaches the fog as it is above the air).
    pub enabled: bool,
    /// The aerosol layers, each a species with its vertical optical depth at 550 nm from the
    /// ground.
    pub aerosols: Vec<glory_optics::aerosol::AerosolLayer>,
}

impl Default for Atmosphere {
    /// A clean continental atmosphere (optics' `aerosol::CONTINENTAL_CLEAN`, τ(550 nm) = 0.064).
    fn default() -> Self {
        Self {
            enabled: true,
            aerosols: glory_optics::aerosol::CONTINENTAL_CLEAN.to_vec(),
        }
    }
}

/// The sun.
#[derive(Debug, Clone, PartialEq)]
pub struct Sun {
    /// Elevation above the horizon, degrees (0 < e < 90; the glory needs the sun behind and above).
    pub elevation_deg: f64,
    /// Azimuth east of north, degrees.
    pub azimuth_deg: f64,
    /// Angular diameter, degrees (0.533° mean; 0 for a point sun).
    pub angular_diameter_deg: f64,
    /// Spectrum above the atmosphere.
    pub spectrum: SunSpectrum,
}

/// The observer, whose silhouette casts the spectre's shadow.
#[derive(Debug, Clone, PartialEq)]
pub struct Observer {
    /// Altitude of the eye above sea level, m (for the air above it).
    pub altitude_m: f64,
    /// The silhouette, or `None` for no shadow.
    pub silhouette: Option<Silhouette>,
    /// More parts of the silhouette (an aircraft's wings and tail), each an ellipse; their shadows
    /// add up (a point of the disk hidden by any part is hidden).
    pub more_silhouettes: Vec<Silhouette>,
}

/// The observer's silhouette seen from the sun: an ellipse in the plane perpendicular to the sun's
/// rays, of full width `width_m` (horizontal, across the sun's rays) and full length `height_m`
/// (vertical, foreshortened by `cos(elevation)` in that plane; or, when `lying`, horizontal along the
/// sun's azimuth, foreshortened by `sin(elevation)`: an aircraft's wings), centred
/// `centre_below_eye_m` below the eye.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Silhouette {
    /// Full width, m.
    pub width_m: f64,
    /// Full height, m.
    pub height_m: f64,
    /// How far below the eye the ellipse's centre is, m (0: centred on the eye).
    pub centre_below_eye_m: f64,
    /// Whether `height_m` lies horizontally along the sun's azimuth instead of standing up.
    pub lying: bool,
}

impl Default for Silhouette {
    /// A standing person, 1.8 m × 0.5 m, the eye 0.8 m above the body's middle.
    fn default() -> Self {
        Self {
            width_m: 0.5,
            height_m: 1.8,
            centre_below_eye_m: 0.8,
            lying: false,
        }
    }
}

/// How dense the fog is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Density {
    /// Number concentration, droplets per cm³: β_ext(λ) = N ⟨C_ext⟩(λ).
    NumberPerCm3(f64),
    /// Meteorological visibility, m, at 550 nm: β_ext(550 nm) = ln(1/0.02) / V = 3.912 / V
    /// (Koschmieder, 2 % contrast threshold); N follows from ⟨C_ext⟩(550 nm).
    VisibilityM(f64),
}

/// The fog layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fog {
    /// Depth of the top below the eye, m, measured vertically (> 0).
    pub top_below_eye_m: f64,
    /// Thickness of the slab along its normal, m (`f64::INFINITY`: a half-space).
    pub depth_m: f64,
    /// Density.
    pub density: Density,
    /// Tilt of the top from the horizontal, degrees (0: flat; up to 30): a sloping cloud sea, so the
    /// shadow's shape distorts with it.
    pub tilt_deg: f64,
    /// The azimuth the top slopes down towards, degrees east of north.
    pub tilt_azimuth_deg: f64,
    /// A second region beyond a vertical boundary, with its own droplets and density.
    pub second: Option<SecondRegion>,
}

/// The part of the fog beyond a vertical plane: the points `p` with `p·b̂ > offset_m`, `b̂` the
/// horizontal unit vector at `azimuth_deg`. A view ray belongs to the region where it enters the fog
/// (the glory comes from the first few optical depths, metres to tens of metres inside; rays that
/// cross the boundary within them are the approximation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondRegion {
    /// Azimuth of the boundary's normal `b̂`, degrees east of north.
    pub azimuth_deg: f64,
    /// Distance of the boundary from the eye along `b̂`, m.
    pub offset_m: f64,
    /// Density of the second region.
    pub density: Density,
}

impl SecondRegion {
    /// The boundary's horizontal unit normal.
    pub fn normal(&self) -> Vec3 {
        direction(0.0, self.azimuth_deg)
    }
}

/// The camera: a pinhole (rectilinear) projection, with an optional linear polariser in front.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// A linear polariser's transmission axis, degrees anticlockwise from the picture's horizontal
    /// (`None`: no polariser). It passes `½ I [1 − DoLP cos 2(φ − ψ)]` of singly scattered light
    /// whose scattering plane lies at φ in the picture (`lib.rs`), and half of unpolarised light.
    pub polariser_deg: Option<f64>,
    /// Viewing direction; `None` looks at the antisolar point.
    pub direction: Option<Vec3>,
    /// Horizontal field of view, degrees (0 < f < 170).
    pub fov_deg: f64,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

/// Exposure: how linear radiance maps to display values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exposure {
    /// Scale so that the luminance at `percentile` (0–100) of the image maps to `target` (linear).
    Auto {
        /// Percentile of pixel luminance, 0–100.
        percentile: f64,
        /// Linear display value it maps to.
        target: f64,
    },
    /// Multiply the radiance relative to the white (the sun at the fog's top, Y = 1) by this.
    Fixed(f64),
}

impl Default for Exposure {
    /// The 99th percentile of luminance maps to 0.9.
    fn default() -> Self {
        Self::Auto {
            percentile: 99.0,
            target: 0.9,
        }
    }
}

/// Which light the picture's white is (`colour.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WhitePoint {
    /// The sunlight at the fog's top, reddened by the air: a sunlit white cloud is neutral, as the
    /// eye adapted to that light sees it (a low sun's warmth is removed). For the glory's own
    /// colours, compared across sun elevations.
    #[default]
    Sunlight,
    /// Daylight D65 (no adaptation): the reddened sunlight keeps its warmth, as a camera set to
    /// daylight white balance records it. For how the scene looks at a low sun.
    D65,
}

/// How higher orders of scattering are approximated (see `light.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MultipleScattering {
    /// Single scattering only.
    Off,
    /// A Lambertian diffuse term from the two-stream reflectance of the slab, less its first order,
    /// the same for every sun and view: kept to compare with; about half the true fill at a low sun.
    TwoStream,
    /// Adding–doubling per wavelength from the table's phase function, δ-M scaled, less its own
    /// first order (`multiple.rs`): depends on the sun's and the view's angles, conserves energy.
    AddingDoubling,
}

/// Everything the renderer needs besides the droplet table.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub sun: Sun,
    pub atmosphere: Atmosphere,
    pub observer: Observer,
    pub fog: Fog,
    pub camera: Camera,
    pub exposure: Exposure,
    /// The picture's white.
    pub white: WhitePoint,
    pub multiple_scattering: MultipleScattering,
}

impl Scene {
    /// Unit vector towards the sun.
    pub fn sun_direction(&self) -> Vec3 {
        direction(self.sun.elevation_deg, self.sun.azimuth_deg)
    }

    /// The fog top's upward unit normal.
    pub fn fog_normal(&self) -> Vec3 {
        let t = self.fog.tilt_deg.to_radians();
        let a = self.fog.tilt_azimuth_deg.to_radians();
        // Tilted so that the top falls away towards the tilt azimuth.
        [t.sin() * a.sin(), t.sin() * a.cos(), t.cos()]
    }

    /// The camera's viewing direction (the antisolar point unless set).
    pub fn view_direction(&self) -> Vec3 {
        self.camera.direction.unwrap_or_else(|| {
            let s = self.sun_direction();
            [-s[0], -s[1], -s[2]]
        })
    }

    /// The largest scattering-angle offset from backscatter, γ = 180° − θ, that any pixel sees,
    /// degrees: the angle from the antisolar point to the farthest image corner.
    pub fn max_gamma_deg(&self) -> f64 {
        let c = &self.camera;
        let half_w = (c.fov_deg.to_radians() / 2.0).tan();
        let half_h = half_w * c.height as f64 / c.width as f64;
        let corner = (half_w * half_w + half_h * half_h)
            .sqrt()
            .atan()
            .to_degrees();
        let v = self.view_direction();
        let a = self.sun_direction().map(|x| -x);
        let off = (v[0] * a[0] + v[1] * a[1] + v[2] * a[2])
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        // A camera on the antisolar point has off = 0 up to rounding (acos near 1 turns 1e-16 into
        // 1e-6°), which would give equal scenes different angle grids and so different tables.
        let off = if off < 1e-4 { 0.0 } else { off };
        (corner + off).min(180.0)
    }

    /// Check every field's domain; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), RenderError> {
        let check = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(RenderError(format!(
                    "{name} {v} is out of range ({lo} to {hi})"
                )))
            }
        };
        check("sun elevation (deg)", self.sun.elevation_deg, 0.5, 89.5)?;
        check("sun azimuth (deg)", self.sun.azimuth_deg, -360.0, 360.0)?;
        check(
            "sun angular diameter (deg)",
            self.sun.angular_diameter_deg,
            0.0,
            2.0,
        )?;
        check(
            "observer altitude (m)",
            self.observer.altitude_m,
            -400.0,
            8000.0,
        )?;
        check(
            "fog top below the eye (m)",
            self.fog.top_below_eye_m,
            0.01,
            1e5,
        )?;
        if self.fog.depth_m.is_nan() || self.fog.depth_m <= 0.0 {
            return Err(RenderError(format!(
                "fog depth {} m must be positive (or infinite)",
                self.fog.depth_m
            )));
        }
        let density = |d: Density| match d {
            Density::NumberPerCm3(n) => check("droplet number concentration (cm⁻³)", n, 1e-6, 1e5),
            Density::VisibilityM(v) => check("visibility (m)", v, 1.0, 1e6),
        };
        density(self.fog.density)?;
        check("fog tilt (deg)", self.fog.tilt_deg, 0.0, 30.0)?;
        check(
            "fog tilt azimuth (deg)",
            self.fog.tilt_azimuth_deg,
            -360.0,
            360.0,
        )?;
        if let Some(r) = &self.fog.second {
            density(r.density)?;
            check("boundary azimuth (deg)", r.azimuth_deg, -360.0, 360.0)?;
            check("boundary offset (m)", r.offset_m, -1e6, 1e6)?;
        }
        let n = self.fog_normal();
        let s = self.sun_direction();
        if n[0] * s[0] + n[1] * s[1] + n[2] * s[2] < 0.01 {
            return Err(RenderError(
                "the sun does not shine on the fog's top (its tilt faces away from the sun)".into(),
            ));
        }
        check("field of view (deg)", self.camera.fov_deg, 0.01, 170.0)?;
        if let Some(p) = self.camera.polariser_deg {
            check("polariser angle (deg)", p, -360.0, 360.0)?;
        }
        check("width (px)", self.camera.width as f64, 1.0, 16384.0)?;
        check("height (px)", self.camera.height as f64, 1.0, 16384.0)?;
        for s in self
            .observer
            .silhouette
            .iter()
            .chain(&self.observer.more_silhouettes)
        {
            check("silhouette width (m)", s.width_m, 0.0, 100.0)?;
            check("silhouette height (m)", s.height_m, 0.0, 100.0)?;
            check(
                "silhouette centre below eye (m)",
                s.centre_below_eye_m,
                -100.0,
                100.0,
            )?;
        }
        if let Some(d) = self.camera.direction {
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if (n - 1.0).abs() >= 1e-6 || n.is_nan() {
                return Err(RenderError(format!(
                    "camera direction {d:?} is not a unit vector"
                )));
            }
        }
        match self.exposure {
            Exposure::Auto { percentile, target } => {
                check("exposure percentile", percentile, 0.0, 100.0)?;
                check("exposure target", target, 1e-6, 1e6)?;
            }
            Exposure::Fixed(k) => check("exposure", k, 0.0, 1e12)?,
        }
        Ok(())
    }
}
