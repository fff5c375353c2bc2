//! CLI-level restart: `run still-water --end-time 0.1 --checkpoint-every 0.05`, then the same
//! command with `--restart` from the 0.05 s checkpoint, gives a byte-identical metrics.csv
//! (except the wall_time_s row) and byte-identical probe CSVs; bad output options are clear
//! errors, not panics.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mps-validate"))
}

fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mps-validate-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> std::process::Output {
    let o = bin().args(args).output().expect("spawn mps-validate");
    assert!(
        o.status.success(),
        "mps-validate {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// metrics.csv without the wall_time_s row, and every probe CSV, as bytes.
fn outputs(dir: &Path) -> (String, Vec<(String, Vec<u8>)>) {
    let metrics: String = std::fs::read_to_string(dir.join("metrics.csv"))
        .unwrap()
        .lines()
        .filter(|l| !l.contains(",wall_time_s,"))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut probes: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("probes"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    probes.sort();
    (metrics, probes)
}

#[test]
fn restart_from_checkpoint_reproduces_metrics_and_probes() {
    let dir = tmp_dir("restart");
    let a = dir.join("a");
    let b = dir.join("b");
    let base = ["run", "still-water", "--end-time", "0.1"];
    let a_s = a.to_str().unwrap();
    run(&[&base[..], &["--checkpoint-every", "0.05", "--out", a_s]].concat());
    let ck = a.join("checkpoints").join("checkpoint_t0.050000.mpsck");
    assert!(ck.is_file(), "checkpoint missing");
    let (ma, pa) = outputs(&a);
    assert!(ma.contains(",steps,"), "{ma}");
    assert!(pa.len() >= 2, "probe files: {pa:?}");
    run(&[
        &base[..],
        &[
            "--restart",
            ck.to_str().unwrap(),
            "--out",
            b.to_str().unwrap(),
        ],
    ]
    .concat());
    let (mb, pb) = outputs(&b);
    assert_eq!(ma, mb, "metrics.csv differs");
    for ((na, ba), (nb, bb)) in pa.iter().zip(&pb) {
        assert_eq!(na, nb);
        assert!(ba == bb, "probes/{na} differs");
    }
    assert_eq!(pa.len(), pb.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn snapshots_are_written_where_documented() {
    let dir = tmp_dir("snaps");
    let d = dir.to_str().unwrap();
    let end = [
        "run",
        "still-water",
        "--resolution",
        "0.5",
        "--end-time",
        "0.02",
    ];
    run(&[
        &end[..],
        &["--snapshots", "vtu", "--snapshot-every", "0.01", "--out", d],
    ]
    .concat());
    let pvd = std::fs::read_to_string(dir.join("snapshots/particles.pvd")).unwrap();
    // t = 0, 0.01 and 0.02: three data sets, each file present.
    assert_eq!(pvd.matches("<DataSet").count(), 3, "{pvd}");
    for k in 0..3 {
        assert!(dir.join(format!("snapshots/snap_{k:06}.vtu")).is_file());
    }
    run(&[
        &end[..],
        &["--snapshots", "csv", "--snapshot-every", "0.01", "--out", d],
    ]
    .concat());
    let csv = std::fs::read_to_string(dir.join("snapshots/snap_000001.csv")).unwrap();
    assert!(csv.starts_with("t,x,y,u,v,p,kind\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_output_options_are_clear_errors() {
    let dir = tmp_dir("bad");
    let d = dir.to_str().unwrap();
    let missing = dir.join("missing.mpsck");
    let junk = dir.join("junk.mpsck");
    std::fs::write(&junk, b"not a checkpoint").unwrap();
    for (args, needle) in [
        (vec!["--snapshots", "vtk"], "unknown snapshot format"),
        (
            vec!["--snapshots", "vtu", "--snapshot-every", "0"],
            "--snapshot-every",
        ),
        (vec!["--checkpoint-every", "0"], "--checkpoint-every"),
        (
            vec!["--restart", missing.to_str().unwrap()],
            "no checkpoint file",
        ),
        (
            vec!["--restart", junk.to_str().unwrap()],
            "not an mps checkpoint",
        ),
    ] {
        let o = bin()
            .args([
                "run",
                "still-water",
                "--resolution",
                "0.5",
                "--end-time",
                "0.01",
                "--out",
                d,
            ])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
