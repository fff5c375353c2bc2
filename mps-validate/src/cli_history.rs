//! The `diff` and `history` subcommands of the CLI: argument handling, files and exit
//! status around [`mps_validate::diff`], [`mps_validate::history`] and
//! [`mps_validate::trend`].

use anyhow::{bail, Context, Result};
use mps_validate::output::write_atomic;
use mps_validate::{check, diff, diff_render, history, noise, trend};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes `s` to stdout; a closed pipe (`diff ... | head`) ends the output quietly.
fn emit(s: &str) -> Result<()> {
    match std::io::stdout().lock().write_all(s.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).context("writing stdout"),
        _ => Ok(()),
    }
}

/// `diff OLD NEW`: prints the comparison (the whole Markdown, or with `out` its summary after
/// writing `out/diff.md`, `out/diff.csv` and `out/diff_gates.csv`); an error (exit status 1)
/// when a gate newly fails.
pub fn diff_cmd(
    old: &Path,
    new: &Path,
    tolerances: &Path,
    floors: &Path,
    out: Option<&Path>,
) -> Result<()> {
    let tols = check::load(tolerances)?;
    let floors = noise::load(floors)?;
    let (op, orows) = diff::read_side(old)?;
    let (np, nrows) = diff::read_side(new)?;
    let d = diff::diff((&op, &orows), (&np, &nrows), &floors, &tols)?;
    match out {
        Some(dir) => {
            mps_validate::output::prepare_out_dir(dir)?;
            write_atomic(&dir.join("diff.md"), diff_render::markdown(&d).as_bytes())?;
            write_atomic(&dir.join("diff.csv"), &diff_render::rows_csv(&d)?)?;
            write_atomic(&dir.join("diff_gates.csv"), &diff_render::gates_csv(&d)?)?;
            emit(&diff_render::summary_markdown(&d))?;
            emit(&format!(
                "wrote {}, diff.csv and diff_gates.csv\n",
                dir.join("diff.md").display()
            ))?;
        }
        None => emit(&diff_render::markdown(&d))?,
    }
    let bad = d.newly_failing_gates();
    if !bad.is_empty() {
        let names: Vec<String> = bad
            .iter()
            .map(|s| format!("{} {}", s.tolerance.case, s.tolerance.metric))
            .collect();
        bail!(
            "{} gate(s) fail in NEW that did not in OLD: {}",
            bad.len(),
            names.join(", ")
        );
    }
    Ok(())
}

/// Options of `history`.
pub struct HistoryArgs {
    /// history.csv.
    pub file: PathBuf,
    /// Selection.
    pub query: history::Query,
    /// Record this metrics.csv (or report directory) as a night.
    pub record: Option<PathBuf>,
    /// The night's date (with `record`).
    pub date: Option<String>,
    /// The night's commit (with `record`).
    pub commit: String,
    /// Draw the trend figures into this directory.
    pub plot: Option<PathBuf>,
    /// Tolerances whose entries are drawn.
    pub tolerances: PathBuf,
}

/// `history`: records a night, draws the trends, or prints the selected rows.
pub fn history_cmd(a: HistoryArgs) -> Result<()> {
    if let Some(m) = &a.record {
        let Some(date) = &a.date else {
            bail!("--record needs --date YYYY-MM-DD");
        };
        let profile = a.query.profile.as_deref().unwrap_or("nightly");
        let (path, rows) = diff::read_side(m)?;
        let r = history::record(&a.file, date, &a.commit, profile, &rows)?;
        emit(&format!(
            "recorded {} rows of {} as {date} {profile} ({}) in {}: {} rows of that night replaced, {} rows in all\n",
            r.added,
            path.display(),
            a.commit,
            a.file.display(),
            r.replaced,
            r.total
        ))?;
        if a.plot.is_none() {
            return Ok(());
        }
    } else if a.date.is_some() {
        bail!("--date goes with --record");
    }
    if let Some(since) = &a.query.since {
        history::day_number(since).context("--since")?;
    }
    if !a.file.is_file() {
        bail!("{}: no history file", a.file.display());
    }
    let all = history::read(&a.file)?;
    let rows: Vec<history::HistoryRow> = all.into_iter().filter(|h| a.query.selects(h)).collect();
    match &a.plot {
        Some(dir) => {
            let tols = check::load(&a.tolerances)?;
            let figs = trend::render(&rows, &tols, dir)?;
            let mut md = String::from("# Trends of the gates and targets\n\n");
            md.push_str(&format!(
                "From `{}`, {} rows; one figure per entry of `{}` with data.\n\n",
                a.file.display(),
                rows.len(),
                a.tolerances.display()
            ));
            for f in &figs {
                md.push_str(&format!(
                    "- [{}]({}) ({} nights, {} lines)\n",
                    f.title, f.file, f.nights, f.lines
                ));
            }
            write_atomic(&dir.join("index.md"), md.as_bytes())?;
            emit(&format!(
                "wrote {} trend figures and index.md into {}\n",
                figs.len(),
                dir.display()
            ))?;
        }
        None => {
            let refs: Vec<&history::HistoryRow> = rows.iter().collect();
            emit(&history::table(&refs))?;
        }
    }
    Ok(())
}
