//! Distributions as people write them (`gamma:reff_um=10,veff=0.1`, `preset:fog`, …) become the
//! key's expanded, truncated [`DistributionSpec`]; a key's distribution becomes the optics
//! [`TruncatedDistribution`].

use glory_format::DistributionSpec;
use glory_optics::distribution::{Distribution, LogNormalMode, TruncatedDistribution};
use glory_optics::species::{DefaultDistribution, Species};

use crate::field_error::{FieldError, field_err};
use crate::number::short_numbers;

/// The distribution forms a request may use, for error messages.
pub const DIST_ALLOWED: &str = "gamma:reff_um=R,veff=V[,rmin_um=A,rmax_um=B] | gamma:rc_um=R,alpha=A | \
modgamma:rc_um=R,alpha=A,gamma=G | lognormal:rg_um=R,sigma_g=S | lognormal:reff_um=R,veff=V | \
mono:r_um=R | preset:NAME (dust, smoke, black_carbon, sulfate, sea_salt, fog, cloud)";

/// Parse a distribution string into the expanded, truncated key form; `tail` is the share of the
/// number (and r²-moment) the default truncation may drop.
pub fn parse_distribution(s: &str, tail: f64) -> Result<DistributionSpec, FieldError> {
    let bad = |m: String| field_err("/distribution", m, Some(DIST_ALLOWED));
    // Optics prints the ends of its ranges in full (f64::MAX is 309 digits); a message prints
    // them short.
    let optics = |e: glory_optics::OpticsError| bad(short_numbers(&e.to_string()));
    let s = s.trim();
    if s.starts_with('@') {
        // `@FILE.json` is the command line's spelling for a distribution kept in a file: the CLI
        // reads the file and passes the structured form. This layer, which the server shares,
        // reads no files.
        return Err(bad(format!(
            "{s:?} is a file reference; give the distribution itself (the glory CLI reads @FILE.json)"
        )));
    }
    let (kind, params) = s
        .split_once(':')
        .ok_or_else(|| bad(format!("{s:?} has no KIND:")))?;
    let kind = kind.trim().to_ascii_lowercase();
    if kind == "preset" {
        let species = Species::from_name(params.trim()).map_err(optics)?;
        let (lo, hi) = species.radius_range_um();
        let (d, (dlo, dhi)) = match species.default_distribution() {
            DefaultDistribution::Gamma { reff_um, veff } => {
                let d = Distribution::gamma_eff(reff_um, veff).map_err(optics)?;
                let range = d.default_range(tail).map_err(optics)?;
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
                let d = Distribution::log_normal(rg_um, sigma_g).map_err(optics)?;
                let range = d.default_range(tail).map_err(optics)?;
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
            let d = Distribution::gamma_eff(reff, veff).map_err(optics)?;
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
            let d = Distribution::modified_gamma(rc, alpha, gamma).map_err(optics)?;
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
            let d = Distribution::log_normal(rg, sigma).map_err(optics)?;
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
            Distribution::mono(r).map_err(optics)?;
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
            let (dlo, dhi) = dist.default_range(tail).map_err(optics)?;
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
