//! The table key: everything that determines a table's contents, and the id derived from it.
//!
//! Two keys that describe the same request give the same [`TableKey::canonical_bytes`] and so the
//! same [`TableId`]; the rules are in SPEC.md §7.2. The key holds plain numbers only: presets are
//! expanded and `start:stop:count` grids listed by the caller (see [`crate::Grid`]) before keying.
//!
//! A key has exactly the fields of SPEC.md §7.1: an unknown field anywhere in it is refused when
//! deserialising (JSON or MessagePack), because the id could not account for it.

use std::fmt;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::canonical::Value;

/// Everything a table depends on. Units are in the field names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableKey {
    /// The droplet size distribution, already expanded from any preset.
    pub distribution: DistributionSpec,
    /// Vacuum wavelengths in nm, strictly increasing.
    pub wavelengths_nm: Vec<f64>,
    /// Refractive index of the droplets.
    pub index: IndexModel,
    /// Real refractive index of the surrounding medium (1.0 for vacuum; air ≈ 1.00027).
    pub medium_index: f64,
    /// Scattering angles in degrees, strictly increasing, within [0, 180].
    pub angles_deg: Vec<f64>,
    /// Requested relative accuracy of the tabulated quantities.
    pub tolerance: f64,
    /// Storage precision of the table's arrays.
    pub precision: Precision,
    /// Version of the engine that computes tables: a new engine gives new ids.
    pub engine_version: String,
}

/// A droplet number size distribution n(r), radii in µm. It need not be normalised: tables hold
/// per-droplet averages, so only its shape matters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DistributionSpec {
    /// Hansen & Travis (1974, eq. 2.56) gamma distribution,
    /// n(r) ∝ r^((1 − 3 veff)/veff) · exp(−r / (reff · veff)), truncated to [rmin, rmax].
    Gamma {
        reff_um: f64,
        veff: f64,
        rmin_um: f64,
        rmax_um: f64,
    },
    /// Deirmendjian's (1969) modified gamma distribution in its mode-radius form,
    /// n(r) ∝ r^alpha · exp(−(alpha/gamma) · (r/rc)^gamma), truncated to [rmin, rmax];
    /// `rc_um` is the mode radius. (Deirmendjian's a, b are a = norm, b = alpha / (gamma rc^gamma).)
    ModifiedGamma {
        rc_um: f64,
        alpha: f64,
        gamma: f64,
        rmin_um: f64,
        rmax_um: f64,
    },
    /// A sum of log-normal modes,
    /// n(r) = Σ wᵢ / (√(2π) · ln σᵢ · r) · exp(−(ln r − ln rgᵢ)² / (2 ln² σᵢ)), truncated to [rmin, rmax].
    /// `rg_um` is the median (geometric mean) radius and `sigma_g` (> 1) the geometric standard
    /// deviation. Weights are relative; the canonical form normalises them to sum 1.
    LogNormal {
        modes: Vec<LogNormalMode>,
        rmin_um: f64,
        rmax_um: f64,
    },
    /// Droplets all of one radius.
    Mono { r_um: f64 },
    /// A weighted sum of number distributions, each normalised to one droplet before weighting.
    /// Weights are relative; the canonical form normalises them to sum 1.
    Mixture { components: Vec<MixtureComponent> },
}

/// One log-normal mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogNormalMode {
    pub weight: f64,
    pub rg_um: f64,
    pub sigma_g: f64,
}

/// One component of a mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureComponent {
    pub weight: f64,
    pub distribution: DistributionSpec,
}

/// The droplets' complex refractive index, convention m = re + i·im with im ≥ 0 absorbing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum IndexModel {
    /// The same index at every wavelength.
    Constant { re: f64, im: f64 },
    /// Liquid water at this temperature, from the engine's water model (part of
    /// `engine_version`).
    Water { temperature_c: f64 },
}

/// Storage precision of a table's data arrays (grids are always f64).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    /// Bytes per stored element.
    pub fn size(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }

    /// `"f32"` or `"f64"`, as in the file and the canonical key.
    pub fn as_str(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The version tag inside every canonical key; a change to the canonical rules changes it.
pub const KEY_SCHEMA: &str = "glory-key/1";

/// Why a key is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyError {
    #[error("key field {field}: {reason}")]
    Invalid { field: String, reason: String },
}

fn bad(field: &str, reason: impl Into<String>) -> KeyError {
    KeyError::Invalid {
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn finite_pos(field: &str, x: f64) -> Result<(), KeyError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(bad(field, format!("must be finite and > 0, got {x}")))
    }
}

fn finite(field: &str, x: f64) -> Result<(), KeyError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(bad(field, format!("must be finite, got {x}")))
    }
}

fn increasing(field: &str, v: &[f64]) -> Result<(), KeyError> {
    if v.is_empty() {
        return Err(bad(field, "must not be empty"));
    }
    for (i, x) in v.iter().enumerate() {
        finite(field, *x)?;
        if i > 0 && *x <= v[i - 1] {
            return Err(bad(
                field,
                format!(
                    "must be strictly increasing, but [{i}] = {x} <= {}",
                    v[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// Longest accepted `engine_version`.
pub const MAX_ENGINE_VERSION_LEN: usize = 256;
/// Deepest accepted nesting of mixtures.
pub const MAX_MIXTURE_DEPTH: usize = 8;

impl TableKey {
    /// Checks every field: finite numbers, strictly increasing grids (wavelengths > 0, angles in
    /// [0, 180]), positive radii with rmin < rmax, im ≥ 0, non-negative weights with a positive
    /// sum, a non-empty `engine_version` of at most 256 bytes.
    pub fn validate(&self) -> Result<(), KeyError> {
        self.distribution.validate("distribution", 0)?;
        increasing("wavelengths_nm", &self.wavelengths_nm)?;
        finite_pos("wavelengths_nm", self.wavelengths_nm[0])?;
        increasing("angles_deg", &self.angles_deg)?;
        let (a0, a1) = (
            self.angles_deg[0],
            self.angles_deg[self.angles_deg.len() - 1],
        );
        if a0 < 0.0 || a1 > 180.0 {
            return Err(bad("angles_deg", "must lie within [0, 180]"));
        }
        match &self.index {
            IndexModel::Constant { re, im } => {
                finite_pos("index.re", *re)?;
                finite("index.im", *im)?;
                if *im < 0.0 {
                    return Err(bad("index.im", "must be >= 0 (im > 0 absorbs)"));
                }
            }
            IndexModel::Water { temperature_c } => finite("index.temperature_c", *temperature_c)?,
        }
        finite_pos("medium_index", self.medium_index)?;
        finite_pos("tolerance", self.tolerance)?;
        if self.engine_version.is_empty() || self.engine_version.len() > MAX_ENGINE_VERSION_LEN {
            return Err(bad("engine_version", "must be 1 to 256 bytes"));
        }
        Ok(())
    }

    /// The canonical bytes (SPEC.md §7.2): sorted-key JSON, no whitespace, numbers rounded to 12
    /// significant digits in `%.11e` form, mixture and log-normal weights normalised to sum 1
    /// and their entries sorted by their own canonical bytes.
    ///
    /// ```
    /// use glory_format::{DistributionSpec, IndexModel, Precision, TableKey};
    /// let key = TableKey {
    ///     distribution: DistributionSpec::Mono { r_um: 10.0 },
    ///     wavelengths_nm: vec![550.0],
    ///     index: IndexModel::Constant { re: 1.33, im: 0.0 },
    ///     medium_index: 1.0,
    ///     angles_deg: vec![0.0, 180.0],
    ///     tolerance: 1e-6,
    ///     precision: Precision::F32,
    ///     engine_version: "glory-optics 0.1.0".into(),
    /// };
    /// assert_eq!(
    ///     String::from_utf8(key.canonical_bytes()).unwrap(),
    ///     concat!(
    ///         r#"{"angles_deg":[0.00000000000e+00,1.80000000000e+02],"#,
    ///         r#""distribution":{"kind":"mono","r_um":1.00000000000e+01},"#,
    ///         r#""engine_version":"glory-optics 0.1.0","#,
    ///         r#""index":{"im":0.00000000000e+00,"kind":"constant","re":1.33000000000e+00},"#,
    ///         r#""medium_index":1.00000000000e+00,"precision":"f32","schema":"glory-key/1","#,
    ///         r#""tolerance":1.00000000000e-06,"wavelengths_nm":[5.50000000000e+02]}"#,
    ///     )
    /// );
    /// assert_eq!(
    ///     key.id().as_str(),
    ///     "b3a4b46ee436d7cb41e9058fcb5f621cc3cd041fa0b8cb1335297080915380f0"
    /// );
    /// ```
    pub fn canonical_bytes(&self) -> Vec<u8> {
        self.canonical_value().to_bytes()
    }

    /// The canonical form as a [`Value`] tree.
    pub fn canonical_value(&self) -> Value {
        let nums = |v: &[f64]| Value::Arr(v.iter().map(|x| Value::Num(*x)).collect());
        let index = match &self.index {
            IndexModel::Constant { re, im } => Value::obj([
                ("kind", Value::Str("constant".into())),
                ("re", Value::Num(*re)),
                ("im", Value::Num(*im)),
            ]),
            IndexModel::Water { temperature_c } => Value::obj([
                ("kind", Value::Str("water".into())),
                ("temperature_c", Value::Num(*temperature_c)),
            ]),
        };
        Value::obj([
            ("schema", Value::Str(KEY_SCHEMA.into())),
            ("distribution", self.distribution.canonical_value()),
            ("wavelengths_nm", nums(&self.wavelengths_nm)),
            ("index", index),
            ("medium_index", Value::Num(self.medium_index)),
            ("angles_deg", nums(&self.angles_deg)),
            ("tolerance", Value::Num(self.tolerance)),
            ("precision", Value::Str(self.precision.as_str().into())),
            ("engine_version", Value::Str(self.engine_version.clone())),
        ])
    }

    /// The table id: lowercase hex SHA-256 of [`TableKey::canonical_bytes`].
    pub fn id(&self) -> TableId {
        let digest = Sha256::digest(self.canonical_bytes());
        TableId(hex(&digest))
    }
}

/// Normalises weights to sum 1 (summed in the order given) and sorts the entries by their
/// canonical bytes, so that order and scale of weights do not change the id.
fn weighted_canonical(entries: Vec<(f64, Value)>) -> Value {
    let total: f64 = entries.iter().map(|(w, _)| *w).sum();
    let mut items: Vec<(Vec<u8>, Value)> = entries
        .into_iter()
        .map(|(w, v)| {
            let w = if total > 0.0 && total.is_finite() {
                w / total
            } else {
                w
            };
            let mut obj = match v {
                Value::Obj(m) => m,
                _ => unreachable!("weighted entries are objects"),
            };
            obj.insert("weight".into(), Value::Num(w));
            let v = Value::Obj(obj);
            (v.to_bytes(), v)
        })
        .collect();
    items.sort_by(|a, b| a.0.cmp(&b.0));
    Value::Arr(items.into_iter().map(|(_, v)| v).collect())
}

impl DistributionSpec {
    fn kind(&self) -> &'static str {
        match self {
            DistributionSpec::Gamma { .. } => "gamma",
            DistributionSpec::ModifiedGamma { .. } => "modified_gamma",
            DistributionSpec::LogNormal { .. } => "log_normal",
            DistributionSpec::Mono { .. } => "mono",
            DistributionSpec::Mixture { .. } => "mixture",
        }
    }

    fn canonical_value(&self) -> Value {
        let kind = ("kind", Value::Str(self.kind().into()));
        match self {
            DistributionSpec::Gamma {
                reff_um,
                veff,
                rmin_um,
                rmax_um,
            } => Value::obj([
                kind,
                ("reff_um", Value::Num(*reff_um)),
                ("veff", Value::Num(*veff)),
                ("rmin_um", Value::Num(*rmin_um)),
                ("rmax_um", Value::Num(*rmax_um)),
            ]),
            DistributionSpec::ModifiedGamma {
                rc_um,
                alpha,
                gamma,
                rmin_um,
                rmax_um,
            } => Value::obj([
                kind,
                ("rc_um", Value::Num(*rc_um)),
                ("alpha", Value::Num(*alpha)),
                ("gamma", Value::Num(*gamma)),
                ("rmin_um", Value::Num(*rmin_um)),
                ("rmax_um", Value::Num(*rmax_um)),
            ]),
            DistributionSpec::LogNormal {
                modes,
                rmin_um,
                rmax_um,
            } => {
                let entries = modes
                    .iter()
                    .map(|m| {
                        let v = Value::obj([
                            ("rg_um", Value::Num(m.rg_um)),
                            ("sigma_g", Value::Num(m.sigma_g)),
                        ]);
                        (m.weight, v)
                    })
                    .collect();
                Value::obj([
                    kind,
                    ("modes", weighted_canonical(entries)),
                    ("rmin_um", Value::Num(*rmin_um)),
                    ("rmax_um", Value::Num(*rmax_um)),
                ])
            }
            DistributionSpec::Mono { r_um } => Value::obj([kind, ("r_um", Value::Num(*r_um))]),
            DistributionSpec::Mixture { components } => {
                let entries = components
                    .iter()
                    .map(|c| {
                        (
                            c.weight,
                            Value::obj([("distribution", c.distribution.canonical_value())]),
                        )
                    })
                    .collect();
                Value::obj([kind, ("components", weighted_canonical(entries))])
            }
        }
    }

    fn validate(&self, field: &str, depth: usize) -> Result<(), KeyError> {
        let range = |rmin: f64, rmax: f64| -> Result<(), KeyError> {
            finite_pos(&format!("{field}.rmin_um"), rmin)?;
            finite_pos(&format!("{field}.rmax_um"), rmax)?;
            if rmin >= rmax {
                return Err(bad(field, "needs rmin_um < rmax_um"));
            }
            Ok(())
        };
        let weights = |ws: &mut dyn Iterator<Item = f64>| -> Result<(), KeyError> {
            let mut total = 0.0;
            let mut n = 0;
            for w in ws {
                if !(w.is_finite() && w >= 0.0) {
                    return Err(bad(
                        field,
                        format!("weights must be finite and >= 0, got {w}"),
                    ));
                }
                total += w;
                n += 1;
            }
            if n == 0 || !(total > 0.0 && total.is_finite()) {
                return Err(bad(
                    field,
                    "needs at least one entry and weights with a finite positive sum",
                ));
            }
            Ok(())
        };
        match self {
            DistributionSpec::Gamma {
                reff_um,
                veff,
                rmin_um,
                rmax_um,
            } => {
                finite_pos(&format!("{field}.reff_um"), *reff_um)?;
                finite_pos(&format!("{field}.veff"), *veff)?;
                range(*rmin_um, *rmax_um)
            }
            DistributionSpec::ModifiedGamma {
                rc_um,
                alpha,
                gamma,
                rmin_um,
                rmax_um,
            } => {
                finite_pos(&format!("{field}.rc_um"), *rc_um)?;
                finite_pos(&format!("{field}.alpha"), *alpha)?;
                finite_pos(&format!("{field}.gamma"), *gamma)?;
                range(*rmin_um, *rmax_um)
            }
            DistributionSpec::LogNormal {
                modes,
                rmin_um,
                rmax_um,
            } => {
                weights(&mut modes.iter().map(|m| m.weight))?;
                for m in modes {
                    finite_pos(&format!("{field}.rg_um"), m.rg_um)?;
                    if !(m.sigma_g.is_finite() && m.sigma_g > 1.0) {
                        return Err(bad(field, "sigma_g must be finite and > 1"));
                    }
                }
                range(*rmin_um, *rmax_um)
            }
            DistributionSpec::Mono { r_um } => finite_pos(&format!("{field}.r_um"), *r_um),
            DistributionSpec::Mixture { components } => {
                if depth >= MAX_MIXTURE_DEPTH {
                    return Err(bad(field, "mixtures nested too deeply"));
                }
                weights(&mut components.iter().map(|c| c.weight))?;
                for c in components {
                    c.distribution
                        .validate(&format!("{field}.components"), depth + 1)?;
                }
                Ok(())
            }
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// A table id: 64 lowercase hex digits (a SHA-256). Safe to use as a file or object name,
/// because [`TableId::parse`] accepts nothing else.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct TableId(String);

/// Why a string is not a table id.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a table id is 64 lowercase hex digits [0-9a-f], got {len} bytes{}", if *.bad_char { " with other characters" } else { "" })]
pub struct BadTableId {
    pub len: usize,
    pub bad_char: bool,
}

impl TableId {
    /// Accepts exactly 64 characters from `[0-9a-f]`.
    ///
    /// ```
    /// use glory_format::TableId;
    /// assert!(TableId::parse(&"a".repeat(64)).is_ok());
    /// assert!(TableId::parse(&"A".repeat(64)).is_err());
    /// assert!(TableId::parse("../etc/passwd").is_err());
    /// ```
    pub fn parse(s: &str) -> Result<TableId, BadTableId> {
        let bad_char = !s
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
        if s.len() != 64 || bad_char {
            return Err(BadTableId {
                len: s.len(),
                bad_char,
            });
        }
        Ok(TableId(s.to_string()))
    }

    /// The 64 hex digits.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for TableId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::str::FromStr for TableId {
    type Err = BadTableId;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TableId::parse(s)
    }
}

impl TryFrom<String> for TableId {
    type Error = BadTableId;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        TableId::parse(&s)
    }
}

impl From<TableId> for String {
    fn from(id: TableId) -> String {
        id.0
    }
}
