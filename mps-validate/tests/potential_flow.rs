//! The MPS wall run-up against an independent fully nonlinear potential-flow solver
//! (`src/bin/bem_wall_runup.rs`, docs/wall-runup-potential-flow.md) on an initial-value
//! problem both codes represent exactly: the Eq. 29 hump of the shipped `solitary-wall` file
//! (h = 0.5 m, crest at 1.2 m, 3 m tank), H = 0.375 m (H/h = 0.75), released from rest
//! (`mps-cases/cases/verification/hump-rest.toml`, member `H/h=0.75`). At rest the flow is irrotational, so unlike the MPS
//! solitary-wave velocity (which is rotational, docs/wall-runup-convergence.md) it has one
//! inviscid answer that both codes must converge to. The hump splits into two waves; the
//! right-going one (about 0.4 h) runs up the right wall at t = 0.88 s.
//!
//! Measured 2026-12-18 (closure none, higher-order variant): potential flow R/h = 0.80523
//! (400 panels; 0.80522 with 100, the count used here, checked against 200), MPS R/h = 0.7583 / 0.7894 / 0.8014 at
//! resolution 1 / 2 / 4 (-5.8 / -2.0 / -0.5%, observed order 1.4). A hump of H/h = 0.60 gives
//! 0.62648 against -0.9 / +1.2 / +0.6%.
//!
//! Tiers: the default tier runs each potential-flow reference against its filed value and the
//! MPS at resolution 1 against it (a few seconds each); the convergence tests, which add
//! resolution 2 (30-110 s each on one core), are the verification tier
//! (`cargo test --workspace --release -- --ignored`, run by `scripts/nightly.sh`).

use mps_cases::casefile;
use mps_cases::{run_case, RunOptions};
use std::process::Command;

const DEPTH: f64 = 0.5;

/// Runs the potential-flow solver with `args` (it must succeed); its standard output.
fn bem(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_bem_wall_runup"))
        .args(args)
        .output()
        .expect("runs the potential-flow solver");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The number after `key` (e.g. `"  R = "`) on the solver's `RESULT` line, which must report
/// a run that passed its maximum.
fn result_value(text: &str, key: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with("RESULT"))
        .unwrap_or_else(|| panic!("no RESULT line in:\n{text}"));
    assert!(
        !line.contains("STOPPED") && !line.contains("not yet passed"),
        "{line}"
    );
    line.split(key)
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no '{key}' in: {line}"))
}

/// Column `col` of the reference CSV row whose column `key_col` is `key`.
fn filed(csv: &str, key_col: usize, key: &str, col: usize) -> f64 {
    csv.lines()
        .find(|l| l.split(',').nth(key_col) == Some(key))
        .and_then(|row| row.split(',').nth(col))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no column {col} for {key} in the reference"))
}

/// The MPS run-up errors of `case` at resolutions 1 and 2 against the run-up `r` (m).
fn mps_errors(case: &casefile::CaseFile, r: f64, what: &str) -> (f64, f64) {
    let e1 = mps_runup(case, 1.0) / r - 1.0;
    let e2 = mps_runup(case, 2.0) / r - 1.0;
    eprintln!("{what}, MPS vs potential flow: resolution 1 {e1:+.4}, resolution 2 {e2:+.4}");
    (e1, e2)
}

/// The MPS run-up R (m) of `case` at `resolution`.
fn mps_runup(case: &casefile::CaseFile, resolution: f64) -> f64 {
    let opts = RunOptions {
        resolution,
        ..RunOptions::default()
    };
    let out = run_case(case, &opts, |_, _| {}).expect("runs");
    assert!(out.error.is_none(), "{:?}", out.error);
    out.metrics
        .iter()
        .find(|m| m.metric.starts_with("runup_max"))
        .unwrap_or_else(|| panic!("no runup_max in {:?}", out.metrics))
        .value
}

/// The potential-flow run-up R (m) of the hump with `panels` surface panels.
fn potential_flow_runup(panels: &str) -> f64 {
    let args = [
        "--ivp", "rest", "--eps", "0.75", "--m", panels, "--smooth", "10", "--tend", "1.2",
        "--print", "100",
    ];
    result_value(&bem(&args), "  R = ")
}

/// The shipped verification file's H/h = 0.75 member (H = 0.375 m, at rest, to 1.2 s).
fn hump_case() -> casefile::CaseFile {
    let path = casefile::shipped_dir().join("verification/hump-rest.toml");
    casefile::load(&path)
        .and_then(|f| f.member("H/h=0.75"))
        .expect("hump case")
}

/// Default tier: the hump at resolution 1 only (about 5 s on one core) against the
/// potential-flow run-up, with the bound of the convergence test below: within 8% (measured
/// -5.8%, plus the 2% by which single run-ups move under solver changes that leave the
/// physics alone, docs/still-water.md). The reference is the solver at 100 panels (0.4 s),
/// which must agree with the filed 200-panel value to 1e-3 h (measured 1e-5 h; 1e-3 h is 64x
/// below the 8% bound, so the reference's error cannot decide the test).
#[test]
fn hump_from_rest_at_resolution_1_is_within_8_percent_of_potential_flow() {
    let r_bem = potential_flow_runup("100");
    let csv = include_str!("../../reference-data/potential_flow_hump_rest/runup.csv");
    let filed = filed(csv, 0, "0.75", 3);
    assert!(
        (r_bem / DEPTH - filed).abs() < 1e-3,
        "{} vs {filed}",
        r_bem / DEPTH
    );
    let e1 = mps_runup(&hump_case(), 1.0) / r_bem - 1.0;
    eprintln!("MPS vs potential flow: resolution 1 {e1:+.4}");
    assert!(e1.abs() < 0.08, "resolution 1: {e1:+.4}");
}

/// Resolution 1 and 2 (about 5 s and 30 s on one core). Both lie below the potential-flow
/// value and resolution 2 is closer: -5.8% and -2.0% measured. The bounds: resolution 1 within
/// 8% (its error plus the 2% by which single run-ups move under solver changes that leave
/// the physics alone, docs/still-water.md), resolution 2 within 4% (twice its error, still
/// half of resolution 1's), and the error must shrink with refinement. A code that converged
/// to a different answer, or not at all, fails one of the three.
#[test]
#[ignore = "verification"]
fn hump_from_rest_converges_to_potential_flow() {
    // The reference's own convergence: 100 and 200 panels agree to 1e-5 h (measured); 1e-3 h
    // is 50x below the resolution-2 bound, so the reference's error cannot decide the test.
    let r_bem = potential_flow_runup("100");
    let r_bem_fine = potential_flow_runup("200");
    assert!(
        (r_bem - r_bem_fine).abs() < 1e-3 * DEPTH,
        "{r_bem} vs {r_bem_fine}"
    );
    // The report's reference file must be what this solver computes (its 200-panel column,
    // to its quoted uncertainty of 1e-4 in R/h).
    let csv = include_str!("../../reference-data/potential_flow_hump_rest/runup.csv");
    let filed = filed(csv, 0, "0.75", 3);
    assert!(
        (r_bem_fine / DEPTH - filed).abs() < 1e-4,
        "{} vs {filed}",
        r_bem_fine / DEPTH
    );
    let case = hump_case();
    let e1 = mps_runup(&case, 1.0) / r_bem - 1.0;
    let e2 = mps_runup(&case, 2.0) / r_bem - 1.0;
    eprintln!("MPS vs potential flow: resolution 1 {e1:+.4}, resolution 2 {e2:+.4}");
    assert!(e1.abs() < 0.08, "resolution 1: {e1:+.4}");
    assert!(e2.abs() < 0.04, "resolution 2: {e2:+.4}");
    assert!(e2.abs() < e1.abs(), "no convergence: {e1:+.4} -> {e2:+.4}");
}

/// The exact solitary wave (`mps_cases::solitary_exact`, the Babenko equation of Clamond &
/// Dutykh 2013) is a steady travelling solution of the fully nonlinear potential-flow
/// equations, which the boundary-integral solver integrates independently (no shared code
/// beyond the initial state). Started in an 8 m flume (crest at 2.5 m, H/h = 0.6, 320 panels,
/// 0.6 s, about 4 s), the crest must keep its height and move at the exact celerity.
/// Measured 2026-12-19: height 0.59999-0.60000 h, speed 2.7684 m/s against the exact
/// 2.76838 m/s (sqrt(g (h + H)) = 2.8014 m/s; Fenton's third-order series gives 2.7774 m/s).
/// Bounds: 2e-4 h on the height (100x the measured drift, 1/50 of the 1% that a Rayleigh
/// sech^2 profile loses in the same time, docs/wall-runup-potential-flow.md 3.3) and 2e-4
/// on the speed (the 4-digit print is 2e-5; the third-order speed is 3.3e-3 off).
#[test]
fn exact_solitary_wave_travels_unchanged_in_potential_flow() {
    use mps_cases::solitary_exact::{ExactSolitaryParams, ExactSolitaryWave};
    let text = bem(&[
        "--mode", "flume", "--ivp", "exact", "--eps", "0.6", "--len", "8", "--x0", "2.5", "--m",
        "320", "--tend", "0.6", "--print", "100",
    ]);
    // Crest table: "t  x_c  eta_c/h" lines after "# crest:".
    let crest: Vec<f64> = text
        .lines()
        .skip_while(|l| !l.starts_with("# crest:"))
        .skip(1)
        .take_while(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_whitespace().nth(2).and_then(|v| v.parse().ok()))
        .collect();
    assert!(crest.len() >= 3, "crest table missing:\n{text}");
    for e in &crest {
        assert!((e - 0.6).abs() < 2e-4, "crest height {e} h");
    }
    let speed: f64 = text
        .lines()
        .find(|l| l.starts_with("# crest speed fit over t in [0.15"))
        .and_then(|l| l.split("] s: ").nth(1))
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no crest speed in:\n{text}"));
    let exact = ExactSolitaryWave::new(
        DEPTH,
        0.6 * DEPTH,
        2.5,
        9.81,
        &ExactSolitaryParams::default(),
    )
    .expect("exact wave")
    .celerity();
    assert!(
        (speed / exact - 1.0).abs() < 2e-4,
        "crest speed {speed} m/s, exact celerity {exact} m/s"
    );
}

/// The potential-flow run-up R (m) of the exact H/h = 0.40 wave on the wall (200 panels,
/// about 3 s), checked against the filed reference, and the MPS case of the same IVP.
fn exact_wall_reference_and_case() -> (f64, casefile::CaseFile) {
    let computed = result_value(
        &bem(&[
            "--ivp", "exact", "--eps", "0.40", "--m", "200", "--smooth", "2", "--regrid", "5",
            "--print", "100",
        ]),
        "  R/h = ",
    );
    let csv = include_str!("../../reference-data/potential_flow_solitary_wall/runup.csv");
    // the R_over_h_200_panels column
    let filed = filed(csv, 0, "0.40", 3);
    // The shipped reference is what the solver computes (to its quoted uncertainty, 1e-3).
    assert!((filed - computed).abs() < 1e-3, "{filed} vs {computed}");
    let case = mps_cases::solitary_wall_exact()
        .member("H/h=0.40")
        .expect("member");
    (computed * DEPTH, case)
}

/// Default tier: the exact H/h = 0.40 wave on the wall at resolution 1 only (about 4 s on one
/// core): within 8% of the potential-flow run-up (measured -4.5%; the bound of the
/// convergence test below, which adds resolution 2).
#[test]
fn exact_solitary_wave_on_the_wall_at_resolution_1_is_within_8_percent_of_potential_flow() {
    let (r_bem, case) = exact_wall_reference_and_case();
    let e1 = mps_runup(&case, 1.0) / r_bem - 1.0;
    eprintln!("exact wave, MPS vs potential flow: resolution 1 {e1:+.4}");
    assert!(e1.abs() < 0.08, "resolution 1: {e1:+.4}");
}

/// The exact solitary wave of H/h = 0.40 on the wall (`solitary-wall-exact`, member
/// `H/h=0.40`): the MPS started from it must converge to the potential-flow run-up of the
/// same IVP. Measured 2026-12-19 (closure none): potential flow R/h = 0.91070 (400 panels;
/// 0.91082 with 200, used here), MPS -4.5% at resolution 1 and -1.9% at resolution 2 (about
/// 4 s and 35 s on one core). Bounds as for the hump: resolution 1 within 8%, resolution 2
/// within 4%, and the error must shrink.
#[test]
#[ignore = "verification"]
fn exact_solitary_wave_on_the_wall_converges_to_potential_flow() {
    let (r_bem, case) = exact_wall_reference_and_case();
    let (e1, e2) = mps_errors(&case, r_bem, "exact wave");
    assert!(e1.abs() < 0.08, "resolution 1: {e1:+.4}");
    assert!(e2.abs() < 0.04, "resolution 2: {e2:+.4}");
    assert!(e2.abs() < e1.abs(), "no convergence: {e1:+.4} -> {e2:+.4}");
}

/// Runs the slope potential-flow solver with `args` (it must succeed) and returns R/h from its
/// single `RESULT h H/h R/h t_max ... status` line, which must report status `ok`.
fn bem_slope_r_over_h(args: &[&str]) -> f64 {
    let out = Command::new(env!("CARGO_BIN_EXE_bem_slope_runup"))
        .args(args)
        .output()
        .expect("runs the slope potential-flow solver");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("RESULT"))
        .unwrap_or_else(|| panic!("no RESULT line in:\n{text}"));
    let fields: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(fields.last(), Some(&"ok"), "{line}");
    fields[3]
        .parse()
        .unwrap_or_else(|_| panic!("no R/h in: {line}"))
}

/// The slope solver with the slope made vertical (beta = 90 deg, toe at 3 m) is the wall
/// problem, which the independent wall solver (images instead of panels, spectral instead of
/// linear elements) solves: the exact H/h = 0.40 wave must run up to the same height. The
/// filed wall reference is R/h = 0.91070 (400 panels, +-0.001); the slope solver gives
/// 0.91239 at 100 panels (measured 2026-12-20; 0.91030 at 200): its right-angle corner
/// node keeps the BIE row and is first-order accurate there, hence the 0.4% bound.
#[test]
fn slope_solver_at_90_degrees_reproduces_the_wall_solver() {
    let slope = bem_slope_r_over_h(&[
        "--beta", "90", "--toe", "3.0", "--depth", "0.5", "--m", "100", "--smooth", "5", "--print",
        "100",
    ]);
    let csv = include_str!("../../reference-data/potential_flow_solitary_wall/runup.csv");
    let wall = filed(csv, 0, "0.40", 2);
    assert!(
        (slope / wall - 1.0).abs() < 0.004,
        "slope solver at 90 deg {slope} vs wall solver {wall}"
    );
}

/// The potential-flow run-up R (m) of the exact H/h = 0.40 wave on the 45-degree slope, h =
/// 0.5 m (100 panels, about 5 s), checked against the filed reference, and the MPS case.
fn exact_slope_reference_and_case() -> (f64, casefile::CaseFile) {
    let computed = bem_slope_r_over_h(&[
        "--depth", "0.5", "--m", "100", "--smooth", "5", "--print", "100",
    ]);
    let csv = include_str!("../../reference-data/potential_flow_solitary_slope/runup.csv");
    // the R_over_h_100_panels column of the h = 0.50 row
    let filed = filed(csv, 1, "0.50", 3);
    // The shipped reference is what the solver computes (to its quoted uncertainty, 5e-4).
    assert!((filed - computed).abs() < 5e-4, "{filed} vs {computed}");
    let case = mps_cases::solitary_slope_exact()
        .member("h=0.50")
        .expect("member");
    (computed * DEPTH, case)
}

/// Default tier: the exact wave on the slope at resolution 1 only (about 17 s on one core):
/// within 20% of the potential-flow run-up (measured -12.3%, and -14.3% for the same run
/// landing on four more probe times: the bound of the convergence test below, which adds
/// resolution 2).
#[test]
fn exact_solitary_wave_on_the_slope_at_resolution_1_is_within_20_percent_of_potential_flow() {
    let (r_bem, case) = exact_slope_reference_and_case();
    let e1 = mps_runup(&case, 1.0) / r_bem - 1.0;
    eprintln!("exact wave on the slope, MPS vs potential flow: resolution 1 {e1:+.4}");
    assert!(e1.abs() < 0.20, "resolution 1: {e1:+.4}");
}

/// The exact solitary wave on the 45-degree slope (`solitary-slope-exact`, member h = 0.50,
/// H/h = 0.40): the filed potential-flow reference is what the slope solver computes, and the
/// MPS started from the same wave converges to it. Measured 2026-12-20 (closure none):
/// potential flow R/h = 1.06359 (200 panels; 1.06355 with 100, used here), MPS R/h = 0.9323
/// (-12.3%) at resolution 1 and 0.9860 (-7.3%) at resolution 2 (about 17 s and 110 s on one
/// core; -3.9% at resolution 4, docs/slope-runup-potential-flow.md). The run-up film on the
/// slope is thinner than the wall's sheet, so the MPS converges more slowly than on the wall,
/// and single run-up maxima scatter by ~2% with the time-step sequence (the same run landing
/// on four more probe times gave -14.3% / -7.7%): bounds 20% at resolution 1, 11% at
/// resolution 2, and the error must shrink by at least a third.
#[test]
#[ignore = "verification"]
fn exact_solitary_wave_on_the_slope_converges_to_potential_flow() {
    let (r_bem, case) = exact_slope_reference_and_case();
    let (e1, e2) = mps_errors(&case, r_bem, "exact wave on the slope");
    assert!(e1.abs() < 0.20, "resolution 1: {e1:+.4}");
    assert!(e2.abs() < 0.11, "resolution 2: {e2:+.4}");
    assert!(
        e2.abs() < 0.67 * e1.abs(),
        "no convergence: {e1:+.4} -> {e2:+.4}"
    );
}
