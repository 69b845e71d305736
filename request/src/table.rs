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
use glory_optics::polydisperse::{self, CostEstimate, SizeAveragedTable, TableRequest};
use num_complex::Complex64;
use serde::Deserialize;

use crate::distribution::{DIST_ALLOWED, parse_distribution, truncated};
use crate::field_error::{FieldError, field_err};
use crate::number::{short, short_numbers};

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

/// A checked table request: its canonical key and id, the optics request, and the cost estimate.
#[derive(Debug, Clone)]
pub struct TablePlan {
    pub key: TableKey,
    pub id: TableId,
    pub request: TableRequest,
    pub estimate: CostEstimate,
}

/// Expand, validate and key a request; no Mie work is done.
pub fn prepare(spec: &TableSpec) -> Result<TablePlan, FieldError> {
    let tolerance = spec.tolerance.unwrap_or(1e-3);
    if !(polydisperse::TOLERANCE_MIN..=polydisperse::TOLERANCE_MAX).contains(&tolerance) {
        return Err(field_err(
            "/tolerance",
            format!("{} is out of range", short(tolerance)),
            Some(&format!(
                "{} to {}",
                short(polydisperse::TOLERANCE_MIN),
                short(polydisperse::TOLERANCE_MAX)
            )),
        ));
    }
    let medium_index = spec.medium_index.unwrap_or(1.0);
    if !(1.0..=3.0).contains(&medium_index) {
        return Err(field_err(
            "/medium_index",
            format!("{} is out of range", short(medium_index)),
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
pub fn prepare_key(key: TableKey) -> Result<TablePlan, FieldError> {
    key.validate().map_err(|e| {
        let glory_format::KeyError::Invalid { field, reason } = &e;
        // "index.im" → "/index/im", "distribution.modes[0].rg_um" → "/distribution/modes/0/rg_um".
        let pointer = format!("/{}", field.replace(['.', '['], "/").replace(']', ""));
        field_err(&pointer, short_numbers(reason), None)
    })?;
    let request = TableRequest {
        distribution: truncated(&key.distribution).map_err(|e| {
            field_err(
                "/distribution",
                short_numbers(&e.to_string()),
                Some(DIST_ALLOWED),
            )
        })?,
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
        field_err(pointer, short_numbers(&e.to_string()), None)
    })?;
    let id = key.id();
    Ok(TablePlan {
        key,
        id,
        request,
        estimate,
    })
}

/// Compute the table of a prepared request.
pub fn build(
    p: &TablePlan,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Table, glory_optics::OpticsError> {
    let t = polydisperse::build(&p.request, progress)?;
    Ok(to_format(p, &t))
}

/// The physics result in the file format's terms.
pub fn to_format(p: &TablePlan, t: &SizeAveragedTable) -> Table {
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
            .map_err(|e| {
                field_err(
                    pointer,
                    short_numbers(&e.to_string()),
                    Some("START:STOP:COUNT or A,B,C"),
                )
            })?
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
                format!("{} is out of range", short(x)),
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
        short(glory_optics::water::LIQUID_T_MIN_C),
        short(glory_optics::water::LIQUID_T_MAX_C)
    );
    let check_t = |t: f64, pointer: &str| {
        if (glory_optics::water::LIQUID_T_MIN_C..=glory_optics::water::LIQUID_T_MAX_C).contains(&t)
        {
            Ok(t)
        } else {
            Err(field_err(
                pointer,
                format!("{} is out of range", short(t)),
                Some(&t_range),
            ))
        }
    };
    match v {
        StrOr::Str(s) if s.trim().eq_ignore_ascii_case("water") => Ok(IndexModel::Water {
            temperature_c: check_t(
                temperature_c.unwrap_or(DEFAULT_TEMPERATURE_C),
                "/temperature_c",
            )?,
        }),
        StrOr::Str(s) => {
            if temperature_c.is_some() {
                return Err(field_err(
                    "/temperature_c",
                    "only meaningful with index = water",
                    Some("temperature_c with index \"water\" only"),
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
        // A structured index carries its own temperature (or none): a second one beside it would
        // be ignored, so it is refused rather than silently dropped.
        StrOr::Value(IndexModel::Water { temperature_c: t }) => {
            if let Some(top) = temperature_c {
                return Err(field_err(
                    "/temperature_c",
                    format!(
                        "{} °C conflicts with the index's own temperature_c ({} °C); give the temperature once",
                        short(top),
                        short(*t)
                    ),
                    Some(
                        "temperature_c with index \"water\", or the index's own temperature_c alone",
                    ),
                ));
            }
            Ok(IndexModel::Water {
                temperature_c: check_t(*t, "/index/temperature_c")?,
            })
        }
        StrOr::Value(c @ IndexModel::Constant { .. }) => {
            if temperature_c.is_some() {
                return Err(field_err(
                    "/temperature_c",
                    "only meaningful with index = water",
                    Some("temperature_c with index \"water\" only"),
                ));
            }
            Ok(c.clone())
        }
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

    #[test]
    fn a_second_temperature_beside_a_structured_index_is_refused() {
        let mut s = spec("gamma:reff_um=10,veff=0.1", "550", "180", "water");
        s.index = StrOr::Value(IndexModel::Water {
            temperature_c: 20.0,
        });
        assert_eq!(
            prepare(&s).unwrap().key.index,
            IndexModel::Water {
                temperature_c: 20.0
            }
        );
        s.temperature_c = Some(10.0);
        let e = prepare(&s).unwrap_err();
        assert_eq!(e.pointer, "/temperature_c");
        assert!(
            e.message.contains("20 °C") && e.message.contains("10 °C"),
            "{e}"
        );
        assert!(e.allowed.is_some());
        s.index = StrOr::Value(IndexModel::Constant { re: 1.33, im: 0.0 });
        assert_eq!(prepare(&s).unwrap_err().pointer, "/temperature_c");
        // The index's own temperature is checked where it is.
        s.temperature_c = None;
        s.index = StrOr::Value(IndexModel::Water {
            temperature_c: 500.0,
        });
        assert_eq!(prepare(&s).unwrap_err().pointer, "/index/temperature_c");
    }

    #[test]
    fn numbers_in_messages_are_short() {
        let base = || spec("gamma:reff_um=10,veff=0.1", "550", "180", "water");
        let mut cases = Vec::new();
        let mut s = base();
        s.tolerance = Some(1e308);
        cases.push((s, "/tolerance"));
        let mut s = base();
        s.medium_index = Some(1e308);
        cases.push((s, "/medium_index"));
        let mut s = base();
        s.wavelengths_nm = StrOr::Value(vec![1e308]);
        cases.push((s, "/wavelengths_nm"));
        let mut s = base();
        s.temperature_c = Some(-1e300);
        cases.push((s, "/temperature_c"));
        cases.push((
            spec("gamma:reff_um=1e300,veff=0.1", "550", "180", "water"),
            "/distribution",
        ));
        let mut s = base();
        s.distribution = StrOr::Value(DistributionSpec::Gamma {
            reff_um: 1e300,
            veff: 0.1,
            rmin_um: 1.0,
            rmax_um: 1e301,
        });
        cases.push((s, "/distribution"));
        let mut s = base();
        s.distribution = StrOr::Value(DistributionSpec::Mono { r_um: -1e300 });
        cases.push((s, "/distribution/r_um"));
        for (s, pointer) in cases {
            let e = prepare(&s).unwrap_err();
            assert_eq!(e.pointer, pointer, "{e}");
            assert!(
                e.message.len() < 200 && !e.to_string().contains("0000000000"),
                "{pointer}: {e}"
            );
        }
        let mut s = base();
        s.tolerance = Some(0.0);
        let e = prepare(&s).unwrap_err();
        assert_eq!(e.allowed.as_deref(), Some("1e-6 to 0.1"));
    }
}
