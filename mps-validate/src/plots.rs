//! SVG figures drawn with plotters. One colour per closure/variant, the same in every plot.

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;

/// A plotted series.
#[derive(Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of a line.
    pub markers: bool,
    /// Dashed reference line.
    pub dashed: bool,
}

impl Series {
    /// A solid line.
    pub fn line(label: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            points,
            markers: false,
            dashed: false,
        }
    }
    /// Markers only.
    pub fn markers(label: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            points,
            markers: true,
            dashed: false,
        }
    }
    /// A dashed reference line.
    pub fn reference(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color: BLACK,
            points,
            markers: false,
            dashed: true,
        }
    }
}

/// Fixed colour of each closure (and of each operator variant), used in every figure.
pub fn closure_color(name: &str) -> RGBColor {
    match name {
        "none" => RGBColor(31, 119, 180),
        "constant" => RGBColor(255, 127, 14),
        "mixing-length" => RGBColor(44, 160, 44),
        "k-epsilon" => RGBColor(214, 39, 40),
        "standard" => RGBColor(148, 103, 189),
        "higher-order" => RGBColor(31, 119, 180),
        _ => RGBColor(127, 127, 127),
    }
}

fn bounds(series: &[Series]) -> Option<((f64, f64), (f64, f64))> {
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return None;
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a {
            0.05 * (b - a)
        } else {
            0.5 * a.abs().max(1.0)
        };
        (a - d, b + d)
    };
    Some((pad(x0, x1), pad(y0, y1)))
}

/// Draws an x-y plot to `path` (SVG). Axis labels must carry units.
pub fn xy_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    xy_plot_with(path, title, x_label, y_label, series, YAxis::Linear)
}

/// Y axis of [`xy_plot_with`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum YAxis {
    /// Linear.
    Linear,
    /// Logarithmic, for quantities that span orders of magnitude between series; points with
    /// y <= 0 are left out.
    Log,
}

/// [`xy_plot`] with the y axis chosen.
pub fn xy_plot_with(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    y_axis: YAxis,
) -> Result<()> {
    let log_y = y_axis == YAxis::Log;
    let positive: Vec<Series>;
    let series = if log_y {
        positive = series
            .iter()
            .map(|s| Series {
                points: s.points.iter().copied().filter(|p| p.1 > 0.0).collect(),
                ..s.clone()
            })
            .collect();
        &positive[..]
    } else {
        series
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let Some(((x0, x1), (y0, y1))) = bounds(series) else {
        // Nothing to draw (e.g. a run shorter than the figure's time): no file, and no stale
        // file from an earlier report either; index.html then says the figure is missing.
        eprintln!("note: no finite data for {title}: figure skipped");
        if path.exists() {
            std::fs::remove_file(path)?;
        }
        return Ok(());
    };
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70);
        if log_y {
            // The data's own decades, padded by a factor 1.5 (the linear padding of
            // `bounds` would reach below zero).
            let (lo, hi) = series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| p.1.is_finite())
                .fold((f64::INFINITY, 0.0f64), |(a, b), p| {
                    (a.min(p.1), b.max(p.1))
                });
            let (ylo, yhi) = (lo / 1.5, hi * 1.5);
            let at = legend_corner(series, (x0, x1), (ylo.ln(), yhi.ln()), |y| y.ln());
            let chart = builder
                .build_cartesian_2d(x0..x1, (ylo..yhi).log_scale())
                .map_err(|e| anyhow!("{e}"))?;
            draw_xy(chart, x_label, y_label, series, at)?;
        } else {
            let at = legend_corner(series, (x0, x1), (y0, y1), |y| y);
            let chart = builder
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| anyhow!("{e}"))?;
            draw_xy(chart, x_label, y_label, series, at)?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// The legend corner that hides the least data: the legend box (about 45% of the width and
/// 5.5% of the height per entry, as drawn at 800 x 520 with 14 px labels) is tried in the four
/// corners and the middle right, and the one covering the fewest points wins (lines are
/// sampled 16 times per segment, so a line crossing the box counts too; ties keep the
/// earlier candidate, upper right first). `ty` maps y to the axis' linear scale.
pub(crate) fn legend_corner(
    series: &[Series],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    ty: impl Fn(f64) -> f64,
) -> SeriesLabelPosition {
    let w = 0.45;
    let h = (0.055 * series.len() as f64 + 0.03).min(0.9);
    // Candidate boxes in axis fractions: (x from, y from), y upwards.
    let candidates = [
        (SeriesLabelPosition::UpperRight, (1.0 - w, 1.0 - h)),
        (SeriesLabelPosition::UpperLeft, (0.0, 1.0 - h)),
        (SeriesLabelPosition::LowerRight, (1.0 - w, 0.0)),
        (SeriesLabelPosition::LowerLeft, (0.0, 0.0)),
        (SeriesLabelPosition::MiddleRight, (1.0 - w, 0.5 - 0.5 * h)),
    ];
    let mut pts = Vec::new();
    for s in series {
        let frac = |p: (f64, f64)| ((p.0 - x0) / (x1 - x0), (ty(p.1) - y0) / (y1 - y0));
        let q: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|&p| frac(p))
            .collect();
        pts.extend(q.iter().copied());
        if !s.markers {
            for seg in q.windows(2) {
                for k in 1..16 {
                    let t = k as f64 / 16.0;
                    pts.push((
                        seg[0].0 + t * (seg[1].0 - seg[0].0),
                        seg[0].1 + t * (seg[1].1 - seg[0].1),
                    ));
                }
            }
        }
    }
    let covered = |(bx, by): (f64, f64)| {
        pts.iter()
            .filter(|p| p.0 >= bx && p.0 <= bx + w && p.1 >= by && p.1 <= by + h)
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, corner) in candidates {
        let n = covered(corner);
        if n < best.0 {
            best = (n, pos);
        }
    }
    best.1
}

/// Mesh, series and legend of [`xy_plot`] on a chart with either y axis.
fn draw_xy<'a, DB, Y>(
    mut chart: ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    legend_at: SeriesLabelPosition,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for s in series {
        let c = s.color;
        if s.markers {
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|e| anyhow!("{e}"))?
                .label(s.label.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
        } else if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    s.points.iter().copied(),
                    6,
                    4,
                    c.stroke_width(2),
                ))
                .map_err(|e| anyhow!("{e}"))?
                .label(s.label.clone())
                // the legend sample is dashed like the line it names
                .legend(move |(x, y)| {
                    plotters::element::DashedPathElement::new(
                        vec![(x, y), (x + 20, y)],
                        6,
                        4,
                        c.stroke_width(2),
                    )
                });
        } else {
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                .map_err(|e| anyhow!("{e}"))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(legend_at)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// Bounding box `((x0, x1), (y0, y1))` of a point cloud.
fn extent(pts: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    pts.fold(
        (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        ),
        |((a, b), (c, d)), (x, y)| ((a.min(x), b.max(x)), (c.min(y), d.max(y))),
    )
}

/// A simple perceptual colour map (blue -> cyan -> yellow -> red) for `s` in [0, 1].
pub fn colormap(s: f64) -> RGBColor {
    let s = s.clamp(0.0, 1.0);
    let stops = [
        (0.0, (49, 54, 149)),
        (0.35, (116, 173, 209)),
        (0.65, (254, 224, 144)),
        (1.0, (165, 0, 38)),
    ];
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if s <= b {
            let f = (s - a) / (b - a);
            let m = |x: u8, y: u8| (x as f64 + f * (y as f64 - x as f64)).round() as u8;
            return RGBColor(m(ca.0, cb.0), m(ca.1, cb.1), m(ca.2, cb.2));
        }
    }
    RGBColor(165, 0, 38)
}

/// Particles at (x, y) coloured by a value in [vmin, vmax]; a colour bar is drawn on the right.
pub fn field_plot(
    path: &Path,
    title: &str,
    pts: &[(f64, f64, f64)],
    vmin: f64,
    vmax: f64,
    label: &str,
) -> Result<()> {
    if pts.is_empty() {
        return Err(anyhow!("no particles for {title}"));
    }
    let ((x0, x1), (y0, y1)) = extent(pts.iter().map(|p| (p.0, p.1)));
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (1000, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let (main, bar) = root.split_horizontally(900);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0 - 0.02..x1 + 0.02, y0 - 0.02..y1 + 0.05)
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        let span = if vmax > vmin { vmax - vmin } else { 1.0 };
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y, v)| Circle::new((x, y), 2, colormap((v - vmin) / span).filled())),
            )
            .map_err(|e| anyhow!("{e}"))?;
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(40)
            .y_label_area_size(60)
            .caption(label, ("sans-serif", 13))
            .build_cartesian_2d(0.0..1.0, vmin..vmin + span)
            .map_err(|e| anyhow!("{e}"))?;
        // An explicit font: plotters scales the default label font with the drawing area,
        // which makes the colour bar's numbers 4 px high in a 100 px wide strip.
        cb.configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .y_label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        let n = 50;
        cb.draw_series((0..n).map(|k| {
            let a = vmin + span * k as f64 / n as f64;
            let b = vmin + span * (k + 1) as f64 / n as f64;
            Rectangle::new([(0.0, a), (1.0, b)], colormap(k as f64 / n as f64).filled())
        }))
        .map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Velocity vectors (x, y, u, v), one arrow per particle, `scale` seconds of travel per arrow.
pub fn vector_plot(
    path: &Path,
    title: &str,
    pts: &[(f64, f64, f64, f64)],
    scale: f64,
) -> Result<()> {
    if pts.is_empty() {
        return Err(anyhow!("no particles for {title}"));
    }
    let ((x0, x1), (y0, y1)) = extent(pts.iter().map(|p| (p.0, p.1)));
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (1000, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{title} (arrow = {scale} s of travel)"),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0 - 0.05..x1 + 0.05, y0 - 0.02..y1 + 0.1)
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .draw_series(pts.iter().map(|&(x, y, u, v)| {
                PathElement::new(
                    vec![(x, y), (x + scale * u, y + scale * v)],
                    RGBColor(31, 119, 180).stroke_width(1),
                )
            }))
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y, _, _)| Circle::new((x, y), 1, BLACK.filled())),
            )
            .map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The legend goes where the data is not: a rising line through the upper right corner
    /// (the old fixed place was the middle right) sends it to the upper left; a falling one,
    /// to the upper right; a line along the top, to a lower corner.
    #[test]
    fn legend_avoids_the_data() {
        let line = |pts: Vec<(f64, f64)>| vec![Series::line("a", BLACK, pts)];
        let rising = line(vec![(0.0, 0.0), (1.0, 1.0)]);
        let pos = legend_corner(&rising, (0.0, 1.0), (0.0, 1.0), |y| y);
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft), "{pos:?}");
        let falling = line(vec![(0.0, 1.0), (1.0, 0.0)]);
        let pos = legend_corner(&falling, (0.0, 1.0), (0.0, 1.0), |y| y);
        assert!(matches!(pos, SeriesLabelPosition::UpperRight), "{pos:?}");
        let top = line(vec![(0.0, 0.97), (1.0, 0.97)]);
        let pos = legend_corner(&top, (0.0, 1.0), (0.0, 1.0), |y| y);
        assert!(matches!(pos, SeriesLabelPosition::LowerRight), "{pos:?}");
    }
}
