//! Convergence table: the observed order of accuracy of every metric run at several
//! resolutions (the base resolution r and its refinements 2r and 4r, i.e. particle spacing
//! l0, l0/2, l0/4).
//!
//! Three ways to get an error per resolution, in this order of preference:
//! * **error measure**: metrics that are themselves errors against an exact value of zero
//!   (names containing `error`, ending in `_rel`, and `max_speed_end`, whose exact value for
//!   still water is 0): e = |value|;
//! * **reference**: metrics with a reference value: e = |rel_error| (or |v - ref| / |ref|);
//! * **Richardson**: metrics without either, at all three resolutions: the extrapolated value
//!   f* = f4 - (f2 - f4) / (2^p - 1) with p = log2(|f1 - f2| / |f2 - f4|) (Roache 1998,
//!   generalised Richardson extrapolation), and e = |f - f*|.
//!
//! The observed order between two resolutions a factor 2 apart is p = log2(e_coarse / e_fine).
//! Run bookkeeping rows (particles, steps, wall time, fit sample size and confidence bounds)
//! are not convergence quantities and are left out.

use crate::doc::{Block, Doc};
use crate::output::MetricRow;
use std::collections::BTreeMap;

/// How the error of a metric is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The metric is an error (exact value 0).
    ErrorMeasure,
    /// Against the metric's reference column.
    Reference,
    /// Against the Richardson extrapolation of three resolutions.
    Richardson,
}

impl Method {
    fn label(self) -> &'static str {
        match self {
            Method::ErrorMeasure => "error measure",
            Method::Reference => "reference",
            Method::Richardson => "Richardson",
        }
    }
}

/// One line of the convergence table.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvRow {
    /// Case.
    pub case: String,
    /// Closure.
    pub closure: String,
    /// Variant.
    pub variant: String,
    /// Metric name.
    pub metric: String,
    /// Unit of the values.
    pub unit: String,
    /// How the errors were obtained.
    pub method: Method,
    /// Value per resolution (coarse to fine).
    pub values: Vec<Option<f64>>,
    /// Error per resolution.
    pub errors: Vec<Option<f64>>,
    /// Observed order between consecutive resolutions.
    pub orders: Vec<Option<f64>>,
}

/// Errors at or below this (in the metric's SI unit) are rounding, not discretisation: no
/// order is computed from them (e.g. the prescribed wedge path, exact to ~1e-17 m).
pub const ROUNDING_FLOOR: f64 = 1e-12;

/// Observed order p = log2(e_coarse / e_fine) for a refinement factor 2 (`None` unless both
/// errors are finite and above [`ROUNDING_FLOOR`]).
pub fn observed_order(e_coarse: f64, e_fine: f64) -> Option<f64> {
    (e_coarse.is_finite()
        && e_fine.is_finite()
        && e_coarse > ROUNDING_FLOOR
        && e_fine > ROUNDING_FLOOR)
        .then(|| (e_coarse / e_fine).log2())
}

/// Generalised Richardson extrapolation of f1, f2, f4 (spacings h, h/2, h/4): returns the
/// order p and the extrapolated value f*. `None` when the differences vanish or change sign
/// (oscillatory convergence has no order).
pub fn richardson(f1: f64, f2: f64, f4: f64) -> Option<(f64, f64)> {
    let (d1, d2) = (f1 - f2, f2 - f4);
    if !(d1.is_finite() && d2.is_finite()) || d1 == 0.0 || d2 == 0.0 || d1.signum() != d2.signum() {
        return None;
    }
    let p = (d1 / d2).log2();
    if p.abs() < 1e-12 {
        return None;
    }
    Some((p, f4 - d2 / (p.exp2() - 1.0)))
}

fn base_name(metric: &str) -> &str {
    metric.split('[').next().unwrap_or(metric)
}

fn skipped(metric: &str) -> bool {
    let b = base_name(metric);
    matches!(
        b,
        "particles"
            | "steps"
            | "wall_time_s"
            | "failed_at_s"
            | "escaped_particles"
            | "escaped_fluid_fraction"
            | "first_escape_time_s"
            | "fit_n"
            | "fit_r2"
    ) || b.contains("_ci95_")
        || b.ends_with("_points")
}

fn is_error_measure(metric: &str) -> bool {
    let b = base_name(metric);
    b.contains("error") || b.ends_with("_rel") || b == "max_speed_end"
}

/// The convergence rows of `rows` over the resolution labels `labels` (coarse to fine, each
/// a factor 2 finer than the previous).
pub fn table(rows: &[MetricRow], labels: &[String]) -> Vec<ConvRow> {
    type Key = (String, String, String, String);
    let mut order: Vec<Key> = Vec::new();
    let mut by: BTreeMap<Key, Vec<Option<&MetricRow>>> = BTreeMap::new();
    for r in rows.iter().filter(|r| !skipped(&r.metric.metric)) {
        let Some(i) = labels.iter().position(|l| *l == r.resolution) else {
            continue;
        };
        let k = (
            r.case.clone(),
            r.closure.clone(),
            r.variant.clone(),
            r.metric.metric.clone(),
        );
        let e = by.entry(k.clone()).or_insert_with(|| {
            order.push(k);
            vec![None; labels.len()]
        });
        e[i] = Some(r);
    }
    let mut out = Vec::new();
    for k in order {
        let at = &by[&k];
        let values: Vec<Option<f64>> = at
            .iter()
            .map(|r| r.map(|r| r.metric.value).filter(|v| v.is_finite()))
            .collect();
        let n = values.iter().filter(|v| v.is_some()).count();
        if n < 2 {
            continue;
        }
        let has_ref = at.iter().flatten().any(|r| r.metric.reference.is_some());
        let (method, errors) = if is_error_measure(&k.3) {
            (
                Method::ErrorMeasure,
                values.iter().map(|v| v.map(f64::abs)).collect::<Vec<_>>(),
            )
        } else if has_ref {
            let errors = at
                .iter()
                .map(|r| {
                    r.and_then(|r| {
                        r.metric.rel_error.map(f64::abs).or_else(|| {
                            r.metric
                                .reference
                                .filter(|&x| x != 0.0)
                                .map(|x| ((r.metric.value - x) / x).abs())
                        })
                    })
                })
                .collect();
            (Method::Reference, errors)
        } else if values.len() >= 3 && n == values.len() {
            let f: Vec<f64> = values.iter().flatten().copied().collect();
            let errors = match richardson(f[0], f[1], f[2]) {
                Some((_, fx)) => f.iter().map(|v| Some((v - fx).abs())).collect(),
                None => vec![None; f.len()],
            };
            (Method::Richardson, errors)
        } else {
            continue;
        };
        let orders = errors
            .windows(2)
            .map(|w| match (w[0], w[1]) {
                (Some(a), Some(b)) => observed_order(a, b),
                _ => None,
            })
            .collect();
        let unit = at
            .iter()
            .flatten()
            .next()
            .map(|r| r.metric.unit.clone())
            .unwrap_or_default();
        out.push(ConvRow {
            case: k.0,
            closure: k.1,
            variant: k.2,
            metric: k.3,
            unit,
            method,
            values,
            errors,
            orders,
        });
    }
    out
}

fn cell(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3e}")).unwrap_or_else(|| "-".into())
}

/// Appends the convergence section to the report.
pub fn section(d: &mut Doc, rows: &[MetricRow], labels: &[String], nightly: bool) {
    d.push(Block::Heading(
        2,
        "Convergence: observed order of every refined metric".into(),
    ));
    let scope = if nightly {
        "Nightly profile: every run at resolutions r and 2r, and closure none (higher-order) of still water, the \
         solitary-wall sweep and the landslide also at 4r (the other x4 runs cost ~64 base runs each and are left out)."
    } else {
        "Default profile: closure none of the landslide, the solitary-wall sweep (the solitary-wave issue's resolution-2 \
         acceptance) and the three potential-flow verification cases is refined (2r); `report --nightly` refines every run."
    };
    d.push(Block::Para(format!(
        "{scope} Resolutions {} (spacing l0, l0/2, l0/4). Error e per resolution: for metrics that are themselves errors \
         (names with `error`, ending in `_rel`, and `max_speed_end`; exact value 0) e = |value|; for metrics with a \
         reference e = |rel_error|; otherwise, with all three resolutions, e = |f - f*| with the Richardson extrapolation \
         f* = f4 - (f2 - f4)/(2^p - 1), p = log2(|f1 - f2|/|f2 - f4|) (none when the differences change sign). Observed \
         order p = log2(e_coarse/e_fine) between consecutive resolutions (factor 2 in spacing); p near 0 or negative \
         means no convergence at these resolutions; no order is given for errors at rounding level (<= 1e-12).",
        labels.join(", ")
    )));
    let t = table(rows, labels);
    if t.is_empty() {
        d.push(Block::Para(
            "No metric was computed at two resolutions.".into(),
        ));
        return;
    }
    let mut header: Vec<String> = ["case", "closure", "variant", "metric", "method"]
        .map(String::from)
        .to_vec();
    header.extend(labels.iter().map(|l| format!("value @{l}")));
    header.extend(labels.iter().map(|l| format!("e @{l}")));
    header.extend(labels.windows(2).map(|w| format!("p {}->{}", w[0], w[1])));
    let body = t
        .iter()
        .map(|r| {
            let mut row = vec![
                r.case.clone(),
                r.closure.clone(),
                r.variant.clone(),
                format!("{} [{}]", r.metric, r.unit),
                r.method.label().into(),
            ];
            row.extend(r.values.iter().map(|v| cell(*v)));
            row.extend(r.errors.iter().map(|v| cell(*v)));
            row.extend(
                r.orders
                    .iter()
                    .map(|p| p.map(|p| format!("{p:.2}")).unwrap_or_else(|| "-".into())),
            );
            row
        })
        .collect();
    d.push(Block::Table(header, body));
}

#[cfg(test)]
mod tests {
    use super::*;
    use mps_cases::Metric;

    fn row(metric: &str, res: &str, v: f64, reference: Option<f64>) -> MetricRow {
        MetricRow {
            case: "c".into(),
            closure: "none".into(),
            variant: "higher-order".into(),
            resolution: res.into(),
            metric: Metric {
                metric: metric.into(),
                value: v,
                reference,
                rel_error: reference.map(|r| (v - r) / r),
                unit: "1".into(),
                source: "test".into(),
            },
        }
    }

    fn labels() -> Vec<String> {
        ["paper", "paperx2", "paperx4"].map(String::from).to_vec()
    }

    #[test]
    fn second_order_data_give_order_two_by_every_method() {
        // f(h) = 1 + 0.3 h^2 at h = 1, 1/2, 1/4: exact order 2 for each method (errors
        // against the reference 1, the value itself as an error, Richardson).
        let f = |h: f64| 1.0 + 0.3 * h * h;
        let mut rows = Vec::new();
        for (l, h) in [("paper", 1.0), ("paperx2", 0.5), ("paperx4", 0.25)] {
            rows.push(row("q", l, f(h), Some(1.0)));
            rows.push(row("q_rel_error", l, f(h) - 1.0, None));
            rows.push(row("r", l, f(h), None));
            rows.push(row("steps", l, 100.0 / h, None));
        }
        let t = table(&rows, &labels());
        assert_eq!(t.len(), 3, "steps is not a convergence metric");
        let m: Vec<Method> = t.iter().map(|r| r.method).collect();
        assert_eq!(
            m,
            [Method::Reference, Method::ErrorMeasure, Method::Richardson]
        );
        for r in &t {
            for p in &r.orders {
                // Exact data: only rounding error (1e-9 is ~1e6 ulps of the log2 argument).
                assert!((p.expect("order") - 2.0).abs() < 1e-9, "{r:?}");
            }
        }
    }

    #[test]
    fn two_resolutions_without_reference_give_no_row_and_oscillation_no_order() {
        let rows = vec![row("r", "paper", 1.0, None), row("r", "paperx2", 2.0, None)];
        assert!(table(&rows, &labels()).is_empty());
        assert!(
            observed_order(5e-17, 7e-17).is_none(),
            "rounding-level errors"
        );
        assert!((observed_order(0.4, 0.1).unwrap() - 2.0).abs() < 1e-12);
        assert!(richardson(1.0, 2.0, 1.5).is_none());
        let (p, fx) = richardson(1.3, 1.075, 1.01875).expect("monotone");
        assert!((p - 2.0).abs() < 1e-9 && (fx - 1.0).abs() < 1e-9);
    }
}
