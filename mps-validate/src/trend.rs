//! Trend figures of the nightly report: per entry of the tolerances file (gates and
//! targets), the number the entry bounds ([`crate::check::measured`]: the value, or the
//! relative error for `kind = "rel"`) over the nights of `history.csv`, with the bound drawn.
//!
//! One line per matching row (closure, variant, resolution, metric); an entry matching more
//! than [`MAX_SERIES`] rows per night (a sweep under every closure) is drawn as its worst row
//! per night instead, the row that decides the entry's state ([`crate::check::summarise`]).

use crate::check::{self, Tolerance, BEST_CLOSURE};
use crate::history::{date_of, day_number, HistoryError, HistoryRow};
use crate::output::MetricRow;
use crate::plots::{legend_corner, Series};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most lines in one figure; more matching rows are drawn as the worst row per night.
pub const MAX_SERIES: usize = 8;

/// Errors drawing the trends.
#[derive(Debug, thiserror::Error)]
pub enum TrendError {
    /// The output directory or a file cannot be written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// plotters failed.
    #[error("drawing {path}: {message}")]
    Draw {
        /// The figure.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// A bad date in the history.
    #[error(transparent)]
    History(#[from] HistoryError),
}

/// One figure written.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name inside the output directory.
    pub file: String,
    /// The figure's title.
    pub title: String,
    /// Lines drawn (1 when the worst row per night is drawn).
    pub lines: usize,
    /// Nights with data.
    pub nights: usize,
}

/// A line: a label and points (day number, measured value).
type Line = (String, Vec<(f64, f64)>);

const PALETTE: [RGBColor; MAX_SERIES] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

fn slug(s: &str) -> String {
    if s == "*" {
        return "any".into();
    }
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() || c == '.' {
            out.push(c);
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

/// The lines of entry `t` over `history` (empty when no row matches).
fn lines(history: &[HistoryRow], t: &Tolerance) -> Result<Vec<Line>, HistoryError> {
    let closure = if t.closure == BEST_CLOSURE {
        "*"
    } else {
        &t.closure
    };
    let pat = [
        t.case.as_str(),
        &t.metric,
        closure,
        &t.variant,
        &t.resolution,
    ];
    let mut nights: BTreeMap<i64, Vec<MetricRow>> = BTreeMap::new();
    for h in history.iter().filter(|h| check::row_selected(pat, &h.row)) {
        nights
            .entry(day_number(&h.date)?)
            .or_default()
            .push(h.row.clone());
    }
    // (closure, variant, resolution, metric) and the points of that row.
    type Keyed = ([String; 4], Vec<(f64, f64)>);
    let mut keyed: Vec<Keyed> = Vec::new();
    for (&day, rows) in &nights {
        for r in rows {
            let id = [
                r.closure.clone(),
                r.variant.clone(),
                r.resolution.clone(),
                r.metric.metric.clone(),
            ];
            let p = (day as f64, check::measured(&t.kind, r));
            match keyed.iter_mut().find(|l| l.0 == id) {
                Some(l) => l.1.push(p),
                None => keyed.push((id, vec![p])),
            }
        }
    }
    if keyed.len() <= MAX_SERIES {
        // Labels name only what differs between the lines (the title gives the rest).
        let varies: Vec<usize> = (0..4)
            .filter(|&k| keyed.iter().any(|l| l.0[k] != keyed[0].0[k]))
            .collect();
        return Ok(keyed
            .into_iter()
            .map(|(id, p)| {
                let label = if varies.is_empty() {
                    id[3].clone()
                } else {
                    varies
                        .iter()
                        .map(|&k| id[k].as_str())
                        .collect::<Vec<_>>()
                        .join(" ")
                };
                (label, p)
            })
            .collect());
    }
    let mut worst = Vec::new();
    for (&day, rows) in &nights {
        let o = &check::summarise(rows, std::slice::from_ref(t))[0];
        if let Some(w) = o.worst {
            worst.push((day as f64, w));
        }
    }
    Ok(vec![(
        if t.closure == BEST_CLOSURE {
            format!("worst row of the best closure ({} rows match)", keyed.len())
        } else {
            format!("worst of the {} matching rows", keyed.len())
        },
        worst,
    )])
}

/// The unit of the rows `t` selects (the first one's; `1` without).
fn unit_of(history: &[HistoryRow], t: &Tolerance) -> String {
    let closure = if t.closure == BEST_CLOSURE {
        "*"
    } else {
        &t.closure
    };
    history
        .iter()
        .find(|h| {
            check::row_selected(
                [&t.case, &t.metric, closure, &t.variant, &t.resolution],
                &h.row,
            )
        })
        .map(|h| h.row.metric.unit.clone())
        .filter(|u| !u.is_empty())
        .unwrap_or_else(|| "1".into())
}

/// Draws one SVG per entry of `tols` with data in `history` into `dir`, named
/// `trend_NN_<case>_<metric>_<closure>_<variant>_<resolution>.svg` (NN: the entry's place in
/// the file; `*` reads `any`).
pub fn render(
    history: &[HistoryRow],
    tols: &[Tolerance],
    dir: &Path,
) -> Result<Vec<Figure>, TrendError> {
    std::fs::create_dir_all(dir).map_err(|source| TrendError::Io {
        path: dir.into(),
        source,
    })?;
    let mut out = Vec::new();
    for (i, t) in tols.iter().enumerate() {
        let lines = lines(history, t)?;
        if lines.is_empty() {
            continue;
        }
        let file = format!(
            "trend_{:02}_{}_{}_{}_{}_{}.svg",
            i + 1,
            slug(&t.case),
            slug(&t.metric),
            slug(&t.closure),
            slug(&t.variant),
            slug(&t.resolution)
        );
        let title = format!(
            "{}: {} {} ({} {} {}), {} <= {}",
            if t.gate { "gate" } else { "target" },
            t.case,
            t.metric,
            t.closure,
            t.variant,
            t.resolution,
            match t.kind.as_str() {
                "rel" => "|rel_error|",
                "abs" => "|value|",
                _ => "value",
            },
            t.bound
        );
        let nights = {
            let mut d: Vec<i64> = lines
                .iter()
                .flat_map(|l| l.1.iter().map(|p| p.0 as i64))
                .collect();
            d.sort_unstable();
            d.dedup();
            d.len()
        };
        let unit = unit_of(history, t);
        draw(&dir.join(&file), &title, t, &unit, &lines)?;
        out.push(Figure {
            file,
            title,
            lines: lines.len(),
            nights,
        });
    }
    Ok(out)
}

fn draw(
    path: &Path,
    title: &str,
    t: &Tolerance,
    unit: &str,
    lines: &[Line],
) -> Result<(), TrendError> {
    let err = |e: &dyn std::fmt::Display| TrendError::Draw {
        path: path.into(),
        message: e.to_string(),
    };
    let pts = || {
        lines
            .iter()
            .flat_map(|l| l.1.iter())
            .filter(|p| p.1.is_finite())
    };
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut y0, mut y1) = (t.bound, t.bound);
    for p in pts() {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if !x0.is_finite() {
        x0 = 0.0;
        x1 = 0.0;
    }
    // |value| or |rel_error| bounds: the lower bound is drawn when a value is negative.
    let two_sided = t.kind != "max" && y0 < 0.0;
    if two_sided {
        y0 = y0.min(-t.bound);
    }
    let pad_y = if y1 > y0 {
        0.08 * (y1 - y0)
    } else {
        0.5 * y0.abs().max(1e-12)
    };
    let (x0, x1) = (x0 - 0.5, x1 + 0.5);
    let (y0, y1) = (y0 - pad_y, y1 + pad_y);
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        let days = (x1 - x0).round() as usize;
        chart
            .configure_mesh()
            .x_desc("night (UTC date)")
            .y_desc(if t.kind == "rel" {
                "rel_error (value vs reference) [1]".to_string()
            } else {
                format!("value [{unit}]")
            })
            .x_labels(days.clamp(2, 8))
            .x_label_formatter(&|x| date_of(x.round() as i64))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
        let colour = if t.gate {
            RGBColor(200, 0, 0)
        } else {
            RGBColor(230, 140, 0)
        };
        let mut bounds = vec![t.bound];
        if two_sided {
            bounds.push(-t.bound);
        }
        for (k, b) in bounds.into_iter().enumerate() {
            let s = chart
                .draw_series(DashedLineSeries::new(
                    [(x0, b), (x1, b)],
                    8,
                    5,
                    colour.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
            if k == 0 {
                s.label(format!(
                    "bound {} ({})",
                    t.bound,
                    if t.gate { "gate" } else { "target" }
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            }
        }
        for (k, (label, p)) in lines.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let finite: Vec<(f64, f64)> = p.iter().copied().filter(|q| q.1.is_finite()).collect();
            chart
                .draw_series(LineSeries::new(finite.iter().copied(), c.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(finite.iter().map(|&q| Circle::new(q, 4, c.filled())))
                .map_err(|e| err(&e))?;
        }
        let mut placed: Vec<Series> = lines
            .iter()
            .map(|(l, p)| Series::line(l, BLACK, p.clone()))
            .collect();
        placed.push(Series::line(
            "bound",
            BLACK,
            vec![(x0, t.bound), (x1, t.bound)],
        ));
        let at = legend_corner(&placed, (x0, x1), (y0, y1), |y| y);
        chart
            .configure_series_labels()
            .position(at)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    std::fs::rename(&tmp, path).map_err(|source| TrendError::Io {
        path: path.into(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mps_cases::Metric;

    fn night(date: &str, closure: &str, metric: &str, v: f64) -> HistoryRow {
        HistoryRow {
            date: date.into(),
            commit: "c".into(),
            profile: "nightly".into(),
            row: MetricRow {
                case: "still-water".into(),
                closure: closure.into(),
                variant: "higher-order".into(),
                resolution: "paper".into(),
                metric: Metric::plain(metric, v, "m/s", ""),
            },
        }
    }

    fn tol(metric: &str, closure: &str) -> Tolerance {
        Tolerance {
            case: "still-water".into(),
            metric: metric.into(),
            closure: closure.into(),
            variant: "*".into(),
            resolution: "*".into(),
            bound: 0.014,
            kind: "max".into(),
            why: "t".into(),
            gate: true,
            why_not_gated: None,
        }
    }

    #[test]
    fn one_line_per_row_and_the_worst_when_there_are_too_many() {
        let mut h = vec![
            night("2026-12-20", "none", "max_speed_end", 0.001),
            night("2026-12-21", "none", "max_speed_end", 0.002),
            night("2026-12-21", "constant", "max_speed_end", 0.004),
        ];
        let l = lines(&h, &tol("max_speed_end", "*")).unwrap();
        assert_eq!(l.len(), 2);
        assert_eq!(l[0].1.len(), 2);
        assert_eq!(lines(&h, &tol("other", "*")).unwrap().len(), 0);
        for k in 0..=MAX_SERIES {
            h.push(night("2026-12-21", "none", &format!("m[k={k}]"), k as f64));
        }
        let l = lines(&h, &tol("m[*", BEST_CLOSURE)).unwrap();
        assert_eq!(l.len(), 1, "{l:?}");
        assert_eq!(
            l[0].1,
            vec![(day_number("2026-12-21").unwrap() as f64, MAX_SERIES as f64)]
        );
    }

    #[test]
    fn a_figure_per_entry_with_data() {
        let h = vec![
            night("2026-12-20", "none", "max_speed_end", 0.001),
            night("2026-12-21", "none", "max_speed_end", 0.002),
        ];
        let dir = std::env::temp_dir().join(format!("mps-trend-{}", std::process::id()));
        let figs = render(&h, &[tol("max_speed_end", "none"), tol("x", "*")], &dir).unwrap();
        assert_eq!(figs.len(), 1);
        assert_eq!(figs[0].nights, 2);
        let svg = std::fs::read_to_string(dir.join(&figs[0].file)).unwrap();
        assert!(
            svg.contains("2026-12-21") && svg.contains("bound 0.014"),
            "labels"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
