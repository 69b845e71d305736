//! The particle species of the seed paper's Table 1, as named presets with literature values.
//!
//! Liu, Wang, Guan, Wang & Peng (2006), "Realistic modeling and rendering of the glory phenomenon",
//! Table 1, gives for each species a radius range `[r_min, r_max]` (µm) and a height range
//! `[H_min, H_max]` (km), and eq. 10 a density `ρ = exp(−h/H0)` with a per-species scale height `H0`
//! that the paper does not list. This module adds, with citations:
//!
//! * a scale height (or a uniform layer) per species: [`VerticalProfile`];
//! * a default size distribution as plain data: [`DefaultDistribution`] (log-normal modes of OPAC for
//!   the aerosols, gamma distributions for the droplets);
//! * a refractive index `m = n + iκ` (κ ≥ 0 absorbing) relative to air: [`RefractiveIndexModel`].
//!
//! Main sources:
//! * **OPAC**: Hess, Koepke & Schult (1998), "Optical Properties of Aerosols and Clouds: The Software
//!   Package OPAC", Bull. Amer. Meteor. Soc. **79**, 831–844: Table 1b (component log-normal modes, dry,
//!   0 % relative humidity: mode radius `r_mod` of the number distribution and `σ`), Table 4 (the
//!   aerosol types' scale heights `Z`, with `N(h) = N(0) exp(−h/Z)`), and the component refractive
//!   indices at 550 nm (from d'Almeida, Koepke & Shettle 1991 and Shettle & Fenn 1979).
//! * **Black carbon**: Bond & Bergstrom (2006), "Light absorption by carbonaceous particles: an
//!   investigative review", Aerosol Sci. Technol. **40**, 27–67: recommended `m = 1.95 + 0.79i` at 550 nm.
//! * **Droplets**: Hansen & Travis (1974), Space Sci. Rev. **16**, 527–610 (gamma distribution in
//!   `r_eff`, `v_eff`); Mayer, Schröder, Preusker & Schüller (2004), Atmos. Chem. Phys. **4**, 1255–1263
//!   (glories need narrow distributions); the index from [`crate::water`].
//!
//! What was and was not verified in this crate is stated per value. The OPAC modes of WASO, SOOT and
//! INSO were cross-checked against an independent public transcription (0.0212/2.24, 0.0118/2.00,
//! 0.471/2.51); MIAM, SUSO and SSCM are as recalled from Hess et al. (1998) Table 1b and should be
//! re-read against the paper. The smoke preset is a representative choice, not one published row.
//!
//! Architecture invariant: plain data and pure functions; no dependency on
//! `crate::distribution` (the distribution code consumes [`DefaultDistribution`], not the reverse).

use num_complex::Complex64;

use crate::OpticsError;
use crate::water;

/// Temperature at which water droplets' refractive index is evaluated by
/// [`Species::refractive_index`], °C. MiePlot's default (Laven), and typical of glory-producing fog
/// and cloud; use [`Species::refractive_index_at`] for another.
pub const DROPLET_TEMPERATURE_C: f64 = 5.0;

/// Shortest wavelength accepted by [`Species::refractive_index`], nm (the water model's domain).
pub const WAVELENGTH_MIN_NM: f64 = water::WAVELENGTH_MIN_NM;
/// Longest wavelength accepted by [`Species::refractive_index`], nm.
pub const WAVELENGTH_MAX_NM: f64 = water::WAVELENGTH_MAX_NM;

/// One of the seven particle species of the seed paper's Table 1.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Species {
    /// Mineral dust.
    Dust,
    /// Biomass-burning smoke.
    Smoke,
    /// Black carbon (soot).
    BlackCarbon,
    /// Sulfate droplets.
    Sulfate,
    /// Sea salt.
    SeaSalt,
    /// Fog droplets (liquid water).
    Fog,
    /// Cloud droplets (liquid water).
    Cloud,
}

/// A default size distribution, as plain data for `crate::distribution` to build from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DefaultDistribution {
    /// Log-normal number distribution
    /// `n(r) = N / (√(2π) ln σ_g r) · exp(−(ln r − ln r_g)² / (2 ln² σ_g))` (PHYSICS.md errata, eq. 13),
    /// `r_g` the median (mode radius of OPAC) in µm, `σ_g` the geometric standard deviation.
    LogNormal {
        /// Median radius of the number distribution, µm.
        rg_um: f64,
        /// Geometric standard deviation (> 1).
        sigma_g: f64,
    },
    /// Gamma distribution of Hansen & Travis (1974):
    /// `n(r) ∝ r^((1 − 3b)/b) exp(−r/(a b))`, `a = r_eff` (µm), `b = v_eff`.
    Gamma {
        /// Effective radius, µm.
        reff_um: f64,
        /// Effective variance (dimensionless).
        veff: f64,
    },
}

impl DefaultDistribution {
    /// Effective radius `r_eff = ∫ r³ n dr / ∫ r² n dr`, µm. Log-normal: `r_g exp(2.5 ln² σ_g)`
    /// (PHYSICS.md errata; Hansen & Travis 1974).
    pub fn effective_radius_um(&self) -> f64 {
        match *self {
            Self::LogNormal { rg_um, sigma_g } => rg_um * (2.5 * sigma_g.ln().powi(2)).exp(),
            Self::Gamma { reff_um, .. } => reff_um,
        }
    }

    /// Effective variance `v_eff`. Log-normal: `exp(ln² σ_g) − 1`.
    pub fn effective_variance(&self) -> f64 {
        match *self {
            Self::LogNormal { sigma_g, .. } => sigma_g.ln().powi(2).exp() - 1.0,
            Self::Gamma { veff, .. } => veff,
        }
    }
}

/// How a species' number density varies with height within its layer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum VerticalProfile {
    /// `ρ(h) = exp(−h/H0)`, `h` the height above the ground in km (seed paper eq. 10; OPAC's
    /// `N(h) = N(0) exp(−h/Z)`).
    Exponential {
        /// Scale height `H0`, km.
        scale_height_km: f64,
    },
    /// `ρ(h) = 1` in the layer: droplets in a fog or cloud layer, treated as homogeneous as in
    /// plane-parallel cloud models (neither the seed paper nor OPAC gives droplets a scale height).
    Uniform,
}

/// How a species' refractive index depends on wavelength.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RefractiveIndexModel {
    /// The 550 nm value, taken as wavelength-independent over the renderer's 380–780 nm. For the
    /// weakly absorbing aerosols the real part changes by ≲ 0.02 over the visible in OPAC's tables;
    /// acceptable for aerosols, which only dim and redden the glory.
    Constant {
        /// Real part `n` at 550 nm.
        re: f64,
        /// Imaginary part `κ ≥ 0` at 550 nm.
        im: f64,
    },
    /// Liquid water, [`crate::water::water_index`] (IAPWS R9-97 + Hale & Querry 1973).
    Water,
}

/// Everything a species preset holds, as plain data.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SpeciesPreset {
    /// The canonical name, as accepted by [`Species::from_name`].
    pub name: &'static str,
    /// Smallest radius, µm (seed paper Table 1).
    pub radius_min_um: f64,
    /// Largest radius, µm (seed paper Table 1).
    pub radius_max_um: f64,
    /// Bottom of the layer, km above the ground (seed paper Table 1, `H_min`).
    pub height_min_km: f64,
    /// Top of the layer, km above the ground (seed paper Table 1, `H_max`).
    pub height_max_km: f64,
    /// Density against height inside the layer.
    pub profile: VerticalProfile,
    /// Default size distribution.
    pub distribution: DefaultDistribution,
    /// Refractive index model.
    pub index: RefractiveIndexModel,
    /// Where the profile, distribution and index come from.
    pub sources: &'static str,
}

const DUST: SpeciesPreset = SpeciesPreset {
    name: "dust",
    radius_min_um: 0.05,
    radius_max_um: 2.0,
    height_min_km: 0.0,
    height_max_km: 5.0,
    profile: VerticalProfile::Exponential {
        scale_height_km: 2.0,
    },
    distribution: DefaultDistribution::LogNormal {
        rg_um: 0.39,
        sigma_g: 2.0,
    },
    index: RefractiveIndexModel::Constant {
        re: 1.53,
        im: 5.5e-3,
    },
    sources: "OPAC (Hess et al. 1998): mineral accumulation mode MIAM (r_mod 0.39 µm, σ 2.0, Table 1b), \
              desert aerosol type scale height Z = 2 km (Table 4), mineral index 1.53 + 0.0055i at 550 nm",
};

const SMOKE: SpeciesPreset = SpeciesPreset {
    name: "smoke",
    radius_min_um: 0.02,
    radius_max_um: 1.8,
    height_min_km: 0.0,
    height_max_km: 5.0,
    profile: VerticalProfile::Exponential {
        scale_height_km: 8.0,
    },
    distribution: DefaultDistribution::LogNormal {
        rg_um: 0.075,
        sigma_g: 1.7,
    },
    index: RefractiveIndexModel::Constant { re: 1.53, im: 0.02 },
    sources: "representative biomass-burning smoke within the ranges reviewed by Reid et al. (2005, \
              Atmos. Chem. Phys. 5, 799 and 827): count median diameter ≈ 0.15 µm, σ_g ≈ 1.7, \
              m ≈ 1.53 + 0.02i at 550 nm (digits not re-verified against the review); OPAC continental \
              scale height Z = 8 km (Hess et al. 1998, Table 4)",
};

const BLACK_CARBON: SpeciesPreset = SpeciesPreset {
    name: "black_carbon",
    radius_min_um: 0.001,
    radius_max_um: 0.5,
    height_min_km: 0.0,
    height_max_km: 2.0,
    profile: VerticalProfile::Exponential {
        scale_height_km: 8.0,
    },
    distribution: DefaultDistribution::LogNormal {
        rg_um: 0.0118,
        sigma_g: 2.0,
    },
    index: RefractiveIndexModel::Constant { re: 1.95, im: 0.79 },
    sources: "Bond & Bergstrom (2006): m = 1.95 + 0.79i at 550 nm; OPAC soot SOOT (r_mod 0.0118 µm, \
              σ 2.00, Table 1b); OPAC urban / continental scale height Z = 8 km (Table 4)",
};

const SULFATE: SpeciesPreset = SpeciesPreset {
    name: "sulfate",
    radius_min_um: 0.007,
    radius_max_um: 0.7,
    height_min_km: 0.0,
    height_max_km: 10.0,
    profile: VerticalProfile::Exponential {
        scale_height_km: 8.0,
    },
    distribution: DefaultDistribution::LogNormal {
        rg_um: 0.0695,
        sigma_g: 2.03,
    },
    index: RefractiveIndexModel::Constant {
        re: 1.43,
        im: 1.0e-8,
    },
    sources: "OPAC sulfate droplets SUSO (75 % H2SO4; r_mod 0.0695 µm, σ 2.03, Table 1b; \
              m = 1.43 + 1e-8i at 550 nm); OPAC continental scale height Z = 8 km (Table 4)",
};

const SEA_SALT: SpeciesPreset = SpeciesPreset {
    name: "sea_salt",
    radius_min_um: 1.0,
    radius_max_um: 20.0,
    height_min_km: 0.0,
    height_max_km: 2.0,
    profile: VerticalProfile::Exponential {
        scale_height_km: 1.0,
    },
    distribution: DefaultDistribution::LogNormal {
        rg_um: 1.75,
        sigma_g: 2.03,
    },
    index: RefractiveIndexModel::Constant {
        re: 1.50,
        im: 1.0e-8,
    },
    sources: "OPAC sea salt coarse mode SSCM (dry; r_mod 1.75 µm, σ 2.03, Table 1b; m = 1.50 + 1e-8i \
              at 550 nm); OPAC maritime scale height Z = 1 km (Table 4)",
};

const FOG: SpeciesPreset = SpeciesPreset {
    name: "fog",
    radius_min_um: 0.1,
    radius_max_um: 80.0,
    height_min_km: 0.0,
    height_max_km: 0.8,
    profile: VerticalProfile::Uniform,
    distribution: DefaultDistribution::Gamma {
        reff_um: 10.0,
        veff: 0.05,
    },
    index: RefractiveIndexModel::Water,
    sources: "gamma distribution (Hansen & Travis 1974), r_eff 10 µm, v_eff 0.05: narrow, as glories \
              need (Mayer et al. 2004; PHYSICS.md: v_eff 0.1 leaves one weak ring, 0.02 fading rings); \
              water index by IAPWS R9-97 + Hale & Querry (1973); uniform within the layer",
};

const CLOUD: SpeciesPreset = SpeciesPreset {
    name: "cloud",
    radius_min_um: 0.5,
    radius_max_um: 100.0,
    height_min_km: 1.0,
    height_max_km: 2.0,
    profile: VerticalProfile::Uniform,
    distribution: DefaultDistribution::Gamma {
        reff_um: 10.0,
        veff: 0.1,
    },
    index: RefractiveIndexModel::Water,
    sources: "gamma distribution (Hansen & Travis 1974), r_eff 10 µm, v_eff 0.1 (the common \
              climate-model default for water clouds); water index by IAPWS R9-97 + Hale & Querry (1973); \
              uniform within the layer",
};

/// The accepted names, for error messages.
const KNOWN_NAMES: &str = "dust, smoke, black_carbon (soot), sulfate, sea_salt, fog, cloud";

impl Species {
    /// All seven species, in the order of the seed paper's Table 1.
    pub fn all() -> [Species; 7] {
        [
            Self::Dust,
            Self::Smoke,
            Self::BlackCarbon,
            Self::Sulfate,
            Self::SeaSalt,
            Self::Fog,
            Self::Cloud,
        ]
    }

    /// The species of a name: `dust`, `smoke`, `black_carbon` (alias `soot`), `sulfate`, `sea_salt`,
    /// `fog`, `cloud`. Case-insensitive; `-` and spaces are read as `_`.
    pub fn from_name(name: &str) -> Result<Species, OpticsError> {
        let canonical = name.trim().to_ascii_lowercase().replace(['-', ' '], "_");
        match canonical.as_str() {
            "dust" => Ok(Self::Dust),
            "smoke" => Ok(Self::Smoke),
            "black_carbon" | "soot" => Ok(Self::BlackCarbon),
            "sulfate" => Ok(Self::Sulfate),
            "sea_salt" => Ok(Self::SeaSalt),
            "fog" => Ok(Self::Fog),
            "cloud" => Ok(Self::Cloud),
            _ => Err(OpticsError::UnknownName {
                kind: "species",
                name: name.to_owned(),
                known: KNOWN_NAMES,
            }),
        }
    }

    /// The canonical name.
    pub fn name(self) -> &'static str {
        self.preset().name
    }

    /// The full preset.
    pub fn preset(self) -> &'static SpeciesPreset {
        match self {
            Self::Dust => &DUST,
            Self::Smoke => &SMOKE,
            Self::BlackCarbon => &BLACK_CARBON,
            Self::Sulfate => &SULFATE,
            Self::SeaSalt => &SEA_SALT,
            Self::Fog => &FOG,
            Self::Cloud => &CLOUD,
        }
    }

    /// `(r_min, r_max)`, µm (seed paper Table 1).
    pub fn radius_range_um(self) -> (f64, f64) {
        let p = self.preset();
        (p.radius_min_um, p.radius_max_um)
    }

    /// `(H_min, H_max)`, km above the ground (seed paper Table 1).
    pub fn height_range_km(self) -> (f64, f64) {
        let p = self.preset();
        (p.height_min_km, p.height_max_km)
    }

    /// Whether the species is liquid water.
    pub fn is_water(self) -> bool {
        self.preset().index == RefractiveIndexModel::Water
    }

    /// The default size distribution.
    pub fn default_distribution(self) -> DefaultDistribution {
        self.preset().distribution
    }

    /// Relative number density at height `h_km` above the ground (dimensionless):
    ///
    /// * inside the layer `[H_min, H_max]` (inclusive): `exp(−h/H0)` for an exponential profile
    ///   (seed paper eq. 10; `h` measured from the ground, not from `H_min`, so it is 1 only at the
    ///   ground), or `1` for a uniform layer;
    /// * outside it: exactly `0` — the species is absent there.
    ///
    /// `h_km` must be finite (any finite height is accepted).
    pub fn density_profile(self, h_km: f64) -> Result<f64, OpticsError> {
        if !h_km.is_finite() {
            return Err(OpticsError::NonFinite {
                name: "height_km",
                value: h_km,
            });
        }
        let p = self.preset();
        if h_km < p.height_min_km || h_km > p.height_max_km {
            return Ok(0.0);
        }
        Ok(match p.profile {
            VerticalProfile::Exponential { scale_height_km } => (-h_km / scale_height_km).exp(),
            VerticalProfile::Uniform => 1.0,
        })
    }

    /// Refractive index `m = n + iκ` (κ ≥ 0 absorbing) relative to air at `wavelength_nm` (vacuum) in
    /// `[200, 1100]`. Water droplets at [`DROPLET_TEMPERATURE_C`]; aerosols their 550 nm value.
    pub fn refractive_index(self, wavelength_nm: f64) -> Result<Complex64, OpticsError> {
        self.refractive_index_at(wavelength_nm, DROPLET_TEMPERATURE_C)
    }

    /// As [`Self::refractive_index`], with the water temperature `temperature_c` in `[−12, 100]` °C
    /// (checked, and ignored for the aerosols).
    pub fn refractive_index_at(
        self,
        wavelength_nm: f64,
        temperature_c: f64,
    ) -> Result<Complex64, OpticsError> {
        water::check_wavelength(wavelength_nm)?;
        OpticsError::check_range(
            "temperature_c",
            temperature_c,
            water::LIQUID_T_MIN_C,
            water::LIQUID_T_MAX_C,
        )?;
        match self.preset().index {
            RefractiveIndexModel::Constant { re, im } => Ok(Complex64::new(re, im)),
            RefractiveIndexModel::Water => water::water_index(wavelength_nm, temperature_c),
        }
    }
}

impl std::str::FromStr for Species {
    type Err = OpticsError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

impl std::fmt::Display for Species {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
