//! Noise floors of the metrics (`mps-validate/noise_floors.toml`, beside `tolerances.toml`):
//! per metric, or metric family, the size of a change between two reports that carries no
//! information, taken from a measurement and justified by its `why`.
//!
//! `diff` flags a change beyond its floor. An entry selects rows the way a tolerance does
//! (`case`, `metric` with a trailing `*` for a family, `closure`, `variant`, `resolution`;
//! [`crate::check::row_selected`]); the first entry in file order that selects a row gives its
//! floor, so specific entries come before the catch-all at the end of the file.

use crate::check::{resolution_factor, row_selected};
use crate::output::MetricRow;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// How a floor measures a change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FloorKind {
    /// |new - old| / |old|.
    Rel,
    /// |new - old|, in the metric's unit.
    Abs,
}

impl FloorKind {
    /// The name used in the file and in the diff's tables.
    pub fn name(self) -> &'static str {
        match self {
            FloorKind::Rel => "rel",
            FloorKind::Abs => "abs",
        }
    }
}

/// One entry of the noise-floors file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseFloor {
    /// Case name or `*`.
    pub case: String,
    /// Metric name, or a prefix ending in `*`.
    pub metric: String,
    /// Closure name or `*` (default).
    #[serde(default = "star")]
    pub closure: String,
    /// Variant slug or `*` (default).
    #[serde(default = "star")]
    pub variant: String,
    /// Resolution label or `*` (default).
    #[serde(default = "star")]
    pub resolution: String,
    /// `rel` or `abs`.
    pub kind: FloorKind,
    /// The size of a change that carries no information (>= 0; 0 for bit-exact metrics).
    pub floor: f64,
    /// The measurement (document and section) the floor comes from.
    pub why: String,
}

fn star() -> String {
    "*".into()
}

impl NoiseFloor {
    /// Whether this entry selects `row`.
    pub fn selects(&self, row: &MetricRow) -> bool {
        row_selected(
            [
                &self.case,
                &self.metric,
                &self.closure,
                &self.variant,
                &self.resolution,
            ],
            row,
        )
    }

    /// The size of the change `old -> new` as this floor measures it (relative or absolute;
    /// infinite for a relative change from 0, or when exactly one side is NaN; 0 when both
    /// are equal or both NaN).
    pub fn change(&self, old: f64, new: f64) -> f64 {
        change_of(self.kind, old, new)
    }
}

/// The size of the change `old -> new` (see [`NoiseFloor::change`]).
pub fn change_of(kind: FloorKind, old: f64, new: f64) -> f64 {
    if old == new || (old.is_nan() && new.is_nan()) {
        return 0.0;
    }
    if old.is_nan() || new.is_nan() {
        return f64::INFINITY;
    }
    match kind {
        FloorKind::Abs => (new - old).abs(),
        FloorKind::Rel if old == 0.0 => f64::INFINITY,
        FloorKind::Rel => ((new - old) / old).abs(),
    }
}

/// Errors reading a noise-floors file.
#[derive(Debug, thiserror::Error)]
pub enum NoiseError {
    /// The file cannot be read.
    #[error("reading noise floors {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid TOML of the expected shape.
    #[error("{path}: invalid noise-floors file: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// An entry is invalid.
    #[error("{path}: noise floor of {metric}: {message}")]
    Entry {
        /// The file.
        path: PathBuf,
        /// The entry's metric pattern.
        metric: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    floor: Vec<NoiseFloor>,
}

/// Reads and validates a noise-floors file.
pub fn load(path: &Path) -> Result<Vec<NoiseFloor>, NoiseError> {
    let text = std::fs::read_to_string(path).map_err(|source| NoiseError::Io {
        path: path.into(),
        source,
    })?;
    parse(&text, path)
}

/// Parses the text of a noise-floors file (`path` names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<Vec<NoiseFloor>, NoiseError> {
    let f: File = toml::from_str(text).map_err(|e| NoiseError::Parse {
        path: path.into(),
        message: e.to_string(),
    })?;
    for e in &f.floor {
        let bad = |message: String| NoiseError::Entry {
            path: path.into(),
            metric: e.metric.clone(),
            message,
        };
        if !(e.floor.is_finite() && e.floor >= 0.0) {
            return Err(bad(format!("floor is {}, expected a number >= 0", e.floor)));
        }
        if e.why.trim().is_empty() {
            return Err(bad("no `why`: every floor names its measurement".into()));
        }
        if e.resolution != "*" && resolution_factor(&e.resolution).is_none() {
            return Err(bad(format!(
                "resolution is '{}', expected '*', 'paper', a factor or <base>x<k>",
                e.resolution
            )));
        }
    }
    Ok(f.floor)
}

/// The floor of `row`: the first entry that selects it, `None` when none does.
pub fn floor_for<'a>(floors: &'a [NoiseFloor], row: &MetricRow) -> Option<&'a NoiseFloor> {
    floors.iter().find(|f| f.selects(row))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mps_cases::Metric;

    fn row(case: &str, metric: &str) -> MetricRow {
        MetricRow {
            case: case.into(),
            closure: "none".into(),
            variant: "higher-order".into(),
            resolution: "paper".into(),
            metric: Metric::plain(metric, 1.0, "1", "test"),
        }
    }

    #[test]
    fn shipped_floors_parse_and_every_row_of_the_committed_report_has_one() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
        let floors = load(&dir.join("noise_floors.toml")).expect("shipped floors");
        assert!(floors.len() >= 10);
        for f in &floors {
            assert!(
                f.why.contains("docs/") || f.why.contains("No measurement"),
                "{}: the why names its document or says no measurement exists",
                f.metric
            );
        }
        let rows = crate::output::read_metrics_csv(&dir.join("../reports/metrics.csv"))
            .expect("committed metrics");
        for r in &rows {
            assert!(floor_for(&floors, r).is_some(), "{r:?} has no floor");
        }
    }

    #[test]
    fn first_match_wins_and_changes_are_measured_by_kind() {
        let text = r#"
[[floor]]
case = "landslide"
metric = "wedge_*"
kind = "abs"
floor = 1e-12
why = "w"

[[floor]]
case = "*"
metric = "*"
kind = "rel"
floor = 1e-3
why = "w"
"#;
        let floors = parse(text, Path::new("t.toml")).unwrap();
        let f = floor_for(&floors, &row("landslide", "wedge_position_error_max")).unwrap();
        assert_eq!(f.kind, FloorKind::Abs);
        let f = floor_for(&floors, &row("landslide", "volume_change_rel")).unwrap();
        assert_eq!(f.kind, FloorKind::Rel);
        assert!((change_of(FloorKind::Rel, 2.0, 2.2) - 0.1).abs() < 1e-12);
        assert!((change_of(FloorKind::Abs, 1e-15, 3e-15) - 2e-15).abs() < 1e-30);
        assert_eq!(change_of(FloorKind::Rel, 0.0, 1.0), f64::INFINITY);
        assert_eq!(change_of(FloorKind::Rel, f64::NAN, f64::NAN), 0.0);
        assert_eq!(change_of(FloorKind::Abs, f64::NAN, 1.0), f64::INFINITY);
    }

    #[test]
    fn bad_entries_are_refused_with_the_metric_named() {
        let entry = |extra: &str| {
            format!("[[floor]]\ncase = \"*\"\nmetric = \"m\"\nkind = \"rel\"\n{extra}\n")
        };
        for (extra, ok) in [
            ("floor = 0.1\nwhy = \"docs/x.md\"", true),
            ("floor = -0.1\nwhy = \"docs/x.md\"", false),
            ("floor = 0.1\nwhy = \" \"", false),
            ("floor = 0.1\nwhy = \"w\"\nresolution = \"fine\"", false),
            ("floor = 0.1\nwhy = \"w\"\nbound = 1.0", false),
        ] {
            let r = parse(&entry(extra), Path::new("t.toml"));
            assert_eq!(r.is_ok(), ok, "{extra}: {r:?}");
            if let Err(NoiseError::Entry { metric, .. }) = r {
                assert_eq!(metric, "m");
            }
        }
        assert!(matches!(
            load(Path::new("/nonexistent/noise_floors.toml")),
            Err(NoiseError::Io { .. })
        ));
    }
}
