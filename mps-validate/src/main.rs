//! `mps-validate`: runs the paper's cases under every closure, scores them against their
//! references and writes the validation report.
//!
//! ```text
//! mps-validate run <case> [--closure none] [--variant higher-order] [--resolution paper|F]
//!                         [--end-time S] [--out DIR]
//! mps-validate report [--out reports] [--resolution paper|F]
//! ```

mod check;
mod output;
mod plots;
mod report;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use mps_cases::{case_by_id, run_case, RunOptions};
use mps_core::{ClosureSpec, OperatorVariant};
use output::{metrics_csv, probe_csv, write_atomic, MetricRow};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "mps-validate",
    version,
    about = "Validation harness of the mps-* MPS solver"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one case and write DIR/metrics.csv and DIR/probes/*.csv.
    Run {
        /// Case name (still-water).
        case: String,
        /// Turbulence closure: none, constant, mixing-length, k-epsilon.
        #[arg(long, default_value = "none")]
        closure: String,
        /// Operator variant: standard or higher-order.
        #[arg(long, default_value = "higher-order")]
        variant: String,
        /// Resolution: `paper` or a refinement factor (2 halves the particle spacing).
        #[arg(long, default_value = "paper")]
        resolution: String,
        /// End time in seconds (default: the case's own).
        #[arg(long)]
        end_time: Option<f64>,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Run the validation matrix and write the report (metrics.csv, index.md, SVG figures).
    Report {
        /// Output directory.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Resolution: `paper` or a refinement factor.
        #[arg(long, default_value = "paper")]
        resolution: String,
        /// End time of every run in seconds (default: each case's own; for quick looks).
        #[arg(long)]
        end_time: Option<f64>,
        /// Exit non-zero when a metric violates `mps-validate/tolerances.toml`.
        #[arg(long)]
        check: bool,
        /// Tolerances file for --check.
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/tolerances.toml"))]
        tolerances: PathBuf,
    },
}

/// Parses `paper` or a positive factor; returns (factor, label).
pub fn parse_resolution(s: &str) -> Result<(f64, String)> {
    if s == "paper" || s == "1" {
        return Ok((1.0, "paper".into()));
    }
    let f: f64 = s.parse().with_context(|| {
        format!("--resolution: expected 'paper' or a positive number, got '{s}'")
    })?;
    if !(f.is_finite() && f > 0.0) {
        bail!("--resolution: expected a positive factor, got {s}");
    }
    Ok((f, s.to_string()))
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            case,
            closure,
            variant,
            resolution,
            end_time,
            out,
        } => {
            let case = case_by_id(&case)?;
            let closure = ClosureSpec::from_slug(&closure)?;
            let variant = OperatorVariant::from_slug(&variant)?;
            let (res, res_label) = parse_resolution(&resolution)?;
            if let Some(t) = end_time {
                if !(t.is_finite() && t > 0.0) {
                    bail!("--end-time: expected a positive time in seconds, got {t}");
                }
            }
            let opts = RunOptions {
                closure,
                variant,
                resolution: res,
                end_time,
            };
            let bar = report::run_bar(&format!(
                "{} {} {}",
                case.id(),
                closure.slug(),
                variant.slug()
            ));
            let outp = run_case(case.as_ref(), &opts, |t, end| report::tick(&bar, t, end))
                .with_context(|| format!("running {}", case.id()))?;
            bar.finish();
            if let Some(e) = &outp.error {
                eprintln!("warning: the run stopped early: {e}");
            }
            let rows: Vec<MetricRow> = outp
                .metrics
                .iter()
                .map(|m| MetricRow {
                    case: case.id().into(),
                    closure: closure.slug().into(),
                    variant: variant.slug().into(),
                    resolution: res_label.clone(),
                    metric: m.clone(),
                })
                .collect();
            write_atomic(&out.join("metrics.csv"), &metrics_csv(&rows)?)?;
            for t in &outp.tables {
                write_atomic(
                    &out.join("probes").join(format!("{}.csv", t.name)),
                    &probe_csv(t)?,
                )?;
            }
            for r in &rows {
                println!(
                    "{:<32} {:>14.6e} {}",
                    r.metric.metric, r.metric.value, r.metric.unit
                );
            }
            println!("wrote {}", out.join("metrics.csv").display());
            match outp.error {
                Some(e) => bail!("run failed: {e} (partial results written)"),
                None => Ok(()),
            }
        }
        Command::Report {
            out,
            resolution,
            end_time,
            check,
            tolerances,
        } => {
            let (res, label) = parse_resolution(&resolution)?;
            let tols = if check {
                Some(check::load(&tolerances)?)
            } else {
                None
            };
            report::report(&out, res, &label, end_time)?;
            if let Some(tols) = tols {
                let rows = output::read_metrics_csv(&out.join("metrics.csv"))?;
                let bad = check::violations(&rows, &tols);
                for b in &bad {
                    eprintln!("FAIL {b}");
                }
                if !bad.is_empty() {
                    bail!("{} metric(s) outside tolerance", bad.len());
                }
                println!("check passed: every metric within {}", tolerances.display());
            }
            Ok(())
        }
    }
}
