//! `report --check` and `check`: compares metrics.csv against the documented tolerances
//! file (`mps-validate/tolerances.toml`, one justified bound per entry).
//!
//! An entry is either a *gate* (the default: a violation fails the check, so CI catches a
//! regression) or a *target* (`gate = false`): an acceptance criterion of an issue that the
//! report scores and shows, met or missed, but that does not fail the check, because the
//! measured physics says it cannot be met (`why_not_gated` gives the measurement). A target
//! keeps a missed criterion in plain view instead of deleting it or loosening a gate.

use crate::output::MetricRow;
use anyhow::{Context, Result};
use serde::Deserialize;
use std::path::Path;

/// One tolerance entry of `tolerances.toml`.
#[derive(Debug, Deserialize, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Case name or `*`.
    pub case: String,
    /// Metric name, or a prefix ending in `*` ([`metric_matches`]).
    pub metric: String,
    /// Closure name or `*` (default).
    #[serde(default = "star")]
    pub closure: String,
    /// Variant slug or `*` (default).
    #[serde(default = "star")]
    pub variant: String,
    /// Resolution of the rows: a metrics.csv label (`paper`, `paperx2`, `2`), matching every
    /// row of the same factor ([`resolution_factor`]), or `*` (default).
    #[serde(default = "star")]
    pub resolution: String,
    /// The bound.
    pub bound: f64,
    /// `abs`: |value| <= bound; `max`: value <= bound; `rel`: |rel_error| <= bound.
    pub kind: String,
    /// The justification.
    pub why: String,
    /// `true` (default): a violation fails the check. `false`: a target, scored and shown but
    /// never failing the check.
    #[serde(default = "yes")]
    pub gate: bool,
    /// Why a target is not a gate (required with `gate = false`, refused otherwise).
    #[serde(default)]
    pub why_not_gated: Option<String>,
}

/// `closure` value that scores the best closure: the entry holds if every matching row of at
/// least one closure holds (an issue's "for the best closure").
pub const BEST_CLOSURE: &str = "best";

fn star() -> String {
    "*".into()
}

fn yes() -> bool {
    true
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
            t.kind == "abs" || t.kind == "max" || t.kind == "rel",
            "{}: tolerance for {} has kind '{}', expected 'abs', 'max' or 'rel'",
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
        anyhow::ensure!(
            t.resolution == "*" || resolution_factor(&t.resolution).is_some(),
            "{}: resolution of {} is '{}', expected '*', 'paper', a factor or <base>x<k> (e.g. paperx2)",
            path.display(),
            t.metric,
            t.resolution
        );
        let reason = t.why_not_gated.as_deref().map(str::trim);
        anyhow::ensure!(
            t.gate || reason.is_some_and(|r| !r.is_empty()),
            "{}: target {} (gate = false) needs why_not_gated",
            path.display(),
            t.metric
        );
        anyhow::ensure!(
            !t.gate || reason.is_none(),
            "{}: {} is a gate; why_not_gated belongs to targets (gate = false)",
            path.display(),
            t.metric
        );
    }
    Ok(f.tolerance)
}

fn matches(pat: &str, v: &str) -> bool {
    pat == "*" || pat == v
}

/// The resolution factor of a metrics.csv resolution label: `paper` = 1, `F` = F, and a
/// refined twin `<base>xK` = K times its base (`paperx2` = 2, `2x2` = 4); `None` otherwise.
pub fn resolution_factor(label: &str) -> Option<f64> {
    let (base, k) = match label.split_once('x') {
        Some((b, k)) => (b, k.parse::<f64>().ok()?),
        None => (label, 1.0),
    };
    let f = if base == "paper" {
        1.0
    } else {
        base.parse::<f64>().ok()?
    };
    Some(f * k).filter(|v| v.is_finite() && *v > 0.0)
}

/// A resolution pattern: `*`, or a label matching rows of the same resolution factor
/// (`paperx2` matches rows labelled `paperx2` or `2`); unparsable labels compare as text.
fn resolution_matches(pat: &str, v: &str) -> bool {
    if pat == "*" || pat == v {
        return true;
    }
    match (resolution_factor(pat), resolution_factor(v)) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * a,
        _ => false,
    }
}

/// A metric pattern: an exact name, or a prefix ending in `*` (`R_over_h[*` matches every
/// `R_over_h[H/h=...]` row of a sweep).
pub fn metric_matches(pat: &str, v: &str) -> bool {
    match pat.strip_suffix('*') {
        Some(prefix) => v.starts_with(prefix),
        None => pat == v,
    }
}

/// The number a tolerance bounds: the value, or for `kind = "rel"` the row's relative error
/// against its reference (NaN when the row has none, which fails).
pub fn measured(kind: &str, r: &MetricRow) -> f64 {
    if kind == "rel" {
        r.metric.rel_error.unwrap_or(f64::NAN)
    } else {
        r.metric.value
    }
}

/// One metric row outside its tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Case of the row.
    pub case: String,
    /// Closure of the row.
    pub closure: String,
    /// Variant of the row.
    pub variant: String,
    /// Resolution label of the row.
    pub resolution: String,
    /// Metric name.
    pub metric: String,
    /// Measured value.
    pub value: f64,
    /// The violated tolerance.
    pub tolerance: Tolerance,
}

impl Violation {
    /// The row and the bound, without the justifications (one line of a list).
    pub fn short(&self) -> String {
        self.line("outside")
    }

    fn line(&self, verb: &str) -> String {
        format!(
            "{} {} {} {}: {} = {:.4e} {verb} {} bound {}",
            self.case,
            self.closure,
            self.variant,
            self.resolution,
            self.metric,
            self.value,
            self.tolerance.kind,
            self.tolerance.bound
        )
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let verb = if self.tolerance.gate {
            "violates"
        } else {
            "misses the target"
        };
        write!(f, "{} ({})", self.line(verb), self.tolerance.why)?;
        match &self.tolerance.why_not_gated {
            Some(r) => write!(f, "; not a gate: {r}"),
            None => Ok(()),
        }
    }
}

/// The outcome of one tolerance over a metrics table.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The tolerance.
    pub tolerance: Tolerance,
    /// For `closure = "best"`: the closure scored (the one closest to holding: no violation
    /// if any closure has none, then the smallest worst value; the first such closure in
    /// metrics order); `None` for other entries.
    pub best_closure: Option<String>,
    /// Number of matching rows.
    pub rows: usize,
    /// The matching value farthest from passing (largest |v| for `abs`, largest v for
    /// `max`; NaN counts as worst), `None` without matching rows.
    pub worst: Option<f64>,
    /// The matching rows outside the bound.
    pub violations: Vec<Violation>,
}

impl Outcome {
    /// True when no matching row is outside the bound (also when no row matches).
    pub fn holds(&self) -> bool {
        self.violations.is_empty()
    }
}

fn severity(kind: &str, v: f64) -> f64 {
    if v.is_nan() {
        f64::INFINITY
    } else if kind == "abs" || kind == "rel" {
        v.abs()
    } else {
        v
    }
}

fn row_matches(t: &Tolerance, closure: &str, r: &MetricRow) -> bool {
    row_selected([&t.case, &t.metric, closure, &t.variant, &t.resolution], r)
}

/// Whether a row is selected by the patterns `[case, metric, closure, variant, resolution]`
/// of an entry, with the semantics of `tolerances.toml` (`*` for any; a metric prefix ending
/// in `*`; a resolution label matching rows of the same factor). The noise floors
/// (`crate::noise`) and the trend figures (`crate::trend`) select rows the same way.
pub fn row_selected(p: [&str; 5], r: &MetricRow) -> bool {
    matches(p[0], &r.case)
        && metric_matches(p[1], &r.metric.metric)
        && matches(p[2], &r.closure)
        && matches(p[3], &r.variant)
        && resolution_matches(p[4], &r.resolution)
}

/// Whether the entry `t` bounds the row `r` (an entry with `closure = "best"` bounds the
/// rows of every closure: on the rows of one run it scores that run's closure).
pub fn applies(t: &Tolerance, r: &MetricRow) -> bool {
    let closure = if t.closure == BEST_CLOSURE {
        "*"
    } else {
        t.closure.as_str()
    };
    row_matches(t, closure, r)
}

/// Whether the row `r` is within the bound of `t` (a NaN never is).
pub fn within(t: &Tolerance, r: &MetricRow) -> bool {
    let v = measured(&t.kind, r);
    let ok = match t.kind.as_str() {
        "abs" | "rel" => v.abs() <= t.bound,
        _ => v <= t.bound,
    };
    ok && !v.is_nan()
}

/// `t` over the rows whose closure matches `closure` (a name or `*`).
fn score(rows: &[MetricRow], t: &Tolerance, closure: &str) -> Outcome {
    let mut o = Outcome {
        tolerance: t.clone(),
        best_closure: None,
        rows: 0,
        worst: None,
        violations: Vec::new(),
    };
    for r in rows.iter().filter(|r| row_matches(t, closure, r)) {
        let v = measured(&t.kind, r);
        o.rows += 1;
        if o.worst
            .map_or(true, |w| severity(&t.kind, v) > severity(&t.kind, w))
        {
            o.worst = Some(v);
        }
        if !within(t, r) {
            o.violations.push(Violation {
                case: r.case.clone(),
                closure: r.closure.clone(),
                variant: r.variant.clone(),
                resolution: r.resolution.clone(),
                metric: r.metric.metric.clone(),
                value: v,
                tolerance: t.clone(),
            });
        }
    }
    o
}

/// Applies every tolerance to `rows`, in file order (gates and targets alike).
pub fn summarise(rows: &[MetricRow], tols: &[Tolerance]) -> Vec<Outcome> {
    tols.iter()
        .map(|t| {
            if t.closure != BEST_CLOSURE {
                return score(rows, t, &t.closure);
            }
            let mut names: Vec<&str> = Vec::new();
            for r in rows.iter().filter(|r| row_matches(t, "*", r)) {
                if !names.contains(&r.closure.as_str()) {
                    names.push(&r.closure);
                }
            }
            names
                .into_iter()
                .map(|c| Outcome {
                    best_closure: Some(c.to_string()),
                    ..score(rows, t, c)
                })
                // `min_by` keeps the first of equals: metrics order breaks ties.
                .min_by(|a, b| {
                    let key = |o: &Outcome| {
                        (
                            !o.holds(),
                            o.worst.map_or(f64::INFINITY, |w| severity(&t.kind, w)),
                        )
                    };
                    let (ka, kb) = (key(a), key(b));
                    ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
                })
                .unwrap_or_else(|| score(&[], t, "*"))
        })
        .collect()
}

/// Every metric row outside a gate (empty = the check passes); targets are not included.
pub fn violations(rows: &[MetricRow], tols: &[Tolerance]) -> Vec<Violation> {
    outside(rows, tols, true)
}

/// Every metric row outside a target (`gate = false`; for `closure = "best"`, the best
/// closure's rows): reported, never failing the check.
pub fn target_misses(rows: &[MetricRow], tols: &[Tolerance]) -> Vec<Violation> {
    outside(rows, tols, false)
}

/// The rows outside the gates (`gate = true`) or outside the targets (`gate = false`).
fn outside(rows: &[MetricRow], tols: &[Tolerance], gate: bool) -> Vec<Violation> {
    summarise(rows, tols)
        .into_iter()
        .filter(|o| o.tolerance.gate == gate)
        .flat_map(|o| o.violations)
        .collect()
}

/// The check of `report --check` and `check`: `Ok` when every metric is within its
/// tolerance, otherwise an error listing every violation (one per line).
pub fn check(rows: &[MetricRow], tols: &[Tolerance]) -> Result<()> {
    let bad = violations(rows, tols);
    if bad.is_empty() {
        return Ok(());
    }
    let lines: Vec<String> = bad.iter().map(|b| format!("FAIL {b}")).collect();
    anyhow::bail!(
        "{} metric(s) outside tolerance:\n{}",
        bad.len(),
        lines.join("\n")
    )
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
            resolution: "*".into(),
            bound: 0.02,
            kind: "abs".into(),
            why: "test".into(),
            gate: true,
            why_not_gated: None,
        };
        assert!(violations(&rows, std::slice::from_ref(&t)).is_empty());
        t.bound = 0.01;
        assert_eq!(violations(&rows, std::slice::from_ref(&t)).len(), 1);
        // The same bound as a target is scored but does not fail the check.
        t.gate = false;
        t.why_not_gated = Some("test".into());
        assert!(violations(&rows, std::slice::from_ref(&t)).is_empty());
        assert!(check(&rows, std::slice::from_ref(&t)).is_ok());
        assert_eq!(target_misses(&rows, std::slice::from_ref(&t)).len(), 1);
        assert!(!summarise(&rows, &[t])[0].holds());
    }

    fn tol(metric: &str, closure: &str, bound: f64) -> Tolerance {
        Tolerance {
            case: "*".into(),
            metric: metric.into(),
            closure: closure.into(),
            variant: "*".into(),
            resolution: "*".into(),
            bound,
            kind: "abs".into(),
            why: "test".into(),
            gate: true,
            why_not_gated: None,
        }
    }

    fn row_at(closure: &str, resolution: &str, metric: &str, v: f64) -> MetricRow {
        MetricRow {
            closure: closure.into(),
            resolution: resolution.into(),
            ..row(metric, v)
        }
    }

    #[test]
    fn resolution_selects_rows() {
        let rows = vec![
            row_at("none", "paper", "m", 0.01),
            row_at("none", "paperx2", "m", 0.09),
        ];
        let mut t = tol("m", "*", 0.05);
        assert_eq!(violations(&rows, std::slice::from_ref(&t)).len(), 1);
        t.resolution = "paper".into();
        assert!(violations(&rows, std::slice::from_ref(&t)).is_empty());
        t.resolution = "paperx2".into();
        assert_eq!(violations(&rows, std::slice::from_ref(&t))[0].value, 0.09);
        // A label of the same factor matches (a `run --resolution 2` row is labelled "2").
        let two = vec![row_at("none", "2", "m", 0.09)];
        assert_eq!(violations(&two, std::slice::from_ref(&t)).len(), 1);
        t.resolution = "paperx4".into();
        assert_eq!(summarise(&rows, &[t])[0].rows, 0);
        assert_eq!(resolution_factor("paper"), Some(1.0));
        assert_eq!(resolution_factor("2x2"), Some(4.0));
        assert_eq!(resolution_factor("0.5"), Some(0.5));
        assert_eq!(resolution_factor("fine"), None);
        assert_eq!(resolution_factor("paperx0"), None);
    }

    #[test]
    fn best_closure_is_the_one_closest_to_holding() {
        // Closure a: one row out of bound; b: all within; c: all within with a larger worst.
        let rows = vec![
            row_at("a", "paper", "e[h=1]", 0.01),
            row_at("a", "paper", "e[h=2]", 0.30),
            row_at("b", "paper", "e[h=1]", -0.08),
            row_at("b", "paper", "e[h=2]", 0.02),
            row_at("c", "paper", "e[h=1]", 0.09),
            row_at("c", "paper", "e[h=2]", 0.01),
        ];
        let t = tol("e[*", BEST_CLOSURE, 0.10);
        let o = &summarise(&rows, std::slice::from_ref(&t))[0];
        assert_eq!(o.best_closure.as_deref(), Some("b"));
        assert!(o.holds());
        assert_eq!((o.rows, o.worst), (2, Some(-0.08)));
        // Tightened below every closure's worst: the best is the smallest worst (b, 0.08),
        // and the check names its violations only.
        let t = tol("e[*", BEST_CLOSURE, 0.05);
        let o = &summarise(&rows, std::slice::from_ref(&t))[0];
        assert_eq!(o.best_closure.as_deref(), Some("b"));
        assert_eq!(o.violations.len(), 1);
        assert_eq!(violations(&rows, &[t]).len(), 1);
        // No matching row: holds vacuously, with no closure named.
        let o = &summarise(&rows, &[tol("x", BEST_CLOSURE, 0.1)])[0];
        assert!(o.holds() && o.rows == 0 && o.best_closure.is_none());
    }

    #[test]
    fn a_target_needs_its_reason_and_a_gate_refuses_one() {
        let dir = std::env::temp_dir().join(format!("mps-check-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("t.toml");
        let entry = "[[tolerance]]\ncase = \"*\"\nmetric = \"m\"\nbound = 1.0\nkind = \"abs\"\nwhy = \"w\"\n";
        for (extra, ok) in [
            ("", true),
            ("gate = false\n", false),
            ("gate = false\nwhy_not_gated = \" \"\n", false),
            ("gate = false\nwhy_not_gated = \"measured\"\n", true),
            ("why_not_gated = \"measured\"\n", false),
            ("resolution = \"paperx2\"\n", true),
            ("resolution = \"fine\"\n", false),
        ] {
            std::fs::write(&f, format!("{entry}{extra}")).unwrap();
            assert_eq!(load(&f).is_ok(), ok, "{extra:?}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
