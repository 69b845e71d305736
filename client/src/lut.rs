//! Tables, from a request to a stored file: the one place where the request strings of the CLI and
//! the HTTP API become a canonical [`TableKey`] and an optics [`TableRequest`], and where the physics
//! result becomes a [`glory_format::Table`].
//!
//! A request ([`TableSpec`]) is written the way people write it — `gamma:reff_um=10,veff=0.1`,
//! `380:780:41`, `water` — or in the structured form of the key. [`prepare`] expands every shorthand
//! (presets, default truncation, grids) into the key *before* hashing it, so equal requests written
//! differently share one id, and validates everything before any Mie work, with errors that name the
//! field (as a JSON pointer) and the allowed range.

use glory_format::{DistributionSpec, Grid, IndexModel, Precision, Table, TableId, TableKey};
use glory_optics::distribution::{Distribution, LogNormalMode, TruncatedDistribution};
use glory_optics::polydisperse::{self, CostEstimate, SizeAveragedTable, TableRequest};
use glory_optics::species::{DefaultDistribution, Species};
use num_complex::Complex64;
use serde::Deserialize;

/// Share of the tolerance allowed to the truncated tails of a distribution when its range is not
/// given: the tails then carry less than `tolerance × TAIL_SHARE` of the number and of the r²-weighted
/// moment.
pub const TAIL_SHARE: f64 = 0.1;

/// Default water temperature, °C, when the index is `water` and none is given.
pub const DEFAULT_TEMPERATURE_C: f64 = 10.0;

/// A field given as a string (the CLI's spelling) or as structured JSON.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum StrOr<T> {
    Str(String),
    Value(T),
}

/// A table request as people write it: the CLI's flags, or a POST body.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// `gamma:reff_um=10,veff=0.1`, `lognormal:rg_um=5,sigma_g=1.2`, `mono:r_um=10`, `preset:fog`, …,
    /// or a structured [`DistributionSpec`].
    pub distribution: StrOr<DistributionSpec>,
    /// `START:STOP:COUNT`, `A,B,C`, or a JSON list, nm.
    pub wavelengths_nm: StrOr<Vec<f64>>,
    /// `START:STOP:COUNT`, `A,B,C`, or a JSON list, degrees.
    pub angles_deg: StrOr<Vec<f64>>,
    /// `water` or `RE+IMi`, or a structured [`IndexModel`].
    pub index: StrOr<IndexModel>,
    /// Water temperature, °C (with `index = water`).
    #[serde(default)]
    pub temperature_c: Option<f64>,
    /// Real index of the medium.
    #[serde(default)]
    pub medium_index: Option<f64>,
    /// Relative accuracy of P11 at every angle and of the cross-sections.
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// `f32` (default) or `f64`.
    #[serde(default)]
    pub precision: Option<Precision>,
}

/// A request that failed validation: which field (a JSON pointer into the request), what is wrong,
/// and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    pub pointer: String,
    pub message: String,
    pub allowed: Option<String>,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let field = self.pointer.trim_start_matches('/');
        write!(f, "{field}: {}", self.message)?;
        if let Some(a) = &self.allowed {
            write!(f, " (allowed: {a})")?;
        }
        Ok(())
    }
}

fn field_err(pointer: &str, message: impl Into<String>, allowed: Option<&str>) -> FieldError {
    FieldError {
        pointer: pointer.into(),
        message: message.into(),
        allowed: allowed.map(str::to_owned),
    }
}

const DIST_ALLOWED: &str = "gamma:reff_um=R,veff=V[,rmin_um=A,rmax_um=B] | gamma:rc_um=R,alpha=A | \
modgamma:rc_um=R,alpha=A,gamma=G | lognormal:rg_um=R,sigma_g=S | lognormal:reff_um=R,veff=V | \
mono:r_um=R | preset:NAME (dust, smoke, black_carbon, sulfate, sea_salt, fog, cloud) | @FILE.json";

/// A prepared request: its canonical key and id, the optics request, and the cost estimate.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub key: TableKey,
    pub id: TableId,
    pub request: TableRequest,
    pub estimate: CostEstimate,
}

/// Expand, validate and key a request; no Mie work is done.
pub fn prepare(spec: &TableSpec) -> Result<Prepared, FieldError> {
    let tolerance = spec.tolerance.unwrap_or(1e-3);
    if !(polydisperse::TOLERANCE_MIN..=polydisperse::TOLERANCE_MAX).contains(&tolerance) {
        return Err(field_err(
            "/tolerance",
            format!("{tolerance} is out of range"),
            Some(&format!(
                "{:e} to {}",
                polydisperse::TOLERANCE_MIN,
                polydisperse::TOLERANCE_MAX
            )),
        ));
    }
    let medium_index = spec.medium_index.unwrap_or(1.0);
    if !(1.0..=3.0).contains(&medium_index) {
        return Err(field_err(
            "/medium_index",
            format!("{medium_index} is out of range"),
            Some("1 to 3"),
        ));
    }
    let wavelengths_nm = grid(
        &spec.wavelengths_nm,
        "/wavelengths_nm",
        100.0,
        100_000.0,
        "100 to 100000 nm",
    )?;
    let angles_deg = grid(
        &spec.angles_deg,
        "/angles_deg",
        0.0,
        180.0,
        "0 to 180 degrees",
    )?;
    let index = index_model(&spec.index, spec.temperature_c)?;
    let distribution = match &spec.distribution {
        StrOr::Str(s) => parse_distribution(s, tolerance * TAIL_SHARE)?,
        StrOr::Value(d) => d.clone(),
    };
    let key = TableKey {
        distribution,
        wavelengths_nm,
        index,
        medium_index,
        angles_deg,
        tolerance,
        precision: spec.precision.unwrap_or(Precision::F32),
        engine_version: glory_optics::ENGINE_VERSION.into(),
    };
    prepare_key(key)
}

/// Validate a key that is already canonical in content (as a stored table's) and derive the optics
/// request from it.
pub fn prepare_key(key: TableKey) -> Result<Prepared, FieldError> {
    key.validate().map_err(|e| {
        let glory_format::KeyError::Invalid { field, reason } = &e;
        // "index.im" → "/index/im", "distribution.modes[0].rg_um" → "/distribution/modes/0/rg_um".
        let pointer = format!("/{}", field.replace(['.', '['], "/").replace(']', ""));
        field_err(&pointer, reason.clone(), None)
    })?;
    let request = TableRequest {
        distribution: truncated(&key.distribution)
            .map_err(|e| field_err("/distribution", e.to_string(), Some(DIST_ALLOWED)))?,
        wavelengths_nm: key.wavelengths_nm.clone(),
        index: match key.index {
            IndexModel::Constant { re, im } => {
                polydisperse::IndexModel::Constant(Complex64::new(re, im))
            }
            IndexModel::Water { temperature_c } => {
                polydisperse::IndexModel::Water { temperature_c }
            }
        },
        medium_index: key.medium_index,
        angles_deg: key.angles_deg.clone(),
        tolerance: key.tolerance,
        max_panels: polydisperse::DEFAULT_MAX_PANELS,
        initial_panel_dx: polydisperse::INITIAL_PANEL_DX,
    };
    let estimate = request.estimate().map_err(|e| {
        let pointer = match &e {
            glory_optics::OpticsError::OutOfRange { name, .. }
            | glory_optics::OpticsError::NonFinite { name, .. } => match *name {
                "wavelengths_nm" | "wavelength_nm" => "/wavelengths_nm",
                "temperature_c" => "/temperature_c",
                "angles_deg" => "/angles_deg",
                "m.re" | "m.im" => "/index",
                "largest size parameter" => "/distribution",
                "medium_index" => "/medium_index",
                "tolerance" => "/tolerance",
                _ => "",
            },
            glory_optics::OpticsError::InvalidList {
                name: "angles_deg", ..
            } => "/angles_deg",
            _ => "",
        };
        field_err(pointer, e.to_string(), None)
    })?;
    let id = key.id();
    Ok(Prepared {
        key,
        id,
        request,
        estimate,
    })
}

/// Compute the table of a prepared request.
pub fn build(
    p: &Prepared,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Table, glory_optics::OpticsError> {
    let t = polydisperse::build(&p.request, progress)?;
    Ok(to_format(p, &t))
}

/// The physics result in the file format's terms.
pub fn to_format(p: &Prepared, t: &SizeAveragedTable) -> Table {
    let w = &t.wavelengths;
    let m = &t.moments;
    Table {
        key: p.key.clone(),
        id: p.id.clone(),
        wavelengths_nm: p.key.wavelengths_nm.clone(),
        angles_deg: p.key.angles_deg.clone(),
        cext_um2: w.iter().map(|w| w.cext_um2).collect(),
        csca_um2: w.iter().map(|w| w.csca_um2).collect(),
        cabs_um2: w.iter().map(|w| w.cabs_um2).collect(),
        ssa: w.iter().map(|w| w.ssa).collect(),
        g: w.iter().map(|w| w.g).collect(),
        cback_um2_sr: w.iter().map(|w| w.cback_um2_sr).collect(),
        p11: w.iter().flat_map(|w| w.p11.iter().copied()).collect(),
        dolp: w.iter().flat_map(|w| w.dolp.iter().copied()).collect(),
        moments: glory_format::Moments {
            mean_radius_um: m.mean_r_um,
            reff_um: m.r_eff_um,
            veff: m.v_eff,
            mean_area_um2: m.cross_section_um2,
            volume_um3: m.volume_um3,
            water_mass_g: Some(m.water_mass_g),
        },
        tolerance: p.key.tolerance,
        error_estimate: t.error_estimate,
        precision: p.key.precision,
    }
}

fn grid(
    v: &StrOr<Vec<f64>>,
    pointer: &str,
    lo: f64,
    hi: f64,
    allowed: &str,
) -> Result<Vec<f64>, FieldError> {
    let values = match v {
        StrOr::Str(s) => Grid::parse(s)
            .map_err(|e| field_err(pointer, e.to_string(), Some("START:STOP:COUNT or A,B,C")))?
            .expand(),
        StrOr::Value(list) => list.clone(),
    };
    if values.is_empty() {
        return Err(field_err(pointer, "empty grid", Some(allowed)));
    }
    for &x in &values {
        if !(lo..=hi).contains(&x) {
            return Err(field_err(
                pointer,
                format!("{x} is out of range"),
                Some(allowed),
            ));
        }
    }
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err(field_err(
            pointer,
            "values must be strictly increasing",
            Some(allowed),
        ));
    }
    Ok(values)
}

fn index_model(
    v: &StrOr<IndexModel>,
    temperature_c: Option<f64>,
) -> Result<IndexModel, FieldError> {
    let t_range = format!(
        "{} to {} °C",
        glory_optics::water::LIQUID_T_MIN_C,
        glory_optics::water::LIQUID_T_MAX_C
    );
    let check_t = |t: f64| {
        if (glory_optics::water::LIQUID_T_MIN_C..=glory_optics::water::LIQUID_T_MAX_C).contains(&t)
        {
            Ok(t)
        } else {
            Err(field_err(
                "/temperature_c",
                format!("{t} is out of range"),
                Some(&t_range),
            ))
        }
    };
    match v {
        StrOr::Str(s) if s.trim().eq_ignore_ascii_case("water") => Ok(IndexModel::Water {
            temperature_c: check_t(temperature_c.unwrap_or(DEFAULT_TEMPERATURE_C))?,
        }),
        StrOr::Str(s) => {
            if temperature_c.is_some() {
                return Err(field_err(
                    "/temperature_c",
                    "only meaningful with index = water",
                    None,
                ));
            }
            let m = parse_complex(s).ok_or_else(|| {
                field_err(
                    "/index",
                    format!("{s:?} is not an index"),
                    Some("water or RE+IMi, e.g. 1.333+1e-8i"),
                )
            })?;
            Ok(IndexModel::Constant { re: m.re, im: m.im })
        }
        StrOr::Value(IndexModel::Water { temperature_c }) => Ok(IndexModel::Water {
            temperature_c: check_t(*temperature_c)?,
        }),
        StrOr::Value(c) => Ok(c.clone()),
    }
}

/// Parse a complex index written `RE+IMi`, `RE-IMi`, `RE` (also with `j`). The sign of the imaginary
/// part is kept, so that a negative one is refused by the domain check rather than silently flipped.
pub fn parse_complex(s: &str) -> Option<Complex64> {
    let t = s.trim();
    let Some(body) = t.strip_suffix(['i', 'j']) else {
        return t.parse::<f64>().ok().map(|re| Complex64::new(re, 0.0));
    };
    // The split is the last sign that is neither leading nor an exponent's.
    let bytes = body.as_bytes();
    let split = (1..bytes.len()).rev().find(|&k| {
        (bytes[k] == b'+' || bytes[k] == b'-') && !matches!(bytes[k - 1], b'e' | b'E')
    })?;
    let re = body[..split].parse::<f64>().ok()?;
    let im = match &body[split..] {
        "+" => 1.0,
        "-" => -1.0,
        text => text.parse::<f64>().ok()?,
    };
    Some(Complex64::new(re, im))
}

/// Parse a distribution string into the expanded, truncated key form; `tail` is the share of the
/// number (and r²-moment) the default truncation may drop.
pub fn parse_distribution(s: &str, tail: f64) -> Result<DistributionSpec, FieldError> {
    let bad = |m: String| field_err("/distribution", m, Some(DIST_ALLOWED));
    let s = s.trim();
    if let Some(path) = s.strip_prefix('@') {
        let text =
            std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read {path}: {e}")))?;
        return serde_json::from_str(&text).map_err(|e| bad(format!("{path}: {e}")));
    }
    let (kind, params) = s
        .split_once(':')
        .ok_or_else(|| bad(format!("{s:?} has no KIND:")))?;
    let kind = kind.trim().to_ascii_lowercase();
    if kind == "preset" {
        let species = Species::from_name(params.trim()).map_err(|e| bad(e.to_string()))?;
        let (lo, hi) = species.radius_range_um();
        let (d, (dlo, dhi)) = match species.default_distribution() {
            DefaultDistribution::Gamma { reff_um, veff } => {
                let d = Distribution::gamma_eff(reff_um, veff).map_err(|e| bad(e.to_string()))?;
                let range = d.default_range(tail).map_err(|e| bad(e.to_string()))?;
                (
                    DistributionSpec::Gamma {
                        reff_um,
                        veff,
                        rmin_um: 0.0,
                        rmax_um: 0.0,
                    },
                    range,
                )
            }
            DefaultDistribution::LogNormal { rg_um, sigma_g } => {
                let d = Distribution::log_normal(rg_um, sigma_g).map_err(|e| bad(e.to_string()))?;
                let range = d.default_range(tail).map_err(|e| bad(e.to_string()))?;
                let modes = vec![glory_format::LogNormalMode {
                    weight: 1.0,
                    rg_um,
                    sigma_g,
                }];
                (
                    DistributionSpec::LogNormal {
                        modes,
                        rmin_um: 0.0,
                        rmax_um: 0.0,
                    },
                    range,
                )
            }
        };
        // The species' own radius range (the paper's Table 1) bounds the tails' default range.
        let (rmin, rmax) = (dlo.max(lo), dhi.min(hi));
        return Ok(match d {
            DistributionSpec::Gamma { reff_um, veff, .. } => DistributionSpec::Gamma {
                reff_um,
                veff,
                rmin_um: rmin,
                rmax_um: rmax,
            },
            DistributionSpec::LogNormal { modes, .. } => DistributionSpec::LogNormal {
                modes,
                rmin_um: rmin,
                rmax_um: rmax,
            },
            other => other,
        });
    }
    let mut kv = std::collections::BTreeMap::new();
    for part in params.split(',').filter(|p| !p.trim().is_empty()) {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| bad(format!("{part:?} is not KEY=VALUE")))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("{k}={v:?} is not a number")))?;
        if !v.is_finite() {
            return Err(bad(format!("{k} must be finite")));
        }
        if kv.insert(k.trim().to_ascii_lowercase(), v).is_some() {
            return Err(bad(format!("{k} given twice")));
        }
    }
    let mut take = |k: &str| kv.remove(k);
    let (dist, spec_of): (Distribution, Box<dyn Fn(f64, f64) -> DistributionSpec>) = match kind
        .as_str()
    {
        "gamma" => {
            let (reff, veff) = match (take("reff_um"), take("veff"), take("rc_um"), take("alpha")) {
                (Some(r), Some(v), None, None) => (r, v),
                (None, None, Some(rc), Some(a)) => {
                    glory_optics::distribution::gamma_eff_from_shape(rc, a)
                }
                _ => {
                    return Err(bad(
                        "gamma needs reff_um and veff, or rc_um and alpha".into()
                    ));
                }
            };
            let d = Distribution::gamma_eff(reff, veff).map_err(|e| bad(e.to_string()))?;
            (
                d,
                Box::new(move |lo, hi| DistributionSpec::Gamma {
                    reff_um: reff,
                    veff,
                    rmin_um: lo,
                    rmax_um: hi,
                }),
            )
        }
        "modgamma" | "modified_gamma" => {
            let (Some(rc), Some(alpha), Some(gamma)) =
                (take("rc_um"), take("alpha"), take("gamma"))
            else {
                return Err(bad("modgamma needs rc_um, alpha and gamma".into()));
            };
            let d =
                Distribution::modified_gamma(rc, alpha, gamma).map_err(|e| bad(e.to_string()))?;
            (
                d,
                Box::new(move |lo, hi| DistributionSpec::ModifiedGamma {
                    rc_um: rc,
                    alpha,
                    gamma,
                    rmin_um: lo,
                    rmax_um: hi,
                }),
            )
        }
        "lognormal" => {
            let (rg, sigma) = match (
                take("rg_um"),
                take("sigma_g"),
                take("reff_um"),
                take("veff"),
            ) {
                (Some(r), Some(s), None, None) => (r, s),
                (None, None, Some(r), Some(v)) => {
                    if v <= 0.0 {
                        return Err(bad("veff must be positive".into()));
                    }
                    glory_optics::distribution::log_normal_median_from_eff(r, v)
                }
                _ => {
                    return Err(bad(
                        "lognormal needs rg_um and sigma_g, or reff_um and veff".into(),
                    ));
                }
            };
            let d = Distribution::log_normal(rg, sigma).map_err(|e| bad(e.to_string()))?;
            let modes = vec![glory_format::LogNormalMode {
                weight: 1.0,
                rg_um: rg,
                sigma_g: sigma,
            }];
            (
                d,
                Box::new(move |lo, hi| DistributionSpec::LogNormal {
                    modes: modes.clone(),
                    rmin_um: lo,
                    rmax_um: hi,
                }),
            )
        }
        "mono" => {
            let Some(r) = take("r_um") else {
                return Err(bad("mono needs r_um".into()));
            };
            Distribution::mono(r).map_err(|e| bad(e.to_string()))?;
            if let Some(k) = kv.keys().next() {
                return Err(bad(format!("unknown parameter {k} for mono")));
            }
            return Ok(DistributionSpec::Mono { r_um: r });
        }
        other => return Err(bad(format!("unknown distribution kind {other:?}"))),
    };
    let (rmin, rmax) = (take("rmin_um"), take("rmax_um"));
    if let Some(k) = kv.keys().next() {
        return Err(bad(format!("unknown parameter {k} for {kind}")));
    }
    let (lo, hi) = match (rmin, rmax) {
        (Some(a), Some(b)) => (a, b),
        (a, b) => {
            let (dlo, dhi) = dist.default_range(tail).map_err(|e| bad(e.to_string()))?;
            (a.unwrap_or(dlo), b.unwrap_or(dhi))
        }
    };
    Ok(spec_of(lo, hi))
}

/// The optics distribution of a key's distribution, truncated as the key says.
pub fn truncated(
    spec: &DistributionSpec,
) -> Result<TruncatedDistribution, glory_optics::OpticsError> {
    let (d, lo, hi) = untruncated(spec)?;
    d.truncate(lo, hi)
}

/// The untruncated distribution and its range (a mixture's range is the union of its components').
fn untruncated(
    spec: &DistributionSpec,
) -> Result<(Distribution, f64, f64), glory_optics::OpticsError> {
    Ok(match spec {
        DistributionSpec::Gamma {
            reff_um,
            veff,
            rmin_um,
            rmax_um,
        } => (
            Distribution::gamma_eff(*reff_um, *veff)?,
            *rmin_um,
            *rmax_um,
        ),
        DistributionSpec::ModifiedGamma {
            rc_um,
            alpha,
            gamma,
            rmin_um,
            rmax_um,
        } => (
            Distribution::modified_gamma(*rc_um, *alpha, *gamma)?,
            *rmin_um,
            *rmax_um,
        ),
        DistributionSpec::LogNormal {
            modes,
            rmin_um,
            rmax_um,
        } => (
            Distribution::log_normal_modes(
                modes
                    .iter()
                    .map(|m| LogNormalMode {
                        weight: m.weight,
                        r_g_um: m.rg_um,
                        sigma_g: m.sigma_g,
                    })
                    .collect(),
            )?,
            *rmin_um,
            *rmax_um,
        ),
        DistributionSpec::Mono { r_um } => (Distribution::mono(*r_um)?, *r_um, *r_um),
        DistributionSpec::Mixture { components } => {
            let mut parts = Vec::new();
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for c in components {
                let (d, a, b) = untruncated(&c.distribution)?;
                lo = lo.min(a);
                hi = hi.max(b);
                parts.push((c.weight, d));
            }
            (Distribution::mixture(parts)?, lo, hi)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(d: &str, w: &str, a: &str, index: &str) -> TableSpec {
        TableSpec {
            distribution: StrOr::Str(d.into()),
            wavelengths_nm: StrOr::Str(w.into()),
            angles_deg: StrOr::Str(a.into()),
            index: StrOr::Str(index.into()),
            temperature_c: None,
            medium_index: None,
            tolerance: None,
            precision: None,
        }
    }

    #[test]
    fn equal_requests_written_differently_share_an_id() {
        let a = prepare(&spec(
            "gamma:reff_um=10,veff=0.1",
            "380:780:41",
            "150:180:601",
            "water",
        ))
        .unwrap();
        let b = prepare(&spec(
            "gamma: veff=0.100, reff_um=10.0",
            "380:780:41",
            "150:180:601",
            "WATER",
        ))
        .unwrap();
        assert_eq!(a.id, b.id);
        let list = (0..41)
            .map(|i| format!("{}", 380 + 10 * i))
            .collect::<Vec<_>>()
            .join(",");
        let c = prepare(&spec(
            "gamma:reff_um=10,veff=0.1",
            &list,
            "150:180:601",
            "water",
        ))
        .unwrap();
        assert_eq!(a.id, c.id);
        // The paper's (r_c, α) form of the same gamma.
        let (rc, alpha) = glory_optics::distribution::gamma_shape_from_eff(10.0, 0.1);
        let d = prepare(&spec(
            &format!("gamma:rc_um={rc},alpha={alpha}"),
            "380:780:41",
            "150:180:601",
            "water",
        ))
        .unwrap();
        assert_eq!(a.id, d.id);
        // A preset and its expansion.
        let fog = prepare(&spec("preset:fog", "550", "180", "water")).unwrap();
        let DistributionSpec::Gamma {
            reff_um,
            veff,
            rmin_um,
            rmax_um,
        } = fog.key.distribution.clone()
        else {
            panic!()
        };
        let e = prepare(&spec(
            &format!("gamma:reff_um={reff_um},veff={veff},rmin_um={rmin_um},rmax_um={rmax_um}"),
            "550",
            "180",
            "water",
        ))
        .unwrap();
        assert_eq!(fog.id, e.id);
    }

    #[test]
    fn different_requests_get_different_ids() {
        let base = prepare(&spec("gamma:reff_um=10,veff=0.1", "550", "180", "water")).unwrap();
        for other in [
            spec("gamma:reff_um=10.001,veff=0.1", "550", "180", "water"),
            spec("gamma:reff_um=10,veff=0.1", "551", "180", "water"),
            spec("gamma:reff_um=10,veff=0.1", "550", "179.99", "water"),
            spec("gamma:reff_um=10,veff=0.1", "550", "180", "1.333"),
        ] {
            assert_ne!(prepare(&other).unwrap().id, base.id);
        }
        let mut t = spec("gamma:reff_um=10,veff=0.1", "550", "180", "water");
        t.temperature_c = Some(20.0);
        assert_ne!(prepare(&t).unwrap().id, base.id);
    }

    #[test]
    fn bad_fields_are_named() {
        let cases = [
            (
                spec("gamma:reff_um=10", "550", "180", "water"),
                "/distribution",
            ),
            (spec("weibull:k=1", "550", "180", "water"), "/distribution"),
            (
                spec("gamma:reff_um=10,veff=0.1", "550:500", "180", "water"),
                "/wavelengths_nm",
            ),
            (
                spec("gamma:reff_um=10,veff=0.1", "550", "0:190:3", "water"),
                "/angles_deg",
            ),
            (
                spec("gamma:reff_um=10,veff=0.1", "550", "180", "glass"),
                "/index",
            ),
            (
                spec("gamma:reff_um=10,veff=0.1", "2000", "180", "water"),
                "/wavelengths_nm",
            ),
            (
                spec("gamma:reff_um=10,veff=0.1", "550", "180", "1.5-0.1i"),
                "/index/im",
            ),
            (spec("mono:r_um=5000", "300", "180", "1.5"), "/distribution"),
        ];
        for (s, pointer) in cases {
            let e = prepare(&s).unwrap_err();
            assert_eq!(e.pointer, pointer, "{e}");
        }
    }
}
