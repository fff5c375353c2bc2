//! The validation report: runs the matrix (cached, in parallel), writes metrics.csv, probe
//! CSVs, SVG figures, index.md and a self-contained index.html.

use crate::cache;
use crate::doc::{Block, Doc};
use crate::output::{metrics_csv, probe_csv, write_atomic, MetricRow};
use crate::plots::{closure_color, field_plot, vector_plot, xy_plot, Series};
use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use mps_cases::probes::ProbeTable;
use mps_cases::{case_by_id, run_case, RunOptions, RunOutput};
use mps_core::{ClosureSpec, OperatorVariant};
use plotters::style::RGBColor;
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// A progress bar for one run (time in s of simulated time, with ETA).
pub fn run_bar(name: &str) -> ProgressBar {
    let b = ProgressBar::new(1000);
    b.set_style(
        ProgressStyle::with_template("{prefix:<40} [{bar:30}] {msg} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_prefix(name.to_string());
    b
}

/// Updates a run bar from simulated time `t` of `end`.
pub fn tick(bar: &ProgressBar, t: f64, end: f64) {
    bar.set_position(((t / end) * 1000.0).round() as u64);
    bar.set_message(format!("t = {t:.3}/{end:.3} s"));
}

/// One entry of the matrix.
#[derive(Clone)]
struct RunKey {
    case: &'static str,
    closure: ClosureSpec,
    variant: OperatorVariant,
    /// Resolution multiplier on top of the report's resolution (2 = the refined twin run).
    refine: u32,
}

impl RunKey {
    fn res_label(&self, res: &str) -> String {
        if self.refine == 1 {
            res.to_string()
        } else {
            format!("{res}x{}", self.refine)
        }
    }
    fn dir_name(&self, res: &str) -> String {
        format!(
            "{}__{}__{}__{}",
            self.case,
            self.closure.slug(),
            self.variant.slug(),
            self.res_label(res)
        )
    }
}

/// Runs one matrix entry, or loads it from the cache.
fn run_cached(
    out: &Path,
    k: &RunKey,
    res: f64,
    res_label: &str,
    end_time: Option<f64>,
    bar: &ProgressBar,
) -> Result<RunOutput> {
    let case = case_by_id(k.case)?;
    let res = res * k.refine as f64;
    let opts = RunOptions {
        closure: k.closure,
        variant: k.variant,
        resolution: res,
        end_time,
    };
    let mut scene = case.build(res)?;
    k.variant.apply(&mut scene.params);
    scene.params.closure = k.closure;
    let key = cache::key(&[
        k.case.to_string(),
        format!("{:?}", k.closure),
        k.variant.slug().to_string(),
        format!("{res}"),
        format!("{end_time:?}"),
        format!("{:?}", scene.params),
        format!("{}", scene.particles.len()),
    ]);
    let dir = cache::dir(out, &key);
    if let Some(o) = cache::load(&dir) {
        bar.finish_with_message("cached");
        return Ok(o);
    }
    let o = run_case(case.as_ref(), &opts, |t, e| tick(bar, t, e))
        .with_context(|| format!("run {}", k.dir_name(res_label)))?;
    bar.finish();
    let rows = rows_of(k, res_label, &o);
    cache::store(&dir, &rows, &o)?;
    Ok(o)
}

fn rows_of(k: &RunKey, res_label: &str, o: &RunOutput) -> Vec<MetricRow> {
    o.metrics
        .iter()
        .map(|m| MetricRow {
            case: k.case.into(),
            closure: k.closure.slug().into(),
            variant: k.variant.slug().into(),
            resolution: k.res_label(res_label),
            metric: m.clone(),
        })
        .collect()
}

/// Runs the matrix and writes the report into `out`.
pub fn report(out: &Path, res: f64, res_label: &str, end_time: Option<f64>) -> Result<()> {
    let started = Instant::now();
    let mut keys = Vec::new();
    for variant in [OperatorVariant::Standard, OperatorVariant::HigherOrder] {
        keys.push(RunKey {
            case: "still-water",
            closure: ClosureSpec::None,
            variant,
            refine: 1,
        });
    }
    for closure in ClosureSpec::all()
        .into_iter()
        .filter(|c| *c != ClosureSpec::None)
    {
        keys.push(RunKey {
            case: "still-water",
            closure,
            variant: OperatorVariant::HigherOrder,
            refine: 1,
        });
    }
    for closure in ClosureSpec::all() {
        keys.push(RunKey {
            case: "solitary-wall",
            closure,
            variant: OperatorVariant::HigherOrder,
            refine: 1,
        });
    }
    keys.push(RunKey {
        case: "solitary-wall-eq30",
        closure: ClosureSpec::None,
        variant: OperatorVariant::HigherOrder,
        refine: 1,
    });
    for closure in ClosureSpec::all() {
        keys.push(RunKey {
            case: "solitary-slope",
            closure,
            variant: OperatorVariant::HigherOrder,
            refine: 1,
        });
    }
    for closure in ClosureSpec::all() {
        keys.push(RunKey {
            case: "landslide",
            closure,
            variant: OperatorVariant::HigherOrder,
            refine: 1,
        });
    }
    // The refined twin for eta self-convergence (closure none only: one 12k-particle run).
    keys.push(RunKey {
        case: "landslide",
        closure: ClosureSpec::None,
        variant: OperatorVariant::HigherOrder,
        refine: 2,
    });
    let mp = MultiProgress::new();
    let total = mp.add(ProgressBar::new(keys.len() as u64));
    total.set_style(
        ProgressStyle::with_template(
            "overall {pos}/{len} runs [{bar:30}] elapsed {elapsed} ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results: Vec<Result<(RunKey, RunOutput)>> = keys
        .par_iter()
        .map(|k| {
            let bar = mp.add(run_bar(&format!(
                "{} {} {}",
                k.case,
                k.closure.slug(),
                k.variant.slug()
            )));
            let o = run_cached(out, k, res, res_label, end_time, &bar)?;
            total.inc(1);
            Ok((k.clone(), o))
        })
        .collect();
    total.finish();
    let mut runs = Vec::new();
    for r in results {
        runs.push(r?);
    }
    let mut rows = Vec::new();
    for (k, o) in &runs {
        if let Some(e) = &o.error {
            eprintln!("warning: {} stopped early: {e}", k.dir_name(res_label));
        }
        let dir = out.join("runs").join(k.dir_name(res_label));
        for t in &o.tables {
            write_atomic(
                &dir.join("probes").join(format!("{}.csv", t.name)),
                &probe_csv(t)?,
            )?;
        }
        rows.extend(rows_of(k, res_label, o));
        // Sweep-level fit of R/h = a (H/h)^b (only cases that report R_over_h points).
        let fit = crate::fit::fit_metrics(&o.metrics);
        rows.extend(rows_of(
            k,
            res_label,
            &RunOutput {
                metrics: fit,
                ..Default::default()
            },
        ));
    }
    write_atomic(&out.join("metrics.csv"), &metrics_csv(&rows)?)?;
    // Landslide self-convergence from the paper-resolution and refined runs (closure none).
    let coarse = runs
        .iter()
        .find(|(k, _)| k.case == "landslide" && k.closure == ClosureSpec::None && k.refine == 1);
    let fine = runs
        .iter()
        .find(|(k, _)| k.case == "landslide" && k.closure == ClosureSpec::None && k.refine == 2);
    if let (Some((k, c)), Some((_, f))) = (coarse, fine) {
        let m = mps_cases::landslide::eta_self_convergence(&c.tables, &f.tables);
        rows.extend(rows_of(
            k,
            res_label,
            &RunOutput {
                metrics: m,
                ..Default::default()
            },
        ));
    }
    write_atomic(&out.join("metrics.csv"), &metrics_csv(&rows)?)?;
    landslide_figures(out, &runs)?;
    slope_figures(out, &runs, &rows)?;
    still_water_figures(out, &runs, res)?;
    solitary_wall_figures(out, &runs, &rows)?;
    let elapsed = started.elapsed().as_secs_f64();
    let doc = index_doc(&rows, elapsed, res_label);
    write_atomic(&out.join("index.md"), doc.to_markdown().as_bytes())?;
    write_atomic(
        &out.join("index.html"),
        doc.to_html(out, "MPS validation report").as_bytes(),
    )?;
    println!("report written to {} in {:.1} s", out.display(), elapsed);
    Ok(())
}

fn table<'a>(o: &'a RunOutput, name: &str) -> Option<&'a ProbeTable> {
    o.tables.iter().find(|t| t.name == name)
}

fn still_water_figures(out: &Path, runs: &[(RunKey, RunOutput)], res_factor: f64) -> Result<()> {
    use mps_cases::still_water::{DEPTH, T_PROFILE};
    let rho_g = 1000.0 * 9.81;
    let mut fig2 = Vec::new();
    let mut fig3 = Vec::new();
    let mut t_end: f64 = 0.0;
    for (k, o) in runs
        .iter()
        .filter(|(k, _)| k.case == "still-water" && k.closure == ClosureSpec::None)
    {
        let label = k.variant.slug();
        if let Some(t) = table(o, "bed_pressure") {
            let pts: Vec<(f64, f64)> = t.rows.iter().map(|r| (r[0], r[1])).collect();
            t_end = t_end.max(pts.last().map(|p| p.0).unwrap_or(0.0));
            fig2.push(Series::line(
                &format!("MPS {label}"),
                closure_color(label),
                pts,
            ));
        }
        if let Some(t) = table(o, "pressure_profile") {
            let pts: Vec<(f64, f64)> = t
                .rows
                .iter()
                .filter(|r| r[3] == 0.0)
                .map(|r| (r[2], r[1]))
                .collect();
            fig3.push(Series::markers(
                &format!("MPS {label}, t = {T_PROFILE} s"),
                closure_color(label),
                pts,
            ));
        }
    }
    fig2.push(Series::reference(
        "hydrostatic rho g h",
        vec![(0.0, rho_g * DEPTH), (t_end, rho_g * DEPTH)],
    ));
    xy_plot(
        &out.join("fig2_bed_pressure.svg"),
        "Fig. 2: bed pressure at x = 0.1 m",
        "t [s]",
        "p [Pa]",
        &fig2,
    )?;
    // y_s: the Dirichlet level, the top particle centres (l0 = h / (51 x resolution)).
    let y_s = DEPTH - 0.5 * DEPTH / (51.0 * res_factor).round();
    fig3.push(Series::reference(
        "hydrostatic rho g (y_s - y)",
        vec![(rho_g * y_s, 0.0), (0.0, y_s)],
    ));
    xy_plot(
        &out.join("fig3_pressure_profile.svg"),
        "Fig. 3: pressure along x = 0.1 m",
        "p [Pa]",
        "y [m]",
        &fig3,
    )?;
    Ok(())
}

fn solitary_wall_figures(
    out: &Path,
    runs: &[(RunKey, RunOutput)],
    rows: &[MetricRow],
) -> Result<()> {
    use mps_cases::solitary_wall::{EQ32_A, EQ32_B, SWEEP};
    let mut fig4 = Vec::new();
    for (k, o) in runs.iter().filter(|(k, _)| k.case == "solitary-wall") {
        let pts = crate::fit::runup_points(&o.metrics);
        fig4.push(Series::markers(
            &format!("MPS, {}", k.closure.slug()),
            closure_color(k.closure.slug()),
            pts,
        ));
    }
    let fit_of = |m: &str| {
        rows.iter()
            .find(|r| r.case == "solitary-wall" && r.closure == "none" && r.metric.metric == m)
            .map(|r| r.metric.value)
    };
    let (lo, hi) = (SWEEP[0], SWEEP[SWEEP.len() - 1]);
    let curve = |f: &dyn Fn(f64) -> f64| {
        (0..=40)
            .map(|i| lo + (hi - lo) * i as f64 / 40.0)
            .map(|x| (x, f(x)))
            .collect::<Vec<_>>()
    };
    if let (Some(a), Some(b)) = (fit_of("fit_a"), fit_of("fit_b")) {
        fig4.push(Series::line(
            &format!("our fit (none): {a:.3} (H/h)^{b:.3}"),
            closure_color("none"),
            curve(&|x| a * x.powf(b)),
        ));
    }
    fig4.push(Series::reference(
        "paper Eq. 32: 2.862 (H/h)^1.230",
        curve(&|x| EQ32_A * x.powf(EQ32_B)),
    ));
    let mut lin = Series::reference("linear long-wave limit R = 2H", curve(&|x| 2.0 * x));
    lin.color = RGBColor(127, 127, 127);
    fig4.push(lin);
    if !fig4.is_empty() {
        xy_plot(
            &out.join("fig4_runup_wall.svg"),
            "Fig. 4: run-up on a vertical wall (Camfield & Street 1969: reference data missing)",
            "H/h [-]",
            "R/h [-]",
            &fig4,
        )?;
    }
    if let Some((_, o)) = runs
        .iter()
        .find(|(k, _)| k.case == "solitary-wall" && k.closure == ClosureSpec::None)
    {
        for t in ["0.40", "0.70", "1.00"] {
            if let Some(tab) = table(o, &format!("snapshot_t{t}_Hh0.40")) {
                pressure_figure(
                    &out.join(format!("fig5_pressure_t{t}.svg")),
                    &format!("Fig. 5: pressure, H/h = 0.4, t = {t} s"),
                    tab,
                )?;
                if t != "0.70" {
                    velocity_figure(
                        &out.join(format!("fig6_velocity_t{t}.svg")),
                        &format!("Fig. 6: velocity, H/h = 0.4, t = {t} s"),
                        tab,
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// Particles coloured by pressure from a `probes::Snapshots` table (x, y, u, v, p).
fn pressure_figure(path: &Path, title: &str, tab: &ProbeTable) -> Result<()> {
    let pts: Vec<(f64, f64, f64)> = tab.rows.iter().map(|r| (r[0], r[1], r[4])).collect();
    let pmax = pts.iter().map(|p| p.2).fold(0.0, f64::max);
    field_plot(path, title, &pts, 0.0, pmax, "p [Pa]")
}

/// Velocity arrows (0.05 s of travel) from a `probes::Snapshots` table (x, y, u, v, p).
fn velocity_figure(path: &Path, title: &str, tab: &ProbeTable) -> Result<()> {
    let v: Vec<(f64, f64, f64, f64)> = tab.rows.iter().map(|r| (r[0], r[1], r[2], r[3])).collect();
    vector_plot(path, title, &v, 0.05)
}

const SLOPE_DEPTHS: [f64; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

fn slope_figures(out: &Path, runs: &[(RunKey, RunOutput)], rows: &[MetricRow]) -> Result<()> {
    let mut fig8 = Vec::new();
    let mut mueller = Vec::new();
    for (k, _) in runs.iter().filter(|(k, _)| k.case == "solitary-slope") {
        let mut pts = Vec::new();
        for h in SLOPE_DEPTHS {
            let name = format!("slope_runup_R_over_h[h={h:.2}]");
            if let Some(r) = rows.iter().find(|r| {
                r.case == "solitary-slope"
                    && r.closure == k.closure.slug()
                    && r.metric.metric == name
            }) {
                pts.push((h, r.metric.value));
                if k.closure == ClosureSpec::None {
                    if let Some(m) = r.metric.reference {
                        mueller.push((h, m));
                    }
                }
            }
        }
        fig8.push(Series::markers(
            &format!("MPS, {}", k.closure.slug()),
            closure_color(k.closure.slug()),
            pts,
        ));
    }
    if !mueller.is_empty() {
        fig8.push(Series::reference("Mueller Eq. 33 (L from Eq. 34)", mueller));
    }
    if !fig8.is_empty() {
        xy_plot(
            &out.join("fig8_runup_slope.svg"),
            "Fig. 8: run-up on the 45-degree slope, H = 0.2 m",
            "h [m]",
            "R/h [-]",
            &fig8,
        )?;
    }
    let mut fig9 = Vec::new();
    for (k, o) in runs.iter().filter(|(k, _)| k.case == "solitary-slope") {
        if let Some(t) = table(o, "toe_profile_h0.50") {
            let pts: Vec<(f64, f64)> = t
                .rows
                .iter()
                .filter(|r| r[3] == 0.0)
                .map(|r| (r[2], r[1]))
                .collect();
            fig9.push(Series::markers(
                k.closure.slug(),
                closure_color(k.closure.slug()),
                pts,
            ));
        }
    }
    if let Some(eta) = rows
        .iter()
        .find(|r| r.case == "solitary-slope" && r.closure == "none" && r.metric.metric == "toe_eta")
        .map(|r| r.metric.value)
    {
        // Eq. 35 with Kp = 1: P = rho g (eta - z), z measured from the still water level.
        let (h, rg) = (0.5, 1000.0 * 9.81);
        fig9.push(Series::reference(
            "Eq. 35, Kp = 1, simulated eta",
            vec![(0.0, h + eta), (rg * (h + eta), 0.0)],
        ));
    }
    if !fig9.is_empty() {
        xy_plot(
            &out.join("fig9_toe_pressure.svg"),
            "Fig. 9: pressure at the slope toe, h = 0.5 m (H/h = 0.4), t = 0.5 s",
            "p [Pa]",
            "y [m]",
            &fig9,
        )?;
    }
    if let Some((_, o)) = runs
        .iter()
        .find(|(k, _)| k.case == "solitary-slope" && k.closure.slug() == "k-epsilon")
    {
        for t in ["0.40", "1.00"] {
            if let Some(tab) = table(o, &format!("snapshot_t{t}_h0.50")) {
                velocity_figure(
                    &out.join(format!("fig10_slope_velocity_t{t}.svg")),
                    &format!("Fig. 10: velocity, h = 0.5 m, t = {t} s (k-epsilon)"),
                    tab,
                )?;
            }
        }
    }
    Ok(())
}

fn slope_section(d: &mut Doc, rows: &[MetricRow]) {
    d.push(Block::Heading(
        2,
        "Solitary-wave run-up on a 45-degree slope (paper section 5.3, Figs. 7-10, Eqs. 33-35)"
            .into(),
    ));
    d.push(Block::Para(
        "Channel 3 m, lattice staircase slope (toe at 3 m - l0/2), H = 0.2 m, h = 0.5-1.0 m, l0 = 1/30 m. Run-up against \
         Mueller's formula (Eq. 33, slope angle in radians, L from Eq. 34); toe pressure at t = 0.5 s for h = 0.5 m against \
         Eq. 35 with Kp = 1 (the shallow-water limit of linear theory) and the simulated eta at the toe. The paper reports \
         run-up errors of 5.5% (constant), 10% (mixing length), 3% (k-epsilon) and toe-pressure mean errors of 45%, 21%, 4%."
            .into(),
    ));
    let mut header = vec!["closure".to_string()];
    header.extend(SLOPE_DEPTHS.iter().map(|h| format!("R err h={h:.1}")));
    header.extend(
        [
            "toe_pressure_mean_rel_error",
            "paper run-up err",
            "paper toe err",
        ]
        .map(String::from),
    );
    let paper = |c: &str| match c {
        "constant" => ("5.5%", "45%"),
        "mixing-length" => ("10%", "21%"),
        "k-epsilon" => ("3%", "4%"),
        _ => ("-", "-"),
    };
    let body = ["none", "constant", "mixing-length", "k-epsilon"]
        .iter()
        .map(|cl| {
            let get = |m: &str| {
                rows.iter()
                    .find(|r| {
                        r.case == "solitary-slope" && r.closure == *cl && r.metric.metric == m
                    })
                    .map(|r| r.metric.value)
            };
            let mut row = vec![cl.to_string()];
            for h in SLOPE_DEPTHS {
                row.push(
                    get(&format!("slope_runup_rel_error[h={h:.2}]"))
                        .map(|e| format!("{:+.1}%", 100.0 * e))
                        .unwrap_or_else(|| "-".into()),
                );
            }
            row.push(
                get("toe_pressure_mean_rel_error")
                    .map(|e| format!("{:+.1}%", 100.0 * e))
                    .unwrap_or_else(|| "-".into()),
            );
            let (a, b) = paper(cl);
            row.push(a.into());
            row.push(b.into());
            row
        })
        .collect();
    d.push(Block::Table(header, body));
    d.push(Block::Figure(
        "fig8_runup_slope.svg".into(),
        "Fig. 8: R/h against h for every closure, with Mueller's Eq. 33".into(),
    ));
    d.push(Block::Figure(
        "fig9_toe_pressure.svg".into(),
        "Fig. 9: pressure at the toe, t = 0.5 s, every closure, with Eq. 35".into(),
    ));
    for t in ["0.40", "1.00"] {
        d.push(Block::Figure(
            format!("fig10_slope_velocity_t{t}.svg"),
            format!("Fig. 10: velocity vectors before/after run-up, t = {t} s"),
        ));
    }
}

fn landslide_figures(out: &Path, runs: &[(RunKey, RunOutput)]) -> Result<()> {
    use mps_cases::landslide::{profile_name, PROFILE_TIMES};
    for t in PROFILE_TIMES {
        let mut fig = Vec::new();
        for (k, o) in runs
            .iter()
            .filter(|(k, _)| k.case == "landslide" && k.refine == 1)
        {
            if let Some(tab) = table(o, &profile_name(t)) {
                let pts: Vec<(f64, f64)> = tab.rows.iter().map(|r| (r[0], r[1])).collect();
                fig.push(Series::line(
                    k.closure.slug(),
                    closure_color(k.closure.slug()),
                    pts,
                ));
            }
        }
        if !fig.is_empty() {
            xy_plot(
                &out.join(format!("fig12_landslide_eta_t{t:.1}.svg")),
                &format!("Fig. 12: surface elevation at t = {t} s (Heinrich 1992: reference data missing)"),
                "x [m] (0 = still-water shoreline)",
                "eta [m]",
                &fig,
            )?;
        }
    }
    let field = runs
        .iter()
        .find(|(k, _)| k.case == "landslide" && k.refine == 1 && k.closure.slug() == "k-epsilon")
        .or_else(|| {
            runs.iter()
                .find(|(k, _)| k.case == "landslide" && k.refine == 1)
        });
    if let Some((k, o)) = field {
        if let Some(tab) = table(o, "snapshot_t1.00") {
            pressure_figure(
                &out.join("fig13_landslide_pressure_t1.0.svg"),
                &format!("Fig. 13: pressure at t = 1 s ({})", k.closure.slug()),
                tab,
            )?;
            velocity_figure(
                &out.join("fig13_landslide_velocity_t1.0.svg"),
                &format!("Fig. 13: velocity at t = 1 s ({})", k.closure.slug()),
                tab,
            )?;
        }
    }
    Ok(())
}

fn landslide_section(d: &mut Doc, rows: &[MetricRow]) {
    d.push(Block::Heading(
        2,
        "Landslide-generated wave (paper section 5.4, Figs. 11-13, Table 1)".into(),
    ));
    d.push(Block::Para(
        "Channel 6 m, h = 0.4 m, 45-degree slope, rigid 0.5 m x 0.5 m wedge moved by Eq. 36 along the slope (paper's time \
         axis; 0.04 s velocity ramp to rest at the bed), water starting at rest (the paper's sentence that Eq. 29 initialised \
         this case contradicts Heinrich's experiment). Heinrich (1992) measurements: reference data missing \
         (reference-data/heinrich_1992/SOURCE.md), so eta_rel_error is not computed; the paper's Table 1 errors are shown \
         beside what we can score: self-convergence of eta(x) between resolution 1 and 2, conservation of the water area, \
         and the wedge following Eq. 36."
            .into(),
    ));
    let get = |cl: &str, m: &str| {
        rows.iter()
            .find(|r| {
                r.case == "landslide"
                    && r.closure == cl
                    && r.metric.metric == m
                    && !r.resolution.contains('x')
            })
            .map(|r| format!("{:.3e}", r.metric.value))
            .unwrap_or_else(|| "-".into())
    };
    let header = [
        "closure",
        "volume_change_rel",
        "wedge_position_error_max [m]",
        "eta_self_convergence_rel t=0.6/1.0/1.5",
        "steps",
        "wall_time_s",
        "failed_at_s",
    ]
    .map(String::from)
    .to_vec();
    let body = ["none", "constant", "mixing-length", "k-epsilon"]
        .iter()
        .map(|cl| {
            vec![
                cl.to_string(),
                get(cl, "volume_change_rel"),
                get(cl, "wedge_position_error_max"),
                ["0.6", "1.0", "1.5"]
                    .iter()
                    .map(|t| get(cl, &format!("eta_self_convergence_rel[t={t}]")))
                    .collect::<Vec<_>>()
                    .join(" / "),
                get(cl, "steps"),
                get(cl, "wall_time_s"),
                get(cl, "failed_at_s"),
            ]
        })
        .collect();
    d.push(Block::Table(header, body));
    d.push(Block::Para("Table 1 of the paper (water-surface error against Heinrich 1992) beside ours (not computable: reference data missing):".into()));
    d.push(Block::Table(
        [
            "time (s)",
            "paper: constant",
            "paper: mixing length",
            "paper: k-epsilon",
            "ours",
        ]
        .map(String::from)
        .to_vec(),
        vec![
            ["0.6", "4%", "4.3%", "1.6%", "reference data missing"]
                .map(String::from)
                .to_vec(),
            ["1.0", "5%", "4.9%", "3.5%", "reference data missing"]
                .map(String::from)
                .to_vec(),
            ["1.5", "6.8%", "6.7%", "4.3%", "reference data missing"]
                .map(String::from)
                .to_vec(),
        ],
    ));
    for t in ["0.6", "1.0", "1.5"] {
        d.push(Block::Figure(
            format!("fig12_landslide_eta_t{t}.svg"),
            format!(
                "Fig. 12: eta(x) at t = {t} s for every closure (method A, number-density profile)"
            ),
        ));
    }
    d.push(Block::Figure(
        "fig13_landslide_pressure_t1.0.svg".into(),
        "Fig. 13: pressure at t = 1 s (k-epsilon)".into(),
    ));
    d.push(Block::Figure(
        "fig13_landslide_velocity_t1.0.svg".into(),
        "Fig. 13: velocity at t = 1 s (k-epsilon)".into(),
    ));
}

fn fmt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4e}")).unwrap_or_default()
}

fn solitary_wall_section(d: &mut Doc, rows: &[MetricRow]) {
    use mps_cases::solitary_wall::SWEEP;
    d.push(Block::Heading(
        2,
        "Solitary-wave run-up on a vertical wall (paper section 5.2, Figs. 4-6, Eq. 32)".into(),
    ));
    d.push(Block::Para(
        "Tank 3 m, h = 0.5 m, l0 = h/14, sweep H/h = 0.30-0.60, continuity-consistent initial velocity (the paper's Eq. 30 \
         velocity as `solitary-wall-eq30`). R = maximum elevation above still water of the connected fluid within 1.5 l0 of \
         the right wall (+ l0/2). References: Camfield & Street (1969) measurements: reference data missing \
         (reference-data/camfield_street_1969/SOURCE.md); the paper's Eq. 32 is its fit to its own MPS results, which it \
         reports within 4.1% of Camfield & Street (the paper's maximum errors against the experiment: MPS 4.1%, SPH 4.5%, \
         MAC 4.3%). Our errors below are against Eq. 32, not against the experiment."
            .into(),
    ));
    let mut header = vec!["case".to_string(), "closure".to_string()];
    header.extend(SWEEP.iter().map(|h| format!("R/h err @{h:.2}")));
    header.extend(
        [
            "max |err|",
            "max |celerity err|",
            "fit a [95% CI]",
            "fit b [95% CI]",
            "R^2",
        ]
        .map(String::from),
    );
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows.iter().filter(|r| r.case.starts_with("solitary-wall")) {
        let k = (r.case.clone(), r.closure.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let get = |c: &str, cl: &str, m: &str| {
        rows.iter()
            .find(|r| r.case == c && r.closure == cl && r.metric.metric == m)
            .map(|r| r.metric.clone())
    };
    let body = keys
        .iter()
        .map(|(c, cl)| {
            let mut row = vec![c.clone(), cl.clone()];
            let mut worst: f64 = 0.0;
            let mut worst_c: f64 = 0.0;
            for h in SWEEP {
                let m = get(c, cl, &format!("R_over_h[H/h={h:.2}]"));
                let e = m.and_then(|m| m.rel_error);
                if let Some(e) = e {
                    worst = worst.max(e.abs());
                }
                if let Some(ce) = get(c, cl, &format!("celerity_rel_error[H/h={h:.2}]")) {
                    worst_c = worst_c.max(ce.value.abs());
                }
                row.push(
                    e.map(|e| format!("{:+.1}%", 100.0 * e))
                        .unwrap_or_else(|| "-".into()),
                );
            }
            row.push(format!("{:.1}%", 100.0 * worst));
            row.push(format!("{:.1}%", 100.0 * worst_c));
            let v = |m: &str| get(c, cl, m).map(|m| m.value).unwrap_or(f64::NAN);
            row.push(format!(
                "{:.3} [{:.3}, {:.3}]",
                v("fit_a"),
                v("fit_a_ci95_low"),
                v("fit_a_ci95_high")
            ));
            row.push(format!(
                "{:.3} [{:.3}, {:.3}]",
                v("fit_b"),
                v("fit_b_ci95_low"),
                v("fit_b_ci95_high")
            ));
            row.push(format!("{:.3}", v("fit_r2")));
            row
        })
        .collect();
    d.push(Block::Table(header, body));
    d.push(Block::Para("Paper's Eq. 32: a = 2.862, b = 1.230.".into()));
    d.push(Block::Figure("fig4_runup_wall.svg".into(), "Fig. 4: R/h against H/h for every closure, our fit, the paper's Eq. 32 and the linear limit R = 2H".into()));
    for t in ["0.40", "0.70", "1.00"] {
        d.push(Block::Figure(
            format!("fig5_pressure_t{t}.svg"),
            format!("Fig. 5: pressure field, H/h = 0.4, t = {t} s (closure none)"),
        ));
    }
    for t in ["0.40", "1.00"] {
        d.push(Block::Figure(
            format!("fig6_velocity_t{t}.svg"),
            format!("Fig. 6: velocity vectors, H/h = 0.4, t = {t} s (closure none)"),
        ));
    }
}

fn index_doc(rows: &[MetricRow], elapsed: f64, res: &str) -> Doc {
    let mut d = Doc::default();
    d.push(Block::Heading(1, "MPS validation report".into()));
    d.push(Block::Para(format!(
        "Resolution `{res}`. Produced by `cargo run --release -p mps-validate -- report` in {elapsed:.1} s on this machine \
         (runs in parallel; cached runs are not repeated). Metrics: `metrics.csv` (columns \
         case,closure,variant,resolution,metric,value,reference,rel_error,unit,source); probe time series: `runs/*/probes/*.csv`."
    )));
    d.push(Block::Heading(
        2,
        "Still-water tank (paper section 5.1, Figs. 2 and 3)".into(),
    ));
    d.push(Block::Para(
        "Reference: hydrostatics rho g h = 1962 Pa at the bed probe (wall particle at x = 0.1 m, y = -l0/2), with P = 0 \
         imposed at the surface-particle centres (reference-data/hydrostatics/SOURCE.md). The paper reports this case \
         only as figures (no error numbers). Acceptance bounds (mps-validate/tolerances.toml): |mean error| <= 2%, \
         std <= 5% of rho g h (higher-order variant), max speed at the end < 0.014 m/s, no run stopped early."
            .into(),
    ));
    let names = [
        "bed_pressure_mean_rel_error",
        "bed_pressure_std_rel",
        "max_speed_end",
        "profile_rms_rel_error",
        "steps",
        "wall_time_s",
        "failed_at_s",
    ];
    let mut header = vec!["closure".to_string(), "variant".to_string()];
    header.extend(names.iter().map(|s| s.to_string()));
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows.iter().filter(|r| r.case == "still-water") {
        let k = (r.closure.clone(), r.variant.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let table_rows = keys
        .iter()
        .map(|(c, v)| {
            let mut row = vec![c.clone(), v.clone()];
            for n in names {
                let val = rows
                    .iter()
                    .find(|r| {
                        r.case == "still-water"
                            && &r.closure == c
                            && &r.variant == v
                            && r.metric.metric == n
                    })
                    .map(|r| r.metric.value);
                row.push(fmt(val));
            }
            row
        })
        .collect();
    d.push(Block::Table(header, table_rows));
    d.push(Block::Figure(
        "fig2_bed_pressure.svg".into(),
        "Fig. 2: bed pressure at x = 0.1 m, standard vs higher-order, with rho g h".into(),
    ));
    d.push(Block::Figure(
        "fig3_pressure_profile.svg".into(),
        "Fig. 3: pressure along x = 0.1 m at t = 0.2 s against hydrostatics".into(),
    ));
    solitary_wall_section(&mut d, rows);
    slope_section(&mut d, rows);
    landslide_section(&mut d, rows);

    d.push(Block::Heading(
        2,
        "Deviations from the printed paper".into(),
    ));
    d.push(Block::List(vec![
        "PPE sign (Eq. 24): we use lap P = -gamma rho/dt^2 (n* - n0)/n0 (Koshizuka & Oka 1996); the printed sign gives compressed regions negative pressure.".into(),
        "lambda (Eq. 9) and n0: discrete sums over the initial lattice, one per radius; the continuous integral makes the Laplacian 1.4-1.9x wrong.".into(),
        "Gradient: the paper's Eq. 6 bracket (P_i + P_j) - 2 P^_i with the Khayyer & Gotoh (2011) corrective matrix and dummy particles at extrapolated pressure. The CMPS bracket with a neighbourhood-minimum P^ gives zero gradient for hydrostatics (unit test).".into(),
        "Free surface: Eq. 28 plus the neighbour-count sub-check of Lee et al. (2011): a particle is on the surface only if n < 0.97 n0 and it has fewer than 0.85 N0 neighbours.".into(),
        "Time step: the paper's 0.003 s is the cap; a gravity-wave limit sqrt(g h) dt / l0 <= 0.36 sets dt = 1.0e-3 s for still water, because at 0.003 s (ratio 1.07) the tank blows up within 0.5 s.".into(),
        "Walls: one wall layer + ceil(re_max/l0) - 1 dummy layers; dummies coupled hydrostatically in the PPE, and the divergence source sees u* without its g dt part so gravity is not counted twice at walls.".into(),
        "Solitary wave velocity: the continuity-consistent u = c eta/(h + eta), w = -z' du/dx is the default; the paper's Eq. 30 is selectable.".into(),
        "Landslide: starts from still water (the paper's sentence that Eq. 29 initialised it contradicts Heinrich's experiment).".into(),
    ]));
    d
}
