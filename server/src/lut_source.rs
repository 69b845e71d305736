//! The real table source: requests through the request layer (`glory_request`: the same
//! expansion, keys and errors as `glory lut build`), tables from the optics table builder. No
//! physics here: only the translation between the service's terms and those crates.
//!
//! **Built in groups of wavelengths.** A job's table is built [`WAVELENGTHS_AT_ONCE`] wavelengths
//! at a time (the builder's own grouping, so the threads are used as in one build), each group a
//! build of the same request restricted to its wavelengths, and the groups' results are put
//! together in order. Each wavelength is integrated on its own by the builder, so the table is
//! bit for bit the one-build table (the test `grouped_build_equals_one_build`). Between groups:
//! - **progress** is the builder's own count of work done (Σ term × angle × radius of the
//!   wavelengths finished, `WavelengthResult::work`) over that count plus the work left: the
//!   estimate of the wavelengths left ([`TableRequest::estimate`], the cost model of the
//!   refusals) scaled by the ratio of counted to estimated work so far; within a group, the
//!   builder's own fraction of that group's share;
//! - **cancellation** is checked, so a cancelled job stops within one group.

use std::ops::Range;

use glory_format::Table;
use glory_optics::polydisperse::{self, SizeAveragedTable, TableRequest, WAVELENGTHS_AT_ONCE};
use glory_request::TablePlan;

use crate::source::{
    ComputeError, CostedKey, FieldError, JobProgress, PreviewTable, TableSource, TableSpec,
};

/// Tables from the exact builder.
#[derive(Debug, Default, Clone, Copy)]
pub struct LutSource;

impl TableSource for LutSource {
    fn prepare(&self, spec: &TableSpec) -> Result<CostedKey, FieldError> {
        let p = glory_request::prepare(spec)?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
        Ok(CostedKey {
            key: p.key,
            id: p.id,
            estimated_seconds: p.estimate.core_seconds / cores,
            cost_units: p.estimate.term_angle_products,
        })
    }

    fn compute(
        &self,
        prepared: &CostedKey,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<Table, ComputeError> {
        struct Report<'a>(&'a (dyn Fn(f64) + Sync));
        impl JobProgress for Report<'_> {
            fn report(&self, f: f64) {
                (self.0)(f)
            }
            fn cancelled(&self) -> bool {
                false
            }
        }
        self.compute_job(prepared, &Report(progress))
    }

    /// The builder integrates each wavelength on its own (`grouped_build_equals_one_build`).
    fn splits_by_wavelength(&self) -> bool {
        true
    }

    fn compute_job(
        &self,
        prepared: &CostedKey,
        job: &dyn JobProgress,
    ) -> Result<Table, ComputeError> {
        let p = plan(prepared)?;
        Ok(build_in_groups(&p, WAVELENGTHS_AT_ONCE, job)?.table)
    }

    /// By [`preview_of`].
    fn preview(&self, spec: &TableSpec, max_seconds: f64) -> Result<PreviewTable, ComputeError> {
        let p = glory_request::prepare(spec).map_err(|e| ComputeError {
            message: e.message.clone(),
            pointer: Some(e.pointer.clone()),
        })?;
        preview_of(&p, max_seconds)
    }

    /// The builder's peak memory above the process's, by [`peak_bytes_of`].
    fn peak_bytes(&self, prepared: &CostedKey) -> f64 {
        match glory_request::prepare_key(prepared.key.clone()) {
            Ok(p) => peak_bytes_of(&p),
            // A key that does not prepare fails before any work.
            Err(_) => 0.0,
        }
    }
}

/// The plan of a prepared key (the optics request and its estimate).
pub fn plan(prepared: &CostedKey) -> Result<TablePlan, ComputeError> {
    glory_request::prepare_key(prepared.key.clone()).map_err(|e| ComputeError {
        message: e.to_string(),
        pointer: Some(e.pointer),
    })
}

/// A table built in groups, with the builder's count of work for each wavelength.
#[derive(Debug)]
pub struct GroupedBuild {
    pub table: Table,
    /// `WavelengthResult::work` of each wavelength, in order.
    pub work: Vec<f64>,
}

/// `req` restricted to the wavelengths `r`.
fn restricted(req: &TableRequest, r: Range<usize>) -> TableRequest {
    TableRequest {
        wavelengths_nm: req.wavelengths_nm[r].to_vec(),
        ..req.clone()
    }
}

/// Builds `p` `group` wavelengths at a time (see the module docs), reporting progress and
/// stopping when cancelled.
pub fn build_in_groups(
    p: &TablePlan,
    group: usize,
    job: &dyn JobProgress,
) -> Result<GroupedBuild, ComputeError> {
    let req = &p.request;
    let nw = req.wavelengths_nm.len();
    let group = group.max(1);
    let ranges: Vec<Range<usize>> = (0..nw)
        .step_by(group)
        .map(|s| s..(s + group).min(nw))
        .collect();
    let optics_err = |e: glory_optics::OpticsError| ComputeError::new(e.to_string());
    // The estimated work of each group (at least 1 unit, so that shares are defined).
    let estimated: Vec<f64> = ranges
        .iter()
        .map(|r| {
            restricted(req, r.clone())
                .estimate()
                .map(|e| e.term_angle_products)
                .map_err(optics_err)
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .map(|u| if u.is_finite() { u.max(1.0) } else { 1.0 })
        .collect();
    // Work counted so far, and what the estimate said it would be: their ratio scales the
    // estimate of the rest.
    let (mut done, mut done_estimated) = (0.0, 0.0);
    let mut wavelengths = Vec::with_capacity(nw);
    let mut moments = None;
    for (i, r) in ranges.iter().enumerate() {
        if job.cancelled() {
            return Err(ComputeError::new("the job was cancelled"));
        }
        let scale = if done_estimated > 0.0 {
            done / done_estimated
        } else {
            1.0
        };
        let total = done + scale * estimated[i..].iter().sum::<f64>();
        let t = polydisperse::build(&restricted(req, r.clone()), &|f: f64| {
            job.report((done + f.clamp(0.0, 1.0) * scale * estimated[i]) / total)
        })
        .map_err(optics_err)?;
        done += t.wavelengths.iter().map(|w| w.work).sum::<f64>();
        done_estimated += estimated[i];
        let left = done / done_estimated * estimated[i + 1..].iter().sum::<f64>();
        job.report(done / (done + left));
        moments.get_or_insert(t.moments);
        wavelengths.extend(t.wavelengths);
    }
    let moments = match moments {
        Some(m) => m,
        None => req.distribution.moments().map_err(optics_err)?,
    };
    let work = wavelengths.iter().map(|w| w.work).collect();
    let error_estimate = wavelengths
        .iter()
        .map(|w| w.error_estimate)
        .fold(0.0, f64::max);
    let table = glory_request::to_format(
        p,
        &SizeAveragedTable {
            wavelengths,
            moments,
            error_estimate,
        },
    );
    Ok(GroupedBuild { table, work })
}

/// Width in size parameter of the van de Hulst preview's fixed radius panels (the speed–accuracy
/// chart's setting, docs/approximations.md).
pub const PREVIEW_VDH_PANEL_DX: f64 = 1.0;
/// Wavelengths the fallback preview computes exactly (interpolated to the table's with the angle
/// scaled by λ): measured on the fog picture at 6, p95 ΔE2000 0.055 inside the rings
/// (docs/approximations.md, "Speed against accuracy").
pub const PREVIEW_WAVELENGTHS: usize = 6;
/// Radius tolerance of the fallback preview (measured at 1e-1: p95 ΔE2000 0.039 inside the rings).
pub const PREVIEW_TOLERANCE: f64 = 0.1;

/// A quick approximate table for `p`, estimated at most `max_seconds` (one core's estimate over
/// the cores, as [`LutSource::prepare`]'s):
/// 1. van de Hulst's backscatter form (`PhaseMethod::VanDeHulst`, panels [`PREVIEW_VDH_PANEL_DX`]
///    wide) when the table is inside its measured domain (size parameters 30–250, Re m 1.30–1.45,
///    Im m ≤ 1e-3, every angle within 10° of backscatter: `PhaseMethod::check`);
/// 2. otherwise the exact engine at [`PREVIEW_WAVELENGTHS`] wavelengths and a radius tolerance of
///    [`PREVIEW_TOLERANCE`] (`PhaseMethod::ExactWavelengths`), whose domain is Mie's;
/// 3. refused when that is estimated over `max_seconds` too, naming both reasons.
///
/// Every number is finite (`approx::build` checks it).
pub fn preview_of(p: &TablePlan, max_seconds: f64) -> Result<PreviewTable, ComputeError> {
    use glory_optics::approx::{self, Fallback, PhaseMethod};
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let req = &p.request;
    let vdh = PhaseMethod::VanDeHulst {
        panel_dx: PREVIEW_VDH_PANEL_DX,
    };
    let vdh_refusal = match vdh.check(req) {
        Ok(()) => {
            let seconds = vdh_core_seconds(req, PREVIEW_VDH_PANEL_DX) / cores;
            if seconds <= max_seconds {
                let t = approx::build(vdh, req, Fallback::Refuse, &|_| {})
                    .map_err(|e| ComputeError::new(e.to_string()))?;
                return Ok(PreviewTable {
                    table: glory_request::to_format(p, &t.table),
                    method: vdh.name().into(),
                    setting: vdh.setting(),
                    fallback_reason: None,
                    estimated_seconds: seconds,
                });
            }
            format!(
                "van-de-hulst is estimated at {} s, over the preview's {} s",
                glory_request::estimate(seconds),
                glory_request::short(max_seconds)
            )
        }
        Err(e) => glory_request::short_numbers(&e.to_string()),
    };
    let mut coarse = req.clone();
    coarse.tolerance = req.tolerance.max(PREVIEW_TOLERANCE);
    let nw = req.wavelengths_nm.len();
    let n = PREVIEW_WAVELENGTHS.min(nw);
    // What `ExactWavelengths(n)` builds: n wavelengths spread over the table's range.
    let mut sub = coarse.clone();
    if n < nw {
        let (lo, hi) = (req.wavelengths_nm[0], req.wavelengths_nm[nw - 1]);
        sub.wavelengths_nm = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64)
            .collect();
    }
    let seconds = sub
        .estimate()
        .map_err(|e| ComputeError::new(e.to_string()))?
        .core_seconds
        / cores;
    // A NaN estimate is refused too.
    if seconds.is_nan() || seconds > max_seconds {
        return Err(ComputeError {
            message: format!(
                "no approximate preview within {} s: {vdh_refusal}; the exact engine at {n} \
                 wavelengths and tolerance {} is estimated at {} s",
                glory_request::short(max_seconds),
                glory_request::short(coarse.tolerance),
                glory_request::estimate(seconds)
            ),
            pointer: Some(String::new()),
        });
    }
    let method = if n < nw && n >= 2 {
        PhaseMethod::ExactWavelengths(n)
    } else {
        PhaseMethod::Exact
    };
    let t = approx::build(method, &coarse, Fallback::Refuse, &|_| {})
        .map_err(|e| ComputeError::new(e.to_string()))?;
    Ok(PreviewTable {
        table: glory_request::to_format(p, &t.table),
        method: "exact-wavelengths".into(),
        setting: format!(
            "wavelengths={n},tolerance={}",
            glory_request::short(coarse.tolerance)
        ),
        fallback_reason: Some(vdh_refusal),
        estimated_seconds: seconds,
    })
}

/// One core's seconds for the van de Hulst preview of `req`: per wavelength, the radii of its
/// fixed panels ([`glory_optics::approx::APPROX_ORDER`] nodes each over the size parameters of the
/// truncated distribution), each a Mie series to the largest order at the fit's 17 angles and
/// the fit. Per radius and term, 25 × (12 ns + 17 × 2 ns): the exact engine's per-term cost and a
/// scalar sum per angle, scaled 25 times to what was measured (a 64 × 48 picture at 12°, 10 µm
/// fog, 21 wavelengths: 3.1–4.0 s on the shared 2-core machine, where the unscaled model said
/// 0.13 s for it and its whole-sphere table together; bench/results/preview-2026-12-17T1247.txt).
/// With it, such a picture's default preview is the cheaper exact fallback.
fn vdh_core_seconds(req: &TableRequest, panel_dx: f64) -> f64 {
    let (r_min, r_max) = req.distribution.range();
    let mut ns = 0.0;
    for &l in &req.wavelengths_nm {
        let k = 2.0 * std::f64::consts::PI * req.medium_index / (l / 1000.0);
        let (x0, x1) = (k * r_min, k * r_max);
        let radii =
            ((x1 - x0) / panel_dx).ceil().max(1.0) * glory_optics::approx::APPROX_ORDER as f64;
        let order = x1 + 4.05 * x1.cbrt() + 2.0;
        ns += radii * order * 25.0 * (12.0 + 17.0 * 2.0);
    }
    let s = ns * 1e-9;
    if s.is_finite() { s } else { f64::MAX }
}

/// The builder's peak memory, bytes, above what the process held before: a model fitted to the
/// peak resident set (`VmHWM`) of one `glory-server` building one table, eight tables from 6 to
/// 96 MB (2 to 1801 angles, 3 to 21 wavelengths, r_eff 4 to 20 µm, tolerance 1e-2 and 1e-3; two
/// build threads; BENCHMARKS.md, "Service: memory of a computation"), where it is within 6 % of
/// every measurement, and taken 1.25 times for margin. Memory grows with the angles, and per
/// angle with the radii of a wavelength (the panels' sums; two wavelengths are built at once)
/// and the largest order (the angular functions' tables); not with the number of wavelengths.
pub fn peak_bytes_of(p: &glory_request::TablePlan) -> f64 {
    const BASE: f64 = 3.3e6;
    const PER_ANGLE: f64 = -14.9e3;
    const PER_ANGLE_RADIUS: f64 = 0.578;
    const PER_ANGLE_ORDER: f64 = 228.0;
    const MARGIN: f64 = 1.25;
    let r = &p.request;
    let nw = r.wavelengths_nm.len().max(1) as f64;
    let na = r.angles_deg.len() as f64;
    let radii = p.estimate.radii / nw;
    let (_, r_max) = r.distribution.range();
    let l_min = r
        .wavelengths_nm
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // The largest order summed: x + 4.05 x^⅓ + 2 at the largest size parameter (Wiscombe 1980).
    let x = 2.0 * std::f64::consts::PI * r.medium_index * r_max / (l_min / 1000.0);
    let order = x + 4.05 * x.cbrt() + 2.0;
    let per_angle = (PER_ANGLE + PER_ANGLE_RADIUS * radii + PER_ANGLE_ORDER * order).max(0.0);
    let bytes = MARGIN * (BASE + na * per_angle);
    if bytes.is_finite() { bytes } else { f64::MAX }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glory_format::{EncodeOptions, encode};
    use std::sync::Mutex;

    struct Recorder(Mutex<Vec<f64>>);
    impl JobProgress for Recorder {
        fn report(&self, f: f64) {
            self.0.lock().unwrap().push(f);
        }
        fn cancelled(&self) -> bool {
            false
        }
    }

    fn spec(wavelengths: &str, angles: &str) -> TableSpec {
        serde_json::from_value(serde_json::json!({
            "distribution": "gamma:reff_um=4,veff=0.1",
            "wavelengths_nm": wavelengths,
            "angles_deg": angles,
            "index": "water",
            "tolerance": 1e-3,
        }))
        .unwrap()
    }

    /// The grouped build gives the one-build table, byte for byte, at every group size.
    #[test]
    fn grouped_build_equals_one_build() {
        let p = glory_request::prepare(&spec("400:700:5", "150:180:61")).unwrap();
        let one = encode(
            &glory_request::build(&p, &|_| {}).unwrap(),
            &EncodeOptions::default(),
        )
        .unwrap();
        for group in [1, 2, 3, 5] {
            let r = Recorder(Mutex::new(Vec::new()));
            let g = build_in_groups(&p, group, &r).unwrap();
            let bytes = encode(&g.table, &EncodeOptions::default()).unwrap();
            assert!(bytes == one, "group size {group}: the table differs");
        }
    }

    /// The fraction reported after each group is the share of the work done: the builder's own
    /// counts of the wavelengths finished, over the total it counted once the build was over,
    /// within 0.1 (what the estimate of the wavelengths left can miss by).
    #[test]
    fn reported_fraction_follows_the_work_done() {
        let p = glory_request::prepare(&spec("400:700:8", "150:180:31")).unwrap();
        let r = Recorder(Mutex::new(Vec::new()));
        let g = build_in_groups(&p, 2, &r).unwrap();
        let total: f64 = g.work.iter().sum();
        let reports = r.0.into_inner().unwrap();
        assert!(
            reports.iter().all(|f| (0.0..=1.0).contains(f)),
            "{reports:?}"
        );
        assert_eq!(*reports.last().unwrap(), 1.0);
        let est: Vec<f64> = (0..4)
            .map(|i| {
                restricted(&p.request, 2 * i..2 * i + 2)
                    .estimate()
                    .unwrap()
                    .term_angle_products
            })
            .collect();
        let (mut done, mut done_est) = (0.0, 0.0);
        for i in 0..4 {
            done += g.work[2 * i] + g.work[2 * i + 1];
            done_est += est[i];
            let left = done / done_est * est[i + 1..].iter().sum::<f64>();
            let reported = done / (done + left);
            assert!(
                reports.contains(&reported),
                "group {i}: {reported} not reported: {reports:?}"
            );
            let truth = done / total;
            assert!(
                (reported - truth).abs() <= 0.1,
                "group {i}: reported {reported:.3}, work done {truth:.3}"
            );
        }
        // Work, not a clock or a count of wavelengths: the first group (the shortest wavelengths)
        // holds more than its quarter of the work.
        let first = (g.work[0] + g.work[1]) / total;
        assert!(first > 0.25, "the first group is {first:.3} of the work");
    }
}
