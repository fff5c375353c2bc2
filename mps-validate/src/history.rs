//! `reports/nightly/history.csv`: every metric of every night, one row per metric and night.
//!
//! Columns: `date,commit,profile,case,closure,variant,resolution,metric,value,rel_error,unit`
//! (`date` is `YYYY-MM-DD`; `rel_error` is empty for rows without a reference). A night is
//! identified by its date and profile: recording a night replaces the rows of the same date
//! and profile, so a rerun on the same date does not duplicate them. Rows are kept sorted by
//! date (stable, so a night's rows stay in metrics.csv order).

use crate::check::metric_matches;
use crate::output::MetricRow;
use mps_cases::Metric;
use std::path::{Path, PathBuf};

/// The columns of history.csv, in order.
pub const HISTORY_HEADER: [&str; 11] = [
    "date",
    "commit",
    "profile",
    "case",
    "closure",
    "variant",
    "resolution",
    "metric",
    "value",
    "rel_error",
    "unit",
];

/// One row of history.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryRow {
    /// `YYYY-MM-DD`.
    pub date: String,
    /// Commit (or tag) of the build.
    pub commit: String,
    /// Report profile (`nightly`, `default`, ...).
    pub profile: String,
    /// The metrics row (value, rel_error and unit; no reference or source).
    pub row: MetricRow,
}

/// Errors of the history file.
#[derive(Debug, thiserror::Error)]
pub enum HistoryError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a history file of the expected shape.
    #[error("{path}: {message}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong (with the line).
        message: String,
    },
    /// A date that is not `YYYY-MM-DD`.
    #[error("date '{0}': expected YYYY-MM-DD")]
    BadDate(String),
    /// The metrics of a night cannot be read.
    #[error("{path}: {message}")]
    Metrics {
        /// The metrics.csv.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
}

/// Days since 1970-01-01 of a `YYYY-MM-DD` date (the proleptic Gregorian calendar), or
/// [`HistoryError::BadDate`].
pub fn day_number(date: &str) -> Result<i64, HistoryError> {
    let bad = || HistoryError::BadDate(date.into());
    let b = date.as_bytes();
    if b.len() != 10 || b[4] != b'-' || b[7] != b'-' {
        return Err(bad());
    }
    let part = |r: std::ops::Range<usize>| -> Result<i64, HistoryError> {
        let s = &date[r];
        if !s.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        s.parse().map_err(|_| bad())
    };
    let (y, m, d) = (part(0..4)?, part(5..7)?, part(8..10)?);
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let days_in = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    if !(1..=12).contains(&m) || d < 1 || d > days_in[(m - 1) as usize] {
        return Err(bad());
    }
    // Days from civil (H. Hinnant's algorithm).
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    Ok(era * 146_097 + doe - 719_468)
}

/// The `YYYY-MM-DD` date of a day number (inverse of [`day_number`]).
pub fn date_of(day: i64) -> String {
    let z = day + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Reads history.csv; a missing file is an empty history.
pub fn read(path: &Path) -> Result<Vec<HistoryRow>, HistoryError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let malformed = |message: String| HistoryError::Malformed {
        path: path.into(),
        message,
    };
    let mut rd = csv::Reader::from_path(path).map_err(|e| malformed(e.to_string()))?;
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| malformed(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    if header != HISTORY_HEADER {
        return Err(malformed(format!(
            "unexpected header {header:?}, expected {HISTORY_HEADER:?}"
        )));
    }
    let mut out = Vec::new();
    for (i, rec) in rd.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| malformed(format!("line {line}: {e}")))?;
        day_number(&rec[0]).map_err(|e| malformed(format!("line {line}: {e}")))?;
        let num = |k: usize| -> Result<Option<f64>, HistoryError> {
            let s = &rec[k];
            if s.is_empty() {
                return Ok(None);
            }
            s.parse::<f64>().map(Some).map_err(|_| {
                malformed(format!(
                    "line {line}: bad number '{s}' in {}",
                    HISTORY_HEADER[k]
                ))
            })
        };
        out.push(HistoryRow {
            date: rec[0].into(),
            commit: rec[1].into(),
            profile: rec[2].into(),
            row: MetricRow {
                case: rec[3].into(),
                closure: rec[4].into(),
                variant: rec[5].into(),
                resolution: rec[6].into(),
                metric: Metric {
                    metric: rec[7].into(),
                    value: num(8)?.unwrap_or(f64::NAN),
                    reference: None,
                    rel_error: num(9)?,
                    unit: rec[10].into(),
                    source: String::new(),
                },
            },
        });
    }
    Ok(out)
}

fn to_csv(rows: &[HistoryRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(HISTORY_HEADER)?;
    for h in rows {
        let r = &h.row;
        w.write_record([
            h.date.as_str(),
            &h.commit,
            &h.profile,
            &r.case,
            &r.closure,
            &r.variant,
            &r.resolution,
            &r.metric.metric,
            &format!("{}", r.metric.value),
            &r.metric
                .rel_error
                .map(|v| format!("{v}"))
                .unwrap_or_default(),
            &r.metric.unit,
        ])?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

/// What [`record`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recorded {
    /// Rows of the same date and profile removed.
    pub replaced: usize,
    /// Rows added.
    pub added: usize,
    /// Rows in the file afterwards.
    pub total: usize,
}

/// Records the night `date` (`profile`, built from `commit`) of `metrics` in the history file
/// at `path`: rows of the same date and profile are replaced, the others kept; the file is
/// written atomically.
pub fn record(
    path: &Path,
    date: &str,
    commit: &str,
    profile: &str,
    metrics: &[MetricRow],
) -> Result<Recorded, HistoryError> {
    day_number(date)?;
    let mut rows = read(path)?;
    let before = rows.len();
    rows.retain(|h| !(h.date == date && h.profile == profile));
    let replaced = before - rows.len();
    rows.extend(metrics.iter().map(|r| HistoryRow {
        date: date.into(),
        commit: commit.into(),
        profile: profile.into(),
        row: r.clone(),
    }));
    rows.sort_by(|a, b| a.date.cmp(&b.date));
    let bytes = to_csv(&rows).map_err(|e| HistoryError::Malformed {
        path: path.into(),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(path, &bytes).map_err(|e| HistoryError::Io {
        path: path.into(),
        source: std::io::Error::other(format!("{e:#}")),
    })?;
    Ok(Recorded {
        replaced,
        added: metrics.len(),
        total: rows.len(),
    })
}

/// A selection of history rows.
#[derive(Debug, Clone, Default)]
pub struct Query {
    /// Metric name or prefix ending in `*`.
    pub metric: Option<String>,
    /// First date kept (`YYYY-MM-DD`).
    pub since: Option<String>,
    /// Profile kept.
    pub profile: Option<String>,
    /// Case kept.
    pub case: Option<String>,
}

impl Query {
    /// Whether `h` is selected.
    pub fn selects(&self, h: &HistoryRow) -> bool {
        self.metric
            .as_deref()
            .is_none_or(|m| metric_matches(m, &h.row.metric.metric))
            && self.since.as_deref().is_none_or(|s| h.date.as_str() >= s)
            && self.profile.as_deref().is_none_or(|p| h.profile == p)
            && self.case.as_deref().is_none_or(|c| h.row.case == c)
    }
}

/// The selected rows as an aligned text table (what `history` prints).
pub fn table(rows: &[&HistoryRow]) -> String {
    let mut s = format!(
        "{:<10} {:<10} {:<8} {:<20} {:<13} {:<12} {:<8} {:<44} {:>14}\n",
        "date", "commit", "profile", "case", "closure", "variant", "res", "metric", "value"
    );
    for h in rows {
        let r = &h.row;
        s.push_str(&format!(
            "{:<10} {:<10} {:<8} {:<20} {:<13} {:<12} {:<8} {:<44} {:>14.6e}\n",
            h.date,
            h.commit,
            h.profile,
            r.case,
            r.closure,
            r.variant,
            r.resolution,
            r.metric.metric,
            r.metric.value
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_round_trip_and_bad_dates_are_refused() {
        assert_eq!(day_number("1970-01-01").unwrap(), 0);
        assert_eq!(
            day_number("2026-12-20").unwrap() - day_number("2026-11-30").unwrap(),
            20
        );
        assert_eq!(
            day_number("2024-03-01").unwrap() - day_number("2024-02-28").unwrap(),
            2
        );
        for d in ["2026-12-20", "2000-02-29", "1999-12-31"] {
            assert_eq!(date_of(day_number(d).unwrap()), d);
        }
        for d in [
            "2026-13-01",
            "2026-02-29",
            "20261220",
            "2026-1-20",
            "yyyy-mm-dd",
            "",
        ] {
            assert!(day_number(d).is_err(), "{d}");
        }
    }

    #[test]
    fn a_malformed_history_names_the_line() {
        let dir = std::env::temp_dir().join(format!("mps-history-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("history.csv");
        let head = HISTORY_HEADER.join(",");
        std::fs::write(
            &p,
            format!("{head}\n2026-12-20,abc,nightly,c,none,v,paper,m,x,,1\n"),
        )
        .unwrap();
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("bad number"), "{e}");
        std::fs::write(&p, "date,value\n").unwrap();
        assert!(read(&p)
            .unwrap_err()
            .to_string()
            .contains("unexpected header"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
