//! `diff OLD NEW`: what changed between two reports' metrics.csv.
//!
//! Every row present in both (keyed by case, closure, variant, resolution and metric) with
//! its old and new value, relative change and whether the change exceeds the row's noise
//! floor ([`crate::noise`]); the rows only in one side; every gate and target of the
//! tolerances file whose state changed (scored by [`crate::check::summarise`] on each side).
//! `wall_time_s` and `steps` rows (and their per-member `[...]` rows) are performance and
//! kept apart from the physics. Rendering to Markdown and CSV is in [`crate::diff_render`].

use crate::check::{self, Tolerance};
use crate::noise::{self, FloorKind, NoiseFloor};
use crate::output::{read_metrics_csv, MetricRow};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Errors of `diff`.
#[derive(Debug, thiserror::Error)]
pub enum DiffError {
    /// Neither a metrics.csv file nor a directory holding one.
    #[error("{0}: no such file or directory (expected a metrics.csv or a report directory)")]
    Missing(PathBuf),
    /// A report directory without metrics.csv.
    #[error("{0}: the directory holds no metrics.csv")]
    NoMetrics(PathBuf),
    /// metrics.csv cannot be read or parsed.
    #[error("{path}: {message}")]
    Metrics {
        /// The file.
        path: PathBuf,
        /// The reader's message (with its cause).
        message: String,
    },
    /// The same row key twice in one file.
    #[error("{path}: row {key} appears twice")]
    Duplicate {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
    },
}

/// The metrics.csv of a diff argument: the file itself, or `DIR/metrics.csv`.
pub fn metrics_path(arg: &Path) -> Result<PathBuf, DiffError> {
    if arg.is_dir() {
        let p = arg.join("metrics.csv");
        if p.is_file() {
            Ok(p)
        } else {
            Err(DiffError::NoMetrics(arg.into()))
        }
    } else if arg.is_file() {
        Ok(arg.into())
    } else {
        Err(DiffError::Missing(arg.into()))
    }
}

/// Reads the metrics of a diff argument (file or report directory).
pub fn read_side(arg: &Path) -> Result<(PathBuf, Vec<MetricRow>), DiffError> {
    let path = metrics_path(arg)?;
    let rows = read_metrics_csv(&path).map_err(|e| DiffError::Metrics {
        path: path.clone(),
        message: format!("{e:#}"),
    })?;
    Ok((path, rows))
}

/// The identity of a metrics row: (case, closure, variant, resolution, metric).
pub type Key = (String, String, String, String, String);

/// The key of a row.
pub fn key(r: &MetricRow) -> Key {
    (
        r.case.clone(),
        r.closure.clone(),
        r.variant.clone(),
        r.resolution.clone(),
        r.metric.metric.clone(),
    )
}

/// Whether a metric is a performance figure (`wall_time_s`, `steps`, and their per-member
/// rows `wall_time_s[H/h=0.30]`, `steps[h=0.50]`, ...).
pub fn is_performance(metric: &str) -> bool {
    let base = metric.split('[').next().unwrap_or(metric);
    base == "wall_time_s" || base == "steps"
}

/// One row present in both sides.
#[derive(Debug, Clone)]
pub struct Changed {
    /// The row of NEW (its unit, reference and source are shown).
    pub row: MetricRow,
    /// OLD's value.
    pub old: f64,
    /// NEW's value.
    pub new: f64,
    /// (new - old) / |old| (0 when equal, infinite from 0).
    pub rel_change: f64,
    /// The floor that applies, if any entry selects the row.
    pub floor: Option<NoiseFloor>,
    /// The change measured as the floor measures it divided by the floor (0 when unchanged;
    /// infinite for a change of a bit-exact metric or of a row without a floor).
    pub over_floor: f64,
    /// A performance row ([`is_performance`]).
    pub performance: bool,
}

impl Changed {
    /// Whether the values differ at all (NaN on both sides counts as equal).
    pub fn changed(&self) -> bool {
        !(self.old == self.new || (self.old.is_nan() && self.new.is_nan()))
    }
    /// Whether the change exceeds the floor (any change, without a floor).
    pub fn beyond_floor(&self) -> bool {
        self.changed() && self.over_floor > 1.0
    }
}

/// The state of one tolerance entry over one side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Every matching row within the bound.
    Holds,
    /// This many matching rows outside the bound.
    Fails(usize),
    /// No row matches.
    NoRows,
}

impl State {
    fn of(o: &check::Outcome) -> State {
        if o.rows == 0 {
            State::NoRows
        } else if o.holds() {
            State::Holds
        } else {
            State::Fails(o.violations.len())
        }
    }
    /// How the state reads for a gate (`pass` / `FAIL`) or a target (`met` / `missed`).
    pub fn label(self, gate: bool) -> String {
        match (self, gate) {
            (State::NoRows, _) => "no rows".into(),
            (State::Holds, true) => "pass".into(),
            (State::Holds, false) => "met".into(),
            (State::Fails(n), true) => format!("FAIL ({n} row(s))"),
            (State::Fails(n), false) => format!("missed ({n} row(s))"),
        }
    }
    /// Whether it fails.
    pub fn fails(self) -> bool {
        matches!(self, State::Fails(_))
    }
}

/// A tolerance entry scored on both sides.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The entry.
    pub tolerance: Tolerance,
    /// State over OLD.
    pub old: State,
    /// State over NEW.
    pub new: State,
    /// Worst value over OLD (see [`check::Outcome::worst`]).
    pub old_worst: Option<f64>,
    /// Worst value over NEW.
    pub new_worst: Option<f64>,
}

impl Scored {
    /// Whether the state changed (pass <-> fail, met <-> missed, rows appeared or went).
    pub fn changed(&self) -> bool {
        std::mem::discriminant(&self.old) != std::mem::discriminant(&self.new)
    }
    /// A gate that fails on NEW and did not on OLD.
    pub fn newly_failing_gate(&self) -> bool {
        self.tolerance.gate && self.new.fails() && !self.old.fails()
    }
}

/// The comparison of two metrics tables.
#[derive(Debug, Clone)]
pub struct Diff {
    /// OLD's metrics.csv.
    pub old_path: PathBuf,
    /// NEW's metrics.csv.
    pub new_path: PathBuf,
    /// Rows in both, in NEW's order.
    pub both: Vec<Changed>,
    /// Rows only in OLD, in OLD's order.
    pub only_old: Vec<MetricRow>,
    /// Rows only in NEW, in NEW's order.
    pub only_new: Vec<MetricRow>,
    /// Every tolerance entry, in file order, scored on both sides.
    pub scored: Vec<Scored>,
}

impl Diff {
    /// The entries whose state changed.
    pub fn state_changes(&self) -> impl Iterator<Item = &Scored> {
        self.scored.iter().filter(|s| s.changed())
    }
    /// The gates that newly fail (exit status 1 of `diff`).
    pub fn newly_failing_gates(&self) -> Vec<&Scored> {
        self.scored
            .iter()
            .filter(|s| s.newly_failing_gate())
            .collect()
    }
    /// Physics rows in both (not performance).
    pub fn physics(&self) -> impl Iterator<Item = &Changed> {
        self.both.iter().filter(|c| !c.performance)
    }
    /// Performance rows in both.
    pub fn performance(&self) -> impl Iterator<Item = &Changed> {
        self.both.iter().filter(|c| c.performance)
    }
    /// Whether nothing differs: every common row equal, no row on one side only, no state
    /// change.
    pub fn is_empty(&self) -> bool {
        self.only_old.is_empty()
            && self.only_new.is_empty()
            && self.both.iter().all(|c| !c.changed())
            && self.state_changes().next().is_none()
    }
}

fn index(path: &Path, rows: &[MetricRow]) -> Result<BTreeMap<Key, usize>, DiffError> {
    let mut m = BTreeMap::new();
    for (i, r) in rows.iter().enumerate() {
        if m.insert(key(r), i).is_some() {
            let k = key(r);
            return Err(DiffError::Duplicate {
                path: path.into(),
                key: format!("{} {} {} {} {}", k.0, k.1, k.2, k.3, k.4),
            });
        }
    }
    Ok(m)
}

/// Compares `old` with `new` under `floors` and `tols` (paths name the sides in errors and
/// in the rendered report).
pub fn diff(
    (old_path, old): (&Path, &[MetricRow]),
    (new_path, new): (&Path, &[MetricRow]),
    floors: &[NoiseFloor],
    tols: &[Tolerance],
) -> Result<Diff, DiffError> {
    let old_ix = index(old_path, old)?;
    let new_ix = index(new_path, new)?;
    let mut both = Vec::new();
    let mut only_new = Vec::new();
    for r in new {
        let Some(&i) = old_ix.get(&key(r)) else {
            only_new.push(r.clone());
            continue;
        };
        let (o, n) = (old[i].metric.value, r.metric.value);
        let floor = noise::floor_for(floors, r).cloned();
        let rel_change = if o == n || (o.is_nan() && n.is_nan()) {
            0.0
        } else {
            (n - o) / o.abs()
        };
        let over_floor = match &floor {
            Some(f) => {
                let c = f.change(o, n);
                if c == 0.0 {
                    0.0
                } else if f.floor == 0.0 {
                    f64::INFINITY
                } else {
                    c / f.floor
                }
            }
            // No floor: any change is news.
            None if noise::change_of(FloorKind::Abs, o, n) == 0.0 => 0.0,
            None => f64::INFINITY,
        };
        both.push(Changed {
            row: r.clone(),
            old: o,
            new: n,
            rel_change,
            floor,
            over_floor,
            performance: is_performance(&r.metric.metric),
        });
    }
    let only_old = old
        .iter()
        .filter(|r| !new_ix.contains_key(&key(r)))
        .cloned()
        .collect();
    let so = check::summarise(old, tols);
    let sn = check::summarise(new, tols);
    let scored = so
        .iter()
        .zip(&sn)
        .map(|(a, b)| Scored {
            tolerance: b.tolerance.clone(),
            old: State::of(a),
            new: State::of(b),
            old_worst: a.worst,
            new_worst: b.worst,
        })
        .collect();
    Ok(Diff {
        old_path: old_path.into(),
        new_path: new_path.into(),
        both,
        only_old,
        only_new,
        scored,
    })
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

    fn floors() -> Vec<NoiseFloor> {
        noise::parse(
            "[[floor]]\ncase = \"*\"\nmetric = \"*\"\nkind = \"rel\"\nfloor = 0.01\nwhy = \"w\"\n",
            Path::new("t.toml"),
        )
        .unwrap()
    }

    #[test]
    fn performance_rows_are_recognised() {
        assert!(is_performance("wall_time_s"));
        assert!(is_performance("steps[H/h=0.30]"));
        assert!(!is_performance("wall_time"));
        assert!(!is_performance("steps_total"));
        assert!(!is_performance("R_over_h[H/h=0.30]"));
    }

    #[test]
    fn changes_are_flagged_against_the_floor() {
        let old = vec![
            row("a", 1.0),
            row("b", 1.0),
            row("steps", 100.0),
            row("gone", 1.0),
        ];
        let new = vec![
            row("a", 1.005),
            row("b", 1.02),
            row("steps", 90.0),
            row("c", 1.0),
        ];
        let p = Path::new("x");
        let d = diff((p, &old), (p, &new), &floors(), &[]).unwrap();
        assert!(!d.is_empty());
        let flagged: Vec<&str> = d
            .both
            .iter()
            .filter(|c| c.beyond_floor())
            .map(|c| c.row.metric.metric.as_str())
            .collect();
        assert_eq!(flagged, ["b", "steps"]);
        assert_eq!(d.performance().count(), 1);
        assert_eq!(d.only_old[0].metric.metric, "gone");
        assert_eq!(d.only_new[0].metric.metric, "c");
        assert!((d.both[1].rel_change - 0.02).abs() < 1e-12);
    }

    #[test]
    fn a_duplicate_row_is_refused() {
        let rows = vec![row("a", 1.0), row("a", 2.0)];
        let p = Path::new("x");
        let e = diff((p, &rows), (p, &rows), &[], &[]).unwrap_err();
        assert!(matches!(e, DiffError::Duplicate { .. }), "{e}");
    }

    #[test]
    fn missing_sides_are_named() {
        let e = metrics_path(Path::new("/nonexistent/report")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/report"), "{e}");
        let dir = std::env::temp_dir().join(format!("mps-diff-empty-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(matches!(metrics_path(&dir), Err(DiffError::NoMetrics(_))));
        std::fs::remove_dir_all(&dir).ok();
    }
}
