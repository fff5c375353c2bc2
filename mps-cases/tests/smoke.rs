//! Smoke test: every case under every closure and both operator variants runs a few steps
//! at a coarse resolution without error, and returns the run-level metrics.
//!
//! The default tier runs every case (one member of each sweep) under every closure and
//! variant, and every case whole (all its sweep members) once; the full product, every sweep
//! member under every closure and variant (~360 runs, about 55 s on 2 cores), is the
//! verification tier (`-- --ignored`). The closures and variants do not depend on the sweep
//! member (a member differs from another only in its wave height or depth), so the two
//! default tests still run every closure on every case's geometry and every member's scene.

use mps_cases::{all_cases, run_case, Case, RunOptions};
use mps_core::{ClosureSpec, OperatorVariant};

/// Runs `case` to 0.03 s at resolution 0.5 and checks that it ran a few steps without error
/// and returned the run-level metrics.
fn smoke(case: &dyn Case, closure: ClosureSpec, variant: OperatorVariant) {
    let opts = RunOptions {
        closure,
        variant,
        resolution: 0.5,
        end_time: Some(0.03),
        ..Default::default()
    };
    let out = run_case(case, &opts, |_, _| {})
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

const VARIANTS: [OperatorVariant; 2] = [OperatorVariant::Standard, OperatorVariant::HigherOrder];

#[test]
fn every_case_every_closure_runs_a_few_steps() {
    for case in all_cases() {
        let members = case.sweep();
        let first: &dyn Case = match members.first() {
            Some((_, m)) => m.as_ref(),
            None => case.as_ref(),
        };
        for closure in ClosureSpec::all() {
            for variant in VARIANTS {
                smoke(first, closure, variant);
            }
        }
    }
}

#[test]
fn every_case_with_every_sweep_member_runs_a_few_steps() {
    for case in all_cases() {
        smoke(
            case.as_ref(),
            ClosureSpec::None,
            OperatorVariant::HigherOrder,
        );
    }
}

#[test]
#[ignore = "verification"]
fn every_case_every_member_every_closure_runs_a_few_steps() {
    for case in all_cases() {
        for closure in ClosureSpec::all() {
            for variant in VARIANTS {
                smoke(case.as_ref(), closure, variant);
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
