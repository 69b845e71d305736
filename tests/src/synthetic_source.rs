//! `SyntheticSource`: a made-up [`TableSource`] for tests and the schemathesis run. **Not
//! physics.**
//!
//! It reads the request's strings in a simple way of its own, keys the table like the real builder
//! would (with its own `engine_version`, so its ids never collide with real ones), estimates a
//! cost of wavelengths × angles × [`SyntheticSource::RADII_X_TERMS`] units at a configurable
//! number of seconds per unit, sleeps that long while reporting progress, and then returns
//! [`glory_format::synthetic::table`] reshaped to the requested grids. Test support only: the
//! service itself never serves it.

use std::time::{Duration, Instant};

use glory_format::{DistributionSpec, Grid, IndexModel, Precision, Table, TableKey, synthetic};
use glory_request::{StrOr, TableSpec};

use glory_request::FieldError;
use glory_server::source::{ComputeError, CostedKey, TableSource};

/// The made-up source. See the module docs.
#[derive(Debug, Clone)]
pub struct SyntheticSource {
    /// Seconds of estimate (and of sleep) per cost unit.
    pub seconds_per_unit: f64,
    /// Longest sleep of one computation, whatever the estimate.
    pub max_sleep: Duration,
}

/// The `engine_version` of every synthetic key.
pub const ENGINE_VERSION: &str = "synthetic-source 1 (not physics)";

/// Largest wavelengths × angles it accepts, so that a test cannot ask it for gigabytes.
pub const MAX_POINTS: usize = 4_000_000;

impl SyntheticSource {
    /// The stand-in for "radii × terms" in the cost: every (wavelength, angle) costs this much.
    pub const RADII_X_TERMS: f64 = 1000.0;

    /// A source whose computations take `seconds_per_unit` seconds per cost unit (capped at
    /// ten minutes).
    pub fn new(seconds_per_unit: f64) -> SyntheticSource {
        SyntheticSource {
            seconds_per_unit,
            max_sleep: Duration::from_secs(600),
        }
    }
}

fn number(v: Option<f64>, field: &str, default: f64, lo: f64, hi: f64) -> Result<f64, FieldError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && (lo..=hi).contains(&x) {
        Ok(x)
    } else {
        Err(
            FieldError::new(format!("/{field}"), format!("{x} is out of range"))
                .allowed(format!("a number in [{lo}, {hi}]")),
        )
    }
}

fn grid(
    v: &StrOr<Vec<f64>>,
    field: &str,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<Vec<f64>, FieldError> {
    let pointer = format!("/{field}");
    let allowed = format!(
        "\"start:stop:count\", \"a,b,c\" or a list of numbers, strictly increasing, within [{lo}, {hi}] {unit}"
    );
    let xs = match v {
        StrOr::Str(s) => Grid::parse(s)
            .map_err(|e| FieldError::new(&pointer, format!("not a grid: {e}")).allowed(&allowed))?
            .expand(),
        StrOr::Value(list) => list.clone(),
    };
    if xs.is_empty() {
        return Err(FieldError::new(&pointer, "empty grid").allowed(&allowed));
    }
    if let Some((i, x)) = xs.iter().enumerate().find(|(_, x)| !(lo..=hi).contains(*x)) {
        return Err(
            FieldError::new(&pointer, format!("point {i} = {x} is out of range")).allowed(&allowed),
        );
    }
    if let Some(i) = (1..xs.len()).find(|&i| xs[i] <= xs[i - 1]) {
        return Err(
            FieldError::new(&pointer, format!("not strictly increasing at point {i}"))
                .allowed(&allowed),
        );
    }
    Ok(xs)
}

fn distribution(d: &StrOr<DistributionSpec>) -> Result<DistributionSpec, FieldError> {
    let allowed = "\"gamma:reff_um=R,veff=V\" (R in (0, 100], V in (0, 0.5]), \"mono:r_um=R\" (R in (0, 1000]), or a structured distribution";
    match d {
        StrOr::Str(s) => {
            parse_distribution(s).map_err(|m| FieldError::new("/distribution", m).allowed(allowed))
        }
        StrOr::Value(d) => Ok(d.clone()),
    }
}

fn parse_distribution(s: &str) -> Result<DistributionSpec, String> {
    let (kind, params) = s.split_once(':').ok_or("expected kind:name=value,...")?;
    let mut get = std::collections::BTreeMap::new();
    for kv in params.split(',') {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("{kv:?} is not name=value"))?;
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("{v:?} is not a number"))?;
        if !x.is_finite() {
            return Err(format!("{k} is not finite"));
        }
        get.insert(k.trim().to_string(), x);
    }
    let mut take = |k: &str, lo: f64, hi: f64| -> Result<f64, String> {
        let x = get.remove(k).ok_or_else(|| format!("{kind} needs {k}"))?;
        if x > lo && x <= hi {
            Ok(x)
        } else {
            Err(format!("{k} = {x} is outside ({lo}, {hi}]"))
        }
    };
    let d = match kind.trim() {
        "gamma" => {
            let reff_um = take("reff_um", 0.0, 100.0)?;
            let veff = take("veff", 0.0, 0.5)?;
            DistributionSpec::Gamma {
                reff_um,
                veff,
                rmin_um: reff_um * 0.01,
                rmax_um: reff_um * 6.0,
            }
        }
        "mono" => DistributionSpec::Mono {
            r_um: take("r_um", 0.0, 1000.0)?,
        },
        other => return Err(format!("unknown distribution kind {other:?}")),
    };
    if let Some(k) = get.keys().next() {
        return Err(format!("unknown parameter {k:?}"));
    }
    Ok(d)
}

impl TableSource for SyntheticSource {
    fn prepare(&self, spec: &TableSpec) -> Result<CostedKey, FieldError> {
        let distribution = distribution(&spec.distribution)?;
        let wavelengths_nm = grid(&spec.wavelengths_nm, "wavelengths_nm", 200.0, 2500.0, "nm")?;
        let angles_deg = grid(&spec.angles_deg, "angles_deg", 0.0, 180.0, "degrees")?;
        if wavelengths_nm.len().saturating_mul(angles_deg.len()) > MAX_POINTS {
            return Err(
                FieldError::new("/angles_deg", "too many wavelengths × angles")
                    .allowed(format!("at most {MAX_POINTS} points")),
            );
        }
        let temperature_c = number(spec.temperature_c, "temperature_c", 20.0, -40.0, 100.0)?;
        let index = match &spec.index {
            StrOr::Str(s) if s == "water" => IndexModel::Water { temperature_c },
            StrOr::Value(IndexModel::Constant { re, im }) => {
                let re = number(Some(*re), "index/re", f64::NAN, 1.0, 3.0)?;
                let im = number(Some(*im), "index/im", 0.0, 0.0, 10.0)?;
                IndexModel::Constant { re, im }
            }
            StrOr::Value(IndexModel::Water { temperature_c }) => IndexModel::Water {
                temperature_c: number(
                    Some(*temperature_c),
                    "index/temperature_c",
                    20.0,
                    -40.0,
                    100.0,
                )?,
            },
            StrOr::Str(_) => {
                return Err(FieldError::new("/index", "unknown index")
                    .allowed("\"water\" or {\"re\": n, \"im\": k}"));
            }
        };
        let medium_index = number(spec.medium_index, "medium_index", 1.0, 1.0, 2.0)?;
        let tolerance = number(spec.tolerance, "tolerance", 1e-6, 1e-12, 0.1)?;
        let precision = spec.precision.unwrap_or(Precision::F32);
        let key = TableKey {
            distribution,
            wavelengths_nm,
            index,
            medium_index,
            angles_deg,
            tolerance,
            precision,
            engine_version: ENGINE_VERSION.to_string(),
        };
        key.validate().map_err(|e| {
            let glory_format::KeyError::Invalid { field, reason } = e;
            let top = field.split('.').next().unwrap_or("").to_string();
            FieldError::new(format!("/{top}"), reason)
        })?;
        let cost_units =
            (key.wavelengths_nm.len() * key.angles_deg.len()) as f64 * Self::RADII_X_TERMS;
        Ok(CostedKey {
            id: key.id(),
            key,
            estimated_seconds: cost_units * self.seconds_per_unit,
            cost_units,
        })
    }

    fn compute(
        &self,
        prepared: &CostedKey,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<Table, ComputeError> {
        let total =
            Duration::from_secs_f64(prepared.estimated_seconds.clamp(0.0, 1e6)).min(self.max_sleep);
        let start = Instant::now();
        let step = (total / 20).clamp(Duration::from_millis(1), Duration::from_millis(50));
        while start.elapsed() < total {
            progress(start.elapsed().as_secs_f64() / total.as_secs_f64());
            std::thread::sleep(step.min(total.saturating_sub(start.elapsed())));
        }
        progress(1.0);
        let key = &prepared.key;
        let (nw, na) = (key.wavelengths_nm.len(), key.angles_deg.len());
        let mut t = synthetic::table(nw, na, key.precision);
        t.id = key.id();
        t.wavelengths_nm = key.wavelengths_nm.clone();
        t.angles_deg = key.angles_deg.clone();
        t.tolerance = key.tolerance;
        t.key = key.clone();
        Ok(t)
    }
}
