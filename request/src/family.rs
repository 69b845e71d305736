//! A family of tables over a grid of effective radius (one grid per effective variance), with the
//! grid chosen so that linear interpolation between neighbouring members stays within a requested
//! tolerance.
//!
//! Every member is an ordinary table request, `gamma:reff_um=R,veff=V` with the family's grids,
//! index and tolerance, so a member has the id the same single-table request has, and a cache or
//! store shares members between families and single requests. The family itself is one
//! content-addressed object: its id is the SHA-256 of its canonical key (the first member's key, the
//! r_eff range, the v_eff list and the interpolation tolerance), and its manifest lists the members'
//! ids.
//!
//! ## The grid
//! Bisection in ln r_eff: start from the two ends; for each interval build the member at its
//! geometric midpoint (rounded to four significant digits, so that people can ask for the same
//! table) and compare it with the linear interpolation (in r_eff) of the interval's ends: the
//! efficiency ⟨C_ext⟩/π⟨r²⟩, the single-scattering albedo, g and P11 at every wavelength and angle,
//! relative. Where the largest difference exceeds the tolerance both halves are bisected again;
//! the midpoint is kept as a member either way (it was built). At most [`MAX_MEMBERS`] members.
//!
//! The cost is estimated before any work from the members' own estimates: at least the ends and
//! one midpoint per v_eff, at most [`MAX_MEMBERS`] per v_eff.

use glory_format::{Table, TableId};
use serde::Serialize;
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::field_error::FieldError;
use crate::table::{StrOr, TableSpec, prepare};

/// The most members per v_eff.
pub const MAX_MEMBERS: usize = 65;
/// The r_eff range a family may span, µm.
pub const REFF_RANGE_UM: (f64, f64) = (0.5, 100.0);
/// The narrowest interval bisected, as a ratio of r_eff.
pub const MIN_RATIO: f64 = 1.002;

/// A family request: the member grids as for a table, an r_eff range and v_eff values.
#[derive(Debug, Clone)]
pub struct FamilySpec {
    pub reff_um: (f64, f64),
    pub veff: Vec<f64>,
    /// Largest relative error of interpolating between neighbours.
    pub interpolation_tolerance: f64,
    /// Wavelengths, angles, index, temperature, medium, tolerance, precision of every member (its
    /// `distribution` is ignored).
    pub member: TableSpec,
}

/// A checked family: its id and the first members' plans' estimates.
#[derive(Debug, Clone)]
pub struct FamilyPlan {
    pub spec: FamilySpec,
    pub id: TableId,
    /// Seconds on one core: the least (the ends and one midpoint per v_eff) and the most
    /// ([`MAX_MEMBERS`] per v_eff at the largest member's cost).
    pub estimate_core_seconds: (f64, f64),
}

/// The family's manifest: its grid, its members and the errors measured on the way.
#[derive(Debug, Clone, Serialize)]
pub struct Family {
    pub format: &'static str,
    pub id: String,
    pub interpolation_tolerance: f64,
    pub reff_range_um: (f64, f64),
    pub rows: Vec<FamilyRow>,
}

/// One v_eff's grid.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyRow {
    pub veff: f64,
    /// The requested r_eff of each member, increasing.
    pub reff_um: Vec<f64>,
    pub member_ids: Vec<String>,
    /// The largest interpolation error found at an accepted interval's midpoint.
    pub worst_accepted_error: f64,
}

/// `x` to four significant digits.
pub fn round4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    // Through the decimal form, so that the number prints as four digits.
    format!("{x:.3e}").parse().unwrap_or(x)
}

/// The member request at (r_eff, v_eff).
pub fn member_spec(f: &FamilySpec, reff: f64, veff: f64) -> TableSpec {
    TableSpec {
        distribution: StrOr::Str(format!("gamma:reff_um={reff},veff={veff}")),
        ..f.member.clone()
    }
}

/// Check a family request before any Mie work, and key it.
pub fn prepare_family(f: &FamilySpec) -> Result<FamilyPlan, FieldError> {
    prepare_family_with(f, &mut |s| {
        let p = prepare(s)?;
        Ok((p.key.canonical_bytes(), p.estimate.core_seconds))
    })
}

/// A member as [`prepare_family_with`] needs it: its key's canonical bytes and its estimated cost.
pub type KeyedMember = (Vec<u8>, f64);

/// [`prepare_family`] with the members checked and keyed by `member`: for a member request, its
/// key's canonical bytes and its estimated cost (in whatever unit `member` counts; the plan's
/// estimate is then in that unit). The service keys members through its table source, so that a
/// family's members are the tables its single requests make.
pub fn prepare_family_with(
    f: &FamilySpec,
    member: &mut dyn FnMut(&TableSpec) -> Result<KeyedMember, FieldError>,
) -> Result<FamilyPlan, FieldError> {
    let (lo, hi) = f.reff_um;
    let range = format!("{} to {} µm", REFF_RANGE_UM.0, REFF_RANGE_UM.1);
    let inside = lo.is_finite()
        && hi.is_finite()
        && lo >= REFF_RANGE_UM.0
        && hi <= REFF_RANGE_UM.1
        && hi > lo * MIN_RATIO;
    if !inside {
        return Err(FieldError::new(
            "/family/reff_um",
            format!(
                "an r_eff range from {lo} to {hi} µm is not increasing inside the allowed range"
            ),
        )
        .allowed(range));
    }
    if f.veff.is_empty() || f.veff.len() > 8 {
        return Err(
            FieldError::new("/family/veff", "give 1 to 8 values of v_eff")
                .allowed("1 to 8 numbers"),
        );
    }
    let t = f.interpolation_tolerance;
    if !(t.is_finite() && (1e-4..=0.5).contains(&t)) {
        return Err(FieldError::new(
            "/family/interpolation_tolerance",
            format!("{t} is outside the allowed range"),
        )
        .allowed("1e-4 to 0.5"));
    }
    let mut keys = Vec::new();
    let (mut least, mut most) = (0.0, 0.0);
    for (i, &v) in f.veff.iter().enumerate() {
        let plans = [lo, round4((lo * hi).sqrt()), hi]
            .iter()
            .map(|&r| member(&member_spec(f, r, v)))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| {
                if e.pointer.starts_with("/distribution") {
                    e.at(format!("/family/veff/{i}"))
                } else {
                    e
                }
            })?;
        least += plans.iter().map(|p| p.1).sum::<f64>();
        most += MAX_MEMBERS as f64 * plans.iter().map(|p| p.1).fold(0.0, f64::max);
        keys.push(plans[0].0.clone());
    }
    let mut h = Sha256::new();
    h.update(b"glory-family/1\0");
    for k in &keys {
        h.update(k);
        h.update(b"\0");
    }
    h.update(format!("{lo:e} {hi:e} {t:e}").as_bytes());
    let id = TableId::parse(&hex(&h.finalize())).expect("64 hex digits");
    Ok(FamilyPlan {
        spec: f.clone(),
        id,
        estimate_core_seconds: (least, most),
    })
}

/// The fields of a request body's `family` object (openapi.yaml's `LutFamily`).
pub const FAMILY_FIELDS: [&str; 3] = ["reff_um", "veff", "interpolation_tolerance"];

/// The v_eff of a family that names none, as on the command line.
pub const DEFAULT_VEFF: f64 = 0.1;
/// The interpolation tolerance of a family that names none, as on the command line.
pub const DEFAULT_INTERPOLATION_TOLERANCE: f64 = 1e-2;

/// Whether a request body asks for a family (it has a `family` member).
pub fn is_family_body(body: &Value) -> bool {
    body.as_object().is_some_and(|o| o.contains_key("family"))
}

impl FamilySpec {
    /// A JSON body as a family request: the fields of a table request without `distribution`,
    /// and `family`: `{"reff_um": [MIN, MAX] or "MIN:MAX", "veff": [A, …], a number or "A,B",
    /// "interpolation_tolerance": T}` (the command line's `--family-reff-um`, `--family-veff`,
    /// `--interpolation-tolerance`, with the same defaults). Errors name the field.
    pub fn from_body(body: &Value) -> Result<FamilySpec, FieldError> {
        let obj = body
            .as_object()
            .ok_or_else(|| FieldError::new("", "the body must be a JSON object"))?;
        if obj.contains_key("distribution") {
            return Err(FieldError::new(
                "/distribution",
                "a family request gives no distribution: its members are gamma distributions over `family`",
            )
            .allowed("either `distribution` (one table) or `family`"));
        }
        let fam = match obj.get("family") {
            Some(Value::Object(m)) => m,
            _ => {
                return Err(FieldError::new("/family", "must be an object").allowed(FAMILY_ALLOWED));
            }
        };
        if let Some(k) = fam.keys().find(|k| !FAMILY_FIELDS.contains(&k.as_str())) {
            return Err(FieldError::new(format!("/family/{k}"), "unknown field")
                .allowed(FAMILY_FIELDS.join(", ")));
        }
        let reff = numbers(fam.get("reff_um"), "/family/reff_um", ':')?
            .ok_or_else(|| FieldError::new("/family/reff_um", "missing").allowed(FAMILY_ALLOWED))?;
        let [lo, hi] = reff[..] else {
            return Err(FieldError::new(
                "/family/reff_um",
                format!("give two numbers, MIN and MAX; got {}", reff.len()),
            )
            .allowed(format!(
                "[MIN, MAX] or \"MIN:MAX\", µm, within {} to {}",
                REFF_RANGE_UM.0, REFF_RANGE_UM.1
            )));
        };
        let veff = numbers(fam.get("veff"), "/family/veff", ',')?.unwrap_or(vec![DEFAULT_VEFF]);
        let interpolation_tolerance = match fam.get("interpolation_tolerance") {
            None | Some(Value::Null) => DEFAULT_INTERPOLATION_TOLERANCE,
            Some(v) => v.as_f64().ok_or_else(|| {
                FieldError::new("/family/interpolation_tolerance", "must be a number")
                    .allowed("1e-4 to 0.5")
            })?,
        };
        // The members' fields are a table request's, each member's distribution its own.
        let mut rest = obj.clone();
        rest.remove("family");
        rest.insert("distribution".into(), Value::String(String::new()));
        let member = TableSpec::from_body(&Value::Object(rest))?;
        Ok(FamilySpec {
            reff_um: (lo, hi),
            veff,
            interpolation_tolerance,
            member,
        })
    }
}

const FAMILY_ALLOWED: &str =
    "{\"reff_um\": [MIN, MAX], \"veff\": [A, …], \"interpolation_tolerance\": T}";

/// A list of numbers: a JSON array of numbers, one number, or a string of numbers split at `sep`.
fn numbers(v: Option<&Value>, pointer: &str, sep: char) -> Result<Option<Vec<f64>>, FieldError> {
    let allowed = format!("a list of numbers, or a string \"A{sep}B\"");
    let bad = |m: String| FieldError::new(pointer, m).allowed(allowed.clone());
    match v {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => Ok(Some(vec![n.as_f64().unwrap_or(f64::NAN)])),
        Some(Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, x)| {
                x.as_f64().ok_or_else(|| {
                    FieldError::new(format!("{pointer}/{i}"), "must be a number")
                        .allowed(allowed.clone())
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some),
        Some(Value::String(s)) => s
            .split(sep)
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(format!("{x:?} is not a number")))
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some),
        Some(_) => Err(bad("must be a list of numbers or a string".into())),
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// The largest relative difference between `mid` and the linear interpolation in r_eff of `a` and
/// `b` (the quantities of the module docs).
pub fn interpolation_error(a: &Table, b: &Table, mid: &Table) -> f64 {
    let (ra, rb, rm) = (a.moments.reff_um, b.moments.reff_um, mid.moments.reff_um);
    let w = ((rm - ra) / (rb - ra)).clamp(0.0, 1.0);
    let lerp = |x: f64, y: f64| (1.0 - w) * x + w * y;
    let rel = |got: f64, want: f64| (got - want).abs() / want.abs().max(1e-300);
    let q = |t: &Table, i: usize| t.cext_um2[i] / t.moments.mean_area_um2;
    let mut worst = 0.0f64;
    for i in 0..mid.n_wavelengths() {
        worst = worst.max(rel(lerp(q(a, i), q(b, i)), q(mid, i)));
        worst = worst.max(rel(lerp(a.ssa[i], b.ssa[i]), mid.ssa[i]));
        worst = worst.max(rel(lerp(a.g[i], b.g[i]), mid.g[i]));
        let (pa, pb, pm) = (a.p11_row(i), b.p11_row(i), mid.p11_row(i));
        for j in 0..pm.len() {
            worst = worst.max(rel(lerp(pa[j], pb[j]), pm[j]));
        }
    }
    worst
}

/// Build the family, taking each member from `get` (a cache, a server or a local build: members are
/// ordinary tables). Returns the manifest and the members, per v_eff in r_eff order.
pub fn build_family<E>(
    p: &FamilyPlan,
    get: &mut dyn FnMut(&TableSpec) -> Result<Table, E>,
) -> Result<(Family, Vec<Vec<Table>>), E> {
    let f = &p.spec;
    let (lo, hi) = f.reff_um;
    let mut rows = Vec::new();
    let mut members = Vec::new();
    for &v in &f.veff {
        let mut done: Vec<(f64, Table)> = vec![
            (lo, get(&member_spec(f, lo, v))?),
            (hi, get(&member_spec(f, hi, v))?),
        ];
        let mut todo = vec![(0usize, 1usize)];
        let mut worst_ok = 0.0f64;
        // Intervals by the indices of their ends in `done` (which only grows; sorted at the end).
        while let Some((ia, ib)) = todo.pop() {
            let (ra, rb) = (done[ia].0, done[ib].0);
            let rm = round4((ra * rb).sqrt());
            if !(rm > ra && rm < rb) || rb / ra < MIN_RATIO || done.len() >= MAX_MEMBERS {
                continue;
            }
            let mid = get(&member_spec(f, rm, v))?;
            let e = interpolation_error(&done[ia].1, &done[ib].1, &mid);
            done.push((rm, mid));
            let im = done.len() - 1;
            if e > f.interpolation_tolerance {
                todo.push((ia, im));
                todo.push((im, ib));
            } else {
                worst_ok = worst_ok.max(e);
            }
        }
        done.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows.push(FamilyRow {
            veff: v,
            reff_um: done.iter().map(|d| d.0).collect(),
            member_ids: done.iter().map(|d| d.1.id.as_str().to_string()).collect(),
            worst_accepted_error: worst_ok,
        });
        members.push(done.into_iter().map(|d| d.1).collect());
    }
    Ok((
        Family {
            format: "glory-family/1",
            id: p.id.as_str().to_string(),
            interpolation_tolerance: f.interpolation_tolerance,
            reff_range_um: f.reff_um,
            rows,
        },
        members,
    ))
}
