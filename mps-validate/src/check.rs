//! `report --check`: compares metrics.csv against the documented tolerances file.

use crate::output::MetricRow;
use anyhow::{Context, Result};
use serde::Deserialize;
use std::path::Path;

/// One tolerance entry of `tolerances.toml`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Case name or `*`.
    pub case: String,
    /// Metric name.
    pub metric: String,
    /// Closure name or `*` (default).
    #[serde(default = "star")]
    pub closure: String,
    /// Variant slug or `*` (default).
    #[serde(default = "star")]
    pub variant: String,
    /// The bound.
    pub bound: f64,
    /// `abs`: |value| <= bound; `max`: value <= bound.
    pub kind: String,
    /// The justification.
    pub why: String,
}

fn star() -> String {
    "*".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    tolerance: Vec<Tolerance>,
}

/// Reads and validates a tolerances file.
pub fn load(path: &Path) -> Result<Vec<Tolerance>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let f: File = toml::from_str(&text)
        .with_context(|| format!("{}: invalid tolerances file", path.display()))?;
    for t in &f.tolerance {
        anyhow::ensure!(
            t.kind == "abs" || t.kind == "max",
            "{}: tolerance for {} has kind '{}', expected 'abs' or 'max'",
            path.display(),
            t.metric,
            t.kind
        );
        anyhow::ensure!(
            t.bound.is_finite(),
            "{}: bound of {} is not finite",
            path.display(),
            t.metric
        );
        anyhow::ensure!(
            !t.why.trim().is_empty(),
            "{}: tolerance for {} has no justification",
            path.display(),
            t.metric
        );
    }
    Ok(f.tolerance)
}

fn matches(pat: &str, v: &str) -> bool {
    pat == "*" || pat == v
}

/// Returns one message per violated tolerance (empty = pass).
pub fn violations(rows: &[MetricRow], tols: &[Tolerance]) -> Vec<String> {
    let mut out = Vec::new();
    for t in tols {
        for r in rows.iter().filter(|r| {
            matches(&t.case, &r.case)
                && r.metric.metric == t.metric
                && matches(&t.closure, &r.closure)
                && matches(&t.variant, &r.variant)
        }) {
            let v = r.metric.value;
            let ok = match t.kind.as_str() {
                "abs" => v.abs() <= t.bound,
                _ => v <= t.bound,
            };
            if !ok || v.is_nan() {
                out.push(format!(
                    "{} {} {} {}: {} = {v:.4e} violates {} bound {} ({})",
                    r.case, r.closure, r.variant, r.resolution, t.metric, t.kind, t.bound, t.why
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use mps_cases::Metric;

    fn row(metric: &str, v: f64) -> MetricRow {
        MetricRow {
            case: "still-water".into(),
            closure: "none".into(),
            variant: "higher-order".into(),
            resolution: "paper".into(),
            metric: Metric::plain(metric, v, "1", "test"),
        }
    }

    #[test]
    fn shipped_tolerances_parse() {
        let t = load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tolerances.toml"))
            .expect("valid file");
        assert!(t.len() >= 3);
    }

    #[test]
    fn tightening_below_the_measured_value_fails() {
        let rows = vec![row("bed_pressure_mean_rel_error", -0.012)];
        let mut t = Tolerance {
            case: "still-water".into(),
            metric: "bed_pressure_mean_rel_error".into(),
            closure: "*".into(),
            variant: "*".into(),
            bound: 0.02,
            kind: "abs".into(),
            why: "test".into(),
        };
        assert!(violations(&rows, std::slice::from_ref(&t)).is_empty());
        t.bound = 0.01;
        assert_eq!(violations(&rows, &[t]).len(), 1);
    }
}
