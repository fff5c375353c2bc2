//! What the CLI tells a user: `run`'s description before the first step, its plain progress
//! lines without a terminal, its verdict table, and `--help` without build-machine paths.
//! (`report`'s plain line per finished run is tested in `shard_merge.rs`, which runs the
//! smoke report anyway.)

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mps-validate"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mps-cli-talk-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A short still-water run with stderr piped (no terminal), plain lines after every step.
fn tiny_run(out: &std::path::Path, extra: &[&str]) -> Output {
    let o = bin()
        .args([
            "run",
            "still-water",
            "--resolution",
            "0.5",
            "--end-time",
            "0.02",
        ])
        .arg("--out")
        .arg(out)
        .args(extra)
        .env("MPS_PROGRESS_EVERY", "0")
        .output()
        .expect("run mps-validate");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn run_describes_itself_then_prints_plain_progress_and_a_verdict() {
    let out = tmp("run");
    let o = tiny_run(&out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    // The description comes first, before any progress line.
    let first = err.lines().next().unwrap_or("");
    for want in [
        "still-water none higher-order 0.5",
        "particles (fluid ",
        "wall ",
        "dummy ",
        "l0 = ",
        "end 0.02 s",
        "first dt ",
        "closure none",
        "PPE ",
    ] {
        assert!(
            first.contains(want),
            "first stderr line lacks {want:?}: {err}"
        );
    }
    // Plain progress lines (no bar without a terminal): simulated time, steps, ETA.
    let ticks: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("still-water none higher-order: t = "))
        .collect();
    assert!(ticks.len() >= 2, "plain progress lines: {err}");
    assert!(ticks
        .iter()
        .all(|l| l.contains(" steps, ") && l.contains("ETA")));
    assert!(err.contains("ended at t = 0.020/0.020 s"), "{err}");
    assert!(
        !err.contains('\r') && !err.contains("\x1b["),
        "no bar drawn: {err:?}"
    );
    // The verdict table: a header, integers as integers, a gated metric that passes.
    let header = stdout.lines().next().unwrap_or("");
    for col in [
        "metric",
        "value",
        "unit",
        "reference",
        "rel.err",
        "bound",
        "verdict",
    ] {
        assert!(header.contains(col), "header lacks {col}: {stdout}");
    }
    let row = |name: &str| {
        stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} row: {stdout}"))
            .to_string()
    };
    let particles = row("particles");
    let n: Vec<&str> = particles.split_whitespace().collect();
    assert!(
        n[1].parse::<u64>().is_ok(),
        "particles printed as an integer: {particles}"
    );
    let escaped = row("escaped_particles");
    assert!(
        escaped.contains("v <= 0") && escaped.trim_end().ends_with("pass"),
        "{escaped}"
    );
    assert!(particles.trim_end().ends_with('-'), "no bound: {particles}");
    assert!(
        stdout.contains("verdict: ") && stdout.contains(" pass, 0 FAIL"),
        "{stdout}"
    );
    // metrics.csv keeps its schema.
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(
        csv.starts_with("case,closure,variant,resolution,metric,value,"),
        "{csv}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn verdict_without_a_readable_tolerances_file_says_so() {
    let out = tmp("notol");
    let missing = out.with_extension("missing.toml");
    let o = tiny_run(&out, &["--tolerances", missing.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("bounds not shown") && stdout.contains("missing.toml"),
        "{stdout}"
    );
    assert!(
        !stdout.lines().next().unwrap().contains("verdict"),
        "{stdout}"
    );
    assert!(stdout.contains("escaped_particles"), "{stdout}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn help_names_no_build_machine_path_and_the_thread_count() {
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    for sub in [
        "run",
        "report",
        "merge",
        "check",
        "diff",
        "history",
        "fit",
        "bench-scaling",
    ] {
        let o = bin().args([sub, "--help"]).output().unwrap();
        assert!(o.status.success(), "{sub} --help");
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(
            !help.contains(&workspace),
            "{sub} --help shows the build machine's path {workspace}: {help}"
        );
        // One default per option: no option help says its default twice.
        for block in help.split("\n  -").skip(1) {
            let n = block.matches("[default:").count() + block.matches("(default").count();
            assert!(n <= 1, "{sub} --help: two defaults in {block}");
        }
        if sub == "run" {
            assert!(help.contains("RAYON_NUM_THREADS"), "{help}");
        }
        if sub != "fit" && sub != "bench-scaling" && sub != "run" {
            assert!(
                help.contains("mps-validate/tolerances.toml"),
                "{sub}: {help}"
            );
        }
    }
}
