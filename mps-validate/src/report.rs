//! The validation report: runs the matrix, writes metrics.csv, probe CSVs, SVG figures and
//! index.md.

use crate::output::{metrics_csv, probe_csv, write_atomic, MetricRow};
use crate::plots::{closure_color, xy_plot, Series};
use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use mps_cases::probes::ProbeTable;
use mps_cases::{case_by_id, run_case, RunOptions, RunOutput};
use mps_core::{ClosureSpec, OperatorVariant};
use rayon::prelude::*;
use std::fmt::Write as _;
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
}

impl RunKey {
    fn dir_name(&self, res: &str) -> String {
        format!(
            "{}__{}__{}__{}",
            self.case,
            self.closure.slug(),
            self.variant.slug(),
            res
        )
    }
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
        });
    }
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
            let case = case_by_id(k.case)?;
            let bar = mp.add(run_bar(&format!(
                "{} {} {}",
                k.case,
                k.closure.slug(),
                k.variant.slug()
            )));
            let opts = RunOptions {
                closure: k.closure,
                variant: k.variant,
                resolution: res,
                end_time,
            };
            let o = run_case(case.as_ref(), &opts, |t, e| tick(&bar, t, e))
                .with_context(|| format!("run {}", k.dir_name(res_label)))?;
            bar.finish();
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
        for m in &o.metrics {
            rows.push(MetricRow {
                case: k.case.into(),
                closure: k.closure.slug().into(),
                variant: k.variant.slug().into(),
                resolution: res_label.into(),
                metric: m.clone(),
            });
        }
    }
    write_atomic(&out.join("metrics.csv"), &metrics_csv(&rows)?)?;
    still_water_figures(out, &runs)?;
    let elapsed = started.elapsed().as_secs_f64();
    write_atomic(
        &out.join("index.md"),
        index_md(&rows, elapsed, res_label).as_bytes(),
    )?;
    println!("report written to {} in {:.1} s", out.display(), elapsed);
    Ok(())
}

fn table<'a>(o: &'a RunOutput, name: &str) -> Option<&'a ProbeTable> {
    o.tables.iter().find(|t| t.name == name)
}

fn still_water_figures(out: &Path, runs: &[(RunKey, RunOutput)]) -> Result<()> {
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
    fig3.push(Series::reference(
        "hydrostatic rho g (y_s - y)",
        vec![(rho_g * DEPTH, -0.0), (0.0, DEPTH)],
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

fn index_md(rows: &[MetricRow], elapsed: f64, res: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# MPS validation report\n");
    let _ = writeln!(s, "Resolution: `{res}`. Generated by `cargo run --release -p mps-validate -- report` in {elapsed:.1} s.\n");
    let _ = writeln!(s, "## Still-water tank (paper section 5.1)\n");
    let _ = writeln!(
        s,
        "| closure | variant | metric | value | reference | rel. error | unit |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for r in rows.iter().filter(|r| r.case == "still-water") {
        let f = |v: Option<f64>| v.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "".into());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.4e} | {} | {} | {} |",
            r.closure,
            r.variant,
            r.metric.metric,
            r.metric.value,
            f(r.metric.reference),
            f(r.metric.rel_error),
            r.metric.unit
        );
    }
    let _ = writeln!(
        s,
        "\n![Fig. 2](fig2_bed_pressure.svg)\n\n![Fig. 3](fig3_pressure_profile.svg)\n"
    );
    s
}
