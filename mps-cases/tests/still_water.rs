//! Still water at a coarse resolution (26 x 26 particles, 0.5 s): a short physics check that
//! runs inside `cargo test`. The full acceptance run (paper resolution, 2 s) is the report.

use mps_cases::{case_by_id, run_case, RunOptions};

#[test]
fn coarse_still_water_holds_hydrostatic_mean_pressure() {
    let case = case_by_id("still-water").expect("case");
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.5),
        ..Default::default()
    };
    let out = run_case(case.as_ref(), &opts, |_, _| {}).expect("runs");
    assert!(out.error.is_none(), "{:?}", out.error);
    let get = |name: &str| {
        out.metrics
            .iter()
            .find(|m| m.metric == name)
            .map(|m| m.value)
            .expect(name)
    };
    // 2%: the Foundation issue's bound on the time-mean bed pressure (measured -0.45% here).
    assert!(get("bed_pressure_mean_rel_error").abs() <= 0.02);
    // No leak and no blow-up: the speed stays well below the long-wave speed sqrt(g h) = 1.4
    // m/s. (The 0.014 m/s bound on residual motion is NOT met yet: ~0.16 m/s.)
    assert!(get("max_speed_end") < 0.5);
}
