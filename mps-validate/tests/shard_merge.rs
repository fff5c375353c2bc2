//! Sharding: 3 shards of the smoke matrix merged give the same report as one unsharded run
//! (metrics.csv without the `wall_time_s` rows, index.md and index.html without the run-time
//! section, and every figure, byte for byte); merge refuses incomplete or overlapping shard
//! sets; `report --check` fails when a tolerance is tightened below the measured value.
//!
//! The smoke profile (resolution 0.5, 0.05 s) is computed once, by the unsharded report
//! (about 45 s on 2 cores): the shards start from its stored runs and must reuse every one of
//! them (the same run ids under the same executable), so what they test is the sharding
//! itself: the assignment, the manifests, merge's checks and the merged rendering. That a
//! run computed again gives the same bits is `mps-cases/tests/determinism.rs` and the
//! restart tests. The rounded smoke metrics are also an insta snapshot.

use mps_validate::report::{self, RUN_TIME_HEADING};
use mps_validate::shard::Shard;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mps-validate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// metrics.csv without the run-time rows (wall clock differs between two executions).
fn metrics_without_timing(dir: &Path) -> String {
    read(&dir.join("metrics.csv"))
        .lines()
        .filter(|l| {
            l.split(',')
                .nth(4)
                .is_some_and(|m| !m.starts_with("wall_time_s"))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A rendered page up to the run-time section (the only section with timings).
fn before_run_time(text: &str, marker: &str) -> String {
    let k = text.find(marker).expect("run-time section present");
    text[..k].to_string()
}

fn figures(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("report dir")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// Copies the directory `from` (files and subdirectories) to `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap_or_else(|e| panic!("{}: {e}", to.display()));
    for e in std::fs::read_dir(from).unwrap_or_else(|e| panic!("{}: {e}", from.display())) {
        let p = e.unwrap().path();
        let q = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mps-validate"))
}

#[test]
fn three_shards_merged_equal_one_unsharded_run() {
    let full = tmp("full");
    // The unsharded report through the CLI.
    let st = bin()
        .args(["report", "--profile", "smoke", "--out"])
        .arg(&full)
        .output()
        .expect("run mps-validate");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let stdout = String::from_utf8_lossy(&st.stdout);
    assert!(stdout.contains("report written to"), "{stdout}");
    // Without a terminal (stderr piped) the report prints one plain line per finished run,
    // `[k/N] case closure variant resolution [member] 14.3 s`, numbered 1..N, and no bar.
    let stderr = String::from_utf8_lossy(&st.stderr);
    let done: Vec<&str> = stderr.lines().filter(|l| l.starts_with('[')).collect();
    let n = mps_validate::shard::Manifest::read(&full)
        .expect("manifest")
        .runs
        .len();
    assert_eq!(done.len(), n, "one line per run: {stderr}");
    for (k, l) in done.iter().enumerate() {
        assert!(l.starts_with(&format!("[{}/{n}] ", k + 1)), "{l}");
        assert!(l.ends_with(" s"), "a computed run shows its wall time: {l}");
    }
    assert!(
        done.iter()
            .any(|l| l.contains("] still-water none higher-order 0.5 ")),
        "{stderr}"
    );
    assert!(
        !stderr.contains('\r') && !stderr.contains("\x1b["),
        "no bar drawn"
    );
    let md = read(&full.join("index.md"));
    assert!(
        md.contains("Report wall time:") && md.contains("runs computed by this report"),
        "time written into index.md"
    );
    // The acceptance tables (gates and targets) open the report, before the case sections.
    let glance = md
        .find("## Acceptance at a glance")
        .expect("acceptance section");
    assert!(glance < md.find("## Still-water tank").expect("still-water section"));
    assert!(md.contains("### Gates") && md.contains("### Targets (not gated)"));
    let cold =
        mps_validate::report::ColdTiming::read(&full.join(mps_validate::report::ColdTiming::FILE))
            .expect("a report that computed every run records its wall time");
    // The rounded metrics table of the smoke matrix as the harness writes it (with the sweep
    // fits and the landslide self-convergence): a physics or harness change shows up as a
    // snapshot diff to review (`cargo insta review`). 4 significant digits; wall times out.
    let rounded: String = mps_validate::output::read_metrics_csv(&full.join("metrics.csv"))
        .unwrap()
        .iter()
        .filter(|r| !r.metric.metric.starts_with("wall_time_s"))
        .map(|r| {
            format!(
                "{} {} {} {} {} = {:.3e}\n",
                r.case, r.closure, r.variant, r.resolution, r.metric.metric, r.metric.value
            )
        })
        .collect();
    insta::assert_snapshot!("smoke_report_metrics", rounded);

    // `report --check` against a tolerance tightened below the measured value fails and
    // names the metric; the same entry loosened above it passes (runs are reused).
    let rows = mps_validate::output::read_metrics_csv(&full.join("metrics.csv")).unwrap();
    let worst = rows
        .iter()
        .filter(|r| r.case == "still-water" && r.metric.metric == "bed_pressure_std_rel")
        .map(|r| r.metric.value)
        .fold(0.0, f64::max);
    assert!(worst > 0.0, "a still tank at rest still has pressure noise");
    let tols = tmp("tolerances");
    std::fs::create_dir_all(&tols).unwrap();
    let tol = |factor: f64| {
        let f = tols.join(format!("tol{factor}.toml"));
        std::fs::write(
            &f,
            format!(
                "[[tolerance]]\ncase = \"still-water\"\nmetric = \"bed_pressure_std_rel\"\nbound = {}\nkind = \"max\"\nwhy = \"test\"\n",
                worst * factor
            ),
        )
        .unwrap();
        f
    };
    let spawn = |c: &mut Command| {
        c.stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run mps-validate")
    };
    // Everything below runs at once (no two processes share a directory): the failing check
    // on the report and three shards through the CLI, each in a directory seeded with the
    // unsharded report's stored runs of that shard (its manifest lists every run's id and
    // directory); merge starts when the shards are done. The passing verdict comes from
    // `mps-validate check` on the report's metrics.csv (the verdict code of `report --check`
    // without a second re-render, which costs as much as a shard).
    let whole = mps_validate::shard::Manifest::read(&full).expect("unsharded manifest");
    let fail = spawn(
        bin()
            .args(["report", "--profile", "smoke", "--check", "--out"])
            .arg(&full)
            .arg("--tolerances")
            .arg(tol(0.5)),
    );
    let o = bin()
        .arg("check")
        .arg("--metrics")
        .arg(full.join("metrics.csv"))
        .arg("--tolerances")
        .arg(tol(2.0))
        .output()
        .expect("run mps-validate");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "factor 2: {err}");
    let dirs: Vec<PathBuf> = (1..=3).map(|k| tmp(&format!("shard{k}"))).collect();
    let mut children = Vec::new();
    for (k, d) in (1..=3).zip(&dirs) {
        let shard = Shard { k, n: 3 };
        for r in whole.runs.iter().filter(|r| shard.owns(&r.id)) {
            copy_dir(
                &full.join("runs").join(&r.dir),
                &d.join("runs").join(&r.dir),
            );
        }
        children.push(spawn(
            bin()
                .args(["report", "--profile", "smoke", "--shard"])
                .arg(shard.to_string())
                .arg("--out")
                .arg(d),
        ));
    }
    let mut total = 0;
    for ((k, d), child) in (1..=3).zip(&dirs).zip(children) {
        let o = child.wait_with_output().expect("shard finishes");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        // Every run of a seeded shard is reused: its plain line says so.
        let err = String::from_utf8_lossy(&o.stderr);
        let done: Vec<&str> = err.lines().filter(|l| l.starts_with('[')).collect();
        assert!(
            !done.is_empty() && done.iter().all(|l| l.ends_with(" cached")),
            "shard {k}: {err}"
        );
        let m = mps_validate::shard::Manifest::read(d).expect("manifest");
        assert!(!m.runs.is_empty(), "shard {k} has runs");
        assert!(!d.join("index.md").exists(), "a shard does not render");
        assert_eq!(m.matrix, whole.matrix, "shard {k} sees the whole matrix");
        total += m.runs.len();
        // Every run of the shard is the unsharded report's run (same id and key), so it was
        // reused: its stored metrics, wall time included, are byte for byte the seeded ones.
        for r in &m.runs {
            assert!(Shard { k, n: 3 }.owns(&r.id), "shard {k} ran {}", r.dir);
            assert_eq!(
                read(&d.join("runs").join(&r.dir).join("metrics.csv")),
                read(&full.join("runs").join(&r.dir).join("metrics.csv")),
                "shard {k} computed {} again",
                r.dir
            );
        }
    }
    assert_eq!(total, whole.runs.len(), "the shards partition the matrix");

    // Merge refuses a missing shard, a shard given twice and a directory without manifest.
    let bad = tmp("merge-bad");
    let e = report::merge(&dirs[..2], &bad).expect_err("missing shard");
    assert!(
        format!("{e:#}").contains("missing") && format!("{e:#}").contains('3'),
        "{e:#}"
    );
    let e = report::merge(
        &[
            dirs[0].clone(),
            dirs[0].clone(),
            dirs[1].clone(),
            dirs[2].clone(),
        ],
        &bad,
    )
    .expect_err("duplicate shard");
    assert!(format!("{e:#}").contains("in both"), "{e:#}");
    let e = report::merge(&[dirs[0].clone(), bad.clone()], &bad).expect_err("no manifest");
    assert!(format!("{e:#}").contains("manifest"), "{e:#}");

    let merged = tmp("merged");
    report::merge(&dirs, &merged).expect("merge");

    let o = fail.wait_with_output().expect("check finishes");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "factor 0.5: {err}");
    assert!(
        err.contains("FAIL") && err.contains("bed_pressure_std_rel"),
        "{err}"
    );
    // That re-run reused every run: index.md still gives the cold report's wall time (a
    // cache hit's seconds would understate what the report costs), and says it re-rendered.
    let md = read(&full.join("index.md"));
    assert!(
        md.contains(&format!("Report wall time: {:.1} s", cold.elapsed_s))
            && md.contains("This re-render computed 0 of"),
        "{}",
        &md[md.find("Report wall time").unwrap_or(0)..]
    );
    assert_eq!(
        metrics_without_timing(&merged),
        metrics_without_timing(&full)
    );
    let marker = format!("## {RUN_TIME_HEADING}");
    assert_eq!(
        before_run_time(&read(&merged.join("index.md")), &marker),
        before_run_time(&md, &marker)
    );
    let marker = format!("<h2>{RUN_TIME_HEADING}</h2>");
    assert_eq!(
        before_run_time(&read(&merged.join("index.html")), &marker),
        before_run_time(&read(&full.join("index.html")), &marker)
    );
    let (a, b) = (figures(&merged), figures(&full));
    assert!(a.len() >= 3, "figures rendered: {}", a.len());
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (x, y) in a.iter().zip(&b) {
        assert!(x.1 == y.1, "figure {} differs", x.0);
    }
    assert!(read(&merged.join("index.md")).contains("Merged from 3 shards"));

    for d in dirs.iter().chain([&full, &tols, &merged, &bad]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn sweep_members_combined_equal_the_sweep_run() {
    // The report runs sweep members separately and combines them; the result must be what
    // `run_case` gives for the whole sweep (wall times aside). 0.02 s at resolution 0.5:
    // a few steps per member, enough for every metric and table to exist.
    use mps_cases::{case_by_id, run_case, RunOptions};
    let case = case_by_id("solitary-wall").unwrap();
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.02),
        ..RunOptions::default()
    };
    let whole = run_case(case.as_ref(), &opts, |_, _| {}).unwrap();
    let parts = case
        .sweep()
        .into_iter()
        .map(|(s, m)| (s, run_case(m.as_ref(), &opts, |_, _| {}).unwrap()))
        .collect();
    let combined = report::combine_sweep(parts);
    let strip = |o: &mps_cases::RunOutput| {
        o.metrics
            .iter()
            .filter(|m| !m.metric.starts_with("wall_time_s"))
            .cloned()
            .collect::<Vec<_>>()
    };
    assert!(!whole.tables.is_empty());
    assert_eq!(combined.tables, whole.tables);
    assert_eq!(strip(&combined), strip(&whole));
    assert_eq!(combined.error, whole.error);
}
