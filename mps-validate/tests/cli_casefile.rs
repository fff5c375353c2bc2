//! The CLI on case files: a bad file exits with status 2 and one line on stderr (no panic, no
//! backtrace, even with RUST_BACKTRACE=1); a shipped file runs and writes metrics.csv and
//! the probe tables.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mps-validate"));
    c.env("RUST_BACKTRACE", "1");
    c
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mps-cli-casefile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../mps-cases/cases")
        .join(name)
}

#[test]
fn bad_case_files_exit_2_with_one_line() {
    let dir = tmp("bad");
    // The still-water tank in plain numbers (mps-cases/tests/data), the base of the edits.
    let plain = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../mps-cases/tests/data/still-water-plain.toml");
    let good = std::fs::read_to_string(plain).unwrap();
    let cases = [
        (
            "spacing.toml",
            good.replace("spacing = 0.00392156862745098", "spacing = -1.0"),
            "particles.spacing",
        ),
        (
            "unknown.toml",
            good.replace("[physics]", "[physics]\ncolour = 1"),
            "physics.colour",
        ),
        (
            "closure.toml",
            good.replace("kind = \"none\"", "kind = \"les\""),
            "solver.closure.kind",
        ),
        (
            "kernel.toml",
            good.replace(
                "variant = \"higher-order\"",
                "variant = \"higher-order\"\ndensity_kernel = \"gauss\"",
            ),
            "solver.density_kernel",
        ),
        (
            "npcd.toml",
            good.replace(
                "variant = \"higher-order\"",
                "variant = \"higher-order\"\nsurface_npcd = -0.2",
            ),
            "solver.surface_npcd",
        ),
        (
            "shifting.toml",
            good.replace(
                "variant = \"higher-order\"",
                "variant = \"higher-order\"\nshifting = -0.01",
            ),
            "solver.shifting",
        ),
        (
            "ghostclip.toml",
            good.replace(
                "variant = \"higher-order\"",
                "variant = \"higher-order\"\nghost_clip = \"yes\"",
            ),
            "ghost_clip",
        ),
        (
            "collision.toml",
            good.replace(
                "variant = \"higher-order\"",
                "variant = \"higher-order\"\ncollision = \"soft\"",
            ),
            "solver.collision",
        ),
        (
            "beta.toml",
            good.replace(
                "variant = \"higher-order\"",
                "variant = \"higher-order\"\nsurface_beta = 1.5",
            ),
            "solver.surface_beta",
        ),
        ("empty.toml", String::new(), "the file is empty"),
        ("broken.toml", "[[fluid]\n".to_string(), "broken.toml:1"),
    ];
    for (name, text, want) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = bin()
            .args(["run", path.to_str().unwrap(), "--out"])
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{name}: not one line:\n{err}"
        );
        assert!(err.contains(want) && err.contains(name), "{name}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("backtrace"),
            "{name}: {err}"
        );
    }
    // A missing file is a case-file error too.
    let out = bin().args(["run", "/nonexistent/x.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
}

#[test]
fn bad_solver_options_exit_2_with_one_line() {
    // Checked before any scene is built: an out-of-range gamma or an unknown kernel name is
    // one line naming the option, never a panic or a silent run with a clamped value.
    for (args, want) in [
        (&["--source-gamma", "2"][..], "--source-gamma"),
        (&["--source-gamma", "NaN"][..], "--source-gamma"),
        (
            &["--ppe-density-kernel", "gauss"][..],
            "--ppe-density-kernel",
        ),
    ] {
        let out = bin()
            .args(["run", "still-water", "--end-time", "0.001", "--out"])
            .arg(tmp("badopt"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(want) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_shipped_file_runs_from_the_cli() {
    let dir = tmp("run");
    let out = bin()
        .args([
            "run",
            shipped("still-water.toml").to_str().unwrap(),
            "--end-time",
            "0.01",
            "--resolution",
            "0.5",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(csv.starts_with(
        "case,closure,variant,resolution,metric,value,reference,rel_error,unit,source"
    ));
    for m in ["particles", "steps", "wall_time_s", "bed_pressure_mean"] {
        assert!(
            csv.lines()
                .any(|l| l.starts_with(&format!("still-water-file,none,higher-order,0.5,{m},"))),
            "{m} missing:\n{csv}"
        );
    }
    assert!(dir.join("probes/bed_pressure.csv").is_file());
    assert!(dir.join("probes/diagnostics.csv").is_file());
    // timings.csv: every stage of the step in step order, then probes, output and the total,
    // whose seconds are the sum of the rows above it and whose share is 1.
    let timings = std::fs::read_to_string(dir.join("timings.csv")).unwrap();
    let rows: Vec<Vec<&str>> = timings.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["stage", "seconds", "share", "ms_per_step"]);
    let names: Vec<&str> = rows[1..].iter().map(|r| r[0]).collect();
    assert_eq!(
        names,
        [
            "neighbours",
            "number_density",
            "closure",
            "predictor",
            "collision",
            "free_surface",
            "ppe_assembly",
            "ppe_solve",
            "gradient",
            "correction",
            "shifting",
            "checks",
            "probes",
            "output",
            "total"
        ]
    );
    let secs: Vec<f64> = rows[1..].iter().map(|r| r[1].parse().unwrap()).collect();
    let (parts, total) = (&secs[..secs.len() - 1], secs[secs.len() - 1]);
    assert!(total > 0.0 && parts.iter().all(|&t| t >= 0.0), "{timings}");
    // Each row is printed to 1e-6 s: the rounded parts sum to the rounded total within 1e-5.
    assert!(
        (parts.iter().sum::<f64>() - total).abs() < 1e-5,
        "{timings}"
    );
    assert_eq!(rows.last().unwrap()[2], "1.0000");
    assert!(secs[7] > 0.0, "a run solves the PPE: {timings}");
    // --closure overrides the file's closure (another run: --force replaces the first
    // run's outputs in the same directory).
    let out = bin()
        .args([
            "run",
            shipped("still-water.toml").to_str().unwrap(),
            "--end-time",
            "0.005",
            "--resolution",
            "0.5",
            "--closure",
            "constant",
            "--force",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(
        csv.lines()
            .any(|l| l.starts_with("still-water-file,constant,")),
        "{csv}"
    );
}

/// `run file.toml` with a `[[sweep]]` runs every member, and the shipped wall file gives the
/// built-in `solitary-wall` sweep's particle and step counts, member by member (the
/// built-in case is this file; the two differ only in the probes and the `case` column).
#[test]
fn a_sweep_file_runs_every_member_like_the_builtin_sweep() {
    let dir = tmp("sweep");
    let run = |arg: &str, out: &Path| -> Vec<(String, String)> {
        let o = bin()
            .args([
                "run",
                arg,
                "--end-time",
                "0.02",
                "--resolution",
                "0.5",
                "--out",
            ])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
        csv.lines()
            .skip(1)
            .filter_map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let m = f[4];
                (m.starts_with("particles") || m.starts_with("steps"))
                    .then(|| (m.to_string(), f[5].to_string()))
            })
            .collect()
    };
    let file = run(
        shipped("solitary-wall.toml").to_str().unwrap(),
        &dir.join("file"),
    );
    let builtin = run("solitary-wall", &dir.join("builtin"));
    // 7 members x (particles, steps) + the two sweep totals.
    assert_eq!(file.len(), 16, "{file:?}");
    assert!(
        file.iter().any(|(m, _)| m == "particles[H/h=0.30]"),
        "{file:?}"
    );
    assert_eq!(file, builtin);
}
