//! Smoke test: every case under every closure and both operator variants runs a few steps
//! at a coarse resolution without error, and returns the run-level metrics.

use mps_cases::{all_cases, run_case, RunOptions};
use mps_core::{ClosureSpec, OperatorVariant};

#[test]
fn every_case_every_closure_runs_a_few_steps() {
    for case in all_cases() {
        for closure in ClosureSpec::all() {
            for variant in [OperatorVariant::Standard, OperatorVariant::HigherOrder] {
                let opts = RunOptions {
                    closure,
                    variant,
                    resolution: 0.5,
                    end_time: Some(0.03),
                };
                let out = run_case(case.as_ref(), &opts, |_, _| {})
                    .unwrap_or_else(|e| panic!("{} {:?} {:?}: {e}", case.id(), closure, variant));
                assert!(
                    out.error.is_none(),
                    "{} {closure:?} {variant:?}: {:?}",
                    case.id(),
                    out.error
                );
                for name in ["particles", "steps", "wall_time_s"] {
                    assert!(
                        out.metrics.iter().any(|m| m.metric == name),
                        "{name} missing"
                    );
                }
                let steps = out
                    .metrics
                    .iter()
                    .find(|m| m.metric == "steps")
                    .map(|m| m.value)
                    .unwrap_or(0.0);
                assert!(
                    steps >= 10.0,
                    "0.03 s at dt <= 0.003 s takes at least 10 steps"
                );
            }
        }
    }
}

#[test]
fn bad_options_are_errors_not_panics() {
    let case = mps_cases::case_by_id("still-water").expect("case exists");
    for opts in [
        RunOptions {
            resolution: -1.0,
            ..Default::default()
        },
        RunOptions {
            resolution: f64::NAN,
            ..Default::default()
        },
        RunOptions {
            end_time: Some(0.0),
            ..Default::default()
        },
    ] {
        assert!(run_case(case.as_ref(), &opts, |_, _| {}).is_err());
    }
    assert!(mps_cases::case_by_id("no-such-case").is_err());
}
